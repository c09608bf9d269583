//! The three surface domains of a kaolinite platelet and their six unordered pairs
//! ([model: domains](../../../../docs/model.md#surface-domains)): body +z face silica (Si),
//! body −z face alumina (Af), rim edge (E).

use serde::{Deserialize, Serialize};

/// A surface domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Domain {
    /// alumina (gibbsite) face, body −z
    Af,
    /// silica (siloxane) face, body +z
    Si,
    /// edge (rim)
    E,
}

/// The six unordered domain pairs, in the order of the paper's Fig. 2 and of all outputs.
/// Read and written as their labels (`"Af-Si"`; `"Si-Af"` is read as the same pair).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DomainPair {
    /// alumina–alumina (face–face)
    AfAf,
    /// alumina–silica (face–face)
    AfSi,
    /// silica–silica (face–face)
    SiSi,
    /// alumina–edge (edge–face)
    AfE,
    /// silica–edge (edge–face)
    SiE,
    /// edge–edge
    EE,
}

impl DomainPair {
    /// All six pairs in output order.
    pub const ALL: [DomainPair; 6] =
        [DomainPair::AfAf, DomainPair::AfSi, DomainPair::SiSi, DomainPair::AfE, DomainPair::SiE, DomainPair::EE];

    /// Column label: `Af-Af, Af-Si, Si-Si, Af-E, Si-E, E-E`.
    pub fn label(self) -> &'static str {
        match self {
            DomainPair::AfAf => "Af-Af",
            DomainPair::AfSi => "Af-Si",
            DomainPair::SiSi => "Si-Si",
            DomainPair::AfE => "Af-E",
            DomainPair::SiE => "Si-E",
            DomainPair::EE => "E-E",
        }
    }

    /// Parse a label (`"Af-Si"` or `"Si-Af"`, …).
    pub fn from_label(s: &str) -> Option<DomainPair> {
        let norm = match s {
            "Si-Af" => "Af-Si",
            "E-Af" => "Af-E",
            "E-Si" => "Si-E",
            other => other,
        };
        DomainPair::ALL.into_iter().find(|p| p.label() == norm)
    }

    /// The two domains.
    pub fn domains(self) -> (Domain, Domain) {
        match self {
            DomainPair::AfAf => (Domain::Af, Domain::Af),
            DomainPair::AfSi => (Domain::Af, Domain::Si),
            DomainPair::SiSi => (Domain::Si, Domain::Si),
            DomainPair::AfE => (Domain::Af, Domain::E),
            DomainPair::SiE => (Domain::Si, Domain::E),
            DomainPair::EE => (Domain::E, Domain::E),
        }
    }

    /// The pair of two domains (in either order).
    pub fn of(a: Domain, b: Domain) -> DomainPair {
        use Domain::*;
        match (a, b) {
            (Af, Af) => DomainPair::AfAf,
            (Af, Si) | (Si, Af) => DomainPair::AfSi,
            (Si, Si) => DomainPair::SiSi,
            (Af, E) | (E, Af) => DomainPair::AfE,
            (Si, E) | (E, Si) => DomainPair::SiE,
            (E, E) => DomainPair::EE,
        }
    }
}

impl std::fmt::Display for DomainPair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

impl Serialize for DomainPair {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.label())
    }
}

impl<'de> Deserialize<'de> for DomainPair {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        DomainPair::from_label(&s).ok_or_else(|| {
            let all: Vec<&str> = DomainPair::ALL.iter().map(|p| p.label()).collect();
            serde::de::Error::custom(format!("\"{s}\" is not a domain pair: must be one of {}", all.join(", ")))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_read_and_write_as_labels_in_either_order() {
        #[derive(Serialize, Deserialize)]
        struct T {
            pair: DomainPair,
        }
        let t: T = toml::from_str("pair = \"Si-Af\"").unwrap();
        assert_eq!(t.pair, DomainPair::AfSi);
        assert_eq!(toml::to_string(&t).unwrap().trim(), "pair = \"Af-Si\"");
        let e = toml::from_str::<T>("pair = \"Af-Xy\"").err().unwrap().to_string();
        assert!(e.contains("\"Af-Xy\" is not a domain pair: must be one of Af-Af, Af-Si, Si-Si, Af-E, Si-E, E-E"), "{e}");
        for p in DomainPair::ALL {
            assert_eq!(DomainPair::from_label(p.label()), Some(p));
            let (a, b) = p.domains();
            assert_eq!(DomainPair::of(b, a), p);
        }
    }
}

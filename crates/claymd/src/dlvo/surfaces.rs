//! Surface domains of a kaolinite platelet and their potentials (SPEC §1, §3.2).
//!
//! Body +z face = silica (Si), body −z face = alumina (Af), rim = edge (E). Built-in
//! potentials for pH 4 and pH 8 are the [G] choices of SPEC §3.2; other pH values are
//! interpolated linearly in pH between the table points (and held constant outside them), or
//! given explicitly.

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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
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

/// Surface potentials ψ (V) of the three domains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfacePotentials {
    /// silica face (V)
    pub si: f64,
    /// alumina face (V)
    pub af: f64,
    /// edge (V)
    pub e: f64,
}

/// Built-in kaolinite table (SPEC §3.2): (pH, ψ_Si, ψ_Af, ψ_E) in mV.
pub const KAOLINITE_TABLE_MV: [(f64, f64, f64, f64); 2] = [(4.0, -30.0, 30.0, 20.0), (8.0, -60.0, -30.0, -40.0)];

impl SurfacePotentials {
    /// Potential of a domain (V).
    pub fn of(&self, d: Domain) -> f64 {
        match d {
            Domain::Si => self.si,
            Domain::Af => self.af,
            Domain::E => self.e,
        }
    }

    /// Kaolinite potentials at a pH: the table of SPEC §3.2 at pH 4 and 8, linear in pH between
    /// them and constant outside [4, 8].
    pub fn kaolinite(ph: f64) -> SurfacePotentials {
        Self::interpolate(&KAOLINITE_TABLE_MV, ph)
    }

    /// Piecewise-linear interpolation of a (pH, ψ_Si, ψ_Af, ψ_E) table in mV, sorted by pH.
    pub fn interpolate(table: &[(f64, f64, f64, f64)], ph: f64) -> SurfacePotentials {
        let mv = |t: &(f64, f64, f64, f64)| SurfacePotentials { si: t.1 * 1e-3, af: t.2 * 1e-3, e: t.3 * 1e-3 };
        let first = table.first().expect("non-empty table");
        let last = table.last().expect("non-empty table");
        if ph <= first.0 {
            return mv(first);
        }
        if ph >= last.0 {
            return mv(last);
        }
        let k = table.windows(2).position(|w| ph >= w[0].0 && ph <= w[1].0).expect("bracketed");
        let (a, b) = (&table[k], &table[k + 1]);
        let f = (ph - a.0) / (b.0 - a.0);
        let lerp = |x: f64, y: f64| (x + f * (y - x)) * 1e-3;
        SurfacePotentials { si: lerp(a.1, b.1), af: lerp(a.2, b.2), e: lerp(a.3, b.3) }
    }
}

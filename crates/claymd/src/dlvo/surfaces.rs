//! Surface domains of a kaolinite platelet and their potentials (docs/model.md#surface-domains, §3.2).
//!
//! Body +z face = silica (Si), body −z face = alumina (Af), rim = edge (E). Built-in
//! potentials for pH 4 and pH 8 are the chosen values of docs/model.md#surface-potentials; other pH values are
//! interpolated linearly in pH between the table points (and held constant outside them), or
//! given explicitly.

use serde::{Deserialize, Serialize};

pub use crate::interaction::clay::domain::{Domain, DomainPair};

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

/// Built-in kaolinite table (docs/model.md#surface-potentials): (pH, ψ_Si, ψ_Af, ψ_E) in mV.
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

    /// Kaolinite potentials at a pH: the table of docs/model.md#surface-potentials at pH 4 and 8, linear in pH between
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

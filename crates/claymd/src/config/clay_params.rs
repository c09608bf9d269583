//! The clay parameter-file format (`claymd calibrate` output and the built-in presets),
//! its resolution into the `[interaction]` tables, and the checks of those tables.

use super::schema::{InteractionConfig, WellsConfig};
use super::validate::Problems;
use crate::dlvo::calibrate::{CalibrationSettings, PairFit};
use crate::dlvo::DlvoModel;
use crate::error::{ConfigProblem, Error, Result};
use crate::interaction::clay::{DomainPair, RadialParams};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[[interaction.domain_pair]]`: one radial function with the reference code's names
/// (`gammasb sigma cfa cfb cfc h_th a_q b_q c_q` → `gamma_sb sigma c12 c6 c3 h_th a_q b_q c_q`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainPairConfig {
    /// `Af-Af`, `Af-Si`, `Si-Si`, `Af-E`, `Si-E` or `E-E`
    pub pair: DomainPair,
    /// γ_sb
    pub gamma_sb: f64,
    /// σ (µm)
    pub sigma: f64,
    /// C12 (1e-15 J)
    pub c12: f64,
    /// C6 (1e-15 J)
    pub c6: f64,
    /// C3 (1e-15 J)
    pub c3: f64,
    /// start of the quadratic core (µm)
    pub h_th: f64,
    /// core a_q (1e-15 J/µm²)
    pub a_q: f64,
    /// core b_q (1e-15 J/µm)
    pub b_q: f64,
    /// core c_q (1e-15 J)
    pub c_q: f64,
}

impl DomainPairConfig {
    /// The radial function these coefficients describe.
    pub fn radial(&self) -> RadialParams {
        RadialParams {
            gamma_sb: self.gamma_sb,
            sigma: self.sigma,
            c12: self.c12,
            c6: self.c6,
            c3: self.c3,
            h_th: self.h_th,
            a_q: self.a_q,
            b_q: self.b_q,
            c_q: self.c_q,
        }
    }

    /// The table entry of a fitted radial function.
    pub fn from_radial(pair: DomainPair, p: &RadialParams) -> Self {
        DomainPairConfig {
            pair,
            gamma_sb: p.gamma_sb,
            sigma: p.sigma,
            c12: p.c12,
            c6: p.c6,
            c3: p.c3,
            h_th: p.h_th,
            a_q: p.a_q,
            b_q: p.b_q,
            c_q: p.c_q,
        }
    }
}

/// A clay parameter file (`claymd calibrate` output, and the built-in presets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClayParamFile {
    /// how the parameters were made (informational)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<toml::Table>,
    /// υ
    pub upsilon: f64,
    /// μ
    pub mu: f64,
    /// A
    #[serde(rename = "A")]
    pub a_exp: f64,
    /// centre–centre cut-off (µm)
    pub cutoff: f64,
    /// well depths
    #[serde(default)]
    pub wells: WellsConfig,
    /// radial functions
    pub domain_pair: Vec<DomainPairConfig>,
}

/// Built-in clay presets: (name, parameter-file text).
pub const CLAY_PRESETS: &[(&str, &str)] =
    &[("kaolinite-ph4", include_str!("../presets/kaolinite-ph4.toml")), ("kaolinite-ph8", include_str!("../presets/kaolinite-ph8.toml"))];

/// Replace `preset` / `parameters` by the explicit tables they hold.
pub(super) fn resolve_clay_source(i: &mut InteractionConfig, base_dir: &Path) -> Result<()> {
    let (text, origin) = if let Some(name) = &i.preset {
        let Some(text) = CLAY_PRESETS.iter().find(|(n, _)| n == name).map(|(_, t)| t.to_string()) else {
            let names: Vec<&str> = CLAY_PRESETS.iter().map(|(n, _)| *n).collect();
            return Err(Error::ConfigInvalid {
                path: "interaction".into(),
                problems: vec![ConfigProblem {
                    path: "interaction.preset".into(),
                    value: format!("\"{name}\""),
                    allowed: format!("must be one of {}", names.join(", ")),
                }],
            });
        };
        (text, format!("<preset {name}>"))
    } else if let Some(path) = &i.parameters {
        let full = if path.is_absolute() { path.clone() } else { base_dir.join(path) };
        (std::fs::read_to_string(&full).map_err(|e| Error::io(&full, e))?, full.display().to_string())
    } else {
        return Ok(());
    };
    let f: ClayParamFile =
        toml::from_str(&text).map_err(|e: toml::de::Error| Error::ConfigParse { path: origin.clone(), message: e.to_string() })?;
    // the parameter file records the gap it was calibrated for; using it with the other gap
    // would misplace edge-to-face contacts by 0.32 µm
    let tagged = f.calibration.as_ref().and_then(|c| c.get("gap")).and_then(|g| g.as_str()).map(str::to_string);
    let wanted = match i.gap.unwrap_or_default() {
        crate::interaction::clay::GapModel::BernePechukas => "berne-pechukas",
        crate::interaction::clay::GapModel::Exact => "exact",
    };
    if let Some(t) = tagged.filter(|t| t != wanted) {
        return Err(Error::ConfigInvalid {
            path: origin,
            problems: vec![ConfigProblem {
                path: "interaction.gap".into(),
                value: format!("\"{wanted}\""),
                allowed: format!("the parameters were calibrated for gap = \"{t}\"; use that gap or `claymd calibrate --gap {wanted}`"),
            }],
        });
    }
    i.source = Some(match &i.preset {
        Some(name) => format!("preset {name}"),
        None => origin.clone(),
    });
    i.preset = None;
    i.parameters = None;
    i.upsilon = Some(f.upsilon);
    i.mu = Some(f.mu);
    i.a_exp = Some(f.a_exp);
    i.cutoff = Some(f.cutoff);
    i.wells = Some(f.wells);
    i.domain_pair = f.domain_pair;
    Ok(())
}

/// Check the explicit clay tables (after presets and parameter files are resolved).
pub fn validate_clay_tables(i: &InteractionConfig) -> Vec<ConfigProblem> {
    let mut p = Problems(Vec::new());
    match i.upsilon {
        Some(u) => p.range("interaction.upsilon", u, 0.0, 100.0),
        None => p.push("interaction.upsilon", "(missing)", "required"),
    }
    match i.mu {
        Some(mu) if !(mu.is_finite() && mu > 0.0 && mu <= 100.0) => p.push("interaction.mu", mu, "must be in (0, 100]"),
        None => p.push("interaction.mu", "(missing)", "required"),
        _ => {}
    }
    match i.a_exp {
        Some(a) => p.range("interaction.A", a, 0.5, 100.0),
        None => p.push("interaction.A", "(missing)", "required (A ≥ ½ keeps the weight gradient finite edge-on)"),
    }
    match i.cutoff {
        Some(c) => p.positive("interaction.cutoff", c),
        None => p.push("interaction.cutoff", "(missing)", "required"),
    }
    let w = i.wells.clone().unwrap_or_default();
    for (name, v) in [("Si", w.si), ("Af", w.af), ("E", w.e)] {
        for (k, &e) in v.iter().enumerate() {
            p.positive(&format!("interaction.wells.{name}[{k}]"), e);
        }
    }
    if w.si != w.af {
        p.push(
            "interaction.wells.Af",
            format!("{:?}", w.af),
            format!("must equal interaction.wells.Si = {:?}: the face type switches as a platelet turns edge-on, and different wells would make U jump ([model: face weights](docs/model.md#face-weights))", w.si),
        );
    }
    let mut seen = Vec::new();
    for (n, d) in i.domain_pair.iter().enumerate() {
        let base = format!("interaction.domain_pair[{n}]");
        if seen.contains(&d.pair) {
            p.push(format!("{base}.pair"), format!("\"{}\"", d.pair.label()), "given twice");
        } else {
            seen.push(d.pair);
        }
        p.positive(&format!("{base}.sigma"), d.sigma);
        p.range(&format!("{base}.gamma_sb"), d.gamma_sb, 0.0, 1e6);
        p.range(&format!("{base}.h_th"), d.h_th, -10.0, 10.0);
        for (k, v) in [("c12", d.c12), ("c6", d.c6), ("c3", d.c3), ("a_q", d.a_q), ("b_q", d.b_q), ("c_q", d.c_q)] {
            if !v.is_finite() {
                p.push(format!("{base}.{k}"), v, "must be finite");
            }
        }
        if d.h_th + d.gamma_sb * d.sigma <= 0.0 {
            p.push(format!("{base}.h_th"), d.h_th, "h_th + γ_sb σ must be > 0 so that ϱ stays finite above the core");
        }
    }
    for dp in DomainPair::ALL {
        if !seen.contains(&dp) {
            p.push("interaction.domain_pair", format!("(no {})", dp.label()), "all six domain pairs are needed");
        }
    }
    p.0
}

/// A clay parameter file (TOML, the format of `[interaction] parameters = FILE` and of the
/// built-in presets) from a calibration: υ = 0, μ = 1, unit wells, A = 1 and the given
/// centre cut-off, as the calibration's reference configurations assume.
pub fn parameter_file(model: &DlvoModel, ph: f64, s: &CalibrationSettings, fits: &[PairFit], cutoff_um: f64, gap: &str) -> String {
    let mut meta = toml::Table::new();
    meta.insert(
        "command".into(),
        format!("claymd calibrate --ph {ph} --salt-mM {} --gap {gap}", model.electrolyte.concentration_molar * 1e3).into(),
    );
    meta.insert("ph".into(), ph.into());
    meta.insert("salt_mM".into(), (model.electrolyte.concentration_molar * 1e3).into());
    meta.insert("temperature_K".into(), model.electrolyte.temperature.into());
    meta.insert("epsilon_r".into(), model.electrolyte.epsilon_r.into());
    meta.insert("hamaker_J".into(), model.hamaker.into());
    meta.insert("sigma_born_nm".into(), (model.sigma_born * 1e9).into());
    meta.insert(
        "psi_mV".into(),
        toml::Value::Table({
            let mut t = toml::Table::new();
            t.insert("Si".into(), (model.psi.si * 1e3).into());
            t.insert("Af".into(), (model.psi.af * 1e3).into());
            t.insert("E".into(), (model.psi.e * 1e3).into());
            t
        }),
    );
    // the fit is the same function of the model's gap coordinate either way; the tag records
    // which gap the radial functions are meant for (BP h is offset by 0.32 µm in T contacts)
    meta.insert("gap".into(), gap.into());
    meta.insert("settings".into(), toml::Value::try_from(s).expect("settings serialise"));
    let file = ClayParamFile {
        calibration: Some(meta),
        upsilon: 0.0,
        mu: 1.0,
        a_exp: 1.0,
        cutoff: cutoff_um,
        wells: WellsConfig::default(),
        domain_pair: fits.iter().map(|f| DomainPairConfig::from_radial(f.pair, &f.params)).collect(),
    };
    format!(
        "# claymd clay parameters for kaolinite at pH {ph}, calibrated to DLVO (docs/model.md#calibration).\n# Regenerate with: claymd calibrate --ph {ph} --out DIR\n# Units: µm and 1e-15 J (a_q in 1e-15 J/µm², b_q in 1e-15 J/µm).\n{}",
        toml::to_string(&file).expect("parameter file serialises")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dlvo::calibrate::calibrate;

    #[test]
    fn shipped_presets_equal_what_calibrate_produces() {
        for (ph, name) in [(4.0, "kaolinite-ph4"), (8.0, "kaolinite-ph8")] {
            let model = DlvoModel::kaolinite(ph);
            let s = CalibrationSettings::default();
            let text = parameter_file(&model, ph, &s, &calibrate(&model, &s), 2.25, "berne-pechukas");
            let shipped = CLAY_PRESETS.iter().find(|(n, _)| *n == name).unwrap().1;
            assert!(text == shipped, "{name} differs from `claymd calibrate --ph {ph}`: regenerate it (see docs/clay.md)");
        }
    }
}

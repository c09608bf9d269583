//! `claymd dlvo` and `claymd calibrate`: DLVO curves of kaolinite and the fit of the clay
//! potential's radial functions.

use crate::plot::{self, Series, PALETTE};
use claymd::config::parameter_file;
use claymd::dlvo::calibrate::{calibrate, CalibrationSettings, CoreRule, FitRule};
use claymd::dlvo::surfaces::KAOLINITE_TABLE_MV;
use claymd::dlvo::{DlvoModel, DomainPair, EdlModel, Extrema, SurfacePotentials};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Electrolyte and surface options shared by both commands.
#[derive(clap::Args)]
pub struct DlvoArgs {
    /// pH (4 and 8 are tabulated; others interpolate linearly between them)
    #[arg(long)]
    ph: f64,
    /// 1:1 salt concentration in mM
    #[arg(long = "salt-mM", default_value_t = 1.0)]
    salt_mm: f64,
    /// silica-face potential in mV (overrides the kaolinite table)
    #[arg(long = "psi-si-mV")]
    psi_si: Option<f64>,
    /// alumina-face potential in mV
    #[arg(long = "psi-af-mV")]
    psi_af: Option<f64>,
    /// edge potential in mV
    #[arg(long = "psi-e-mV")]
    psi_e: Option<f64>,
    /// double-layer model
    #[arg(long, value_enum, default_value_t = Edl::Lsa)]
    edl: Edl,
    /// output folder
    #[arg(long, default_value = ".")]
    out: PathBuf,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Edl {
    /// linear superposition
    Lsa,
    /// constant potential
    ConstantPotential,
}

impl DlvoArgs {
    fn model(&self) -> Result<DlvoModel, claymd::Error> {
        let bad = |m: String| claymd::Error::Argument(m);
        if !(self.ph.is_finite() && (0.0..=14.0).contains(&self.ph)) {
            return Err(bad(format!("--ph {}: must be in [0, 14]", self.ph)));
        }
        // the built-in table spans its first and last pH; beyond them it would only repeat an end
        let (lo, hi) = (KAOLINITE_TABLE_MV[0].0, KAOLINITE_TABLE_MV[KAOLINITE_TABLE_MV.len() - 1].0);
        let explicit = self.psi_si.is_some() && self.psi_af.is_some() && self.psi_e.is_some();
        if !(lo..=hi).contains(&self.ph) && !explicit {
            return Err(bad(format!(
                "--ph {}: the built-in kaolinite surface potentials cover pH {lo}–{hi} (linear in pH between); \
                 outside that range give all three of --psi-si-mV, --psi-af-mV and --psi-e-mV",
                self.ph
            )));
        }
        if !(self.salt_mm.is_finite() && self.salt_mm > 0.0 && self.salt_mm <= 5000.0) {
            return Err(bad(format!("--salt-mM {}: must be in (0, 5000]", self.salt_mm)));
        }
        let mut m = DlvoModel::kaolinite(self.ph);
        m.electrolyte.concentration_molar = self.salt_mm * 1e-3;
        let t = SurfacePotentials::kaolinite(self.ph);
        m.psi = SurfacePotentials {
            si: self.psi_si.map_or(t.si, |v| v * 1e-3),
            af: self.psi_af.map_or(t.af, |v| v * 1e-3),
            e: self.psi_e.map_or(t.e, |v| v * 1e-3),
        };
        m.edl = match self.edl {
            Edl::Lsa => EdlModel::LinearSuperposition,
            Edl::ConstantPotential => EdlModel::ConstantPotential,
        };
        Ok(m)
    }
}

fn ex(e: &Option<claymd::dlvo::energy::Extremum>) -> String {
    e.map_or("none".to_string(), |x| format!("{:>10.3e} @ {:>7.3} nm", x.value, x.h * 1e9))
}

fn print_table(model: &DlvoModel, rows: &[(DomainPair, Extrema)]) {
    println!(
        "kaolinite DLVO: pH-table ψ_Si {:.1} mV, ψ_Af {:.1} mV, ψ_E {:.1} mV; {} mM; Debye length {:.3} nm; U in kT",
        model.psi.si * 1e3,
        model.psi.af * 1e3,
        model.psi.e * 1e3,
        model.electrolyte.concentration_molar * 1e3,
        model.electrolyte.debye_length() * 1e9
    );
    println!("{:<6} {:<28} {:<28} {:<28}", "pair", "primary minimum", "barrier", "secondary minimum");
    for (p, e) in rows {
        println!("{:<6} {:<28} {:<28} {:<28}", p.label(), ex(&e.primary), ex(&e.barrier), ex(&e.secondary));
    }
}

fn write(path: &Path, text: &str) -> Result<(), claymd::Error> {
    claymd::io::write_atomic(path, text.as_bytes())
}

fn fmt(x: f64) -> String {
    let mut s = String::new();
    claymd::io::fmt_f64(x, &mut s);
    s
}

/// `claymd dlvo`.
pub fn dlvo(a: DlvoArgs) -> Result<ExitCode, claymd::Error> {
    let m = a.model()?;
    std::fs::create_dir_all(&a.out).map_err(|e| claymd::Error::io(&a.out, e))?;
    let kt = m.electrolyte.kt();
    let n = 241;
    let hs: Vec<f64> = (0..n).map(|k| 0.3 * 1000f64.powf(k as f64 / (n - 1) as f64)).collect();
    let mut csv = String::from("h_nm");
    for p in DomainPair::ALL {
        csv.push(',');
        csv.push_str(p.label());
    }
    csv.push('\n');
    for &h in &hs {
        csv.push_str(&fmt(h));
        for p in DomainPair::ALL {
            csv.push(',');
            csv.push_str(&fmt(m.pair_energy(p, h * 1e-9) / kt));
        }
        csv.push('\n');
    }
    let stem = format!("dlvo_ph{}", a.ph);
    write(&a.out.join(format!("{stem}.csv")), &csv)?;
    let series: Vec<Series> = DomainPair::ALL
        .iter()
        .enumerate()
        .map(|(k, &p)| Series {
            label: format!(
                "{} ({})",
                p.label(),
                match claymd::dlvo::Geometry::of(p) {
                    claymd::dlvo::Geometry::FaceFace => "FF",
                    claymd::dlvo::Geometry::EdgeFace => "EF",
                    claymd::dlvo::Geometry::EdgeEdge => "EE",
                }
            ),
            points: hs.iter().map(|&h| (h, m.pair_energy(p, h * 1e-9) / kt)).collect(),
            color: PALETTE[k],
            dashed: false,
        })
        .collect();
    let title = format!("Kaolinite DLVO pair energies, pH {}, {} mM 1:1 salt", a.ph, a.salt_mm);
    plot::symlog_png(
        &a.out.join(format!("{stem}.png")),
        &title,
        "surface gap h [nm]",
        "U / kT (symmetric log)",
        &series,
        (0.3, 300.0),
        1.0,
    )
    .map_err(claymd::Error::Unsupported)?;
    let rows: Vec<(DomainPair, Extrema)> = DomainPair::ALL.iter().map(|&p| (p, m.extrema(p))).collect();
    print_table(&m, &rows);
    eprintln!("wrote {0}/{stem}.csv and {0}/{stem}.png", a.out.display());
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `claymd calibrate`.
#[derive(clap::Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    dlvo: DlvoArgs,
    /// gap definition the parameters are for: berne-pechukas (the paper's) or exact
    #[arg(long, default_value = "berne-pechukas")]
    gap: String,
    /// fit rule above the core
    #[arg(long, value_enum, default_value_t = Rule::BarrierMatched)]
    rule: Rule,
    /// core rule: curvature (C¹ + DLVO primary-minimum stiffness, the presets' rule), vertex (C¹ + vertex at --h-v-nm) or depth (C¹ + DLVO primary-minimum depth)
    #[arg(long, value_enum, default_value_t = Core::Curvature)]
    core: Core,
    /// start of the core and of the fitted range (nm)
    #[arg(long = "h-th-nm", default_value_t = 0.5)]
    h_th_nm: f64,
    /// vertex of the core parabola (nm; --core vertex)
    #[arg(long = "h-v-nm", default_value_t = 0.357)]
    h_v_nm: f64,
    /// centre cut-off written into the parameter file (µm; gap cut-off = this − 2 µm)
    #[arg(long = "cutoff", default_value_t = 2.25)]
    cutoff: f64,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Rule {
    /// barrier height and position matched exactly, δ by least squares
    BarrierMatched,
    /// plain weighted least squares (docs/model.md#calibration)
    LeastSquares,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Core {
    /// C¹ + vertex
    Vertex,
    /// C¹ + depth
    Depth,
    /// C¹ + the stiffness of the DLVO primary minimum
    Curvature,
}

/// `claymd calibrate`.
pub fn calibrate_cmd(a: CalibrateArgs) -> Result<ExitCode, claymd::Error> {
    if a.gap != "berne-pechukas" && a.gap != "exact" {
        return Err(claymd::Error::Argument(format!("--gap {}: must be berne-pechukas or exact", a.gap)));
    }
    if !(a.h_th_nm > a.h_v_nm && a.h_th_nm > 0.0 && a.h_th_nm < 30.0) {
        return Err(claymd::Error::Argument(format!("--h-th-nm {} must be in (h_v, 30) nm (h_v = {})", a.h_th_nm, a.h_v_nm)));
    }
    let m = a.dlvo.model()?;
    let s = CalibrationSettings {
        h_th_nm: a.h_th_nm,
        core: match a.core {
            Core::Vertex => CoreRule::Vertex { h_v_nm: a.h_v_nm },
            Core::Depth => CoreRule::Depth,
            Core::Curvature => CoreRule::Curvature,
        },
        fit: match a.rule {
            Rule::BarrierMatched => FitRule::BarrierMatched,
            Rule::LeastSquares => FitRule::LeastSquares,
        },
        ..Default::default()
    };
    let out = &a.dlvo.out;
    std::fs::create_dir_all(out).map_err(|e| claymd::Error::io(out, e))?;
    let fits = calibrate(&m, &s);
    let ph = a.dlvo.ph;
    write(&out.join(format!("kaolinite-ph{ph}.toml")), &parameter_file(&m, ph, &s, &fits, a.cutoff, &a.gap))?;
    let mut csv = String::from(
        "pair,gamma_sb,sigma,c12,c6,c3,h_th,a_q,b_q,c_q,barrier_fit_kT,barrier_target_kT,barrier_fit_nm,barrier_target_nm,well_fit_kT,core_stiffness_N_per_m\n",
    );
    let opt = |e: Option<claymd::dlvo::energy::Extremum>, f: fn(&claymd::dlvo::energy::Extremum) -> f64| {
        e.as_ref().map_or(String::new(), |x| fmt(f(x)))
    };
    for f in &fits {
        let p = f.params;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            f.pair.label(),
            fmt(p.gamma_sb),
            fmt(p.sigma),
            fmt(p.c12),
            fmt(p.c6),
            fmt(p.c3),
            fmt(p.h_th),
            fmt(p.a_q),
            fmt(p.b_q),
            fmt(p.c_q),
            opt(f.fit.barrier, |x| x.value),
            opt(f.target.barrier, |x| x.value),
            opt(f.fit.barrier, |x| x.h * 1e9),
            opt(f.target.barrier, |x| x.h * 1e9),
            fmt(f.well_kt),
            fmt(p.core_stiffness_n_per_m()),
        ));
    }
    write(&out.join(format!("calibration_ph{ph}.csv")), &csv)?;
    // figure: fit against target, one panel per pair
    plot::init_font();
    let kt = m.electrolyte.kt();
    let per_kt = claymd::units::ENERGY_J / kt;
    let png = out.join(format!("calibration_ph{ph}.png"));
    {
        use plotters::prelude::*;
        let tmp = png.with_extension("tmp.png");
        let root = BitMapBackend::new(&tmp, (1500, 950)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| claymd::Error::Unsupported(e.to_string()))?;
        let panels = root.split_evenly((2, 3));
        let n = 200;
        let hs: Vec<f64> = (0..n).map(|k| 0.3 * 1000f64.powf(k as f64 / (n - 1) as f64)).collect();
        for (panel, f) in panels.iter().zip(&fits) {
            let target = Series {
                label: "DLVO target".into(),
                points: hs.iter().map(|&h| (h, m.pair_energy(f.pair, h * 1e-9) / kt)).collect(),
                color: PALETTE[0],
                dashed: true,
            };
            let fit = Series {
                label: "fit".into(),
                points: hs.iter().map(|&h| (h, f.params.eval(h * 1e-3).0 * per_kt)).collect(),
                color: PALETTE[3],
                dashed: false,
            };
            plot::symlog_chart(panel, &format!("pH {ph} {}", f.pair.label()), "h [nm]", "U / kT", &[target, fit], (0.3, 300.0), 1.0)
                .map_err(claymd::Error::Unsupported)?;
        }
        root.present().map_err(|e| claymd::Error::Unsupported(e.to_string()))?;
        drop(root);
        std::fs::rename(&tmp, &png).map_err(|e| claymd::Error::io(&png, e))?;
    }
    println!(
        "{:<6} {:>10} {:>12} {:>12} {:>20} {:>20} {:>12} {:>12}",
        "pair", "gamma_sb", "C6", "C3", "barrier fit [kT@nm]", "target [kT@nm]", "well [kT]", "k_core N/m"
    );
    for f in &fits {
        let b = |e: Option<claymd::dlvo::energy::Extremum>| e.map_or("none".into(), |x| format!("{:.3e}@{:.2}", x.value, x.h * 1e9));
        println!(
            "{:<6} {:>10.4} {:>12.5e} {:>12.5e} {:>20} {:>20} {:>12.3e} {:>12.3e}",
            f.pair.label(),
            f.params.gamma_sb,
            f.params.c6,
            f.params.c3,
            b(f.fit.barrier),
            b(f.target.barrier),
            f.well_kt,
            f.params.core_stiffness_n_per_m()
        );
    }
    eprintln!("wrote {0}/kaolinite-ph{ph}.toml, {0}/calibration_ph{ph}.csv, {0}/calibration_ph{ph}.png", out.display());
    Ok(ExitCode::SUCCESS)
}

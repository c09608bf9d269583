//! One validation pass over a parsed configuration that reports every problem with its key
//! path, value and allowed range. Checks that need the particle types (type indices, ids, the
//! gap cut-off of each type pair) are made when the plan is built (`plan.rs`).

use super::*;
use crate::error::ConfigProblem;
use crate::io::dump::DumpColumn;
use crate::protocol::prepare::Orientation;

pub(super) struct Problems(pub(super) Vec<ConfigProblem>);

impl Problems {
    pub(super) fn push(&mut self, path: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) {
        self.0.push(ConfigProblem { path: path.into(), value: value.to_string(), allowed: allowed.into() });
    }
    pub(super) fn positive(&mut self, path: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(path, v, "must be a finite number > 0");
        }
    }
    pub(super) fn range(&mut self, path: &str, v: f64, lo: f64, hi: f64) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.push(path, v, format!("must be in [{lo}, {hi}]"));
        }
    }
}

fn validate_gay_berne(i: &InteractionConfig, p: &mut Problems) {
    for (key, v) in [("gamma", i.gamma), ("upsilon", i.upsilon), ("mu", i.mu), ("cutoff", i.cutoff)] {
        if v.is_none() {
            p.push(format!("interaction.{key}"), "(missing)", "required for kind = \"gay-berne\"");
        }
    }
    let clay_only = [
        ("preset", i.preset.is_some()),
        ("parameters", i.parameters.is_some()),
        ("A", i.a_exp.is_some()),
        ("wells", i.wells.is_some()),
        ("domain_pair", !i.domain_pair.is_empty()),
        ("forces", i.forces.is_some()),
        ("gap", i.gap.is_some()),
        ("weights", i.weights.is_some()),
        ("h_assoc", i.h_assoc.is_some()),
    ];
    for (key, given) in clay_only {
        if given {
            p.push(format!("interaction.{key}"), "(given)", "only for kind = \"clay\"");
        }
    }
    if let Some(g) = i.gamma {
        p.range("interaction.gamma", g, 0.0, 100.0);
    }
    if let Some(u) = i.upsilon {
        p.range("interaction.upsilon", u, 0.0, 100.0);
    }
    if let Some(mu) = i.mu {
        if !(mu.is_finite() && mu > 0.0 && mu <= 100.0) {
            p.push("interaction.mu", mu, "must be in (0, 100]");
        }
    }
    if let Some(c) = i.cutoff {
        p.positive("interaction.cutoff", c);
    }
    if i.coeff.is_empty() {
        p.push("interaction.coeff", "[]", "give at least one [[interaction.coeff]] table (LAMMPS pair_coeff)");
    }
    for (n, cf) in i.coeff.iter().enumerate() {
        let base = format!("interaction.coeff[{n}]");
        for (k, &t) in cf.types.iter().enumerate() {
            if t == 0 {
                p.push(format!("{base}.types[{k}]"), t, "types count from 1");
            }
        }
        p.positive(&format!("{base}.epsilon"), cf.epsilon);
        p.positive(&format!("{base}.sigma"), cf.sigma);
        for (name, w) in [("well_i", cf.well_i), ("well_j", cf.well_j)] {
            for (k, &e) in w.iter().enumerate() {
                p.positive(&format!("{base}.{name}[{k}]"), e);
            }
        }
        for (m, other) in i.coeff.iter().enumerate().take(n) {
            let same = other.types == cf.types || (other.types[0] == cf.types[1] && other.types[1] == cf.types[0]);
            if same {
                p.push(format!("{base}.types"), format!("{:?}", cf.types), format!("duplicates interaction.coeff[{m}]"));
            }
        }
    }
    // per-type wells must agree across lines (LAMMPS would silently take the last)
    let mut wells: Vec<(u32, [f64; 3], String)> = Vec::new();
    for (n, cf) in i.coeff.iter().enumerate() {
        for (t, w, name) in [(cf.types[0], cf.well_i, "well_i"), (cf.types[1], cf.well_j, "well_j")] {
            let path = format!("interaction.coeff[{n}].{name}");
            match wells.iter().find(|(tt, _, _)| *tt == t) {
                Some((_, w0, p0)) if *w0 != w => {
                    p.push(path, format!("{w:?}"), format!("type {t} already has wells {w0:?} from {p0}; a type has one set of wells"))
                }
                Some(_) => {}
                None => wells.push((t, w, path)),
            }
        }
    }
}

fn validate_clay_keys(i: &InteractionConfig, p: &mut Problems) {
    if i.gamma.is_some() {
        p.push("interaction.gamma", "(given)", "only for kind = \"gay-berne\" (the clay potential has γ_sb per domain pair)");
    }
    if !i.coeff.is_empty() {
        p.push("interaction.coeff", "(given)", "only for kind = \"gay-berne\"; the clay potential takes [[interaction.domain_pair]]");
    }
    let explicit =
        i.upsilon.is_some() || i.mu.is_some() || i.a_exp.is_some() || i.cutoff.is_some() || i.wells.is_some() || !i.domain_pair.is_empty();
    match (&i.preset, &i.parameters, explicit) {
        (Some(_), Some(_), _) => {
            p.push("interaction.parameters", "(given with preset)", "give one of preset, parameters or explicit tables")
        }
        (Some(_), None, true) | (None, Some(_), true) => p.push(
            "interaction",
            "(preset or parameters with explicit upsilon/mu/A/cutoff/wells/domain_pair)",
            "give one of preset, parameters or explicit tables",
        ),
        (None, None, false) => p.push(
            "interaction.preset",
            "(missing)",
            "give preset = \"kaolinite-ph4\" | \"kaolinite-ph8\", parameters = FILE, or explicit tables",
        ),
        _ => {}
    }
    if let Some(name) = &i.preset {
        if !CLAY_PRESETS.iter().any(|(n, _)| n == name) {
            p.push(
                "interaction.preset",
                format!("\"{name}\""),
                format!("must be one of {}", CLAY_PRESETS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")),
            );
        }
    }
    if let Some(h) = i.h_assoc {
        p.range("interaction.h_assoc", h, 0.0, 10.0);
    }
    use crate::interaction::clay::{ForceModel, WeightModel};
    if i.forces == Some(ForceModel::Reference) && i.weights == Some(WeightModel::ClosestPoint) {
        p.push(
            "interaction.weights",
            "\"closest-point\"",
            "needs forces = \"exact\": the reference force model is the reference code's, for centre-line weights",
        );
    }
}

/// The ranges of a `[friction]` table (top level or a stage's override at `path`). Type
/// indices against the particle types are checked with the plan.
fn validate_friction(f: &FrictionConfig, path: &str, p: &mut Problems) {
    let law = |p: &mut Problems, base: &str, mu: Option<f64>, h_f: Option<f64>, k_t: Option<f64>, g: Option<f64>| {
        if let Some(mu) = mu {
            p.range(&format!("{base}.mu"), mu, 0.0, 100.0);
        }
        if let Some(h) = h_f {
            if !(h.is_finite() && h > 0.0 && h <= 10.0) {
                p.push(format!("{base}.h_f"), h, "must be in (0, 10] µm (0.2 = 200 nm)");
            }
        }
        if let Some(k) = k_t {
            p.positive(&format!("{base}.k_t"), k);
        }
        if let Some(g) = g {
            p.range(&format!("{base}.gamma_t"), g, 0.0, 1e12);
        }
    };
    law(p, path, Some(f.mu), Some(f.h_f), Some(f.k_t), Some(f.gamma_t));
    for (n, fp) in f.pair.iter().enumerate() {
        let base = format!("{path}.pair[{n}]");
        for (k, &t) in fp.types.iter().enumerate() {
            if t == 0 {
                p.push(format!("{base}.types[{k}]"), t, "types count from 1");
            }
        }
        law(p, &base, fp.mu, fp.h_f, fp.k_t, fp.gamma_t);
    }
}

/// Check every value of a parsed configuration; returns all problems found.
pub fn validate(c: &Config) -> Vec<ConfigProblem> {
    let mut p = Problems(Vec::new());
    let s = &c.system;
    match (&s.data, &s.lattice) {
        (None, None) if c.stage.first().is_some_and(|s| s.from.is_some()) => {}
        (None, None) => p.push("system", "(neither)", "give `data` (a LAMMPS data file) or `[system.lattice]`"),
        (Some(_), Some(_)) => p.push("system", "(both)", "give either `data` or `[system.lattice]`, not both"),
        _ => {}
    }
    if let Some(l) = &s.lattice {
        for (k, &n) in l.n.iter().enumerate() {
            if !(1..=1000).contains(&n) {
                p.push(format!("system.lattice.n[{k}]"), n, "must be in [1, 1000]");
            }
        }
        p.positive("system.lattice.spacing", l.spacing);
        for (k, &d) in l.diameters.iter().enumerate() {
            p.positive(&format!("system.lattice.diameters[{k}]"), d);
        }
        p.positive("system.lattice.density", l.density);
        let dmax = l.diameters.iter().cloned().fold(0.0, f64::max);
        if l.spacing.is_finite() && l.spacing > 0.0 && l.spacing <= dmax && l.orientation == Orientation::Random {
            p.push(
                "system.lattice.spacing",
                l.spacing,
                format!("must exceed the largest diameter {dmax} µm so randomly oriented particles cannot overlap"),
            );
        }
    }
    if let Some(v) = &s.velocity {
        p.range("system.velocity.temperature", v.temperature, 0.0, 1e6);
    }
    let i = &c.interaction;
    match i.kind {
        InteractionKind::GayBerne => validate_gay_berne(i, &mut p),
        InteractionKind::Clay => validate_clay_keys(i, &mut p),
    }
    if let Some(f) = &c.friction {
        if c.interaction.kind != InteractionKind::Clay {
            p.push("friction", "(given)", "friction needs the surface gap of kind = \"clay\"");
        }
        validate_friction(f, "friction", &mut p);
    }
    for (n, st) in c.stage.iter().enumerate() {
        let base = format!("stage[{n}]");
        match st.kind {
            StageKind::Prepare => {
                if n > 0 {
                    p.push(format!("{base}.kind"), "\"prepare\"", "only the first stage can prepare the sample");
                }
                if let Some(v) = st.p_kpa {
                    p.push(format!("{base}.p_kpa"), v, "a prepare stage has no stress target (p_kpa belongs to an isotropic stage)");
                }
                if !(st.targets_kpa.is_empty() && st.log_steps.is_empty()) {
                    p.push(
                        format!("{base}.targets_kpa"),
                        "(given)",
                        "a prepare stage has no stress targets (they belong to an oedometer stage)",
                    );
                }
            }
            StageKind::Isotropic => {
                match st.p_kpa {
                    Some(v) if v.is_finite() && v > 0.0 => {}
                    v => p.push(format!("{base}.p_kpa"), format!("{v:?}"), "an isotropic stage needs p_kpa > 0"),
                }
                if !(st.targets_kpa.is_empty() && st.log_steps.is_empty()) {
                    p.push(
                        format!("{base}.targets_kpa"),
                        "(given)",
                        "an isotropic stage has the one target p_kpa (targets_kpa and log_steps belong to an oedometer stage)",
                    );
                }
            }
            StageKind::Oedometer => {
                if let Some(v) = st.p_kpa {
                    p.push(format!("{base}.p_kpa"), v, "an oedometer stage's targets are σ'v (targets_kpa or log_steps), not p_kpa");
                }
                if st.targets_kpa.is_empty() && st.log_steps.is_empty() {
                    p.push(format!("{base}.targets_kpa"), "[]", "an oedometer stage needs targets (targets_kpa or log_steps)");
                }
                for (k, seg) in st.log_steps.iter().enumerate() {
                    let [a, b, n] = *seg;
                    if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0 && a != b) {
                        p.push(format!("{base}.log_steps[{k}]"), format!("{seg:?}"), "from and to must be > 0 kPa and differ");
                    }
                    if !(n.is_finite() && (1.0..=1000.0).contains(&n) && n.fract() == 0.0) {
                        p.push(format!("{base}.log_steps[{k}][2]"), n, "per_decade must be a whole number in [1, 1000]");
                    }
                }
                for (k, v) in st.targets_kpa.iter().enumerate() {
                    if !(v.is_finite() && *v > 0.0) {
                        p.push(format!("{base}.targets_kpa[{k}]"), v, "must be > 0 kPa");
                    }
                }
            }
        }
        if st.servo.is_some() && st.kind != StageKind::Isotropic {
            p.push(format!("{base}.servo"), "(given)", "only for kind = \"isotropic\" (an oedometer servoes σ_zz alone)");
        }
        if !(st.tolerance.is_finite() && st.tolerance > 0.0 && st.tolerance < 1.0) {
            p.push(format!("{base}.tolerance"), st.tolerance, "must be in (0, 1)");
        }
        if let Window::Steps(w) = st.window {
            if w == 0 || st.max_steps < w {
                p.push(format!("{base}.window"), w, "must be ≥ 1 and ≤ max_steps, or \"auto\"");
            }
        }
        if st.max_steps == 0 {
            p.push(format!("{base}.max_steps"), st.max_steps, "must be ≥ 1");
        }
        for (key, v) in [("force_ratio", st.force_ratio), ("torque_ratio", st.torque_ratio), ("ke_ratio", st.ke_ratio)] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                p.push(format!("{base}.{key}"), v, "must be in [0, 1) (0: off)");
            }
        }
        if !(st.creep.is_finite() && (0.0..=1.0).contains(&st.creep)) {
            p.push(format!("{base}.creep"), st.creep, "must be in [0, 1] (a change of e; 0: off)");
        }
        if !(st.strain_increment.is_finite() && st.strain_increment > 0.0 && st.strain_increment <= 0.1) {
            p.push(format!("{base}.strain_increment"), st.strain_increment, "must be in (0, 0.1]");
        }
        if st.overshoot != 0.0 {
            if !(st.overshoot.is_finite() && st.overshoot > 1.0 + st.tolerance && st.overshoot <= 10.0) {
                p.push(format!("{base}.overshoot"), st.overshoot, "must be 0 (off) or in (1 + tolerance, 10]");
            }
            if st.relax != RelaxMethod::Fire {
                p.push(format!("{base}.overshoot"), st.overshoot, "only a relax = \"fire\" stage takes strain increments");
            }
        }
        if st.relax_iterations == 0 {
            p.push(format!("{base}.relax_iterations"), st.relax_iterations, "must be ≥ 1");
        }
        if st.relax.is_fire() {
            let name = if st.relax == RelaxMethod::Fire { "\"fire\"" } else { "\"fire-box\"" };
            if !c.motion.is_empty() {
                p.push(format!("{base}.relax"), name, "FIRE relaxation does not support prescribed motion ([[motion]])");
            }
            if st.force_ratio == 0.0 && st.torque_ratio == 0.0 {
                p.push(
                    format!("{base}.force_ratio"),
                    0,
                    "a \"fire\" stage needs force_ratio or torque_ratio > 0 (when a relaxation is done)",
                );
            }
        }
        if let (Some(pc), false) = (st.preconditioner, st.relax.is_fire()) {
            p.push(
                format!("{base}.preconditioner"),
                format!("{pc:?}").to_lowercase(),
                "only a relax = \"fire\" or \"fire-box\" stage relaxes by FIRE",
            );
        }
        if let Some(i) = st.inertial_number {
            if !(i.is_finite() && i > 0.0 && i <= 1.0) {
                p.push(format!("{base}.inertial_number"), i, "must be in (0, 1]");
            }
        }
        if st.hold > 0 && (st.relax.is_fire() || st.kind == StageKind::Prepare) {
            p.push(format!("{base}.hold"), st.hold, "only the targets of a relax = \"dynamics\" stage are held (0: no hold)");
        }
        if st.from.is_some() && st.kind != StageKind::Prepare {
            p.push(format!("{base}.from"), "(given)", "only a prepare stage takes its sample from another run");
        }
        if let Some(f) = &st.friction {
            if c.interaction.kind != InteractionKind::Clay {
                p.push(format!("{base}.friction"), "(given)", "friction needs kind = \"clay\"");
            }
            validate_friction(f, &format!("{base}.friction"), &mut p);
        }
    }
    let f = &c.fire;
    p.range("fire.dt_max", f.dt_max, 1.0, 1e4);
    p.range("fire.dt_min", f.dt_min, 1e-6, 1.0);
    if f.dt_min > f.dt_max {
        p.push("fire.dt_min", f.dt_min, "must be ≤ fire.dt_max");
    }
    p.range("fire.f_inc", f.f_inc, 1.0, 2.0);
    if !(f.f_dec > 0.0 && f.f_dec < 1.0) {
        p.push("fire.f_dec", f.f_dec, "must be in (0, 1)");
    }
    if !(f.alpha0 > 0.0 && f.alpha0 < 1.0) {
        p.push("fire.alpha0", f.alpha0, "must be in (0, 1)");
    }
    if !(f.f_alpha > 0.0 && f.f_alpha <= 1.0) {
        p.push("fire.f_alpha", f.f_alpha, "must be in (0, 1]");
    }
    if f.max_uphill == 0 {
        p.push("fire.max_uphill", f.max_uphill, "must be ≥ 1");
    }
    if !(f.dmax > 0.0 && f.dmax <= 1.0) {
        p.push("fire.dmax", f.dmax, "must be in (0, 1] µm");
    }
    p.range("fire.box_mass", f.box_mass, 1e-6, 1e6);
    if !(1..=1_000_000).contains(&f.precondition_every) {
        p.push("fire.precondition_every", f.precondition_every, "must be in [1, 1000000] iterations");
    }
    if !c.stage.is_empty() && c.control.is_none() {
        p.push("control", "(missing)", "stages need [control] for the servo settings (mode and target come from each stage)");
    }
    if let Some(k) = &c.control {
        if !(k.target_kpa.is_finite() && k.target_kpa > 0.0 && k.target_kpa <= 1e7) {
            p.push("control.target_kpa", k.target_kpa, "must be in (0, 1e7] kPa");
        }
        if !(k.inertial_number.is_finite() && k.inertial_number > 0.0 && k.inertial_number <= 1.0) {
            p.push("control.inertial_number", k.inertial_number, "must be in (0, 1]");
        }
        if !(k.viscous_number.is_finite() && k.viscous_number > 0.0 && k.viscous_number <= 10.0) {
            p.push("control.viscous_number", k.viscous_number, "must be in (0, 10]");
        }
        if !(k.max_strain_per_step.is_finite() && k.max_strain_per_step > 0.0 && k.max_strain_per_step <= 0.01) {
            p.push("control.max_strain_per_step", k.max_strain_per_step, "must be in (0, 0.01]");
        }
        p.positive("control.stress_floor_kpa", k.stress_floor_kpa);
        if !(k.proportional_band.is_finite() && k.proportional_band > 0.0 && k.proportional_band <= 10.0) {
            p.push("control.proportional_band", k.proportional_band, "must be in (0, 10]");
        }
    }
    for (n, m) in c.motion.iter().enumerate() {
        if m.ids.is_empty() {
            p.push(format!("motion[{n}].ids"), "[]", "give at least one particle id");
        }
        for (k, comp) in m.prescribe.iter().enumerate() {
            if !["x", "y", "z"].contains(&comp.as_str()) {
                p.push(format!("motion[{n}].prescribe[{k}]"), format!("\"{comp}\""), "must be \"x\", \"y\" or \"z\"");
            }
        }
        for (k, seg) in m.segment.iter().enumerate() {
            p.positive(&format!("motion[{n}].segment[{k}].duration"), seg.duration);
            for (a, v) in seg.velocity.iter().enumerate() {
                if !v.is_finite() {
                    p.push(format!("motion[{n}].segment[{k}].velocity[{a}]"), v, "must be finite");
                }
            }
        }
        for (a, v) in m.add_force.iter().enumerate() {
            if !v.is_finite() {
                p.push(format!("motion[{n}].add_force[{a}]"), v, "must be finite");
            }
        }
    }
    if let Some(t) = &c.output.trace {
        if c.friction.is_none() {
            p.push("output.trace", "(given)", "traces a frictional contact: needs [friction]");
        }
        if t.every == 0 {
            p.push("output.trace.every", 0, "must be ≥ 1");
        }
        if t.file.is_empty() || t.file.contains('/') {
            p.push("output.trace.file", format!("\"{}\"", t.file), "a plain file name in the output folder");
        }
    }
    let dt = c.integrator.timestep;
    if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
        p.push("integrator.timestep", dt, "must be in (0, 1] µs");
    }
    let t = &c.thermostat;
    if t.kind == ThermostatKind::Langevin {
        p.range("thermostat.temperature", t.temperature, 0.0, 1e6);
        p.positive("thermostat.damp_trans", t.damp_trans);
        p.positive("thermostat.damp_rot", t.damp_rot);
    }
    if t.kind == ThermostatKind::Local && !(t.coefficient.is_finite() && (0.0..1.0).contains(&t.coefficient)) {
        p.push("thermostat.coefficient", t.coefficient, "must be in [0, 1)");
    }
    if !(c.neighbor.skin.is_finite() && c.neighbor.skin >= 0.0 && c.neighbor.skin <= 10.0) {
        p.push("neighbor.skin", c.neighbor.skin, "must be in [0, 10] µm");
    }
    if c.run.threads > 1024 {
        p.push("run.threads", c.run.threads, "must be in [0, 1024] (0 = all cores)");
    }
    if c.output.thermo_every == 0 {
        p.push("output.thermo_every", 0, "must be ≥ 1");
    }
    if c.output.vtu.as_ref().is_some_and(|v| v.every == 0) {
        p.push("output.vtu.every", 0, "must be ≥ 1 (steps between frames; leave [output.vtu] out for none)");
    }
    if c.output.gsd.as_ref().is_some_and(|g| g.every == 0) {
        p.push("output.gsd.every", 0, "must be ≥ 1 (steps between frames; leave [output.gsd] out for none)");
    }
    if c.output.dump.columns.is_empty() {
        p.push("output.dump.columns", "[]", "give at least one column");
    }
    for (k, col) in c.output.dump.columns.iter().enumerate() {
        if DumpColumn::parse(col).is_none() {
            let all: Vec<&str> = DumpColumn::ALL.iter().map(|c| c.name()).collect();
            p.push(format!("output.dump.columns[{k}]"), format!("\"{col}\""), format!("must be one of {}", all.join(" ")));
        }
    }
    p.0
}

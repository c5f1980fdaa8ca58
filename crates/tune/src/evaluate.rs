//! One candidate's runs and the figures and constraints they give.
//!
//! A candidate (a loop with its parameter values, or the scenario's own
//! values) runs the tuning scenario five ways, each a variant of its
//! document:
//!
//! | run | what | gives |
//! |---|---|---|
//! | `free` | the true table lowered by `tune.free_table_drop_m`: the hand excites the loop in free space | `z_band_hz` (free), the TDC margin, the torque peak |
//! | `free_ideal` | the same with an ideal sensor and ideal encoders | the torque the sensing noise causes: τ(`free`) − τ(`free_ideal`) over the quiet second before the excitation, its mean removed, RMS per joint |
//! | `contact` | the table at `tune.contact_stiffness_n_m` | `z_band_hz` in contact |
//! | `stiff` | the table at `tune.stiffest_table_n_m`, no excitation | stable (no divergence, no contact loss, chatter < 0.1) and passive (`port_energy_min_j` ≥ −1 mJ) |
//! | `robust …` | `stiff` with each corner of the study's model error (`tune.payload_kg` × `tune.link_mass_scale`) | stability with the true arm heavier than the model (passivity is judged on `stiff` alone: an unmodelled payload's weight on the sensor stores energy in the impedance's spring, which a port energy counted from zero storage reads as active) |
//!
//! The objective is the band where the rendered impedance stays within
//! 1 dB / 10° of the target in both free space and contact: the smaller of
//! the two `z_band_hz` (NaN, where the figure is not trusted, counts as 0).

use implab_core::metrics::Metrics;
use implab_core::run::{self, RunResult};
use implab_scenario::overrides::set_key;
use implab_scenario::{InnerLoopKind, Scenario, TuneSection};

use crate::space;
use crate::TuneError;

/// Chatter below which a press on the stiffest table counts as quiet.
pub const CHATTER_MAX: f64 = 0.1;
/// Port energy above which a run counts as passive, J.
pub const PORT_ENERGY_MIN_J: f64 = -1e-3;
/// A torque at this fraction of its actuator limit counts as saturated.
pub const SATURATION_FRAC: f64 = 0.999;
/// The largest violation one constraint of one run adds.
pub const MAX_VIOLATION: f64 = 10.0;
/// How much stiffer than the target's stiffness DB-IC's rigid task axes must
/// be (`M·K2 ≥ ratio·K_d`).
pub const RIGID_STIFFNESS_RATIO: f64 = 10.0;
/// How long the presses on the stiffest table hold, s (they judge the
/// contact, not the excitation).
pub const STIFF_PRESS_S: f64 = 2.0;
/// The quiet window before the excitation starts, s: `[start − 1.05, start − 0.05)`.
pub const NOISE_WINDOW_S: (f64, f64) = (1.05, 0.05);

/// The tuning scenario's variants and what the candidates are judged by.
#[derive(Debug, Clone)]
pub struct Bench {
    /// The tuning scenario.
    pub scenario: Scenario,
    /// Its `[tune]` section.
    pub spec: TuneSection,
    /// The variants' documents by name, before a candidate's keys are set.
    pub variants: Vec<(String, toml::Table)>,
    /// The actuator limits, N·m, per joint.
    pub tau_max_nm: Vec<f64>,
    /// The diagonal of the controller's joint inertia at the working pose, kg·m².
    pub inertia_diag: Vec<f64>,
    /// The quiet window of the noise figure, s.
    pub noise_window_s: (f64, f64),
}

/// A candidate: a loop with its point in the unit cube (empty: the
/// scenario's own values for it, "shipped").
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The inner loop.
    pub kind: InnerLoopKind,
    /// The point of the unit cube (empty for the shipped values).
    pub u: Vec<f64>,
}

/// What a candidate's runs gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The candidate.
    pub candidate: Candidate,
    /// Its parameter values (empty for the shipped values).
    pub values: Vec<f64>,
    /// `z_band_hz` in free space, Hz (NaN: not trusted or not measured).
    pub band_free_hz: f64,
    /// `z_band_hz` in contact, Hz.
    pub band_contact_hz: f64,
    /// `z_mag_err_db_max` in free space, dB.
    pub mag_err_free_db: f64,
    /// `z_phase_err_deg_max` in free space, °.
    pub phase_err_free_deg: f64,
    /// The smallest TDC stability margin over the runs (NaN: not a TDC loop).
    pub tdc_margin: f64,
    /// The largest RMS joint torque the sensing noise causes, as a fraction
    /// of that joint's actuator limit.
    pub noise_frac: f64,
    /// The joint whose noise that is (0-based).
    pub noise_joint: usize,
    /// The largest |τ| over the runs as a fraction of its actuator limit.
    pub peak_frac: f64,
    /// Whether the press on the stiffest table (and its robust corners) was
    /// stable.
    pub stable: bool,
    /// Whether it was passive.
    pub passive: bool,
    /// The sum of the constraints' normalised violations (0: feasible).
    pub violation: f64,
    /// What failed, if anything (a run that diverged, a constraint missed).
    pub note: String,
}

impl Evaluation {
    /// The objective: the band both free space and contact hold, Hz.
    #[must_use]
    pub fn band_hz(&self) -> f64 {
        let z = |v: f64| if v.is_finite() { v } else { 0.0 };
        z(self.band_free_hz).min(z(self.band_contact_hz))
    }

    /// Whether every constraint holds.
    #[must_use]
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Whether `self` is better than `other`: feasible before infeasible;
    /// among infeasible the smaller violation; among feasible (or equally
    /// infeasible) the wider band, then the smaller free-space magnitude error.
    #[must_use]
    pub fn better_than(&self, other: &Evaluation) -> bool {
        match (self.feasible(), other.feasible()) {
            (true, false) => true,
            (false, true) => false,
            (false, false) if (self.violation - other.violation).abs() > 1e-9 => {
                self.violation < other.violation
            }
            // equally infeasible (e.g. a constraint no candidate meets): the
            // band decides, as among feasible ones
            (false, false) | (true, true) => {
                let (a, b) = (self.band_hz(), other.band_hz());
                if (a - b).abs() > 1e-9 {
                    a > b
                } else {
                    finite_or_inf(self.mag_err_free_db) < finite_or_inf(other.mag_err_free_db)
                }
            }
        }
    }
}

fn finite_or_inf(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::INFINITY
    }
}

impl Bench {
    /// The variants of `sc`, and the controller's inertia at the working
    /// pose: where the scenario's own loop holds the tool when the free-space
    /// excitation starts.
    ///
    /// # Errors
    /// A scenario without `[tune]`, a variant that does not validate, a scene
    /// that does not load, a working pose that cannot be found.
    pub fn new(sc: &Scenario) -> Result<Self, TuneError> {
        let spec = sc.raw.tune.clone().ok_or(TuneError::NoTuneSection)?;
        let ex = sc.raw.excitation.as_ref().ok_or(TuneError::NoTuneSection)?;
        let mut base = sc.doc.clone();
        // each loop's values are the candidate's, not an earlier tuning's
        base.remove("tuned");
        base.remove("sweep");
        base.remove("expect");
        base.remove("cases");
        base.remove("tune");
        let z = sc.raw.table.as_ref().map_or(0.0, |t| t.position_m[2]);
        let set = |doc: &mut toml::Table, key: &str, v: toml::Value| {
            set_key(doc, key, v).map_err(|m| TuneError::Variant(format!("`{key}`: {m}")))
        };
        let mut free = base.clone();
        // the plan keeps the table where it was: only the true one drops, so
        // the tool is held 10 mm below a surface that is not there
        if !free.contains_key("plan") {
            if let Some(t) = sc.raw.table.as_ref() {
                let arr = |v: &[f64]| {
                    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x)).collect())
                };
                let mut plan = toml::Table::new();
                plan.insert("table_position_m".into(), arr(&t.position_m));
                plan.insert("table_rpy_rad".into(), arr(&t.rpy_rad));
                free.insert("plan".into(), toml::Value::Table(plan));
            }
        }
        set(
            &mut free,
            "table.position_m[2]",
            toml::Value::Float(z - spec.free_table_drop_m),
        )?;
        let mut free_ideal = free.clone();
        set(
            &mut free_ideal,
            "sensor.preset",
            toml::Value::String("ideal".into()),
        )?;
        for key in ["sensor.bias", "sensor.drift_per_min", "sensor.quantisation"] {
            if let Some(s) = free_ideal
                .get_mut("sensor")
                .and_then(toml::Value::as_table_mut)
            {
                s.remove(key.trim_start_matches("sensor."));
            }
        }
        if let Some(r) = free_ideal
            .get_mut("robot")
            .and_then(toml::Value::as_table_mut)
        {
            for k in [
                "encoder_counts_per_turn",
                "encoder_noise_rad",
                "encoder_jitter_s",
                "encoder_velocity_lowpass_hz",
            ] {
                r.remove(k);
            }
        }
        let mut contact = base.clone();
        set(
            &mut contact,
            "table.stiffness_n_m",
            toml::Value::Float(spec.contact_stiffness_n_m),
        )?;
        let mut stiff = base.clone();
        stiff.remove("excitation");
        let section = sc.raw.task.section();
        set(
            &mut stiff,
            &format!("{section}.press_s"),
            toml::Value::Float(STIFF_PRESS_S),
        )?;
        set(
            &mut stiff,
            "table.stiffness_n_m",
            toml::Value::Float(spec.stiffest_table_n_m),
        )?;
        let mut variants = vec![
            ("free".to_string(), free),
            ("free_ideal".to_string(), free_ideal),
            ("contact".to_string(), contact),
            ("stiff".to_string(), stiff.clone()),
        ];
        let payloads = if spec.payload_kg.is_empty() {
            vec![0.0]
        } else {
            spec.payload_kg.clone()
        };
        let scales = if spec.link_mass_scale.is_empty() {
            vec![1.0]
        } else {
            spec.link_mass_scale.clone()
        };
        for &p in &payloads {
            for &s in &scales {
                if p == 0.0 && s == 1.0 {
                    continue;
                }
                let mut doc = stiff.clone();
                set(&mut doc, "world.payload_kg", toml::Value::Float(p))?;
                set(&mut doc, "world.link_mass_scale", toml::Value::Float(s))?;
                variants.push((format!("robust payload {p} kg, mass ×{s}"), doc));
            }
        }
        // every variant validates as it stands (a candidate's keys come later)
        for (name, doc) in &variants {
            sc.with_doc(doc.clone(), &format!("the tuning's `{name}` run"))?;
        }
        let world = run::World::load(sc)?;
        let tau_max_nm = world
            .scene
            .actuators
            .iter()
            .map(|&a| {
                let (lo, hi) = world.model.actuator_ctrlrange(a);
                lo.abs().min(hi.abs())
            })
            .collect();
        let mut bench = Bench {
            scenario: sc.clone(),
            spec,
            variants,
            tau_max_nm,
            inertia_diag: Vec::new(),
            noise_window_s: (ex.start_s - NOISE_WINDOW_S.0, ex.start_s - NOISE_WINDOW_S.1),
        };
        let free = bench
            .run("free", &bench.variants[0].1, &[])
            .map_err(TuneError::WorkingPose)?;
        let tr = &free.trace;
        let k = tr
            .t_s
            .iter()
            .position(|&t| t >= ex.start_s)
            .ok_or_else(|| TuneError::WorkingPose("the run ends before the excitation".into()))?;
        let m = run::nominal_inertia(sc, &tr.q_rad[k])?;
        bench.inertia_diag = (0..m.len()).map(|i| m[i][i]).collect();
        Ok(bench)
    }

    /// The keys a candidate sets over every variant.
    #[must_use]
    pub fn keys(&self, c: &Candidate) -> Vec<(String, toml::Value)> {
        let mut keys = vec![(
            "controller.inner".to_string(),
            toml::Value::String(c.kind.key().into()),
        )];
        if !c.u.is_empty() {
            let params = space::params(c.kind, self.spec.dbic_friction);
            keys.extend(space::keys(
                c.kind,
                &space::values(&params, &c.u),
                &self.inertia_diag,
            ));
        }
        keys
    }

    /// Runs a candidate's variants and judges them. A run that cannot be
    /// built, or crashes, makes the candidate infeasible (its note says why);
    /// it does not stop the tuning.
    #[must_use]
    pub fn evaluate(&self, c: &Candidate) -> Evaluation {
        let values = if c.u.is_empty() {
            Vec::new()
        } else {
            space::values(&space::params(c.kind, self.spec.dbic_friction), &c.u)
        };
        let mut ev = Evaluation {
            candidate: c.clone(),
            values,
            band_free_hz: f64::NAN,
            band_contact_hz: f64::NAN,
            mag_err_free_db: f64::NAN,
            phase_err_free_deg: f64::NAN,
            tdc_margin: f64::NAN,
            noise_frac: f64::NAN,
            noise_joint: 0,
            peak_frac: 0.0,
            stable: true,
            passive: true,
            violation: 0.0,
            note: String::new(),
        };
        let keys = self.keys(c);
        let mut free: Option<RunResult> = None;
        for (name, doc) in &self.variants {
            let result = match self.run(name, doc, &keys) {
                Ok(r) => r,
                Err(why) => {
                    ev.fail(MAX_VIOLATION, &format!("{name}: {why}"));
                    return ev;
                }
            };
            self.judge(name, &result, &mut ev);
            match name.as_str() {
                "free" => free = Some(result),
                "free_ideal" => {
                    if let Some(f) = &free {
                        self.noise(f, &result, &mut ev);
                    }
                }
                _ => {}
            }
        }
        self.rigid_axes(c, &mut ev);
        if ev.noise_frac > self.spec.torque_noise_max_frac {
            let j = ev.noise_joint;
            ev.fail(
                ev.noise_frac / self.spec.torque_noise_max_frac - 1.0,
                &format!(
                    "torque noise on joint {} is {:.3} % of its limit (at most {:.3} %)",
                    j + 1,
                    100.0 * ev.noise_frac,
                    100.0 * self.spec.torque_noise_max_frac
                ),
            );
        }
        ev
    }

    /// One variant with the candidate's keys, run to its end.
    ///
    /// # Errors
    /// The variant does not validate, cannot run, or crashes (the message).
    pub fn run(
        &self,
        name: &str,
        doc: &toml::Table,
        keys: &[(String, toml::Value)],
    ) -> Result<RunResult, String> {
        let mut doc = doc.clone();
        for (k, v) in keys {
            set_key(&mut doc, k, v.clone()).map_err(|m| format!("`{k}`: {m}"))?;
        }
        let sc = self
            .scenario
            .with_doc(doc, &format!("the tuning's `{name}` run"))
            .map_err(|e| e.to_string())?;
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run::run(&sc)))
            .map_err(|p| format!("crashed: {}", panic_text(p.as_ref())))?
            .map_err(|e| e.to_string())
    }

    /// The figures and constraints a variant's run gives.
    fn judge(&self, name: &str, r: &RunResult, ev: &mut Evaluation) {
        let m: &Metrics = &r.metrics;
        if let Some((t, why)) = &r.divergence {
            ev.stable = false;
            ev.fail(
                MAX_VIOLATION,
                &format!("{name}: diverged at t = {t:.3} s: {why}"),
            );
        }
        let margin = m.tdc_stability_margin_min.value;
        if margin.is_finite() {
            ev.tdc_margin = if ev.tdc_margin.is_finite() {
                ev.tdc_margin.min(margin)
            } else {
                margin
            };
            if margin < 0.0 {
                ev.fail(
                    -10.0 * margin,
                    &format!("{name}: TDC stability margin {margin:.3} < 0"),
                );
            }
        }
        let peak = self.peak_frac(r);
        ev.peak_frac = ev.peak_frac.max(peak);
        if peak >= SATURATION_FRAC {
            ev.fail(
                1.0,
                &format!("{name}: a joint torque reached its actuator limit"),
            );
        }
        match name {
            "free" => {
                ev.band_free_hz = m.z_band_hz.value;
                ev.mag_err_free_db = m.z_mag_err_db_max.value;
                ev.phase_err_free_deg = m.z_phase_err_deg_max.value;
            }
            "contact" => ev.band_contact_hz = m.z_band_hz.value,
            "free_ideal" => {}
            _ => self.judge_press(name, m, ev),
        }
    }

    /// Stability and passivity of a press without excitation.
    // `!(x <= limit)`: a NaN figure fails the constraint too
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn judge_press(&self, name: &str, m: &Metrics, ev: &mut Evaluation) {
        let loss = m.contact_loss_frac.value;
        let chatter = m.contact_chatter.value;
        let energy = m.port_energy_min_j.value;
        // NaN figures (no contact at all) count as not quiet
        let quiet = loss == 0.0 && chatter < CHATTER_MAX;
        if !quiet {
            ev.stable = false;
            let v = 10.0 * finite_or(loss, 1.0)
                + (finite_or(chatter, 1.0) / CHATTER_MAX - 1.0).max(0.0);
            ev.fail(
                v.max(0.1),
                &format!(
                    "{name}: not a quiet press (contact loss {loss:.3}, chatter {chatter:.3})"
                ),
            );
        }
        // With the model error, an unmodelled payload hangs its weight on
        // the sensor: a constant force whose work goes into the impedance's
        // spring (about ½F²/K_d = 0.19 J for 2 kg on 1000 N/m; −0.173 J measured for every
        // candidate). `port_energy_min_j` counts from zero storage, so it is
        // no passivity test there; the corners judge stability only.
        let passive = energy >= PORT_ENERGY_MIN_J;
        if name == "stiff" && !passive {
            ev.passive = false;
            ev.fail(
                ((PORT_ENERGY_MIN_J - finite_or(energy, -1.0)) / -PORT_ENERGY_MIN_J).max(0.1),
                &format!("{name}: not passive (port energy {energy:.3e} J)"),
            );
        }
    }

    /// DB-IC's rigid task axes are an impedance of their own (`ë + K1·ė +
    /// K2·e = F/M` with the target's mass M): their stiffness `M·K2` must be
    /// at least [`RIGID_STIFFNESS_RATIO`] times the target's stiffness, so a
    /// wipe's friction (μ·F = 3 N at 10 N) moves them by at most a tenth of
    /// what it would move a compliant axis. The position-based loops hold
    /// their rigid axes with the inner loop's gains (orders of magnitude
    /// stiffer), so the constraint is DB-IC's alone.
    fn rigid_axes(&self, c: &Candidate, ev: &mut Evaluation) {
        if c.kind != InnerLoopKind::Dbic {
            return;
        }
        let imp = &self.scenario.raw.impedance;
        let k_d = (0..3)
            .filter(|&i| imp.active[i])
            .map(|i| imp.stiffness_n_m[i])
            .fold(0.0, f64::max);
        let k2 = |i: usize| {
            if ev.values.is_empty() {
                self.scenario.raw.dbic.k2[i]
            } else {
                ev.values[0] * ev.values[0]
            }
        };
        let weakest = (0..3)
            .filter(|&i| !imp.active[i])
            .map(|i| (i, imp.mass_kg[i] * k2(i)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, k)) = weakest {
            if k_d > 0.0 && k < RIGID_STIFFNESS_RATIO * k_d {
                ev.fail(
                    RIGID_STIFFNESS_RATIO * k_d / k - 1.0,
                    &format!(
                        "rigid axis {} holds {k:.0} N/m (M·K2), less than {RIGID_STIFFNESS_RATIO}·K_d = {:.0} N/m",
                        ["x", "y", "z"][i],
                        RIGID_STIFFNESS_RATIO * k_d
                    ),
                );
            }
        }
    }

    /// The largest |τ| of a run over its actuator limit.
    fn peak_frac(&self, r: &RunResult) -> f64 {
        r.trace
            .tau_nm
            .iter()
            .flat_map(|row| row.iter().zip(&self.tau_max_nm).map(|(t, m)| t.abs() / m))
            .fold(0.0, f64::max)
    }

    /// The torque the sensing noise causes: the difference of the two free
    /// runs' torques over the quiet window, its mean removed, RMS per joint,
    /// over each joint's limit.
    // `!(x <= limit)`: a NaN figure fails the constraint too
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn noise(&self, noisy: &RunResult, ideal: &RunResult, ev: &mut Evaluation) {
        let (lo, hi) = self.noise_window_s;
        let n = self.tau_max_nm.len();
        let rows: Vec<Vec<f64>> = noisy
            .trace
            .t_s
            .iter()
            .zip(noisy.trace.tau_nm.iter().zip(ideal.trace.tau_nm.iter()))
            .filter(|(t, _)| (lo..hi).contains(*t))
            .map(|(_, (a, b))| a.iter().zip(b).map(|(x, y)| x - y).collect())
            .collect();
        if rows.len() < 10 {
            ev.fail(
                1.0,
                "the quiet window before the excitation holds too few ticks",
            );
            return;
        }
        let k = rows.len() as f64;
        for j in 0..n {
            let mean = rows.iter().map(|r| r[j]).sum::<f64>() / k;
            let rms = (rows.iter().map(|r| (r[j] - mean).powi(2)).sum::<f64>() / k).sqrt();
            let frac = rms / self.tau_max_nm[j];
            // a NaN (no figure yet, or none computable) gives way, and is kept
            if ev.noise_frac.is_nan() || frac.is_nan() || frac > ev.noise_frac {
                ev.noise_frac = frac;
                ev.noise_joint = j;
            }
        }
    }
}

impl Evaluation {
    /// Adds a violation `amount` (at most [`MAX_VIOLATION`], so that one
    /// wild figure of a diverged run does not outweigh every other) and its
    /// reason.
    fn fail(&mut self, amount: f64, why: &str) {
        self.violation += amount.min(MAX_VIOLATION);
        if !self.note.is_empty() {
            self.note.push_str("; ");
        }
        self.note.push_str(why);
    }
}

fn finite_or(v: f64, or: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        or
    }
}

/// The text of a panic's payload.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<implab_mujoco::handlers::MjFatal>()
        .map(ToString::to_string)
        .or_else(|| p.downcast_ref::<String>().cloned())
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panic".into())
}

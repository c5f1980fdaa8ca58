//! One point of the map: the baseline run and the pulsed run, and what they say.

use std::time::Instant;

use implab_core::run::{self, InnerLoopFactory, OuterLoopFactory, RunOptions, World};
use implab_core::zwidth::response::{self, PulseResponse, Verdict};
use implab_core::zwidth::{PASSIVE_ENERGY_MIN_J, STABLE_CHATTER_MAX, STABLE_CONTACT_LOSS_MAX};
use implab_mujoco::Model;

use super::{Map, ZwidthError};

/// What one point (panel, K_d, B_d) showed.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The line (panel and K_d) it belongs to.
    pub line: usize,
    /// Target damping along the normal, N·s/m.
    pub b_d: f64,
    /// Every pulse's response decays.
    pub stable: bool,
    /// The baseline's `port_energy_min_j` ≥ −1e-3 J (`None`: it diverged, or NaN).
    pub passive: Option<bool>,
    /// The baseline kept contact (`contact_loss_frac` < 0.01, `contact_chatter` < 0.05).
    pub contact_kept: bool,
    /// The response to each pulse.
    pub pulses: Vec<PulseResponse>,
    /// The baseline's `contact_loss_frac`.
    pub contact_loss_frac: f64,
    /// The baseline's `contact_chatter`.
    pub contact_chatter: f64,
    /// The baseline's `port_energy_min_j`, J.
    pub port_energy_min_j: f64,
    /// A run diverged or failed.
    pub diverged: bool,
    /// Why (empty when neither did).
    pub reason: String,
    /// Wall time of both runs, s.
    pub wall_s: f64,
}

impl Point {
    /// The predicates of [`super::PREDICATES`]: stable, passive (unknown: not).
    #[must_use]
    pub fn predicates(&self) -> Vec<bool> {
        vec![self.stable, self.passive == Some(true)]
    }
}

/// One run of a point's scenario with copies of the loop factories.
fn one_run<I, O>(
    sc: &implab_scenario::Scenario,
    model: &Model,
    loops: (&I, &O),
) -> Result<run::RunResult, String>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let (mut inner, mut outer) = (loops.0.clone(), loops.1.clone());
    let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let world = World::build(sc, model)?;
        run::run_in_with_loops(
            sc,
            world,
            &RunOptions::default(),
            None,
            &mut inner,
            &mut outer,
        )
    }));
    match attempt {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(crate::chain_text(&e)),
        Err(panic) => Err(format!("crashed: {}", crate::panic_message(panic.as_ref()))),
    }
}

/// Evaluates the point `b_d` of line `line`: the baseline run (no pulses) and the
/// pulsed run, from the scene model `model`.
///
/// # Errors
/// A point whose scenario cannot be built (the map checked every panel, so this is
/// only a key the tuning cannot set at this K_d or B_d).
pub fn evaluate<I, O>(
    map: &Map,
    line: usize,
    b_d: f64,
    model: &Model,
    loops: (&I, &O),
) -> Result<Point, ZwidthError>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let (panel, k_d) = map.line(line);
    let base_sc = map.scenario(panel, k_d, b_d, false)?;
    let pulsed_sc = map.scenario(panel, k_d, b_d, true)?;
    let start = Instant::now();
    let base = one_run(&base_sc, model, loops);
    let pulsed = one_run(&pulsed_sc, model, loops);
    let wall_s = start.elapsed().as_secs_f64();
    let raw = &pulsed_sc.raw;
    let section = raw
        .perturbation
        .as_ref()
        .expect("the map requires [perturbation]");
    let (base, pulsed) = match (base, pulsed) {
        (Ok(b), Ok(p)) => (b, p),
        (Err(e), _) | (_, Err(e)) => {
            return Ok(failed(line, b_d, section.at_s.len(), e, wall_s));
        }
    };
    let plan_s = implab_core::run::duration_s(&pulsed_sc);
    let p = section
        .build(
            raw.sim.control_period_s,
            plan_s,
            pulsed.metrics_config.task_rot,
        )
        .map_err(|(k, m)| implab_scenario::key_error(&pulsed_sc.path, &pulsed_sc.text, &k, m))?;
    let pulses = response::responses(
        &base.trace,
        &pulsed.trace,
        &p,
        press_force(&pulsed_sc, &base.trace, &p),
    );
    let m = &base.metrics;
    let diverged = base.divergence.is_some() || pulsed.divergence.is_some();
    let reason = [&base.divergence, &pulsed.divergence]
        .iter()
        .zip(["baseline", "pulsed"])
        .filter_map(|(d, which)| {
            d.as_ref()
                .map(|(t, why)| format!("{which} run: t = {t:.4} s: {why}"))
        })
        .collect::<Vec<_>>()
        .join("; ");
    let energy = m.port_energy_min_j.value;
    Ok(Point {
        line,
        b_d,
        stable: pulses.iter().all(|r| r.verdict.stable()),
        passive: (base.divergence.is_none() && !energy.is_nan())
            .then_some(energy >= PASSIVE_ENERGY_MIN_J),
        contact_kept: base.divergence.is_none()
            && m.contact_loss_frac.value < STABLE_CONTACT_LOSS_MAX
            && m.contact_chatter.value < STABLE_CHATTER_MAX,
        pulses,
        contact_loss_frac: m.contact_loss_frac.value,
        contact_chatter: m.contact_chatter.value,
        port_energy_min_j: energy,
        diverged,
        reason,
        wall_s,
    })
}

/// The static normal force the target impedance presses with at the first contact
/// pulse, N: `K_d·k_e/(K_d + k_e)·depth`, the depth of the desired point below the true
/// table's surface along its normal (the metrics contract's oracle); `None` without a
/// table or a contact pulse.
fn press_force(
    sc: &implab_scenario::Scenario,
    base: &implab_core::record::Trace,
    p: &implab_scenario::plan::perturbation::Perturbation,
) -> Option<f64> {
    let table = sc.raw.table.as_ref()?;
    let k_d = sc.raw.impedance.stiffness_n_m[2];
    let k_e = table.stiffness_n_m;
    let [r, pch, y] = table.rpy_rad;
    let normal = nalgebra::Rotation3::from_euler_angles(r, pch, y) * nalgebra::Vector3::z();
    let surface = nalgebra::Vector3::from(table.position_m);
    let t0 = *p.at_s.iter().find(|&&t| {
        let k = base.t_s.partition_point(|&ti| ti < t - 1e-12);
        base.planned_contact.get(k).copied().unwrap_or(false)
    })?;
    let k = base.t_s.partition_point(|&ti| ti < t0 - 1e-12);
    let depth = normal.dot(&(surface - base.p_d_m.get(k)?));
    (depth > 0.0).then(|| k_d * k_e / (k_d + k_e) * depth)
}

/// The point of a run that could not be run or crashed: unstable, passivity unknown.
fn failed(line: usize, b_d: f64, pulses: usize, why: String, wall_s: f64) -> Point {
    Point {
        line,
        b_d,
        stable: false,
        passive: None,
        contact_kept: false,
        pulses: (0..pulses)
            .map(|_| PulseResponse {
                verdict: Verdict::Diverged,
                ..PulseResponse::diverged(f64::NAN, false)
            })
            .collect(),
        contact_loss_frac: f64::NAN,
        contact_chatter: f64::NAN,
        port_energy_min_j: f64::NAN,
        diverged: true,
        reason: format!("failed: {why}"),
        wall_s,
    }
}

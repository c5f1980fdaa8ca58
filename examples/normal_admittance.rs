//! Your outer loop, run by implab without forking it: a first-order
//! admittance along the contact normal, over the scenario's own inner loop.
//!
//! ```text
//! cargo run --release --example normal_admittance -- run scenarios/press_and_hold.toml
//! cargo run --release --example normal_admittance -- sweep scenarios/study_table_uncertainty.toml --jobs 2
//! ```
//!
//! implab builds the world, the plan, the sensor and the inner loop
//! (`controller.inner`) from the scenario; this file brings only the outer
//! loop: an [`implab::OuterLoop`] that turns the desired motion x_d, the task
//! frame and the measured interaction wrench into the reference x_r. The loop
//! is called `normal_admittance` (a scenario that names no outer loop runs
//! it; `controller.outer = "normal_admittance"` names it, and it then takes
//! `controller.f_des_n` as its desired force), and its gains are the section
//! `[normal_admittance]` (`k_n_m`, `b_n_s_m`).

use implab::prelude::*;
use serde::{Deserialize, Serialize};

/// A massless admittance on the task frame's z (the planned contact's
/// outward normal), rigid on every other axis:
///
/// ```text
/// B ė + K e = F_z + F_des,      x_r = x_d − e·ẑ_task
/// ```
///
/// with `e = (x_d − x_r)·ẑ_task` (m; negative while pressing: x_r above x_d), `F_z`
/// (N) the measured interaction force on ẑ_task (pressing down on a table:
/// `F_z < 0`) and `F_des` (N, pressing positive) the desired normal force.
/// Over one period L, with F held, it is integrated exactly:
/// `e ← e·a + (1 − a)·(F_z + F_des)/K`, `a = exp(−K L / B)`. In contact
/// with a surface of stiffness k_e that x_d enters by `depth` (and an inner
/// loop that tracks x_r), the steady force is that of the two springs in
/// series: `|F| = K·k_e/(K + k_e)·depth + k_e/(K + k_e)·F_des`.
///
/// A lesson it teaches: massless, the law yields only at the rate F/B, so an
/// x_d that enters a stiff table at speed is followed into it before the
/// reference retreats (on `press_and_hold` with an ideal sensor the contact
/// peaks at 554 N before holding 19.6 N, where the built-in impedance's
/// M_d lets x_r give way at once).
pub struct NormalAdmittance {
    /// Stiffness K, N/m.
    k_n_m: f64,
    /// Damping B, N·s/m.
    b_n_s_m: f64,
    /// The decay over one period, exp(−K L / B).
    a: f64,
    /// The offset e, m.
    e_m: f64,
}

impl NormalAdmittance {
    /// The law with stiffness `k_n_m` (N/m) and damping `b_n_s_m` (N·s/m),
    /// both > 0, at period `period_s` (s), at rest.
    ///
    /// # Errors
    /// A stiffness, damping or period that is not finite and > 0.
    pub fn new(k_n_m: f64, b_n_s_m: f64, period_s: f64) -> Result<Self, RunError> {
        for (what, v) in [("K", k_n_m), ("B", b_n_s_m), ("the period", period_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RunError::user(format!(
                    "normal admittance: {what} = {v} must be finite and > 0"
                )));
            }
        }
        Ok(NormalAdmittance {
            k_n_m,
            b_n_s_m,
            a: (-k_n_m * period_s / b_n_s_m).exp(),
            e_m: 0.0,
        })
    }
}

impl OuterLoop for NormalAdmittance {
    fn update(&mut self, input: &OuterInput) -> CartesianState {
        let z = input.task_frame * Vector3::z();
        // the offset and its rate before this tick's force moves it (x_r of
        // this tick answers the force measured so far, as the built-in does)
        let e = self.e_m;
        let e_dot = (input.f_int_base.fixed_rows::<3>(0).dot(&z) + input.f_des_n - self.k_n_m * e)
            / self.b_n_s_m;
        let mut x_r = input.desired;
        x_r.pose.translation.vector -= z * e;
        // E = e·ẑ: Ė = ė·ẑ + ω×E while the frame turns; Ë of a massless law is
        // left out (ë = −K ė / B at constant force: a term of order K/B · v)
        let mut v = z * e_dot;
        if let Some(w) = &input.task_frame_omega_rad_s {
            v += w.cross(&(z * e));
        }
        for i in 0..3 {
            x_r.twist[i] -= v[i];
        }
        let f = input.f_int_base.fixed_rows::<3>(0).dot(&z) + input.f_des_n;
        self.e_m = e * self.a + (1.0 - self.a) * f / self.k_n_m;
        x_r
    }

    fn reset(&mut self) {
        self.e_m = 0.0;
    }

    fn name(&self) -> &'static str {
        "normal_admittance"
    }
}

/// The law's gains, the scenario's `[normal_admittance]` section (the
/// scenario's `[impedance]` stays the target its metrics judge against).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// Stiffness K, N/m.
    pub k_n_m: f64,
    /// Damping B, N·s/m.
    pub b_n_s_m: f64,
}

impl LoopSettings for Gains {
    const SECTION: &'static str = "normal_admittance";

    fn validate(&self) -> Result<(), (String, String)> {
        for (key, v) in [("k_n_m", self.k_n_m), ("b_n_s_m", self.b_n_s_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err((key.into(), format!("must be finite and > 0, got {v}")));
            }
        }
        Ok(())
    }
}

impl Default for Gains {
    /// K = 2000 N/m; B = 2·10⁴ N·s/m: on a table of k_e = 1e5 N/m the loop
    /// through the table crosses over at k_e/B = 5 rad/s, a quarter of the
    /// inner loop's 20 rad/s (TDC's), which leaves it a phase margin of about
    /// 60° (at 10 rad/s, B = 10⁴, it rings); in free space the offset has no
    /// force to follow.
    fn default() -> Self {
        Gains {
            k_n_m: 2000.0,
            b_n_s_m: 2.0e4,
        }
    }
}

/// The factory implab calls once per run, with the gains of the run's
/// `[normal_admittance]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Factory;

impl OuterLoopFactory for Factory {
    fn name(&self) -> &str {
        "normal_admittance"
    }

    fn settings(&self) -> Option<SettingsSection> {
        Some(SettingsSection::of::<Gains>())
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError> {
        let g: Gains = ctx.settings()?;
        Ok(Box::new(NormalAdmittance::new(
            g.k_n_m,
            g.b_n_s_m,
            ctx.period_s,
        )?))
    }
}

/// implab's whole command line with this outer loop over the scenario's inner one.
#[cfg(not(test))]
fn main() -> std::process::ExitCode {
    implab::cli::main_with(Builtin, Factory)
}

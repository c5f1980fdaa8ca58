//! Your controller, run by implab without forking it: a Cartesian PD with the
//! URDF's gravity torque as the inner loop, under the scenario's outer loop.
//!
//! ```text
//! cargo run --release --example cartesian_pd -- run scenarios/press_and_wipe.toml [--out DIR]
//! cargo run --release --example cartesian_pd -- sweep scenarios/study_table_uncertainty.toml
//! cargo run --release --example cartesian_pd -- check scenarios/press_and_wipe.toml
//! ```
//!
//! implab builds the world, the plan, the sensor and the outer impedance loop
//! from the scenario; this file brings only the inner loop: an
//! [`implab::InnerLoop`] that turns the reference x_r, the encoders and the
//! measured interaction wrench into joint torques. The loop is called
//! `cartesian_pd`: a scenario that names no inner loop runs it, one may name
//! it (`controller.inner = "cartesian_pd"`, also in a sweep against the
//! built-in loops: `values = ["cartesian_pd", "tdc"]`), and its gains are a
//! section of their own, `[cartesian_pd]`, that a sweep may vary
//! (`key = "cartesian_pd.kp[2]"`).

use implab::prelude::*;
use serde::{Deserialize, Serialize};

/// τ = J_tᵀ(K_p·e + K_d·(v_r − J_t·q̇) + F_int) + g(q) on the robot's task rows
/// (J_t: the task Jacobian, the rows of the Jacobian the scenario's
/// `robot.task_axes` pick and, on a redundant arm, the posture rows of
/// `robot.posture_joints`; as many as the arm has joints): a task-space PD on
/// the reference pose, the measured interaction wrench fed forward (so the PD
/// tracks x_r instead of yielding to the contact), and the nominal model's
/// gravity torque. Works for any joint count `N`.
pub struct CartesianPd<const N: usize> {
    /// The task rows (Cartesian 0–5: x, y, z, rx, ry, rz, base frame; posture rows).
    rows: TaskRows<N>,
    /// Stiffness per task row: N/m (translations), N·m/rad (rotations).
    kp: SVector<f64, N>,
    /// Damping per task row: N·s/m, N·m·s/rad.
    kd: SVector<f64, N>,
    /// The controller's model (from the URDF) for the gravity torque.
    model: NominalModel<N>,
}

/// The loop's section of a scenario, `[cartesian_pd]`: its gains, every key
/// with a default.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// Stiffness per Cartesian axis (x, y, z: N/m; rx, ry, rz: N·m/rad).
    pub kp: [f64; 6],
    /// Damping per Cartesian axis (N·s/m; N·m·s/rad).
    pub kd: [f64; 6],
    /// Stiffness of a posture row, N·m/rad.
    pub posture_kp: f64,
    /// Damping of a posture row, N·m·s/rad.
    pub posture_kd: f64,
}

impl Default for Gains {
    /// About 17 rad/s on the translations with ~10 kg apparent mass at the
    /// tool, 20 rad/s on the rotations.
    fn default() -> Self {
        Gains {
            kp: [3000.0, 3000.0, 3000.0, 300.0, 300.0, 300.0],
            kd: [300.0, 300.0, 300.0, 25.0, 25.0, 25.0],
            posture_kp: 300.0,
            posture_kd: 25.0,
        }
    }
}

impl LoopSettings for Gains {
    const SECTION: &'static str = "cartesian_pd";

    fn validate(&self) -> Result<(), (String, String)> {
        let all = self
            .kp
            .iter()
            .chain(&self.kd)
            .chain([&self.posture_kp, &self.posture_kd]);
        match all.clone().position(|g| !(g.is_finite() && *g >= 0.0)) {
            None => Ok(()),
            Some(i) => {
                let key = match i {
                    0..=5 => format!("kp[{i}]"),
                    6..=11 => format!("kd[{}]", i - 6),
                    12 => "posture_kp".into(),
                    _ => "posture_kd".into(),
                };
                Err((key, "a gain is finite and ≥ 0".into()))
            }
        }
    }
}

impl<const N: usize> CartesianPd<N> {
    /// The loop with `gains` on the given task rows.
    #[must_use]
    pub fn new(chain: &Chain<N>, rows: TaskRows<N>, gains: &Gains) -> Self {
        CartesianPd {
            rows,
            kp: rows.pick(&gains.kp, gains.posture_kp),
            kd: rows.pick(&gains.kd, gains.posture_kd),
            model: NominalModel::from_chain(chain),
        }
    }
}

/// The factory implab calls once per run, for the scenario's joint count.
#[derive(Debug, Clone, Copy)]
pub struct Factory;

impl InnerLoopFactory for Factory {
    fn name(&self) -> &str {
        "cartesian_pd"
    }

    fn settings(&self) -> Option<SettingsSection> {
        Some(SettingsSection::of::<Gains>())
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        let gains: Gains = ctx.settings()?;
        Ok(Box::new(CartesianPd::new(ctx.chain, ctx.task_rows, &gains)))
    }
}

impl<const N: usize> InnerLoop<N> for CartesianPd<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let (x, j) = chain.fk_jacobian(&meas.q_rad);
        let j_t = self.rows.jacobian(&j);
        let e = self.rows.error(&target.x_r, &x, &meas.q_rad);
        let v = j_t * meas.qd_rad_s;
        let f = self.kp.component_mul(&e)
            + self.kd.component_mul(&(target.v_r - v))
            + self.rows.select(f_int_base);
        InnerOutput {
            tau_nm: j_t.transpose() * f + self.model.gravity(&meas.q_rad),
            e,
        }
    }

    fn reset(&mut self) {}

    fn name(&self) -> &'static str {
        "cartesian_pd"
    }
}

/// implab's whole command line with this inner loop under the scenario's outer one.
#[cfg(not(test))]
fn main() -> std::process::ExitCode {
    implab::cli::main_with(Factory, Builtin)
}

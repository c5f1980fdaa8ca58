//! The interface shared by all inner (position) loops, and its data types.
//!
//! An inner loop turns a task-space reference `x_r` (from the impedance
//! filter) and the robot's measurements into joint torques. Implementations:
//! TDC ([`crate::Tdc`]) and its PID form ([`crate::TdcPid`]); the joint-space
//! loops behind an inverse kinematics, [`crate::JointPid`] (with gravity
//! compensation), [`crate::JointPd`] and [`crate::FuzzyPd`]; and
//! [`crate::DbIc`], for which the target is the desired trajectory `x_d`
//! itself (it imposes the impedance through the model, no filter in front).

use nalgebra::{Isometry3, SVector, Vector6};

use crate::kinematics::{Chain, TipKinematics};
use crate::spatial::CartesianState;
use crate::task::TaskRows;

/// What the robot measures at one tick: joint positions and velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMeasurement<const N: usize> {
    /// Joint positions, base to tip (rad; m for prismatic joints).
    pub q_rad: SVector<f64, N>,
    /// Joint velocities (rad/s; m/s for prismatic joints).
    pub qd_rad_s: SVector<f64, N>,
}

/// The task-space reference an inner loop tracks, on the controller's task rows.
///
/// The controller forms the task error `e = x_r − x` with
/// [`TaskRows::error`]: the selected rows of
/// [`pose_err`](crate::spatial::pose_err)`(x_r, fk(q))`, i.e. position
/// difference (m) for rows 0–2 and rotation-vector error (rad) for rows 3–5,
/// and on a redundant arm's posture rows the joints' distance to their
/// posture (rad), whose reference velocity and acceleration are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskTarget<const N: usize> {
    /// Reference pose of the tool frame in the base frame (m). Only the
    /// components on the task rows are used.
    pub x_r: Isometry3<f64>,
    /// Reference velocity on the task rows: m/s (rows 0–2), rad/s (rows 3–5), base frame.
    pub v_r: SVector<f64, N>,
    /// Reference acceleration on the task rows: m/s², rad/s², base frame.
    pub a_r: SVector<f64, N>,
}

impl<const N: usize> TaskTarget<N> {
    /// The target from a full Cartesian reference state on the task rows
    /// `rows` (0 on posture rows).
    #[must_use]
    pub fn from_cartesian(state: &CartesianState, rows: &TaskRows<N>) -> Self {
        Self {
            x_r: state.pose,
            v_r: rows.select(&state.twist),
            a_r: rows.select(&state.accel),
        }
    }
}

/// What every inner loop returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerOutput<const N: usize> {
    /// Joint torque command (N·m; N for prismatic joints).
    pub tau_nm: SVector<f64, N>,
    /// Task error `x_r − x` on the task rows (m; rad).
    pub e: SVector<f64, N>,
}

/// A position-control inner loop of position-based impedance control.
///
/// Implementations are constructed once; `update` must not allocate.
pub trait InnerLoop<const N: usize> {
    /// One control tick.
    ///
    /// `f_int_base` is the measured interaction wrench `[force (N); moment
    /// (N·m)]` the robot exerts on the environment, base frame, moment about
    /// the tool point (see [`crate::spatial`]).
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N>;

    /// [`InnerLoop::update`] with the tool point's pose and Jacobian at
    /// `meas.q_rad` already computed by the caller: `tip` is
    /// [`Chain::tip_kinematics_and_frame`] of `chain` at `meas.q_rad` (the
    /// same figures bit for bit as [`Chain::fk_jacobian`]), so a loop that
    /// needs them reads them instead of running the chain again. The
    /// default ignores `tip` and is [`InnerLoop::update`].
    fn update_with_tip(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let _ = tip;
        self.update(chain, meas, target, f_int_base)
    }

    /// Forget all history (the next `update` is treated as the first tick).
    fn reset(&mut self);

    /// A short, stable name for logs (e.g. `"tdc"`).
    fn name(&self) -> &'static str;
}

//! Joint-space inner loops of position-based impedance control, and the
//! inverse kinematics that feeds them.
//!
//! A commercial robot controller closes its position loop per joint. The
//! impedance reference `x_r` (task space) is turned into a joint reference
//! by inverse kinematics, as in Fig. 2 of paper 001
//! (`x_d + E → inverse kinematics → joint PD`):
//!
//! ```text
//! x_r, ẋ_r ──► DlsIk: q_r = IK(x_r) (warm-started Newton/DLS), q̇_r = J(q_r)⁻¹ ẋ_r
//!          ──► joint law: τ = [g̃(q)] + Kp (q_r − q) + [Ki ∫(q_r − q)] + Kd (q̇_r − q̇)
//! ```
//!
//! - [`JointPid`]: the conventional PB-IC inner loop, joint PID with gravity
//!   compensation `g̃(q)` from a [`NominalModel`] — what a commercial
//!   controller offers, the baseline paper 000 says loses impedance accuracy
//!   under model error.
//! - [`JointPd`]: plain joint PD, eq. (7) of paper 001 (`τ = Kp e + Kd ė`),
//!   optional gravity compensation; the baseline of the fuzzy PD.
//! - [`FuzzyPd`](crate::FuzzyPd) (module [`crate::fuzzy_pd`]) uses the same IK.
//!
//! These loops ignore the measured interaction force (a position loop does
//! not see it). Each also accepts a joint reference directly
//! (`update_joint`), bypassing the IK.

use nalgebra::{SMatrix, SVector};

use crate::dynamics::NominalModel;
use crate::error::{check_non_negative, check_positive, ControlError};
use crate::kinematics::Chain;
use crate::task::TaskRows;
use crate::tdc::{invert_task_jacobian, DEFAULT_COND_MAX, DEFAULT_DLS_LAMBDA};
use crate::traits::{JointMeasurement, TaskTarget};

/// The task-level half every joint-space loop shares: `update_task` (the IK
/// of the task target, then `update_joint`) and the [`InnerLoop`](crate::InnerLoop)
/// implementation (`reset` is the type's own).
macro_rules! joint_space_loop {
    ($ty:ident, $name:literal) => {
        impl<const N: usize> $ty<N> {
            /// One tick from a task target through the IK.
            pub fn update_task(
                &mut self,
                chain: &$crate::Chain<N>,
                meas: &$crate::JointMeasurement<N>,
                target: &$crate::TaskTarget<N>,
            ) -> $crate::joint::JointLoopOutput<N> {
                let r = self.ik.reference(chain, target, meas);
                self.update_joint(meas, &r)
            }
        }

        impl<const N: usize> $crate::InnerLoop<N> for $ty<N> {
            fn update(
                &mut self,
                chain: &$crate::Chain<N>,
                meas: &$crate::JointMeasurement<N>,
                target: &$crate::TaskTarget<N>,
                _f_int_base: &nalgebra::Vector6<f64>,
            ) -> $crate::InnerOutput<N> {
                let o = self.update_task(chain, meas, target);
                $crate::InnerOutput {
                    tau_nm: o.tau_nm,
                    e: $crate::joint::task_error(chain, self.ik.rows(), meas, target),
                }
            }

            fn reset(&mut self) {
                $ty::reset(self);
            }

            fn name(&self) -> &'static str {
                $name
            }
        }
    };
}
pub(crate) use joint_space_loop;

/// Parameters of the damped-least-squares inverse kinematics [`DlsIk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkParams {
    /// Maximum Newton iterations per solve (≥ 1). Warm-started from the
    /// previous tick's solution, a 1 kHz reference needs 1–2.
    pub max_iters: usize,
    /// Convergence tolerance on the largest task-error component (m or rad).
    pub tol: f64,
    /// Condition-number estimate of the task Jacobian above which the damped
    /// inverse replaces `J⁻¹` (as in [`crate::TdcParams`]).
    pub cond_max: f64,
    /// Damping `λ` at a singularity (units of `J`'s entries).
    pub dls_lambda: f64,
    /// Largest joint step per iteration (rad; m), limits Newton overshoot far from the solution.
    pub max_step: f64,
}

impl Default for IkParams {
    /// 8 iterations, tolerance 1e-10, the TDC defaults for the singularity
    /// handling, 0.2 rad per iteration.
    fn default() -> Self {
        Self {
            max_iters: 8,
            tol: 1e-10,
            cond_max: DEFAULT_COND_MAX,
            dls_lambda: DEFAULT_DLS_LAMBDA,
            max_step: 0.2,
        }
    }
}

impl IkParams {
    /// Check: `max_iters ≥ 1`, `tol ≥ 0`, `cond_max ≥ 1`, `dls_lambda > 0`, `max_step > 0`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending field.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.max_iters == 0 {
            return Err(ControlError::invalid("ik.max_iters", 0.0, "must be >= 1"));
        }
        check_non_negative("ik.tol", self.tol)?;
        check_positive("ik.dls_lambda", self.dls_lambda)?;
        check_positive("ik.max_step", self.max_step)?;
        if !(self.cond_max.is_finite() && self.cond_max >= 1.0) {
            return Err(ControlError::invalid(
                "ik.cond_max",
                self.cond_max,
                "must be finite and >= 1",
            ));
        }
        Ok(())
    }
}

/// A joint-space reference, the input of the joint laws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReference<const N: usize> {
    /// Reference joint positions `q_r` (rad; m).
    pub q_rad: SVector<f64, N>,
    /// Reference joint velocities `q̇_r` (rad/s; m/s).
    pub qd_rad_s: SVector<f64, N>,
    /// Largest task-error component left by the IK (m or rad); 0 for a given reference.
    pub ik_residual: f64,
    /// IK iterations used this tick (0 for a given reference).
    pub ik_iterations: usize,
}

impl<const N: usize> JointReference<N> {
    /// A reference given directly in joint space (no IK).
    #[must_use]
    pub fn new(q_rad: SVector<f64, N>, qd_rad_s: SVector<f64, N>) -> Self {
        Self {
            q_rad,
            qd_rad_s,
            ik_residual: 0.0,
            ik_iterations: 0,
        }
    }
}

/// Warm-started Newton inverse kinematics with a damped least-squares step.
///
/// Solves `rows.error(x_r, fk(q), q) = 0` for `q` by
/// `q ← clamp(q + J⁻¹ e)` with the task Jacobian `J` ([`TaskRows::jacobian`]:
/// rows of the geometric Jacobian, unit rows for the posture rows of a
/// redundant arm, which the solution then holds at their posture), `J⁻¹` by LU or, near a singularity, the damped
/// inverse `Jᵀ(JJᵀ + λ²I)⁻¹` (same rule as TDC); each step limited to
/// `max_step` (∞-norm) and clamped to the URDF joint limits. The first solve
/// after construction or [`reset`](Self::reset) starts from the measured
/// joints, the second from the first solution, later ones from the last two
/// solutions extrapolated one step. Allocation-free.
#[derive(Debug, Clone)]
pub struct DlsIk<const N: usize> {
    params: IkParams,
    rows: TaskRows<N>,
    q_last: Option<SVector<f64, N>>,
    /// The solution before `q_last`: the warm start extrapolates the two.
    q_prev: Option<SVector<f64, N>>,
}

impl<const N: usize> DlsIk<N> {
    /// An IK on the task rows `rows` (distinct indices `< 6` of `[x, y, z, rx,
    /// ry, rz]`, or [`TaskRows`] with posture rows).
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters or rows.
    pub fn new(params: IkParams, rows: impl Into<TaskRows<N>>) -> Result<Self, ControlError> {
        let rows = rows.into();
        params.validate()?;
        rows.validate()?;
        Ok(Self {
            params,
            rows,
            q_last: None,
            q_prev: None,
        })
    }

    /// Parameters.
    #[must_use]
    pub fn params(&self) -> &IkParams {
        &self.params
    }

    /// Task rows.
    #[must_use]
    pub fn rows(&self) -> &TaskRows<N> {
        &self.rows
    }

    /// Forget the warm start.
    pub fn reset(&mut self) {
        self.q_last = None;
        self.q_prev = None;
    }

    /// Solve for the pose `target` (base frame) from `q_seed` (rad; m).
    /// Returns `(q, iterations, residual)` with the residual the largest
    /// task-error component (m or rad) at `q`. Does not touch the warm start.
    #[must_use]
    pub fn solve(
        &self,
        chain: &Chain<N>,
        target: &nalgebra::Isometry3<f64>,
        q_seed: &SVector<f64, N>,
    ) -> (SVector<f64, N>, usize, f64) {
        let (q, iters, res, _) = self.solve_with_jacobian(chain, target, q_seed);
        (q, iters, res)
    }

    /// [`DlsIk::solve`], with the task Jacobian at the solution (computed by
    /// its last convergence check, so not computed again).
    fn solve_with_jacobian(
        &self,
        chain: &Chain<N>,
        target: &nalgebra::Isometry3<f64>,
        q_seed: &SVector<f64, N>,
    ) -> (SVector<f64, N>, usize, f64, SMatrix<f64, N, N>) {
        let p = &self.params;
        let limits = chain.joint_limits();
        let mut q = *q_seed;
        let mut iters = 0;
        loop {
            let (x, j6) = chain.fk_jacobian(&q);
            let e = self.rows.error(target, &x, &q);
            let res = e.amax();
            let j = self.rows.jacobian(&j6);
            if res <= p.tol || iters >= p.max_iters {
                return (q, iters, res, j);
            }
            let (j_inv, _) = invert_task_jacobian(&j, p.cond_max, p.dls_lambda);
            let mut dq = j_inv * e;
            let m = dq.amax();
            if m > p.max_step {
                dq *= p.max_step / m;
            }
            q += dq;
            for (qi, l) in q.iter_mut().zip(limits.iter()) {
                *qi = qi.clamp(l.lower, l.upper);
            }
            iters += 1;
        }
    }

    /// The joint reference for a task target: `q_r` by [`solve`](Self::solve)
    /// (warm start: the last two solutions extrapolated one step, else the
    /// last, else `meas.q_rad`), `q̇_r = J(q_r)⁻¹ ẋ_r`.
    pub fn reference(
        &mut self,
        chain: &Chain<N>,
        target: &TaskTarget<N>,
        meas: &JointMeasurement<N>,
    ) -> JointReference<N> {
        // a reference that moves smoothly: the previous step repeated lands
        // nearer the solution than the previous solution (fewer iterations;
        // the same solution to the tolerance), within the joint limits
        let seed = match (self.q_last, self.q_prev) {
            (Some(a), Some(b)) => {
                let mut s = a * 2.0 - b;
                for (si, l) in s.iter_mut().zip(chain.joint_limits().iter()) {
                    *si = si.clamp(l.lower, l.upper);
                }
                s
            }
            (Some(a), None) => a,
            _ => meas.q_rad,
        };
        let (q, iters, res, j) = self.solve_with_jacobian(chain, &target.x_r, &seed);
        self.q_prev = self.q_last;
        self.q_last = Some(q);
        let (j_inv, _) = invert_task_jacobian(&j, self.params.cond_max, self.params.dls_lambda);
        JointReference {
            q_rad: q,
            qd_rad_s: j_inv * target.v_r,
            ik_residual: res,
            ik_iterations: iters,
        }
    }
}

/// Output of the joint-space loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLoopOutput<const N: usize> {
    /// Joint torque command (N·m; N).
    pub tau_nm: SVector<f64, N>,
    /// Joint position error `q_r − q` (rad; m).
    pub e_q: SVector<f64, N>,
    /// Joint velocity error `q̇_r − q̇` (rad/s; m/s).
    pub e_qd: SVector<f64, N>,
    /// Proportional gains used at this tick (N·m/rad; N/m).
    pub kp: SVector<f64, N>,
    /// Derivative gains used at this tick (N·m·s/rad; N·s/m).
    pub kd: SVector<f64, N>,
    /// The joint reference that was tracked.
    pub reference: JointReference<N>,
}

/// Task error `x_r − x` on the task rows at the measured joints (m; rad).
pub(crate) fn task_error<const N: usize>(
    chain: &Chain<N>,
    rows: &TaskRows<N>,
    meas: &JointMeasurement<N>,
    target: &TaskTarget<N>,
) -> SVector<f64, N> {
    rows.error(&target.x_r, &chain.fk(&meas.q_rad), &meas.q_rad)
}

fn check_gains<const N: usize>(name: &str, v: &SVector<f64, N>) -> Result<(), ControlError> {
    for i in 0..N {
        check_non_negative(format!("{name}[{i}]"), v[i])?;
    }
    Ok(())
}

/// Plain joint PD, eq. (7) of paper 001: `τ = Kp (q_r − q) + Kd (q̇_r − q̇)`,
/// plus `g̃(q)` if a gravity model is given. Diagonal gains.
#[derive(Debug, Clone)]
pub struct JointPd<const N: usize> {
    kp: SVector<f64, N>,
    kd: SVector<f64, N>,
    ik: DlsIk<N>,
    gravity: Option<NominalModel<N>>,
}

impl<const N: usize> JointPd<N> {
    /// Forget the IK warm start.
    pub fn reset(&mut self) {
        self.ik.reset();
    }

    /// A PD with gains `kp` (N·m/rad; N/m) and `kd` (N·m·s/rad; N·s/m), both ≥ 0,
    /// IK on task rows `rows` with `ik`, no gravity compensation.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for negative gains or invalid IK settings.
    pub fn new(
        kp: SVector<f64, N>,
        kd: SVector<f64, N>,
        rows: impl Into<TaskRows<N>>,
        ik: IkParams,
    ) -> Result<Self, ControlError> {
        check_gains("kp", &kp)?;
        check_gains("kd", &kd)?;
        Ok(Self {
            kp,
            kd,
            ik: DlsIk::new(ik, rows)?,
            gravity: None,
        })
    }

    /// Add gravity compensation `g̃(q)` from a nominal model.
    #[must_use]
    pub fn with_gravity_compensation(mut self, model: NominalModel<N>) -> Self {
        self.gravity = Some(model);
        self
    }

    /// One tick with a joint reference given directly.
    pub fn update_joint(
        &mut self,
        meas: &JointMeasurement<N>,
        reference: &JointReference<N>,
    ) -> JointLoopOutput<N> {
        let e_q = reference.q_rad - meas.q_rad;
        let e_qd = reference.qd_rad_s - meas.qd_rad_s;
        let mut tau = self.kp.component_mul(&e_q) + self.kd.component_mul(&e_qd);
        if let Some(m) = &self.gravity {
            tau += m.gravity(&meas.q_rad);
        }
        JointLoopOutput {
            tau_nm: tau,
            e_q,
            e_qd,
            kp: self.kp,
            kd: self.kd,
            reference: *reference,
        }
    }
}

joint_space_loop!(JointPd, "joint_pd");

/// Parameters of [`JointPid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPidParams<const N: usize> {
    /// Proportional gains (N·m/rad; N/m), ≥ 0.
    pub kp: SVector<f64, N>,
    /// Integral gains (N·m/(rad·s); N/(m·s)), ≥ 0.
    pub ki: SVector<f64, N>,
    /// Derivative gains (N·m·s/rad; N·s/m), ≥ 0.
    pub kd: SVector<f64, N>,
    /// Control period (s), > 0: the integral is `L Σ e` (right rectangles).
    pub period_s: f64,
    /// Anti-windup: bound on `|Ki ∫e|` per joint (N·m; N), ≥ 0 (∞ allowed).
    pub integral_limit: SVector<f64, N>,
}

impl<const N: usize> JointPidParams<N> {
    /// Gains with an unlimited integral.
    #[must_use]
    pub fn new(
        kp: SVector<f64, N>,
        ki: SVector<f64, N>,
        kd: SVector<f64, N>,
        period_s: f64,
    ) -> Self {
        Self {
            kp,
            ki,
            kd,
            period_s,
            integral_limit: SVector::repeat(f64::INFINITY),
        }
    }

    /// Check the ranges documented on the fields.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending entry.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_gains("kp", &self.kp)?;
        check_gains("ki", &self.ki)?;
        check_gains("kd", &self.kd)?;
        check_positive("period_s", self.period_s)?;
        for i in 0..N {
            let v = self.integral_limit[i];
            if v.is_nan() || v < 0.0 {
                return Err(ControlError::invalid(
                    format!("integral_limit[{i}]"),
                    v,
                    "must be >= 0",
                ));
            }
        }
        Ok(())
    }
}

/// Conventional PB-IC inner loop: joint PID with gravity compensation,
/// `τ = g̃(q) + Kp e + Ki ∫e + Kd ė`, `e = q_r − q`, `q_r = IK(x_r)`.
///
/// `g̃` comes from the controller's [`NominalModel`] (leave it out for a
/// plain PID); the integral is `Σ L e_k` including the current sample, with
/// `Ki ∫e` clamped to `±integral_limit` (the integral state is clamped, so
/// it does not wind up).
#[derive(Debug, Clone)]
pub struct JointPid<const N: usize> {
    params: JointPidParams<N>,
    ik: DlsIk<N>,
    gravity: Option<NominalModel<N>>,
    integral: SVector<f64, N>,
}

impl<const N: usize> JointPid<N> {
    /// A PID on task rows `rows` (IK settings `ik`), without gravity compensation.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters.
    pub fn new(
        params: JointPidParams<N>,
        rows: impl Into<TaskRows<N>>,
        ik: IkParams,
    ) -> Result<Self, ControlError> {
        params.validate()?;
        Ok(Self {
            params,
            ik: DlsIk::new(ik, rows)?,
            gravity: None,
            integral: SVector::zeros(),
        })
    }

    /// Add gravity compensation `g̃(q)` from the nominal model.
    #[must_use]
    pub fn with_gravity_compensation(mut self, model: NominalModel<N>) -> Self {
        self.gravity = Some(model);
        self
    }

    /// Parameters.
    #[must_use]
    pub fn params(&self) -> &JointPidParams<N> {
        &self.params
    }

    /// The integral `∫e` (rad·s; m·s).
    #[must_use]
    pub fn integral(&self) -> &SVector<f64, N> {
        &self.integral
    }

    /// One tick with a joint reference given directly.
    pub fn update_joint(
        &mut self,
        meas: &JointMeasurement<N>,
        reference: &JointReference<N>,
    ) -> JointLoopOutput<N> {
        let p = &self.params;
        let e_q = reference.q_rad - meas.q_rad;
        let e_qd = reference.qd_rad_s - meas.qd_rad_s;
        for i in 0..N {
            let mut s = self.integral[i] + p.period_s * e_q[i];
            if p.ki[i] > 0.0 && p.integral_limit[i].is_finite() {
                let bound = p.integral_limit[i] / p.ki[i];
                s = s.clamp(-bound, bound);
            }
            self.integral[i] = s;
        }
        let mut tau = p.kp.component_mul(&e_q)
            + p.ki.component_mul(&self.integral)
            + p.kd.component_mul(&e_qd);
        if let Some(m) = &self.gravity {
            tau += m.gravity(&meas.q_rad);
        }
        JointLoopOutput {
            tau_nm: tau,
            e_q,
            e_qd,
            kp: p.kp,
            kd: p.kd,
            reference: *reference,
        }
    }

    /// Zero the integral and forget the IK warm start.
    pub fn reset(&mut self) {
        self.integral = SVector::zeros();
        self.ik.reset();
    }
}

joint_space_loop!(JointPid, "joint_pid");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::CartesianState;
    use approx::assert_relative_eq;
    use nalgebra::{Isometry3, Vector2};

    const L1: f64 = 0.6;
    const L2: f64 = 0.4;

    /// A horizontal SCARA-like 2R arm; task rows x, y.
    fn scara() -> Chain<2> {
        let xml = format!(
            r#"<robot name="s"><link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/><limit lower="0.01" upper="3" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="{L2} 0 0"/></joint>
</robot>"#
        );
        Chain::from_urdf_str(&xml, "base", "tool").unwrap()
    }

    #[test]
    fn ik_matches_the_closed_form_elbow_solution() {
        let chain = scara();
        let mut ik = DlsIk::new(IkParams::default(), [0, 1]).unwrap();
        let (x, y) = (0.55, 0.45);
        // Elbow-positive (q2 > 0, the joint limit keeps that branch).
        let c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2.0 * L1 * L2);
        let q2 = c2.acos();
        let q1 = y.atan2(x) - (L2 * q2.sin()).atan2(L1 + L2 * q2.cos());
        let mut state = CartesianState::at_rest(Isometry3::translation(x, y, 0.0));
        state.twist[0] = 0.1;
        state.twist[1] = -0.2;
        let target = TaskTarget::from_cartesian(&state, &[0, 1].into());
        let meas = JointMeasurement {
            q_rad: Vector2::new(0.3, 1.0),
            qd_rad_s: Vector2::zeros(),
        };
        // Cold start: more iterations than the default allow, so tick a few times.
        let mut r = ik.reference(&chain, &target, &meas);
        for _ in 0..5 {
            r = ik.reference(&chain, &target, &meas);
        }
        assert_relative_eq!(r.q_rad, Vector2::new(q1, q2), epsilon = 1e-9);
        assert!(r.ik_residual < 1e-10);
        // Warm start: the next solve needs no iteration.
        assert_eq!(ik.reference(&chain, &target, &meas).ik_iterations, 0);
        // q̇_r maps to the reference velocity.
        let j = chain.jacobian(&r.q_rad);
        let v = Vector2::new((j.row(0) * r.qd_rad_s)[0], (j.row(1) * r.qd_rad_s)[0]);
        assert_relative_eq!(v, Vector2::new(0.1, -0.2), epsilon = 1e-12);
    }

    #[test]
    fn unreachable_target_stays_finite_and_within_limits() {
        let chain = scara();
        let ik = DlsIk::new(IkParams::default(), [0, 1]).unwrap();
        let far = Isometry3::translation(3.0, 1.0, 0.0);
        let (q, iters, res) = ik.solve(&chain, &far, &Vector2::new(0.2, 0.5));
        assert!(q.iter().all(|v| v.is_finite()));
        assert_eq!(iters, IkParams::default().max_iters);
        assert!(res > 1.0);
        assert!(q[1] >= 0.01 && q[1] <= 3.0);
        assert!(IkParams {
            max_iters: 0,
            ..IkParams::default()
        }
        .validate()
        .is_err());
    }
}

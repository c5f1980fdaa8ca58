//! Joint-space inner loops of position-based impedance control, and the
//! inverse kinematics that feeds them.
//!
//! A commercial robot controller closes its position loop per joint. The
//! impedance reference `x_r` (task space) is turned into a joint reference
//! by inverse kinematics, as in Fig. 2 of paper 001
//! (`x_d + E → inverse kinematics → joint PD`):
//!
//! ```text
//! x_r, ẋ_r ──► DlsIk: q_r = IK(x_r) (warm-started Newton/DLS), q̇_r = J⁻¹ ẋ_r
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
use crate::kinematics::{Chain, JointKind};
use crate::spatial::pose_err;
use crate::task::TaskRows;
use crate::tdc::{invert_task_jacobian, DEFAULT_COND_MAX, DEFAULT_DLS_LAMBDA};
use crate::traits::{JointMeasurement, TaskTarget};

/// The task-level half every joint-space loop shares: `update_joint` (the
/// type's joint law `law` with its gravity model's `g̃(q)`), `update_task`
/// (the IK of the task target, then `update_joint`) and the
/// [`InnerLoop`](crate::InnerLoop) implementation (`reset` is the type's own).
macro_rules! joint_space_loop {
    ($ty:ident, $name:literal) => {
        impl<const N: usize> $ty<N> {
            /// One tick with a joint reference given directly.
            pub fn update_joint(
                &mut self,
                meas: &$crate::JointMeasurement<N>,
                reference: &$crate::joint::JointReference<N>,
            ) -> $crate::joint::JointLoopOutput<N> {
                let g = self
                    .gravity
                    .as_ref()
                    .map(|m| m.gravity_and_tip_pose(&meas.q_rad).0);
                self.law(meas, reference, g.as_ref())
            }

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
                let r = self.ik.reference(chain, target, meas);
                // the measured tool pose (for the task error) and g̃(q) from one
                // pass when the gravity model's kinematics are the chain's
                let q = &meas.q_rad;
                let (g, x) = match &self.gravity {
                    Some(m) if m.has_kinematics_of(chain) => {
                        let (g, x) = m.gravity_and_tip_pose(q);
                        (Some(g), x)
                    }
                    Some(m) => (Some(m.gravity_and_tip_pose(q).0), chain.fk(q)),
                    None => (None, chain.fk(q)),
                };
                let o = self.law(meas, &r, g.as_ref());
                $crate::InnerOutput {
                    tau_nm: o.tau_nm,
                    e: self.ik.rows().error(&target.x_r, &x, q),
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
    /// previous ticks' solutions, a smooth 1 kHz reference needs one, accepted
    /// without a second forward kinematics (see [`DlsIk`]).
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
    /// Largest task-error component left by the IK (m or rad), as computed at
    /// `q_rad` or, for a step accepted without a final forward kinematics, its
    /// bound (see [`DlsIk`]); 0 for a given reference.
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
/// Solves `e(q) = rows.error(x_r, fk(q), q) = 0` for `q` by
/// `q ← clamp(q + dq)`, `dq = J⁻¹ e`, with the task Jacobian `J`
/// ([`TaskRows::jacobian`]: rows of the geometric Jacobian, and unit rows for
/// the posture rows of a redundant arm, which the solution then holds at
/// their posture; their error is linear in `q`, so they add nothing to the
/// remainder bounds below), `J⁻¹` by LU or, near a singularity, the damped
/// inverse `Jᵀ(JJᵀ + λ²I)⁻¹` (same rule as TDC); each step limited to
/// `max_step` (∞-norm) and clamped to the URDF joint limits. The first solve
/// after construction or [`reset`](Self::reset) starts from the measured
/// joints, the second from the first solution, later ones from the last two
/// solutions extrapolated one step. Allocation-free.
///
/// # What a solve guarantees
/// Every iteration evaluates the forward kinematics and the Jacobian once, at
/// the current `q`. A solve ends in one of three ways:
/// 1. **Verified.** The largest task-error component at the current `q`,
///    computed from that evaluation, is `≤ tol`: `q` is returned with that
///    residual (0 iterations when the warm start already meets it).
/// 2. **Accepted step.** The step just taken from `q` was a full Newton step
///    (LU inverse, not damped, not limited by `max_step`, not clamped by a
///    joint limit) and its second-order bound `B` on the task error at
///    `q + dq` satisfies `2B ≤ tol`, with `s = ‖dq‖₁ ≤ 10⁻³` and the
///    rotation error `|φ| ≤ 0.1` rad at `q` (all three rotation components,
///    task rows or not): `q + dq` is returned with the residual `B`, and no
///    forward kinematics is spent only to check it. Here
///    `B = ½·max(ρ, 1)·s² + 0.51·|φ|·s`, where `ρ` is an upper bound on the
///    distance from any joint to the tool point over the whole joint range
///    (the lengths of the joint offsets after the first joint and of the tool
///    offset, plus the largest travel of each prismatic joint; m). Since
///    `J dq = e(q)`, the error at `q + dq` is the Taylor remainder: on
///    position rows at most
///    `½·max(ρ, 1)·s²` (each second derivative of the tool point is bounded by
///    `ρ`, or by 1 for a prismatic–revolute pair); on rotation rows at most
///    `¼·s²` (the rotation about the joint axes against its linearisation)
///    plus `0.51·|φ|·s` (the rotation-vector error's derivative differs from
///    the geometric Jacobian by `J_r⁻¹(φ) − I`, of norm `≤ 0.51·|φ|` for
///    `|φ| ≤ 0.1`). The neglected terms are of third order in `s`, relatively
///    `O(s)`, which the factor 2 covers: an accepted step's residual is below
///    `B ≤ tol/2` up to terms relatively `O(10⁻³)`, plus the rounding of the
///    forward kinematics itself (a few ulp of the tool's distance from the
///    base, about `10⁻¹⁵` m for a 1 m arm).
/// 3. **Out of iterations.** After `max_iters` steps the residual at the last
///    `q`, computed from its evaluation, is returned even if `> tol`.
///
/// With the default tolerance and a reference that moves smoothly at 1 kHz,
/// the common tick is case 1 or case 2 after one step: one forward kinematics
/// with its Jacobian and one inverse per tick.
#[derive(Debug, Clone)]
pub struct DlsIk<const N: usize> {
    params: IkParams,
    rows: TaskRows<N>,
    q_last: Option<SVector<f64, N>>,
    /// The solution before `q_last`: the warm start extrapolates the two.
    q_prev: Option<SVector<f64, N>>,
}

/// How [`DlsIk::solve`] ended, with the Jacobian's inverse where it has one.
struct Solution<const N: usize> {
    q: SVector<f64, N>,
    iters: usize,
    residual: f64,
    /// The task Jacobian at the last point whose forward kinematics was evaluated.
    j: SMatrix<f64, N, N>,
    /// Its inverse, if the solve computed it (an accepted step).
    j_inv: Option<SMatrix<f64, N, N>>,
}

/// Upper bound on the distance from any joint to the tool point over the
/// whole joint range (m): the joint offsets after the first joint and the tool
/// offset, plus each prismatic joint's largest travel (∞ if unbounded).
fn reach_bound<const N: usize>(chain: &Chain<N>) -> f64 {
    let mut r = chain.tip_offset().translation.vector.norm();
    for (i, j) in chain.joints().iter().enumerate() {
        if i > 0 {
            r += j.origin.translation.vector.norm();
        }
        if j.kind == JointKind::Prismatic {
            r += j.limits.lower.abs().max(j.limits.upper.abs());
        }
    }
    r
}

/// Largest step `‖dq‖₁` accepted without a final forward kinematics (rad; m).
const ACCEPT_STEP_MAX: f64 = 1e-3;
/// Largest rotation error `|φ|` (rad) at which a step is accepted without one.
const ACCEPT_ROT_MAX: f64 = 0.1;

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
    /// Returns `(q, iterations, residual)`: the residual is the largest
    /// task-error component (m or rad) at `q` as computed there, or, for a
    /// step accepted without a final forward kinematics, its bound `B ≤ tol/2`
    /// (see [What a solve guarantees](Self#what-a-solve-guarantees)). Does not
    /// touch the warm start.
    #[must_use]
    pub fn solve(
        &self,
        chain: &Chain<N>,
        target: &nalgebra::Isometry3<f64>,
        q_seed: &SVector<f64, N>,
    ) -> (SVector<f64, N>, usize, f64) {
        let s = self.solve_full(chain, target, q_seed);
        (s.q, s.iters, s.residual)
    }

    /// [`DlsIk::solve`], with the task Jacobian of the last forward
    /// kinematics and, where the solve computed it, its inverse.
    fn solve_full(
        &self,
        chain: &Chain<N>,
        target: &nalgebra::Isometry3<f64>,
        q_seed: &SVector<f64, N>,
    ) -> Solution<N> {
        let p = &self.params;
        let limits = chain.joint_limits();
        let k_pos = 0.5 * reach_bound(chain).max(1.0);
        let mut q = *q_seed;
        let mut iters = 0;
        loop {
            let (x, j6) = chain.fk_jacobian(&q);
            let e6 = pose_err(target, &x);
            let e = self.rows.error_of(&e6, &q);
            let res = e.amax();
            let j = self.rows.jacobian(&j6);
            if res <= p.tol || iters >= p.max_iters {
                return Solution {
                    q,
                    iters,
                    residual: res,
                    j,
                    j_inv: None,
                };
            }
            let (j_inv, damped) = invert_task_jacobian(&j, p.cond_max, p.dls_lambda);
            let mut dq = j_inv * e;
            let m = dq.amax();
            let limited = m > p.max_step;
            if limited {
                dq *= p.max_step / m;
            }
            let unclamped = q + dq;
            let mut clamped = false;
            q = unclamped;
            for (qi, l) in q.iter_mut().zip(limits.iter()) {
                let c = qi.clamp(l.lower, l.upper);
                clamped |= c != *qi;
                *qi = c;
            }
            iters += 1;
            if !(damped || limited || clamped) {
                // a full Newton step: the error left is its Taylor remainder
                let s = dq.lp_norm(1);
                let phi = e6.fixed_rows::<3>(3).norm();
                let bound = k_pos * s * s + 0.51 * phi * s;
                if s <= ACCEPT_STEP_MAX && phi <= ACCEPT_ROT_MAX && 2.0 * bound <= p.tol {
                    return Solution {
                        q,
                        iters,
                        residual: bound,
                        j,
                        j_inv: Some(j_inv),
                    };
                }
            }
        }
    }

    /// The joint reference for a task target: `q_r` by [`solve`](Self::solve)
    /// (warm start: the last two solutions extrapolated one step, else the
    /// last, else `meas.q_rad`), `q̇_r = J⁻¹ ẋ_r` with the Jacobian of the
    /// solve's last forward kinematics: at `q_r` itself, or, for an accepted
    /// step `dq`, at `q_r − dq` (the inverse the step used), which differs from
    /// `J(q_r)⁻¹ ẋ_r` by a relative `O(‖dq‖₁)`.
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
        let sol = self.solve_full(chain, &target.x_r, &seed);
        self.q_prev = self.q_last;
        self.q_last = Some(sol.q);
        let j_inv = sol.j_inv.unwrap_or_else(|| {
            invert_task_jacobian(&sol.j, self.params.cond_max, self.params.dls_lambda).0
        });
        JointReference {
            q_rad: sol.q,
            qd_rad_s: j_inv * target.v_r,
            ik_residual: sol.residual,
            ik_iterations: sol.iters,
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

    /// The joint law for a joint reference, with the gravity torque `g`
    /// (N·m; N) of the gravity model at `meas.q_rad`, if it has one.
    fn law(
        &mut self,
        meas: &JointMeasurement<N>,
        reference: &JointReference<N>,
        g: Option<&SVector<f64, N>>,
    ) -> JointLoopOutput<N> {
        let e_q = reference.q_rad - meas.q_rad;
        let e_qd = reference.qd_rad_s - meas.qd_rad_s;
        let mut tau = self.kp.component_mul(&e_q) + self.kd.component_mul(&e_qd);
        if let Some(g) = g {
            tau += g;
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

    /// The joint law for a joint reference, with the gravity torque `g`
    /// (N·m; N) of the gravity model at `meas.q_rad`, if it has one.
    fn law(
        &mut self,
        meas: &JointMeasurement<N>,
        reference: &JointReference<N>,
        g: Option<&SVector<f64, N>>,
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
        if let Some(g) = g {
            tau += g;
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

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// The largest task-error component at `q`, computed afresh.
    fn true_residual<const N: usize>(
        chain: &Chain<N>,
        rows: &TaskRows<N>,
        target: &Isometry3<f64>,
        q: &SVector<f64, N>,
    ) -> f64 {
        rows.error(target, &chain.fk(q), q).amax()
    }

    /// Solves from `q` to the pose at `q + δ` for steps of every size the
    /// warm start leaves: each returned residual is at least the true one, and
    /// every solve that converged is within the tolerance. Returns how many
    /// solves ended on an accepted step (a reported bound above the true residual).
    fn check_residual_bound<const N: usize>(
        chain: &Chain<N>,
        rows: [usize; N],
        q_mid: &SVector<f64, N>,
        spread: f64,
    ) -> usize {
        let params = IkParams::default();
        let ik = DlsIk::new(params, rows).unwrap();
        let mut seed = 11;
        let mut accepted = 0;
        for k in 0..400 {
            let q = q_mid + SVector::<f64, N>::from_fn(|_, _| spread * lcg(&mut seed));
            // step sizes from 1e-8 to 1e-4 rad per joint, log-spaced
            let size = 10f64.powf(-8.0 + 4.0 * f64::from(k % 40) / 39.0);
            let dq = SVector::<f64, N>::from_fn(|_, _| size * lcg(&mut seed));
            let target = chain.fk(&(q + dq));
            let (sol, iters, res) = ik.solve(chain, &target, &q);
            let r = true_residual(chain, &rows.into(), &target, &sol);
            assert!(iters < params.max_iters, "no convergence at step {size:e}");
            assert!(res <= params.tol, "reported {res:e} above the tolerance");
            // the forward kinematics' own rounding (a few ulp of ~1 m) aside
            assert!(
                r <= res + 1e-14,
                "true residual {r:e} above the reported {res:e}"
            );
            if r < res {
                accepted += 1;
                assert!(2.0 * res <= params.tol);
            }
        }
        accepted
    }

    #[test]
    fn an_accepted_step_bounds_the_true_residual() {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/doosan_m1013/m1013.urdf");
        let m1013 = Chain::<6>::from_urdf_file(&path, "base_link", "tcp").unwrap();
        let home = SVector::<f64, 6>::from([-0.046, 0.398, 1.6, 0.0, 1.144, -0.046]);
        let n = check_residual_bound(&m1013, [0, 1, 2, 3, 4, 5], &home, 0.5);
        // the small steps end on an accepted step, the large ones are verified
        assert!(n > 100 && n < 400, "{n} of 400 accepted");
        // two task rows of three (the rotation about z is not one): the
        // rotation error outside the rows enters the bound
        let n = check_residual_bound(&scara(), [0, 1], &Vector2::new(0.3, 1.2), 0.2);
        assert!(n > 100 && n < 400, "{n} of 400 accepted");
    }

    #[test]
    fn a_smooth_reference_costs_one_step_a_tick() {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/doosan_m1013/m1013.urdf");
        let chain = Chain::<6>::from_urdf_file(&path, "base_link", "tcp").unwrap();
        let rows = [0, 1, 2, 3, 4, 5];
        let mut ik = DlsIk::new(IkParams::default(), rows).unwrap();
        let home = SVector::<f64, 6>::from([-0.046, 0.398, 1.6, 0.0, 1.144, -0.046]);
        let amp = SVector::<f64, 6>::from([0.3, 0.2, 0.2, 0.3, 0.2, 0.3]);
        let meas = JointMeasurement {
            q_rad: home,
            qd_rad_s: SVector::zeros(),
        };
        let mut one_step = 0;
        for k in 0..2000 {
            // 1 kHz, joint accelerations up to 0.5 rad/s²
            let t = f64::from(k) * 1e-3;
            let q = home + amp * (1.3 * t).sin();
            let qd = amp * (1.3 * (1.3 * t).cos());
            let state = CartesianState {
                pose: chain.fk(&q),
                twist: chain.jacobian(&q) * qd,
                accel: nalgebra::Vector6::zeros(),
            };
            let r = ik.reference(
                &chain,
                &TaskTarget::from_cartesian(&state, &rows.into()),
                &meas,
            );
            assert!(true_residual(&chain, &rows.into(), &state.pose, &r.q_rad) <= 1e-10);
            if k > 2 {
                assert!(
                    (r.qd_rad_s - qd).amax() < 1e-6,
                    "q̇_r {} vs {qd}",
                    r.qd_rad_s
                );
                one_step += usize::from(r.ik_iterations == 1 && r.ik_residual <= 5e-11);
            }
        }
        // one forward kinematics a tick: an accepted step (bound ≤ tol/2)
        assert!(one_step > 1900, "{one_step} of 1997 ticks");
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

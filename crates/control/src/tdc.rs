//! Time-delay control (TDC), the inner position loop of eqs. (2)–(7).
//!
//! # The law (eq. 6), Cartesian form
//! On a square task Jacobian `J` (the `N` task rows, [`TaskRows::jacobian`]:
//! rows of the 6×N geometric Jacobian, and on a redundant arm posture rows,
//! see [`crate::task`]) with `M̄_x = J⁻ᵀ M̄ J⁻¹`:
//!
//! ```text
//! u      = ẍ_r + K1 (ẋ_r − ẋ) + K2 (x_r − x)                     (desired error dynamics, eq. 2)
//! Ĥ(t)   = F(t−L) − M̄_x(t−L) ẍ(t−L) − F_int(t−L)                (time-delay estimate, eq. 5)
//! F      = M̄_x u + Ĥ(t) + F_int                                  (eq. 6)
//! τ      = Jᵀ F
//! ```
//!
//! Implementation choices (all per tick, allocation-free):
//! - `F(t−L)` is the controller's *own* previous command (stored), not a
//!   measured torque; `M̄_x(t−L)` is the stored previous `M̄_x`.
//! - `ẋ = J q̇` from the measured joint velocities; the delayed acceleration is
//!   the backward difference `ẍ(t−L) ≈ (ẋ(t) − ẋ(t−L))/L`, i.e. the mean
//!   acceleration over the period in which `F(t−L)` acted (each `ẋ` with the
//!   Jacobian of its own tick). It needs no extra filtering state; encoder
//!   noise enters amplified by `M̄_x/L`, as in any TDC.
//! - Orientation rows use the rotation-vector error
//!   [`rot_err`](crate::spatial::rot_err) for `x_r − x` and the angular
//!   velocity for `ẋ`.
//! - First tick (no history): `F(t−L) = J⁻ᵀ τ₀` with a user-given initial
//!   torque `τ₀` (default 0, or e.g. a gravity estimate), `ẍ(t−L) = 0`, and
//!   `F_int(t−L) = F_int(t)`.
//! - `J⁻¹` by LU (`try_inverse`). If that fails or the Frobenius condition
//!   estimate `κ = ‖J‖_F‖J⁻¹‖_F` exceeds `cond_max`, the damped least-squares
//!   inverse `Jᵀ(JJᵀ + λ²I)⁻¹` is used instead, with
//!   `λ = dls_lambda·(1 − cond_max/κ)` (so `λ` grows continuously from 0 at
//!   `κ = cond_max` to `dls_lambda` at a singularity; `κ` and `λ` are in the
//!   mixed units of `J`'s entries).
//!
//! # The PID form (eq. 7) and when it equals (6)
//! [`TdcPid`] implements
//! `ε = K(e + T_d ė + T_I ∫e) + f_dc`, `K = M̄_x K1/L`, `T_d = K1⁻¹`,
//! `T_I = K2 K1⁻¹`, i.e. `ε = M̄_x (K1 e + ė)/L + M̄_x K2 ∫e/L + f_dc` (the
//! diagonal gains commute, so no inverse of `K1` is actually formed), with
//! `e = x_r − x`, `ė = ẋ_r − ẋ`, the discrete integral `∫e = L Σ_{j=i..k} e_j`
//! (right-end rectangles, current sample included) and
//! `f_dc = M̄_x,i [ë_i + K1 ė_i − (ė_i + K1 e_i)/L] + J_i⁻ᵀ τ₀`, where `i` is the
//! first tick and `ë_i = ẍ_r,i − ẍ(t_i − L) = ẍ_r,i` by the first-tick
//! convention above (the `J⁻ᵀτ₀` term is 0 for the paper's `τ₀ = 0`).
//! Then `F = ε + F_int − F_ref`, with `F_ref = F_int(t−L)` as written in the
//! paper ([`FintFeedforward::Increment`], default) or `F_ref = F_int(t_i)`
//! ([`FintFeedforward::SinceStart`]). The proportional and derivative gains
//! use the current `M̄_x`; the integral term is accumulated in force units,
//! `Σ_j M̄_x,j K2 e_j` (equal to `M̄_x K2 ∫e/L` for constant `M̄_x`), so that the
//! part of the command it has built up (gravity, contact force) is not rescaled
//! when `M̄_x` changes with the configuration.
//!
//! *Derivation.* Write `G_k = F_k − F_int,k`. Eq. (6) reads
//! `G_k = G_{k−1} + M̄_x,k u_k − M̄_x,k−1 (ẋ_k − ẋ_{k−1})/L`: the `F_int` terms
//! cancel exactly, so `G` is a pure running sum. If
//! 1. `M̄_x` is constant (constant `J`, e.g. a Cartesian/prismatic axis),
//! 2. the reference acceleration is the backward difference of the reference
//!    velocity, `ẍ_r,k = (ẋ_r,k − ẋ_r,k−1)/L`, and
//! 3. the error rate is the backward difference of the error,
//!    `ė_k = (e_k − e_{k−1})/L` (i.e. `ẋ_r` and the measured `ẋ` are backward
//!    differences of `x_r` and `x`, as with velocities from encoder differences),
//!
//! then `u_k − (ẋ_k − ẋ_{k−1})/L = (ė_k − ė_{k−1})/L + K1 (e_k − e_{k−1})/L + K2 e_k`,
//! the sum telescopes, and
//! `G_k = M̄_x (K1 e_k + ė_k + K2 L Σ_{j=i..k} e_j)/L + f_dc − F_int,i = ε_k − F_int,i`,
//! with `f_dc` as above (it makes tick `i` equal to (6)'s first tick). Hence
//! (6) ≡ (7) with `F = ε + F_int − F_int(t_i)` exactly. The paper's
//! `F = ε + F_int − F_int(t−L)` equals (6) only if in addition
//! 4. `F_int(t−L) = F_int(t_i)` for every tick, i.e. the interaction force is
//!    constant (e.g. free space), because `ε` already integrates the delayed
//!    force's increments through `F(t−L)`. Otherwise
//!    `F_(6) − F_Increment = F_int(t−L) − F_int(t_i)`: with `Increment` the
//!    integral term has to build up the change of contact force itself.
//!
//! Without conditions 2–3 (but with 1), the gap is exactly
//! `F_(6),k − F_(7),k = M̄_x Σ_{j=i+1..k} [(ẍ_r,j − (ẋ_r,j − ẋ_r,j−1)/L) + K1 (ė_j − (e_j − e_{j−1})/L)]`
//! (plus the `F_int` term above for `Increment`). With true (not differenced)
//! velocities and analytic `ẍ_r` each bracket is `≈ L(d³x_r/dt³ + K1 ë)/2`, so the gap is
//! `≈ M̄_x [K1 (ė_k − ė_i) + (ẍ_r,k − ẍ_r,i)]/2`: of order one, not of order `L`,
//! but slowly varying — the PID form acts like (6) with the derivative gain
//! `M̄_x/L` instead of `M̄_x (1/L + K1/2)` and another integration constant —
//! so in closed loop both follow the error dynamics (2) closely. A varying
//! `M̄_x` (condition 1) adds terms `(M̄_x,j − M̄_x,k)(…)_j` that grow with the
//! distance travelled in configuration space. `tests/tdc_plant.rs` checks
//! the exact gap formula and the closed-loop behaviour.

use nalgebra::{SMatrix, SVector, Vector6};

use crate::error::{check_non_negative, check_positive, ControlError};
use crate::kinematics::{Chain, TipKinematics};
use crate::task::TaskRows;
use crate::traits::{InnerLoop, InnerOutput, JointMeasurement, TaskTarget};

/// Default `cond_max` of [`TdcParams::new`] (dimensionless in units of `J`).
pub const DEFAULT_COND_MAX: f64 = 1e3;
/// Default `dls_lambda` of [`TdcParams::new`] (units of `J`'s entries, m/rad or 1).
pub const DEFAULT_DLS_LAMBDA: f64 = 1e-2;

/// Parameters of [`Tdc`] and [`TdcPid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdcParams<const N: usize> {
    /// Diagonal of the constant joint-space inertia estimate `M̄` (kg·m² for
    /// revolute joints, kg for prismatic joints). The only model parameter.
    pub m_bar: SVector<f64, N>,
    /// Velocity gain `K1` of the error dynamics (2), per task row (1/s).
    pub k1: SVector<f64, N>,
    /// Position gain `K2` of the error dynamics (2), per task row (1/s²).
    pub k2: SVector<f64, N>,
    /// Control period, the time delay `L` (s).
    pub period_s: f64,
    /// Condition-number estimate of `J` above which the damped inverse is used (≥ 1).
    pub cond_max: f64,
    /// Damping `λ` of the damped least-squares inverse at a singularity (> 0, units of `J`).
    pub dls_lambda: f64,
}

impl<const N: usize> TdcParams<N> {
    /// Parameters with the default singularity handling ([`DEFAULT_COND_MAX`],
    /// [`DEFAULT_DLS_LAMBDA`]).
    #[must_use]
    pub fn new(
        m_bar: SVector<f64, N>,
        k1: SVector<f64, N>,
        k2: SVector<f64, N>,
        period_s: f64,
    ) -> Self {
        Self {
            m_bar,
            k1,
            k2,
            period_s,
            cond_max: DEFAULT_COND_MAX,
            dls_lambda: DEFAULT_DLS_LAMBDA,
        }
    }

    /// Check: `m_bar > 0`, `k1 ≥ 0`, `k2 ≥ 0`, `period_s > 0`, `cond_max ≥ 1`,
    /// `dls_lambda > 0`, all finite.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending entry.
    pub fn validate(&self) -> Result<(), ControlError> {
        for i in 0..N {
            check_positive(format!("m_bar[{i}]"), self.m_bar[i])?;
            check_non_negative(format!("k1[{i}]"), self.k1[i])?;
            check_non_negative(format!("k2[{i}]"), self.k2[i])?;
        }
        check_positive("period_s", self.period_s)?;
        check_positive("dls_lambda", self.dls_lambda)?;
        if !(self.cond_max.is_finite() && self.cond_max >= 1.0) {
            return Err(ControlError::invalid(
                "cond_max",
                self.cond_max,
                "must be finite and >= 1",
            ));
        }
        Ok(())
    }
}

/// Output of [`Tdc::update`] and [`TdcPid::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdcOutput<const N: usize> {
    /// Joint torque command `τ = Jᵀ F` (N·m; N for prismatic joints).
    pub tau_nm: SVector<f64, N>,
    /// Task-space command `F` on the task rows (N; N·m), base frame.
    pub f_task: SVector<f64, N>,
    /// Time-delay estimate `Ĥ(t)` of eq. (5) (N; N·m). For [`TdcPid`] the
    /// implied estimate `F − M̄_x u − F_int`.
    pub tde_estimate: SVector<f64, N>,
    /// Task error `e = x_r − x` (m; rad).
    pub e: SVector<f64, N>,
    /// Task error rate `ė = ẋ_r − ẋ` (m/s; rad/s).
    pub e_dot: SVector<f64, N>,
    /// Whether the damped least-squares inverse replaced `J⁻¹` at this tick.
    pub dls_active: bool,
}

impl<const N: usize> From<TdcOutput<N>> for InnerOutput<N> {
    fn from(o: TdcOutput<N>) -> Self {
        Self {
            tau_nm: o.tau_nm,
            e: o.e,
        }
    }
}

/// Everything the task-space laws need at one tick.
struct TaskState<const N: usize> {
    /// Task Jacobian (selected rows).
    j: SMatrix<f64, N, N>,
    /// `J⁻¹` (or its damped substitute), for `J⁻ᵀ τ₀`.
    j_inv: SMatrix<f64, N, N>,
    /// `M̄_x = J⁻ᵀ M̄ J⁻¹`.
    mx: SMatrix<f64, N, N>,
    /// `ẋ = J q̇`.
    xd: SVector<f64, N>,
    /// `x_r − x`.
    e: SVector<f64, N>,
    /// `ẋ_r − ẋ`.
    e_dot: SVector<f64, N>,
    /// `ẍ_r + K1 ė + K2 e`.
    u: SVector<f64, N>,
    /// `F_int` on the task rows.
    f_int: SVector<f64, N>,
    dls: bool,
}

impl<const N: usize> TaskState<N> {
    fn new(
        params: &TdcParams<N>,
        rows: &TaskRows<N>,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> Self {
        let (x, j6) = (&tip.pose, &tip.jacobian);
        let j = rows.jacobian(j6);
        let (j_inv, dls) = invert_task_jacobian(&j, params.cond_max, params.dls_lambda);
        let mx = j_inv.transpose() * SMatrix::<f64, N, N>::from_diagonal(&params.m_bar) * j_inv;
        let xd = j * meas.qd_rad_s;
        let e = rows.error(&target.x_r, x, &meas.q_rad);
        let e_dot = target.v_r - xd;
        let u = target.a_r + params.k1.component_mul(&e_dot) + params.k2.component_mul(&e);
        Self {
            j,
            j_inv,
            mx,
            xd,
            e,
            e_dot,
            u,
            f_int: rows.select(f_int_base),
            dls,
        }
    }
}

/// `J⁻¹`, or the damped least-squares inverse near a singularity (see module docs).
pub(crate) fn invert_task_jacobian<const N: usize>(
    j: &SMatrix<f64, N, N>,
    cond_max: f64,
    lambda_max: f64,
) -> (SMatrix<f64, N, N>, bool) {
    let lambda = match j.try_inverse() {
        Some(inv) => {
            let cond = j.norm() * inv.norm();
            if cond <= cond_max {
                return (inv, false);
            }
            lambda_max * (1.0 - cond_max / cond)
        }
        None => lambda_max,
    };
    let jjt = j * j.transpose() + SMatrix::<f64, N, N>::identity() * (lambda * lambda);
    // JJᵀ + λ²I is symmetric positive definite for λ > 0.
    let inv = jjt.try_inverse().unwrap_or_else(SMatrix::zeros);
    (j.transpose() * inv, true)
}

/// Stored history of [`Tdc`].
#[derive(Debug, Clone, Copy)]
struct TdcHistory<const N: usize> {
    f: SVector<f64, N>,
    xd: SVector<f64, N>,
    mx: SMatrix<f64, N, N>,
    f_int: SVector<f64, N>,
}

/// Time-delay control, eq. (6). See the [module docs](self).
#[derive(Debug, Clone)]
pub struct Tdc<const N: usize> {
    params: TdcParams<N>,
    task_rows: TaskRows<N>,
    tau_init: SVector<f64, N>,
    hist: Option<TdcHistory<N>>,
}

impl<const N: usize> Tdc<N> {
    /// A controller on the task rows `task_rows` (distinct indices `< 6` into
    /// `[x, y, z, rx, ry, rz]`, for `N = 6` all rows; or [`TaskRows`] with
    /// posture rows), initial torque 0.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters or rows.
    pub fn new(
        params: TdcParams<N>,
        task_rows: impl Into<TaskRows<N>>,
    ) -> Result<Self, ControlError> {
        let task_rows = task_rows.into();
        params.validate()?;
        task_rows.validate()?;
        Ok(Self {
            params,
            task_rows,
            tau_init: SVector::zeros(),
            hist: None,
        })
    }

    /// Set the initial torque `τ₀` (N·m; N) that stands in for the missing
    /// previous command on the first tick after construction or [`reset`](Self::reset).
    #[must_use]
    pub fn with_initial_torque(mut self, tau0_nm: SVector<f64, N>) -> Self {
        self.tau_init = tau0_nm;
        self
    }

    /// As [`with_initial_torque`](Self::with_initial_torque), in place; takes effect at the next first tick.
    pub fn set_initial_torque(&mut self, tau0_nm: SVector<f64, N>) {
        self.tau_init = tau0_nm;
    }

    /// Forget the history; the next update is a first tick.
    pub fn reset(&mut self) {
        self.hist = None;
    }

    /// Parameters.
    #[must_use]
    pub fn params(&self) -> &TdcParams<N> {
        &self.params
    }

    /// Task rows.
    #[must_use]
    pub fn task_rows(&self) -> &TaskRows<N> {
        &self.task_rows
    }

    /// One control tick of eq. (6); call once per period `L`.
    ///
    /// `f_int_base`: measured wrench the robot exerts on the environment
    /// (N; N·m about the tool point), base frame.
    pub fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> TdcOutput<N> {
        self.update_with_tip(meas, &chain.tip_kinematics(&meas.q_rad), target, f_int_base)
    }

    /// [`Tdc::update`] with the tool point's kinematics at `meas.q_rad`
    /// already computed (see [`InnerLoop::update_with_tip`]).
    pub fn update_with_tip(
        &mut self,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> TdcOutput<N> {
        let s = TaskState::new(&self.params, &self.task_rows, meas, tip, target, f_int_base);
        let tde = match &self.hist {
            Some(h) => h.f - h.mx * ((s.xd - h.xd) / self.params.period_s) - h.f_int,
            None => s.j_inv.transpose() * self.tau_init - s.f_int,
        };
        let f = s.mx * s.u + tde + s.f_int;
        self.hist = Some(TdcHistory {
            f,
            xd: s.xd,
            mx: s.mx,
            f_int: s.f_int,
        });
        TdcOutput {
            tau_nm: s.j.transpose() * f,
            f_task: f,
            tde_estimate: tde,
            e: s.e,
            e_dot: s.e_dot,
            dls_active: s.dls,
        }
    }
}

impl<const N: usize> InnerLoop<N> for Tdc<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        Tdc::update(self, chain, meas, target, f_int_base).into()
    }

    fn update_with_tip(
        &mut self,
        _chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        Tdc::update_with_tip(self, meas, tip, target, f_int_base).into()
    }

    fn reset(&mut self) {
        Tdc::reset(self);
    }

    fn name(&self) -> &'static str {
        "tdc"
    }
}

/// How [`TdcPid`] adds the interaction force to `ε`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FintFeedforward {
    /// `F = ε + F_int − F_int(t−L)`, as written in eq. (6)/(7) of the paper.
    /// Equals [`Tdc`] only while `F_int` is constant.
    #[default]
    Increment,
    /// `F = ε + F_int − F_int(t_i)` with `t_i` the first tick. Equals [`Tdc`]
    /// under conditions 1–3 of the module docs, for any `F_int`.
    SinceStart,
}

/// Stored state of [`TdcPid`].
#[derive(Debug, Clone, Copy)]
struct PidState<const N: usize> {
    f_dc: SVector<f64, N>,
    /// Integral term `K T_I ∫e = Σ_j M̄_x,j K2 e_j` (N; N·m), accumulated in
    /// force units so that a varying `M̄_x` does not rescale what is stored.
    integral_f: SVector<f64, N>,
    /// `F_int(t−L)` or `F_int(t_i)` depending on the feedforward mode.
    f_ref: SVector<f64, N>,
}

/// The PID form of TDC, eq. (7). See the [module docs](self) for the
/// conditions under which it produces the same commands as [`Tdc`].
#[derive(Debug, Clone)]
pub struct TdcPid<const N: usize> {
    params: TdcParams<N>,
    task_rows: TaskRows<N>,
    tau_init: SVector<f64, N>,
    feedforward: FintFeedforward,
    state: Option<PidState<N>>,
}

impl<const N: usize> TdcPid<N> {
    /// A controller on the task rows `task_rows`, initial torque 0,
    /// [`FintFeedforward::Increment`] (the paper's form).
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters or rows.
    pub fn new(
        params: TdcParams<N>,
        task_rows: impl Into<TaskRows<N>>,
    ) -> Result<Self, ControlError> {
        let task_rows = task_rows.into();
        params.validate()?;
        task_rows.validate()?;
        Ok(Self {
            params,
            task_rows,
            tau_init: SVector::zeros(),
            feedforward: FintFeedforward::default(),
            state: None,
        })
    }

    /// Choose how the interaction force is fed forward.
    #[must_use]
    pub fn with_feedforward(mut self, feedforward: FintFeedforward) -> Self {
        self.feedforward = feedforward;
        self
    }

    /// Initial torque `τ₀` (N·m; N) entering `f_dc` on the first tick.
    #[must_use]
    pub fn with_initial_torque(mut self, tau0_nm: SVector<f64, N>) -> Self {
        self.tau_init = tau0_nm;
        self
    }

    /// As [`with_initial_torque`](Self::with_initial_torque), in place; takes effect at the next first tick.
    pub fn set_initial_torque(&mut self, tau0_nm: SVector<f64, N>) {
        self.tau_init = tau0_nm;
    }

    /// Forget `f_dc` and the integral; the next update is a first tick.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Parameters.
    #[must_use]
    pub fn params(&self) -> &TdcParams<N> {
        &self.params
    }

    /// One control tick of eq. (7); call once per period `L`. Arguments as [`Tdc::update`].
    pub fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> TdcOutput<N> {
        self.update_with_tip(meas, &chain.tip_kinematics(&meas.q_rad), target, f_int_base)
    }

    /// [`TdcPid::update`] with the tool point's kinematics at `meas.q_rad`
    /// already computed (see [`InnerLoop::update_with_tip`]).
    pub fn update_with_tip(
        &mut self,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> TdcOutput<N> {
        let p = &self.params;
        let l = p.period_s;
        let s = TaskState::new(p, &self.task_rows, meas, tip, target, f_int_base);
        let st = self.state.get_or_insert_with(|| {
            // ë_i = ẍ_r,i − ẍ(t_i − L) with ẍ(t_i − L) = 0 (first-tick convention).
            let bracket = target.a_r + p.k1.component_mul(&s.e_dot)
                - (s.e_dot + p.k1.component_mul(&s.e)) / l;
            PidState {
                f_dc: s.mx * bracket + s.j_inv.transpose() * self.tau_init,
                integral_f: SVector::zeros(),
                f_ref: s.f_int,
            }
        });
        st.integral_f += s.mx * p.k2.component_mul(&s.e);
        let pid = s.mx * (p.k1.component_mul(&s.e) + s.e_dot) / l + st.integral_f;
        let eps = pid + st.f_dc;
        let f = eps + s.f_int - st.f_ref;
        if self.feedforward == FintFeedforward::Increment {
            st.f_ref = s.f_int;
        }
        TdcOutput {
            tau_nm: s.j.transpose() * f,
            f_task: f,
            tde_estimate: f - s.mx * s.u - s.f_int,
            e: s.e,
            e_dot: s.e_dot,
            dls_active: s.dls,
        }
    }
}

impl<const N: usize> InnerLoop<N> for TdcPid<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        TdcPid::update(self, chain, meas, target, f_int_base).into()
    }

    fn update_with_tip(
        &mut self,
        _chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        TdcPid::update_with_tip(self, meas, tip, target, f_int_base).into()
    }

    fn reset(&mut self) {
        TdcPid::reset(self);
    }

    fn name(&self) -> &'static str {
        "tdc_pid"
    }
}

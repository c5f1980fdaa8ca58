//! The target impedance of eq. (1), integrated exactly: the outer loop of PB-IC.
//!
//! Eq. (1) of Kim, Jo & Moon, per axis of a task frame:
//!
//! ```text
//! M_d (ẍ_d − ẍ_r) + B_d (ẋ_d − ẋ_r) + K_d (x_d − x_r) = F_int
//! ```
//!
//! With the deviation `e = x_d − x_r` this is the linear ODE `M ë + B ė + K e = F`
//! per axis. [`ImpedanceFilter`] integrates it *exactly* for a force held
//! constant over each period (zero-order hold): the 2×2 transition matrix
//! `Φ = exp(A·L)` and the input vector `Γ = ∫₀ᴸ exp(A s) ds · b` are computed in
//! closed form once, when the parameters are set.
//!
//! Two modes per axis ([`AxisMode`]): pure impedance (eq. 1, optionally
//! offset by a desired force, [`ImpedanceFilter::step_with_desired`]) and
//! force tracking as in paper 001 (`M ë + B ė = F_int − F_des`, the
//! stiffness ignored, so the steady force equals `F_des` wherever the surface
//! is). Rotations: rows 3–5 act on the rotation-vector (geodesic) orientation
//! error, see [`ImpedanceFilter::reference`].
//!
//! Signs: `F_int` is the force (and moment) the robot exerts on the environment
//! (see the metrics contract). Pressing down on a table (`F_int,z < 0`)
//! with stiffness `K_z` gives `e_z = F/K < 0` in steady state, i.e. the reference
//! `x_r = x_d − e` moves *up*, away from the table: the robot yields.

use nalgebra::{Matrix2, Rotation3, UnitQuaternion, Vector2, Vector3, Vector6};

use crate::error::{check_non_negative, check_positive, ControlError};
use crate::spatial::{
    rot_exp, rotate_from_frame, rotate_to_frame, so3_left_jacobian, so3_left_jacobian_dot_times,
    CartesianState,
};

/// Desired impedance, diagonal in the task frame.
///
/// Index order `[x, y, z, rx, ry, rz]` of the task frame (see [`crate::spatial`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceParams {
    /// Desired inertia `M_d` per axis: kg (translation), kg·m² (rotation). Must be > 0 on active axes.
    pub m_d: Vector6<f64>,
    /// Desired damping `B_d` per axis: N·s/m, N·m·s/rad. Must be ≥ 0 on active axes.
    pub b_d: Vector6<f64>,
    /// Desired stiffness `K_d` per axis: N/m, N·m/rad. Must be ≥ 0 on active axes (0: no spring).
    pub k_d: Vector6<f64>,
    /// Axes on which the impedance acts. On an inactive axis the deviation is
    /// held at 0, so the reference equals the desired trajectory (pure position control).
    pub active: [bool; 6],
}

impl ImpedanceParams {
    /// All six axes active with the given diagonals.
    #[must_use]
    pub fn new(m_d: Vector6<f64>, b_d: Vector6<f64>, k_d: Vector6<f64>) -> Self {
        Self {
            m_d,
            b_d,
            k_d,
            active: [true; 6],
        }
    }

    /// Check the parameters: on active axes `m_d > 0`, `b_d ≥ 0`, `k_d ≥ 0`, all finite.
    /// Inactive axes are not checked.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending entry, e.g. `m_d[2]`.
    pub fn validate(&self) -> Result<(), ControlError> {
        // Names are only formatted on failure: validation of good parameters
        // does not allocate (set_params may run every tick).
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let non_neg = |v: f64| v.is_finite() && v >= 0.0;
        for i in (0..6).filter(|&i| self.active[i]) {
            if !pos(self.m_d[i]) {
                check_positive(format!("m_d[{i}]"), self.m_d[i])?;
            }
            if !non_neg(self.b_d[i]) {
                check_non_negative(format!("b_d[{i}]"), self.b_d[i])?;
            }
            if !non_neg(self.k_d[i]) {
                check_non_negative(format!("k_d[{i}]"), self.k_d[i])?;
            }
        }
        Ok(())
    }
}

/// How one task axis of an [`ImpedanceFilter`] uses the interaction force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AxisMode {
    /// Pure impedance, eq. (1) of paper 000: `M ë + B ė + K e = F_int − F_des`
    /// (with `F_des = 0`, the default of [`ImpedanceFilter::step`], exactly eq. 1).
    /// In contact with a surface of stiffness `k_e` the steady force depends on
    /// where the surface is: `|F_ss| = K k_e/(K + k_e)·depth` for `F_des = 0`.
    #[default]
    Impedance,
    /// Force tracking (paper 001): the stiffness of this axis is ignored
    /// (treated as 0), so the deviation is driven by the force error alone,
    /// `M ë + B ė = F_int − F_des`. At rest `ë = ė = 0`, hence `F_int = F_des`
    /// wherever the surface actually is (the deviation integrates the force
    /// error, with rate `(F_int − F_des)/B`). Without contact (`F_int = 0`) the
    /// reference moves towards the expected surface at the speed `|F_des|/B`:
    /// ramp `F_des` up only near contact.
    ForceTracking,
}

/// Exact zero-order-hold discretisation of `m ë + b ė + k e = f` over one period.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AxisModel {
    m: f64,
    b: f64,
    k: f64,
    /// Transition matrix `exp(A h)` of the state `[e, ė]`.
    phi: Matrix2<f64>,
    /// Input vector `∫₀ʰ exp(A s) ds · [0, 1/m]ᵀ`.
    gamma: Vector2<f64>,
}

/// `expm1(x)/x`, continuous at 0.
fn phi1(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        x.exp_m1() / x
    }
}

impl AxisModel {
    /// Discretise with period `h` (s). Requires `m > 0`, `b ≥ 0`, `k ≥ 0`, `h > 0`.
    ///
    /// With `α = b/2m`, `ω₀² = k/m`, `δ = α² − ω₀²` and `N = A + αI`
    /// (`N² = δ I`): `exp(A h) = e^{−αh} (C I + S N)`, where
    /// - over-damped (`δ > 0`, `μ = √δ`): `C = cosh μh`, `S = sinh(μh)/μ`, evaluated
    ///   through the eigenvalues `λ₁ = −ω₀²/(α+μ)`, `λ₂ = −α−μ` without overflow or
    ///   cancellation: `e^{−αh}C = (e^{λ₁h} + e^{λ₂h})/2`,
    ///   `e^{−αh}S = −e^{λ₁h}·expm1(−2μh)/(2μ)`;
    /// - under-damped (`δ < 0`, `ν = √−δ`): `C = cos νh`, `S = sin(νh)/ν`;
    /// - critically damped (`δ = 0`, includes `b = k = 0`): `C = 1`, `S = h`.
    ///
    /// `Γ₁ = Φ₀₁/m` exactly. `Γ₀ = (1/m)∫₀ʰ Φ₀₁(s) ds` is evaluated as
    /// `(1 − Φ₀₀)/k` when `ω₀²h² ≥ 10⁻²` (this also makes the discrete steady
    /// state exactly `f/k`); for softer springs as the divided difference
    /// `h(φ₁(λ₁h) − φ₁(λ₂h))/(2μm)` when `bh/m ≥ 1` (then necessarily over-damped);
    /// otherwise by its Taylor series `Σₙ Aⁿ b hⁿ⁺¹/(n+1)!`, whose terms are then
    /// bounded by `1/n!` in scaled units (30 terms: machine precision).
    fn new(m: f64, b: f64, k: f64, h: f64) -> Self {
        let alpha = 0.5 * b / m;
        let w2 = k / m;
        let delta = alpha * alpha - w2;
        let (ce, se) = if delta > 0.0 {
            let mu = delta.sqrt();
            let l1 = -w2 / (alpha + mu);
            let l2 = -alpha - mu;
            let e1 = (l1 * h).exp();
            let e2 = (l2 * h).exp();
            (0.5 * (e1 + e2), -e1 * (-2.0 * mu * h).exp_m1() / (2.0 * mu))
        } else if delta < 0.0 {
            let nu = (-delta).sqrt();
            let d = (-alpha * h).exp();
            (d * (nu * h).cos(), d * (nu * h).sin() / nu)
        } else {
            let d = (-alpha * h).exp();
            (d, d * h)
        };
        let phi = Matrix2::new(ce + alpha * se, se, -w2 * se, ce - alpha * se);
        let g1 = se / m;
        let g0 = if w2 * h * h >= 1e-2 {
            (1.0 - phi[(0, 0)]) / k
        } else if b * h / m >= 1.0 {
            let mu = delta.sqrt();
            let l1 = -w2 / (alpha + mu);
            let l2 = -alpha - mu;
            h * (phi1(l1 * h) - phi1(l2 * h)) / (2.0 * mu * m)
        } else {
            let a = Matrix2::new(0.0, 1.0, -w2, -2.0 * alpha);
            let mut term = Vector2::new(0.0, h / m);
            let mut sum = term;
            for n in 1..30 {
                term = a * term * (h / f64::from(n + 1));
                sum += term;
            }
            sum[0]
        };
        Self {
            m,
            b,
            k,
            phi,
            gamma: Vector2::new(g0, g1),
        }
    }

    fn inactive() -> Self {
        Self {
            m: 1.0,
            b: 0.0,
            k: 0.0,
            phi: Matrix2::zeros(),
            gamma: Vector2::zeros(),
        }
    }
}

/// Deviation `e = x_d − x_r` of the reference from the desired trajectory, task frame.
///
/// Inactive axes are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceOutput {
    /// Deviation `e` (m; rad as a rotation vector), task frame.
    pub e: Vector6<f64>,
    /// Its rate `ė` (m/s; rad/s), task frame.
    pub e_dot: Vector6<f64>,
    /// Its second derivative `ë = (F − B ė − K e)/M` at the new state (m/s²; rad/s²),
    /// task frame, with `F` the force of the step just taken.
    pub e_ddot: Vector6<f64>,
}

/// Exact discrete-time integrator of the target impedance, eq. (1).
///
/// Holds the deviation state `(e, ė)` per task axis. Each [`step`](Self::step)
/// advances it by one period with the interaction force held constant over the
/// period. No allocation after construction.
#[derive(Debug, Clone)]
pub struct ImpedanceFilter {
    params: ImpedanceParams,
    period_s: f64,
    r_task: Rotation3<f64>,
    axes: [AxisModel; 6],
    modes: [AxisMode; 6],
    e: Vector6<f64>,
    e_dot: Vector6<f64>,
}

impl ImpedanceFilter {
    /// A filter at rest (`e = ė = 0`) with period `period_s` (s) and the task
    /// frame equal to the base frame.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] if `params` fails [`ImpedanceParams::validate`]
    /// or `period_s` is not finite and > 0.
    pub fn new(params: ImpedanceParams, period_s: f64) -> Result<Self, ControlError> {
        check_positive("period_s", period_s)?;
        let mut f = Self {
            params,
            period_s,
            r_task: Rotation3::identity(),
            axes: [AxisModel::inactive(); 6],
            modes: [AxisMode::Impedance; 6],
            e: Vector6::zeros(),
            e_dot: Vector6::zeros(),
        };
        f.set_params(params)?;
        Ok(f)
    }

    /// Change the impedance (recomputes the discretisation, keeps the state;
    /// axes that become inactive are zeroed).
    ///
    /// # Errors
    /// As [`ImpedanceParams::validate`]; on error the filter is unchanged.
    pub fn set_params(&mut self, params: ImpedanceParams) -> Result<(), ControlError> {
        params.validate()?;
        self.params = params;
        for i in 0..6 {
            if params.active[i] {
                let k = match self.modes[i] {
                    AxisMode::Impedance => params.k_d[i],
                    AxisMode::ForceTracking => 0.0,
                };
                self.axes[i] = AxisModel::new(params.m_d[i], params.b_d[i], k, self.period_s);
            } else {
                self.axes[i] = AxisModel::inactive();
                self.e[i] = 0.0;
                self.e_dot[i] = 0.0;
            }
        }
        Ok(())
    }

    /// Choose per task axis between pure impedance and force tracking (see
    /// [`AxisMode`]); recomputes the discretisation, keeps the state.
    /// Default: all [`AxisMode::Impedance`].
    pub fn set_axis_modes(&mut self, modes: [AxisMode; 6]) {
        self.modes = modes;
        let p = self.params;
        // The parameters were validated when set; only the stiffness use changes.
        if self.set_params(p).is_err() {
            unreachable!("parameters were validated before");
        }
    }

    /// [`set_axis_modes`](Self::set_axis_modes) in builder form.
    #[must_use]
    pub fn with_axis_modes(mut self, modes: [AxisMode; 6]) -> Self {
        self.set_axis_modes(modes);
        self
    }

    /// The per-axis modes, task frame order `[x, y, z, rx, ry, rz]`.
    #[must_use]
    pub fn axis_modes(&self) -> &[AxisMode; 6] {
        &self.modes
    }

    /// Set the task frame: `r_task` is its rotation in the base frame (e.g. its z
    /// axis is the planned table normal). The state is kept as task-frame numbers.
    pub fn set_task_frame(&mut self, r_task: Rotation3<f64>) {
        self.r_task = r_task;
    }

    /// Rotation of the task frame in the base frame.
    #[must_use]
    pub fn task_frame(&self) -> &Rotation3<f64> {
        &self.r_task
    }

    /// Current parameters.
    #[must_use]
    pub fn params(&self) -> &ImpedanceParams {
        &self.params
    }

    /// Sample period (s).
    #[must_use]
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Zero the deviation state.
    pub fn reset(&mut self) {
        self.e = Vector6::zeros();
        self.e_dot = Vector6::zeros();
    }

    /// Set the deviation state `e` (m; rad) and `ė` (m/s; rad/s), task frame
    /// (inactive axes are forced to 0).
    pub fn set_state(&mut self, e: &Vector6<f64>, e_dot: &Vector6<f64>) {
        for i in 0..6 {
            let on = self.params.active[i];
            self.e[i] = if on { e[i] } else { 0.0 };
            self.e_dot[i] = if on { e_dot[i] } else { 0.0 };
        }
    }

    /// Advance one period with the interaction wrench `f_int_task` (N; N·m,
    /// exerted by the robot on the environment, task-frame components) held
    /// constant over the period. Returns the new deviation.
    pub fn step(&mut self, f_int_task: &Vector6<f64>) -> ImpedanceOutput {
        let mut e_ddot = Vector6::zeros();
        for (i, ax) in self.axes.iter().enumerate() {
            if !self.params.active[i] {
                continue;
            }
            let f = f_int_task[i];
            let x = ax.phi * Vector2::new(self.e[i], self.e_dot[i]) + ax.gamma * f;
            self.e[i] = x[0];
            self.e_dot[i] = x[1];
            e_ddot[i] = (f - ax.b * x[1] - ax.k * x[0]) / ax.m;
        }
        ImpedanceOutput {
            e: self.e,
            e_dot: self.e_dot,
            e_ddot,
        }
    }

    /// Advance one period driven by the force error `f_int_task − f_des_task`
    /// (N; N·m, task frame, both held over the period): on every active axis
    /// `M ë + B ė + K' e = F_int − F_des` with `K' = K` on
    /// [`AxisMode::Impedance`] axes and `K' = 0` on [`AxisMode::ForceTracking`]
    /// axes. `F_des` follows the `F_int` sign convention: a desired 4 N push
    /// down onto a table is `F_des,z = −4`. `step_with_desired(f, 0)` equals `step(f)`.
    pub fn step_with_desired(
        &mut self,
        f_int_task: &Vector6<f64>,
        f_des_task: &Vector6<f64>,
    ) -> ImpedanceOutput {
        self.step(&(f_int_task - f_des_task))
    }

    /// [`step_with_desired`](Self::step_with_desired) with both wrenches in the
    /// base frame (N; N·m, about the tool point), rotated into the task frame first.
    pub fn step_base_with_desired(
        &mut self,
        f_int_base: &Vector6<f64>,
        f_des_base: &Vector6<f64>,
    ) -> ImpedanceOutput {
        let f_task = rotate_to_frame(&self.r_task, &(f_int_base - f_des_base));
        self.step(&f_task)
    }

    /// [`step`](Self::step) with the wrench given in the base frame (N; N·m,
    /// about the tool point); it is rotated into the task frame first.
    pub fn step_base(&mut self, f_int_base: &Vector6<f64>) -> ImpedanceOutput {
        let f_task = rotate_to_frame(&self.r_task, f_int_base);
        self.step(&f_task)
    }

    /// Form the reference `x_r` (base frame) from the desired state `x_d` and a
    /// deviation, with `E = R_task·e` etc. the deviation rotated to the base frame:
    ///
    /// - translation: `p_r = p_d − E_lin`, `v_r = v_d − Ė_lin`, `a_r = a_d − Ë_lin`;
    /// - orientation: `R_r = exp([φ]×)·R_d` with `φ = −E_rot`, so that
    ///   [`rot_err`](crate::spatial::rot_err)`(R_d, R_r) = E_rot` exactly (the
    ///   rotational impedance acts on this proper, geodesic orientation error,
    ///   not on Euler-angle differences). Its exact derivatives (spatial angular
    ///   velocity and acceleration, [`so3_left_jacobian`]):
    ///   `ω_r = J_l(φ) φ̇ + exp(φ) ω_d`,
    ///   `α_r = J_l(φ) φ̈ + J̇_l(φ) φ̇ + (J_l(φ) φ̇) × (exp(φ) ω_d) + exp(φ) α_d`,
    ///   with `φ̇ = −Ė_rot`, `φ̈ = −Ë_rot`. For small `E_rot` these reduce to
    ///   `ω_d − Ė_rot` and `α_d − Ë_rot`.
    ///
    /// The task frame is taken as constant in time. The impedance itself
    /// (see [`step`](Self::step)) is integrated in these exponential
    /// coordinates: `M_d ë + B_d ė + K_d e = m_int` per task axis on the
    /// rotation vector `e_rot`, so `K_d` is a proper rotational spring
    /// (isotropic `K_d` gives a restoring moment along the rotation axis).
    #[must_use]
    pub fn reference(&self, desired: &CartesianState, dev: &ImpedanceOutput) -> CartesianState {
        let e = rotate_from_frame(&self.r_task, &dev.e);
        let e_dot = rotate_from_frame(&self.r_task, &dev.e_dot);
        let e_ddot = rotate_from_frame(&self.r_task, &dev.e_ddot);
        let lin = |v: &Vector6<f64>| -> Vector3<f64> { v.fixed_rows::<3>(0).into_owned() };
        let ang = |v: &Vector6<f64>| -> Vector3<f64> { v.fixed_rows::<3>(3).into_owned() };
        let phi = -ang(&e);
        let phi_dot = -ang(&e_dot);
        let phi_ddot = -ang(&e_ddot);
        let a = rot_exp(&phi);
        let jl = so3_left_jacobian(&phi);
        let w_a = jl * phi_dot;
        let w_d = a * ang(&desired.twist);
        let omega = w_a + w_d;
        let alpha = jl * phi_ddot
            + so3_left_jacobian_dot_times(&phi, &phi_dot)
            + w_a.cross(&w_d)
            + a * ang(&desired.accel);
        let mut pose = desired.pose;
        pose.translation.vector -= lin(&e);
        pose.rotation = UnitQuaternion::from_rotation_matrix(&a) * desired.pose.rotation;
        let v = lin(&desired.twist) - lin(&e_dot);
        let acc = lin(&desired.accel) - lin(&e_ddot);
        CartesianState {
            pose,
            twist: Vector6::new(v.x, v.y, v.z, omega.x, omega.y, omega.z),
            accel: Vector6::new(acc.x, acc.y, acc.z, alpha.x, alpha.y, alpha.z),
        }
    }

    /// [`reference`](Self::reference) in a task frame that turns at the
    /// angular velocity `omega_frame_rad_s` (base frame, rad/s, constant over
    /// the tick): the translational deviation `E = R_task(t)·e` then has the
    /// exact derivatives `Ė = R_task·ė + ω×E` and
    /// `Ë = R_task·ë + 2ω×(R_task·ė) + ω×(ω×E)`, so
    /// `v_r = v_d − Ė`, `a_r = a_d − Ë` (a path whose contact normal turns
    /// with it, e.g. a circle pressed against a ring's wall).
    ///
    /// The rotational part is that of [`reference`](Self::reference): exact
    /// while the rotational deviation is zero (no compliant rotation), which
    /// is what a caller with a turning frame must ensure.
    #[must_use]
    pub fn reference_turning(
        &self,
        desired: &CartesianState,
        dev: &ImpedanceOutput,
        omega_frame_rad_s: &Vector3<f64>,
    ) -> CartesianState {
        let mut r = self.reference(desired, dev);
        let lin = |v: &Vector6<f64>| self.r_task * Vector3::new(v[0], v[1], v[2]);
        let (e, e_dot) = (lin(&dev.e), lin(&dev.e_dot));
        let w = omega_frame_rad_s;
        let dv = w.cross(&e);
        let da = 2.0 * w.cross(&e_dot) + w.cross(&dv);
        for i in 0..3 {
            r.twist[i] -= dv[i];
            r.accel[i] -= da[i];
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::rot_err;
    use approx::assert_relative_eq;
    use nalgebra::{Isometry3, Translation3};

    /// Analytic zero-state step response of `m ë + b ė + k e = f`.
    fn analytic_step(m: f64, b: f64, k: f64, f: f64, t: f64) -> (f64, f64) {
        let alpha = 0.5 * b / m;
        if k == 0.0 {
            if b == 0.0 {
                return (0.5 * f * t * t / m, f * t / m);
            }
            let a = b / m;
            return (
                f / b * (t - (1.0 - (-a * t).exp()) / a),
                f / b * (1.0 - (-a * t).exp()),
            );
        }
        let w2 = k / m;
        let delta = alpha * alpha - w2;
        let ss = f / k;
        if delta < 0.0 {
            let nu = (-delta).sqrt();
            let d = (-alpha * t).exp();
            let e = ss * (1.0 - d * ((nu * t).cos() + alpha / nu * (nu * t).sin()));
            let v = ss * d * (w2 / nu) * (nu * t).sin();
            (e, v)
        } else if delta == 0.0 {
            let d = (-alpha * t).exp();
            (
                ss * (1.0 - d * (1.0 + alpha * t)),
                ss * d * alpha * alpha * t,
            )
        } else {
            let mu = delta.sqrt();
            let (l1, l2) = (-alpha + mu, -alpha - mu);
            let e = ss * (1.0 - (l2 * (l1 * t).exp() - l1 * (l2 * t).exp()) / (l2 - l1));
            let v = ss * (-(l1 * l2) * ((l1 * t).exp() - (l2 * t).exp()) / (l2 - l1));
            (e, v)
        }
    }

    fn one_axis(m: f64, b: f64, k: f64) -> ImpedanceParams {
        let mut p = ImpedanceParams::new(
            Vector6::repeat(1.0),
            Vector6::repeat(1.0),
            Vector6::repeat(1.0),
        );
        p.active = [false, false, true, false, false, false];
        p.m_d[2] = m;
        p.b_d[2] = b;
        p.k_d[2] = k;
        p
    }

    #[test]
    fn step_response_matches_analytic() {
        let h = 1e-3;
        // (m, b, k): under-, critically, over-damped, no spring, no spring no damper.
        let cases = [
            (2.0, 40.0, 1000.0),
            (1.0, 2.0 * 1000f64.sqrt(), 1000.0),
            (1.0, 400.0, 1000.0),
            (2.0, 30.0, 0.0),
            (2.0, 0.0, 0.0),
            (1.0, 0.0, 500.0),
        ];
        for (m, b, k) in cases {
            let mut filt = ImpedanceFilter::new(one_axis(m, b, k), h).unwrap();
            let f = -10.0;
            let mut force = Vector6::zeros();
            force[2] = f;
            for n in 1..=2000 {
                let out = filt.step(&force);
                let t = f64::from(n) * h;
                let (e, v) = analytic_step(m, b, k, f, t);
                assert!(
                    (out.e[2] - e).abs() < 1e-9,
                    "{m} {b} {k} t={t}: {} vs {e}",
                    out.e[2]
                );
                assert!(
                    (out.e_dot[2] - v).abs() < 1e-9,
                    "{m} {b} {k} t={t}: {} vs {v}",
                    out.e_dot[2]
                );
                assert_relative_eq!(out.e_ddot[2], (f - b * v - k * e) / m, epsilon = 1e-6);
                for i in [0, 1, 3, 4, 5] {
                    assert_eq!(out.e[i], 0.0);
                }
            }
        }
    }

    /// Reference by RK4 with many substeps, for the soft-spring regimes.
    fn rk4(m: f64, b: f64, k: f64, x: Vector2<f64>, f: f64, h: f64, sub: usize) -> Vector2<f64> {
        let d = |x: Vector2<f64>| Vector2::new(x[1], (f - b * x[1] - k * x[0]) / m);
        let dt = h / sub as f64;
        let mut x = x;
        for _ in 0..sub {
            let k1 = d(x);
            let k2 = d(x + k1 * (dt / 2.0));
            let k3 = d(x + k2 * (dt / 2.0));
            let k4 = d(x + k3 * dt);
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        x
    }

    #[test]
    fn zoh_exact_in_all_regimes() {
        let h = 1e-3;
        // Each case lands in a different branch of Γ₀ and Φ.
        let cases = [
            (1.0, 20.0, 1e4), // (1−Φ₀₀)/k, under-damped
            (1.0, 5e3, 1e-3), // divided difference, stiff damping, soft spring
            (1.0, 5.0, 1e-3), // Taylor, soft spring
            (3.0, 0.0, 1e-6), // Taylor, under-damped, nearly free
            (1.0, 1e5, 0.0),  // divided difference with λ₁ = 0
        ];
        for (m, b, k) in cases {
            let model = AxisModel::new(m, b, k, h);
            let mut x = Vector2::new(0.01, -0.2);
            let mut xr = x;
            for n in 0..200 {
                let f = (f64::from(n) * 0.37).sin() * 5.0;
                x = model.phi * x + model.gamma * f;
                xr = rk4(m, b, k, xr, f, h, 5000);
                let scale = xr.norm().max(1e-3);
                assert!(
                    (x - xr).norm() < 1e-9 * scale,
                    "{m} {b} {k} n={n}: {x} vs {xr}"
                );
            }
        }
    }

    #[test]
    fn gamma_continuous_across_branches() {
        let h = 1e-3;
        let m = 1.0;
        // Around ω₀²h² = 1e-2 (k = 1e4), with b h/m < 1.
        let below = AxisModel::new(m, 10.0, 1e4 * (1.0 - 1e-12), h);
        let above = AxisModel::new(m, 10.0, 1e4 * (1.0 + 1e-12), h);
        assert_relative_eq!(below.gamma[0], above.gamma[0], max_relative = 1e-10);
        // Around b h/m = 1 with a soft spring.
        let below = AxisModel::new(m, 1000.0 * (1.0 - 1e-12), 1.0, h);
        let above = AxisModel::new(m, 1000.0 * (1.0 + 1e-12), 1.0, h);
        assert_relative_eq!(below.gamma[0], above.gamma[0], max_relative = 1e-10);
    }

    #[test]
    fn steady_state_and_sign() {
        let p = ImpedanceParams::new(
            Vector6::new(2.0, 2.0, 2.0, 0.2, 0.2, 0.2),
            Vector6::new(120.0, 120.0, 120.0, 6.0, 6.0, 6.0),
            Vector6::new(1000.0, 1000.0, 1000.0, 50.0, 50.0, 50.0),
        );
        let mut filt = ImpedanceFilter::new(p, 1e-3).unwrap();
        // Robot pressing down on the table with 10 N: F_int,z = −10 N.
        let f = Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.5);
        let mut out = filt.step_base(&f);
        for _ in 0..5000 {
            out = filt.step_base(&f);
        }
        assert_relative_eq!(out.e[2], -0.01, epsilon = 1e-12);
        assert_relative_eq!(out.e[5], 0.01, epsilon = 1e-12);
        let desired = CartesianState::at_rest(Isometry3::from_parts(
            Translation3::new(0.4, 0.0, 0.1),
            UnitQuaternion::from_euler_angles(3.1, 0.0, 0.2),
        ));
        let r = filt.reference(&desired, &out);
        // x_r = x_d − e: the reference moves up by 1 cm, away from the table.
        assert_relative_eq!(r.pose.translation.z, 0.11, epsilon = 1e-12);
        let de = rot_err(
            &desired.pose.rotation.to_rotation_matrix(),
            &r.pose.rotation.to_rotation_matrix(),
        );
        assert_relative_eq!(de, Vector3::new(0.0, 0.0, 0.01), epsilon = 1e-12);
    }

    #[test]
    fn a_turning_frame_gives_the_exact_derivatives_of_the_reference() {
        // a deviation held constant in a frame turning about z at w: the base
        // frame reference p_r(t) = p_d − R(t)·e must have v_r, a_r equal to the
        // numerical derivatives of p_r
        let mut filt = ImpedanceFilter::new(
            ImpedanceParams::new(
                Vector6::repeat(1.0),
                Vector6::repeat(10.0),
                Vector6::zeros(),
            ),
            1e-3,
        )
        .unwrap();
        let w = 1.3;
        let omega = Vector3::new(0.0, 0.0, w);
        let dev = ImpedanceOutput {
            e: Vector6::new(0.01, -0.02, 0.005, 0.0, 0.0, 0.0),
            e_dot: Vector6::new(0.1, 0.05, 0.0, 0.0, 0.0, 0.0),
            e_ddot: Vector6::new(-0.2, 0.3, 0.1, 0.0, 0.0, 0.0),
        };
        let desired = CartesianState {
            pose: Isometry3::identity(),
            twist: Vector6::zeros(),
            accel: Vector6::zeros(),
        };
        // e(t) = e + ė t + ë t²/2 in the frame R(t) = Rz(w t)
        let p_r = |filt: &mut ImpedanceFilter, t: f64| {
            filt.set_task_frame(Rotation3::from_axis_angle(&Vector3::z_axis(), w * t));
            let d = ImpedanceOutput {
                e: dev.e + dev.e_dot * t + dev.e_ddot * (0.5 * t * t),
                e_dot: dev.e_dot + dev.e_ddot * t,
                e_ddot: dev.e_ddot,
            };
            filt.reference_turning(&desired, &d, &omega)
        };
        let h = 1e-4;
        let (before, now, after) = (p_r(&mut filt, -h), p_r(&mut filt, 0.0), p_r(&mut filt, h));
        let pos = |s: &CartesianState| s.pose.translation.vector;
        let v_num = (pos(&after) - pos(&before)) / (2.0 * h);
        let a_num = (pos(&after) - 2.0 * pos(&now) + pos(&before)) / (h * h);
        for i in 0..3 {
            assert_relative_eq!(now.twist[i], v_num[i], epsilon = 1e-8);
            assert_relative_eq!(now.accel[i], a_num[i], epsilon = 1e-5);
        }
        // and the fixed-frame reference misses the turning terms
        let fixed = filt.reference(&desired, &dev);
        assert!((fixed.twist.fixed_rows::<3>(0) - now.twist.fixed_rows::<3>(0)).norm() > 1e-3);
    }

    #[test]
    fn task_frame_rotates_force_and_deviation() {
        // Only the task z axis is compliant; the task z axis is the base −y axis.
        let mut p = one_axis(1.0, 60.0, 1000.0);
        p.active = [true, true, true, false, false, false];
        p.k_d = Vector6::new(1e5, 1e5, 1000.0, 0.0, 0.0, 0.0);
        p.b_d = Vector6::new(1e3, 1e3, 60.0, 0.0, 0.0, 0.0);
        let mut filt = ImpedanceFilter::new(p, 1e-3).unwrap();
        let r_task = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        assert_relative_eq!(r_task * Vector3::z(), -Vector3::y(), epsilon = 1e-15);
        filt.set_task_frame(r_task);
        let f_base = Vector6::new(0.0, 10.0, 0.0, 0.0, 0.0, 0.0); // along −task z
        let mut out = filt.step_base(&f_base);
        for _ in 0..5000 {
            out = filt.step_base(&f_base);
        }
        assert_relative_eq!(out.e[2], -0.01, epsilon = 1e-12);
        let desired = CartesianState::at_rest(Isometry3::identity());
        let r = filt.reference(&desired, &out);
        // The robot pushes along base +y; R_task·e = (0, 0.01, 0), so p_r = p_d − R_task·e
        // moves 1 cm along base −y, away from the environment.
        assert_relative_eq!(
            r.pose.translation.vector,
            Vector3::new(0.0, -0.01, 0.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn validate_rejects_bad_params() {
        let mut p = one_axis(1.0, 1.0, 1.0);
        p.m_d[2] = 0.0;
        assert!(matches!(
            ImpedanceFilter::new(p, 1e-3),
            Err(ControlError::InvalidParam { ref name, .. }) if name == "m_d[2]"
        ));
        let mut p = one_axis(1.0, 1.0, 1.0);
        p.k_d[2] = -1.0;
        assert!(p.validate().is_err());
        // Inactive axes are not checked.
        let mut p = one_axis(1.0, 1.0, 1.0);
        p.m_d[0] = f64::NAN;
        assert!(p.validate().is_ok());
        assert!(ImpedanceFilter::new(one_axis(1.0, 1.0, 1.0), 0.0).is_err());
    }
}

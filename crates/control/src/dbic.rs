//! Dynamics-based impedance control (DB-IC): Hogan's Cartesian impedance
//! control with the nominal model, the other family paper 000 names.
//!
//! Instead of shaping a reference `x_r` for a position loop, DB-IC imposes
//! the target impedance of eq. (1) on the *actual* tool motion `x` through the
//! model. On the task rows (square task Jacobian `J`, `e = x_d − x`,
//! `ė = ẋ_d − ẋ`, `F_int` the wrench the robot exerts on the environment):
//!
//! ```text
//! ẍ_cmd = ẍ_d + M_d⁻¹ (B_d ė + K_d e − F_int)               (desired closed loop)
//! q̈_cmd = J⁻¹ (ẍ_cmd − J̇ q̇)
//! τ     = M̃(q) q̈_cmd + C̃(q,q̇) q̇ + g̃(q) + D̃ q̇ + J₆ᵀ F_int
//!       = Jᵀ [Λ̃ (ẍ_cmd − J̇q̇) + μ̃] + J₆ᵀ F_int,   Λ̃ = J⁻ᵀ M̃ J⁻¹
//! ```
//!
//! (tilde: the controller's [`NominalModel`]). With an exact model the robot
//! dynamics `M q̈ + h = τ − J₆ᵀ F_int` give `q̈ = q̈_cmd`, hence
//! `M_d (ẍ_d − ẍ) + B_d (ẋ_d − ẋ) + K_d (x_d − x) = F_int` exactly: eq. (1)
//! with `x` in place of `x_r`. Model error enters directly: e.g. a gravity
//! error `Δg = g − g̃` leaves the static error
//! `K_d e − F_int = M_d J M̃⁻¹ Δg = M_d Λ̃⁻¹ J⁻ᵀ Δg`.
//! `J₆ᵀ F_int` uses the full measured wrench (all six components), the
//! impedance only its task rows.
//!
//! Use: the [`TaskTarget`] given to [`DbIc`] is the *desired* trajectory
//! `x_d` (no [`ImpedanceFilter`](crate::ImpedanceFilter) in front, or one
//! with all axes inactive). Orientation rows use `e = rot_err(R_d, R)` and
//! `ė = ω_d − ω`. `J̇ q̇` is the exact tool-point bias acceleration
//! ([`NominalModel::tip_bias_acceleration`]). `J⁻¹` is LU or, near a
//! singularity, the damped inverse (same rule as [`crate::Tdc`]).
//!
//! Per tick one forward pass of the model gives `M̃` (composite rigid
//! bodies), the bias (Newton–Euler), `J̇ q̇` and, when the model's joints and
//! tool offset are the chain's (a model built by
//! [`NominalModel::from_chain`] of that chain), the tool pose and the
//! Jacobian too, the same figures as [`Chain::fk_jacobian`]; otherwise the
//! chain's own are computed. `M̃` is never inverted, `J` once.

use nalgebra::{SVector, Vector6};

use crate::dynamics::NominalModel;
use crate::error::{check_non_negative, check_positive, ControlError};
use crate::kinematics::Chain;
use crate::task::TaskRows;
use crate::tdc::{invert_task_jacobian, DEFAULT_COND_MAX, DEFAULT_DLS_LAMBDA};
use crate::traits::{InnerLoop, InnerOutput, JointMeasurement, TaskTarget};

/// Parameters of [`DbIc`]: the target impedance on the task rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DbIcParams<const N: usize> {
    /// Desired inertia `M_d` per task row (kg; kg·m²), > 0.
    pub m_d: SVector<f64, N>,
    /// Desired damping `B_d` (N·s/m; N·m·s/rad), ≥ 0.
    pub b_d: SVector<f64, N>,
    /// Desired stiffness `K_d` (N/m; N·m/rad), ≥ 0.
    pub k_d: SVector<f64, N>,
    /// Condition-number estimate of `J` above which the damped inverse is used (≥ 1).
    pub cond_max: f64,
    /// Damping `λ` of the damped inverse at a singularity (> 0, units of `J`).
    pub dls_lambda: f64,
}

impl<const N: usize> DbIcParams<N> {
    /// Parameters with the default singularity handling of TDC.
    #[must_use]
    pub fn new(m_d: SVector<f64, N>, b_d: SVector<f64, N>, k_d: SVector<f64, N>) -> Self {
        Self {
            m_d,
            b_d,
            k_d,
            cond_max: DEFAULT_COND_MAX,
            dls_lambda: DEFAULT_DLS_LAMBDA,
        }
    }

    /// Check the ranges documented on the fields.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] naming the first offending entry.
    pub fn validate(&self) -> Result<(), ControlError> {
        for i in 0..N {
            check_positive(format!("m_d[{i}]"), self.m_d[i])?;
            check_non_negative(format!("b_d[{i}]"), self.b_d[i])?;
            check_non_negative(format!("k_d[{i}]"), self.k_d[i])?;
        }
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

/// Output of [`DbIc::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DbIcOutput<const N: usize> {
    /// Joint torque command (N·m; N).
    pub tau_nm: SVector<f64, N>,
    /// `e = x_d − x` on the task rows (m; rad).
    pub e: SVector<f64, N>,
    /// `ė = ẋ_d − ẋ` (m/s; rad/s).
    pub e_dot: SVector<f64, N>,
    /// Commanded task acceleration `ẍ_cmd` (m/s²; rad/s²).
    pub xdd_cmd: SVector<f64, N>,
    /// Whether the damped inverse replaced `J⁻¹`.
    pub dls_active: bool,
}

/// Dynamics-based impedance control; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct DbIc<const N: usize> {
    params: DbIcParams<N>,
    rows: TaskRows<N>,
    model: NominalModel<N>,
}

impl<const N: usize> DbIc<N> {
    /// DB-IC on task rows `rows` with the controller's model `model`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] for invalid parameters or rows.
    pub fn new(
        params: DbIcParams<N>,
        rows: impl Into<TaskRows<N>>,
        model: NominalModel<N>,
    ) -> Result<Self, ControlError> {
        let rows = rows.into();
        params.validate()?;
        rows.validate()?;
        Ok(Self {
            params,
            rows,
            model,
        })
    }

    /// Parameters.
    #[must_use]
    pub fn params(&self) -> &DbIcParams<N> {
        &self.params
    }

    /// Replace the target impedance (e.g. from a fuzzy regulator).
    ///
    /// # Errors
    /// As [`DbIcParams::validate`]; on error nothing changes.
    pub fn set_params(&mut self, params: DbIcParams<N>) -> Result<(), ControlError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// The controller's model.
    #[must_use]
    pub fn model(&self) -> &NominalModel<N> {
        &self.model
    }

    /// One tick. `target` is the desired trajectory `x_d` on the task rows;
    /// `f_int_base` the measured wrench the robot exerts on the environment
    /// (N; N·m about the tool point), base frame.
    pub fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> DbIcOutput<N> {
        let p = &self.params;
        let (q, qd) = (&meas.q_rad, &meas.qd_rad_s);

        // M, bias, J̇q̇ and, for a model of this chain, the tool pose and the
        // Jacobian from one forward pass of the nominal model
        let mut d = self.model.dynamics_terms_with_kinematics(q, qd);
        if !self.model.has_kinematics_of(chain) {
            (d.tip_pose, d.jacobian) = chain.fk_jacobian(q);
        }
        let (x, j6) = (&d.tip_pose, &d.jacobian);
        let j = self.rows.jacobian(j6);
        let (j_inv, dls) = invert_task_jacobian(&j, p.cond_max, p.dls_lambda);
        let e = self.rows.error(&target.x_r, x, q);
        let e_dot = target.v_r - j * qd;
        let f_int = self.rows.select(f_int_base);
        let xdd_cmd = target.a_r
            + (p.b_d.component_mul(&e_dot) + p.k_d.component_mul(&e) - f_int).component_div(&p.m_d);
        let jdqd = self.rows.select(&d.tip_bias);
        let qdd_cmd = j_inv * (xdd_cmd - jdqd);
        let tau = d.mass * qdd_cmd + d.bias + j6.transpose() * f_int_base;
        DbIcOutput {
            tau_nm: tau,
            e,
            e_dot,
            xdd_cmd,
            dls_active: dls,
        }
    }
}

impl<const N: usize> InnerLoop<N> for DbIc<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let o = DbIc::update(self, chain, meas, target, f_int_base);
        InnerOutput {
            tau_nm: o.tau_nm,
            e: o.e,
        }
    }

    fn reset(&mut self) {}

    fn name(&self) -> &'static str {
        "dbic"
    }
}

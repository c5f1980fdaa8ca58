//! The interface shared by all outer loops, and the built-in one.
//!
//! An outer loop turns the desired motion `x_d`, the task frame and the
//! measured interaction wrench `F_int` (and a desired force) into the
//! reference `x_r` that the inner loop tracks. The built-in
//! [`ImpedanceOuterLoop`] is the target impedance of eq. (1) (paper 000),
//! optionally driven by the force error on the task frame's z (force
//! tracking, paper 001) and with its `B_d`, `K_d` regulated by the fuzzy
//! impedance regulator (paper 001).

use nalgebra::{Isometry3, Rotation3, Vector3, Vector6};

use crate::fuzzy_impedance::FuzzyImpedanceRegulator;
use crate::impedance::{AxisMode, ImpedanceFilter, ImpedanceOutput, ImpedanceParams};
use crate::spatial::CartesianState;
use crate::ControlError;

/// What an outer loop is given at one control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuterInput {
    /// The desired motion `x_d`: pose (m), twist `[v; ω]` and its derivative,
    /// base frame.
    pub desired: CartesianState,
    /// The task frame's rotation in the base frame; its z is the planned
    /// contact's outward surface normal.
    pub task_frame: Rotation3<f64>,
    /// The task frame's angular velocity, base frame, rad/s, while it turns
    /// with the path (a circle pressed against a ring's wall); `None` for a
    /// fixed task frame.
    pub task_frame_omega_rad_s: Option<Vector3<f64>>,
    /// The measured tool pose: forward kinematics of the encoders, base frame (m).
    pub pose: Isometry3<f64>,
    /// The measured interaction wrench `F_int` `[force (N); moment (N·m)]`
    /// the robot exerts on the environment, base frame, moment about the
    /// tool point (pressing down on a table gives `F_int,z < 0`).
    pub f_int_base: Vector6<f64>,
    /// The desired normal force, N (pressing is positive: along −z of the
    /// task frame), where the plan expects contact; 0 elsewhere and when the
    /// scenario asks for no force.
    pub f_des_n: f64,
}

/// An outer loop of position-based impedance control: `x_r` from `x_d`,
/// the task frame and the sensed force.
///
/// Implementations are constructed once; `update` must not allocate.
pub trait OuterLoop {
    /// One control tick: the reference `x_r` (base frame, as
    /// [`CartesianState`]) the inner loop tracks at this tick.
    fn update(&mut self, input: &OuterInput) -> CartesianState;

    /// Forget all history (the next `update` is treated as the first tick).
    fn reset(&mut self);

    /// A short, stable name for logs (e.g. `"impedance"`).
    fn name(&self) -> &'static str;
}

/// The built-in outer loop: the target impedance `M_d ë + B_d ė + K_d e =
/// F_int − F_des` per task-frame axis with `e = x_d − x_r`
/// ([`ImpedanceFilter`]), `F_des = 0` unless it tracks a force.
///
/// Each tick forms `x_r` from `x_d` and the deviation of the previous tick
/// ([`ImpedanceFilter::reference`], or
/// [`reference_turning`](ImpedanceFilter::reference_turning) while the task
/// frame turns), lets the fuzzy regulator (if any) set `B_d`, `K_d` from
/// the error `R_taskᵀ(x_r − x)`, then advances the deviation with this
/// tick's `F_int`.
#[derive(Debug, Clone)]
pub struct ImpedanceOuterLoop {
    filter: ImpedanceFilter,
    regulator: Option<FuzzyImpedanceRegulator>,
    force_tracking: bool,
    dev: ImpedanceOutput,
}

impl ImpedanceOuterLoop {
    /// The pure impedance `params` (eq. 1) at period `period_s` (s), at rest.
    ///
    /// # Errors
    /// As [`ImpedanceFilter::new`].
    pub fn new(params: ImpedanceParams, period_s: f64) -> Result<Self, ControlError> {
        Ok(Self {
            filter: ImpedanceFilter::new(params, period_s)?,
            regulator: None,
            force_tracking: false,
            dev: ImpedanceOutput {
                e: Vector6::zeros(),
                e_dot: Vector6::zeros(),
                e_ddot: Vector6::zeros(),
            },
        })
    }

    /// Track the desired force [`OuterInput::f_des_n`] along the task frame's
    /// z ([`AxisMode::ForceTracking`] there: no stiffness, `F_int = F_des` at
    /// rest wherever the surface is), paper 001.
    #[must_use]
    pub fn with_force_tracking(mut self) -> Self {
        let mut modes = [AxisMode::Impedance; 6];
        modes[2] = AxisMode::ForceTracking;
        self.filter.set_axis_modes(modes);
        self.force_tracking = true;
        self
    }

    /// Regulate `B_d` and `K_d` with `regulator` every tick (paper 001).
    #[must_use]
    pub fn with_regulator(mut self, regulator: FuzzyImpedanceRegulator) -> Self {
        self.regulator = Some(regulator);
        self
    }

    /// The impedance filter (its current parameters, task frame, state).
    #[must_use]
    pub fn filter(&self) -> &ImpedanceFilter {
        &self.filter
    }
}

impl OuterLoop for ImpedanceOuterLoop {
    fn update(&mut self, input: &OuterInput) -> CartesianState {
        let filter = &mut self.filter;
        filter.set_task_frame(input.task_frame);
        let reference = match &input.task_frame_omega_rad_s {
            Some(w) => filter.reference_turning(&input.desired, &self.dev, w),
            None => filter.reference(&input.desired, &self.dev),
        };
        if let Some(reg) = self.regulator.as_mut() {
            // the error the regulator sees is zero at the designed steady state:
            // e = R_taskᵀ(x_r − x) = R_taskᵀ(x_d − x) − e_filter (the deviation the
            // impedance prescribes), not x_d − x, which in contact stays at the press
            // depth (x_d is deliberately below the surface)
            let e_base = reference.pose.translation.vector - input.pose.translation.vector;
            let e_lin = input.task_frame.transpose() * e_base;
            let e_task = Vector6::new(e_lin.x, e_lin.y, e_lin.z, 0.0, 0.0, 0.0);
            // validated regulator parameters always pass the filter's check;
            // were they refused, the filter keeps its parameters
            let _ = reg.apply(filter, &e_task);
        }
        self.dev = if self.force_tracking {
            let f = -(input.task_frame * Vector3::z()) * input.f_des_n;
            let f_des_base = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
            filter.step_base_with_desired(&input.f_int_base, &f_des_base)
        } else {
            filter.step_base(&input.f_int_base)
        };
        reference
    }

    fn reset(&mut self) {
        self.filter.reset();
        if let Some(reg) = self.regulator.as_mut() {
            reg.reset();
        }
        self.dev.e.fill(0.0);
        self.dev.e_dot.fill(0.0);
        self.dev.e_ddot.fill(0.0);
    }

    fn name(&self) -> &'static str {
        match (self.force_tracking, self.regulator.is_some()) {
            (false, false) => "impedance",
            (false, true) => "fuzzy_impedance",
            (true, false) => "force_tracking",
            (true, true) => "fuzzy_force_tracking",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn params() -> ImpedanceParams {
        let mut p = ImpedanceParams::new(
            Vector6::repeat(2.0),
            Vector6::repeat(200.0),
            Vector6::repeat(1000.0),
        );
        p.active = [false, false, true, false, false, false];
        p
    }

    fn input(f_z: f64, f_des_n: f64) -> OuterInput {
        OuterInput {
            desired: CartesianState::at_rest(Isometry3::identity()),
            task_frame: Rotation3::identity(),
            task_frame_omega_rad_s: None,
            pose: Isometry3::identity(),
            f_int_base: Vector6::new(0.0, 0.0, f_z, 0.0, 0.0, 0.0),
            f_des_n,
        }
    }

    #[test]
    fn settles_at_the_impedance_deflection() {
        // pressing with F_int,z = −10 N: e_z → F/K = −0.01 m, x_r = x_d − e above x_d
        let mut outer = ImpedanceOuterLoop::new(params(), 1e-3).unwrap();
        let mut x_r = CartesianState::at_rest(Isometry3::identity());
        for _ in 0..5000 {
            x_r = outer.update(&input(-10.0, 0.0));
        }
        assert_relative_eq!(x_r.pose.translation.vector.z, 0.01, epsilon = 1e-9);
        assert_eq!(outer.name(), "impedance");
    }

    #[test]
    fn force_tracking_is_at_rest_only_at_the_desired_force() {
        // at F_int = F_des the deviation stays 0; 1 N off it, the reference keeps moving
        let mut outer = ImpedanceOuterLoop::new(params(), 1e-3)
            .unwrap()
            .with_force_tracking();
        for _ in 0..100 {
            let x_r = outer.update(&input(-10.0, 10.0));
            assert_eq!(x_r.pose.translation.vector.z, 0.0);
        }
        let mut z = 0.0;
        for _ in 0..2000 {
            z = outer.update(&input(-9.0, 10.0)).pose.translation.vector.z;
        }
        // M ë + B ė = F_int − F_des = +1 N along z: ė → 1/200 m/s, x_r falls with −ė
        assert_relative_eq!(
            outer.update(&input(-9.0, 10.0)).twist[2],
            -1.0 / 200.0,
            epsilon = 1e-6
        );
        assert!(z < -0.009, "{z}");
        outer.reset();
        assert_eq!(
            outer.update(&input(-10.0, 10.0)).pose.translation.vector.z,
            0.0
        );
    }
}

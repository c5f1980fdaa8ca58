//! Elastic joints: each joint's motor and link sides coupled by a torsional spring (the
//! harmonic drive's stiffness), the motor inertia on the motor side, the encoders on
//! the motor side.
//!
//! The model is Spong's reduced elastic-joint model (the rotor's kinetic energy is that
//! of its own spin, as MuJoCo's `armature` assumes for a rigid joint):
//!
//! `M(q) q̈ + c(q, q̇) + g(q) = k (θ − q) + c_s (θ̇ − q̇)`,
//! `J θ̈ + k (θ − q) + c_s (θ̇ − q̇) = τ`,
//!
//! with q the link-side joint angle (MuJoCo's joint, which keeps its name, so the truth
//! and the metrics are unchanged), θ the motor angle reflected through the gear (rad at
//! the joint), J the reflected rotor inertia (the joint's `armature`, moved off the link
//! joint), k the joint stiffness (N·m/rad) and c_s an optional structural damping
//! (N·m·s/rad). The motor torque τ drives the rotor; the controller reads θ and θ̇.
//!
//! Integration, once per physics step and before `mj_step2`: the coupling torque of the
//! current state goes to the link joint through `qfrc_applied` (its `−c_s q̇` part is
//! added to the link joint's damping, which MuJoCo's Euler integrator treats
//! implicitly), and the rotor advances by semi-implicit Euler with its own share of the
//! damping implicit, matching MuJoCo's own scheme. The spring is explicit: the fastest
//! link-side mode (the wrist, ≈ √(k/I_link)) must satisfy ω·dt < 2 (with the M1013's
//! 3e4 N·m/rad wrist stiffness and 0.5 ms steps it does). A robot's drive stiffness
//! comes from its description (`[world] joint_stiffness_nm_rad`), never from the code.

use implab_mujoco::Model;

use crate::scene::Scene;
use crate::SimError;

/// The elastic-joint parameters, one entry per robot joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointElasticity {
    /// Joint (drive) stiffness k per joint, N·m/rad, > 0.
    pub stiffness_nm_rad: Vec<f64>,
    /// Structural damping c_s between motor and link per joint, N·m·s/rad, ≥ 0.
    pub damping_nm_s_rad: Vec<f64>,
    /// Reflected rotor inertia J per joint (rotor inertia × gear²), kg·m², > 0.
    pub rotor_inertia_kg_m2: Vec<f64>,
}

impl JointElasticity {
    /// Checks every value.
    ///
    /// # Errors
    /// [`SimError::Scene`] naming the first bad value.
    pub fn validate(&self) -> Result<(), SimError> {
        let n = self.rotor_inertia_kg_m2.len();
        if self.stiffness_nm_rad.len() != n || self.damping_nm_s_rad.len() != n {
            return Err(SimError::Scene {
                message: format!(
                    "elastic joints: {} stiffnesses and {} dampings for {n} joints",
                    self.stiffness_nm_rad.len(),
                    self.damping_nm_s_rad.len()
                ),
            });
        }
        for i in 0..n {
            for (what, v, strict) in [
                ("stiffness (N·m/rad)", self.stiffness_nm_rad[i], true),
                ("damping (N·m·s/rad)", self.damping_nm_s_rad[i], false),
                ("rotor inertia (kg·m²)", self.rotor_inertia_kg_m2[i], true),
            ] {
                let ok = v.is_finite() && if strict { v > 0.0 } else { v >= 0.0 };
                if !ok {
                    return Err(SimError::Scene {
                        message: format!(
                            "elastic joint {}: {what} must be {}, got {v}",
                            i + 1,
                            if strict { "positive" } else { "≥ 0" }
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}

impl Scene {
    /// Prepares a model copy for elastic joints of stiffness `stiffness_nm_rad` and
    /// structural damping `damping_nm_s_rad` (per joint): each joint's armature (the
    /// reflected rotor inertia, after any `armature_scale`) moves off the link joint to
    /// the rotor, and the damping's link-side part `−c_s q̇` is added to the link joint's
    /// damping (integrated implicitly by MuJoCo). Returns the parameters to pass to
    /// [`crate::Plant::set_joint_elasticity`].
    ///
    /// # Errors
    /// [`SimError::Scene`] for a bad value or a joint without armature (no rotor
    /// inertia to move).
    pub fn make_joints_elastic(
        &self,
        model: &mut Model,
        stiffness_nm_rad: &[f64],
        damping_nm_s_rad: &[f64],
    ) -> Result<JointElasticity, SimError> {
        let rotor_inertia_kg_m2 = self
            .dof_adr
            .iter()
            .map(|&d| model.dof_armature()[d])
            .collect();
        let params = JointElasticity {
            stiffness_nm_rad: stiffness_nm_rad.to_vec(),
            damping_nm_s_rad: damping_nm_s_rad.to_vec(),
            rotor_inertia_kg_m2,
        };
        params.validate()?;
        for (i, &d) in self.dof_adr.iter().enumerate() {
            model.dof_armature_mut()[d] = 0.0;
            model.dof_damping_mut()[d] += damping_nm_s_rad[i];
        }
        model.recompute_constants()?;
        Ok(params)
    }
}

/// The motor-side state of the elastic joints of an `N`-joint robot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rotors<const N: usize> {
    /// Joint (drive) stiffness k, N·m/rad.
    k: [f64; N],
    /// Structural damping c_s, N·m·s/rad.
    c: [f64; N],
    /// Reflected rotor inertia J, kg·m².
    j: [f64; N],
    /// Motor angles θ, rad (at the joint).
    pub(crate) theta: [f64; N],
    /// Motor speeds θ̇, rad/s.
    pub(crate) omega: [f64; N],
    /// Motors held still (tests: a locked motor).
    pub(crate) locked: bool,
}

impl<const N: usize> Rotors<N> {
    /// The rotors of validated parameters.
    ///
    /// # Errors
    /// [`SimError::Scene`] if the parameters are not for `N` joints.
    pub(crate) fn new(params: &JointElasticity) -> Result<Self, SimError> {
        let arr = |v: &[f64]| -> Result<[f64; N], SimError> {
            v.try_into().map_err(|_| SimError::Scene {
                message: format!("elastic joints: {} values for {N} joints", v.len()),
            })
        };
        Ok(Self {
            k: arr(&params.stiffness_nm_rad)?,
            c: arr(&params.damping_nm_s_rad)?,
            j: arr(&params.rotor_inertia_kg_m2)?,
            theta: [0.0; N],
            omega: [0.0; N],
            locked: false,
        })
    }

    /// Places the motors so that the springs hold the link-side load `bias` (N·m, the
    /// gravity torque of a state at rest): θ = q + bias/k, θ̇ = q̇.
    pub(crate) fn equilibrate(&mut self, q: &[f64; N], qd: &[f64; N], bias: &[f64; N]) {
        for i in 0..N {
            self.theta[i] = q[i] + bias[i] / self.k[i];
            self.omega[i] = qd[i];
        }
    }

    /// The coupling torque on the link joints for the link state (q, q̇), N·m, without
    /// the `−c_s q̇` part (that one is the link joint's own damping).
    pub(crate) fn link_torque(&self, q: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|i| self.k[i] * (self.theta[i] - q[i]) + self.c[i] * self.omega[i])
    }

    /// Advances the motors by `dt` under the motor torques `tau` (N·m) against the
    /// coupling of the link state (q, q̇).
    pub(crate) fn advance(&mut self, tau: &[f64; N], q: &[f64; N], qd: &[f64; N], dt: f64) {
        if self.locked {
            self.omega = [0.0; N];
            return;
        }
        for i in 0..N {
            let (k, c, j) = (self.k[i], self.c[i], self.j[i]);
            let f = tau[i] - k * (self.theta[i] - q[i]) + c * qd[i];
            self.omega[i] = (self.omega[i] + dt * f / j) / (1.0 + dt * c / j);
            self.theta[i] += dt * self.omega[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NJ: usize = 6;

    fn params() -> JointElasticity {
        JointElasticity {
            stiffness_nm_rad: vec![1.0e4; NJ],
            damping_nm_s_rad: vec![0.0; NJ],
            rotor_inertia_kg_m2: vec![1.0; NJ],
        }
    }

    #[test]
    fn rotor_on_a_fixed_link_oscillates_at_sqrt_k_over_j() {
        // a held link (q = 0): θ̈ = −k/J θ, period 2π√(J/k)
        let mut r = Rotors::<NJ>::new(&params()).unwrap();
        r.theta = [1e-3; NJ];
        let dt = 1e-5;
        let period = 2.0 * std::f64::consts::PI * (1.0_f64 / 1.0e4).sqrt();
        let steps = (period / dt).round() as usize;
        let mut min_theta = f64::INFINITY;
        for _ in 0..steps {
            r.advance(&[0.0; NJ], &[0.0; NJ], &[0.0; NJ], dt);
            min_theta = min_theta.min(r.theta[0]);
        }
        assert!((r.theta[0] - 1e-3).abs() < 1e-5, "{}", r.theta[0]);
        assert!((min_theta + 1e-3).abs() < 1e-5, "{min_theta}");
    }

    #[test]
    fn equilibrium_holds_the_load_and_bad_values_are_named() {
        let mut r = Rotors::<NJ>::new(&params()).unwrap();
        r.equilibrate(&[0.1; NJ], &[0.0; NJ], &[50.0; NJ]);
        let t = r.link_torque(&[0.1; NJ]);
        assert!((t[0] - 50.0).abs() < 1e-9);
        let mut bad = params();
        bad.stiffness_nm_rad[2] = 0.0;
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("joint 3") && e.contains("stiffness"), "{e}");
    }
}

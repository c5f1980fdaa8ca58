//! Robot model error: where the simulated robot differs from the controller's
//! nominal (URDF) model. Every edit is applied to the MuJoCo model copy of one
//! run; the URDF the controller reads never changes.

use implab_mujoco::Model;
use nalgebra::{Matrix3, Quaternion, SymmetricEigen, UnitQuaternion, Vector3};

use crate::scene::Scene;
use crate::SimError;

/// The truth of one run's robot, relative to the model as built.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotTruth {
    /// Point mass carried at the tool point, kg (an unmodelled payload).
    pub payload_kg: f64,
    /// Factor on the mass and inertia of every arm link (the base to the
    /// flange; the sensor's robot side and the tool keep theirs).
    pub link_mass_scale: f64,
    /// Factor on every joint's armature (reflected rotor inertia).
    pub armature_scale: f64,
    /// Joint dry friction per joint, N·m, replacing the model's (None: keep).
    pub frictionloss_nm: Option<Vec<f64>>,
    /// Joint viscous damping per joint, N·m·s/rad, replacing the model's (None: keep).
    pub damping_nm_s_rad: Option<Vec<f64>>,
}

impl Default for RobotTruth {
    fn default() -> Self {
        RobotTruth {
            payload_kg: 0.0,
            link_mass_scale: 1.0,
            armature_scale: 1.0,
            frictionloss_nm: None,
            damping_nm_s_rad: None,
        }
    }
}

impl Scene {
    /// Applies a robot truth to a model copy (before any `Data` exists).
    ///
    /// # Errors
    /// [`SimError::Scene`] for negative or non-finite values.
    pub fn apply_robot_truth(&self, model: &mut Model, t: &RobotTruth) -> Result<(), SimError> {
        let bad = |what: &str, v: f64| SimError::Scene {
            message: format!("robot truth: {what} must be finite and ≥ 0, got {v}"),
        };
        for (what, v) in [
            ("payload (kg)", t.payload_kg),
            ("link mass scale", t.link_mass_scale),
            ("armature scale", t.armature_scale),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(what, v));
            }
        }
        if t.link_mass_scale != 1.0 {
            for b in model.bodies().collect::<Vec<_>>() {
                let arm =
                    model.body_in_subtree(b, self.base) && !model.body_in_subtree(b, self.tool);
                let sensor_side = model.body_parent(self.tool) == b;
                if arm && !sensor_side {
                    model.scale_body_mass(b, t.link_mass_scale);
                }
            }
        }
        let n = self.dof_adr.len();
        for (what, v) in [
            ("joint friction", &t.frictionloss_nm),
            ("joint damping", &t.damping_nm_s_rad),
        ] {
            if let Some(v) = v.as_ref().filter(|v| v.len() != n) {
                return Err(SimError::Scene {
                    message: format!("robot truth: {} {what} values for {n} joints", v.len()),
                });
            }
        }
        for i in 0..n {
            let d = self.dof_adr[i];
            model.dof_armature_mut()[d] *= t.armature_scale;
            if let Some(f) = &t.frictionloss_nm {
                if !(f[i].is_finite() && f[i] >= 0.0) {
                    return Err(bad("joint friction (N·m)", f[i]));
                }
                model.dof_frictionloss_mut()[d] = f[i];
            }
            if let Some(c) = &t.damping_nm_s_rad {
                if !(c[i].is_finite() && c[i] >= 0.0) {
                    return Err(bad("joint damping (N·m·s/rad)", c[i]));
                }
                model.dof_damping_mut()[d] = c[i];
            }
        }
        if t.payload_kg > 0.0 {
            let at = Vector3::from(model.site_pos(self.tcp));
            add_point_mass(model, self.tool, t.payload_kg, &at);
        }
        model.recompute_constants()?;
        Ok(())
    }
}

/// Adds a point mass at `at` (body frame, m) to a body's inertial: new mass,
/// centre of mass, and the inertia tensor about the new centre re-diagonalised.
fn add_point_mass(model: &mut Model, body: implab_mujoco::BodyId, mass_kg: f64, at: &Vector3<f64>) {
    let m0 = model.body_mass(body);
    let (ipos, iquat, diag) = model.body_inertial(body);
    let c0 = Vector3::from(ipos);
    let q =
        UnitQuaternion::from_quaternion(Quaternion::new(iquat[0], iquat[1], iquat[2], iquat[3]));
    let r = q.to_rotation_matrix().into_inner();
    let i0 = r * Matrix3::from_diagonal(&Vector3::from(diag)) * r.transpose();
    let m = m0 + mass_kg;
    let c = (c0 * m0 + at * mass_kg) / m;
    let shift = |mass: f64, d: Vector3<f64>| {
        (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
    };
    let i = i0 + shift(m0, c0 - c) + shift(mass_kg, at - c);
    let eig = SymmetricEigen::new(i);
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let q = UnitQuaternion::from_matrix(&axes);
    model.set_body_inertial(
        body,
        m,
        c.into(),
        [q.w, q.i, q.j, q.k],
        eig.eigenvalues.into(),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn model() -> (Model, Scene) {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/scene_table.xml");
        let m = Model::from_xml(path).unwrap();
        let s =
            Scene::resolve(&m, &crate::test_robot::m1013_names(), crate::EnvKind::Table).unwrap();
        (m, s)
    }

    #[test]
    fn payload_moves_mass_and_centre_of_mass_to_the_tool_point() {
        let (mut m, s) = model();
        let m0 = m.body_mass(s.tool);
        let (c0, _, _) = m.body_inertial(s.tool);
        let truth = RobotTruth {
            payload_kg: 1.0,
            ..RobotTruth::default()
        };
        s.apply_robot_truth(&mut m, &truth).unwrap();
        assert!((m.body_mass(s.tool) - (m0 + 1.0)).abs() < 1e-12);
        let (c, _, inertia) = m.body_inertial(s.tool);
        let tcp = m.site_pos(s.tcp);
        let expect = (c0[2] * m0 + tcp[2]) / (m0 + 1.0);
        assert!((c[2] - expect).abs() < 1e-12, "{c:?}");
        assert!(inertia.iter().all(|&v| v > 0.0));
    }

    #[test]
    fn link_mass_scale_scales_the_arm_but_not_the_tool() {
        let (mut m, s) = model();
        let link2 = m.body("link_2").unwrap();
        let (a, t) = (m.body_mass(link2), m.body_mass(s.tool));
        s.apply_robot_truth(
            &mut m,
            &RobotTruth {
                link_mass_scale: 1.2,
                ..RobotTruth::default()
            },
        )
        .unwrap();
        assert!((m.body_mass(link2) - 1.2 * a).abs() < 1e-12);
        assert_eq!(m.body_mass(s.tool), t);
    }
}

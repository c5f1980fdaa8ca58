//! The compliant table surface: a spring–damper in N/m and N·s/m along the
//! surface normal, with regularised Coulomb friction, acting on the points of
//! the tool pad.
//!
//! # Why not MuJoCo's contact
//! MuJoCo's soft contact (`solref`/`solimp`, even the "direct" negative form)
//! sets a reference acceleration, so the force per metre of penetration it
//! produces depends on the effective mass at the contact, which changes with
//! the arm's configuration: it is not a stiffness in N/m. A thin plate on a
//! spring joint would give N/m at low frequency, but its mass behind a
//! near-rigid contact makes the surface far stiffer above a few hundred hertz,
//! and a 1 kHz force loop chatters on it. So the surface force is computed
//! here, from the pad's pose and velocity at every physics step, and applied
//! to the tool body with `mj_applyFT` (the table is static and takes the
//! reaction):
//!
//! - penetration of a pad point below the plane: `δ = −n·(p − s) > 0`;
//! - normal force: `F_n = max(0, w·(k_e·δ + b_e·δ̇))`, with `w` the point's
//!   share of the pad (the shares sum to 1, so a flat pad pressed by δ feels
//!   exactly `k_e·δ`);
//! - friction: `F_t = −μ·F_n·v_t / √(|v_t|² + v_s²)`, Coulomb above the slip
//!   speed `v_s`, viscous below it (a small creep in stick, the price of an
//!   explicit law that stays stable at the physics step).
//!
//! The dinnerware keeps MuJoCo's own contacts: on the rigid table top and
//! against the tool.

use nalgebra::{Isometry3, Point3, Vector3};

/// Mechanical parameters of the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    /// Normal stiffness k_e, N/m.
    pub stiffness_n_m: f64,
    /// Normal damping b_e, N·s/m.
    pub damping_n_s_m: f64,
    /// Coulomb friction coefficient μ between pad and surface.
    pub friction: f64,
    /// Slip speed v_s of the friction regularisation, m/s.
    pub slip_speed_m_s: f64,
}

impl Default for SurfaceParams {
    fn default() -> Self {
        SurfaceParams {
            stiffness_n_m: 1.0e5,
            damping_n_s_m: 200.0,
            friction: 0.3,
            slip_speed_m_s: 1e-3,
        }
    }
}

/// The force of the surface on one pad point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointForce {
    /// Force on the pad point, world frame, N.
    pub force_n: Vector3<f64>,
    /// Its normal component (≥ 0), N.
    pub normal_n: f64,
}

/// A bounded compliant plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Surface frame in the world: origin on the undeformed surface, z = outward normal.
    pub frame: Isometry3<f64>,
    /// Half extents of the surface along its x and y axes, m.
    pub half_extent_m: [f64; 2],
    /// Mechanics.
    pub params: SurfaceParams,
}

impl Surface {
    /// The force on a pad point at `p` (m) moving at `v` (m/s), both world
    /// frame, carrying `share` of the pad; `None` when it does not touch.
    #[must_use]
    pub fn point_force(
        &self,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
        share: f64,
    ) -> Option<PointForce> {
        let local = self.frame.inverse_transform_point(&Point3::from(*p));
        let depth = -local.z;
        if depth <= 0.0
            || local.x.abs() > self.half_extent_m[0]
            || local.y.abs() > self.half_extent_m[1]
        {
            return None;
        }
        let n = self.frame.rotation * Vector3::z();
        let depth_rate = -n.dot(v);
        let k = &self.params;
        let normal_n = (share * (k.stiffness_n_m * depth + k.damping_n_s_m * depth_rate)).max(0.0);
        let v_t = v - n * n.dot(v);
        let slip = (v_t.norm_squared() + k.slip_speed_m_s * k.slip_speed_m_s).sqrt();
        let force_n = n * normal_n - v_t * (k.friction * normal_n / slip);
        Some(PointForce { force_n, normal_n })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn surface() -> Surface {
        Surface {
            frame: Isometry3::translation(0.75, 0.0, 0.1),
            half_extent_m: [0.5, 0.4],
            params: SurfaceParams {
                stiffness_n_m: 1e5,
                damping_n_s_m: 300.0,
                friction: 0.3,
                slip_speed_m_s: 1e-3,
            },
        }
    }

    #[test]
    fn static_force_is_stiffness_times_depth() {
        let s = surface();
        let f = s
            .point_force(&Vector3::new(0.7, 0.0, 0.1 - 1e-4), &Vector3::zeros(), 1.0)
            .unwrap();
        assert_relative_eq!(f.normal_n, 10.0, epsilon = 1e-9);
        assert_relative_eq!(f.force_n, Vector3::new(0.0, 0.0, 10.0), epsilon = 1e-9);
        // four quarter-share points pressed equally give the same total
        let q = s
            .point_force(&Vector3::new(0.7, 0.0, 0.1 - 1e-4), &Vector3::zeros(), 0.25)
            .unwrap();
        assert_relative_eq!(4.0 * q.normal_n, 10.0, epsilon = 1e-9);
    }

    #[test]
    fn no_force_above_or_beside_the_surface_and_no_adhesion() {
        let s = surface();
        assert!(s
            .point_force(&Vector3::new(0.7, 0.0, 0.1001), &Vector3::zeros(), 1.0)
            .is_none());
        assert!(s
            .point_force(&Vector3::new(1.3, 0.0, 0.09), &Vector3::zeros(), 1.0)
            .is_none());
        // pulling out fast: the damper would pull, the surface does not
        let f = s
            .point_force(
                &Vector3::new(0.7, 0.0, 0.1 - 1e-5),
                &Vector3::new(0.0, 0.0, 1.0),
                1.0,
            )
            .unwrap();
        assert_eq!(f.normal_n, 0.0);
    }

    #[test]
    fn damping_and_friction_oppose_motion() {
        let s = surface();
        let f = s
            .point_force(
                &Vector3::new(0.7, 0.0, 0.1 - 1e-4),
                &Vector3::new(0.2, 0.0, -0.01),
                1.0,
            )
            .unwrap();
        assert_relative_eq!(f.normal_n, 10.0 + 3.0, epsilon = 1e-9);
        // sliding far above the slip speed: Coulomb
        assert_relative_eq!(f.force_n.x, -0.3 * 13.0, epsilon = 1e-4);
    }

    #[test]
    fn tilted_surface_pushes_along_its_normal() {
        let mut s = surface();
        s.frame.rotation = nalgebra::UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0);
        let n = s.frame.rotation * Vector3::z();
        let p = s.frame.translation.vector - n * 2e-4;
        let f = s.point_force(&p, &Vector3::zeros(), 1.0).unwrap();
        assert_relative_eq!(f.force_n, n * 20.0, epsilon = 1e-9);
    }
}

//! The compliant inner wall of a ring, [`RingSurface`]: the environment of
//! paper 001's SCARA experiment (`assets/scara/scene_wall.xml`).
//!
//! The paper has the end effector track a circle while a desired contact force
//! steps to 4 N. A 2-DOF planar arm can do both at once only against a surface
//! that follows the circle, so the surface is the inner wall of a ring (a
//! cylindrical bore with a vertical axis). Its force law is implab's compliant
//! surface, [`Surface::point_force`] (N/m, N·s/m, regularised Coulomb
//! friction), evaluated on the plane tangent to the wall at the tool's angle:
//! for a tool point `p` at radius `ρ` from the axis that plane gives the exact
//! penetration of the cylinder, `δ = ρ − R`. The force acts on the single tool
//! point and [`crate::Plant`] applies it to the tool point's body through
//! `xfrc_applied` (environment [`crate::EnvSpec::Ring`]).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::surface::{PointForce, Surface, SurfaceParams};
use crate::SimError;

/// The compliant inner wall of a ring: a vertical cylinder of radius `radius_m`
/// around the axis through `centre_m`, pressed from inside (the tool pushes
/// radially outward), acting over `|z − centre_z| ≤ half_height_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingSurface {
    /// A point of the ring's vertical axis at the middle of the wall's active band, world frame, m.
    pub centre_m: Vector3<f64>,
    /// Radius of the undeformed wall, m (> 0).
    pub radius_m: f64,
    /// Half height of the band of the wall the law acts on, m (> 0).
    pub half_height_m: f64,
    /// Mechanics of the wall: stiffness N/m, damping N·s/m, friction, slip speed m/s.
    pub params: SurfaceParams,
}

impl RingSurface {
    /// Checks the geometry (radius and half height positive, centre finite)
    /// and the wall's mechanics ([`SurfaceParams::validate`]).
    ///
    /// # Errors
    /// [`SimError::Scene`] naming the bad value.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.radius_m)
            || !positive(self.half_height_m)
            || !self.centre_m.iter().all(|v| v.is_finite())
        {
            return Err(SimError::Scene {
                message: format!(
                    "ring: radius {} m and half height {} m must be positive, centre finite",
                    self.radius_m, self.half_height_m
                ),
            });
        }
        self.params.validate("ring wall")
    }

    /// Unit outward radial direction (world frame, z = 0) of the point `p` (m);
    /// `None` on the axis.
    #[must_use]
    pub fn radial(&self, p: &Vector3<f64>) -> Option<Vector3<f64>> {
        let d = Vector3::new(p.x - self.centre_m.x, p.y - self.centre_m.y, 0.0);
        let n = d.norm();
        (n > 1e-12).then(|| d / n)
    }

    /// The plane tangent to the wall at the angle of `p` (m), as an implab
    /// [`Surface`]: origin on the undeformed wall at the centre's height, `z`
    /// the surface's outward normal (towards the axis, into free space),
    /// `x` tangential, `y` = world −z. `None` on the axis.
    #[must_use]
    pub fn tangent_plane(&self, p: &Vector3<f64>) -> Option<Surface> {
        let u = self.radial(p)?;
        let z_f = -u;
        let x_f = Vector3::z().cross(&u);
        let y_f = z_f.cross(&x_f);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x_f, y_f, z_f]));
        let origin = self.centre_m + u * self.radius_m;
        Some(Surface {
            frame: Isometry3::from_parts(
                Translation3::from(origin),
                UnitQuaternion::from_rotation_matrix(&r),
            ),
            half_extent_m: [self.radius_m, self.half_height_m],
            params: self.params,
        })
    }

    /// The wall's force on a tool point at `p` (m) moving at `v` (m/s), world
    /// frame; `None` when it does not touch (inside the bore, outside the band,
    /// or on the axis). The normal force is `k_e·δ + b_e·δ̇ ≥ 0` with
    /// `δ = ρ − R`, pointing towards the axis; friction opposes the
    /// tangential (and vertical) sliding.
    #[must_use]
    pub fn point_force(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Option<PointForce> {
        self.tangent_plane(p)?.point_force(p, v, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn ring() -> RingSurface {
        RingSurface {
            centre_m: Vector3::new(0.8, 0.0, 0.09),
            radius_m: 0.3,
            half_height_m: 0.03,
            params: SurfaceParams {
                stiffness_n_m: 5e3,
                damping_n_s_m: 0.0,
                friction: 0.0,
                slip_speed_m_s: 1e-3,
            },
        }
    }

    #[test]
    fn ring_force_is_stiffness_times_radial_penetration_towards_the_axis() {
        let r = ring();
        for angle in [0.0f64, 0.7, 2.0, -2.9] {
            let u = Vector3::new(angle.cos(), angle.sin(), 0.0);
            let p = r.centre_m + u * (0.3 + 8e-4);
            let f = r.point_force(&p, &Vector3::zeros()).unwrap();
            assert_relative_eq!(f.normal_n, 4.0, epsilon = 1e-9);
            assert_relative_eq!(f.force_n, -u * 4.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn no_force_inside_the_bore_or_outside_the_band() {
        let r = ring();
        let inside = r.centre_m + Vector3::new(0.0, 0.299, 0.0);
        assert!(r.point_force(&inside, &Vector3::zeros()).is_none());
        let above = r.centre_m + Vector3::new(0.0, 0.301, 0.031);
        assert!(r.point_force(&above, &Vector3::zeros()).is_none());
        assert!(r.point_force(&r.centre_m, &Vector3::zeros()).is_none());
    }

    #[test]
    fn friction_opposes_tangential_sliding() {
        let mut r = ring();
        r.params.friction = 0.25;
        let p = r.centre_m + Vector3::new(0.301, 0.0, 0.0);
        let f = r.point_force(&p, &Vector3::new(0.0, 0.3, 0.0)).unwrap();
        assert_relative_eq!(f.normal_n, 5.0, epsilon = 1e-9);
        assert!(f.force_n.y < -0.25 * 5.0 * 0.99);
    }
}

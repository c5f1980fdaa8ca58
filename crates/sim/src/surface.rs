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
//! - the pad presses as a distributed (Winkler) foundation: the pressure
//!   `p = max(0, k_e·δ + b_e·δ̇)/A` is integrated over the pad's contact face
//!   ([`Surface::patch_force`]) by composite two-point Gauss–Legendre quadrature
//!   on [`PATCH_CELLS`]² cells. In full contact that is exact (the pressure is
//!   linear over the face, its moments quadratic), so a pad of sides a × b on
//!   a surface of total stiffness k_e has the normal stiffness k_e and the
//!   rotational stiffness k_e·a²/12 about the axis parallel to b (k_e·I/A);
//!   on a tilt the patch is the part of the face below the plane, resolved to
//!   the quadrature cell;
//! - friction: `F_t = −μ·F_n·v_t / √(|v_t|² + v_s²)`, Coulomb above the slip
//!   speed `v_s`, viscous below it (a small creep in stick, the price of an
//!   explicit law that stays stable at the physics step).
//!
//! The dinnerware keeps MuJoCo's own contacts: on the rigid table top and
//! against the tool.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::SimError;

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

impl SurfaceParams {
    /// Checks the mechanics: stiffness positive, damping and friction ≥ 0,
    /// slip speed positive, all finite. `what` names the surface in the error
    /// (e.g. "table surface").
    ///
    /// # Errors
    /// [`SimError::Scene`] naming the surface, the bad figure and its value.
    pub fn validate(&self, what: &str) -> Result<(), SimError> {
        for (ok, rule, v) in [
            (
                self.stiffness_n_m > 0.0,
                "stiffness (N/m) must be positive",
                self.stiffness_n_m,
            ),
            (
                self.damping_n_s_m >= 0.0,
                "damping (N·s/m) must be ≥ 0",
                self.damping_n_s_m,
            ),
            (
                self.friction >= 0.0,
                "friction coefficient must be ≥ 0",
                self.friction,
            ),
            (
                self.slip_speed_m_s > 0.0,
                "slip speed (m/s) must be positive",
                self.slip_speed_m_s,
            ),
        ] {
            if !(ok && v.is_finite()) {
                return Err(SimError::Scene {
                    message: format!("{what} {rule}, got {v}"),
                });
            }
        }
        Ok(())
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

/// Quadrature cells per side of the pad face in [`Surface::patch_force`]
/// (two Gauss points per cell and direction: 64 points for 4 cells).
pub const PATCH_CELLS: usize = 4;

/// Height above the surface, m, beyond which a face's lowest corner is
/// certainly clear of it at every quadrature point (far above the rounding of
/// the points' heights, which are of order 1e-17 m at a table's scale).
const FREE_CLEARANCE_M: f64 = 1e-12;

/// The resultant of the surface pressure over a contact face.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatchForce {
    /// Total force on the face, world frame, N.
    pub force_n: Vector3<f64>,
    /// Total moment about the face centre, world frame, N·m.
    pub moment_nm: Vector3<f64>,
    /// Total normal force (≥ 0), N.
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

    /// The resultant on a rigid rectangular face pressed into the surface: the
    /// face centre `c` (m), its unit in-plane axes `ex`, `ey` (world frame),
    /// half sides `half_m` (m) along them, the velocity of the centre `v_c`
    /// (m/s) and the face's angular velocity `omega` (rad/s). Each quadrature
    /// point carries its share of the face (the shares sum to 1), so the
    /// pressure is `k_e·δ/A` per unit area and a flat face pressed by δ feels
    /// exactly `k_e·δ`.
    #[must_use]
    pub fn patch_force(
        &self,
        c: &Vector3<f64>,
        ex: &Vector3<f64>,
        ey: &Vector3<f64>,
        half_m: [f64; 2],
        v_c: &Vector3<f64>,
        omega: &Vector3<f64>,
    ) -> PatchForce {
        // Every quantity of the point law is affine in the point's offsets
        // (u, w) on the face: its position and velocity in the surface frame,
        // hence depth, depth rate and the normal force before its clamp. So
        // they are evaluated once at the centre and along the two axes, and
        // each quadrature point costs a few multiply-adds (the same law as
        // [`Surface::point_force`] at each point: a test holds them equal).
        let k = &self.params;
        let rt = self.frame.rotation.inverse();
        let n = self.frame.rotation * Vector3::z();
        let local_c = self.frame.inverse_transform_point(&Point3::from(*c)).coords;
        let (arm_u, arm_w) = (ex * half_m[0], ey * half_m[1]);
        let (local_u, local_w) = (rt * arm_u, rt * arm_w);
        // the face's lowest point is a corner (z is affine in u, w, and every
        // quadrature offset lies inside [-1, 1]): a face clear of the surface
        // by more than rounding touches it nowhere, and its resultant is the
        // loop's over no point (the same zeros, signs included)
        if local_c.z - local_u.z.abs() - local_w.z.abs() > FREE_CLEARANCE_M {
            let zero = Vector3::zeros();
            return PatchForce {
                force_n: zero,
                moment_nm: arm_u.cross(&zero) + arm_w.cross(&zero),
                normal_n: 0.0,
            };
        }
        let (vel_u, vel_w) = (omega.cross(&arm_u), omega.cross(&arm_w));
        // per unit share: k_e·δ + b_e·δ̇, with δ = −z_local and δ̇ = −n·v
        let pressure =
            |z: f64, v: &Vector3<f64>| -(k.stiffness_n_m * z + k.damping_n_s_m * n.dot(v));
        let (p_c, p_u, p_w) = (
            pressure(local_c.z, v_c),
            pressure(local_u.z, &vel_u),
            pressure(local_w.z, &vel_w),
        );
        let tangential = |v: &Vector3<f64>| v - n * n.dot(v);
        let (t_c, t_u, t_w) = (tangential(v_c), tangential(&vel_u), tangential(&vel_w));
        let vs2 = k.slip_speed_m_s * k.slip_speed_m_s;
        let offsets = patch_offsets();
        let share = 1.0 / (offsets.len() * offsets.len()) as f64;
        // sums of the point forces, and of them weighted by u and by w (the
        // moment about the centre is arm_u × Σu·f + arm_w × Σw·f)
        let (mut sum, mut sum_u, mut sum_w) =
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let mut normal = 0.0;
        for &u in &offsets {
            let (x_u, y_u, z_u) = (
                local_c.x + u * local_u.x,
                local_c.y + u * local_u.y,
                local_c.z + u * local_u.z,
            );
            let (pu, tu) = (p_c + u * p_u, t_c + t_u * u);
            for &w in &offsets {
                let z = z_u + w * local_w.z;
                if -z <= 0.0
                    || (x_u + w * local_w.x).abs() > self.half_extent_m[0]
                    || (y_u + w * local_w.y).abs() > self.half_extent_m[1]
                {
                    continue;
                }
                let normal_n = (share * (pu + w * p_w)).max(0.0);
                let v_t = tu + t_w * w;
                let slip = (v_t.norm_squared() + vs2).sqrt();
                let f = n * normal_n - v_t * (k.friction * normal_n / slip);
                sum += f;
                sum_u += f * u;
                sum_w += f * w;
                normal += normal_n;
            }
        }
        PatchForce {
            force_n: sum,
            moment_nm: arm_u.cross(&sum_u) + arm_w.cross(&sum_w),
            normal_n: normal,
        }
    }
}

/// Offsets of the quadrature points along one side of the face, as fractions
/// of the half side: two Gauss–Legendre points in each of [`PATCH_CELLS`] cells.
fn patch_offsets() -> [f64; 2 * PATCH_CELLS] {
    let g = 0.5 / 3f64.sqrt();
    let h = 1.0 / PATCH_CELLS as f64;
    let mut out = [0.0; 2 * PATCH_CELLS];
    for i in 0..PATCH_CELLS {
        let mid = -1.0 + (2 * i + 1) as f64 * h;
        out[2 * i] = mid - 2.0 * g * h;
        out[2 * i + 1] = mid + 2.0 * g * h;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The quadrature point by point through [`Surface::point_force`]: the
    /// definition that [`Surface::patch_force`] evaluates faster.
    fn patch_force_by_points(
        s: &Surface,
        c: &Vector3<f64>,
        ex: &Vector3<f64>,
        ey: &Vector3<f64>,
        half_m: [f64; 2],
        v_c: &Vector3<f64>,
        omega: &Vector3<f64>,
    ) -> PatchForce {
        let offsets = patch_offsets();
        let share = 1.0 / (offsets.len() * offsets.len()) as f64;
        let mut out = PatchForce::default();
        for &u in &offsets {
            for &w in &offsets {
                let arm = ex * (u * half_m[0]) + ey * (w * half_m[1]);
                let v = v_c + omega.cross(&arm);
                if let Some(f) = s.point_force(&(c + arm), &v, share) {
                    out.force_n += f.force_n;
                    out.moment_nm += arm.cross(&f.force_n);
                    out.normal_n += f.normal_n;
                }
            }
        }
        out
    }

    #[test]
    fn patch_force_is_the_point_law_summed_over_the_quadrature() {
        let mut s = surface();
        s.frame.rotation = nalgebra::UnitQuaternion::from_euler_angles(0.02, -0.03, 0.4);
        let n = s.frame.rotation * Vector3::z();
        let mut checked = 0;
        // full contact, a tilted partial patch, over the table's edge, sliding,
        // turning, pulling out (the damper would pull: clamped)
        for (k, (tilt, depth, x0, v, w)) in [
            (0.0, 1e-4, 0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            (0.05, 5e-4, 0.0, [0.1, -0.05, -0.002], [0.3, -0.2, 1.5]),
            (0.01, 2e-4, 0.49, [0.0, 0.2, 0.0], [0.0, 0.0, 4.0]),
            (-0.03, 3e-4, -0.2, [0.0, 0.0, 0.5], [2.0, 0.0, 0.0]),
            (0.2, 1e-3, 0.1, [1e-4, 2e-4, -1e-3], [0.01, 0.02, 0.03]),
        ]
        .into_iter()
        .enumerate()
        {
            let r = s.frame.rotation
                * nalgebra::UnitQuaternion::from_euler_angles(tilt, 0.5 * tilt, 0.3 * k as f64);
            let (ex, ey) = (r * Vector3::x(), r * Vector3::y());
            let c = s.frame * Point3::new(x0, 0.1, 0.0);
            let c = c.coords - n * depth;
            let (v, w) = (Vector3::from(v), Vector3::from(w));
            let half = [0.03, 0.02];
            let fast = s.patch_force(&c, &ex, &ey, half, &v, &w);
            let slow = patch_force_by_points(&s, &c, &ex, &ey, half, &v, &w);
            let scale = slow.normal_n.max(1e-9);
            assert!(
                (fast.normal_n - slow.normal_n).abs() <= 1e-12 * scale,
                "case {k}"
            );
            assert!(
                (fast.force_n - slow.force_n).norm() <= 1e-12 * scale,
                "case {k}"
            );
            assert!(
                (fast.moment_nm - slow.moment_nm).norm() <= 1e-13 * scale,
                "case {k}"
            );
            checked += usize::from(slow.normal_n > 0.0);
        }
        assert!(checked >= 4, "most cases must press");
    }

    /// The shortcut for a face clear of the surface: a tilted face whose
    /// lowest quadrature point is a hair above feels nothing; lowered until
    /// only its lowest corner's points dip in, it presses.
    #[test]
    fn a_face_clear_of_the_surface_feels_nothing_and_one_corner_in_presses() {
        let s = surface();
        let r = nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.07, 0.3);
        let (ex, ey) = (r * Vector3::x(), r * Vector3::y());
        let half: [f64; 2] = [0.03, 0.02];
        let (v, w) = (Vector3::new(0.1, 0.0, -0.01), Vector3::new(0.0, 0.2, 0.0));
        // the height of the lowest corner above the surface for centre height h
        let lowest = |h: f64| h - (ex * half[0]).z.abs() - (ey * half[1]).z.abs();
        let at = |h: f64| s.patch_force(&Vector3::new(0.8, 0.0, 0.1 + h), &ex, &ey, half, &v, &w);
        let h_touch = -lowest(0.0);
        for gap in [1e-9, 1e-3] {
            let f = at(h_touch + gap);
            assert_eq!(f.normal_n, 0.0);
            assert_eq!(f.force_n, Vector3::zeros());
        }
        // the corner points sit inside the face: lower it by a cell's depth
        let f = at(h_touch - 2e-3);
        assert!(f.normal_n > 0.0, "{f:?}");
        let p = patch_force_by_points(
            &s,
            &Vector3::new(0.8, 0.0, 0.1 + h_touch - 2e-3),
            &ex,
            &ey,
            half,
            &v,
            &w,
        );
        assert!((f.normal_n - p.normal_n).abs() <= 1e-12 * p.normal_n);
    }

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

    /// A pad face of sides a × b at `centre`, tilted by `theta` about the
    /// table's y axis, facing down onto the surface.
    fn tilted_face(theta: f64) -> (Vector3<f64>, Vector3<f64>) {
        let ex = Vector3::new(theta.cos(), 0.0, -theta.sin());
        (ex, Vector3::y())
    }

    #[test]
    fn uniform_foundation_normal_and_rotational_stiffness() {
        let s = surface();
        let (a, b) = (0.06, 0.04);
        let half = [a / 2.0, b / 2.0];
        let k_e = s.params.stiffness_n_m;
        let depth = 1e-4;
        let c = Vector3::new(0.75, 0.0, 0.1 - depth);
        // flat: F = k_e·δ, no moment
        let (ex, ey) = tilted_face(0.0);
        let f = s.patch_force(&c, &ex, &ey, half, &Vector3::zeros(), &Vector3::zeros());
        assert_relative_eq!(f.normal_n, k_e * depth, epsilon = 1e-9);
        assert_relative_eq!(f.moment_nm.norm(), 0.0, epsilon = 1e-12);
        // a small tilt about y (the axis parallel to b), still in full contact:
        // M = k_θ·θ with k_θ = k_e·a²/12 (= k_e·I_area/A), and the force unchanged
        let theta = 1e-3;
        assert!(theta * a / 2.0 < depth, "stays in full contact");
        let (ex, ey) = tilted_face(theta);
        let f = s.patch_force(&c, &ex, &ey, half, &Vector3::zeros(), &Vector3::zeros());
        let k_rot = k_e * a * a / 12.0;
        // the face's +x edge is lifted: the moment turns it back (−y)
        assert_relative_eq!(f.moment_nm.y.abs(), k_rot * theta, max_relative = 1e-6);
        assert_relative_eq!(f.normal_n, k_e * depth * theta.cos(), max_relative = 1e-6);
        // about x (parallel to a) the lever is b: k_e·b²/12
        let ex = Vector3::x();
        let ey = Vector3::new(0.0, theta.cos(), -theta.sin());
        let f = s.patch_force(&c, &ex, &ey, half, &Vector3::zeros(), &Vector3::zeros());
        assert_relative_eq!(
            f.moment_nm.x.abs(),
            k_e * b * b / 12.0 * theta,
            max_relative = 1e-6
        );
    }

    #[test]
    fn tilted_pad_presses_with_its_partial_patch() {
        // tilted so that only part of the face is below the plane: the force is
        // k_e/A ∫ max(0, δ(u)) dA over the face, δ(u) = δ_c − θ·u (small angle)
        let s = surface();
        let (a, b) = (0.06, 0.06);
        let k_e = s.params.stiffness_n_m;
        let theta = 0.0523; // 3°
        let depth = 5e-4; // at the face centre: the contact line crosses the face
        let c = Vector3::new(0.75, 0.0, 0.1 - depth);
        let (ex, ey) = tilted_face(theta);
        let f = s.patch_force(
            &c,
            &ex,
            &ey,
            [a / 2.0, b / 2.0],
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        // exact: δ(u) = depth + u·sin θ along ex (ex points down on its + side)
        let sn = theta.sin();
        let u0 = (-depth / sn).max(-a / 2.0);
        let integral = |u: f64| depth * u + sn * u * u / 2.0;
        let want = k_e / a * (integral(a / 2.0) - integral(u0));
        assert!(u0 > -a / 2.0, "partial contact");
        assert_relative_eq!(f.normal_n, want, max_relative = 0.01);
    }
}

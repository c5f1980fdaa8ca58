//! The closed-form stability band of a sampled impedance rendered by torque: the
//! oracle of DB-IC's boundary.
//!
//! With an exact model, DB-IC makes the tool obey `M ẍ = u_k` on each axis, with
//! `u_k = −K x_k − B v_k` computed from the state sampled at `t_k = kT` (the encoders'
//! exact velocity) and held for the period `T` (zero-order hold). Over a period the
//! acceleration is constant, so `v_{k+1} = v_k + T a_k`; the position gains
//! `T v_k + c T² a_k`, with `c = ½` for the exact (continuous) plant and
//! `c = (n + 1)/(2n)` for a plant integrated by semi-implicit (symplectic) Euler in `n`
//! steps per period, MuJoCo's `Euler` (velocity first, then position with the new
//! velocity). With `β = BT/M`, `κ = KT²/M` the map `(x, v)_k → (x, v)_{k+1}` has the
//! characteristic polynomial `z² − (2 − cκ − β) z + (1 − β + (1 − c) κ)`, and Jury's
//! conditions give the band
//!
//! ```text
//! (1 − c)·K·T  <  B  <  2M/T − K·T/(2n)        (the last term 0 for the exact plant)
//! ```
//!
//! The lower limit is Colgate and Schenkel's `b > KT/2 + |B|` with the loop's damping
//! on the measured velocity in the role of the device's physical damping `b` and no
//! differenced damping (`|B| = 0`): `B > KT/2` for the exact plant, `B > KT(n − 1)/(2n)`
//! for the simulated one (the energy a sampled spring leaks per period is
//! `½K·Σ(Δx)²`, and the integrator's own position update changes `Σ(Δx)²`). The upper
//! limit is the sampled damper overshooting (`|1 − BT/M| < 1`).
//!
//! [`SampledRendering::spectral_radius`] is the exact discrete-time check the tests hold
//! the band to.

use nalgebra::Matrix2;

/// A mass behind a sampled spring and damper, held over each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledRendering {
    /// The rendered mass `M`, kg.
    pub mass_kg: f64,
    /// The sampled stiffness `K`, N/m.
    pub stiffness_n_m: f64,
    /// The sampled damping `B` on the exact velocity, N·s/m.
    pub damping_n_s_m: f64,
    /// The sampling (control) period `T`, s.
    pub period_s: f64,
    /// Integration steps per period (`None`: the exact, continuous plant).
    pub substeps: Option<usize>,
}

/// The position gain `c` of the held acceleration over a period.
fn hold_gain(substeps: Option<usize>) -> f64 {
    match substeps {
        None => 0.5,
        Some(n) => (n as f64 + 1.0) / (2.0 * n as f64),
    }
}

impl SampledRendering {
    /// The transition matrix of `(x, v)` over one period.
    #[must_use]
    pub fn transition(&self) -> Matrix2<f64> {
        let (m, k, b, t) = (
            self.mass_kg,
            self.stiffness_n_m,
            self.damping_n_s_m,
            self.period_s,
        );
        let c = hold_gain(self.substeps);
        // a_k = −(K x_k + B v_k)/M
        Matrix2::new(
            1.0 - c * t * t * k / m,
            t - c * t * t * b / m,
            -t * k / m,
            1.0 - t * b / m,
        )
    }

    /// The largest modulus of the transition's eigenvalues (< 1: stable).
    #[must_use]
    pub fn spectral_radius(&self) -> f64 {
        let a = self.transition();
        let (tr, det) = (a.trace(), a.determinant());
        let disc = tr * tr - 4.0 * det;
        if disc >= 0.0 {
            let s = disc.sqrt();
            (0.5 * (tr + s)).abs().max((0.5 * (tr - s)).abs())
        } else {
            det.sqrt()
        }
    }

    /// The band's lower limit on the damping, N·s/m: `(1 − c)·K·T` (module docs).
    #[must_use]
    pub fn lower_damping_n_s_m(stiffness_n_m: f64, period_s: f64, substeps: Option<usize>) -> f64 {
        (1.0 - hold_gain(substeps)) * stiffness_n_m * period_s
    }

    /// The band's upper limit on the damping, N·s/m: `2M/T − K·T/(2n)`.
    #[must_use]
    pub fn upper_damping_n_s_m(
        mass_kg: f64,
        stiffness_n_m: f64,
        period_s: f64,
        substeps: Option<usize>,
    ) -> f64 {
        let tail = substeps.map_or(0.0, |n| stiffness_n_m * period_s / (2.0 * n as f64));
        2.0 * mass_kg / period_s - tail
    }
}

/// The sampled virtual wall an admittance (position-based) loop renders against a
/// table of stiffness `k_e`: its impedance filter (`M_d`, `B_d`, `K_d`, integrated
/// exactly over each period) is driven by the force sensed at the start of the period
/// and held, `F_k = −k_e·x_k`, while (with an ideal inner loop) the tool follows the
/// filter. The table is then a sampled spring `K = k_e` coupled to a continuous mass
/// and damper `B_d`: Colgate and Schenkel's `b > KT/2 + |B|` with `b = B_d`, `B = 0`
/// gives the lower limit `B_d > k_e·T/2`. [`AdmittanceWall::spectral_radius`] is the
/// exact discrete-time check, with `delay` periods between the sample and the filter
/// (an inner loop's lag only adds to it, so the loop's own limit lies above).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdmittanceWall {
    /// The filter's mass `M_d`, kg.
    pub mass_kg: f64,
    /// The filter's damping `B_d`, N·s/m.
    pub damping_n_s_m: f64,
    /// The filter's stiffness `K_d`, N/m.
    pub stiffness_n_m: f64,
    /// The table's stiffness `k_e`, N/m.
    pub wall_n_m: f64,
    /// The period `T`, s.
    pub period_s: f64,
    /// Periods between the force's sample and the filter's use of it (0 or 1).
    pub delay: usize,
}

impl AdmittanceWall {
    /// Colgate and Schenkel's lower limit on `B_d`, N·s/m: `k_e·T/2`.
    #[must_use]
    pub fn lower_damping_n_s_m(wall_n_m: f64, period_s: f64) -> f64 {
        0.5 * wall_n_m * period_s
    }

    /// The largest modulus of the closed loop's eigenvalues over one period (< 1:
    /// stable).
    #[must_use]
    pub fn spectral_radius(&self) -> f64 {
        let (m, b, k, t) = (
            self.mass_kg,
            self.damping_n_s_m,
            self.stiffness_n_m,
            self.period_s,
        );
        // the filter's exact zero-order-hold discretisation from exp of the augmented
        // matrix [[A, b], [0, 0]]·T
        let z = nalgebra::Matrix3::new(0.0, 1.0, 0.0, -k / m, -b / m, 1.0 / m, 0.0, 0.0, 0.0) * t;
        let e = z.exp();
        let phi = e.fixed_view::<2, 2>(0, 0).into_owned();
        let g = e.fixed_view::<2, 1>(0, 2).into_owned();
        let ke = self.wall_n_m;
        let eig = if self.delay == 0 {
            let a = phi - g * nalgebra::RowVector2::new(ke, 0.0);
            a.complex_eigenvalues()
                .iter()
                .map(|c| c.norm())
                .fold(0.0, f64::max)
        } else {
            // state (x, v, u_{k−1}): the force applied over period k was sampled at k − 1
            let mut a = nalgebra::Matrix3::<f64>::zeros();
            a.fixed_view_mut::<2, 2>(0, 0).copy_from(&phi);
            a.fixed_view_mut::<2, 1>(0, 2).copy_from(&g);
            a[(2, 0)] = -ke;
            a.complex_eigenvalues()
                .iter()
                .map(|c| c.norm())
                .fold(0.0, f64::max)
        };
        eig
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_admittance_wall_needs_damping_above_colgate_schenkel() {
        // the sampled table's exact limit lies near k_e·T/2 (within 15 % for the stiff
        // tables of the map) and, with one period of delay, well above it
        for (ke, t) in [(1e6, 5e-4), (1e6, 1e-3), (1e6, 2e-3), (3.16e4, 1e-3)] {
            let cs = AdmittanceWall::lower_damping_n_s_m(ke, t);
            let at = |b: f64, delay: usize| {
                AdmittanceWall {
                    mass_kg: 2.0,
                    damping_n_s_m: b,
                    stiffness_n_m: 300.0,
                    wall_n_m: ke,
                    period_s: t,
                    delay,
                }
                .spectral_radius()
            };
            assert!(at(0.8 * cs, 0) > 1.0, "{ke} {t}");
            assert!(at(1.2 * cs, 0) < 1.0, "{ke} {t}");
            assert!(at(1.5 * cs, 1) > 1.0, "{ke} {t}");
            assert!(at(20.0 * cs, 1) < 1.0, "{ke} {t}");
        }
    }

    #[test]
    fn the_band_is_where_the_spectral_radius_is_below_one() {
        for substeps in [None, Some(1), Some(2), Some(4), Some(20)] {
            for (k, t) in [(2e5, 1e-3), (2e5, 2e-3), (1e6, 1e-3), (1e4, 5e-4)] {
                let m = 2.0;
                let lo = SampledRendering::lower_damping_n_s_m(k, t, substeps);
                let hi = SampledRendering::upper_damping_n_s_m(m, k, t, substeps);
                let at = |b: f64| {
                    SampledRendering {
                        mass_kg: m,
                        stiffness_n_m: k,
                        damping_n_s_m: b,
                        period_s: t,
                        substeps,
                    }
                    .spectral_radius()
                };
                if lo >= hi {
                    continue;
                }
                let eps = 1e-6 * hi;
                assert!(
                    at(hi - eps) < 1.0 && at(hi + eps) > 1.0,
                    "{substeps:?} {k} {t}"
                );
                if lo > 0.0 {
                    assert!(
                        at(lo + eps) < 1.0 && at(lo - eps) > 1.0,
                        "{substeps:?} {k} {t}"
                    );
                } else {
                    assert!(at(eps) < 1.0);
                }
            }
        }
        // the exact plant's lower limit is Colgate–Schenkel's KT/2
        assert_eq!(
            SampledRendering::lower_damping_n_s_m(2e5, 1e-3, None),
            100.0
        );
        assert_eq!(
            SampledRendering::lower_damping_n_s_m(2e5, 1e-3, Some(20)),
            95.0
        );
    }
}

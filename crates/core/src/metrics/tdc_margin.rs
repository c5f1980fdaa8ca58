//! `tdc_stability_margin_min`: how far a TDC loop's constant M̄ is from violating the
//! standard sufficient condition of time-delay estimation, `‖I − M(q)⁻¹M̄‖₂ < 1`, along
//! the path actually run.
//!
//! `M(q)` is the true joint-space inertia of the robot's joints: MuJoCo's `qM` after the
//! position stage of each sampled tick, expanded with `mj_fullM` and restricted to the
//! robot's joint dofs (it includes the joints' armature, as MuJoCo's does). It is ground
//! truth, for this metric only. The margin `1 − ‖I − M(q)⁻¹M̄‖₂` (spectral norm) is
//! evaluated every [`DECIMATION`]-th control tick (100 Hz at L = 1 ms: the inertia
//! changes with the pose, far slower than the loop) and its minimum is reported.

use implab_sim::Plant;
use nalgebra::{SMatrix, SVector};

use crate::metrics::{Metric, NOT_TDC};
use implab_scenario::Scenario;

/// Control ticks between two evaluations of the margin.
pub const DECIMATION: usize = 10;

/// The running minimum of the margin over a run.
#[derive(Debug, Clone)]
pub struct Tracker<const N: usize> {
    m_bar: Option<SMatrix<f64, N, N>>,
    dofs: [usize; N],
    tick: usize,
    min: f64,
    /// The simulator's dense inertia matrix, nv², reused from sample to sample.
    full: Vec<f64>,
}

impl<const N: usize> Tracker<N> {
    /// A tracker for the scenario's inner loop (inactive unless it is `tdc` or `tdc_pid`).
    ///
    /// # Errors
    /// None today; kept fallible for a model without the arm's dofs.
    pub fn new(sc: &Scenario, plant: &Plant<N>) -> Result<Self, crate::run::RunError> {
        use implab_scenario::InnerLoopSpec;
        let m_bar = match sc.raw.inner_loop() {
            Ok(InnerLoopSpec::Tdc(t) | InnerLoopSpec::TdcPid(t)) => Some(&t.m_bar),
            _ => None,
        };
        Ok(Self {
            m_bar: m_bar.map(|m| SMatrix::from_diagonal(&SVector::from_column_slice(m))),
            dofs: plant
                .scene()
                .dof_adr
                .as_slice()
                .try_into()
                .map_err(|_| crate::run::RunError::Joints(plant.scene().dof_adr.len()))?,
            tick: 0,
            min: f64::INFINITY,
            full: Vec::with_capacity(plant.data().model().nv().pow(2)),
        })
    }

    /// Stops sampling (the run's inner loop is not the scenario's TDC).
    pub fn disable(&mut self) {
        self.m_bar = None;
    }

    /// Samples the margin at the plant's current state (call after `observe`).
    pub fn sample(&mut self, plant: &Plant<N>) {
        let Some(m_bar) = self.m_bar else { return };
        self.tick += 1;
        if (self.tick - 1) % DECIMATION != 0 {
            return;
        }
        let data = plant.data();
        let nv = data.model().nv();
        data.full_inertia_into(&mut self.full);
        let full = &self.full;
        let m = SMatrix::<f64, N, N>::from_fn(|i, j| full[self.dofs[i] * nv + self.dofs[j]]);
        self.min = self.min.min(margin(&m, &m_bar));
    }

    /// The figure: the minimum margin, or NaN with the reason.
    #[must_use]
    pub fn metric(&self) -> Metric {
        match self.m_bar {
            None => Metric::nan(NOT_TDC),
            Some(_) if self.min.is_infinite() => Metric::nan("no tick sampled"),
            Some(_) => Metric::new(self.min),
        }
    }
}

/// `1 − ‖I − M⁻¹M̄‖₂`; −∞ when M is singular.
#[must_use]
pub fn margin<const N: usize>(m: &SMatrix<f64, N, N>, m_bar: &SMatrix<f64, N, N>) -> f64 {
    let Some(inv) = m.try_inverse() else {
        return f64::NEG_INFINITY;
    };
    1.0 - spectral_norm(&(SMatrix::<f64, N, N>::identity() - inv * m_bar))
}

/// The spectral norm ‖A‖₂ (the largest singular value), without allocating:
/// the square root of the largest eigenvalue of the symmetric AᵀA, found by
/// cyclic Jacobi rotations (each zeroes one off-diagonal pair; the sweeps
/// converge quadratically, and the largest eigenvalue comes out with a
/// relative error of a few ulps).
#[must_use]
pub fn spectral_norm<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    let mut s = a.transpose() * a;
    let scale = s.diagonal().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale.sqrt();
    }
    for _sweep in 0..64 {
        let mut off = 0.0;
        for p in 0..N {
            for q in p + 1..N {
                off += s[(p, q)] * s[(p, q)];
            }
        }
        if off.sqrt() <= 1e-17 * scale {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let spq = s[(p, q)];
                if spq == 0.0 {
                    continue;
                }
                // the rotation (c, s) that zeroes S[p][q] (Golub and Van Loan, Alg. 8.5.1)
                let tau = (s[(q, q)] - s[(p, p)]) / (2.0 * spq);
                // the smaller root of t² + 2τt − 1 = 0 (t = 1 for τ = ±0)
                let t = if tau == 0.0 {
                    1.0
                } else {
                    tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let sn = t * c;
                for k in 0..N {
                    let (skp, skq) = (s[(k, p)], s[(k, q)]);
                    s[(k, p)] = c * skp - sn * skq;
                    s[(k, q)] = sn * skp + c * skq;
                }
                for k in 0..N {
                    let (spk, sqk) = (s[(p, k)], s[(q, k)]);
                    s[(p, k)] = c * spk - sn * sqk;
                    s[(q, k)] = sn * spk + c * sqk;
                }
            }
        }
    }
    s.diagonal().iter().fold(0.0_f64, |m, v| m.max(*v)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margin_of_diagonal_inertias() {
        let m = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([4.0, 4.0, 2.0, 1.0, 1.0, 1.0]));
        // M̄ = M: perfect estimate, margin 1
        assert!((margin(&m, &m) - 1.0).abs() < 1e-12);
        // M̄ = M/2: ‖I − ½I‖ = ½
        assert!((margin(&m, &(m * 0.5)) - 0.5).abs() < 1e-12);
        // M̄ = 2.5 M on one joint: |1 − 2.5| = 1.5, the condition fails
        let mut mb = m;
        mb[(2, 2)] = 5.0;
        assert!((margin(&m, &mb) + 0.5).abs() < 1e-12);
        // a tiny M̄: the margin tends to 0 from above
        assert!(margin(&m, &(m * 1e-3)) > 0.0 && margin(&m, &(m * 1e-3)) < 0.01);
    }

    /// Against nalgebra's SVD on full, coupled matrices of 2 to 7 rows, and on
    /// rank-deficient and repeated-value cases.
    #[test]
    fn the_spectral_norm_is_the_largest_singular_value() {
        fn check<const N: usize>(seed: u64) {
            let mut x = seed;
            let mut next = move || {
                // a small LCG: any fixed, well-spread sequence will do
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            };
            for _ in 0..50 {
                let a = SMatrix::<f64, N, N>::from_fn(|_, _| next());
                let want = nalgebra::DMatrix::from_column_slice(N, N, a.as_slice())
                    .singular_values()
                    .max();
                let got = spectral_norm(&a);
                assert!((got - want).abs() <= 1e-13 * want, "{N}: {got} vs {want}");
            }
            // rank one: ‖u vᵀ‖ = ‖u‖‖v‖
            let u = SVector::<f64, N>::from_fn(|i, _| i as f64 + 1.0);
            let a = u * u.transpose();
            assert!((spectral_norm(&a) - u.norm_squared()).abs() <= 1e-13 * u.norm_squared());
            // a multiple of the identity (every singular value the same), and zero
            let i3 = SMatrix::<f64, N, N>::identity() * 3.0;
            assert!((spectral_norm(&i3) - 3.0).abs() <= 1e-15);
            assert_eq!(spectral_norm(&SMatrix::<f64, N, N>::zeros()), 0.0);
        }
        check::<2>(1);
        check::<3>(2);
        check::<6>(3);
        check::<7>(4);
    }
}

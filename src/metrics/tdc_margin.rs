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
use crate::scenario::Scenario;

/// Control ticks between two evaluations of the margin.
pub const DECIMATION: usize = 10;

/// The running minimum of the margin over a run.
#[derive(Debug, Clone)]
pub struct Tracker<const N: usize> {
    m_bar: Option<SMatrix<f64, N, N>>,
    dofs: [usize; N],
    tick: usize,
    min: f64,
}

impl<const N: usize> Tracker<N> {
    /// A tracker for the scenario's inner loop (inactive unless it is `tdc` or `tdc_pid`).
    ///
    /// # Errors
    /// None today; kept fallible for a model without the arm's dofs.
    pub fn new(sc: &Scenario, plant: &Plant<N>) -> Result<Self, crate::run::RunError> {
        use crate::scenario::InnerLoopSpec;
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
        let full = data.full_inertia();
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
    let a = SMatrix::<f64, N, N>::identity() - inv * m_bar;
    // (a dynamic copy: the decomposition has no const-generic form)
    1.0 - nalgebra::DMatrix::from_column_slice(N, N, a.as_slice())
        .singular_values()
        .max()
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
}

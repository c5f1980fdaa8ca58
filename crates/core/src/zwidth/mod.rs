//! The stability and passivity classification of the Z-width map (Colgate and Brown):
//! one run of a K_d × B_d × k_e × inner loop × L grid is *stable* and/or *passive* as
//! the metrics contract defines.
//!
//! - **stable**: the run did not diverge, kept contact (`contact_loss_frac` below
//!   [`STABLE_CONTACT_LOSS_MAX`] of the planned contact time) and the contact is quiet
//!   (`contact_chatter` below [`STABLE_CHATTER_MAX`]). A figure that could not be
//!   computed (NaN: no steady window) does not show a quiet contact: not stable.
//! - **passive**: `port_energy_min_j` stays above [`PASSIVE_ENERGY_MIN_J`] (the loop
//!   never gave out more energy through the contact port than its target impedance
//!   stored; see [`crate::metrics::stability`]). Unknown (`None`) when the run diverged
//!   (its figures are not trusted) or the figure is NaN.
//!
//! The classification is done when the map is drawn, from the figures of the sweep's
//! `summary.csv` (implab-plot's `sweep::zwidth`), so that a summary of any sweep can be
//! classified again without re-running it.
//!
//! [`virtual_wall`] is the analytic check: a mass behind a sampled-data virtual wall,
//! passive iff `b > KT/2 + |B|` (Colgate and Schenkel, 1997).

pub mod closed_form;
pub mod response;
pub mod virtual_wall;

use crate::metrics::Metrics;

/// Largest `contact_loss_frac` of a stable run (the contract's 0.01).
pub const STABLE_CONTACT_LOSS_MAX: f64 = 0.01;
/// Largest `contact_chatter` of a stable run (the contract's 0.05).
pub const STABLE_CHATTER_MAX: f64 = 0.05;
/// Smallest `port_energy_min_j` of a passive run, J (the contract's −1e-3 J).
pub const PASSIVE_ENERGY_MIN_J: f64 = -1e-3;

/// The class of one run on the Z-width map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Class {
    /// Stable as the contract says (see the module docs).
    pub stable: bool,
    /// Passive as the contract says; `None` when unknown (diverged run, NaN figure).
    pub passive: Option<bool>,
}

impl Class {
    /// Classifies a run from its figures: `diverged`, `contact_loss_frac` (−),
    /// `contact_chatter` (−) and `port_energy_min_j` (J).
    #[must_use]
    pub fn from_figures(
        diverged: bool,
        contact_loss_frac: f64,
        contact_chatter: f64,
        port_energy_min_j: f64,
    ) -> Self {
        // NaN compares false: a figure that could not be computed is not a pass
        let stable = !diverged
            && contact_loss_frac < STABLE_CONTACT_LOSS_MAX
            && contact_chatter < STABLE_CHATTER_MAX;
        let passive = if diverged || port_energy_min_j.is_nan() {
            None
        } else {
            Some(port_energy_min_j >= PASSIVE_ENERGY_MIN_J)
        };
        Self { stable, passive }
    }

    /// Classifies a run from its computed [`Metrics`].
    #[must_use]
    pub fn of(m: &Metrics) -> Self {
        Self::from_figures(
            m.diverged,
            m.contact_loss_frac.value,
            m.contact_chatter.value,
            m.port_energy_min_j.value,
        )
    }

    /// Short label: `stable, passive`, `stable, not passive`, `unstable, passive`,
    /// `unstable, not passive`, or `…, passivity unknown`.
    #[must_use]
    pub fn label(&self) -> &'static str {
        match (self.stable, self.passive) {
            (true, Some(true)) => "stable, passive",
            (true, Some(false)) => "stable, not passive",
            (true, None) => "stable, passivity unknown",
            (false, Some(true)) => "unstable, passive",
            (false, Some(false)) => "unstable, not passive",
            (false, None) => "unstable, passivity unknown",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_of_the_contract() {
        let c = Class::from_figures(false, 0.0, 0.01, 0.0);
        assert_eq!(
            c,
            Class {
                stable: true,
                passive: Some(true)
            }
        );
        assert!(!Class::from_figures(false, 0.02, 0.01, 0.0).stable);
        assert!(!Class::from_figures(false, 0.0, 0.06, 0.0).stable);
        assert!(!Class::from_figures(true, 0.0, 0.01, 0.0).stable);
        assert!(!Class::from_figures(false, 0.0, f64::NAN, 0.0).stable);
        assert!(!Class::from_figures(false, f64::NAN, 0.0, 0.0).stable);
        assert_eq!(
            Class::from_figures(false, 0.0, 0.0, -2e-3).passive,
            Some(false)
        );
        assert_eq!(
            Class::from_figures(false, 0.0, 0.0, -5e-4).passive,
            Some(true)
        );
        assert_eq!(Class::from_figures(false, 0.0, 0.0, f64::NAN).passive, None);
        assert_eq!(Class::from_figures(true, 0.0, 0.0, 0.0).passive, None);
        assert_eq!(
            Class::from_figures(false, 1.0, 0.0, -1.0).label(),
            "unstable, not passive"
        );
    }
}

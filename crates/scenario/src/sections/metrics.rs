//! `[metrics]`: thresholds of the figures.

use serde::{Deserialize, Serialize};

/// Default band of `pos_converge_s` on ‖p − p_d‖, m.
pub const DEFAULT_POS_BAND_M: f64 = 1e-3;
/// Default band of `force_converge_s` on |F_n − F_des|, N.
pub const DEFAULT_FORCE_BAND_N: f64 = 0.5;

/// `[metrics]`: thresholds of the figures.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// Band on ‖p − p_d‖ of `pos_converge_s`, m.
    #[serde(default = "default_pos_band")]
    pub pos_band_m: f64,
    /// Band on |F_n − F_des| of `force_converge_s`, N.
    #[serde(default = "default_force_band")]
    pub force_band_n: f64,
    /// The final window of the `*_late_*` tracking figures, s (none: those
    /// figures are not reported).
    pub late_window_s: Option<f64>,
}

fn default_pos_band() -> f64 {
    DEFAULT_POS_BAND_M
}

fn default_force_band() -> f64 {
    DEFAULT_FORCE_BAND_N
}

impl Default for MetricsSection {
    fn default() -> Self {
        MetricsSection {
            pos_band_m: default_pos_band(),
            force_band_n: default_force_band(),
            late_window_s: None,
        }
    }
}

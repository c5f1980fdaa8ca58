//! `[excitation]` as written: a virtual hand's known force (its signal is
//! built by [`crate::plan::excitation`]).

use serde::{Deserialize, Serialize};

/// `[excitation]` as written in a scenario.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExcitationSection {
    /// `multisine` or `chirp`.
    pub signal: crate::Signal,
    /// Excited band [f_lo, f_hi], Hz.
    pub band_hz: [f64; 2],
    /// Peak force of the signal, N.
    pub amplitude_n: f64,
    /// Task-frame axis the force pushes along: `x`, `y` or `z`.
    #[serde(default = "default_axis")]
    pub axis: crate::TranslationAxis,
    /// Start of the excitation, s.
    pub start_s: f64,
    /// Length of the excitation, s.
    pub duration_s: f64,
    /// Multisine: periods before the analysed ones (the first ramps in), ≥ 1.
    #[serde(default = "default_settle")]
    pub settle_periods: usize,
    /// Multisine: the most excited lines (`log`: log-spaced DFT bins over the
    /// band; `odd`: the odd bins left excited, thinned log-uniformly when the
    /// band holds more).
    #[serde(default = "default_lines")]
    pub lines: usize,
    /// Multisine: which DFT bins are excited, `odd` (default: odd bins, the
    /// middle one of every three consecutive odd bins and every even bin left
    /// unexcited to detect nonlinear distortion) or `log` (log-spaced bins).
    pub design: Option<crate::Design>,
    /// A second excitation window right after the first, as long and of the
    /// same lines, at this peak force, N: the linearity check
    /// (`z_linearity_err_db`, `z_linearity_err_deg`).
    pub linearity_amplitude_n: Option<f64>,
    /// Multisine: line spacing (1/period), Hz; default `band_hz[0]`.
    pub resolution_hz: Option<f64>,
    /// Chirp: Welch segment length, s; default `4 / band_hz[0]`.
    pub segment_s: Option<f64>,
}

fn default_axis() -> crate::TranslationAxis {
    crate::TranslationAxis::Z
}

fn default_settle() -> usize {
    2
}

fn default_lines() -> usize {
    24
}

//! `[excitation]` as written: a virtual hand's known force (its signal is
//! built by [`crate::plan::excitation`]).

use serde::{Deserialize, Serialize};

/// `[excitation]` as written in a scenario.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExcitationSection {
    /// `multisine` or `chirp`.
    pub signal: String,
    /// Excited band [f_lo, f_hi], Hz.
    pub band_hz: [f64; 2],
    /// Peak force of the signal, N.
    pub amplitude_n: f64,
    /// Task-frame axis the force pushes along: `x`, `y` or `z`.
    #[serde(default = "default_axis")]
    pub axis: String,
    /// Start of the excitation, s.
    pub start_s: f64,
    /// Length of the excitation, s.
    pub duration_s: f64,
    /// Multisine: periods before the analysed ones (the first ramps in), ≥ 1.
    #[serde(default = "default_settle")]
    pub settle_periods: usize,
    /// Multisine: number of excited lines (log-spaced DFT bins over the band).
    #[serde(default = "default_lines")]
    pub lines: usize,
    /// Multisine: line spacing (1/period), Hz; default `band_hz[0]`.
    pub resolution_hz: Option<f64>,
    /// Chirp: Welch segment length, s; default `4 / band_hz[0]`.
    pub segment_s: Option<f64>,
}

fn default_axis() -> String {
    "z".into()
}

fn default_settle() -> usize {
    2
}

fn default_lines() -> usize {
    24
}

//! `[perturbation]` as written: short force pulses from the virtual hand, whose
//! decay tells whether the closed loop is stable (built by
//! [`crate::plan::perturbation`]).

use serde::{Deserialize, Serialize};

/// `[perturbation]` as written in a scenario.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PerturbationSection {
    /// Task-frame axis the pulses push along: `x`, `y` or `z`.
    #[serde(default = "default_axis")]
    pub axis: crate::TranslationAxis,
    /// Peak force of each pulse along `+axis`, N (negative: along `−axis`), ≠ 0.
    pub force_n: f64,
    /// Length of each half-sine pulse, s.
    pub width_s: f64,
    /// Start of each pulse, s, increasing.
    pub at_s: Vec<f64>,
    /// How long the response is watched after each pulse's start, s.
    pub window_s: f64,
    /// The quiet window before each pulse (the loop's level at rest), s.
    #[serde(default = "default_before")]
    pub before_s: f64,
    /// The fraction of the response's peak its envelope must fall below by the
    /// end of the window (and stay below before the pulse), in (0, 1).
    #[serde(default = "default_decay_to")]
    pub decay_to: f64,
    /// The smallest decay rate of a response that has not yet fallen below
    /// `decay_to`, 1/s (> 0): a slower one is a sustained oscillation.
    #[serde(default = "default_min_decay")]
    pub min_decay_per_s: f64,
}

fn default_axis() -> crate::TranslationAxis {
    crate::TranslationAxis::Z
}

fn default_before() -> f64 {
    0.05
}

fn default_decay_to() -> f64 {
    0.01
}

fn default_min_decay() -> f64 {
    1.0
}

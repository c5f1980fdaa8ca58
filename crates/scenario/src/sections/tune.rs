//! `[tune]`: what `implab tune` tunes, for which target, against which
//! constraints (the procedure is implab-tune's).

use serde::Deserialize;

use crate::kinds::InnerLoopKind;

/// `[tune]`: the loops to tune for the scenario's target impedance, the
/// contact of the in-contact objective, the constraints and the search's
/// budget. The scenario itself is a press (`press_and_wipe` or
/// `press_and_hold` at a table) with an `[excitation]` along the task
/// normal: the tuner runs it in free space (the true table lowered) and in
/// contact.
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSection {
    /// The inner loops to tune (default: every built-in one).
    #[serde(default = "every_loop")]
    pub loops: Vec<InnerLoopKind>,
    /// How far below the planned surface the true table is put for the
    /// free-space runs, m (default 0.1: the tool never reaches it).
    #[serde(default = "default_free_drop")]
    pub free_table_drop_m: f64,
    /// The environment stiffness of the in-contact objective, N/m (default 1e4).
    #[serde(default = "default_contact")]
    pub contact_stiffness_n_m: f64,
    /// The stiffest table of the study: stability and passivity are checked
    /// pressing on it, N/m (default 1e6).
    #[serde(default = "default_stiffest")]
    pub stiffest_table_n_m: f64,
    /// The limit on the joint-torque noise that sensor and encoder noise
    /// cause: RMS per joint, as a fraction of the joint's actuator limit
    /// (default 0.01).
    #[serde(default = "default_noise")]
    pub torque_noise_max_frac: f64,
    /// Payloads at the tool the controller does not know, kg: the study's
    /// model error the tuned values must hold the constraints over (default
    /// none).
    #[serde(default)]
    pub payload_kg: Vec<f64>,
    /// Factors on the true link masses and inertias (the M̄ spread), the
    /// same way (default none).
    #[serde(default)]
    pub link_mass_scale: Vec<f64>,
    /// Candidates evaluated per loop, the initial design and the search
    /// together (default 40).
    #[serde(default = "default_evaluations")]
    pub evaluations: usize,
    /// Seed of the initial design (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Whether DB-IC's model may hold the URDF's joint friction (default
    /// true; `false` tunes it without).
    #[serde(default = "yes")]
    pub dbic_friction: bool,
}

fn every_loop() -> Vec<InnerLoopKind> {
    InnerLoopKind::ALL.to_vec()
}

fn default_free_drop() -> f64 {
    0.1
}

fn default_contact() -> f64 {
    1e4
}

fn default_stiffest() -> f64 {
    1e6
}

fn default_noise() -> f64 {
    0.01
}

fn default_evaluations() -> usize {
    40
}

fn default_seed() -> u64 {
    1
}

fn yes() -> bool {
    true
}

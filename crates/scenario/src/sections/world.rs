//! `[world]` (the truth where it differs from the controller's model) and
//! `[sim]`.

use serde::{Deserialize, Serialize};

/// `[world]`: the truth the simulation holds where it differs from the
/// controller's nominal (URDF) model. Every default leaves MuJoCo as built.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSection {
    /// Extra payload at the tool point, kg (the controller does not know it).
    #[serde(default)]
    pub payload_kg: f64,
    /// Factor on every robot link mass and inertia (1: as modelled).
    pub link_mass_scale: Option<f64>,
    /// Factor on every joint's armature (reflected rotor inertia).
    pub armature_scale: Option<f64>,
    /// Joint dry friction per joint, N·m (replaces the model's).
    pub joint_frictionloss_nm: Option<Vec<f64>>,
    /// Joint viscous damping per joint, N·m·s/rad (replaces the model's).
    pub joint_damping_nm_s_rad: Option<Vec<f64>>,
    /// Elastic joints (off by default): each joint's motor and link sides coupled by a
    /// spring, the armature on the motor side, the encoders on the motor side.
    #[serde(default)]
    pub joint_elastic: bool,
    /// Joint stiffness of elastic joints per joint, N·m/rad (default: the
    /// robot description's drive stiffness; required with `joint_elastic`).
    pub joint_stiffness_nm_rad: Option<Vec<f64>>,
    /// Structural damping between motor and link of elastic joints per joint,
    /// N·m·s/rad (default 0).
    pub joint_elastic_damping_nm_s_rad: Option<Vec<f64>>,
    /// Dinnerware positions on the table, table-frame (x, y) in m, by body name
    /// (`dish_plate`, `dish_bowl`, `dish_cup`); unnamed dishes stay.
    #[serde(default)]
    pub dish_xy_m: std::collections::BTreeMap<String, [f64; 2]>,
}

/// `[sim]`
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Physics timestep, s.
    pub timestep_s: f64,
    /// Control period L, s (a whole multiple of the timestep).
    pub control_period_s: f64,
    /// Let resting dinnerware that the robot cannot reach sleep (default
    /// true; `false` simulates every dish at every step).
    #[serde(default = "default_sleep")]
    pub sleep: bool,
}

fn default_sleep() -> bool {
    true
}

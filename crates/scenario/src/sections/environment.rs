//! What the tool touches: `[table]`, `[ring]`, and the believed table `[plan]`.

use serde::{Deserialize, Serialize};

/// `[table]`
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TableSection {
    /// Centre of the top surface in the robot base frame, m.
    pub position_m: [f64; 3],
    /// Roll, pitch, yaw of the surface frame (R = Rz·Ry·Rx), rad.
    #[serde(default)]
    pub rpy_rad: [f64; 3],
    /// Normal stiffness of the surface, N/m.
    pub stiffness_n_m: f64,
    /// Normal damping of the surface, N·s/m.
    pub damping_n_s_m: f64,
    /// Coulomb friction coefficient between the tool pad and the surface.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Slip speed of the friction regularisation, m/s (viscous below it).
    #[serde(default = "default_slip_speed")]
    pub slip_speed_m_s: f64,
}

fn default_friction() -> f64 {
    0.3
}

fn default_slip_speed() -> f64 {
    1e-3
}

/// `[ring]`: the inner wall of a ring around a vertical axis, pressed from
/// inside (the tool pushes radially outward), with the compliant surface law
/// of the table.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RingSection {
    /// A point of the ring's vertical axis at the middle of the wall's band,
    /// base frame, m.
    pub centre_m: [f64; 3],
    /// Radius of the undeformed wall, m.
    pub radius_m: f64,
    /// Half height of the band of the wall the law acts on, m.
    #[serde(default = "default_half_height")]
    pub half_height_m: f64,
    /// Normal stiffness of the wall, N/m.
    pub stiffness_n_m: f64,
    /// Normal damping of the wall, N·s/m.
    pub damping_n_s_m: f64,
    /// Coulomb friction coefficient between the tool point and the wall.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Slip speed of the friction regularisation, m/s.
    #[serde(default = "default_slip_speed")]
    pub slip_speed_m_s: f64,
}

fn default_half_height() -> f64 {
    0.03
}

/// `[plan]`: the table pose the trajectory is planned on.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlanSection {
    /// Believed centre of the top surface, m (default: the true one).
    pub table_position_m: Option<[f64; 3]>,
    /// Believed roll, pitch, yaw, rad (default: the true ones).
    pub table_rpy_rad: Option<[f64; 3]>,
}

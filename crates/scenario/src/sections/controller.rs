//! `[controller]` and the sections of the loops under it: `[impedance]`,
//! `[tdc]`, `[dbic]`, `[joint]`, `[nominal]`.

use serde::{Deserialize, Serialize};

use crate::kinds::{FrictionModel, InnerLoopChoice, InnerLoopKind, OuterLoopChoice, OuterLoopKind};

/// `[controller]`: the outer loop and the inner loop under it.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Inner loop: `tdc` (eq. 6), `tdc_pid` (eq. 7), `joint_pid` (joint PID
    /// with nominal gravity compensation: the commercial baseline),
    /// `joint_pd`, `fuzzy_pd` (paper 001) or `dbic` (dynamics-based impedance
    /// control from the nominal model; it replaces the outer loop), or the
    /// name of a user's loop that the program registers
    /// ([`crate::registry`]).
    #[serde(default = "default_inner")]
    pub inner: InnerLoopChoice,
    /// Outer loop: `impedance` (eq. 1: x_r from x_d and F_int) or
    /// `force_tracking` (the impedance driven by F_int − F_des on the
    /// compliant axes, paper 001), or the name of a user's loop.
    #[serde(default = "default_outer")]
    pub outer: OuterLoopChoice,
    /// Desired normal force while contact is planned, N (pressing is
    /// positive); used by `force_tracking` and a user's outer loop (the
    /// built-in `impedance` refuses a value other than 0).
    #[serde(default)]
    pub f_des_n: f64,
    /// Regulate B_d and K_d with the fuzzy impedance regulator (paper 001).
    #[serde(default)]
    pub fuzzy_impedance: bool,
    /// The tool mass beyond the sensor the controller believes in, kg (for
    /// gravity compensation of a `physical` sensor reading; default: the
    /// URDF's links from `robot.tool_body` on).
    pub tool_mass_kg: Option<f64>,
    /// The believed tool centre of mass in the sensor frame, m (default: the
    /// URDF's, as for the mass).
    pub tool_com_m: Option<[f64; 3]>,
}

fn default_inner() -> InnerLoopChoice {
    InnerLoopKind::Tdc.into()
}

fn default_outer() -> OuterLoopChoice {
    OuterLoopKind::Impedance.into()
}

impl Default for ControllerSection {
    fn default() -> Self {
        ControllerSection {
            inner: default_inner(),
            outer: default_outer(),
            f_des_n: 0.0,
            fuzzy_impedance: false,
            tool_mass_kg: None,
            tool_com_m: None,
        }
    }
}

/// The inner loops a scenario can name.
pub const INNER_LOOPS: &[InnerLoopKind] = InnerLoopKind::ALL;

/// `[dbic]`: DB-IC's target error dynamics ë + K1·ė + K2·e = F/M on the task
/// axes the impedance does not make compliant (the translations where
/// `impedance.active` is false, and every rotation), with M the impedance mass
/// there ([`DBIC_ROT_INERTIA_KG_M2`] on the rotations).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DbicSection {
    /// K1 per task axis (x, y, z, rx, ry, rz), 1/s (ignored on compliant axes).
    #[serde(default = "default_dbic_k1")]
    pub k1: [f64; 6],
    /// K2 per task axis, 1/s² (ignored on compliant axes).
    #[serde(default = "default_dbic_k2")]
    pub k2: [f64; 6],
    /// K1 of the posture rows (`robot.posture_joints`), 1/s (their target
    /// dynamics ë + K1·ė + K2·e = 0, unit mass: no force acts there).
    #[serde(default = "default_posture_k1")]
    pub posture_k1: f64,
    /// K2 of the posture rows, 1/s².
    #[serde(default = "default_posture_k2")]
    pub posture_k2: f64,
}

/// DB-IC's target rotational inertia on the rigid rotations, kg·m².
pub const DBIC_ROT_INERTIA_KG_M2: f64 = 0.1;

/// Critically damped at 20 rad/s: K1 = 2·20 1/s.
fn default_dbic_k1() -> [f64; 6] {
    [40.0; 6]
}

/// K2 = 20² 1/s².
fn default_dbic_k2() -> [f64; 6] {
    [400.0; 6]
}

impl Default for DbicSection {
    fn default() -> Self {
        DbicSection {
            k1: default_dbic_k1(),
            k2: default_dbic_k2(),
            posture_k1: default_posture_k1(),
            posture_k2: default_posture_k2(),
        }
    }
}

/// `[joint]`: gains of the joint-space inner loops, one per joint (the
/// robot's description may give defaults).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointSection {
    /// Proportional gains, N·m/rad (required by `joint_pid`, `joint_pd`,
    /// `fuzzy_pd`).
    #[serde(default)]
    pub kp_nm_rad: Vec<f64>,
    /// Integral gains, N·m/(rad·s) (required by `joint_pid`).
    #[serde(default)]
    pub ki_nm_rad_s: Vec<f64>,
    /// Derivative gains, N·m·s/rad (required by the three joint loops).
    #[serde(default)]
    pub kd_nm_s_rad: Vec<f64>,
    /// Fuzzy PD: half-width of the position-error universe, rad.
    #[serde(default = "default_e_range")]
    pub fuzzy_e_range_rad: f64,
    /// Fuzzy PD: half-width of the velocity-error universe, rad/s.
    #[serde(default = "default_ed_range")]
    pub fuzzy_ed_range_rad_s: f64,
}

fn default_e_range() -> f64 {
    0.01
}

fn default_ed_range() -> f64 {
    0.1
}

impl Default for JointSection {
    fn default() -> Self {
        JointSection {
            kp_nm_rad: Vec::new(),
            ki_nm_rad_s: Vec::new(),
            kd_nm_s_rad: Vec::new(),
            fuzzy_e_range_rad: default_e_range(),
            fuzzy_ed_range_rad_s: default_ed_range(),
        }
    }
}

/// `[nominal]`: the controller's dynamic model (from the URDF) where it needs
/// one (joint_pid, joint_pd, fuzzy_pd gravity compensation; dbic).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NominalSection {
    /// Armature (reflected rotor inertia) per joint, kg·m² (the URDF has
    /// none; default: the robot description's, else none).
    #[serde(default)]
    pub armature_kg_m2: Vec<f64>,
    /// Factor on the URDF link masses.
    #[serde(default = "super::sensor::unit")]
    pub mass_scale: f64,
    /// Payload at the tool point the controller believes in, kg.
    #[serde(default)]
    pub payload_kg: f64,
    /// The joint friction the model holds: `none` (default) or `urdf` (the
    /// URDF's viscous and Coulomb friction; DB-IC then compensates it).
    #[serde(default = "no_friction")]
    pub friction: FrictionModel,
    /// Slip speed v_s of the modelled Coulomb friction `F_c·tanh(q̇/v_s)`,
    /// rad/s (default 0.01; `friction = "urdf"` only).
    pub friction_slip_rad_s: Option<f64>,
}

fn no_friction() -> FrictionModel {
    FrictionModel::None
}

impl Default for NominalSection {
    fn default() -> Self {
        NominalSection {
            armature_kg_m2: Vec::new(),
            mass_scale: 1.0,
            payload_kg: 0.0,
            friction: FrictionModel::None,
            friction_slip_rad_s: None,
        }
    }
}

/// `[impedance]`: translational target impedance along the task axes (task
/// frame = planned table frame, z = surface normal).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSection {
    /// M_d per task axis x, y, z, kg.
    pub mass_kg: [f64; 3],
    /// B_d per task axis, N·s/m (give this or `damping_ratio`, not both; read it
    /// through [`ImpedanceSection::damping`]).
    pub damping_n_s_m: Option<[f64; 3]>,
    /// ζ per task axis: B_d = 2ζ·√(M_d·(K_d + k_guess)), the damping ratio of the
    /// contact mode of M_d against K_d in parallel with an environment of stiffness
    /// `damping_ratio_env_stiffness_n_m` (0: the free-space mode).
    pub damping_ratio: Option<[f64; 3]>,
    /// k_guess of `damping_ratio`: the environment stiffness the damping is designed
    /// for, N/m (default 0: free space).
    pub damping_ratio_env_stiffness_n_m: Option<f64>,
    /// K_d per task axis, N/m.
    pub stiffness_n_m: [f64; 3],
    /// Which task axes are compliant (the others track x_d exactly).
    pub active: [bool; 3],
    /// Rotational M_d about the task axes, kg·m² (used where `rot_active`).
    #[serde(default = "default_rot_mass")]
    pub rot_inertia_kg_m2: [f64; 3],
    /// Rotational B_d, N·m·s/rad.
    #[serde(default = "default_rot_damping")]
    pub rot_damping_nm_s_rad: [f64; 3],
    /// Rotational K_d, N·m/rad.
    #[serde(default = "default_rot_stiffness")]
    pub rot_stiffness_nm_rad: [f64; 3],
    /// Which rotations are compliant, on a proper orientation error (default:
    /// none: the orientation is held).
    #[serde(default)]
    pub rot_active: [bool; 3],
}

impl ImpedanceSection {
    /// B_d per task axis, N·s/m: `damping_n_s_m`, or from `damping_ratio` as
    /// B_d = 2ζ·√(M_d·(K_d + k_guess)).
    #[must_use]
    pub fn damping(&self) -> [f64; 3] {
        match (self.damping_n_s_m, self.damping_ratio) {
            (Some(b), _) => b,
            (None, Some(z)) => damping_from_ratio(
                self.mass_kg,
                self.stiffness_n_m,
                z,
                self.damping_ratio_env_stiffness_n_m.unwrap_or(0.0),
            ),
            (None, None) => [0.0; 3],
        }
    }
}

/// B = 2ζ·√(M·(K + k_env)) per axis, N·s/m, from M (kg), K (N/m), ζ and an environment
/// stiffness k_env (N/m) in parallel with K.
#[must_use]
pub fn damping_from_ratio(
    m_kg: [f64; 3],
    k_n_m: [f64; 3],
    zeta: [f64; 3],
    k_env_n_m: f64,
) -> [f64; 3] {
    [0, 1, 2].map(|i| 2.0 * zeta[i] * (m_kg[i] * (k_n_m[i] + k_env_n_m)).sqrt())
}

fn default_rot_mass() -> [f64; 3] {
    [0.05; 3]
}

fn default_rot_damping() -> [f64; 3] {
    [10.0; 3]
}

fn default_rot_stiffness() -> [f64; 3] {
    [50.0; 3]
}

/// `[tdc]`: time-delay control gains, eq. (6).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TdcSection {
    /// Diagonal of the constant M̄ per joint, kg·m².
    pub m_bar: Vec<f64>,
    /// K1 per Cartesian axis (x, y, z, rx, ry, rz), 1/s; the robot's
    /// `task_axes` pick the ones used.
    pub k1: [f64; 6],
    /// K2 per Cartesian axis, 1/s².
    pub k2: [f64; 6],
    /// K1 of the posture rows (`robot.posture_joints`), 1/s.
    #[serde(default = "default_posture_k1")]
    pub posture_k1: f64,
    /// K2 of the posture rows, 1/s².
    #[serde(default = "default_posture_k2")]
    pub posture_k2: f64,
}

/// The posture rows' default error dynamics: critically damped at 20 rad/s.
fn default_posture_k1() -> f64 {
    40.0
}

/// K2 = 20² 1/s².
fn default_posture_k2() -> f64 {
    400.0
}

//! Paper 001's experiment on a 2-DOF SCARA: plain-PD impedance against fuzzy-PD
//! impedance, tracking a circle while holding a desired contact force that steps
//! to 4 N at 1.5 s against a compliant surface.
//!
//! # The task
//! - Desired path (the paper's circle, X sine and Y cosine, scaled to the arm):
//!   `x_d = c_x + r sin ωt`, `y_d = c_y + r cos ωt`, at the tool point's constant height.
//! - The surface: the inner wall of a compliant ring (a cylindrical bore) around
//!   the circle's axis, so the circle lies on the undeformed wall and the contact
//!   normal is the circle's outward radial direction `n(t) = (sin ωt, cos ωt)`.
//!   Its law is implab's surface in N/m ([`implab_sim::RingSurface`]).
//!   This is the one geometry in which a planar 2-DOF arm can track the circle in
//!   x *and* y and press a force at the same time (a flat wall would fix one
//!   coordinate).
//! - Desired normal force `F_des(t) = 0` before `force.step_time_s`, then
//!   `force.desired_n`: the robot pushes the wall outward along `n`, so
//!   `F_des,base = F_des·n` in the `F_int` convention of the metrics contract.
//!   Holding `F_des` against a wall at the planned radius means a steady radial
//!   indentation `F_des/k_e` beyond the circle (0.8 mm for 4 N and 5 kN/m).
//!
//! # The controllers (same base gains for both)
//! Position-based impedance with the force-tracking outer loop of paper 001 in a
//! task frame that turns with the path, `R_task = [n, ẑ × n, ẑ]`:
//! - normal axis: [`AxisMode::ForceTracking`], `M ë + B ė = F_int,n − F_des`;
//! - tangential axis: [`AxisMode::Impedance`], `M ë + B ė + K e = F_int,t` (friction);
//! - reference `p_r = p_d − R e` with the exact derivatives of the turning frame,
//!   `v_r = v_d − (R ė + ω×R e)`, `a_r = a_d − (R ë + 2ω×R ė + ω×(ω×R e))`.
//!
//! (a) `pd`: fixed `M, B, K` ([`ImpedanceFilter`]) and [`JointPd`] behind the DLS IK;
//! (b) `fuzzy`: [`FuzzyImpedanceRegulator`] adjusting `B` and `K` from the task
//!     error `R_taskᵀ(p_r − p)` = `R_taskᵀ(p_d − p) − e` (p from the encoders' FK,
//!     `e` the outer loop's deviation), zero at the designed steady state, and
//!     [`FuzzyPd`].
//!
//! The controllers see the joint encoders, the wrist sensor and the plan only;
//! MuJoCo's ground truth goes to the trace and the metrics.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use implab_control::{
    AxisMode, Chain, DlsIk, FuzzyImpedanceParams, FuzzyImpedanceRegulator, FuzzyPd, FuzzyPdParams,
    IkParams, ImpedanceFilter, ImpedanceParams, JointLoopOutput, JointMeasurement, JointPd,
    TaskTarget,
};
use implab_mujoco::Model;
use implab_sim::{
    f_int_at_point, Aft200Config, EnvKind, EnvSpec, Plant, RingSurface, RobotNames, Scene,
    SimError, SurfaceParams,
};

/// Number of SCARA joints.
const SCARA_NJ: usize = 2;

/// The names of the SCARA's MJCF (`assets/scara/scara.xml`, as its
/// `robot.toml` gives them); the ring acts on the tool point, so no pad.
fn scara_names() -> RobotNames {
    let s = |v: &str| v.to_string();
    RobotNames {
        joints: vec![s("joint_1"), s("joint_2")],
        actuators: vec![s("act_1"), s("act_2")],
        base: s("base_link"),
        flange: s("link_2"),
        sensor_site: s("ft_sensor"),
        force_sensor: s("ft_force"),
        torque_sensor: s("ft_torque"),
        tool_body: s("quill"),
        tool_pad: None,
        tool_point: s("tcp"),
        keyframe: s("home"),
    }
}
use nalgebra::{
    Isometry3, Matrix3, Rotation3, SVector, Translation3, UnitQuaternion, Vector3, Vector6,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Deserialize;

use crate::metrics::{self, fmt_value, Metric, Metrics, MetricsConfig};
use crate::plot::{self, Dash, Figure, ImageFormat, PlotError, FONT, INK};
use crate::record::Trace;
use crate::scenario::ScenarioError;

/// Why a SCARA run or writing its outputs failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScaraError {
    /// A bad scenario value found when the run is built (it names file, line and key).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scene does not load.
    #[error("loading {}: {source}", path.display())]
    Model {
        /// The MJCF scene.
        path: PathBuf,
        /// MuJoCo's error.
        source: implab_mujoco::MjError,
    },
    /// The URDF does not give the chain the controller needs.
    #[error("reading {}: {source}", path.display())]
    Urdf {
        /// The URDF.
        path: PathBuf,
        /// What is wrong with it.
        source: implab_control::ControlError,
    },
    /// A controller parameter the control crate refuses.
    #[error(transparent)]
    Control(#[from] implab_control::ControlError),
    /// The plant refused a setting or failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// An output file or folder could not be written.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: crate::BoxError,
    },
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// A write error at `path`.
fn write_err<E: Into<crate::BoxError>>(path: &Path) -> impl FnOnce(E) -> ScaraError + '_ {
    move |e| ScaraError::Write {
        path: path.to_owned(),
        source: e.into(),
    }
}

/// The controller's chain from the URDF, base link to `tip`.
fn chain_to(sc: &ScaraScenario, tip: &str) -> Result<Chain<SCARA_NJ>, ScaraError> {
    Chain::<SCARA_NJ>::from_urdf_file(&sc.urdf_path, "base_link", tip).map_err(|source| {
        ScaraError::Urdf {
            path: sc.urdf_path.clone(),
            source,
        }
    })
}

/// Task rows of the inner loops: x and y of the tool point.
const ROWS: [usize; SCARA_NJ] = [0, 1];

/// Distance from the desired point beyond which the run counts as having left the workspace, m
/// (more than the 0.3 m of a start at the circle's centre).
const WORKSPACE_LIMIT_M: f64 = 0.5;

// ---------------------------------------------------------------- scenario

/// A SCARA scenario file as written (strict TOML; see `scenarios/scara_fuzzy_vs_pd.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScaraScenario {
    /// Must be `"scara"`: how `implab run` tells this file from an M1013 scenario.
    pub kind: crate::kinds::ScenarioKind,
    /// Name of the scenario, used in plot titles.
    pub name: String,
    /// Seed of the sensor noise (both controllers see the same noise sequence).
    #[serde(default)]
    pub seed: u64,
    /// Output folder (relative to the working directory).
    pub output_dir: PathBuf,
    /// Simulation settings.
    pub sim: ScaraSimSection,
    /// The desired circle and the start of the robot.
    pub path: PathSection,
    /// The desired contact force.
    pub force: ForceSection,
    /// The true compliant ring.
    pub surface: RingSection,
    /// The base target impedance of both controllers.
    pub impedance: ScaraImpedanceSection,
    /// The base joint PD gains of both controllers.
    pub pd: PdSection,
    /// The fuzzy self-tuning PD (controller `fuzzy` only).
    pub fuzzy_pd: FuzzyPdSection,
    /// The fuzzy impedance regulator (controller `fuzzy` only).
    pub fuzzy_impedance: FuzzyImpedanceSection,
    /// The wrist force/torque sensor.
    #[serde(default)]
    pub sensor: ScaraSensorSection,
    /// Bands and windows of the convergence figures.
    #[serde(default)]
    pub metrics: ScaraMetricsSection,
    /// Bounds checked by `implab check` on each controller's figures (those
    /// of `comparison.csv`): `[expect.pd]` and `[expect.fuzzy]` (optional).
    #[serde(default)]
    pub expect: Option<toml::Table>,
}

/// `[sim]`: files and timing.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScaraSimSection {
    /// MJCF scene (relative to the scenario file).
    pub scene: PathBuf,
    /// URDF of the controller's model (relative to the scenario file).
    pub urdf: PathBuf,
    /// Physics timestep, s.
    pub timestep_s: f64,
    /// Control period L, s (a whole multiple of the timestep).
    pub control_period_s: f64,
    /// Length of each run, s.
    pub duration_s: f64,
}

/// `[path]`: the desired circle `x = c_x + r sin ωt`, `y = c_y + r cos ωt`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    /// Centre `(c_x, c_y)` in the base frame, m.
    pub centre_m: [f64; 2],
    /// Radius r, m.
    pub radius_m: f64,
    /// Angular rate ω, rad/s.
    pub omega_rad_s: f64,
    /// Start of the tool (at rest) relative to the circle's start point `x_d(0)`, base frame, m.
    #[serde(default)]
    pub start_offset_m: [f64; 2],
    /// Sign of joint 2 in the start configuration (+1 or −1): which elbow.
    #[serde(default = "one_i")]
    pub elbow_sign: i64,
}

fn one_i() -> i64 {
    1
}

/// `[force]`: the desired normal force, a step.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceSection {
    /// Time of the step, s.
    pub step_time_s: f64,
    /// Desired normal force after the step, N (≥ 0; 0 before the step).
    pub desired_n: f64,
}

/// `[surface]`: the true ring (defaults: the planned circle).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingSection {
    /// Centre of the ring's axis, base frame x, y, m (default: the path centre).
    pub centre_m: Option<[f64; 2]>,
    /// Radius of the undeformed wall, m (default: the path radius).
    pub radius_m: Option<f64>,
    /// Normal stiffness k_e, N/m.
    pub stiffness_n_m: f64,
    /// Normal damping b_e, N·s/m.
    pub damping_n_s_m: f64,
    /// Coulomb friction coefficient between tool and wall.
    pub friction: f64,
    /// Slip speed of the friction regularisation, m/s.
    pub slip_speed_m_s: f64,
    /// Half height of the wall band the law acts on, around the tool height, m.
    pub half_height_m: f64,
}

/// `[impedance]`: the base target impedance, per task axis `[normal, tangential]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScaraImpedanceSection {
    /// Target inertia M_d, kg.
    pub mass_kg: [f64; 2],
    /// Target damping B_d, N·s/m.
    pub damping_n_s_m: [f64; 2],
    /// Target stiffness K_d of the tangential axis, N/m (the normal axis tracks
    /// the force and has no stiffness).
    pub stiffness_tangential_n_m: f64,
}

/// `[pd]`: the base joint gains (both controllers).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdSection {
    /// Proportional gains Kp per joint, N·m/rad.
    pub kp_nm_rad: [f64; 2],
    /// Derivative gains Kd per joint, N·m·s/rad.
    pub kd_nm_s_rad: [f64; 2],
}

/// `[fuzzy_pd]`: scaling of the fuzzy self-tuning PD.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyPdSection {
    /// Half-width E of the joint-error universe per joint, rad.
    pub e_range_rad: [f64; 2],
    /// Half-width Ė of the joint-rate-error universe per joint, rad/s.
    pub ed_range_rad_s: [f64; 2],
    /// ΔKp_max / Kp0, in [0, 1].
    pub dkp_max_frac: f64,
    /// ΔKd_max / Kd0, in [0, 1].
    pub dkd_max_frac: f64,
}

/// `[fuzzy_impedance]`: scaling of the fuzzy impedance regulator.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyImpedanceSection {
    /// Half-width E of the position-error universe `[normal, tangential]`, m.
    pub e_range_m: [f64; 2],
    /// Half-width Ė of the error-rate universe `[normal, tangential]`, m/s.
    pub ed_range_m_s: [f64; 2],
    /// ΔB_max / B0, in [0, 1].
    pub db_max_frac: f64,
    /// ΔK_max / K0, in [0, 1] (acts on the tangential axis only).
    pub dk_max_frac: f64,
}

/// `[sensor]`: the wrist sensor (an emulated AFT200, contact force only).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScaraSensorSection {
    /// `ideal`, `datasheet` or `measured` ([`Aft200Config`] presets).
    #[serde(default = "default_preset")]
    pub preset: crate::kinds::SensorPreset,
    /// Output rate, Hz (100–1000).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Latency, whole output samples.
    #[serde(default)]
    pub latency_samples: usize,
    /// Factor on the preset's noise σ.
    #[serde(default = "unit")]
    pub noise_scale: f64,
}

fn default_preset() -> crate::kinds::SensorPreset {
    crate::kinds::SensorPreset::Ideal
}

fn default_rate() -> f64 {
    1000.0
}

fn unit() -> f64 {
    1.0
}

impl Default for ScaraSensorSection {
    fn default() -> Self {
        ScaraSensorSection {
            preset: default_preset(),
            rate_hz: default_rate(),
            latency_samples: 0,
            noise_scale: 1.0,
        }
    }
}

/// `[metrics]`: bands of the convergence times and the final window.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScaraMetricsSection {
    /// Band on ‖p − p_d‖ of `pos_converge_s`, m.
    #[serde(default = "default_pos_band")]
    pub pos_band_m: f64,
    /// Band on |F_n − F_des| of `force_converge_s`, N.
    #[serde(default = "default_force_band")]
    pub force_band_n: f64,
    /// Length of the final window of the `*_late_*` figures, s.
    #[serde(default = "default_late")]
    pub late_window_s: f64,
}

fn default_pos_band() -> f64 {
    metrics::DEFAULT_POS_BAND_M
}

fn default_force_band() -> f64 {
    metrics::DEFAULT_FORCE_BAND_N
}

fn default_late() -> f64 {
    2.0
}

impl Default for ScaraMetricsSection {
    fn default() -> Self {
        ScaraMetricsSection {
            pos_band_m: default_pos_band(),
            force_band_n: default_force_band(),
            late_window_s: default_late(),
        }
    }
}

/// A validated SCARA scenario with resolved paths.
#[derive(Debug, Clone)]
pub struct ScaraScenario {
    /// The file it came from.
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// The settings as written, validated.
    pub raw: RawScaraScenario,
    /// Scene file, resolved.
    pub scene_path: PathBuf,
    /// URDF file, resolved.
    pub urdf_path: PathBuf,
}

use crate::scenario::{finite, non_negative, positive, Invalid};

fn fraction(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must lie in [0, 1], got {}", crate::limits::num(v)),
        ))
    }
}

impl ScaraSensorSection {
    /// The sensor settings of this section with the noise seed `seed`.
    ///
    /// # Errors
    /// `(key, message)` for an unknown preset or a bad value.
    pub fn config(&self, seed: u64) -> Result<Aft200Config, (String, String)> {
        let mut c = self.preset.config();
        c.rate_hz = self.rate_hz;
        c.latency_samples = self.latency_samples;
        c.noise_sigma *= self.noise_scale;
        c.seed = seed;
        c.validate()
            .map_err(|e| (format!("sensor.{}", e.field), e.message))?;
        Ok(c)
    }
}

/// Checks every value of a parsed SCARA scenario; the error names the key.
fn validate(r: &RawScaraScenario) -> Result<(), Invalid> {
    expect_bounds(r)?;
    let s = &r.sim;
    positive("sim.timestep_s", s.timestep_s)?;
    positive("sim.control_period_s", s.control_period_s)?;
    implab_sim::substeps(s.control_period_s, s.timestep_s)
        .map_err(|e| ("sim.control_period_s".to_string(), e.to_string()))?;
    positive("sim.duration_s", s.duration_s)?;
    let p = &r.path;
    finite("path.centre_m", &p.centre_m)?;
    positive("path.radius_m", p.radius_m)?;
    if !p.omega_rad_s.is_finite() {
        return Err(("path.omega_rad_s".into(), "must be a finite number".into()));
    }
    finite("path.start_offset_m", &p.start_offset_m)?;
    if p.elbow_sign != 1 && p.elbow_sign != -1 {
        return Err((
            "path.elbow_sign".into(),
            format!("must be 1 or -1, got {}", p.elbow_sign),
        ));
    }
    non_negative("force.step_time_s", r.force.step_time_s)?;
    non_negative("force.desired_n", r.force.desired_n)?;
    let w = &r.surface;
    if let Some(c) = &w.centre_m {
        finite("surface.centre_m", c)?;
    }
    if let Some(v) = w.radius_m {
        positive("surface.radius_m", v)?;
    }
    positive("surface.stiffness_n_m", w.stiffness_n_m)?;
    non_negative("surface.damping_n_s_m", w.damping_n_s_m)?;
    non_negative("surface.friction", w.friction)?;
    positive("surface.slip_speed_m_s", w.slip_speed_m_s)?;
    positive("surface.half_height_m", w.half_height_m)?;
    let i = &r.impedance;
    for k in 0..2 {
        positive("impedance.mass_kg", i.mass_kg[k])?;
        non_negative("impedance.damping_n_s_m", i.damping_n_s_m[k])?;
        positive("fuzzy_pd.e_range_rad", r.fuzzy_pd.e_range_rad[k])?;
        positive("fuzzy_pd.ed_range_rad_s", r.fuzzy_pd.ed_range_rad_s[k])?;
        positive("fuzzy_impedance.e_range_m", r.fuzzy_impedance.e_range_m[k])?;
        positive(
            "fuzzy_impedance.ed_range_m_s",
            r.fuzzy_impedance.ed_range_m_s[k],
        )?;
        positive("pd.kp_nm_rad", r.pd.kp_nm_rad[k])?;
        positive("pd.kd_nm_s_rad", r.pd.kd_nm_s_rad[k])?;
    }
    positive("impedance.damping_n_s_m", i.damping_n_s_m[0])?;
    non_negative(
        "impedance.stiffness_tangential_n_m",
        i.stiffness_tangential_n_m,
    )?;
    fraction("fuzzy_pd.dkp_max_frac", r.fuzzy_pd.dkp_max_frac)?;
    fraction("fuzzy_pd.dkd_max_frac", r.fuzzy_pd.dkd_max_frac)?;
    fraction("fuzzy_impedance.db_max_frac", r.fuzzy_impedance.db_max_frac)?;
    fraction("fuzzy_impedance.dk_max_frac", r.fuzzy_impedance.dk_max_frac)?;
    r.sensor.config(r.seed)?;
    non_negative("sensor.noise_scale", r.sensor.noise_scale)?;
    positive("metrics.pos_band_m", r.metrics.pos_band_m)?;
    positive("metrics.force_band_n", r.metrics.force_band_n)?;
    positive("metrics.late_window_s", r.metrics.late_window_s)?;
    if r.metrics.late_window_s > s.duration_s {
        return Err((
            "metrics.late_window_s".into(),
            format!(
                "must not exceed sim.duration_s = {} s, got {}",
                s.duration_s, r.metrics.late_window_s
            ),
        ));
    }
    Ok(())
}

/// Whether scenario text declares a `kind` at its top level (how the CLI tells
/// a SCARA scenario, `kind = "scara"`, from an M1013 one, which has none; a
/// misspelled kind is refused by the SCARA parser, listing the kinds). Text
/// that is not TOML is not.
#[must_use]
pub fn is_scara_scenario(text: &str) -> bool {
    text.parse::<toml::Table>()
        .ok()
        .is_some_and(|t| t.contains_key("kind"))
}

impl ScaraScenario {
    /// Reads and validates a SCARA scenario file (it must say `kind = "scara"`).
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn load(path: &Path) -> Result<ScaraScenario, ScenarioError> {
        Self::parse(path, &crate::scenario::read_text(path)?)
    }

    /// Parses and validates SCARA scenario text; `path` names it in errors and
    /// anchors its relative paths.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn parse(path: &Path, text: &str) -> Result<ScaraScenario, ScenarioError> {
        let doc: toml::Table =
            toml::from_str(text).map_err(|e| crate::scenario::toml_error(path, text, &e))?;
        let key_error =
            |(key, msg): (String, String)| crate::scenario::key_error(path, text, &key, msg);
        // the scenario path's checks: exact array lengths, finite bounded numbers
        let raw: RawScaraScenario = crate::scenario::deserialize_doc(&doc).map_err(key_error)?;
        validate(&raw).map_err(key_error)?;
        crate::limits::ceiling(&doc).map_err(key_error)?;
        let (scene_path, urdf_path) =
            crate::scenario::model_files(path, text, &raw.sim.scene, &raw.sim.urdf)?;
        Ok(ScaraScenario {
            path: path.to_path_buf(),
            text: text.to_string(),
            raw,
            scene_path,
            urdf_path,
        })
    }

    /// The true ring of the scenario (tool-point height `z_m`, m).
    #[must_use]
    pub fn ring(&self, z_m: f64) -> RingSurface {
        let r = &self.raw;
        let c = r.surface.centre_m.unwrap_or(r.path.centre_m);
        RingSurface {
            centre_m: Vector3::new(c[0], c[1], z_m),
            radius_m: r.surface.radius_m.unwrap_or(r.path.radius_m),
            half_height_m: r.surface.half_height_m,
            params: SurfaceParams {
                stiffness_n_m: r.surface.stiffness_n_m,
                damping_n_s_m: r.surface.damping_n_s_m,
                friction: r.surface.friction,
                slip_speed_m_s: r.surface.slip_speed_m_s,
            },
        }
    }

    /// The desired circle of the scenario at tool-point height `z_m` (m).
    #[must_use]
    pub fn circle(&self, z_m: f64) -> Circle {
        let p = &self.raw.path;
        Circle {
            centre_m: Vector3::new(p.centre_m[0], p.centre_m[1], z_m),
            radius_m: p.radius_m,
            omega_rad_s: p.omega_rad_s,
        }
    }

    /// Desired normal force at time `t_s` (s), N: 0 before the step, `force.desired_n` after.
    #[must_use]
    pub fn f_des_n(&self, t_s: f64) -> f64 {
        let f = &self.raw.force;
        // half a period of tolerance: a tick at the step time belongs to the step
        if t_s + 0.5 * self.raw.sim.control_period_s >= f.step_time_s {
            f.desired_n
        } else {
            0.0
        }
    }
}

// ---------------------------------------------------------------- the plan

/// The desired circle `x = c_x + r sin ωt`, `y = c_y + r cos ωt` at a constant height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre, base frame, m (its z is the tool-point height).
    pub centre_m: Vector3<f64>,
    /// Radius, m.
    pub radius_m: f64,
    /// Angular rate ω, rad/s.
    pub omega_rad_s: f64,
}

/// One sample of the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSample {
    /// Desired position, base frame, m.
    pub p_m: Vector3<f64>,
    /// Desired velocity, m/s.
    pub v_m_s: Vector3<f64>,
    /// Desired acceleration, m/s².
    pub a_m_s2: Vector3<f64>,
    /// Planned contact normal (outward radial unit vector of the circle).
    pub normal: Vector3<f64>,
    /// Angular velocity of the task frame `[n, ẑ × n, ẑ]`, base frame, rad/s.
    pub frame_omega_rad_s: Vector3<f64>,
}

impl PlanSample {
    /// The task frame `[n, ẑ × n, ẑ]` (columns in base coordinates).
    #[must_use]
    pub fn task_frame(&self) -> Rotation3<f64> {
        let n = self.normal;
        let t = Vector3::z().cross(&n);
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[n, t, Vector3::z()]))
    }
}

impl Circle {
    /// The plan at time `t_s` (s).
    #[must_use]
    pub fn at(&self, t_s: f64) -> PlanSample {
        let (r, w) = (self.radius_m, self.omega_rad_s);
        let (s, c) = (w * t_s).sin_cos();
        let normal = Vector3::new(s, c, 0.0);
        PlanSample {
            p_m: self.centre_m + normal * r,
            v_m_s: Vector3::new(r * w * c, -r * w * s, 0.0),
            a_m_s2: Vector3::new(-r * w * w * s, -r * w * w * c, 0.0),
            normal,
            frame_omega_rad_s: Vector3::new(0.0, 0.0, -w),
        }
    }
}

// ---------------------------------------------------------------- controllers

/// Which of the two controllers of the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaraController {
    /// Plain PD impedance: fixed M, B, K and a joint PD.
    Pd,
    /// Fuzzy PD impedance: fuzzy-regulated B, K and a fuzzy self-tuning joint PD.
    Fuzzy,
}

impl ScaraController {
    /// Short name, also the output subfolder: `pd` or `fuzzy`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ScaraController::Pd => "pd",
            ScaraController::Fuzzy => "fuzzy",
        }
    }

    /// The one name figures, legends and the summary show (also `Display`).
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            ScaraController::Pd => "PD impedance",
            ScaraController::Fuzzy => "fuzzy impedance",
        }
    }
}

impl std::fmt::Display for ScaraController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

enum Inner {
    Pd(Box<JointPd<SCARA_NJ>>),
    Fuzzy(Box<FuzzyPd<SCARA_NJ>>),
}

impl Inner {
    fn update(
        &mut self,
        chain: &Chain<SCARA_NJ>,
        meas: &JointMeasurement<SCARA_NJ>,
        target: &TaskTarget<SCARA_NJ>,
    ) -> JointLoopOutput<SCARA_NJ> {
        match self {
            Inner::Pd(c) => c.update_task(chain, meas, target),
            Inner::Fuzzy(c) => c.update_task(chain, meas, target),
        }
    }
}

/// The base impedance of a scenario: task axes `[normal, tangential, …]`, only
/// the first two active; `K` of the normal axis 0 (it tracks the force).
fn base_impedance(sc: &ScaraScenario) -> ImpedanceParams {
    let i = &sc.raw.impedance;
    let mut p = ImpedanceParams::new(
        Vector6::new(i.mass_kg[0], i.mass_kg[1], 1.0, 1.0, 1.0, 1.0),
        Vector6::new(i.damping_n_s_m[0], i.damping_n_s_m[1], 0.0, 0.0, 0.0, 0.0),
        Vector6::new(0.0, i.stiffness_tangential_n_m, 0.0, 0.0, 0.0, 0.0),
    );
    p.active = [true, true, false, false, false, false];
    p
}

const AXIS_MODES: [AxisMode; 6] = [
    AxisMode::ForceTracking,
    AxisMode::Impedance,
    AxisMode::Impedance,
    AxisMode::Impedance,
    AxisMode::Impedance,
    AxisMode::Impedance,
];

/// What one controller tick produced (for the record).
struct TickOut {
    tau_nm: [f64; SCARA_NJ],
    plan: PlanSample,
    p_r_m: Vector3<f64>,
    f_int_meas: Vector6<f64>,
    f_des_n: f64,
    dev_normal_m: f64,
    params: ImpedanceParams,
    kp: SVector<f64, SCARA_NJ>,
    kd: SVector<f64, SCARA_NJ>,
}

/// One of the two controllers, with the kinematics it believes in.
struct Controller {
    chain: Chain<SCARA_NJ>,
    sensor_chain: Chain<SCARA_NJ>,
    circle: Circle,
    filter: ImpedanceFilter,
    regulator: Option<FuzzyImpedanceRegulator>,
    /// The outer loop's last deviation `e = x_d − x_r`, task frame, m.
    last_dev_e: Vector3<f64>,
    inner: Inner,
}

impl Controller {
    fn new(
        sc: &ScaraScenario,
        kind: ScaraController,
        chain: Chain<SCARA_NJ>,
        sensor_chain: Chain<SCARA_NJ>,
        circle: Circle,
    ) -> Result<Self, ScaraError> {
        let r = &sc.raw;
        let period = r.sim.control_period_s;
        let base = base_impedance(sc);
        let filter = ImpedanceFilter::new(base, period)?.with_axis_modes(AXIS_MODES);
        let kp0 = SVector::<f64, SCARA_NJ>::from(r.pd.kp_nm_rad);
        let kd0 = SVector::<f64, SCARA_NJ>::from(r.pd.kd_nm_s_rad);
        let (regulator, inner) = match kind {
            ScaraController::Pd => (
                None,
                Inner::Pd(Box::new(JointPd::new(kp0, kd0, ROWS, IkParams::default())?)),
            ),
            ScaraController::Fuzzy => {
                let f = &r.fuzzy_impedance;
                let mut fp = FuzzyImpedanceParams::new(
                    base,
                    Vector6::new(f.e_range_m[0], f.e_range_m[1], 1.0, 1.0, 1.0, 1.0),
                    Vector6::new(f.ed_range_m_s[0], f.ed_range_m_s[1], 1.0, 1.0, 1.0, 1.0),
                );
                fp.db_max = base.b_d * f.db_max_frac;
                fp.dk_max = base.k_d * f.dk_max_frac;
                let g = &r.fuzzy_pd;
                let mut pp = FuzzyPdParams::new(
                    kp0,
                    kd0,
                    SVector::from(g.e_range_rad),
                    SVector::from(g.ed_range_rad_s),
                );
                pp.dkp_max = kp0 * g.dkp_max_frac;
                pp.dkd_max = kd0 * g.dkd_max_frac;
                (
                    Some(FuzzyImpedanceRegulator::new(fp, period)?),
                    Inner::Fuzzy(Box::new(FuzzyPd::new(pp, ROWS, IkParams::default())?)),
                )
            }
        };
        Ok(Controller {
            chain,
            sensor_chain,
            circle,
            filter,
            regulator,
            last_dev_e: Vector3::zeros(),
            inner,
        })
    }

    /// One tick from the encoders, the sensor reading (sensor frame, N and
    /// N·m), the time and the desired normal force `f_des_n` (N).
    fn update(
        &mut self,
        q_rad: &[f64; SCARA_NJ],
        qd_rad_s: &[f64; SCARA_NJ],
        reading: &Vector6<f64>,
        t_s: f64,
        f_des_n: f64,
    ) -> Result<TickOut, ScaraError> {
        let q = SVector::<f64, SCARA_NJ>::from(*q_rad);
        let meas = JointMeasurement {
            q_rad: q,
            qd_rad_s: SVector::from(*qd_rad_s),
        };
        let tcp = self.chain.fk(&q);
        let ft = self.sensor_chain.fk(&q);
        let r_sensor = ft.rotation.to_rotation_matrix().into_inner();
        let f_int = f_int_at_point(
            reading,
            &r_sensor,
            &ft.translation.vector,
            &tcp.translation.vector,
        );
        let plan = self.circle.at(t_s);
        let r_task = plan.task_frame();
        self.filter.set_task_frame(r_task);
        if let Some(reg) = &mut self.regulator {
            // as on the M1013: e = R_taskᵀ(x_r − x), the path error minus the
            // deviation the outer loop prescribes, zero at the designed steady state
            let e = r_task.inverse_transform_vector(&(plan.p_m - tcp.translation.vector))
                - self.last_dev_e;
            let e_task = Vector6::new(e.x, e.y, e.z, 0.0, 0.0, 0.0);
            reg.apply(&mut self.filter, &e_task)?;
        }
        let n = plan.normal * f_des_n;
        let f_des_base = Vector6::new(n.x, n.y, n.z, 0.0, 0.0, 0.0);
        let dev = self.filter.step_base_with_desired(&f_int, &f_des_base);
        self.last_dev_e = Vector3::new(dev.e[0], dev.e[1], dev.e[2]);
        // reference in the turning task frame, with its exact derivatives
        let lin = |v: &Vector6<f64>| r_task * Vector3::new(v[0], v[1], v[2]);
        let (e, ed, edd) = (lin(&dev.e), lin(&dev.e_dot), lin(&dev.e_ddot));
        let w = plan.frame_omega_rad_s;
        let p_r = plan.p_m - e;
        let v_r = plan.v_m_s - (ed + w.cross(&e));
        let a_r = plan.a_m_s2 - (edd + 2.0 * w.cross(&ed) + w.cross(&w.cross(&e)));
        let target = TaskTarget {
            x_r: Isometry3::from_parts(Translation3::from(p_r), tcp.rotation),
            v_r: SVector::<f64, SCARA_NJ>::new(v_r.x, v_r.y),
            a_r: SVector::<f64, SCARA_NJ>::new(a_r.x, a_r.y),
        };
        let out = self.inner.update(&self.chain, &meas, &target);
        Ok(TickOut {
            tau_nm: out.tau_nm.into(),
            plan,
            p_r_m: p_r,
            f_int_meas: f_int,
            f_des_n,
            dev_normal_m: dev.e[0],
            params: *self.filter.params(),
            kp: out.kp,
            kd: out.kd,
        })
    }
}

// ---------------------------------------------------------------- runs

/// SCARA-specific series of one run, one entry per control tick.
#[derive(Debug, Clone, Default)]
pub struct ScaraSeries {
    /// Tracking error `x_d − x` along the planned normal (true position), m.
    pub e_normal_m: Vec<f64>,
    /// Tracking error `x_d − x` along the planned tangent `ẑ × n` (true position), m.
    pub e_tangential_m: Vec<f64>,
    /// Normal force as the controller measured it, `n·F_int,meas`, N.
    pub f_n_meas_n: Vec<f64>,
    /// Deviation state `e` of the impedance filter on the normal axis, m.
    pub dev_normal_m: Vec<f64>,
    /// Target damping of the normal axis at this tick, N·s/m.
    pub b_normal_n_s_m: Vec<f64>,
    /// Target damping of the tangential axis at this tick, N·s/m.
    pub b_tangential_n_s_m: Vec<f64>,
    /// Target stiffness of the tangential axis at this tick, N/m.
    pub k_tangential_n_m: Vec<f64>,
    /// Joint proportional gains at this tick, N·m/rad.
    pub kp_nm_rad: Vec<[f64; SCARA_NJ]>,
    /// Joint derivative gains at this tick, N·m·s/rad.
    pub kd_nm_s_rad: Vec<[f64; SCARA_NJ]>,
}

/// The figures of one run that the comparison reports beside the contract's.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaraFigures {
    /// RMS of ‖p − p_d‖ over the whole run, m.
    pub pos_err_rms_m: Metric,
    /// RMS of ‖p − p_d‖ over the final window, m.
    pub pos_err_rms_late_m: Metric,
    /// Max of ‖p − p_d‖ over the final window, m.
    pub pos_err_max_late_m: Metric,
    /// RMS of the tangential tracking error over the final window, m.
    pub tang_err_rms_late_m: Metric,
    /// Mean of the normal tracking error `n·(x_d − x)` over the final window, m
    /// (−F_des/k_e for a wall at the planned radius: the indentation).
    pub normal_err_mean_late_m: Metric,
    /// RMS of (F_n − F_des) over the final window, N.
    pub force_err_rms_late_n: Metric,
    /// Mean of F_n over the final window, N.
    pub force_mean_late_n: Metric,
    /// Largest normal force of the run, N.
    pub force_peak_n: Metric,
    /// Largest |τ| of either joint, N·m.
    pub tau_max_nm: Metric,
    /// `force_converge_s` counted from the force step instead of the run's start, s.
    pub force_converge_after_step_s: Metric,
}

/// Everything one controller's run produced.
#[derive(Debug, Clone)]
pub struct ScaraRun {
    /// Which controller.
    pub controller: ScaraController,
    /// The recorded time series in the project's trace layout (2 joints; no dinnerware: NaN).
    pub trace: Trace,
    /// SCARA-specific series.
    pub series: ScaraSeries,
    /// The contract's figures.
    pub metrics: Metrics,
    /// The comparison's further figures.
    pub figures: ScaraFigures,
    /// Wall time of each controller update, µs.
    pub tick_times_us: Vec<f64>,
    /// Divergence time (s) and reason, if the run diverged.
    pub divergence: Option<(f64, String)>,
    /// Wall time of the simulation loop, s.
    pub wall_s: f64,
}

/// Both runs of a SCARA scenario.
#[derive(Debug, Clone)]
pub struct ScaraComparison {
    /// Scenario name.
    pub name: String,
    /// Plain PD impedance.
    pub pd: ScaraRun,
    /// Fuzzy PD impedance.
    pub fuzzy: ScaraRun,
    /// Band of `pos_converge_s`, m.
    pub pos_band_m: f64,
    /// Band of `force_converge_s`, N.
    pub force_band_n: f64,
    /// Final window of the `*_late_*` figures, s.
    pub late_window_s: f64,
    /// Time of the force step, s.
    pub step_time_s: f64,
    /// Desired normal force after the step, N.
    pub desired_n: f64,
}

/// Start configuration: the tool at `x_d(0) + start_offset` by IK on the controller's chain.
fn start_q(sc: &ScaraScenario, chain: &Chain<SCARA_NJ>) -> Result<[f64; SCARA_NJ], ScaraError> {
    let p = &sc.raw.path;
    let z = chain.fk(&SVector::zeros()).translation.z;
    let goal =
        sc.circle(z).at(0.0).p_m + Vector3::new(p.start_offset_m[0], p.start_offset_m[1], 0.0);
    // closed-form two-link seed from the chain's geometry, refined by Newton
    let l1 = chain.joints()[1].origin.translation.vector.xy().norm();
    let reach = chain.fk(&SVector::zeros()).translation.vector.xy().norm();
    let l2 = reach - l1;
    let d2 = goal.xy().norm_squared();
    let c2 = ((d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let q2 = p.elbow_sign as f64 * c2.acos();
    let q1 = goal.y.atan2(goal.x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
    let ik = DlsIk::new(
        IkParams {
            max_iters: 100,
            tol: 1e-12,
            ..IkParams::default()
        },
        ROWS,
    )?;
    let target = Isometry3::from_parts(Translation3::from(goal), UnitQuaternion::identity());
    let (q, _, res) = ik.solve(chain, &target, &SVector::<f64, SCARA_NJ>::new(q1, q2));
    if res > 1e-9 {
        return Err(crate::scenario::key_error(
            &sc.path,
            &sc.text,
            "path.start_offset_m",
            format!(
                "the start point ({:.4}, {:.4}) m is out of the SCARA's reach (IK residual {res:.3e} m)",
                goal.x, goal.y
            ),
        )
        .into());
    }
    Ok(q.into())
}

fn rms(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (s, n) = v
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (n > 0).then(|| (s / n as f64).sqrt())
}

fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (s, n) = v
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

fn opt_metric(v: Option<f64>, why: &str) -> Metric {
    v.map_or_else(|| Metric::nan(why), Metric::new)
}

fn figures(
    trace: &Trace,
    series: &ScaraSeries,
    metrics: &Metrics,
    late_window_s: f64,
    step_time_s: f64,
) -> ScaraFigures {
    let n = trace.len();
    let t_end = trace.t_s.last().copied().unwrap_or(0.0);
    let late: Vec<usize> = (0..n)
        .filter(|&i| trace.t_s[i] >= t_end - late_window_s - 1e-9)
        .collect();
    let err = |i: usize| (trace.p_m[i] - trace.p_d_m[i]).norm();
    let why = "empty trace";
    ScaraFigures {
        pos_err_rms_m: opt_metric(rms((0..n).map(err)), why),
        pos_err_rms_late_m: opt_metric(rms(late.iter().map(|&i| err(i))), why),
        pos_err_max_late_m: opt_metric(late.iter().map(|&i| err(i)).reduce(f64::max), why),
        tang_err_rms_late_m: opt_metric(rms(late.iter().map(|&i| series.e_tangential_m[i])), why),
        normal_err_mean_late_m: opt_metric(mean(late.iter().map(|&i| series.e_normal_m[i])), why),
        force_err_rms_late_n: opt_metric(
            rms(late
                .iter()
                .map(|&i| trace.contact_normal_n[i] - trace.f_des_n[i])),
            why,
        ),
        force_mean_late_n: opt_metric(mean(late.iter().map(|&i| trace.contact_normal_n[i])), why),
        force_peak_n: opt_metric(trace.contact_normal_n.iter().copied().reduce(f64::max), why),
        tau_max_nm: opt_metric(
            trace
                .tau_nm
                .iter()
                .flat_map(|t| t.iter().map(|v| v.abs()))
                .reduce(f64::max),
            why,
        ),
        force_converge_after_step_s: if metrics.force_converge_s.is_finite() {
            Metric::new((metrics.force_converge_s.value - step_time_s).max(0.0))
        } else {
            metrics.force_converge_s.clone()
        },
    }
}

/// Runs one controller of a scenario on a model already edited for it.
///
/// # Errors
/// Bad models or parameters (before the loop starts).
pub fn run_controller(
    sc: &ScaraScenario,
    model: Arc<Model>,
    kind: ScaraController,
) -> Result<ScaraRun, ScaraError> {
    let r = &sc.raw;
    let period = r.sim.control_period_s;
    let chain = chain_to(sc, "tcp")?;
    let sensor_chain = chain_to(sc, "ft_sensor")?;
    let z = chain.fk(&SVector::zeros()).translation.z;
    let circle = sc.circle(z);
    let sensor = r
        .sensor
        .config(r.seed)
        .map_err(|(k, m)| crate::scenario::key_error(&sc.path, &sc.text, &k, m))?;
    let scene = Scene::resolve(&model, &scara_names(), EnvKind::Ring)?;
    let mut plant =
        Plant::<SCARA_NJ>::new(model, scene, EnvSpec::Ring(sc.ring(z)), period, sensor)?;
    let q0 = start_q(sc, &chain)?;
    plant.set_robot_state(&q0, &[0.0; SCARA_NJ]);
    let mut ctl = Controller::new(sc, kind, chain, sensor_chain, circle)?;

    let n_ticks = (r.sim.duration_s / period).round() as usize + 1;
    let mut trace = Trace::default();
    let mut series = ScaraSeries::default();
    let mut tick_times_us = Vec::with_capacity(n_ticks);
    let mut divergence = None;
    let wall = Instant::now();
    let mut obs = plant.observe();
    for _ in 0..n_ticks {
        let t = obs.t_s;
        let f_des = sc.f_des_n(t);
        // ---- controller: encoders, sensor, plan
        let tick = Instant::now();
        let out = ctl.update(&obs.q_rad, &obs.qd_rad_s, &obs.ft.wrench, t, f_des)?;
        tick_times_us.push(tick.elapsed().as_secs_f64() * 1e6);

        // ---- ground truth, for the record only
        let truth = plant.truth();
        let c = &truth.contact;
        let f_true = f_int_at_point(
            &c.wrench_sensor,
            &c.r_sensor,
            &c.sensor_origin_m,
            &truth.tcp_pos_m,
        );
        let plan = &out.plan;
        let err = plan
            .task_frame()
            .inverse_transform_vector(&(plan.p_m - truth.tcp_pos_m));
        trace.t_s.push(t);
        trace.p_d_m.push(plan.p_m);
        trace.v_d_m_s.push(plan.v_m_s);
        trace.a_d_m_s2.push(plan.a_m_s2);
        trace.p_r_m.push(out.p_r_m);
        trace.p_m.push(truth.tcp_pos_m);
        trace.v_m_s.push(truth.tcp_vel_m_s);
        trace.rot_err_rad.push(Vector3::zeros());
        trace.f_int_true.push(f_true);
        trace.f_int_meas.push(out.f_int_meas);
        trace.ft_true.push(c.wrench_sensor);
        trace.ft_meas.push(obs.ft.wrench);
        trace.contact_normal_n.push(c.surface_normal_n);
        trace.f_des_n.push(out.f_des_n);
        trace.dish_force_n.push(f64::NAN);
        trace.dish_disp_m.push(f64::NAN);
        trace.q_rad.push(obs.q_rad.to_vec());
        trace
            .planned_contact
            .push(t + 0.5 * period >= r.force.step_time_s);
        series.e_normal_m.push(err.x);
        series.e_tangential_m.push(err.y);
        series
            .f_n_meas_n
            .push(plan.normal.dot(&out.f_int_meas.fixed_rows::<3>(0)));
        series.dev_normal_m.push(out.dev_normal_m);
        series.b_normal_n_s_m.push(out.params.b_d[0]);
        series.b_tangential_n_s_m.push(out.params.b_d[1]);
        series.k_tangential_n_m.push(out.params.k_d[1]);
        series.kp_nm_rad.push(out.kp.into());
        series.kd_nm_s_rad.push(out.kd.into());

        if err.norm() > WORKSPACE_LIMIT_M {
            trace.tau_nm.push(out.tau_nm.to_vec());
            divergence = Some((
                t,
                format!(
                    "left the workspace: the tool is {:.3} m from the desired point",
                    err.norm()
                ),
            ));
            break;
        }
        match plant.actuate(&out.tau_nm) {
            Ok(applied) => trace.tau_nm.push(applied.to_vec()),
            Err(SimError::Diverged { time_s, reason }) => {
                trace.tau_nm.push(out.tau_nm.to_vec());
                divergence = Some((time_s, reason));
                break;
            }
            Err(e) => return Err(e.into()),
        }
        obs = plant.observe();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    trace.a_m_s2 = crate::trace_csv::derivative(&trace.t_s, &trace.v_m_s);

    let i = &r.impedance;
    let mut cfg = MetricsConfig::new(
        Vector3::new(i.mass_kg[0], i.mass_kg[1], 1.0),
        Vector3::new(i.damping_n_s_m[0], i.damping_n_s_m[1], 0.0),
        Vector3::new(0.0, i.stiffness_tangential_n_m, 0.0),
    );
    cfg.active = [true, true, false];
    cfg.pos_band_m = r.metrics.pos_band_m;
    cfg.force_band_n = r.metrics.force_band_n;
    let mut metrics = metrics::compute(&trace, &cfg, &tick_times_us, divergence.clone());
    let turning = "not defined for the SCARA: its task frame (ring normal, tangent) turns with \
                   the path, the contract's figure needs a fixed task frame";
    metrics.imp_resid_rms_n = Metric::nan(turning);
    metrics.imp_resid_rel = Metric::nan(turning);
    metrics.k_id_rel_err = Metric::nan(turning);
    metrics.b_id_rel_err = Metric::nan(turning);
    metrics.dish_peak_force_n = Metric::nan("no dinnerware in the SCARA scene");
    metrics.dish_disp_max_m = Metric::nan("no dinnerware in the SCARA scene");
    let figures = figures(
        &trace,
        &series,
        &metrics,
        r.metrics.late_window_s,
        r.force.step_time_s,
    );
    Ok(ScaraRun {
        controller: kind,
        trace,
        series,
        metrics,
        figures,
        tick_times_us,
        divergence,
        wall_s,
    })
}

/// Loads the scenario's scene and places the drawn ring at the true centre.
///
/// # Errors
/// The scene does not load or has no SCARA.
pub fn load_model(sc: &ScaraScenario) -> Result<Arc<Model>, ScaraError> {
    let mut model = Model::from_xml(&sc.scene_path).map_err(|source| ScaraError::Model {
        path: sc.scene_path.clone(),
        source,
    })?;
    model.set_timestep(sc.raw.sim.timestep_s);
    let z = {
        let chain = chain_to(sc, "tcp")?;
        chain.fk(&SVector::zeros()).translation.z
    };
    Scene::resolve(&model, &scara_names(), EnvKind::Ring)?
        .apply(&mut model, &EnvSpec::Ring(sc.ring(z)))?;
    Ok(Arc::new(model))
}

/// Runs both controllers of the scenario (deterministic: same model, start,
/// sensor noise; only the tick timings vary).
///
/// # Errors
/// Bad models or parameters (before the loops start).
pub fn run(sc: &ScaraScenario) -> Result<ScaraComparison, ScaraError> {
    let model = load_model(sc)?;
    let pd = run_controller(sc, model.clone(), ScaraController::Pd)?;
    let fuzzy = run_controller(sc, model, ScaraController::Fuzzy)?;
    let r = &sc.raw;
    Ok(ScaraComparison {
        name: r.name.clone(),
        pd,
        fuzzy,
        pos_band_m: r.metrics.pos_band_m,
        force_band_n: r.metrics.force_band_n,
        late_window_s: r.metrics.late_window_s,
        step_time_s: r.force.step_time_s,
        desired_n: r.force.desired_n,
    })
}

/// The SCARA comparison's own figures, after the contract's in
/// [`ScaraRun::rows`] and `comparison.csv`.
pub const SCARA_FIGURES: [&str; 10] = [
    "force_converge_after_step_s",
    "pos_err_rms_m",
    "pos_err_rms_late_m",
    "pos_err_max_late_m",
    "tang_err_rms_late_m",
    "normal_err_mean_late_m",
    "force_err_rms_late_n",
    "force_mean_late_n",
    "force_peak_n",
    "tau_max_nm",
];

/// The `[expect]` bounds of a SCARA scenario, per controller.
///
/// # Errors
/// `(key, message)` for a table other than `pd` and `fuzzy`, an unknown
/// figure or a malformed bound.
pub fn expect_bounds(
    r: &RawScaraScenario,
) -> Result<Vec<(ScaraController, Vec<crate::check::Bound>)>, Invalid> {
    let Some(expect) = &r.expect else {
        return Ok(Vec::new());
    };
    let mut names = crate::check::contract_figures();
    names.extend(SCARA_FIGURES);
    let mut out = Vec::new();
    for (key, v) in expect {
        let ctl = [ScaraController::Pd, ScaraController::Fuzzy]
            .into_iter()
            .find(|c| c.name() == key)
            .ok_or_else(|| {
                (
                    format!("expect.{key}"),
                    "bounds go under `[expect.pd]` and `[expect.fuzzy]`".to_string(),
                )
            })?;
        let table = v.as_table().ok_or_else(|| {
            (
                format!("expect.{key}"),
                "a table of bounds such as `pos_err_rms_late_m = \"< 2e-3\"`".to_string(),
            )
        })?;
        let prefix = format!("expect.{key}");
        let bounds = crate::check::parse_figures(
            table,
            &prefix,
            &names,
            "the metrics contract or the SCARA comparison",
        )?;
        out.push((ctl, bounds));
    }
    Ok(out)
}

// ---------------------------------------------------------------- outputs

impl ScaraRun {
    /// The figures of the comparison as `(name, value, note)`: the contract's
    /// (timing last) and the SCARA's own.
    #[must_use]
    pub fn rows(&self) -> Vec<(&'static str, f64, Option<String>)> {
        let f = &self.figures;
        let mut rows: Vec<(&'static str, f64, Option<String>)> = self
            .metrics
            .to_rows()
            .into_iter()
            .filter(|(n, _, _)| *n != "diverge_reason")
            .collect();
        // in the order of SCARA_FIGURES
        let own = [
            &f.force_converge_after_step_s,
            &f.pos_err_rms_m,
            &f.pos_err_rms_late_m,
            &f.pos_err_max_late_m,
            &f.tang_err_rms_late_m,
            &f.normal_err_mean_late_m,
            &f.force_err_rms_late_n,
            &f.force_mean_late_n,
            &f.force_peak_n,
            &f.tau_max_nm,
        ];
        rows.extend(
            SCARA_FIGURES
                .into_iter()
                .zip(own)
                .map(|(n, x)| (n, x.value, x.reason.clone())),
        );
        rows
    }
}

impl ScaraComparison {
    /// The comparison table: header `metric,pd,fuzzy`, one row per figure of
    /// [`ScaraRun::rows`] (units in the names, NaN written `NaN`).
    #[must_use]
    pub fn to_csv_string(&self) -> String {
        let header = ["metric", "pd", "fuzzy"].map(String::from);
        let rows = self
            .pd
            .rows()
            .into_iter()
            .zip(self.fuzzy.rows())
            .map(|((name, a, _), (_, b, _))| [name.to_owned(), fmt_value(a), fmt_value(b)]);
        crate::record::csv_text(std::iter::once(header).chain(rows))
    }

    /// Lines for the terminal: the bands and the main figures of both controllers.
    #[must_use]
    pub fn summary_lines(&self) -> Vec<String> {
        let mut out = vec![
            format!("{}", self.name),
            format!(
                "bands: pos ‖p − p_d‖ ≤ {} mm, force |F_n − F_des| ≤ {} N; F_des steps to {} N at {} s; final window {} s",
                self.pos_band_m * 1e3,
                self.force_band_n,
                self.desired_n,
                self.step_time_s,
                self.late_window_s
            ),
            format!(
                "{:<30} {:>16} {:>16}",
                "figure",
                ScaraController::Pd.label(),
                ScaraController::Fuzzy.label()
            ),
        ];
        let show: [(&str, f64); 13] = [
            ("pos_converge_s", 1.0),
            ("force_converge_s", 1.0),
            ("force_converge_after_step_s", 1.0),
            ("force_settle_s", 1.0),
            ("force_overshoot_pct", 1.0),
            ("force_err_rms_n", 1.0),
            ("force_ss_err_n", 1.0),
            ("force_err_rms_late_n", 1.0),
            ("pos_err_rms_m", 1e3),
            ("pos_err_rms_late_m", 1e3),
            ("tang_err_rms_late_m", 1e3),
            ("normal_err_mean_late_m", 1e3),
            ("ctrl_tick_p50_us", 1.0),
        ];
        let (a, b) = (self.pd.rows(), self.fuzzy.rows());
        let find = |rows: &[(&'static str, f64, Option<String>)], name: &str| {
            rows.iter()
                .find(|(n, _, _)| *n == name)
                .map_or(f64::NAN, |r| r.1)
        };
        for (name, scale) in show {
            let label = match name.strip_suffix("_m") {
                Some(stem) if scale == 1e3 => format!("{stem}_mm"),
                _ => name.to_owned(),
            };
            out.push(format!(
                "{label:<30} {:>16.4} {:>16.4}",
                find(&a, name) * scale,
                find(&b, name) * scale
            ));
        }
        for run in [&self.pd, &self.fuzzy] {
            if let Some((t, why)) = &run.divergence {
                out.push(format!(
                    "{} DIVERGED at t = {t:.3} s: {why}",
                    run.controller.label()
                ));
            }
        }
        out
    }

    /// Whether either run diverged.
    #[must_use]
    pub fn diverged(&self) -> bool {
        self.pd.divergence.is_some() || self.fuzzy.divergence.is_some()
    }
}

/// The SCARA-specific CSV of one run: one row per tick, units in every column.
fn series_csv(run: &ScaraRun) -> String {
    let (t, s) = (&run.trace, &run.series);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut cells = crate::record::Cells::default();
    let mut rows = || -> csv::Result<()> {
        w.write_record([
            "t_s",
            "e_normal_m",
            "e_tangential_m",
            "pos_err_m",
            "f_n_true_n",
            "f_n_meas_n",
            "f_des_n",
            "dev_normal_m",
            "b_normal_n_s_m",
            "b_tangential_n_s_m",
            "k_tangential_n_m",
            "kp1_nm_rad",
            "kp2_nm_rad",
            "kd1_nm_s_rad",
            "kd2_nm_s_rad",
        ])?;
        for k in 0..t.len() {
            cells.put(&mut w, format_args!("{:.6}", t.t_s[k]))?;
            for x in [
                s.e_normal_m[k],
                s.e_tangential_m[k],
                (t.p_m[k] - t.p_d_m[k]).norm(),
            ] {
                cells.put(&mut w, format_args!("{x:.9e}"))?;
            }
            for x in [t.contact_normal_n[k], s.f_n_meas_n[k], t.f_des_n[k]] {
                cells.put(&mut w, format_args!("{x:.6e}"))?;
            }
            cells.put(&mut w, format_args!("{:.9e}", s.dev_normal_m[k]))?;
            for x in [
                s.b_normal_n_s_m[k],
                s.b_tangential_n_s_m[k],
                s.k_tangential_n_m[k],
                s.kp_nm_rad[k][0],
                s.kp_nm_rad[k][1],
                s.kd_nm_s_rad[k][0],
                s.kd_nm_s_rad[k][1],
            ] {
                cells.put(&mut w, format_args!("{x:.6e}"))?;
            }
            crate::record::Cells::end(&mut w)?;
        }
        Ok(())
    };
    rows().expect("writing to memory cannot fail");
    let bytes = w.into_inner().expect("writing to memory cannot fail");
    String::from_utf8(bytes).expect("numbers are ASCII")
}

/// Writes one run into `dir`: `trace.csv` (the project's layout), `scara.csv`,
/// `metrics.csv`, `metrics.json`, `position.png` (x, y, z: desired, reference,
/// actual) and `force.png` (normal force: true, measured, desired).
fn write_run(run: &ScaraRun, dir: &Path, title: &str) -> Result<(), ScaraError> {
    std::fs::create_dir_all(dir).map_err(write_err(dir))?;
    let p = dir.join("trace.csv");
    crate::record::write_csv_file(&run.trace, &p).map_err(write_err(&p))?;
    let p = dir.join("scara.csv");
    std::fs::write(&p, series_csv(run)).map_err(write_err(&p))?;
    let p = dir.join("metrics.csv");
    run.metrics.write_csv(&p).map_err(write_err(&p))?;
    let p = dir.join("metrics.json");
    run.metrics.write_json(&p).map_err(write_err(&p))?;
    let title = format!("{title} — {}", run.controller.label());
    plot::plot_position(&run.trace, &dir.join("position.png"), &title)?;
    plot_run_force(run, &dir.join("force.png"), run.controller.label())?;
    Ok(())
}

/// One run's normal force: true, as the controller measured it, desired.
fn plot_run_force(run: &ScaraRun, path: &Path, title: &str) -> Result<(), PlotError> {
    let (t, s) = (&run.trace, &run.series);
    let fig = CurveFigure {
        title: format!("{title}: normal force, true, measured and desired"),
        panels: vec![CurvePanel {
            x_desc: "time (s)".into(),
            y_desc: "F_n (N)".into(),
            curves: vec![
                Curve::new(
                    "measured n·F_int (controller)",
                    plot::GREEN,
                    Dash::Solid,
                    time_curve(run, |i| s.f_n_meas_n[i]),
                ),
                Curve::new(
                    "true normal force",
                    plot::BLUE,
                    Dash::Dashed,
                    time_curve(run, |i| t.contact_normal_n[i]),
                ),
                Curve::new(
                    "desired",
                    C_DES,
                    Dash::Dotted,
                    time_curve(run, |i| t.f_des_n[i]),
                ),
            ],
            range: None,
            equal_aspect: false,
        }],
    };
    plot::render(path, (FIG_W, FIG_H / 4 * 3), &fig)
}

/// Writes both runs and the comparison into `dir`: `pd/…` and `fuzzy/…`
/// (trace, SCARA series, metrics, plots), `comparison.csv` (metric, pd, fuzzy),
/// the paper-style plots `xy_t.png` (Figs. 4–5), `force.png` (Fig. 6),
/// `path_pd.png` (Fig. 7), `path_fuzzy.png` (Fig. 8), and `errors.png`,
/// `gains.png`, and a copy of the scenario.
///
/// # Errors
/// I/O and plotting errors naming the file.
pub fn write_outputs(
    sc: &ScaraScenario,
    cmp: &ScaraComparison,
    dir: &Path,
) -> Result<(), ScaraError> {
    std::fs::create_dir_all(dir).map_err(write_err(dir))?;
    let title = &sc.raw.name;
    write_run(&cmp.pd, &dir.join("pd"), title)?;
    write_run(&cmp.fuzzy, &dir.join("fuzzy"), title)?;
    let p = dir.join("comparison.csv");
    std::fs::write(&p, cmp.to_csv_string()).map_err(write_err(&p))?;
    plot_xy_t(cmp, &dir.join("xy_t.png"))?;
    plot_force_cmp(cmp, &dir.join("force.png"))?;
    plot_path(&cmp.pd, &dir.join("path_pd.png"))?;
    plot_path(&cmp.fuzzy, &dir.join("path_fuzzy.png"))?;
    plot_errors(cmp, &dir.join("errors.png"))?;
    plot_gains(cmp, &dir.join("gains.png"))?;
    let p = dir.join("scenario.toml");
    std::fs::write(&p, &sc.text).map_err(write_err(&p))?;
    Ok(())
}

// ---------------------------------------------------------------- plots

const FIG_W: u32 = plot::WIDTH_PX;
const FIG_H: u32 = plot::HEIGHT_PX;
const TITLE_PX: u32 = 44;
const DESC_PX: u32 = 38;
const TICK_PX: u32 = 32;
const LEGEND_PX: u32 = 32;
/// Longest polyline drawn (longer ones are thinned to every k-th sample, keeping the last).
const MAX_POINTS: usize = 5000;

/// One curve.
struct Curve {
    label: String,
    color: RGBColor,
    dash: Dash,
    pts: Vec<(f64, f64)>,
}

impl Curve {
    fn new(
        label: &str,
        color: RGBColor,
        dash: Dash,
        pts: impl Iterator<Item = (f64, f64)>,
    ) -> Self {
        let all: Vec<(f64, f64)> = pts.filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        let step = all.len().div_ceil(MAX_POINTS).max(1);
        let mut pts: Vec<(f64, f64)> = all.iter().copied().step_by(step).collect();
        if let Some(&last) = all.last() {
            if pts.last() != Some(&last) {
                pts.push(last);
            }
        }
        Curve {
            label: label.to_owned(),
            color,
            dash,
            pts,
        }
    }
}

/// One panel of curves with axis descriptions.
struct CurvePanel {
    x_desc: String,
    y_desc: String,
    curves: Vec<Curve>,
    /// Fixed ranges `((x0, x1), (y0, y1))`, else padded data ranges.
    range: Option<((f64, f64), (f64, f64))>,
    /// Same metres per pixel on both axes (the ranges are widened to fit).
    equal_aspect: bool,
}

/// Panels stacked vertically under a title and one legend.
struct CurveFigure {
    title: String,
    panels: Vec<CurvePanel>,
}

fn padded(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.1 * (hi / 2.0 - lo / 2.0)
    } else {
        0.05 * lo.abs().max(1e-6)
    };
    crate::plot::finite_range(lo - pad, hi + pad)
}

fn decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    (-(span / 6.0).log10().floor()).clamp(0.0, 12.0) as usize
}

fn draw_curve_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &CurvePanel,
    format: ImageFormat,
) -> Result<(), String> {
    let ((mut x0, mut x1), (mut y0, mut y1)) = panel.range.unwrap_or_else(|| {
        (
            padded(panel.curves.iter().flat_map(|c| c.pts.iter().map(|p| p.0))),
            padded(panel.curves.iter().flat_map(|c| c.pts.iter().map(|p| p.1))),
        )
    });
    const MARGIN: u32 = 14;
    const MARGIN_RIGHT: u32 = 36;
    const X_LABELS: u32 = 96;
    const Y_LABELS: u32 = 190;
    if panel.equal_aspect {
        let (w, h) = area.dim_in_pixel();
        let w_px = f64::from(w.saturating_sub(MARGIN + MARGIN_RIGHT + Y_LABELS).max(1));
        let h_px = f64::from(h.saturating_sub(2 * MARGIN + X_LABELS).max(1));
        let per_px = ((x1 - x0) / w_px).max((y1 - y0) / h_px);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1) = (cx - 0.5 * per_px * w_px, cx + 0.5 * per_px * w_px);
        (y0, y1) = (cy - 0.5 * per_px * h_px, cy + 0.5 * per_px * h_px);
    }
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let (xd, yd) = (decimals(x1 - x0), decimals(y1 - y0));
    let xf = |v: &f64| plot::tick_label(*v, xd);
    let yf = |v: &f64| plot::tick_label(*v, yd);
    chart
        .configure_mesh()
        .x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .axis_desc_style((FONT, DESC_PX))
        .label_style((FONT, TICK_PX))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(1))
        .axis_style(INK.stroke_width(2))
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .draw()
        .map_err(|e| e.to_string())?;
    for c in &panel.curves {
        let style = c.color.stroke_width(plot::LINE_PX);
        let to_px = |p: &(f64, f64)| {
            let (x, y) = chart.backend_coord(p);
            (f64::from(x), f64::from(y))
        };
        let pieces = plot::stroke_pieces(&c.pts, to_px, c.dash.pattern());
        chart
            .draw_series(
                plot::polylines(pieces, format)
                    .into_iter()
                    .map(|line| PathElement::new(line, style)),
            )
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

impl Figure for CurveFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let body = root
            .margin(16, 8, 8, 8)
            .titled(&self.title, (FONT, TITLE_PX))
            .map_err(|e| e.to_string())?;
        // one legend row: every label once, in order of appearance
        let mut items: Vec<(&str, RGBColor, Dash)> = Vec::new();
        for c in self.panels.iter().flat_map(|p| &p.curves) {
            if !items.iter().any(|(l, _, _)| *l == c.label) {
                items.push((&c.label, c.color, c.dash));
            }
        }
        let rows = items.len().div_ceil(3).max(1) as u32;
        let (legend, body) = body.split_vertically(rows * 46 + 8);
        let (w, _) = legend.dim_in_pixel();
        let col_w = w as i32 / 3;
        let font =
            (FONT, LEGEND_PX)
                .into_font()
                .color(&INK)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                ));
        for (k, (label, color, dash)) in items.iter().enumerate() {
            let x = 20 + (k % 3) as i32 * col_w;
            let y = 23 + (k / 3) as i32 * 46;
            let line = vec![(x, y), (x + 64, y)];
            let style = color.stroke_width(plot::LINE_PX);
            match dash.pattern() {
                None => legend.draw(&PathElement::new(line, style)),
                Some((d, g)) => legend.draw(&plotters::element::DashedPathElement::new(
                    line, d, g, style,
                )),
            }
            .map_err(|e| e.to_string())?;
            legend
                .draw(&Text::new(*label, (x + 78, y), font.clone()))
                .map_err(|e| e.to_string())?;
        }
        let areas = body.split_evenly((self.panels.len(), 1));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_curve_panel(area, panel, format)?;
        }
        Ok(())
    }
}

const C_DES: RGBColor = INK;
const C_PD: RGBColor = plot::VERMILION;
const C_FZ: RGBColor = plot::BLUE;

fn time_curve<'a>(
    run: &'a ScaraRun,
    f: impl Fn(usize) -> f64 + 'a,
) -> impl Iterator<Item = (f64, f64)> + 'a {
    (0..run.trace.len()).map(move |i| (run.trace.t_s[i], f(i)))
}

fn plot_xy_t(cmp: &ScaraComparison, path: &Path) -> Result<(), PlotError> {
    let panel = |axis: usize, name: &str| CurvePanel {
        x_desc: "time (s)".into(),
        y_desc: format!("{name} (m)"),
        curves: vec![
            Curve::new(
                "desired",
                C_DES,
                Dash::Dashed,
                time_curve(&cmp.pd, move |i| cmp.pd.trace.p_d_m[i][axis]),
            ),
            Curve::new(
                cmp.pd.controller.label(),
                C_PD,
                Dash::Solid,
                time_curve(&cmp.pd, move |i| cmp.pd.trace.p_m[i][axis]),
            ),
            Curve::new(
                cmp.fuzzy.controller.label(),
                C_FZ,
                Dash::Short,
                time_curve(&cmp.fuzzy, move |i| cmp.fuzzy.trace.p_m[i][axis]),
            ),
        ],
        range: None,
        equal_aspect: false,
    };
    let fig = CurveFigure {
        title: "x(t), y(t): desired, PD and fuzzy impedance (cf. paper Figs. 4–5)".into(),
        panels: vec![panel(0, "x"), panel(1, "y")],
    };
    plot::render(path, (FIG_W, FIG_H), &fig)
}

fn plot_force_cmp(cmp: &ScaraComparison, path: &Path) -> Result<(), PlotError> {
    let fig = CurveFigure {
        title: "Normal contact force: desired, PD and fuzzy impedance (cf. paper Fig. 6)".into(),
        panels: vec![CurvePanel {
            x_desc: "time (s)".into(),
            y_desc: "F_n (N)".into(),
            curves: vec![
                Curve::new(
                    "desired",
                    C_DES,
                    Dash::Dashed,
                    time_curve(&cmp.pd, |i| cmp.pd.trace.f_des_n[i]),
                ),
                Curve::new(
                    cmp.pd.controller.label(),
                    C_PD,
                    Dash::Solid,
                    time_curve(&cmp.pd, |i| cmp.pd.trace.contact_normal_n[i]),
                ),
                Curve::new(
                    cmp.fuzzy.controller.label(),
                    C_FZ,
                    Dash::Short,
                    time_curve(&cmp.fuzzy, |i| cmp.fuzzy.trace.contact_normal_n[i]),
                ),
            ],
            range: None,
            equal_aspect: false,
        }],
    };
    plot::render(path, (FIG_W, FIG_H / 4 * 3), &fig)
}

fn plot_path(run: &ScaraRun, path: &Path) -> Result<(), PlotError> {
    let t = &run.trace;
    let xs = t.p_d_m.iter().chain(&t.p_m).map(|p| p.x);
    let ys = t.p_d_m.iter().chain(&t.p_m).map(|p| p.y);
    let range = (padded(xs), padded(ys));
    let fig = CurveFigure {
        title: format!(
            "XY path, {} (cf. paper Fig. {})",
            run.controller.label(),
            if run.controller == ScaraController::Pd {
                7
            } else {
                8
            }
        ),
        panels: vec![CurvePanel {
            x_desc: "x (m)".into(),
            y_desc: "y (m)".into(),
            curves: vec![
                Curve::new(
                    "desired circle",
                    C_DES,
                    Dash::Dashed,
                    t.p_d_m.iter().map(|p| (p.x, p.y)),
                ),
                Curve::new(
                    run.controller.label(),
                    if run.controller == ScaraController::Pd {
                        C_PD
                    } else {
                        C_FZ
                    },
                    Dash::Solid,
                    t.p_m.iter().map(|p| (p.x, p.y)),
                ),
            ],
            range: Some(range),
            equal_aspect: true,
        }],
    };
    plot::render(path, (1400, 1500), &fig)
}

fn plot_errors(cmp: &ScaraComparison, path: &Path) -> Result<(), PlotError> {
    let band_pos = cmp.pos_band_m * 1e3;
    let band_f = cmp.force_band_n;
    let t_end = cmp.pd.trace.t_s.last().copied().unwrap_or(1.0);
    let pos_err = |run: &ScaraRun, i: usize| (run.trace.p_m[i] - run.trace.p_d_m[i]).norm() * 1e3;
    let fig = CurveFigure {
        title: "Tracking errors and the convergence bands".into(),
        panels: vec![
            CurvePanel {
                x_desc: "time (s)".into(),
                y_desc: "‖p − p_d‖ (mm)".into(),
                curves: vec![
                    Curve::new(
                        "band",
                        plot::GREEN,
                        Dash::Dotted,
                        [(0.0, band_pos), (t_end, band_pos)].into_iter(),
                    ),
                    Curve::new(
                        cmp.pd.controller.label(),
                        C_PD,
                        Dash::Solid,
                        time_curve(&cmp.pd, |i| pos_err(&cmp.pd, i)),
                    ),
                    Curve::new(
                        cmp.fuzzy.controller.label(),
                        C_FZ,
                        Dash::Short,
                        time_curve(&cmp.fuzzy, |i| pos_err(&cmp.fuzzy, i)),
                    ),
                ],
                range: Some(((0.0, t_end), (0.0, (8.0 * band_pos).max(1e-3)))),
                equal_aspect: false,
            },
            CurvePanel {
                x_desc: "time (s)".into(),
                y_desc: "F_n − F_des (N)".into(),
                curves: vec![
                    Curve::new(
                        "band",
                        plot::GREEN,
                        Dash::Dotted,
                        [(0.0, band_f), (t_end, band_f)].into_iter(),
                    ),
                    Curve::new(
                        "band",
                        plot::GREEN,
                        Dash::Dotted,
                        [(0.0, -band_f), (t_end, -band_f)].into_iter(),
                    ),
                    Curve::new(
                        cmp.pd.controller.label(),
                        C_PD,
                        Dash::Solid,
                        time_curve(&cmp.pd, |i| {
                            cmp.pd.trace.contact_normal_n[i] - cmp.pd.trace.f_des_n[i]
                        }),
                    ),
                    Curve::new(
                        cmp.fuzzy.controller.label(),
                        C_FZ,
                        Dash::Short,
                        time_curve(&cmp.fuzzy, |i| {
                            cmp.fuzzy.trace.contact_normal_n[i] - cmp.fuzzy.trace.f_des_n[i]
                        }),
                    ),
                ],
                range: Some(((0.0, t_end), (-6.0 * band_f, 6.0 * band_f))),
                equal_aspect: false,
            },
        ],
    };
    plot::render(path, (FIG_W, FIG_H), &fig)
}

fn plot_gains(cmp: &ScaraComparison, path: &Path) -> Result<(), PlotError> {
    let (p, f) = (&cmp.pd, &cmp.fuzzy);
    let rel = |v: f64, base: f64| if base != 0.0 { v / base } else { f64::NAN };
    let b0 = p.series.b_normal_n_s_m.first().copied().unwrap_or(f64::NAN);
    let bt0 = p
        .series
        .b_tangential_n_s_m
        .first()
        .copied()
        .unwrap_or(f64::NAN);
    let kt0 = p
        .series
        .k_tangential_n_m
        .first()
        .copied()
        .unwrap_or(f64::NAN);
    let kp0 = p.series.kp_nm_rad.first().copied().unwrap_or([f64::NAN; 2]);
    let kd0 = p
        .series
        .kd_nm_s_rad
        .first()
        .copied()
        .unwrap_or([f64::NAN; 2]);
    let s = &f.series;
    let fig = CurveFigure {
        title: "Fuzzy controller's gains relative to the fixed base gains".into(),
        panels: vec![
            CurvePanel {
                x_desc: "time (s)".into(),
                y_desc: "impedance / base".into(),
                curves: vec![
                    Curve::new(
                        "B normal",
                        plot::BLUE,
                        Dash::Solid,
                        time_curve(f, |i| rel(s.b_normal_n_s_m[i], b0)),
                    ),
                    Curve::new(
                        "B tangential",
                        plot::ORANGE,
                        Dash::Dashed,
                        time_curve(f, |i| rel(s.b_tangential_n_s_m[i], bt0)),
                    ),
                    Curve::new(
                        "K tangential",
                        plot::GREEN,
                        Dash::Short,
                        time_curve(f, |i| rel(s.k_tangential_n_m[i], kt0)),
                    ),
                ],
                range: None,
                equal_aspect: false,
            },
            CurvePanel {
                x_desc: "time (s)".into(),
                y_desc: "joint gain / base".into(),
                curves: vec![
                    Curve::new(
                        "Kp joint 1",
                        plot::VERMILION,
                        Dash::Solid,
                        time_curve(f, |i| rel(s.kp_nm_rad[i][0], kp0[0])),
                    ),
                    Curve::new(
                        "Kp joint 2",
                        plot::PURPLE,
                        Dash::Dashed,
                        time_curve(f, |i| rel(s.kp_nm_rad[i][1], kp0[1])),
                    ),
                    Curve::new(
                        "Kd joint 1",
                        plot::SKY,
                        Dash::Short,
                        time_curve(f, |i| rel(s.kd_nm_s_rad[i][0], kd0[0])),
                    ),
                    Curve::new(
                        "Kd joint 2",
                        INK,
                        Dash::Dotted,
                        time_curve(f, |i| rel(s.kd_nm_s_rad[i][1], kd0[1])),
                    ),
                ],
                range: None,
                equal_aspect: false,
            },
        ],
    };
    plot::render(path, (FIG_W, FIG_H), &fig)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_is_x_sine_y_cosine_with_consistent_derivatives() {
        let c = Circle {
            centre_m: Vector3::new(0.8, 0.0, 0.09),
            radius_m: 0.3,
            omega_rad_s: 1.0,
        };
        let h = 1e-6;
        for t in [0.0, 0.4, 2.0, 5.5] {
            let s = c.at(t);
            assert!((s.p_m.x - (0.8 + 0.3 * f64::sin(t))).abs() < 1e-15);
            assert!((s.p_m.y - 0.3 * f64::cos(t)).abs() < 1e-15);
            let dv = (c.at(t + h).p_m - c.at(t - h).p_m) / (2.0 * h);
            assert!((dv - s.v_m_s).norm() < 1e-8);
            let da = (c.at(t + h).v_m_s - c.at(t - h).v_m_s) / (2.0 * h);
            assert!((da - s.a_m_s2).norm() < 1e-8);
            // the frame turns at frame_omega: ṅ = ω × n
            let dn = (c.at(t + h).normal - c.at(t - h).normal) / (2.0 * h);
            assert!((dn - s.frame_omega_rad_s.cross(&s.normal)).norm() < 1e-8);
            let r = s.task_frame();
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn turning_frame_reference_derivatives_are_exact() {
        // p_r(t) = p_d − R(t) e(t) with a smooth e(t): check v_r, a_r numerically
        let c = Circle {
            centre_m: Vector3::new(0.8, 0.0, 0.09),
            radius_m: 0.3,
            omega_rad_s: 1.3,
        };
        let e = |t: f64| Vector3::new(0.002 * (3.0 * t).sin(), 0.001 * t * t, 0.0);
        let ed = |t: f64| Vector3::new(0.006 * (3.0 * t).cos(), 0.002 * t, 0.0);
        let edd = |t: f64| Vector3::new(-0.018 * (3.0 * t).sin(), 0.002, 0.0);
        let pr = |t: f64| {
            let s = c.at(t);
            s.p_m - s.task_frame() * e(t)
        };
        let t = 0.7;
        let s = c.at(t);
        let r = s.task_frame();
        let w = s.frame_omega_rad_s;
        let (ee, eed, eedd) = (r * e(t), r * ed(t), r * edd(t));
        let v_r = s.v_m_s - (eed + w.cross(&ee));
        let a_r = s.a_m_s2 - (eedd + 2.0 * w.cross(&eed) + w.cross(&w.cross(&ee)));
        let h = 1e-5;
        let v_num = (pr(t + h) - pr(t - h)) / (2.0 * h);
        let a_num = (pr(t + h) - 2.0 * pr(t) + pr(t - h)) / (h * h);
        assert!((v_num - v_r).norm() < 1e-9, "{v_num} vs {v_r}");
        assert!((a_num - a_r).norm() < 1e-5, "{a_num} vs {a_r}");
    }
}

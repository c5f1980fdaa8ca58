//! Scenario files: TOML → validated [`Scenario`].
//!
//! Parsing is strict: an unknown key, a wrong type or a bad value is an error
//! that names the file, the line and the key. Paths inside a scenario
//! (`sim.scene`, `sim.urdf`) are relative to the scenario file; the output
//! folder is relative to the working directory.

use std::path::{Path, PathBuf};

use serde::Deserialize;

/// A scenario error: where and what.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ScenarioError {
    /// The scenario file.
    pub path: PathBuf,
    /// 1-based line of the offending key, where known.
    pub line: Option<usize>,
    /// What is wrong, naming the key.
    pub message: String,
}

/// A whole scenario file as written (before validation).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// Name of the scenario, used in plot titles.
    pub name: String,
    /// Base seed of every random process of the run.
    #[serde(default)]
    pub seed: u64,
    /// Output folder (relative to the working directory).
    pub output_dir: PathBuf,
    /// Simulation settings.
    pub sim: SimSection,
    /// Robot start state.
    #[serde(default)]
    pub robot: RobotSection,
    /// The table as it really is.
    pub table: TableSection,
    /// The table as the controller believes it is (defaults to the truth).
    #[serde(default)]
    pub plan: PlanSection,
    /// The task trajectory.
    pub trajectory: TrajectorySection,
    /// The outer impedance loop.
    pub impedance: ImpedanceSection,
    /// The inner time-delay-control loop.
    pub tdc: TdcSection,
    /// The force/torque sensor.
    #[serde(default)]
    pub sensor: SensorSection,
}

/// `[sim]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// MJCF scene file, relative to the scenario file.
    pub scene: PathBuf,
    /// URDF of the robot (the controller's model), relative to the scenario file.
    pub urdf: PathBuf,
    /// Physics timestep, s.
    pub timestep_s: f64,
    /// Control period L, s (a whole multiple of the timestep).
    pub control_period_s: f64,
}

/// `[robot]`
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// Start joint positions, rad (default: the scene's `home` keyframe).
    pub start_q_rad: Option<[f64; 6]>,
}

/// `[table]`
#[derive(Debug, Clone, Deserialize)]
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

/// `[plan]`: the table pose the trajectory is planned on.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanSection {
    /// Believed centre of the top surface, m (default: the true one).
    pub table_position_m: Option<[f64; 3]>,
    /// Believed roll, pitch, yaw, rad (default: the true ones).
    pub table_rpy_rad: Option<[f64; 3]>,
}

/// `[trajectory]`: approach, press, wipe a line, retract; table-frame geometry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySection {
    /// Height of the approach and retract points above the planned surface, m.
    pub approach_height_m: f64,
    /// Depth of the desired tool point below the planned surface while pressing, m.
    pub press_depth_m: f64,
    /// Start of the wiped line, table-frame (x, y), m.
    pub wipe_start_m: [f64; 2],
    /// End of the wiped line, table-frame (x, y), m.
    pub wipe_end_m: [f64; 2],
    /// Move from the start pose to the approach point, s.
    pub approach_s: f64,
    /// Descend to the press depth, s.
    pub descend_s: f64,
    /// Hold the press before wiping, s.
    pub press_s: f64,
    /// Wipe the line, s.
    pub wipe_s: f64,
    /// Hold at the end of the line, s.
    pub hold_s: f64,
    /// Retract to the approach height, s.
    pub retract_s: f64,
}

/// `[impedance]`: translational target impedance along the task axes (task
/// frame = planned table frame, z = surface normal).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSection {
    /// M_d per task axis x, y, z, kg.
    pub mass_kg: [f64; 3],
    /// B_d per task axis, N·s/m.
    pub damping_n_s_m: [f64; 3],
    /// K_d per task axis, N/m.
    pub stiffness_n_m: [f64; 3],
    /// Which task axes are compliant (the others track x_d exactly).
    pub active: [bool; 3],
}

/// `[tdc]`: time-delay control gains, eq. (6).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TdcSection {
    /// Diagonal of the constant M̄ per joint, kg·m².
    pub m_bar: [f64; 6],
    /// K1 per task axis (x, y, z, rx, ry, rz), 1/s.
    pub k1: [f64; 6],
    /// K2 per task axis, 1/s².
    pub k2: [f64; 6],
}

/// `[sensor]`: the emulated AFT200.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// Output rate, Hz (100–1000).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Latency, whole output samples.
    #[serde(default)]
    pub latency_samples: usize,
}

fn default_rate() -> f64 {
    1000.0
}

impl Default for SensorSection {
    fn default() -> Self {
        SensorSection {
            rate_hz: default_rate(),
            latency_samples: 0,
        }
    }
}

/// A validated scenario with resolved paths.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub path: PathBuf,
    /// The settings as written, validated.
    pub raw: RawScenario,
    /// Scene file, resolved.
    pub scene_path: PathBuf,
    /// URDF file, resolved.
    pub urdf_path: PathBuf,
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot read the scenario file: {e}"),
        })?;
        Self::parse(path, &text)
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors its relative paths.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ScenarioError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| ScenarioError {
            path: path.to_path_buf(),
            line: e.span().map(|s| line_of_offset(text, s.start)),
            message: e.message().to_string(),
        })?;
        let fail = |key: &str, message: String| ScenarioError {
            path: path.to_path_buf(),
            line: line_of_key(text, key),
            message: format!("`{key}`: {message}"),
        };
        validate(&raw).map_err(|(key, msg)| fail(&key, msg))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let scene_path = dir.join(&raw.sim.scene);
        let urdf_path = dir.join(&raw.sim.urdf);
        for (key, p) in [("sim.scene", &scene_path), ("sim.urdf", &urdf_path)] {
            if !p.is_file() {
                return Err(fail(key, format!("no such file {}", p.display())));
            }
        }
        Ok(Scenario {
            path: path.to_path_buf(),
            raw,
            scene_path,
            urdf_path,
        })
    }
}

type Invalid = (String, String);

fn positive(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("must be a positive number, got {v}")))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("must be zero or positive, got {v}")))
    }
}

fn finite(key: &str, v: &[f64]) -> Result<(), Invalid> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err((key.into(), format!("element {i} is not a finite number"))),
    }
}

fn validate(r: &RawScenario) -> Result<(), Invalid> {
    positive("sim.timestep_s", r.sim.timestep_s)?;
    positive("sim.control_period_s", r.sim.control_period_s)?;
    implab_sim::substeps(r.sim.control_period_s, r.sim.timestep_s)
        .map_err(|e| ("sim.control_period_s".to_string(), e.to_string()))?;
    if let Some(q) = &r.robot.start_q_rad {
        finite("robot.start_q_rad", q)?;
    }
    finite("table.position_m", &r.table.position_m)?;
    finite("table.rpy_rad", &r.table.rpy_rad)?;
    positive("table.stiffness_n_m", r.table.stiffness_n_m)?;
    non_negative("table.damping_n_s_m", r.table.damping_n_s_m)?;
    non_negative("table.friction", r.table.friction)?;
    positive("table.slip_speed_m_s", r.table.slip_speed_m_s)?;
    if let Some(p) = &r.plan.table_position_m {
        finite("plan.table_position_m", p)?;
    }
    if let Some(p) = &r.plan.table_rpy_rad {
        finite("plan.table_rpy_rad", p)?;
    }
    let t = &r.trajectory;
    positive("trajectory.approach_height_m", t.approach_height_m)?;
    non_negative("trajectory.press_depth_m", t.press_depth_m)?;
    finite("trajectory.wipe_start_m", &t.wipe_start_m)?;
    finite("trajectory.wipe_end_m", &t.wipe_end_m)?;
    for (k, v) in [
        ("trajectory.approach_s", t.approach_s),
        ("trajectory.descend_s", t.descend_s),
        ("trajectory.wipe_s", t.wipe_s),
        ("trajectory.retract_s", t.retract_s),
    ] {
        positive(k, v)?;
    }
    non_negative("trajectory.press_s", t.press_s)?;
    non_negative("trajectory.hold_s", t.hold_s)?;
    let i = &r.impedance;
    for k in 0..3 {
        positive("impedance.mass_kg", i.mass_kg[k])?;
        non_negative("impedance.damping_n_s_m", i.damping_n_s_m[k])?;
        non_negative("impedance.stiffness_n_m", i.stiffness_n_m[k])?;
    }
    for k in 0..6 {
        positive("tdc.m_bar", r.tdc.m_bar[k])?;
        non_negative("tdc.k1", r.tdc.k1[k])?;
        non_negative("tdc.k2", r.tdc.k2[k])?;
    }
    if !(100.0..=1000.0).contains(&r.sensor.rate_hz) {
        return Err((
            "sensor.rate_hz".into(),
            format!("the AFT200 outputs 100–1000 Hz, got {}", r.sensor.rate_hz),
        ));
    }
    Ok(())
}

/// 1-based line of a byte offset.
fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// 1-based line where a dotted key (`table.stiffness_n_m`) is defined.
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(text.to_string()).ok()?;
    let mut item = doc.as_item();
    let mut span = None;
    for part in key.split('.') {
        let table = item.as_table_like()?;
        let (k, v) = table.get_key_value(part)?;
        span = k.span().or_else(|| v.span());
        item = v;
    }
    span.map(|s| line_of_offset(text, s.start))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../scenarios/press_and_wipe.toml");

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/test.toml");
        Scenario::parse(&path, text)
    }

    #[test]
    fn default_scenario_parses() {
        parse(GOOD).unwrap();
    }

    #[test]
    fn unknown_key_names_file_line_and_key() {
        let text = GOOD.replace("[table]\n", "[table]\nstifness = 3\n");
        let err = parse(&text).unwrap_err();
        let line = text
            .lines()
            .position(|l| l.starts_with("stifness"))
            .unwrap()
            + 1;
        assert_eq!(err.line, Some(line), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("test.toml") && msg.contains("stifness"),
            "{msg}"
        );
    }

    #[test]
    fn bad_value_names_its_line() {
        let text = GOOD.replace("stiffness_n_m = 1.0e5", "stiffness_n_m = -5.0");
        let err = parse(&text).unwrap_err();
        let line = text.lines().position(|l| l.contains("-5.0")).unwrap() + 1;
        assert_eq!(err.line, Some(line), "{err}");
        assert!(err.message.contains("table.stiffness_n_m"), "{err}");
    }

    #[test]
    fn wrong_type_is_an_error() {
        let text = GOOD.replace("seed = 1", "seed = \"one\"");
        let err = parse(&text).unwrap_err();
        assert!(err.line.is_some(), "{err}");
    }

    #[test]
    fn control_period_not_a_multiple_is_an_error() {
        let text = GOOD.replace("control_period_s = 0.001", "control_period_s = 0.0012");
        let err = parse(&text).unwrap_err();
        assert!(err.message.contains("sim.control_period_s"), "{err}");
    }
}

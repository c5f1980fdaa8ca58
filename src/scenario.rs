//! Scenario files: TOML → validated [`Scenario`].
//!
//! Parsing is strict: an unknown key, a wrong type or a bad value is an error
//! that names the file, the line and the key. Paths inside a scenario
//! (`robot.mjcf`, `robot.urdf`, `robot.description`) are relative to the
//! scenario file (those of a robot description to the description file); the
//! output folder is relative to the working directory.
//!
//! The robot comes from `[robot]`: its model files, the names in them, its
//! task axes and start state. `robot.description` names a robot description
//! file (`assets/<robot>/robot.toml`) whose `[robot]`, `[nominal]`, `[joint]`
//! and `[world]` keys are defaults the scenario's own keys override
//! ([`merge_description`]); no robot is named in the code.

use std::path::{Path, PathBuf};

use implab_control::{TaskRow, TaskRows};
use serde::Deserialize;

pub use crate::kinds::{
    CircleContact, EnvironmentKind, InnerLoopKind, OuterLoopKind, Quantisation, SensorMode,
    SensorPreset, TaskKind, WaypointFrame,
};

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
    /// The arm: model files, names, task axes, start state.
    pub robot: RobotSection,
    /// What the tool can touch: `table` (default, section `[table]`), `ring`
    /// (section `[ring]`) or `free_space`.
    #[serde(default = "default_environment")]
    pub environment: EnvironmentKind,
    /// The table as it really is (required by `environment = "table"`).
    #[serde(default)]
    pub table: Option<TableSection>,
    /// The compliant ring (required by `environment = "ring"`).
    #[serde(default)]
    pub ring: Option<RingSection>,
    /// The table as the controller believes it is (defaults to the truth).
    #[serde(default)]
    pub plan: PlanSection,
    /// What the tool is asked to do: `press_and_wipe` (default, section
    /// `[trajectory]`), `press_and_hold`, `circle` or `waypoints` (the
    /// sections of those names).
    #[serde(default = "default_task")]
    pub task: TaskKind,
    /// The press-and-wipe task.
    #[serde(default)]
    pub trajectory: Option<TrajectorySection>,
    /// The press-and-hold task.
    #[serde(default)]
    pub press_and_hold: Option<PressAndHoldSection>,
    /// The circle task.
    #[serde(default)]
    pub circle: Option<CircleSection>,
    /// The waypoints task.
    #[serde(default)]
    pub waypoints: Option<WaypointsSection>,
    /// Thresholds of the figures (optional).
    #[serde(default)]
    pub metrics: MetricsSection,
    /// The outer impedance loop.
    pub impedance: ImpedanceSection,
    /// The inner time-delay-control loop's gains (required when
    /// `controller.inner` is `tdc` or `tdc_pid`).
    #[serde(default)]
    pub tdc: Option<TdcSection>,
    /// DB-IC's gains on the axes the impedance leaves rigid.
    #[serde(default)]
    pub dbic: DbicSection,
    /// The force/torque sensor.
    #[serde(default)]
    pub sensor: SensorSection,
    /// Which controller runs.
    #[serde(default)]
    pub controller: ControllerSection,
    /// How the simulated robot differs from the controller's URDF model.
    #[serde(default)]
    pub world: WorldSection,
    /// Gains of the joint-space inner loops.
    #[serde(default)]
    pub joint: JointSection,
    /// The controller's nominal dynamic model.
    #[serde(default)]
    pub nominal: NominalSection,
    /// Parameter sweep (optional).
    #[serde(default)]
    pub sweep: Option<SweepSection>,
    /// A known force on the tool beyond the sensor, to measure the rendered
    /// impedance over frequency (optional).
    #[serde(default)]
    pub excitation: Option<crate::frequency::excitation::ExcitationSection>,
    /// Bounds on metrics checked by `implab check` (optional; with
    /// `[cases]`, one table per case: `[expect.<case>]`).
    #[serde(default)]
    pub expect: Option<toml::Table>,
    /// Named variants of the scenario, each a table of dotted keys it
    /// overrides (`[cases.pd]`, `"controller.inner" = "joint_pd"`): `run`
    /// and `check` run every case, `sweep` crosses them with its grid
    /// (optional).
    #[serde(default)]
    pub cases: Option<toml::Table>,
    /// How `--video` and `implab snapshot` film the run (optional).
    #[serde(default)]
    pub video: Option<crate::video::VideoSection>,
}

/// `[controller]`: the outer loop and the inner loop under it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Inner loop: `tdc` (eq. 6), `tdc_pid` (eq. 7), `joint_pid` (joint PID
    /// with nominal gravity compensation: the commercial baseline),
    /// `joint_pd`, `fuzzy_pd` (paper 001) or `dbic` (dynamics-based impedance
    /// control from the nominal model; it replaces the outer loop).
    #[serde(default = "default_inner")]
    pub inner: InnerLoopKind,
    /// Outer loop: `impedance` (eq. 1: x_r from x_d and F_int) or
    /// `force_tracking` (the impedance driven by F_int − F_des on the
    /// compliant axes, paper 001).
    #[serde(default = "default_outer")]
    pub outer: OuterLoopKind,
    /// Desired normal force while contact is planned, N (pressing is
    /// positive); used by `force_tracking` only (another outer loop refuses
    /// a value other than 0).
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

fn default_inner() -> InnerLoopKind {
    InnerLoopKind::Tdc
}

fn default_outer() -> OuterLoopKind {
    OuterLoopKind::Impedance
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

/// The chosen inner loop with the section that holds its gains: what a run
/// builds its controller from, one arm per loop.
#[derive(Debug, Clone, Copy)]
pub enum InnerLoopSpec<'a> {
    /// `tdc` with `[tdc]`.
    Tdc(&'a TdcSection),
    /// `tdc_pid` with `[tdc]`.
    TdcPid(&'a TdcSection),
    /// `joint_pid` with `[joint]`.
    JointPid(&'a JointSection),
    /// `joint_pd` with `[joint]`.
    JointPd(&'a JointSection),
    /// `fuzzy_pd` with `[joint]`.
    FuzzyPd(&'a JointSection),
    /// `dbic` with `[impedance]` (its compliant axes) and `[dbic]` (the others).
    Dbic(&'a ImpedanceSection, &'a DbicSection),
}

/// The chosen outer loop with its own parameters: what a run builds its
/// outer loop from, one arm per loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OuterLoopSpec {
    /// `impedance`: x_r from x_d and F_int through the target impedance (eq. 1).
    Impedance {
        /// B_d and K_d regulated by the fuzzy impedance regulator
        /// (`controller.fuzzy_impedance`, paper 001).
        fuzzy: bool,
    },
    /// `force_tracking`: the impedance driven by F_int − F_des along the task
    /// frame's z (paper 001).
    ForceTracking {
        /// The desired normal force while contact is planned, N (pressing is
        /// positive; `controller.f_des_n`).
        f_des_n: f64,
        /// B_d and K_d regulated by the fuzzy impedance regulator.
        fuzzy: bool,
    },
}

impl OuterLoopSpec {
    /// The loop's `controller.outer` value.
    #[must_use]
    pub fn kind(&self) -> OuterLoopKind {
        match self {
            OuterLoopSpec::Impedance { .. } => OuterLoopKind::Impedance,
            OuterLoopSpec::ForceTracking { .. } => OuterLoopKind::ForceTracking,
        }
    }

    /// Whether the fuzzy impedance regulator sets B_d and K_d.
    #[must_use]
    pub fn fuzzy(&self) -> bool {
        match *self {
            OuterLoopSpec::Impedance { fuzzy } | OuterLoopSpec::ForceTracking { fuzzy, .. } => {
                fuzzy
            }
        }
    }

    /// The desired normal force the loop holds where contact is planned, N
    /// (`None`: the loop tracks no force).
    #[must_use]
    pub fn f_des_n(&self) -> Option<f64> {
        match *self {
            OuterLoopSpec::Impedance { .. } => None,
            OuterLoopSpec::ForceTracking { f_des_n, .. } => Some(f_des_n),
        }
    }
}

/// The `[controller]` keys that only some outer loops use: each with the
/// loops that use it. A case or sweep run that switches `controller.outer`
/// to a loop that does not use one (and does not set it itself) drops it
/// ([`drop_unused_outer_keys`]).
const OUTER_LOOP_KEYS: [(&str, &[OuterLoopKind]); 1] =
    [("f_des_n", &[OuterLoopKind::ForceTracking])];

/// After a case or sweep run set the dotted keys `set` in `doc`: a run that
/// switches `controller.outer` leaves the keys of the file's own loop
/// (`controller.f_des_n` of a force-tracking file) unused, so they go,
/// unless the run sets them itself (and the validation then refuses what
/// its loop does not use).
pub(crate) fn drop_unused_outer_keys(doc: &mut toml::Table, set: &[&str]) {
    if !set.contains(&"controller.outer") {
        return;
    }
    let Some(ctl) = doc.get_mut("controller").and_then(|c| c.as_table_mut()) else {
        return;
    };
    let Some(outer) = ctl
        .get("outer")
        .and_then(|v| v.as_str())
        .and_then(OuterLoopKind::from_key)
    else {
        return;
    };
    for (key, users) in OUTER_LOOP_KEYS {
        let dotted = format!("controller.{key}");
        if !users.contains(&outer) && !set.contains(&dotted.as_str()) {
            ctl.remove(key);
        }
    }
}

impl RawScenario {
    /// The chosen outer loop with its parameters.
    ///
    /// # Errors
    /// `("controller.f_des_n", message)` for a desired force (≠ 0) that the
    /// chosen loop does not use; `("controller.outer", message)` for an
    /// outer loop (or a fuzzy regulator) under `dbic`, which realises the
    /// impedance itself.
    pub fn outer_loop(&self) -> Result<OuterLoopSpec, Invalid> {
        let c = &self.controller;
        let fuzzy = c.fuzzy_impedance;
        let spec = match c.outer {
            OuterLoopKind::Impedance if c.f_des_n != 0.0 => {
                return Err((
                    "controller.f_des_n".into(),
                    format!(
                        "{} N: a desired force needs `outer = \"force_tracking\"` \
                         (the `impedance` outer loop tracks none); remove it or set it to 0",
                        crate::limits::num(c.f_des_n)
                    ),
                ))
            }
            OuterLoopKind::Impedance => OuterLoopSpec::Impedance { fuzzy },
            OuterLoopKind::ForceTracking => OuterLoopSpec::ForceTracking {
                f_des_n: c.f_des_n,
                fuzzy,
            },
        };
        if c.inner == InnerLoopKind::Dbic && spec != (OuterLoopSpec::Impedance { fuzzy: false }) {
            return Err((
                "controller.outer".into(),
                "dbic realises the [impedance] itself from x_d: it takes no outer loop \
                 (outer = \"impedance\", fuzzy_impedance = false)"
                    .into(),
            ));
        }
        Ok(spec)
    }

    /// The chosen inner loop with its gains.
    ///
    /// # Errors
    /// `("controller.inner", message)` when the loop's section is missing
    /// (`tdc` and `tdc_pid` need `[tdc]`).
    pub fn inner_loop(&self) -> Result<InnerLoopSpec<'_>, Invalid> {
        let tdc = || {
            self.tdc.as_ref().ok_or_else(|| {
                (
                    "controller.inner".to_string(),
                    format!(
                        "`{}` needs a [tdc] section with m_bar, k1 and k2",
                        self.controller.inner.key()
                    ),
                )
            })
        };
        Ok(match self.controller.inner {
            InnerLoopKind::Tdc => InnerLoopSpec::Tdc(tdc()?),
            InnerLoopKind::TdcPid => InnerLoopSpec::TdcPid(tdc()?),
            InnerLoopKind::JointPid => InnerLoopSpec::JointPid(&self.joint),
            InnerLoopKind::JointPd => InnerLoopSpec::JointPd(&self.joint),
            InnerLoopKind::FuzzyPd => InnerLoopSpec::FuzzyPd(&self.joint),
            InnerLoopKind::Dbic => InnerLoopSpec::Dbic(&self.impedance, &self.dbic),
        })
    }
}

/// `[dbic]`: DB-IC's target error dynamics ë + K1·ė + K2·e = F/M on the task
/// axes the impedance does not make compliant (the translations where
/// `impedance.active` is false, and every rotation), with M the impedance mass
/// there ([`DBIC_ROT_INERTIA_KG_M2`] on the rotations).
#[derive(Debug, Clone, Deserialize)]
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
#[derive(Debug, Clone, Deserialize)]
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
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NominalSection {
    /// Armature (reflected rotor inertia) per joint, kg·m² (the URDF has
    /// none; default: the robot description's, else none).
    #[serde(default)]
    pub armature_kg_m2: Vec<f64>,
    /// Factor on the URDF link masses.
    #[serde(default = "unit")]
    pub mass_scale: f64,
    /// Payload at the tool point the controller believes in, kg.
    #[serde(default)]
    pub payload_kg: f64,
}

impl Default for NominalSection {
    fn default() -> Self {
        NominalSection {
            armature_kg_m2: Vec::new(),
            mass_scale: 1.0,
            payload_kg: 0.0,
        }
    }
}

/// `[world]`: the truth the simulation holds where it differs from the
/// controller's nominal (URDF) model. Every default leaves MuJoCo as built.
#[derive(Debug, Clone, Default, Deserialize)]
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

/// `[sweep]`: a deterministic set of runs around the base scenario.
///
/// Grid axes form a Cartesian product; random axes draw a value per run from
/// the run's own seed; every combination is repeated for `seeds` seeds.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Replicates of every grid point with different seeds.
    #[serde(default = "one")]
    pub seeds: usize,
    /// Random draws per grid point (for the `random` axes).
    #[serde(default = "one")]
    pub samples: usize,
    /// Largest number of runs accepted without `--yes`.
    #[serde(default = "default_max_runs")]
    pub max_runs: usize,
    /// Grid axes.
    #[serde(default)]
    pub grid: Vec<GridAxis>,
    /// Random axes.
    #[serde(default)]
    pub random: Vec<RandomAxis>,
}

fn one() -> usize {
    1
}

fn default_max_runs() -> usize {
    10_000
}

/// One grid axis: either explicit `values`, or `from`/`to`/`steps` with `spacing`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    /// Dotted scenario key, e.g. `table.stiffness_n_m` or `plan.table_position_m[2]`.
    pub key: String,
    /// Explicit values (numbers, strings or booleans).
    pub values: Option<Vec<toml::Value>>,
    /// First value of a range.
    pub from: Option<f64>,
    /// Last value of a range.
    pub to: Option<f64>,
    /// Number of values of a range (≥ 2).
    pub steps: Option<usize>,
    /// `linear` (default) or `log`.
    #[serde(default)]
    pub spacing: Spacing,
    /// Further keys set to the same value at every point of this axis (a linked
    /// axis, e.g. a design guess that follows the swept truth).
    #[serde(default)]
    pub link: Vec<String>,
}

/// Spacing of a grid range.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// Evenly spaced values.
    #[default]
    Linear,
    /// Evenly spaced logarithms (all values > 0).
    Log,
}

/// One random axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomAxis {
    /// Dotted scenario key.
    pub key: String,
    /// The distribution.
    pub distribution: Distribution,
    /// Lower bound (uniform).
    pub low: Option<f64>,
    /// Upper bound (uniform).
    pub high: Option<f64>,
    /// Mean (normal).
    pub mean: Option<f64>,
    /// Standard deviation (normal).
    pub std: Option<f64>,
}

/// Distribution of a random axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform on [low, high].
    Uniform,
    /// Normal with mean and std.
    Normal,
}

/// `[sim]`
#[derive(Debug, Clone, Deserialize)]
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

/// `[robot]`: the arm, its model files and the names in them. Every key may
/// come from the robot description file that `description` names (a
/// robot's `robot.toml` beside its models); a key given here wins.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// The robot description file the other keys default from, relative to
    /// the scenario file (already merged in when the scenario is parsed).
    pub description: Option<PathBuf>,
    /// The MJCF MuJoCo simulates (the robot in its scene), relative to the
    /// scenario file (or to the description file that gives it).
    pub mjcf: PathBuf,
    /// The URDF the controller believes, relative as `mjcf`.
    pub urdf: PathBuf,
    /// Joints the controller drives, base to flange: 2 to 7 (the MJCF's
    /// joints and the URDF's movable joints of the same names).
    pub joints: Vec<String>,
    /// The MJCF's torque actuators (`<motor>`), one per joint, same order.
    pub actuators: Vec<String>,
    /// The root body of the MJCF robot and root link of the URDF.
    pub base: String,
    /// The last arm body (MJCF) that carries the force/torque sensor.
    pub flange: String,
    /// The MJCF site and the URDF link of the sensing frame.
    pub sensor_site: String,
    /// The MJCF `<force>` sensor at the sensing site.
    pub force_sensor: String,
    /// The MJCF `<torque>` sensor at the sensing site.
    pub torque_sensor: String,
    /// The first body (MJCF) and link (URDF) beyond the sensor: the tool.
    pub tool_body: String,
    /// The tool's contact pad, an MJCF box geom: required at a table, where
    /// the table surface acts on it (elsewhere the environment acts on the
    /// tool point).
    pub tool_pad: Option<String>,
    /// The MJCF site and the URDF link of the tool point.
    pub tool_point: String,
    /// The MJCF keyframe the run starts from.
    pub keyframe: String,
    /// The Cartesian axes the controller regulates, from `x`, `y`, `z` (m)
    /// and `rx`, `ry`, `rz` (rad), base frame; with `posture_joints`, one
    /// task coordinate per joint (the task Jacobian is square).
    pub task_axes: Vec<TaskAxis>,
    /// The redundancy of an arm with more joints than task axes: these joints
    /// (names from `joints`) are held at their posture, one task coordinate
    /// each (`implab_control::task`: task augmentation with joint
    /// coordinates). Default none.
    #[serde(default)]
    pub posture_joints: Vec<String>,
    /// The posture of `posture_joints`, rad, one per posture joint (default:
    /// their start positions).
    pub posture_q_rad: Option<Vec<f64>>,
    /// Start joint positions, rad (default: the keyframe's).
    pub start_q_rad: Option<Vec<f64>>,
}

/// One Cartesian task axis: a translation (m) or a rotation (rad) about a
/// base-frame axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskAxis {
    /// Translation along x.
    X,
    /// Translation along y.
    Y,
    /// Translation along z.
    Z,
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
}

impl TaskAxis {
    /// The axis' row in a twist or wrench `[linear; angular]`.
    #[must_use]
    pub fn row(self) -> usize {
        self as usize
    }
}

impl RobotSection {
    /// The names the simulation resolves in the MJCF.
    #[must_use]
    pub fn names(&self) -> implab_sim::RobotNames {
        implab_sim::RobotNames {
            joints: self.joints.clone(),
            actuators: self.actuators.clone(),
            base: self.base.clone(),
            flange: self.flange.clone(),
            sensor_site: self.sensor_site.clone(),
            force_sensor: self.force_sensor.clone(),
            torque_sensor: self.torque_sensor.clone(),
            tool_body: self.tool_body.clone(),
            tool_pad: self.tool_pad.clone(),
            tool_point: self.tool_point.clone(),
            keyframe: self.keyframe.clone(),
        }
    }

    /// Number of joints.
    #[must_use]
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// The task rows: the Cartesian `task_axes`, then the `posture_joints`
    /// held at `posture_q_rad` (default: their positions in `q_start_rad`, rad).
    ///
    /// # Panics
    /// If `N` is not the joint count (validation checked the lengths agree
    /// and the posture joints are among the joints).
    #[must_use]
    pub fn task_rows<const N: usize>(&self, q_start_rad: &[f64; N]) -> TaskRows<N> {
        let na = self.task_axes.len();
        TaskRows::from(std::array::from_fn(|i| {
            if i < na {
                return TaskRow::Cartesian(self.task_axes[i].row());
            }
            let k = i - na;
            let joint = self
                .joints
                .iter()
                .position(|j| *j == self.posture_joints[k])
                .expect("validated: a posture joint is one of the joints");
            let q_rad = self
                .posture_q_rad
                .as_ref()
                .map_or(q_start_rad[joint], |p| p[k]);
            TaskRow::Posture { joint, q_rad }
        }))
    }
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

fn default_environment() -> EnvironmentKind {
    EnvironmentKind::Table
}

fn default_task() -> TaskKind {
    TaskKind::PressAndWipe
}

/// `[ring]`: the inner wall of a ring around a vertical axis, pressed from
/// inside (the tool pushes radially outward), with the compliant surface law
/// of the table.
#[derive(Debug, Clone, Deserialize)]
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

/// `[press_and_hold]`: approach, press one point of the planned table, hold,
/// retract; table-frame geometry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressAndHoldSection {
    /// Height of the approach and retract points above the planned surface, m.
    pub approach_height_m: f64,
    /// Depth of the desired tool point below the planned surface while pressing, m.
    pub press_depth_m: f64,
    /// The pressed point, table-frame (x, y), m.
    pub point_m: [f64; 2],
    /// Move from the start pose to the approach point, s.
    pub approach_s: f64,
    /// Descend to the press depth, s.
    pub descend_s: f64,
    /// Hold the press, s.
    pub press_s: f64,
    /// Retract to the approach height, s.
    pub retract_s: f64,
}

/// `[circle]`: a horizontal circle `x = c_x + r·sin ωτ`, `y = c_y + r·cos ωτ`
/// at the height of its centre (τ the time on the circle), with the planned
/// contact (and `controller.f_des_n`) from `contact_from_s` on.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleSection {
    /// Centre, base frame, m (its z is the tool point's height on the circle).
    pub centre_m: [f64; 3],
    /// Radius, m.
    pub radius_m: f64,
    /// Angular rate ω, rad/s (positive: clockwise seen from above).
    pub omega_rad_s: f64,
    /// Time on the circle, s.
    pub duration_s: f64,
    /// Where the planned contact normal points: `radial` (default; a wall
    /// around the circle, the task frame turns with the path) or `axial` (a
    /// horizontal surface below the circle).
    #[serde(default = "default_circle_contact")]
    pub contact: CircleContact,
    /// Run time from which contact is planned and the desired force acts, s
    /// (the force step).
    #[serde(default)]
    pub contact_from_s: f64,
    /// Start the robot at rest at the circle's first point plus this offset,
    /// base frame, m (joint positions by inverse kinematics from the start
    /// configuration); without it the robot starts where its start
    /// configuration puts it and `lead_in_s` brings it onto the circle.
    pub start_offset_m: Option<[f64; 3]>,
    /// Minimum-jerk move from the start pose onto the circle's first point, s
    /// (0: the circle starts at once).
    #[serde(default)]
    pub lead_in_s: f64,
    /// Tool orientation on the circle, roll, pitch, yaw in the base frame, rad
    /// (default: the start's).
    pub rpy_rad: Option<[f64; 3]>,
}

fn default_circle_contact() -> CircleContact {
    CircleContact::Radial
}

/// `[waypoints]`: minimum-jerk moves from the start pose through a list of
/// poses, each reached after its duration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSection {
    /// The frame the poses are written in: `base` (default) or `table` (the
    /// planned table's surface frame, which is then the task frame).
    #[serde(default = "default_waypoint_frame")]
    pub frame: WaypointFrame,
    /// The poses, in order (`[[waypoints.point]]`).
    pub point: Vec<WaypointSection>,
}

fn default_waypoint_frame() -> WaypointFrame {
    WaypointFrame::Base
}

/// One waypoint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSection {
    /// Tool-point position, m, in the waypoints' frame.
    pub p_m: [f64; 3],
    /// Tool orientation, roll, pitch, yaw in the waypoints' frame, rad
    /// (default: that of the previous pose).
    pub rpy_rad: Option<[f64; 3]>,
    /// Time of the move from the previous pose to this one, s.
    pub duration_s: f64,
    /// Whether contact is planned during the move to this pose (the desired
    /// force acts there).
    #[serde(default)]
    pub contact: bool,
}

/// `[metrics]`: thresholds of the figures.
#[derive(Debug, Clone, Deserialize)]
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
    crate::metrics::DEFAULT_POS_BAND_M
}

fn default_force_band() -> f64 {
    crate::metrics::DEFAULT_FORCE_BAND_N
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

/// The chosen task with its section: what a run builds its plan from.
#[derive(Debug, Clone, Copy)]
pub enum TaskSpec<'a> {
    /// `press_and_wipe` with `[trajectory]`.
    PressAndWipe(&'a TrajectorySection),
    /// `press_and_hold` with `[press_and_hold]`.
    PressAndHold(&'a PressAndHoldSection),
    /// `circle` with `[circle]`.
    Circle(&'a CircleSection),
    /// `waypoints` with `[waypoints]`.
    Waypoints(&'a WaypointsSection),
}

/// The chosen environment with its section.
#[derive(Debug, Clone, Copy)]
pub enum EnvironmentSpec<'a> {
    /// `table` with `[table]`.
    Table(&'a TableSection),
    /// `ring` with `[ring]`.
    Ring(&'a RingSection),
    /// `free_space`.
    FreeSpace,
}

impl RawScenario {
    /// The chosen task with its section.
    ///
    /// # Errors
    /// `("task", message)` when the task's section is missing, or the name
    /// of another task's section when one is given.
    pub fn task_spec(&self) -> Result<TaskSpec<'_>, Invalid> {
        let given = [
            (TaskKind::PressAndWipe, self.trajectory.is_some()),
            (TaskKind::PressAndHold, self.press_and_hold.is_some()),
            (TaskKind::Circle, self.circle.is_some()),
            (TaskKind::Waypoints, self.waypoints.is_some()),
        ];
        for (kind, present) in given {
            if present && kind != self.task {
                let section = kind.section();
                return Err((
                    section.to_string(),
                    format!(
                        "[{section}] belongs to `task = \"{}\"`, but the task is `{}`",
                        kind.key(),
                        self.task.key()
                    ),
                ));
            }
        }
        let missing = || {
            (
                "task".to_string(),
                format!(
                    "`{}` needs a [{}] section",
                    self.task.key(),
                    self.task.section()
                ),
            )
        };
        Ok(match self.task {
            TaskKind::PressAndWipe => {
                TaskSpec::PressAndWipe(self.trajectory.as_ref().ok_or_else(missing)?)
            }
            TaskKind::PressAndHold => {
                TaskSpec::PressAndHold(self.press_and_hold.as_ref().ok_or_else(missing)?)
            }
            TaskKind::Circle => TaskSpec::Circle(self.circle.as_ref().ok_or_else(missing)?),
            TaskKind::Waypoints => {
                TaskSpec::Waypoints(self.waypoints.as_ref().ok_or_else(missing)?)
            }
        })
    }

    /// The chosen environment with its section.
    ///
    /// # Errors
    /// `("environment", message)` when its section is missing, or the name of
    /// the other environment's section when that is given.
    pub fn environment_spec(&self) -> Result<EnvironmentSpec<'_>, Invalid> {
        let env = self.environment;
        let stray = |section: &str| {
            (
                section.to_string(),
                format!(
                    "[{section}] is given, but the environment is `{}`",
                    env.key()
                ),
            )
        };
        let missing = |section: &str| {
            (
                "environment".to_string(),
                format!("`{}` needs a [{section}] section", env.key()),
            )
        };
        if self.table.is_some() && env != EnvironmentKind::Table {
            return Err(stray("table"));
        }
        if self.ring.is_some() && env != EnvironmentKind::Ring {
            return Err(stray("ring"));
        }
        Ok(match env {
            EnvironmentKind::Table => {
                EnvironmentSpec::Table(self.table.as_ref().ok_or_else(|| missing("table"))?)
            }
            EnvironmentKind::Ring => {
                EnvironmentSpec::Ring(self.ring.as_ref().ok_or_else(|| missing("ring"))?)
            }
            EnvironmentKind::FreeSpace => EnvironmentSpec::FreeSpace,
        })
    }

    /// The table, if the environment is one.
    #[must_use]
    pub fn table(&self) -> Option<&TableSection> {
        match self.environment {
            EnvironmentKind::Table => self.table.as_ref(),
            _ => None,
        }
    }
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
#[derive(Debug, Clone, Deserialize)]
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

/// `[sensor]`: the emulated AFT200. Start from a preset, then override.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// `ideal` (no non-ideality), `datasheet` (σ 0.4 N / 0.025 N·m) or
    /// `measured` (σ 0.125 / 0.17 / 0.24 N, drift −0.02 N/min on Fz); both
    /// AFT200 presets quantise at the CAN step and saturate at the assumed
    /// ±200 N / ±10 N·m.
    #[serde(default = "default_preset")]
    pub preset: SensorPreset,
    /// What the sensor measures: `contacts` (contact forces only) or
    /// `physical` (also the tool's gravity and inertial load, as a real sensor).
    #[serde(default = "default_mode")]
    pub mode: SensorMode,
    /// Output rate, Hz (100–1000).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Latency, whole output samples.
    #[serde(default)]
    pub latency_samples: usize,
    /// Factor on the preset's noise σ.
    #[serde(default = "unit")]
    pub noise_scale: f64,
    /// Power-on bias per axis (Fx, Fy, Fz in N; Tx, Ty, Tz in N·m).
    pub bias: Option<[f64; 6]>,
    /// Drift per axis, N/min and N·m/min (replaces the preset's).
    pub drift_per_min: Option<[f64; 6]>,
    /// Quantisation: `can` (0.01 N, 0.002 N·m), `resolution` (0.15 N,
    /// 0.015 N·m) or `none` (default: the preset's).
    pub quantisation: Option<Quantisation>,
    /// First-order low-pass cut-off the controller's driver applies, Hz.
    pub lowpass_cutoff_hz: Option<f64>,
    /// Times at which the controller re-zeroes the sensor (bias command), s.
    #[serde(default)]
    pub rezero_at_s: Vec<f64>,
}

fn default_rate() -> f64 {
    1000.0
}

fn default_preset() -> SensorPreset {
    SensorPreset::Ideal
}

fn default_mode() -> SensorMode {
    SensorMode::Contacts
}

fn unit() -> f64 {
    1.0
}

impl Default for SensorSection {
    fn default() -> Self {
        SensorSection {
            preset: default_preset(),
            mode: default_mode(),
            rate_hz: default_rate(),
            latency_samples: 0,
            noise_scale: 1.0,
            bias: None,
            drift_per_min: None,
            quantisation: None,
            lowpass_cutoff_hz: None,
            rezero_at_s: Vec::new(),
        }
    }
}

impl SensorSection {
    /// The sensor settings of this section, with the run's seed.
    ///
    /// # Errors
    /// `(key, message)` for a bad value.
    pub fn config(&self, seed: u64) -> Result<implab_sim::Aft200Config, Invalid> {
        use implab_sim::Wrench;
        let mut c = self.preset.config();
        c.rate_hz = self.rate_hz;
        c.latency_samples = self.latency_samples;
        c.noise_sigma *= self.noise_scale;
        if let Some(b) = self.bias {
            c.bias = Wrench::from_row_slice(&b);
        }
        if let Some(d) = self.drift_per_min {
            c.drift_per_min = Wrench::from_row_slice(&d);
        }
        if let Some(q) = self.quantisation {
            c.quant_step = q.step();
        }
        c.lowpass_cutoff_hz = self.lowpass_cutoff_hz;
        c.seed = seed;
        c.validate()
            .map_err(|e| (format!("sensor.{}", e.field), e.message))?;
        Ok(c)
    }
}

/// A validated scenario with resolved paths.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub path: PathBuf,
    /// The file's text (for locating keys in later errors).
    pub text: String,
    /// The parsed TOML document (sweeps edit copies of it).
    pub doc: toml::Table,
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
        Self::parse(path, &read_text(path)?)
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors its relative paths.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, line and key.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ScenarioError> {
        let mut doc: toml::Table = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
        merge_description(path, text, &mut doc)?;
        let raw = check_doc(&doc).map_err(|(key, msg)| key_error(path, text, &key, msg))?;
        let (scene_path, urdf_path) = model_files(path, text, &raw.robot.mjcf, &raw.robot.urdf)?;
        let sc = Scenario {
            path: path.to_path_buf(),
            text: text.to_string(),
            doc,
            raw,
            scene_path,
            urdf_path,
        };
        // every case is a scenario of its own: refused here, by name
        sc.cases()?;
        Ok(sc)
    }
}

impl Scenario {
    /// The scenario's `[cases]`, each a scenario of its own, in the file's
    /// order of labels (sorted): the document with the case's dotted keys
    /// set, `output_dir` its own subfolder `<output_dir>/<case>`, `[expect]`
    /// the case's `[expect.<case>]`, and no `[cases]`. Empty without
    /// `[cases]`.
    ///
    /// # Errors
    /// [`ScenarioError`] at `cases.<case>` for a case that is not a table, a
    /// label that is not a plain name, a key that cannot be set, or a case
    /// whose scenario does not validate; at `expect` for a bound table that
    /// names no case.
    pub fn cases(&self) -> Result<Vec<(String, Scenario)>, ScenarioError> {
        let Some(cases) = &self.raw.cases else {
            return Ok(Vec::new());
        };
        let err = |key: &str, msg: String| key_error(&self.path, &self.text, key, msg);
        if cases.is_empty() {
            return Err(err("cases", "[cases] names no case".into()));
        }
        let expect = self.raw.expect.clone().unwrap_or_default();
        for (label, bounds) in &expect {
            if !cases.contains_key(label) || !bounds.is_table() {
                return Err(err(
                    &format!("expect.{label}"),
                    format!(
                        "with [cases], bounds go in one table per case ([expect.<case>]); \
                         the cases are {}",
                        cases.keys().cloned().collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
        }
        let mut out = Vec::new();
        for (label, keys) in cases {
            let here = format!("cases.{label}");
            if label.is_empty()
                || !label
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(err(
                    &here,
                    format!("`{label}`: a case's label is a plain name (letters, digits, _ and -), its output folder"),
                ));
            }
            let Some(keys) = keys.as_table() else {
                return Err(err(
                    &here,
                    "a case is a table of the dotted keys it sets".into(),
                ));
            };
            let mut doc = self.doc.clone();
            doc.remove("cases");
            doc.remove("expect");
            for (key, value) in keys {
                if key == "cases" || key.starts_with("cases.") || key.starts_with("expect") {
                    return Err(err(
                        &here,
                        format!("`{key}`: a case cannot set cases or bounds"),
                    ));
                }
                crate::sweep::set_key(&mut doc, key, value.clone())
                    .map_err(|m| err(&here, format!("`{key}`: {m}")))?;
            }
            let set: Vec<&str> = keys.keys().map(String::as_str).collect();
            drop_unused_outer_keys(&mut doc, &set);
            let dir = self.raw.output_dir.join(label);
            doc.insert(
                "output_dir".into(),
                toml::Value::String(dir.to_string_lossy().into_owned()),
            );
            if let Some(b) = expect.get(label) {
                let table = b.as_table().cloned().unwrap_or_default();
                crate::check::parse_figures(
                    &table,
                    &format!("expect.{label}"),
                    &crate::check::contract_figures(),
                    "the metrics contract",
                )
                .map_err(|(key, msg)| err(&key, msg))?;
                doc.insert("expect".into(), b.clone());
            }
            let raw = check_doc(&doc)
                .map_err(|(key, msg)| err(&here, format!("case `{label}`: `{key}`: {msg}")))?;
            let (scene_path, urdf_path) =
                model_files(&self.path, &self.text, &raw.robot.mjcf, &raw.robot.urdf)?;
            out.push((
                label.clone(),
                Scenario {
                    path: self.path.clone(),
                    text: self.text.clone(),
                    doc,
                    raw,
                    scene_path,
                    urdf_path,
                },
            ));
        }
        Ok(out)
    }
}

/// The sections a robot description file may give defaults for.
pub const DESCRIPTION_SECTIONS: [&str; 4] = ["robot", "nominal", "joint", "world"];

/// Merges the robot description that `robot.description` names into a
/// scenario document: every key the scenario does not give itself, in the
/// sections [`DESCRIPTION_SECTIONS`]. The description's `robot.mjcf` and
/// `robot.urdf` are relative to the description file; they are rewritten
/// relative to the scenario's folder. The `description` key is removed (the
/// document then says everything itself, so a sweep's runs and a run's
/// rerunnable copy need no second file).
///
/// # Errors
/// [`ScenarioError`] at `robot.description` for a missing or unreadable
/// file, and in the description file for its own syntax or a section it may
/// not hold.
pub fn merge_description(
    path: &Path,
    text: &str,
    doc: &mut toml::Table,
) -> Result<(), ScenarioError> {
    let Some(robot) = doc.get_mut("robot").and_then(toml::Value::as_table_mut) else {
        return Ok(());
    };
    let Some(desc) = robot.remove("description") else {
        return Ok(());
    };
    let key = |m: String| key_error(path, text, "robot.description", m);
    let rel = PathBuf::from(
        desc.as_str()
            .ok_or_else(|| key("must be a path (a string)".into()))?,
    );
    let file = path.parent().unwrap_or(Path::new(".")).join(&rel);
    let dtext = read_text(&file).map_err(|e| key(e.message))?;
    let mut ddoc: toml::Table =
        toml::from_str(&dtext).map_err(|e| toml_error(&file, &dtext, &e))?;
    for (section, _) in ddoc.iter() {
        if !DESCRIPTION_SECTIONS.contains(&section.as_str()) {
            return Err(key_error(
                &file,
                &dtext,
                section,
                format!(
                    "a robot description gives defaults for [{}] only",
                    DESCRIPTION_SECTIONS.join("], [")
                ),
            ));
        }
    }
    // its model files, relative to the scenario's folder
    let base = rel.parent().unwrap_or(Path::new(""));
    if let Some(r) = ddoc.get_mut("robot").and_then(toml::Value::as_table_mut) {
        for k in ["mjcf", "urdf"] {
            if let Some(toml::Value::String(p)) = r.get_mut(k) {
                *p = base.join(&*p).display().to_string();
            }
        }
    }
    for (section, defaults) in ddoc {
        let toml::Value::Table(defaults) = defaults else {
            return Err(key_error(
                &file,
                &dtext,
                &section,
                "must be a table ([section])".into(),
            ));
        };
        let target = doc
            .entry(section.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(target) = target.as_table_mut() else {
            // the scenario's own value is refused by the schema, naming it
            continue;
        };
        for (k, v) in defaults {
            target.entry(k).or_insert(v);
        }
    }
    Ok(())
}

/// The settings of a scenario document, deserialized and validated: the one
/// path every scenario takes (a file, and each run of a sweep), so an array
/// of the wrong length or a mistyped value is refused the same way in both,
/// naming the key (`tdc.k1`, `sensor.bias[2]`).
///
/// # Errors
/// `(key, message)` of the first bad value.
pub fn check_doc(doc: &toml::Table) -> Result<RawScenario, Invalid> {
    let raw: RawScenario = deserialize_doc(doc)?;
    validate(&raw)?;
    crate::limits::ceiling(doc)?;
    Ok(raw)
}

/// A document deserialized into `T`, with the dotted key of the first value
/// that does not fit (fixed-length arrays must have exactly their length).
///
/// # Errors
/// `(key, message)`.
pub fn deserialize_doc<T: serde::de::DeserializeOwned>(doc: &toml::Table) -> Result<T, Invalid> {
    serde_path_to_error::deserialize(toml::Value::Table(doc.clone())).map_err(|e| {
        let key = e.path().to_string();
        let msg = e.inner().message().to_string();
        // serde's wording for an over-long array is obscure
        let msg = match msg.strip_prefix("invalid length ") {
            Some(rest) if rest.contains("expected fewer elements") => format!(
                "has {} elements, more than it takes",
                rest.split(',').next().unwrap_or("too many")
            ),
            _ => msg,
        };
        (if key == "." { String::new() } else { key }, msg)
    })
}

/// Reads a scenario file once (a pipe cannot be read twice), at most
/// [`crate::limits::MAX_SCENARIO_BYTES`] of it.
///
/// # Errors
/// [`ScenarioError`] naming the file: missing, a folder, too large, not UTF-8.
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let fail = |message: String| ScenarioError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let file = std::fs::File::open(path)
        .map_err(|e| fail(format!("cannot read the scenario file: {e}")))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(fail("is a folder, not a scenario file".into()));
    }
    let max = crate::limits::MAX_SCENARIO_BYTES;
    let mut bytes = Vec::new();
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read the scenario file: {e}")))?;
    if bytes.len() as u64 > max {
        return Err(fail(format!(
            "larger than {} MiB: not a scenario file",
            max >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        fail(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// A [`ScenarioError`] about a dotted key, at the key's line in `text`.
#[must_use]
pub fn key_error(path: &Path, text: &str, key: &str, message: String) -> ScenarioError {
    ScenarioError {
        path: path.to_path_buf(),
        line: line_of_key(text, key),
        message: format!("`{key}`: {message}"),
    }
}

/// A scenario's MJCF and URDF files (`robot.mjcf`, `robot.urdf`), resolved
/// against the scenario's folder.
///
/// # Errors
/// [`ScenarioError`] at the key of a file that does not exist.
pub fn model_files(
    path: &Path,
    text: &str,
    scene: &Path,
    urdf: &Path,
) -> Result<(PathBuf, PathBuf), ScenarioError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let (scene, urdf) = (dir.join(scene), dir.join(urdf));
    for (key, p) in [("robot.mjcf", &scene), ("robot.urdf", &urdf)] {
        let why = match std::fs::metadata(p) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Some("no such file".into()),
            Err(e) => Some(format!("cannot open ({e}):")),
            Ok(m) if m.is_dir() => Some("a folder, not a file:".into()),
            Ok(m) if !m.is_file() => Some("not a regular file:".into()),
            Ok(_) => None,
        };
        if let Some(why) = why {
            return Err(key_error(path, text, key, format!("{why} {}", p.display())));
        }
    }
    Ok((scene, urdf))
}

/// A TOML syntax or type error as a [`ScenarioError`] with its line.
#[must_use]
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> ScenarioError {
    let line = e.span().map(|s| line_of_offset(text, s.start));
    // some syntax errors carry their description only in the full text
    let mut message = if e.message().trim().is_empty() {
        e.to_string().trim().to_string()
    } else {
        e.message().to_string()
    };
    // a value the TOML parser refuses (an integer beyond 64 bits, a bad
    // escape) names no key: name the one its line assigns
    if !message.contains('`') {
        if let Some(key) = line.and_then(|l| key_at_line(text, l)) {
            message = format!("`{key}`: {message}");
        }
    }
    ScenarioError {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// The dotted key that line `line` (1-based) assigns, from the last table
/// header above it: `sweep.seeds` for `seeds = …` under `[sweep]`.
fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let l = l.trim();
        if i + 1 == line {
            let (k, _) = l.split_once('=')?;
            let k = k.trim();
            let plain = !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            return plain.then(|| {
                if table.is_empty() {
                    k.to_string()
                } else {
                    format!("{table}.{k}")
                }
            });
        }
        if l.starts_with('[') {
            table = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
    }
    None
}

/// A validation failure: the dotted key and what is wrong with it.
pub type Invalid = (String, String);

/// A positive finite value.
pub(crate) fn positive(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be a positive number, got {}", crate::limits::num(v)),
        ))
    }
}

/// A finite value ≥ 0.
pub(crate) fn non_negative(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be zero or positive, got {}", crate::limits::num(v)),
        ))
    }
}

/// Finite values only.
pub(crate) fn finite(key: &str, v: &[f64]) -> Result<(), Invalid> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err((key.into(), format!("element {i} is not a finite number"))),
    }
}

/// Checks every value of a parsed scenario; the error names the key.
///
/// # Errors
/// `(key, message)` of the first bad value.
pub fn validate(r: &RawScenario) -> Result<(), Invalid> {
    positive("sim.timestep_s", r.sim.timestep_s)?;
    positive("sim.control_period_s", r.sim.control_period_s)?;
    // each in its own range first, so that the multiple rule blames the right key
    let (ts, cp) = (crate::limits::TIMESTEP_S, crate::limits::CONTROL_PERIOD_S);
    crate::limits::within("sim.timestep_s", r.sim.timestep_s, ts.0, ts.1, "s")?;
    crate::limits::within(
        "sim.control_period_s",
        r.sim.control_period_s,
        cp.0,
        cp.1,
        "s",
    )?;
    implab_sim::substeps(r.sim.control_period_s, r.sim.timestep_s)
        .map_err(|e| ("sim.control_period_s".to_string(), e.to_string()))?;
    validate_robot(r)?;
    validate_environment(r)?;
    validate_task(r)?;
    positive("metrics.pos_band_m", r.metrics.pos_band_m)?;
    positive("metrics.force_band_n", r.metrics.force_band_n)?;
    if let Some(w) = r.metrics.late_window_s {
        positive("metrics.late_window_s", w)?;
    }
    if let Some(k) = &r.world.joint_stiffness_nm_rad {
        for &v in k {
            positive("world.joint_stiffness_nm_rad", v)?;
        }
    }
    if let Some(c) = &r.world.joint_elastic_damping_nm_s_rad {
        for &v in c {
            non_negative("world.joint_elastic_damping_nm_s_rad", v)?;
        }
    }
    let i = &r.impedance;
    match (i.damping_n_s_m, i.damping_ratio) {
        (Some(_), Some(_)) => {
            return Err((
                "impedance.damping_ratio".into(),
                "give either damping_n_s_m or damping_ratio, not both".into(),
            ))
        }
        (None, None) => {
            return Err((
                "impedance".into(),
                "missing damping: give damping_n_s_m or damping_ratio".into(),
            ))
        }
        (Some(b), None) => {
            for v in b {
                non_negative("impedance.damping_n_s_m", v)?;
            }
            if i.damping_ratio_env_stiffness_n_m.is_some() {
                return Err((
                    "impedance.damping_ratio_env_stiffness_n_m".into(),
                    "only with damping_ratio".into(),
                ));
            }
        }
        (None, Some(z)) => {
            for v in z {
                non_negative("impedance.damping_ratio", v)?;
            }
            non_negative(
                "impedance.damping_ratio_env_stiffness_n_m",
                i.damping_ratio_env_stiffness_n_m.unwrap_or(0.0),
            )?;
        }
    }
    for k in 0..3 {
        positive("impedance.mass_kg", i.mass_kg[k])?;
        non_negative("impedance.stiffness_n_m", i.stiffness_n_m[k])?;
        positive("impedance.rot_inertia_kg_m2", i.rot_inertia_kg_m2[k])?;
        non_negative("impedance.rot_damping_nm_s_rad", i.rot_damping_nm_s_rad[k])?;
        non_negative("impedance.rot_stiffness_nm_rad", i.rot_stiffness_nm_rad[k])?;
    }
    if let Some(tdc) = &r.tdc {
        for &m in &tdc.m_bar {
            positive("tdc.m_bar", m)?;
        }
        for k in 0..6 {
            non_negative("tdc.k1", tdc.k1[k])?;
            non_negative("tdc.k2", tdc.k2[k])?;
        }
        non_negative("tdc.posture_k1", tdc.posture_k1)?;
        non_negative("tdc.posture_k2", tdc.posture_k2)?;
    }
    for k in 0..6 {
        non_negative("dbic.k1", r.dbic.k1[k])?;
        non_negative("dbic.k2", r.dbic.k2[k])?;
    }
    non_negative("dbic.posture_k1", r.dbic.posture_k1)?;
    non_negative("dbic.posture_k2", r.dbic.posture_k2)?;
    r.inner_loop()?;
    non_negative("controller.f_des_n", r.controller.f_des_n)?;
    r.outer_loop()?;
    let j = &r.joint;
    for (key, v) in [
        ("joint.kp_nm_rad", &j.kp_nm_rad),
        ("joint.ki_nm_rad_s", &j.ki_nm_rad_s),
        ("joint.kd_nm_s_rad", &j.kd_nm_s_rad),
    ] {
        for &x in v {
            non_negative(key, x)?;
        }
    }
    positive("joint.fuzzy_e_range_rad", j.fuzzy_e_range_rad)?;
    positive("joint.fuzzy_ed_range_rad_s", j.fuzzy_ed_range_rad_s)?;
    for &a in &r.nominal.armature_kg_m2 {
        non_negative("nominal.armature_kg_m2", a)?;
    }
    positive("nominal.mass_scale", r.nominal.mass_scale)?;
    non_negative("nominal.payload_kg", r.nominal.payload_kg)?;
    let w = &r.world;
    non_negative("world.payload_kg", w.payload_kg)?;
    if let Some(v) = w.link_mass_scale {
        positive("world.link_mass_scale", v)?;
    }
    if let Some(v) = w.armature_scale {
        non_negative("world.armature_scale", v)?;
    }
    for (key, v) in [
        ("world.joint_frictionloss_nm", &w.joint_frictionloss_nm),
        ("world.joint_damping_nm_s_rad", &w.joint_damping_nm_s_rad),
    ] {
        if let Some(v) = v {
            for &x in v {
                non_negative(key, x)?;
            }
        }
    }
    for xy in w.dish_xy_m.values() {
        finite("world.dish_xy_m", xy)?;
    }
    if let Some(sw) = &r.sweep {
        validate_sweep(sw)?;
    }
    if let Some(ex) = &r.excitation {
        ex.validate(r.sim.control_period_s)?;
    }
    // with cases, each case's own `[expect.<case>]` is checked in its scenario
    if let (Some(e), None) = (&r.expect, &r.cases) {
        crate::check::parse(e)?;
    }
    if let Some(v) = &r.video {
        crate::video::validate(v)?;
    }
    if !(100.0..=1000.0).contains(&r.sensor.rate_hz) {
        return Err((
            "sensor.rate_hz".into(),
            format!(
                "the AFT200 outputs 100–1000 Hz, got {}",
                crate::limits::num(r.sensor.rate_hz)
            ),
        ));
    }
    non_negative("sensor.noise_scale", r.sensor.noise_scale)?;
    finite("sensor.rezero_at_s", &r.sensor.rezero_at_s)?;
    r.sensor.config(r.seed)?;
    if let Some(m) = r.controller.tool_mass_kg {
        non_negative("controller.tool_mass_kg", m)?;
    }
    if let Some(c) = &r.controller.tool_com_m {
        finite("controller.tool_com_m", c)?;
    }
    crate::limits::check(r)?;
    Ok(())
}

/// The environment's section is the one its kind names, with sound mechanics.
fn validate_environment(r: &RawScenario) -> Result<(), Invalid> {
    match r.environment_spec()? {
        EnvironmentSpec::Table(t) => {
            finite("table.position_m", &t.position_m)?;
            finite("table.rpy_rad", &t.rpy_rad)?;
            positive("table.stiffness_n_m", t.stiffness_n_m)?;
            non_negative("table.damping_n_s_m", t.damping_n_s_m)?;
            non_negative("table.friction", t.friction)?;
            positive("table.slip_speed_m_s", t.slip_speed_m_s)?;
        }
        EnvironmentSpec::Ring(g) => {
            finite("ring.centre_m", &g.centre_m)?;
            positive("ring.radius_m", g.radius_m)?;
            positive("ring.half_height_m", g.half_height_m)?;
            positive("ring.stiffness_n_m", g.stiffness_n_m)?;
            non_negative("ring.damping_n_s_m", g.damping_n_s_m)?;
            non_negative("ring.friction", g.friction)?;
            positive("ring.slip_speed_m_s", g.slip_speed_m_s)?;
        }
        EnvironmentSpec::FreeSpace => {}
    }
    let planned = r.plan.table_position_m.is_some() || r.plan.table_rpy_rad.is_some();
    if planned && r.environment != EnvironmentKind::Table {
        return Err((
            "plan".into(),
            format!(
                "[plan] is the believed table, but the environment is `{}`",
                r.environment.key()
            ),
        ));
    }
    if let Some(p) = &r.plan.table_position_m {
        finite("plan.table_position_m", p)?;
    }
    if let Some(p) = &r.plan.table_rpy_rad {
        finite("plan.table_rpy_rad", p)?;
    }
    Ok(())
}

/// The task's section is the one its kind names, with a sound geometry and
/// timing (durations' ranges are [`crate::limits::check`]'s).
fn validate_task(r: &RawScenario) -> Result<(), Invalid> {
    let needs_table = |what: &str| -> Result<(), Invalid> {
        if r.environment == EnvironmentKind::Table {
            Ok(())
        } else {
            Err((
                "task".into(),
                format!(
                    "{what} is planned on the table, but the environment is `{}`",
                    r.environment.key()
                ),
            ))
        }
    };
    match r.task_spec()? {
        TaskSpec::PressAndWipe(t) => {
            needs_table("`press_and_wipe`")?;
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
        }
        TaskSpec::PressAndHold(t) => {
            needs_table("`press_and_hold`")?;
            positive("press_and_hold.approach_height_m", t.approach_height_m)?;
            non_negative("press_and_hold.press_depth_m", t.press_depth_m)?;
            finite("press_and_hold.point_m", &t.point_m)?;
            for (k, v) in [
                ("press_and_hold.approach_s", t.approach_s),
                ("press_and_hold.descend_s", t.descend_s),
                ("press_and_hold.press_s", t.press_s),
                ("press_and_hold.retract_s", t.retract_s),
            ] {
                positive(k, v)?;
            }
        }
        TaskSpec::Circle(c) => {
            finite("circle.centre_m", &c.centre_m)?;
            positive("circle.radius_m", c.radius_m)?;
            finite("circle.omega_rad_s", &[c.omega_rad_s])?;
            positive("circle.duration_s", c.duration_s)?;
            non_negative("circle.contact_from_s", c.contact_from_s)?;
            non_negative("circle.lead_in_s", c.lead_in_s)?;
            if let Some(o) = &c.start_offset_m {
                finite("circle.start_offset_m", o)?;
            }
            if let Some(a) = &c.rpy_rad {
                finite("circle.rpy_rad", a)?;
            }
            if c.start_offset_m.is_none() && c.lead_in_s == 0.0 {
                return Err((
                    "circle.lead_in_s".into(),
                    "the robot must get onto the circle: give `circle.start_offset_m` (start \
                     beside its first point) or a positive `circle.lead_in_s` (move there)"
                        .into(),
                ));
            }
            if c.contact == CircleContact::Radial && r.impedance.rot_active.iter().any(|&a| a) {
                return Err((
                    "impedance.rot_active".into(),
                    "a radial circle's task frame turns with the path; compliant rotations \
                     are not defined in a turning frame"
                        .into(),
                ));
            }
        }
        TaskSpec::Waypoints(w) => {
            if w.frame == WaypointFrame::Table {
                needs_table("`waypoints.frame = \"table\"`")?;
            }
            if w.point.is_empty() {
                return Err((
                    "waypoints.point".into(),
                    "needs at least one `[[waypoints.point]]`".into(),
                ));
            }
            for (i, p) in w.point.iter().enumerate() {
                let at = |k: &str, j: usize| format!("waypoints.point[{i}].{k}[{j}]");
                for (j, &x) in p.p_m.iter().enumerate() {
                    crate::limits::within(&at("p_m", j), x, -3.0, 3.0, "m")?;
                }
                for (j, &x) in p.rpy_rad.iter().flatten().enumerate() {
                    crate::limits::within(&at("rpy_rad", j), x, -7.0, 7.0, "rad")?;
                }
                positive(&format!("waypoints.point[{i}].duration_s"), p.duration_s)?;
            }
        }
    }
    Ok(())
}

/// Most joints a scenario's robot may have: six Cartesian task axes and one
/// posture row (`robot.posture_joints`) for a redundant arm.
pub const MAX_TASK_JOINTS: usize = 7;

/// The `[robot]` section and every per-joint array against the joint count.
fn validate_robot(r: &RawScenario) -> Result<(), Invalid> {
    let rb = &r.robot;
    let n = rb.n_joints();
    if !(implab_sim::MIN_JOINTS..=MAX_TASK_JOINTS).contains(&n) {
        return Err((
            "robot.joints".into(),
            format!(
                "{n} joints; implab drives {} to {MAX_TASK_JOINTS}",
                implab_sim::MIN_JOINTS
            ),
        ));
    }
    let len = |key: &str, got: usize| -> Result<(), Invalid> {
        if got == n {
            Ok(())
        } else {
            Err((
                key.into(),
                format!("has {got} elements; the robot has {n} joints (`robot.joints`)"),
            ))
        }
    };
    len("robot.actuators", rb.actuators.len())?;
    let rows = rb.task_axes.len() + rb.posture_joints.len();
    if rows != n {
        return Err((
            "robot.task_axes".into(),
            format!(
                "{} task axes and {} posture joints (`robot.posture_joints`) make {rows} task \
                 coordinates; the robot has {n} joints (`robot.joints`): one per joint",
                rb.task_axes.len(),
                rb.posture_joints.len()
            ),
        ));
    }
    for p in &rb.posture_joints {
        if !rb.joints.contains(p) {
            return Err((
                "robot.posture_joints".into(),
                format!("`{p}` is not one of `robot.joints`"),
            ));
        }
    }
    if let Some(q) = &rb.posture_q_rad {
        if q.len() != rb.posture_joints.len() {
            return Err((
                "robot.posture_q_rad".into(),
                format!(
                    "has {} elements; `robot.posture_joints` names {}",
                    q.len(),
                    rb.posture_joints.len()
                ),
            ));
        }
        finite("robot.posture_q_rad", q)?;
    }
    for (i, a) in rb.task_axes.iter().enumerate() {
        if rb.task_axes[..i].contains(a) {
            return Err((
                "robot.task_axes".into(),
                format!("names the axis `{a:?}` twice").to_lowercase(),
            ));
        }
    }
    for (key, names) in [
        ("robot.joints", &rb.joints),
        ("robot.actuators", &rb.actuators),
        ("robot.posture_joints", &rb.posture_joints),
    ] {
        for (i, a) in names.iter().enumerate() {
            if names[..i].contains(a) {
                return Err((key.into(), format!("names `{a}` twice")));
            }
        }
    }
    if let Some(q) = &rb.start_q_rad {
        len("robot.start_q_rad", q.len())?;
        finite("robot.start_q_rad", q)?;
    }
    if let Some(t) = &r.tdc {
        len("tdc.m_bar", t.m_bar.len())?;
    }
    if !r.nominal.armature_kg_m2.is_empty() {
        len("nominal.armature_kg_m2", r.nominal.armature_kg_m2.len())?;
    }
    let j = &r.joint;
    let joint_loop = matches!(
        r.controller.inner,
        InnerLoopKind::JointPid | InnerLoopKind::JointPd | InnerLoopKind::FuzzyPd
    );
    for (key, v, needed) in [
        ("joint.kp_nm_rad", &j.kp_nm_rad, joint_loop),
        (
            "joint.ki_nm_rad_s",
            &j.ki_nm_rad_s,
            r.controller.inner == InnerLoopKind::JointPid,
        ),
        ("joint.kd_nm_s_rad", &j.kd_nm_s_rad, joint_loop),
    ] {
        if needed && v.is_empty() {
            return Err((
                key.into(),
                format!(
                    "`{}` needs joint gains, one per joint (here or in the robot description)",
                    r.controller.inner.key()
                ),
            ));
        }
        if !v.is_empty() {
            len(key, v.len())?;
        }
    }
    let w = &r.world;
    for (key, v) in [
        ("world.joint_frictionloss_nm", &w.joint_frictionloss_nm),
        ("world.joint_damping_nm_s_rad", &w.joint_damping_nm_s_rad),
        ("world.joint_stiffness_nm_rad", &w.joint_stiffness_nm_rad),
        (
            "world.joint_elastic_damping_nm_s_rad",
            &w.joint_elastic_damping_nm_s_rad,
        ),
    ] {
        if let Some(v) = v {
            len(key, v.len())?;
        }
    }
    if w.joint_elastic && w.joint_stiffness_nm_rad.is_none() {
        return Err((
            "world.joint_stiffness_nm_rad".into(),
            "elastic joints need their drive stiffness, one per joint (here or in the robot \
             description)"
                .into(),
        ));
    }
    Ok(())
}

/// Whether two dotted keys name the same value or one lies inside the other
/// (`tdc.k1` and `tdc.k1[2]`).
fn overlapping(a: &str, b: &str) -> bool {
    let inside =
        |a: &str, b: &str| a == b || (a.starts_with(b) && a[b.len()..].starts_with(['.', '[']));
    inside(a, b) || inside(b, a)
}

fn validate_sweep(sw: &SweepSection) -> Result<(), Invalid> {
    let max = crate::limits::MAX_SWEEP_RUNS;
    for (key, n) in [("sweep.seeds", sw.seeds), ("sweep.samples", sw.samples)] {
        if n == 0 || n as u64 > max {
            return Err((key.into(), format!("must be between 1 and {max}, got {n}")));
        }
    }
    let keys: Vec<(&str, &str)> = sw
        .grid
        .iter()
        .map(|g| ("sweep.grid", g.key.as_str()))
        .chain(sw.random.iter().map(|a| ("sweep.random", a.key.as_str())))
        .collect();
    for (i, &(section, key)) in keys.iter().enumerate() {
        let root = key.split(['.', '[']).next().unwrap_or(key);
        let why = match root {
            "seed" => Some("every run has its own seed already; replicate with `sweep.seeds = N`"),
            "sweep" | "expect" => Some("the sweep's own settings and the checks cannot be swept"),
            "output_dir" => Some("a sweep writes every run into its own folder"),
            _ if !key.contains('.') && root != "name" => Some("not a scenario key"),
            _ => None,
        };
        if let Some(why) = why {
            return Err((section.into(), format!("`{key}` cannot be swept: {why}")));
        }
        if let Some(&(other_section, other)) = keys[..i].iter().find(|(_, k)| overlapping(k, key)) {
            return Err((
                section.into(),
                format!(
                    "`{key}` is swept twice (also by a {other_section} axis on `{other}`); \
                     one axis per key"
                ),
            ));
        }
    }
    for g in &sw.grid {
        if g.steps.is_some_and(|n| n as u64 > max) {
            return Err((
                "sweep.grid".into(),
                format!("`{}`: at most {max} steps", g.key),
            ));
        }
        let ranged = g.from.is_some() || g.to.is_some() || g.steps.is_some();
        match (&g.values, ranged) {
            (Some(v), false) if !v.is_empty() => {}
            (Some(_), false) => {
                return Err(("sweep.grid".into(), format!("`{}` has no values", g.key)))
            }
            (None, true) => {
                let (Some(a), Some(b), Some(n)) = (g.from, g.to, g.steps) else {
                    return Err((
                        "sweep.grid".into(),
                        format!("`{}`: a range needs from, to and steps", g.key),
                    ));
                };
                if n < 2 || !a.is_finite() || !b.is_finite() {
                    return Err((
                        "sweep.grid".into(),
                        format!("`{}`: steps ≥ 2 and finite bounds", g.key),
                    ));
                }
                if g.spacing == Spacing::Log && (a <= 0.0 || b <= 0.0) {
                    return Err((
                        "sweep.grid".into(),
                        format!("`{}`: log spacing needs positive bounds", g.key),
                    ));
                }
            }
            _ => {
                return Err((
                    "sweep.grid".into(),
                    format!("`{}`: give either values or from/to/steps", g.key),
                ))
            }
        }
    }
    for a in &sw.random {
        let foreign = match a.distribution {
            Distribution::Uniform => [("mean", a.mean), ("std", a.std)],
            Distribution::Normal => [("low", a.low), ("high", a.high)],
        };
        if let Some((name, _)) = foreign.iter().find(|(_, v)| v.is_some()) {
            return Err((
                "sweep.random".into(),
                format!(
                    "`{}`: `{name}` does not belong to a {} draw (uniform takes low and high, \
                     normal takes mean and std)",
                    a.key,
                    if a.distribution == Distribution::Uniform {
                        "uniform"
                    } else {
                        "normal"
                    }
                ),
            ));
        }
        let ok = match a.distribution {
            Distribution::Uniform => {
                matches!((a.low, a.high), (Some(l), Some(h)) if l.is_finite() && h.is_finite() && l <= h)
            }
            Distribution::Normal => {
                matches!((a.mean, a.std), (Some(m), Some(s)) if m.is_finite() && s.is_finite() && s >= 0.0)
            }
        };
        if !ok {
            return Err((
                "sweep.random".into(),
                format!(
                    "`{}`: uniform needs low ≤ high, normal needs mean and std ≥ 0",
                    a.key
                ),
            ));
        }
    }
    Ok(())
}

/// 1-based line of a byte offset.
pub fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// 1-based line where a dotted key (`table.stiffness_n_m`) is defined, if it is.
pub fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(text.to_string()).ok()?;
    let mut item = doc.as_item();
    let mut span = None;
    for part in key.split('.') {
        // an element (`k1[2]`) is on its array's line
        let part = part.split('[').next().unwrap_or(part);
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
    fn the_robot_description_gives_defaults_the_scenario_overrides() {
        let sc = parse(GOOD).unwrap();
        let r = &sc.raw;
        // from assets/doosan_m1013/robot.toml, paths relative to the scenario
        assert_eq!(r.robot.n_joints(), 6);
        assert_eq!(r.robot.tool_point, "tcp");
        assert_eq!(
            r.robot.mjcf,
            Path::new("../assets/doosan_m1013/scene_table.xml")
        );
        assert_eq!(r.joint.kp_nm_rad.len(), 6);
        assert_eq!(r.nominal.armature_kg_m2[0], 4.956);
        assert!(sc.doc["robot"].get("description").is_none());
        // a key of the scenario wins over the description's
        let text = GOOD.replace("[robot]\n", "[robot]\ntool_point = \"tool_tip\"\n")
            + "\n[nominal]\narmature_kg_m2 = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n";
        let sc = parse(&text).unwrap();
        assert_eq!(sc.raw.robot.tool_point, "tool_tip");
        assert_eq!(sc.raw.nominal.armature_kg_m2, vec![1.0; 6]);
        assert_eq!(sc.raw.robot.keyframe, "home");
    }

    #[test]
    fn a_bad_robot_description_is_named() {
        let missing = GOOD.replace("doosan_m1013/robot.toml", "doosan_m1013/nothing.toml");
        let err = parse(&missing).unwrap_err();
        assert!(err.message.contains("`robot.description`"), "{err}");
        assert!(err.line.is_some());
        // a description may not set the plan or the table
        let dir = std::env::temp_dir().join(format!("implab-desc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let desc = dir.join("robot.toml");
        std::fs::write(
            &desc,
            "[robot]\njoints = [\"a\", \"b\"]\n[table]\nfriction = 1.0\n",
        )
        .unwrap();
        let text = GOOD.replace(
            "../assets/doosan_m1013/robot.toml",
            &desc.display().to_string(),
        );
        let err = parse(&text).unwrap_err();
        assert_eq!(err.path, desc);
        assert!(err.message.contains("`table`"), "{err}");
        // without a description every robot key must be given
        let text = GOOD.replace("description = \"../assets/doosan_m1013/robot.toml\"\n", "");
        let err = parse(&text).unwrap_err();
        assert!(
            err.message.contains("robot") && err.message.contains("missing"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_value_the_toml_parser_refuses_names_its_key() {
        let text = format!("{GOOD}\n[sweep]\nseeds = 18446744073709551615\n");
        let err = parse(&text).unwrap_err();
        assert!(err.message.contains("`sweep.seeds`"), "{err}");
        assert_eq!(err.line, Some(text.lines().count()));
        let text = GOOD.replace("seed = 1\n", "seed = 99999999999999999999\n");
        assert!(parse(&text).unwrap_err().message.contains("`seed`"));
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
    fn a_misspelled_setting_names_file_line_key_and_the_accepted_values() {
        // (text replaced, the line that replaces it, the bad line, a value it lists)
        for (good, prefix, bad, accepted) in [
            ("[tdc]\n", "[controller]\n", "inner = \"tdcc\"", "tdc_pid"),
            (
                "[tdc]\n",
                "[controller]\n",
                "outer = \"force\"",
                "force_tracking",
            ),
            (
                "[sensor]\n",
                "[sensor]\n",
                "quantisation = \"coarse\"",
                "resolution",
            ),
            ("mode = \"physical\"\n", "", "mode = \"physic\"", "contacts"),
        ] {
            let mut with = format!("{prefix}{bad}\n");
            if good == "[tdc]\n" {
                with.push_str(good);
            }
            let text = GOOD.replacen(good, &with, 1);
            assert_ne!(text, GOOD, "{bad}");
            let err = parse(&text).unwrap_err();
            let line = text.lines().position(|l| l == bad).unwrap() + 1;
            assert_eq!(err.line, Some(line), "{err}");
            let msg = err.to_string();
            let field = bad.split(' ').next().unwrap();
            assert!(
                msg.contains("test.toml") && msg.contains(field) && msg.contains(accepted),
                "{msg}"
            );
        }
    }

    /// The `[tdc]` section of the default scenario.
    const TDC: &str = "[tdc]
m_bar = [1.0, 1.0, 0.5, 0.1, 0.1, 0.1]
k1 = [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
k2 = [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]
";

    #[test]
    fn only_the_chosen_inner_loop_needs_its_section() {
        assert!(GOOD.contains(TDC));
        let no_tdc = GOOD.replace(TDC, "");
        // tdc without [tdc]: refused at controller.inner
        let err = parse(&no_tdc).unwrap_err();
        assert!(err.message.contains("[tdc]"), "{err}");
        for inner in InnerLoopKind::ALL {
            let text = no_tdc.replace(
                "[sensor]\n",
                &format!("[controller]\ninner = \"{}\"\n[sensor]\n", inner.key()),
            );
            let parsed = parse(&text);
            match inner {
                InnerLoopKind::Tdc | InnerLoopKind::TdcPid => {
                    assert!(parsed
                        .unwrap_err()
                        .message
                        .contains("needs a [tdc] section"));
                }
                InnerLoopKind::JointPid
                | InnerLoopKind::JointPd
                | InnerLoopKind::FuzzyPd
                | InnerLoopKind::Dbic => {
                    let sc = parsed.unwrap();
                    assert_eq!(sc.raw.controller.inner, *inner);
                    assert!(sc.raw.tdc.is_none());
                }
            }
        }
    }

    #[test]
    fn only_the_chosen_outer_loop_takes_its_parameters() {
        let with =
            |ctl: &str| GOOD.replace("[sensor]\n", &format!("[controller]\n{ctl}\n[sensor]\n"));
        // force tracking carries its desired force
        let sc = parse(&with("outer = \"force_tracking\"\nf_des_n = 10.0")).unwrap();
        assert_eq!(
            sc.raw.outer_loop().unwrap(),
            OuterLoopSpec::ForceTracking {
                f_des_n: 10.0,
                fuzzy: false
            }
        );
        let sc = parse(&with("fuzzy_impedance = true")).unwrap();
        assert_eq!(
            sc.raw.outer_loop().unwrap(),
            OuterLoopSpec::Impedance { fuzzy: true }
        );
        assert_eq!(sc.raw.outer_loop().unwrap().f_des_n(), None);
        // a desired force the impedance loop would ignore: refused by line and key
        let text = with("f_des_n = 10.0");
        let err = parse(&text).unwrap_err();
        let line = text.lines().position(|l| l.starts_with("f_des_n")).unwrap() + 1;
        assert_eq!(err.line, Some(line), "{err}");
        assert!(
            err.message.contains("controller.f_des_n") && err.message.contains("force_tracking"),
            "{err}"
        );
        parse(&with("f_des_n = 0.0")).unwrap();
        // dbic takes no outer loop
        let err = parse(&with("inner = \"dbic\"\nouter = \"force_tracking\"")).unwrap_err();
        assert!(err.message.contains("controller.outer"), "{err}");
    }

    #[test]
    fn a_case_or_run_that_switches_the_outer_loop_drops_its_desired_force() {
        let ft = GOOD.replace(
            "[sensor]\n",
            "[controller]\nouter = \"force_tracking\"\nf_des_n = 10.0\n[sensor]\n",
        );
        let (head, _) = ft.split_once("[expect]").unwrap_or((&ft, ""));
        // a case switching to impedance runs without the force; one that sets
        // the force itself with impedance is refused
        let cases = format!(
            "{head}\n[cases.imp]\n\"controller.outer\" = \"impedance\"\n\
             [cases.ft]\n\"controller.f_des_n\" = 5.0\n"
        );
        let sc = parse(&cases).unwrap();
        let got: Vec<_> = sc
            .cases()
            .unwrap()
            .into_iter()
            .map(|(l, c)| (l, c.raw.outer_loop().unwrap()))
            .collect();
        assert_eq!(
            got,
            [
                (
                    "ft".to_string(),
                    OuterLoopSpec::ForceTracking {
                        f_des_n: 5.0,
                        fuzzy: false
                    }
                ),
                ("imp".to_string(), OuterLoopSpec::Impedance { fuzzy: false }),
            ]
        );
        let bad = format!(
            "{head}\n[cases.imp]\n\"controller.outer\" = \"impedance\"\n\
             \"controller.f_des_n\" = 5.0\n"
        );
        let err = parse(&bad).unwrap_err();
        assert!(err.message.contains("controller.f_des_n"), "{err}");
        // a sweep over the outer loop: the impedance runs drop the force
        let sweep = format!(
            "{head}\n[sweep]\n[[sweep.grid]]\nkey = \"controller.outer\"\n\
             values = [\"impedance\", \"force_tracking\"]\n"
        );
        let runs = crate::sweep::Sweep::new(&parse(&sweep).unwrap()).unwrap();
        let specs: Vec<_> = (0..2)
            .map(|i| runs.generate(i).unwrap().1.raw.outer_loop().unwrap())
            .collect();
        assert_eq!(specs[0], OuterLoopSpec::Impedance { fuzzy: false });
        assert_eq!(specs[1].f_des_n(), Some(10.0));
    }

    #[test]
    fn dbic_rigid_axes_take_their_own_gains() {
        let text = GOOD.replace(
            "[sensor]\n",
            "[controller]\ninner = \"dbic\"\n[dbic]\nk1 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]\n[sensor]\n",
        );
        let sc = parse(&text).unwrap();
        let InnerLoopSpec::Dbic(_, g) = sc.raw.inner_loop().unwrap() else {
            panic!("not dbic")
        };
        assert_eq!(g.k1, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(g.k2, [400.0; 6]);
        assert_eq!(sc.raw.tdc.as_ref().unwrap().k1, [40.0; 6]);
    }

    #[test]
    fn control_period_not_a_multiple_is_an_error() {
        let text = GOOD.replace("control_period_s = 0.001", "control_period_s = 0.0012");
        let err = parse(&text).unwrap_err();
        assert!(err.message.contains("sim.control_period_s"), "{err}");
    }
}

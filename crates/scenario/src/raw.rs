//! [`RawScenario`]: a whole scenario file as written, before validation.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::kinds::{EnvironmentKind, TaskKind};
use crate::sections::*;

/// A whole scenario file as written (before validation).
#[derive(Debug, Clone, Deserialize, Serialize)]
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
    pub excitation: Option<ExcitationSection>,
    /// Short force pulses from the virtual hand, whose decay judges the closed
    /// loop's stability (optional).
    #[serde(default)]
    pub perturbation: Option<PerturbationSection>,
    /// The stability and passivity map traced as a boundary (`implab zwidth`;
    /// optional).
    #[serde(default)]
    pub zwidth: Option<ZwidthSection>,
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
    /// Each inner loop's tuned values, applied when it runs (`[tuned.<loop>]`,
    /// see [`crate::tuned`]; optional).
    #[serde(default)]
    pub tuned: Option<toml::Table>,
    /// What `implab tune` tunes and against which constraints (optional).
    #[serde(default)]
    pub tune: Option<TuneSection>,
    /// How `--video` and `implab snapshot` film the run (optional).
    #[serde(default)]
    pub video: Option<VideoSection>,
    /// The sections of the user's loops the scenario was read with
    /// ([`crate::registry`]), by section name: as written, and their keys.
    #[serde(skip)]
    pub user: BTreeMap<String, UserSection>,
}

fn default_environment() -> EnvironmentKind {
    EnvironmentKind::Table
}

fn default_task() -> TaskKind {
    TaskKind::PressAndWipe
}

/// A user's settings section of one scenario, as read (the loop's
/// [`crate::registry::Registry`] reads it).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UserSection {
    /// The section as written (what the loop's settings are read from).
    pub table: toml::Table,
    /// Its leaf keys with the defaults filled in, dotted with the section's
    /// name (`clik.gain`): the keys a sweep may vary.
    pub keys: Vec<String>,
}

//! The typed views of a raw scenario: the chosen task, environment, inner
//! and outer loop, each with the section that holds its settings.

use crate::error::Invalid;
use crate::kinds::{
    EnvironmentKind, InnerLoopKind, LoopChoice, OuterLoopChoice, OuterLoopKind, TaskKind,
};
use crate::number::num;
use crate::raw::RawScenario;
use crate::sections::*;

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
    /// A user's loop, by its name (its settings: [`RawScenario::user`]).
    User(&'a str),
}

/// The chosen outer loop with its own parameters: what a run builds its
/// outer loop from, one arm per loop.
#[derive(Debug, Clone, PartialEq)]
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
    /// A user's loop, by its name; it receives `controller.f_des_n` where
    /// contact is planned when the scenario gives one (≠ 0).
    User {
        /// The loop's name.
        name: String,
        /// The desired normal force, N (none: 0 is given).
        f_des_n: Option<f64>,
    },
}

impl OuterLoopSpec {
    /// The loop's `controller.outer` value.
    #[must_use]
    pub fn kind(&self) -> OuterLoopChoice {
        match self {
            OuterLoopSpec::Impedance { .. } => OuterLoopKind::Impedance.into(),
            OuterLoopSpec::ForceTracking { .. } => OuterLoopKind::ForceTracking.into(),
            OuterLoopSpec::User { name, .. } => LoopChoice::User(name.clone()),
        }
    }

    /// Whether the fuzzy impedance regulator sets B_d and K_d.
    #[must_use]
    pub fn fuzzy(&self) -> bool {
        match *self {
            OuterLoopSpec::Impedance { fuzzy } | OuterLoopSpec::ForceTracking { fuzzy, .. } => {
                fuzzy
            }
            OuterLoopSpec::User { .. } => false,
        }
    }

    /// The desired normal force the loop holds where contact is planned, N
    /// (`None`: the loop tracks no force).
    #[must_use]
    pub fn f_des_n(&self) -> Option<f64> {
        match *self {
            OuterLoopSpec::Impedance { .. } => None,
            OuterLoopSpec::ForceTracking { f_des_n, .. } => Some(f_des_n),
            OuterLoopSpec::User { f_des_n, .. } => f_des_n,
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
        let spec = match &c.outer {
            LoopChoice::User(name) if fuzzy => {
                return Err((
                    "controller.fuzzy_impedance".into(),
                    format!("the fuzzy regulator tunes the built-in impedance loop, not `{name}`"),
                ))
            }
            LoopChoice::User(name) => OuterLoopSpec::User {
                name: name.clone(),
                f_des_n: (c.f_des_n != 0.0).then_some(c.f_des_n),
            },
            LoopChoice::Builtin(OuterLoopKind::Impedance) if c.f_des_n != 0.0 => {
                return Err((
                    "controller.f_des_n".into(),
                    format!(
                        "{} N: a desired force needs `outer = \"force_tracking\"` \
                         (the `impedance` outer loop tracks none); remove it or set it to 0",
                        num(c.f_des_n)
                    ),
                ))
            }
            LoopChoice::Builtin(OuterLoopKind::Impedance) => OuterLoopSpec::Impedance { fuzzy },
            LoopChoice::Builtin(OuterLoopKind::ForceTracking) => OuterLoopSpec::ForceTracking {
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
        let kind = match &self.controller.inner {
            LoopChoice::User(name) => return Ok(InnerLoopSpec::User(name)),
            LoopChoice::Builtin(k) => *k,
        };
        Ok(match kind {
            InnerLoopKind::Tdc => InnerLoopSpec::Tdc(tdc()?),
            InnerLoopKind::TdcPid => InnerLoopSpec::TdcPid(tdc()?),
            InnerLoopKind::JointPid => InnerLoopSpec::JointPid(&self.joint),
            InnerLoopKind::JointPd => InnerLoopSpec::JointPd(&self.joint),
            InnerLoopKind::FuzzyPd => InnerLoopSpec::FuzzyPd(&self.joint),
            InnerLoopKind::Dbic => InnerLoopSpec::Dbic(&self.impedance, &self.dbic),
        })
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

//! The one description of every key a scenario file accepts ([`FIELDS`]):
//! its kind, unit, physical range, sign rule, label, how its elements are
//! named and whether a sweep may vary it.
//!
//! Everything that knows a key by its dotted name reads it from here: the
//! range and sign checks ([`check_fields`], generic over the table, no
//! per-key code), the sweep's axis keys ([`sweepable`]), the labels and
//! units of the figures ([`quantity`], with the metrics' own from
//! [`crate::contract::FIGURES`]) and the labels of a setting's values
//! ([`Field::value_label`]). A test enumerates every leaf key the serde
//! types of [`crate::raw::RawScenario`] accept and holds it against the
//! table both ways, so the table cannot fall behind the types.
//!
//! Keys are dotted; an array of tables is written `[]` (`waypoints.point[].p_m`:
//! every point's), a table of named values is one key (`world.dish_xy_m`:
//! every dish's). A rule on an array holds for every element.
//!
//! # Adding a section (or a key)
//!
//! 1. Write its serde type in `sections/` (`#[derive(Deserialize, Serialize)]`,
//!    `#[serde(deny_unknown_fields)]`, units in the field names and docs) and
//!    add it to [`RawScenario`].
//! 2. Add one row per key to [`FIELDS`], in a block `// [section]` at the
//!    section's place in [`RawScenario`]: `number(key, unit, label)` (or
//!    `int`, `flag`, `text`, `choice::<Setting>`, `of(key, Kind::…)`), then
//!    its rules: `.positive()` / `.non_negative()` / `.finite()`,
//!    `.within(lo, hi)` (the physical range, in the unit), `.each(Xyz)` for
//!    an array (how its elements are named), `.fixed(why)` when a sweep may
//!    not vary it.
//!
//! That is all: validation checks the values against the row (no code per
//! key), a sweep may vary the key, figures label it with its unit. The
//! test `the_description_and_the_serde_types_name_the_same_keys` fails until
//! every key of the types has its row and every row a key, so neither can be
//! forgotten. Only rules between keys (one key given with another, lengths
//! per joint, the timing) are code, in [`crate::validate`] or the section's
//! own `validate`.
//!
//! A user's own loop brings its section without touching this table:
//! [`crate::registry::LoopSettings`].

use crate::error::Invalid;
use crate::kinds::{self, *};
use crate::limits::{CONTROL_PERIOD_S, MAX_DURATION_S, SENSOR_OFFSET, TIMESTEP_S};
use crate::raw::RawScenario;
use crate::rules;

/// What a key holds.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// A number (or an array of numbers, see [`Elements`]).
    Number,
    /// An integer (or an array of them).
    Integer,
    /// `true` or `false` (or an array of them).
    Bool,
    /// Text (or an array of texts).
    Text,
    /// A path, relative to the scenario file.
    Path,
    /// One of a setting's spellings ([`kinds`]), with their labels.
    Choice {
        /// The label of a spelling (none: not one of them).
        label: fn(&str) -> Option<&'static str>,
        /// Every spelling, comma-separated.
        keys: fn() -> String,
    },
    /// A table of named values of the element kind (`world.dish_xy_m`).
    Named,
    /// A free table (`[expect]`, `[cases]`): its own rules.
    Table,
    /// A list of values of any kind (a sweep axis' `values`).
    Values,
}

/// How the elements of an array key are named (in labels and messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elements {
    /// A single value.
    One,
    /// (x, y).
    Xy,
    /// (x, y, z).
    Xyz,
    /// (roll, pitch, yaw).
    Rpy,
    /// The Cartesian axes x, y, z, rx, ry, rz.
    Axes,
    /// A wrench: Fx, Fy, Fz (N), Tx, Ty, Tz (N·m).
    Wrench,
    /// One per joint.
    Joints,
    /// A list of any length.
    List,
}

impl Elements {
    /// The name of element `i`.
    #[must_use]
    pub fn name(self, i: usize) -> String {
        let pick = |names: &[&str]| {
            names
                .get(i)
                .map_or_else(|| format!("[{i}]"), |n| n.to_string())
        };
        match self {
            Elements::One | Elements::List => format!("[{i}]"),
            Elements::Xy | Elements::Xyz => pick(&["x", "y", "z"]),
            Elements::Rpy => pick(&["roll", "pitch", "yaw"]),
            Elements::Axes => pick(&["x", "y", "z", "rx", "ry", "rz"]),
            Elements::Wrench => pick(&["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"]),
            Elements::Joints => format!("joint {}", i + 1),
        }
    }

    /// How many elements a fixed-length array has (none: any number).
    #[must_use]
    pub fn count(self) -> Option<usize> {
        match self {
            Elements::One => Some(1),
            Elements::Xy => Some(2),
            Elements::Xyz | Elements::Rpy => Some(3),
            Elements::Axes | Elements::Wrench => Some(6),
            Elements::Joints | Elements::List => None,
        }
    }
}

/// The sign a number must have (every number is also finite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// No rule beyond the document's ceiling ([`crate::limits::ceiling`]).
    Free,
    /// Finite.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
}

/// The physical range of a number, both ends included (whether 0 itself is
/// allowed is the sign rule's business).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// No range beyond the document's ceiling.
    None,
    /// `[low, high]` in the key's unit.
    Within(f64, f64),
    /// A wrench: forces within ±the first (N), torques within ±the second (N·m).
    Wrench(f64, f64),
}

/// Whether a sweep may vary a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// It may.
    Yes,
    /// It may not, for this reason.
    No(&'static str),
}

/// One key of a scenario file.
#[derive(Debug, Clone, Copy)]
pub struct Field {
    /// The dotted key (`table.stiffness_n_m`, `waypoints.point[].p_m`).
    pub key: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Its unit (empty: none, a ratio or a count).
    pub unit: &'static str,
    /// Its physical range.
    pub range: Range,
    /// Its sign rule.
    pub sign: Sign,
    /// What figures call it (an array's elements add their name: "table
    /// position z", "table roll").
    pub label: &'static str,
    /// How its elements are named.
    pub elements: Elements,
    /// Whether a sweep may vary it.
    pub sweep: Sweep,
}

const SECTIONS_ARE_CHOSEN: &str = "it chooses which sections the file must hold; compare them \
                                   with [cases] or one sweep per choice";
const SWEEP_OWN: &str = "the sweep's own settings and the checks cannot be swept";
const TUNING: &str = "the tuning's own settings cannot be swept (`implab tune` runs its own)";
const ZWIDTH: &str = "the map's own settings cannot be swept (`implab zwidth` runs its own panels)";

/// A number in `unit`.
const fn number(key: &'static str, unit: &'static str, label: &'static str) -> Field {
    Field {
        key,
        kind: Kind::Number,
        unit,
        range: Range::None,
        sign: Sign::Free,
        label,
        elements: Elements::One,
        sweep: Sweep::Yes,
    }
}

/// A value of another kind.
const fn of(key: &'static str, kind: Kind, label: &'static str) -> Field {
    Field {
        kind,
        ..number(key, "", label)
    }
}

/// A setting of `T`'s spellings.
const fn choice<T: Setting>(key: &'static str, label: &'static str) -> Field {
    of(
        key,
        Kind::Choice {
            label: kinds::label_in::<T>,
            keys: kinds::keys_of::<T>,
        },
        label,
    )
}

const fn text(key: &'static str, label: &'static str) -> Field {
    of(key, Kind::Text, label)
}

const fn flag(key: &'static str, label: &'static str) -> Field {
    of(key, Kind::Bool, label)
}

const fn int(key: &'static str, unit: &'static str, label: &'static str) -> Field {
    Field {
        kind: Kind::Integer,
        ..number(key, unit, label)
    }
}

impl Field {
    const fn within(self, lo: f64, hi: f64) -> Self {
        Field {
            range: Range::Within(lo, hi),
            ..self
        }
    }
    const fn positive(self) -> Self {
        Field {
            sign: Sign::Positive,
            ..self
        }
    }
    const fn non_negative(self) -> Self {
        Field {
            sign: Sign::NonNegative,
            ..self
        }
    }
    const fn finite(self) -> Self {
        Field {
            sign: Sign::Finite,
            ..self
        }
    }
    const fn each(self, elements: Elements) -> Self {
        Field { elements, ..self }
    }
    const fn fixed(self, why: &'static str) -> Self {
        Field {
            sweep: Sweep::No(why),
            ..self
        }
    }
    /// A segment of the task: at most a day.
    const fn duration(self) -> Self {
        self.within(0.0, MAX_DURATION_S)
    }
}

use Elements::{Axes, Joints, List, Rpy, Xy, Xyz};

/// Every key of a scenario file, section by section in the order of
/// [`RawScenario`]'s fields.
pub const FIELDS: &[Field] = &[
    text("name", "scenario name"),
    int("seed", "", "seed")
        .fixed("every run has its own seed already; replicate with `sweep.seeds = N`"),
    of("output_dir", Kind::Path, "output folder")
        .fixed("a sweep writes every run into its own folder"),
    // [sim]
    number("sim.timestep_s", "s", "physics timestep")
        .positive()
        .within(TIMESTEP_S.0, TIMESTEP_S.1),
    number("sim.control_period_s", "s", "control period")
        .positive()
        .within(CONTROL_PERIOD_S.0, CONTROL_PERIOD_S.1),
    flag("sim.sleep", "sleeping dinnerware"),
    // [robot]
    of("robot.description", Kind::Path, "robot description")
        .fixed("a robot description is merged in when the file is read"),
    of("robot.mjcf", Kind::Path, "simulated model"),
    of("robot.urdf", Kind::Path, "controller's model"),
    text("robot.joints", "joints").each(Joints),
    text("robot.actuators", "actuators").each(Joints),
    text("robot.base", "base body"),
    text("robot.flange", "flange body"),
    text("robot.sensor_site", "sensor site"),
    text("robot.force_sensor", "force sensor"),
    text("robot.torque_sensor", "torque sensor"),
    text("robot.tool_body", "tool body"),
    text("robot.tool_pad", "tool pad"),
    text("robot.tool_point", "tool point"),
    text("robot.keyframe", "start keyframe"),
    choice::<crate::sections::TaskAxis>("robot.task_axes", "task axes").each(List),
    text("robot.posture_joints", "posture joints").each(List),
    number("robot.posture_q_rad", "rad", "posture")
        .finite()
        .within(-7.0, 7.0)
        .each(List),
    number("robot.start_q_rad", "rad", "start position")
        .finite()
        .within(-7.0, 7.0)
        .each(Joints),
    // a count sizes a buffer or a loop: each is bounded (checked before
    // anything is built, [`check_counts`]); here a 32-bit encoder
    int(
        "robot.encoder_counts_per_turn",
        "",
        "encoder counts per motor turn",
    )
    .within(0.0, 4_294_967_296.0)
    .each(Joints),
    number("robot.gear_ratio", "", "gear ratio")
        .positive()
        .within(0.0, 1e4)
        .each(Joints),
    number("robot.encoder_noise_rad", "rad", "encoder noise")
        .non_negative()
        .within(0.0, 1.0),
    number("robot.encoder_jitter_s", "s", "encoder jitter")
        .non_negative()
        .within(0.0, 1e-3),
    number(
        "robot.encoder_velocity_lowpass_hz",
        "Hz",
        "encoder velocity low-pass",
    )
    .positive()
    .within(0.0, 1e5),
    choice::<EnvironmentKind>("environment", "environment").fixed(SECTIONS_ARE_CHOSEN),
    // [table]
    number("table.position_m", "m", "table position")
        .finite()
        .within(-3.0, 3.0)
        .each(Xyz),
    number("table.rpy_rad", "rad", "table")
        .finite()
        .within(-7.0, 7.0)
        .each(Rpy),
    number("table.stiffness_n_m", "N/m", "table stiffness k_e")
        .positive()
        .within(0.0, 1e9),
    number("table.damping_n_s_m", "N·s/m", "table damping b_e")
        .non_negative()
        .within(0.0, 1e7),
    number("table.friction", "", "table friction coefficient")
        .non_negative()
        .within(0.0, 10.0),
    number("table.slip_speed_m_s", "m/s", "table slip speed")
        .positive()
        .within(0.0, 10.0),
    // [ring]
    number("ring.centre_m", "m", "ring centre")
        .finite()
        .within(-3.0, 3.0)
        .each(Xyz),
    number("ring.radius_m", "m", "ring radius")
        .positive()
        .within(0.0, 3.0),
    number("ring.half_height_m", "m", "ring half height")
        .positive()
        .within(0.0, 3.0),
    number("ring.stiffness_n_m", "N/m", "ring stiffness k_e")
        .positive()
        .within(0.0, 1e9),
    number("ring.damping_n_s_m", "N·s/m", "ring damping b_e")
        .non_negative()
        .within(0.0, 1e7),
    number("ring.friction", "", "ring friction coefficient")
        .non_negative()
        .within(0.0, 10.0),
    number("ring.slip_speed_m_s", "m/s", "ring slip speed")
        .positive()
        .within(0.0, 10.0),
    // [plan]
    number("plan.table_position_m", "m", "planned table position")
        .finite()
        .within(-3.0, 3.0)
        .each(Xyz),
    number("plan.table_rpy_rad", "rad", "planned table")
        .finite()
        .within(-7.0, 7.0)
        .each(Rpy),
    choice::<TaskKind>("task", "task").fixed(SECTIONS_ARE_CHOSEN),
    // [trajectory]
    number("trajectory.approach_height_m", "m", "approach height")
        .positive()
        .within(0.0, 2.0),
    number("trajectory.press_depth_m", "m", "press depth")
        .non_negative()
        .within(0.0, 0.5),
    number("trajectory.wipe_start_m", "m", "wipe start")
        .finite()
        .within(-3.0, 3.0)
        .each(Xy),
    number("trajectory.wipe_end_m", "m", "wipe end")
        .finite()
        .within(-3.0, 3.0)
        .each(Xy),
    number("trajectory.approach_s", "s", "approach time")
        .positive()
        .duration(),
    number("trajectory.descend_s", "s", "descent time")
        .positive()
        .duration(),
    number("trajectory.press_s", "s", "press time")
        .non_negative()
        .duration(),
    number("trajectory.wipe_s", "s", "wipe time")
        .positive()
        .duration(),
    number("trajectory.hold_s", "s", "hold time")
        .non_negative()
        .duration(),
    number("trajectory.retract_s", "s", "retract time")
        .positive()
        .duration(),
    // [press_and_hold]
    number("press_and_hold.approach_height_m", "m", "approach height")
        .positive()
        .within(0.0, 2.0),
    number("press_and_hold.press_depth_m", "m", "press depth")
        .non_negative()
        .within(0.0, 0.5),
    number("press_and_hold.point_m", "m", "pressed point")
        .finite()
        .within(-3.0, 3.0)
        .each(Xy),
    number("press_and_hold.approach_s", "s", "approach time")
        .positive()
        .duration(),
    number("press_and_hold.descend_s", "s", "descent time")
        .positive()
        .duration(),
    number("press_and_hold.press_s", "s", "press time")
        .positive()
        .duration(),
    number("press_and_hold.retract_s", "s", "retract time")
        .positive()
        .duration(),
    // [circle]
    number("circle.centre_m", "m", "circle centre")
        .finite()
        .within(-3.0, 3.0)
        .each(Xyz),
    number("circle.radius_m", "m", "circle radius")
        .positive()
        .within(0.0, 3.0),
    number("circle.omega_rad_s", "rad/s", "circle rate ω")
        .finite()
        .within(-1e3, 1e3),
    number("circle.duration_s", "s", "time on the circle")
        .positive()
        .duration(),
    choice::<CircleContact>("circle.contact", "circle contact"),
    number("circle.contact_from_s", "s", "contact from").non_negative(),
    number("circle.start_offset_m", "m", "start offset")
        .finite()
        .within(-3.0, 3.0)
        .each(Xyz),
    number("circle.lead_in_s", "s", "lead-in time")
        .non_negative()
        .duration(),
    number("circle.rpy_rad", "rad", "circle tool")
        .finite()
        .within(-7.0, 7.0)
        .each(Rpy),
    // [waypoints]
    choice::<WaypointFrame>("waypoints.frame", "waypoint frame"),
    number("waypoints.point[].p_m", "m", "waypoint position")
        .within(-3.0, 3.0)
        .each(Xyz),
    number("waypoints.point[].rpy_rad", "rad", "waypoint tool")
        .within(-7.0, 7.0)
        .each(Rpy),
    number("waypoints.point[].duration_s", "s", "waypoint move time")
        .positive()
        .duration(),
    flag("waypoints.point[].contact", "waypoint contact"),
    // [metrics]
    number("metrics.pos_band_m", "m", "position band")
        .positive()
        .within(0.0, 10.0),
    number("metrics.force_band_n", "N", "force band")
        .positive()
        .within(0.0, 1e4),
    number("metrics.late_window_s", "s", "final window").positive(),
    // [impedance]
    number("impedance.mass_kg", "kg", "target mass M_d")
        .positive()
        .within(0.0, 1e4)
        .each(Xyz),
    number("impedance.damping_n_s_m", "N·s/m", "target damping B_d")
        .non_negative()
        .within(0.0, 1e7)
        .each(Xyz),
    number("impedance.damping_ratio", "", "target damping ratio ζ")
        .non_negative()
        .within(0.0, 100.0)
        .each(Xyz),
    number(
        "impedance.damping_ratio_env_stiffness_n_m",
        "N/m",
        "design stiffness k_guess",
    )
    .non_negative()
    .within(0.0, 1e9),
    number("impedance.stiffness_n_m", "N/m", "target stiffness K_d")
        .non_negative()
        .within(0.0, 1e9)
        .each(Xyz),
    flag("impedance.active", "compliant axes").each(Xyz),
    number("impedance.rot_inertia_kg_m2", "kg·m²", "target inertia")
        .positive()
        .within(0.0, 1e3)
        .each(Xyz),
    number(
        "impedance.rot_damping_nm_s_rad",
        "N·m·s/rad",
        "target rotational damping",
    )
    .non_negative()
    .within(0.0, 1e6)
    .each(Xyz),
    number(
        "impedance.rot_stiffness_nm_rad",
        "N·m/rad",
        "target rotational stiffness",
    )
    .non_negative()
    .within(0.0, 1e7)
    .each(Xyz),
    flag("impedance.rot_active", "compliant rotations").each(Xyz),
    // [tdc]
    number("tdc.m_bar", "kg·m²", "TDC M̄")
        .positive()
        .within(0.0, 1e4)
        .each(Joints),
    number("tdc.k1", "1/s", "TDC K1")
        .non_negative()
        .within(0.0, 1e6)
        .each(Axes),
    number("tdc.k2", "1/s²", "TDC K2")
        .non_negative()
        .within(0.0, 1e12)
        .each(Axes),
    number("tdc.posture_k1", "1/s", "TDC posture K1")
        .non_negative()
        .within(0.0, 1e6),
    number("tdc.posture_k2", "1/s²", "TDC posture K2")
        .non_negative()
        .within(0.0, 1e12),
    // [dbic]
    number("dbic.k1", "1/s", "DB-IC K1")
        .non_negative()
        .within(0.0, 1e6)
        .each(Axes),
    number("dbic.k2", "1/s²", "DB-IC K2")
        .non_negative()
        .within(0.0, 1e12)
        .each(Axes),
    number("dbic.posture_k1", "1/s", "DB-IC posture K1")
        .non_negative()
        .within(0.0, 1e6),
    number("dbic.posture_k2", "1/s²", "DB-IC posture K2")
        .non_negative()
        .within(0.0, 1e12),
    // [sensor]
    choice::<SensorPreset>("sensor.preset", "sensor preset"),
    choice::<SensorMode>("sensor.mode", "sensor mode"),
    number("sensor.rate_hz", "Hz", "sensor rate").within(100.0, 1000.0),
    // a delay line of this many samples: at most 10 s at 1 kHz
    int("sensor.latency_samples", "", "sensor latency, samples").within(0.0, 10_000.0),
    number("sensor.noise_scale", "", "sensor noise scale")
        .non_negative()
        .within(0.0, 1e3),
    Field {
        range: Range::Wrench(SENSOR_OFFSET.0, SENSOR_OFFSET.1),
        ..number("sensor.bias", "N, N·m", "sensor bias")
            .finite()
            .each(Elements::Wrench)
    },
    Field {
        range: Range::Wrench(SENSOR_OFFSET.0, SENSOR_OFFSET.1),
        ..number("sensor.drift_per_min", "N/min, N·m/min", "sensor drift")
            .finite()
            .each(Elements::Wrench)
    },
    choice::<Quantisation>("sensor.quantisation", "sensor quantisation"),
    number("sensor.lowpass_cutoff_hz", "Hz", "sensor low-pass cut-off").within(0.0, 1e4),
    number("sensor.rezero_at_s", "s", "re-zero times")
        .finite()
        .each(List),
    // [controller]
    choice::<InnerLoopKind>("controller.inner", "inner loop"),
    choice::<OuterLoopKind>("controller.outer", "outer loop"),
    number("controller.f_des_n", "N", "desired force F_des")
        .non_negative()
        .within(0.0, 1e4),
    flag("controller.fuzzy_impedance", "fuzzy impedance"),
    number("controller.tool_mass_kg", "kg", "believed tool mass")
        .non_negative()
        .within(0.0, 100.0),
    number("controller.tool_com_m", "m", "believed tool centre of mass")
        .finite()
        .within(-1.0, 1.0)
        .each(Xyz),
    // [world]
    number("world.payload_kg", "kg", "payload")
        .non_negative()
        .within(0.0, 100.0),
    number("world.link_mass_scale", "", "link mass scale")
        .positive()
        .within(0.01, 100.0),
    number("world.armature_scale", "", "armature scale")
        .non_negative()
        .within(0.0, 100.0),
    number("world.joint_frictionloss_nm", "N·m", "joint friction")
        .non_negative()
        .within(0.0, 1e3)
        .each(Joints),
    number("world.joint_damping_nm_s_rad", "N·m·s/rad", "joint damping")
        .non_negative()
        .within(0.0, 1e4)
        .each(Joints),
    flag("world.joint_elastic", "elastic joints"),
    number("world.joint_stiffness_nm_rad", "N·m/rad", "joint stiffness")
        .positive()
        .each(Joints),
    number(
        "world.joint_elastic_damping_nm_s_rad",
        "N·m·s/rad",
        "joint structural damping",
    )
    .non_negative()
    .each(Joints),
    Field {
        kind: Kind::Named,
        ..number("world.dish_xy_m", "m", "dish position")
            .finite()
            .within(-3.0, 3.0)
            .each(Xy)
    },
    // [joint]
    number("joint.kp_nm_rad", "N·m/rad", "joint K_p")
        .non_negative()
        .within(0.0, 1e8)
        .each(Joints),
    number("joint.ki_nm_rad_s", "N·m/(rad·s)", "joint K_i")
        .non_negative()
        .within(0.0, 1e9)
        .each(Joints),
    number("joint.kd_nm_s_rad", "N·m·s/rad", "joint K_d")
        .non_negative()
        .within(0.0, 1e6)
        .each(Joints),
    number("joint.fuzzy_e_range_rad", "rad", "fuzzy PD error range")
        .positive()
        .within(0.0, 10.0),
    number(
        "joint.fuzzy_ed_range_rad_s",
        "rad/s",
        "fuzzy PD error-rate range",
    )
    .positive()
    .within(0.0, 100.0),
    // [nominal]
    number("nominal.armature_kg_m2", "kg·m²", "believed armature")
        .non_negative()
        .within(0.0, 100.0)
        .each(Joints),
    number("nominal.mass_scale", "", "believed mass scale")
        .positive()
        .within(0.01, 100.0),
    number("nominal.payload_kg", "kg", "believed payload")
        .non_negative()
        .within(0.0, 100.0),
    choice::<FrictionModel>("nominal.friction", "believed joint friction"),
    number(
        "nominal.friction_slip_rad_s",
        "rad/s",
        "believed friction slip speed",
    )
    .positive()
    .within(0.0, 10.0),
    // [sweep]
    int("sweep.seeds", "", "seeds").fixed(SWEEP_OWN),
    int("sweep.samples", "", "samples").fixed(SWEEP_OWN),
    // a threshold of the confirmation, above the most runs a sweep may expand to
    int("sweep.max_runs", "", "most runs")
        .within(0.0, crate::limits::MAX_SWEEP_RUNS as f64)
        .fixed(SWEEP_OWN),
    text("sweep.grid[].key", "grid key").fixed(SWEEP_OWN),
    of("sweep.grid[].values", Kind::Values, "grid values").fixed(SWEEP_OWN),
    number("sweep.grid[].from", "", "grid from").fixed(SWEEP_OWN),
    number("sweep.grid[].to", "", "grid to").fixed(SWEEP_OWN),
    int("sweep.grid[].steps", "", "grid steps").fixed(SWEEP_OWN),
    choice::<crate::sections::Spacing>("sweep.grid[].spacing", "grid spacing").fixed(SWEEP_OWN),
    text("sweep.grid[].link", "linked keys")
        .each(List)
        .fixed(SWEEP_OWN),
    text("sweep.random[].key", "random key").fixed(SWEEP_OWN),
    choice::<crate::sections::Distribution>("sweep.random[].distribution", "distribution")
        .fixed(SWEEP_OWN),
    number("sweep.random[].low", "", "low").fixed(SWEEP_OWN),
    number("sweep.random[].high", "", "high").fixed(SWEEP_OWN),
    number("sweep.random[].mean", "", "mean").fixed(SWEEP_OWN),
    number("sweep.random[].std", "", "standard deviation").fixed(SWEEP_OWN),
    // [excitation]
    choice::<kinds::Signal>("excitation.signal", "excitation signal"),
    number("excitation.band_hz", "Hz", "excited band")
        .positive()
        .each(Xy),
    number("excitation.amplitude_n", "N", "excitation amplitude").positive(),
    choice::<kinds::TranslationAxis>("excitation.axis", "excited axis"),
    number("excitation.start_s", "s", "excitation start").non_negative(),
    number("excitation.duration_s", "s", "excitation length").positive(),
    int("excitation.settle_periods", "", "settling periods").within(0.0, 1000.0),
    // each excited line is summed at every tick
    int("excitation.lines", "", "excited lines").within(0.0, 4096.0),
    number("excitation.resolution_hz", "Hz", "line spacing"),
    number("excitation.segment_s", "s", "Welch segment"),
    choice::<kinds::Design>("excitation.design", "multisine design"),
    number(
        "excitation.linearity_amplitude_n",
        "N",
        "linearity check amplitude",
    )
    .positive(),
    // [perturbation]
    choice::<kinds::TranslationAxis>("perturbation.axis", "pulse axis"),
    number("perturbation.force_n", "N", "pulse force").finite(),
    number("perturbation.width_s", "s", "pulse width").positive(),
    number("perturbation.at_s", "s", "pulse times")
        .non_negative()
        .each(List),
    number("perturbation.window_s", "s", "response window").positive(),
    number("perturbation.before_s", "s", "quiet window").positive(),
    number("perturbation.decay_to", "", "decay fraction")
        .positive()
        .within(0.0, 1.0),
    number("perturbation.min_decay_per_s", "1/s", "least decay rate").positive(),
    // [zwidth]
    number("zwidth.k_d_n_m", "N/m", "K_d range")
        .positive()
        .each(Xy)
        .fixed(ZWIDTH),
    int("zwidth.k_d_steps", "", "K_d steps").fixed(ZWIDTH),
    number("zwidth.b_d_n_s_m", "N·s/m", "B_d bracket")
        .positive()
        .each(Xy)
        .fixed(ZWIDTH),
    number("zwidth.resolution", "", "resolution")
        .positive()
        .fixed(ZWIDTH),
    int("zwidth.scan_per_decade", "", "scan points per decade").fixed(ZWIDTH),
    choice::<InnerLoopKind>("zwidth.inner", "mapped inner loops")
        .each(List)
        .fixed(ZWIDTH),
    flag("zwidth.joint_elastic", "mapped joint models")
        .each(List)
        .fixed(ZWIDTH),
    number("zwidth.control_period_s", "s", "mapped control periods")
        .positive()
        .each(List)
        .fixed(ZWIDTH),
    number(
        "zwidth.table_stiffness_n_m",
        "N/m",
        "mapped table stiffnesses",
    )
    .positive()
    .each(List)
    .fixed(ZWIDTH),
    of("zwidth.tuning", Kind::Table, "panel tunings").fixed(ZWIDTH),
    of("expect", Kind::Table, "bounds").fixed(SWEEP_OWN),
    of("cases", Kind::Table, "cases")
        .fixed("a case is a variant of its own; a sweep crosses its grid with one (`--case`)"),
    of("tuned", Kind::Table, "tuned values").fixed(TUNING),
    // [tune]
    choice::<InnerLoopKind>("tune.loops", "tuned loops")
        .each(List)
        .fixed(TUNING),
    number("tune.free_table_drop_m", "m", "free-space table drop")
        .positive()
        .within(0.0, 3.0)
        .fixed(TUNING),
    number(
        "tune.contact_stiffness_n_m",
        "N/m",
        "tuning contact stiffness",
    )
    .positive()
    .within(0.0, 1e9)
    .fixed(TUNING),
    number("tune.stiffest_table_n_m", "N/m", "stiffest table")
        .positive()
        .within(0.0, 1e9)
        .fixed(TUNING),
    number("tune.torque_noise_max_frac", "", "most torque noise")
        .positive()
        .within(0.0, 1.0)
        .fixed(TUNING),
    number("tune.payload_kg", "kg", "tuning payloads")
        .non_negative()
        .within(0.0, 100.0)
        .each(List)
        .fixed(TUNING),
    number("tune.link_mass_scale", "", "tuning link mass scales")
        .positive()
        .within(0.01, 100.0)
        .each(List)
        .fixed(TUNING),
    int("tune.evaluations", "", "candidates per loop").fixed(TUNING),
    int("tune.seed", "", "tuning seed").fixed(TUNING),
    flag("tune.dbic_friction", "DB-IC friction model").fixed(TUNING),
    // [video]
    text("video.camera", "camera"),
    number("video.lookat_m", "m", "camera look-at point")
        .finite()
        .each(Xyz),
    number("video.distance_m", "m", "camera distance").positive(),
    number("video.azimuth_deg", "°", "camera azimuth").finite(),
    number("video.elevation_deg", "°", "camera elevation")
        .finite()
        .within(-90.0, 90.0),
    text("video.track_body", "tracked body"),
    int("video.width_px", "px", "image width").within(16.0, 8192.0),
    int("video.height_px", "px", "image height").within(16.0, 8192.0),
    number("video.fps", "frames/s", "frame rate")
        .positive()
        .within(0.0, 1000.0),
    number("video.start_s", "s", "first frame").non_negative(),
    number("video.end_s", "s", "last frame"),
    flag("video.contact_points", "contact points"),
    flag("video.contact_forces", "contact forces"),
    flag("video.surface_force", "surface force"),
    flag("video.overlay", "overlay"),
    choice::<kinds::Background>("video.background", "background"),
    text("video.views", "camera views").each(List),
    number("video.closeup_distance_m", "m", "close-up distance").positive(),
    number("video.playback_speed", "", "playback speed")
        .positive()
        .within(0.0, 100.0),
    flag("video.force_plot", "force panel"),
    int("video.plot_height_px", "px", "force panel height"),
    flag("video.labels", "labels"),
    text("video.label", "controller label"),
    text("video.title", "video title"),
];

/// The key of the description that holds `key`: an element's (`tdc.k1[2]`
/// is `tdc.k1`'s), a point's (`waypoints.point[3].p_m` is
/// `waypoints.point[].p_m`'s), a named value's (`world.dish_xy_m.dish_plate`
/// is `world.dish_xy_m`'s).
#[must_use]
pub fn generic_key(key: &str) -> String {
    let mut out = String::with_capacity(key.len());
    let mut chars = key.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '[' {
            // an index: `[]` inside a path, nothing at its end
            for d in chars.by_ref() {
                if d == ']' {
                    break;
                }
            }
            if chars.peek().is_some() {
                out.push_str("[]");
            }
            continue;
        }
        out.push(c);
    }
    out
}

/// The description of a dotted key (with or without an element index).
#[must_use]
pub fn field(key: &str) -> Option<&'static Field> {
    let key = generic_key(key);
    FIELDS
        .iter()
        .find(|f| f.key == key)
        .or_else(|| {
            // a named value inside a table of them
            let (table, _) = key.rsplit_once('.')?;
            FIELDS
                .iter()
                .find(|f| f.key == table && matches!(f.kind, Kind::Named))
        })
        .or_else(|| {
            // anything inside a free table
            let (root, _) = key.split_once('.')?;
            FIELDS
                .iter()
                .find(|f| f.key == root && matches!(f.kind, Kind::Table))
        })
}

/// The display label of a scenario value of `key` (`controller.inner = "tdc_pid"` →
/// `TDC-PID`), or `None` when `key` is no setting or the value is none of its
/// spellings (a user's loop is shown by its own name). Figures that show a
/// swept setting name it through this.
#[must_use]
pub fn label_of(key: &str, value: &str) -> Option<&'static str> {
    field(key).and_then(|f| f.value_label(value))
}

/// The file's top-level keys and sections (`name`, `sim`, `table`, …).
#[must_use]
pub fn sections() -> Vec<&'static str> {
    let mut out: Vec<&str> = Vec::new();
    for f in FIELDS {
        let root = f.key.split(['.', '[']).next().unwrap_or(f.key);
        if !out.contains(&root) {
            out.push(root);
        }
    }
    out
}

impl Field {
    /// The label of a value of this setting (none: not a setting, or not
    /// one of its spellings).
    #[must_use]
    pub fn value_label(&self, value: &str) -> Option<&'static str> {
        match self.kind {
            Kind::Choice { label, .. } => label(value),
            _ => None,
        }
    }

    /// What figures call element `index` of this key (none: the whole key).
    #[must_use]
    pub fn label_of(&self, index: Option<usize>) -> String {
        match (index, self.elements) {
            (Some(i), e) if e != Elements::One => format!("{} {}", self.label, e.name(i)),
            (None, Elements::Rpy) => format!("{} roll, pitch, yaw", self.label),
            _ => self.label.to_string(),
        }
    }

    /// The unit of element `index` (a wrench's forces and torques differ).
    #[must_use]
    pub fn unit_of(&self, index: Option<usize>) -> &'static str {
        match (self.elements, index) {
            (Elements::Wrench, Some(i)) => {
                let (f, t) = self.unit.split_once(", ").unwrap_or((self.unit, self.unit));
                if i < 3 {
                    f
                } else {
                    t
                }
            }
            _ => self.unit,
        }
    }
}

/// What a figure calls a quantity, and its unit: a scenario key (with an
/// element index: `plan.table_position_m[2]` is "planned table position z"
/// in m) or a metric of the contract (`imp_track_rms_m`: "RMS ‖p − p_r‖ in
/// contact" in m). None for a name neither knows (a user's own setting).
#[must_use]
pub fn quantity(name: &str) -> Option<(String, &'static str)> {
    if let Some(f) = crate::contract::figure(name) {
        return Some((f.label.to_string(), f.unit));
    }
    let index = name
        .strip_suffix(']')
        .and_then(|n| n.rsplit_once('['))
        .and_then(|(_, i)| i.parse::<usize>().ok());
    let f = field(name)?;
    Some((f.label_of(index), f.unit_of(index)))
}

/// Why `key` cannot be a sweep axis, if it cannot: not a scenario key (nor
/// one of `user_keys`, the leaf keys of the registered loops' own
/// sections), or a key the description marks as not sweepable.
pub fn sweepable(key: &str, user_keys: &[String]) -> Result<(), String> {
    if user_keys.iter().any(|k| k == key || generic_key(key) == *k) {
        return Ok(());
    }
    let Some(f) = field(key) else {
        return Err("not a scenario key".into());
    };
    if let Sweep::No(why) = f.sweep {
        return Err(why.into());
    }
    if key.ends_with(']') && f.elements == Elements::One {
        return Err(format!("`{}` is not an array", f.key));
    }
    Ok(())
}

/// The values `key` (a description's key, `[]` for every element of an
/// array of tables) holds in `root`, each with its concrete key.
fn values_at<'a>(root: &'a toml::Value, key: &str) -> Vec<(String, &'a toml::Value)> {
    let mut at: Vec<(String, &toml::Value)> = vec![(String::new(), root)];
    for part in key.split('.') {
        let (name, every) = match part.strip_suffix("[]") {
            Some(n) => (n, true),
            None => (part, false),
        };
        let mut next = Vec::new();
        for (path, v) in at {
            let Some(child) = v.get(name) else { continue };
            let path = if path.is_empty() {
                name.to_string()
            } else {
                format!("{path}.{name}")
            };
            match (every, child.as_array()) {
                (true, Some(items)) => next.extend(
                    items
                        .iter()
                        .enumerate()
                        .map(|(i, item)| (format!("{path}[{i}]"), item)),
                ),
                (true, None) => {}
                (false, _) => next.push((path, child)),
            }
        }
        at = next;
    }
    at
}

/// The numbers of one value (itself, or an array's elements), each with its
/// key (`key[i]` for an element of an array of more than one).
fn numbers(key: &str, v: &toml::Value) -> Vec<(String, f64)> {
    let scalar = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    match v.as_array() {
        Some(items) => {
            let many = items.len() > 1;
            items
                .iter()
                .enumerate()
                .filter_map(|(i, x)| {
                    let k = if many {
                        format!("{key}[{i}]")
                    } else {
                        key.to_string()
                    };
                    scalar(x).map(|x| (k, x))
                })
                .collect()
        }
        None => scalar(v)
            .map(|x| (key.to_string(), x))
            .into_iter()
            .collect(),
    }
}

/// One number held against its field's sign rule and range.
fn check_number(f: &Field, key: &str, i: usize, v: f64) -> Result<(), Invalid> {
    match f.sign {
        Sign::Free => {}
        Sign::Finite => rules::finite(key, v)?,
        Sign::Positive => rules::positive(key, v)?,
        Sign::NonNegative => rules::non_negative(key, v)?,
    }
    let (lo, hi, unit) = match f.range {
        Range::None => return Ok(()),
        Range::Within(lo, hi) => (lo, hi, f.unit),
        Range::Wrench(force, torque) => {
            let unit = f.unit_of(Some(i));
            if i < 3 {
                (-force, force, unit)
            } else {
                (-torque, torque, unit)
            }
        }
    };
    crate::limits::within(key, v, lo, hi, unit)
}

/// Every value of `keys` (descriptions' keys) in `root` held against its
/// sign rule and range, in the order of the keys.
fn check_values(root: &toml::Value, keys: &mut dyn Iterator<Item = &Field>) -> Result<(), Invalid> {
    for f in keys {
        if f.sign == Sign::Free && f.range == Range::None {
            continue;
        }
        for (key, v) in values_at(root, f.key) {
            let named: Vec<(String, &toml::Value)> = match (f.kind, v.as_table()) {
                (Kind::Named, Some(t)) => {
                    t.iter().map(|(n, x)| (format!("{key}.{n}"), x)).collect()
                }
                _ => vec![(key, v)],
            };
            for (key, v) in named {
                for (i, (k, x)) in numbers(&key, v).into_iter().enumerate() {
                    check_number(f, &k, i, x)?;
                }
            }
        }
    }
    Ok(())
}

/// The scenario as the values its description checks (the defaults filled in).
fn as_value(r: &RawScenario) -> Result<toml::Value, Invalid> {
    toml::Value::try_from(r).map_err(|e| (String::new(), format!("cannot be checked: {e}")))
}

/// Every count of a scenario (an integer key with a range: it sizes a
/// buffer or a loop, e.g. `excitation.lines`) within its range, so that
/// an absurd one is refused naming its key before anything sized by it is
/// built. Counts whose bound is a rule between keys are bounded elsewhere:
/// `[sweep]` seeds, samples and steps ([`crate::limits::MAX_SWEEP_RUNS`]),
/// `[tune]` evaluations (its section's rules).
///
/// # Errors
/// `(key, message)` of the first count out of its range.
pub fn check_counts(r: &RawScenario) -> Result<(), Invalid> {
    check_values(
        &as_value(r)?,
        &mut FIELDS
            .iter()
            .filter(|f| matches!(f.kind, Kind::Integer) && f.range != Range::None),
    )
}

/// Every number of a scenario held against its description's sign rule and
/// physical range ([`FIELDS`]), in the table's order; the key names the
/// element of an array (`tdc.k1[2]`) and the point of a list of them
/// (`waypoints.point[1].p_m[0]`).
///
/// # Errors
/// `(key, message)` of the first value out of its rule.
pub fn check_fields(r: &RawScenario) -> Result<(), Invalid> {
    check_values(&as_value(r)?, &mut FIELDS.iter())
}

/// [`check_fields`] for the named keys only (in their order).
///
/// # Errors
/// As [`check_fields`].
pub fn check_keys(r: &RawScenario, keys: &[&str]) -> Result<(), Invalid> {
    let root = as_value(r)?;
    check_values(&root, &mut keys.iter().filter_map(|k| field(k)))
}

#[cfg(test)]
mod tests;

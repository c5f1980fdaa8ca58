//! implab's scenario files: the schema, its validation and limits, the
//! setting names, and the plans a task becomes.
//!
//! The modules follow a file's way in:
//!
//! 1. [`sections`] are the file's sections as written (strict serde types,
//!    units in every key) and [`raw::RawScenario`] the whole file; [`kinds`]
//!    the names of its settings;
//! 2. [`spec`] are the typed views a run is built from (the chosen task,
//!    environment, inner and outer loop with their sections);
//! 3. [`schema`] describes every key once (unit, range, sign, label,
//!    sweepable); [`validate`] checks every value against it ([`rules`],
//!    [`limits`]: timing, cost), [`expect`] the `[expect]` bounds on the
//!    figures of the metrics [`contract`]; [`registry`] holds the user's
//!    own loops a scenario may name, with their settings sections;
//! 4. [`document::Scenario`] is a validated file with its resolved model
//!    files ([`load`]: reading, [`include`]d overlays and a robot
//!    description merged in; [`cases`]:
//!    its named variants, set through [`overrides`]);
//! 5. [`plan`] turns a task into the desired motion, and
//!    [`plan::excitation`] an `[excitation]` into the virtual hand's force.
//!
//! Every error names the file, the line and the dotted key ([`error`],
//! [`text`]); numbers in messages have bounded length ([`number`]).

pub mod case_keys;
pub mod cases;
pub mod contract;
pub mod deserialize;
pub mod document;
pub mod error;
pub mod expect;
pub mod include;
pub mod kinds;
pub mod limits;
pub mod load;
pub mod number;
pub mod overrides;
pub mod plan;
pub mod raw;
pub mod registry;
pub mod rules;
pub mod schema;
pub mod sections;
pub mod settings;
pub mod spec;
pub mod text;
pub mod tuned;
pub mod validate;
pub mod windows;

pub use deserialize::deserialize_doc;
pub use document::{check_doc, check_doc_with, Scenario};
pub use error::{key_error, Invalid, ScenarioError};
pub use kinds::{
    Background, CircleContact, Design, EnvironmentKind, FrictionModel, InnerLoopChoice,
    InnerLoopKind, LoopChoice, OuterLoopChoice, OuterLoopKind, Quantisation, SensorMode,
    SensorPreset, Signal, TaskKind, TranslationAxis, WaypointFrame,
};
pub use number::num;
pub use raw::RawScenario;
pub use registry::{LoopSettings, Registry, Role, SettingsSection, UserLoop};
pub use sections::*;
pub use spec::{EnvironmentSpec, InnerLoopSpec, OuterLoopSpec, TaskSpec};

//! The simulation side of implab: MuJoCo scenes of any arm in its environment
//! (a table with dinnerware, the compliant ring of paper 001's SCARA, free
//! space), the emulated AIDIN AFT200 force/torque sensor, and the plant
//! stepped at the control period.
//!
//! Data flow of one tick: [`Plant::observe`] (the [`encoder::Encoders`] + [`ft::Aft200`]
//! reading) → controller (in `implab-control`, which never sees MuJoCo) →
//! [`Plant::actuate`] (torques held over the period). [`Plant::truth`] is the
//! ground truth for metrics only.

pub mod elastic;
pub mod encoder;
pub mod error;
pub mod ft;
pub mod plant;
pub mod ring;
pub mod rng;
pub mod scene;
pub mod sleep;
pub mod surface;
pub mod truth;

pub use elastic::JointElasticity;
pub use encoder::{EncoderConfig, EncoderConfigError, EncoderReading, Encoders, VelocityEstimate};
pub use ft::{f_int_at_point, Aft200, Aft200Config, FtReading, Wrench};
pub use plant::{
    substeps, ContactState, HandForce, Observation, Plant, StepProfile, Truth, WrenchSource,
};
pub use ring::RingSurface;
pub use scene::{
    EnvKind, EnvScene, EnvSpec, GeomRole, RobotNames, Scene, TableIds, TablePose, TableSpec,
    MAX_JOINTS, MIN_JOINTS,
};
pub use sleep::{prepare_robot_only, robot_only_model, SleepParams, SleepStats};
pub use surface::{PatchForce, PointForce, Surface, SurfaceParams, PATCH_CELLS};
pub use truth::RobotTruth;

pub use error::SimError;

// the unit tests read the M1013's names as the integration tests do
#[cfg(test)]
extern crate self as implab_sim;
#[cfg(test)]
#[path = "../tests/common/mod.rs"]
pub(crate) mod test_robot;

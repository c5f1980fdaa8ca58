//! implab: a testbed for robot force and impedance control on MuJoCo.
//!
//! This crate is the front door: it re-exports the workspace's crates along
//! the data path of a run, and a [`prelude`] with what a user's own
//! controller needs.
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`scenario`] | `implab-scenario` | scenario files: schema, validation, limits, task plans |
//! | [`run`], [`metrics`], [`frf`], [`record`], [`check`], [`cases`], [`zwidth`], [`output`] | `implab-core` | the run loop, its record, the metrics contract, the rendered impedance |
//! | [`sweep`] | `implab-sweep` | sweeps, shards, merges |
//! | [`control`] | `implab-control` | the controllers, free of any simulator |
//! | [`sim`], [`mujoco`] | `implab-sim`, `implab-mujoco` | the plant: MuJoCo, the AFT200, the environment |
//! | `plot` (feature `plot`) | `implab-plot` | figures |
//! | `video` (feature `video`) | `implab-video` | films and stills |
//! | `io` (feature `io`) | `implab-io` | Parquet tables beside the CSV, MCAP recordings |
//! | `cli` (feature `cli`, default) | `implab-cli` | the command line, reusable from a user's `main` |
//! | `tune` (feature `cli`) | `implab-tune` | one stated tuning procedure for every inner loop |
//! | `testing` (feature `testing`) | | test helpers for a user's loops (no allocation per tick) |
//!
//! A controller crate that needs neither the command line, nor plots, nor
//! rendering depends on `implab` with `default-features = false`.

pub use implab_control as control;
pub use implab_core::{
    cases, check, frf, metrics, output, provenance, record, robot, run, zwidth, BoxError, BuildInfo,
};
pub use implab_mujoco as mujoco;
pub use implab_scenario as scenario;
pub use implab_scenario::{kinds, limits};
pub use implab_sim as sim;
pub use implab_sweep as sweep;
/// nalgebra, the linear algebra every controller API speaks.
pub use nalgebra as na;

// `BUILD`: this build's version, git revision and dirty flag (build.rs)
include!(concat!(env!("OUT_DIR"), "/build_info.rs"));

/// The command line (`implab-cli`), reusable from a user's `main`:
/// [`cli::main`] and [`cli::main_with`] are implab-cli's, with this build's
/// code version ([`BUILD`]) in `implab --version` and in every output.
#[cfg(feature = "cli")]
pub mod cli {
    pub use implab_cli::*;

    /// `implab` with the scenario's own controllers (see [`implab_cli::main`]),
    /// recording this build's code version.
    #[must_use]
    pub fn main() -> std::process::ExitCode {
        implab_cli::main_built(crate::BUILD, crate::run::Builtin, crate::run::Builtin)
    }

    /// `implab` with a user's inner loop, outer loop or both (see
    /// [`implab_cli::main_with`]), recording this build's code version.
    #[must_use]
    pub fn main_with<I, O>(inner: I, outer: O) -> std::process::ExitCode
    where
        I: crate::run::InnerLoopFactory + Clone + Send + Sync,
        O: crate::run::OuterLoopFactory + Clone + Send + Sync,
    {
        implab_cli::main_built(crate::BUILD, inner, outer)
    }
}
#[cfg(feature = "cli")]
pub use implab_cli::bench;
#[cfg(feature = "io")]
pub use implab_io as io;
#[cfg(feature = "plot")]
pub use implab_plot as plot;
#[cfg(feature = "cli")]
pub use implab_tune as tune;
#[cfg(feature = "video")]
pub use implab_video as video;
/// serde, for a user loop's settings type (`#[derive(serde::Deserialize,
/// serde::Serialize)]` with `#[serde(crate = "implab::serde")]` needs no
/// dependency of its own).
pub use serde;

#[cfg(feature = "testing")]
pub mod testing;

/// What a user's own inner loop ([`run::run_with_inner_loop`]) or outer loop
/// ([`run::run_with_outer_loop`]) implements and works with.
pub use implab_control::{
    pose_err, rot_err, CartesianState, Chain, InnerLoop, InnerOutput, JointMeasurement,
    NominalModel, OuterInput, OuterLoop, TaskRow, TaskRows, TaskTarget,
};

/// Everything a user's controller crate usually needs, in one `use`.
pub mod prelude {
    pub use crate::na::{self, Isometry3, SMatrix, SVector, Vector3, Vector6};
    pub use crate::run::{
        Builtin, ControllerContext, InnerLoopFactory, OuterLoopFactory, RunError, RunResult,
    };
    pub use crate::scenario::{LoopSettings, Scenario, SettingsSection};
    pub use crate::{
        pose_err, rot_err, CartesianState, Chain, InnerLoop, InnerOutput, JointMeasurement,
        NominalModel, OuterInput, OuterLoop, TaskRow, TaskRows, TaskTarget,
    };
}

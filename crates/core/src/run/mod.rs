//! One run of a scenario: build the world, close the 1 kHz loop, record.
//!
//! The controller (an outer impedance loop and an inner loop, from
//! `implab-control`) sees only the encoder positions and velocities, its own
//! past commands and the sensor reading; the ground truth of the plant goes
//! to the trace for metrics and logs.
//!
//! - [`world`]: the scene with the scenario's environment and robot truth;
//! - [`plan`]: the task's plan from the start pose, checked for reach;
//! - [`controllers`]: the built-in loops and the factories of a user's own;
//! - [`tick`]: the loop itself (build, tick, finish);
//! - [`entry`]: the ways into a run; [`outputs`]: its output folder.

mod build;
pub mod controllers;
mod dispatch;
pub mod entry;
pub mod error;
pub mod observer;
pub mod outputs;
pub mod plan;
mod recording;
pub mod result;
pub mod tick;
pub mod world;

pub use controllers::{
    loop_names, nominal_inertia, registry, user_loops, Builtin, ControllerContext,
    InnerLoopFactory, OuterLoopFactory,
};
pub use entry::{
    run, run_in, run_in_with, run_in_with_loops, run_observed, run_with_inner_loop, run_with_loops,
    run_with_outer_loop,
};
pub use error::RunError;
pub use observer::{Film, FilmMaker, TickObserver};
pub use outputs::{
    name_loops, output_files, rerunnable_doc, write_frf, write_frf_as, write_outputs,
    write_outputs_as, RunFigures, OUTPUT_FILES, PLOT_ROWS,
};
pub use plan::duration_s;
pub use recording::metrics_config;
pub use result::{LoopProfile, RunOptions, RunResult};
pub use world::World;

//! implab: a testbed for robot force and impedance control on MuJoCo 2.2.
//!
//! A scenario file ([`scenario`]) describes the world (an arm, named by its
//! `[robot]` section, at a table with dinnerware), the plan and the controller; [`run`] closes the 1 kHz
//! loop between the simulated plant (`implab-sim`) and the controller
//! (`implab-control`) and records a [`trace::Trace`]; [`metrics`] turns it
//! into the impedance-accuracy figures of the metrics contract; [`record`]
//! and [`plot`] write CSV and PNG.

pub mod bench;
pub mod cases;
pub mod check;
pub mod excitation;
pub mod frf;
pub mod kinds;
pub mod limits;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod plot_bode;
pub mod plot_sweep;
pub mod plot_zwidth;
pub mod record;
pub mod run;
pub mod scara;
pub mod scenario;
pub mod sweep;
pub mod tdc_margin;
pub mod trace;
pub mod trace_csv;
pub mod trajectory;
pub mod video;
pub mod zwidth;

/// Any error, boxed: what a writer of [`output::write_with`], a user's
/// [`run::TickObserver`] or inner-loop factory may fail with, kept as the cause.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// What a user's own inner loop implements and works with ([`run::run_with_inner_loop`]).
pub use implab_control::{
    pose_err, Chain, InnerLoop, InnerOutput, JointMeasurement, NominalModel, TaskRow, TaskRows,
    TaskTarget,
};

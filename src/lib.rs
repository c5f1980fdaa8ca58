//! implab: a testbed for robot force and impedance control on MuJoCo 2.2.
//!
//! The modules follow the data path of a run:
//!
//! 1. [`scenario`] reads and validates a scenario file (the world: an arm named by its
//!    `[robot]` section in its environment; the task; the controller), with the
//!    setting names of [`kinds`] and the bounds of [`limits`];
//! 2. [`task`] is the plan the task becomes (press and wipe, press and hold, a circle
//!    with a force step, waypoints) with its task frame, and
//!    [`frequency::excitation`] the optional known force of a virtual hand;
//! 3. [`run`] closes the loop between the simulated plant (`implab-sim`: the arm in
//!    its environment, a table, a ring or free space) and the controller
//!    (`implab-control`) at the control period ([`cases`]: a scenario's named
//!    variants side by side; [`video`]: films and stills of a run);
//! 4. [`record`] keeps what the loop records, the [`record::Trace`], and writes and reads
//!    it as `trace.csv`;
//! 5. [`metrics`] turns it into the figures of the metrics contract, [`frequency::frf`]
//!    into the rendered impedance over frequency, and [`check`] holds them against a
//!    scenario's `[expect]` bounds;
//! 6. [`sweep`] runs a grid of scenarios into one `summary.csv` (on one machine or in
//!    shards), and [`zwidth`] classifies its runs as stable and passive;
//! 7. [`plot`] draws a run's and a sweep's figures, PNG or SVG;
//!
//! and every file goes through [`output`]'s atomic writes. [`bench`](mod@bench) measures the loop.

pub mod bench;
pub mod cases;
pub mod check;
pub mod frequency;
pub mod kinds;
pub mod limits;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod record;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod task;
pub mod video;
pub mod zwidth;

/// Any error, boxed: what a writer of [`output::write_with`], a user's
/// [`run::TickObserver`] or loop factory may fail with, kept as the cause.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// What a user's own inner loop ([`run::run_with_inner_loop`]) or outer loop
/// ([`run::run_with_outer_loop`]) implements and works with.
pub use implab_control::{
    pose_err, CartesianState, Chain, InnerLoop, InnerOutput, JointMeasurement, NominalModel,
    OuterInput, OuterLoop, TaskRow, TaskRows, TaskTarget,
};

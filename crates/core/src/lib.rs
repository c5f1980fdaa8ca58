//! implab's run, along the data path of one scenario (validated by
//! `implab-scenario`):
//!
//! 1. [`run`] closes the loop between the simulated plant (`implab-sim`: the
//!    arm in its environment, a table, a ring or free space) and the
//!    controller (`implab-control`) at the control period;
//! 2. [`record`] keeps what the loop records, the [`record::Trace`], and
//!    writes and reads it as `trace.csv`;
//! 3. [`metrics`] turns it into the figures of the metrics contract, [`frf`]
//!    into the rendered impedance over frequency, and [`check`] holds them
//!    against a scenario's `[expect]` bounds;
//! 4. [`cases`] compares a scenario's named variants, [`zwidth`] classifies a
//!    run as stable and passive;
//!
//! and every file goes through [`output`]'s atomic writes.

pub mod cases;
pub mod check;
pub mod frf;
pub mod metrics;
pub mod output;
pub mod provenance;
pub mod record;
pub mod robot;
pub mod run;
pub mod stale;
pub mod tables;
pub mod zwidth;

pub use provenance::BuildInfo;

/// Any error, boxed: what a writer of [`output::write_with`], a user's
/// [`run::TickObserver`] or loop factory may fail with, kept as the cause.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

//! Where else a run's record goes while the loop runs: a [`TraceSink`] gets
//! every tick as it is recorded, beside (or instead of) the streamed
//! `trace.csv` — a Parquet trace, an MCAP recording (implab-io) — so that
//! what it writes is as flat in memory as the CSV.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use implab_scenario::Scenario;

use super::Trace;
use crate::BoxError;

/// Takes a run's ticks one by one, as the loop records them.
pub trait TraceSink {
    /// Tick `k` of `trace` was just recorded (a bounded run's trace holds
    /// that one tick, so `k` is 0 there).
    ///
    /// # Errors
    /// Any error stops the run ([`crate::run::RunError::Sink`]).
    fn push(&mut self, trace: &Trace, k: usize) -> Result<(), BoxError>;

    /// The run ended: writes what is left and puts the file in place.
    ///
    /// # Errors
    /// The file cannot be completed or renamed.
    fn finish(self: Box<Self>) -> Result<(), BoxError>;
}

/// Starts one run's [`TraceSink`] writing to a path.
pub trait TraceSinkMaker: Send + Sync {
    /// The sink of one run of `sc` writing `path` (which appears, complete,
    /// only when the sink finishes).
    ///
    /// # Errors
    /// The file cannot be created.
    fn start(&self, sc: &Scenario, path: &Path) -> Result<Box<dyn TraceSink>, BoxError>;
}

/// A sink to start for a run, and the file it writes
/// ([`crate::run::RunOptions::sinks`]).
#[derive(Clone)]
pub struct SinkTo {
    /// What starts the sink.
    pub maker: Arc<dyn TraceSinkMaker>,
    /// The file it writes.
    pub path: PathBuf,
}

impl SinkTo {
    /// A sink of `maker` into `path`.
    #[must_use]
    pub fn new(maker: Arc<dyn TraceSinkMaker>, path: PathBuf) -> Self {
        SinkTo { maker, path }
    }
}

impl std::fmt::Debug for SinkTo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SinkTo")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

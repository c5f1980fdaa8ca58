//! What a run produced, and how it is carried out beyond its scenario.

use std::path::PathBuf;

use implab_sim::{SleepParams, SleepStats, StepProfile};

use crate::metrics::{Metrics, MetricsConfig};
use crate::record::Trace;

/// Everything a run produced.
#[derive(Debug)]
pub struct RunResult {
    /// The recorded time series.
    pub trace: Trace,
    /// The per-run figures.
    pub metrics: Metrics,
    /// Wall time of each controller update, µs.
    pub tick_times_us: Vec<f64>,
    /// Divergence time and reason, if the run diverged.
    pub divergence: Option<(f64, String)>,
    /// Wall time of the whole simulation loop, s.
    pub wall_s: f64,
    /// The target impedance and phases the metrics were computed with.
    pub metrics_config: MetricsConfig,
    /// How much the dinnerware slept (None: `[sim] sleep = false`).
    pub sleep: Option<SleepStats>,
    /// Where the time went (with [`RunOptions::profile`]).
    pub profile: Option<LoopProfile>,
    /// The trace CSV written while the run went (with [`RunOptions::trace_csv`]).
    pub trace_csv: Option<PathBuf>,
    /// The rendered impedance over frequency, for a run with `[excitation]`.
    pub frf: Option<crate::frf::Frf>,
    /// Control ticks run (also with [`RunOptions::bounded`], whose trace is empty).
    pub ticks: usize,
    /// Simulation time of the last tick, s (0 without a tick).
    pub end_s: f64,
    /// The files of [`RunOptions::sinks`], written and in place.
    pub streamed: Vec<PathBuf>,
    /// The code that ran it ([`RunOptions::code_version`]), recorded in its outputs.
    pub code_version: String,
}

/// How a run is carried out, beyond its scenario.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stream the trace CSV to this file as the run goes (through
    /// `<file>.partial`, renamed at the end).
    pub trace_csv: Option<PathBuf>,
    /// Time every part of the loop ([`LoopProfile`]); MuJoCo's own phases
    /// need [`implab_mujoco::profile::enable`] as well.
    pub profile: bool,
    /// Memory that does not grow with the run's duration: no trace and no
    /// tick times kept ([`RunResult::trace`] and [`RunResult::tick_times_us`]
    /// stay empty); the metrics fold tick by tick
    /// ([`crate::metrics::streaming`], the same figures bit for bit), the
    /// frequency response keeps only its excitation window, and the plots of
    /// [`write_outputs`] read the streamed CSV back, decimated.
    pub bounded: bool,
    /// How dishes sleep when `[sim] sleep` is on.
    pub sleep: SleepParams,
    /// Where else every tick goes as it is recorded (a Parquet trace, an
    /// MCAP recording), each file complete only when the run ends.
    pub sinks: Vec<crate::record::SinkTo>,
    /// The code version to record in the outputs
    /// ([`crate::BuildInfo::code_version`]; empty: `unknown`).
    pub code_version: String,
}

/// Where the wall time of a run's loop went, µs summed over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoopProfile {
    /// Control ticks.
    pub ticks: u64,
    /// The plant: MuJoCo (with collision and constraint phases) and the
    /// plant's own work (surface law, sensor emulation, contacts, sleep test).
    pub plant: StepProfile,
    /// The controller update.
    pub controller_us: f64,
    /// Ground truth, the trace and the streamed CSV.
    pub recording_us: f64,
    /// The whole loop.
    pub wall_us: f64,
}

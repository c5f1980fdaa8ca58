//! implab's outputs in the formats other tools read beside its CSV:
//!
//! - [`parquet`]: the run's trace, metrics and frequency response and a
//!   sweep's summary as Parquet files, typed, with each column's unit in its
//!   field metadata and the scenario and code version in the file's
//!   key-value metadata, written as the run goes in bounded memory and put in
//!   place atomically; [`Parquet`] plugs them into the run and the sweep
//!   ([`implab_core::tables::TableFormat`]);
//! - [`mcap`]: a run as one MCAP recording (`run.mcap`) that Foxglove and
//!   PlotJuggler open as it is: the wrenches, the tool pose and reference, the
//!   joints, the normal force and the film's frames on named topics with
//!   JSON schemas, in simulated time.
//!
//! The CSV stays the contract: every Parquet column is its CSV column, under
//! the same name, with the same value (the trace's CSV prints its numbers
//! rounded, the Parquet trace keeps them whole: printed the CSV's way, each
//! gives the CSV's text).

pub mod mcap;
pub mod parquet;
pub mod units;

pub use parquet::{Parquet, ParquetError};

/// The code version set by [`set_code_version`].
static CODE_VERSION: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Names the code version every file written from now on records (the
/// command line's `implab_core::BuildInfo::code_version`, the one its
/// CSV, JSON and manifests record); the first call wins.
pub fn set_code_version(code: &str) {
    if !code.is_empty() {
        let _ = CODE_VERSION.set(code.to_owned());
    }
}

/// The version of the code that writes a file: the one set by
/// [`set_code_version`], else `0.1.0+unknown`
/// ([`implab_core::BuildInfo::UNKNOWN`]: a library build knows no revision).
#[must_use]
pub fn code_version() -> String {
    CODE_VERSION
        .get()
        .cloned()
        .unwrap_or_else(|| implab_core::BuildInfo::UNKNOWN.code_version())
}

//! `--format csv|parquet|both`: the formats of a run's and a sweep's tables,
//! and `--mcap`'s recording.

use std::sync::Arc;

use implab_core::tables::Tables;

/// The formats of the tables (`trace`, `metrics`, `frf`, a sweep's `summary`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// CSV only (`trace.csv`, `metrics.csv`, …): the contract.
    #[default]
    Csv,
    /// Parquet only (`trace.parquet`, `metrics.parquet`, …).
    Parquet,
    /// Both, the same columns and values in each.
    Both,
}

impl Format {
    /// The tables this format writes; Parquet is read where a CSV is
    /// missing whatever the format.
    #[must_use]
    pub fn tables(self) -> Tables {
        Tables::new(
            self != Format::Parquet,
            Some(Arc::new(implab_io::Parquet)),
            self != Format::Csv,
        )
    }
}

//! The tables a folder holds, in CSV or (feature `parquet`) in Parquet:
//! `implab plot` draws from either, the CSV where both are there.

use std::path::{Path, PathBuf};

use implab_core::record::Trace;

use super::PlotSweepError;

/// The table `stem` (`summary`, `trace`, `frf`) of `dir`: its CSV, else
/// (feature `parquet`) its Parquet file, if one is there.
#[must_use]
pub fn table_file(dir: &Path, stem: &str) -> Option<PathBuf> {
    let csv = dir.join(format!("{stem}.csv"));
    if csv.is_file() {
        return Some(csv);
    }
    let pq = dir.join(format!("{stem}.parquet"));
    (cfg!(feature = "parquet") && pq.is_file()).then_some(pq)
}

/// Whether `path` is a Parquet file (by its name).
fn is_parquet(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "parquet")
}

/// A summary's text as its CSV holds it (a Parquet summary rendered cell for
/// cell as its CSV).
pub(super) fn summary_text(path: &Path) -> Result<String, PlotSweepError> {
    if is_parquet(path) {
        return parquet_text(path);
    }
    std::fs::read_to_string(path).map_err(|source| PlotSweepError::Io {
        path: path.to_owned(),
        source,
    })
}

#[cfg(feature = "parquet")]
fn parquet_text(path: &Path) -> Result<String, PlotSweepError> {
    implab_io::parquet::table::table_csv_text(path).map_err(|e| PlotSweepError::Format {
        path: path.to_owned(),
        msg: e.to_string(),
    })
}

#[cfg(not(feature = "parquet"))]
fn parquet_text(path: &Path) -> Result<String, PlotSweepError> {
    Err(PlotSweepError::Format {
        path: path.to_owned(),
        msg: "Parquet needs implab-plot's `parquet` feature".into(),
    })
}

/// A run's whole trace from its `trace.csv` or `trace.parquet`.
pub(super) fn read_trace(path: &Path) -> Result<Trace, PlotSweepError> {
    if !is_parquet(path) {
        return Ok(implab_core::record::read_csv_file(path)?);
    }
    #[cfg(feature = "parquet")]
    {
        implab_io::parquet::read_trace(path).map_err(|e| PlotSweepError::Format {
            path: path.to_owned(),
            msg: e.to_string(),
        })
    }
    #[cfg(not(feature = "parquet"))]
    Err(PlotSweepError::Format {
        path: path.to_owned(),
        msg: "Parquet needs implab-plot's `parquet` feature".into(),
    })
}

/// A run's frequency response from its `frf.csv` or `frf.parquet`.
pub(super) fn read_frf(path: &Path) -> Result<Vec<implab_core::frf::CsvRow>, PlotSweepError> {
    let format = |msg: String| PlotSweepError::Format {
        path: path.to_owned(),
        msg,
    };
    if !is_parquet(path) {
        return implab_core::frf::read_csv(path).map_err(format);
    }
    #[cfg(feature = "parquet")]
    {
        let rows = implab_io::parquet::read_frf(path).map_err(|e| format(e.to_string()))?;
        Ok(rows
            .iter()
            .map(implab_core::frf::CsvRow::from_values)
            .collect())
    }
    #[cfg(not(feature = "parquet"))]
    Err(format(
        "Parquet needs implab-plot's `parquet` feature".into(),
    ))
}

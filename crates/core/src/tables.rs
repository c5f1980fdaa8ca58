//! The formats a run's and a sweep's tables are written in: CSV (the
//! contract, written by this crate) and, plugged in from outside, another
//! one beside it or instead of it (implab-io's Parquet), so that a user of the
//! run loop alone compiles no columnar library.
//!
//! [`Tables`] says which: CSV, the other format, or both. The other format's
//! files hold the CSV's columns, under the same names, with the same values
//! (bit for bit where the CSV prints shortest round-trip digits).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use implab_scenario::Scenario;

use crate::frf::Frf;
use crate::metrics::Metrics;
use crate::record::{Trace, TraceSinkMaker};
use crate::BoxError;

/// A table given row by row as CSV text cells, which can be read more than
/// once (a writer that types its columns from their cells reads it twice).
pub trait Rows {
    /// The column names.
    fn header(&self) -> &[String];

    /// Calls `row` with every row in order, its cells as the CSV holds them.
    ///
    /// # Errors
    /// The rows cannot be read, or `row`'s error.
    fn each(&self, row: &mut dyn FnMut(&[&str]) -> Result<(), BoxError>) -> Result<(), BoxError>;

    /// The columns of integers (a sweep's `seed`); every other numeric
    /// column is of floats, whatever its cells, so that a table's types do
    /// not change with its values.
    fn integer_columns(&self) -> &[&str] {
        &[]
    }
}

/// A table format beside CSV: what writes and reads a run's trace, metrics
/// and frequency response and a sweep's summary in it.
pub trait TableFormat: TraceSinkMaker {
    /// The extension of its files, without the dot (`parquet`).
    fn extension(&self) -> &'static str;

    /// Reads a trace file of this format back, keeping every `stride`-th row
    /// (at most about `max_rows`), in memory bounded by `max_rows`; the trace
    /// and the stride.
    ///
    /// # Errors
    /// The file cannot be read or is not a trace.
    fn read_trace_decimated(
        &self,
        path: &Path,
        max_rows: usize,
    ) -> Result<(Trace, usize), BoxError>;

    /// Writes a run's figures (the columns of `metrics.csv`).
    ///
    /// # Errors
    /// The file cannot be written.
    fn write_metrics(&self, sc: &Scenario, metrics: &Metrics, path: &Path) -> Result<(), BoxError>;

    /// Writes a run's frequency response (the columns of `frf.csv`).
    ///
    /// # Errors
    /// The file cannot be written.
    fn write_frf(&self, sc: &Scenario, frf: &Frf, path: &Path) -> Result<(), BoxError>;

    /// Writes a table of text cells (a sweep's summary) with typed columns:
    /// a column whose every cell reads back as the same text as a float (an
    /// integer, for [`Rows::integer_columns`]) or a boolean is stored as
    /// one, else as text; `meta` goes into the file's key-value metadata.
    ///
    /// # Errors
    /// The rows cannot be read or the file written.
    fn write_table(
        &self,
        path: &Path,
        rows: &dyn Rows,
        meta: &[(String, String)],
    ) -> Result<(), BoxError>;

    /// Reads a table written by [`TableFormat::write_table`] back, calling
    /// `row` with each row's cells as the CSV holds them, a batch of rows in
    /// memory at a time; the header.
    ///
    /// # Errors
    /// The file cannot be read, or `row`'s error.
    fn read_table(
        &self,
        path: &Path,
        row: &mut dyn FnMut(&[String]) -> Result<(), BoxError>,
    ) -> Result<Vec<String>, BoxError>;
}

/// The formats tables are written in: CSV, another [`TableFormat`], or both;
/// and the other format known for reading (a folder written in it alone).
#[derive(Clone)]
pub struct Tables {
    /// Write the CSV tables.
    pub csv: bool,
    /// The other format: its files are read where the CSV is missing.
    pub other: Option<Arc<dyn TableFormat>>,
    /// Write the other format's tables too.
    pub write_other: bool,
}

impl Default for Tables {
    /// CSV only.
    fn default() -> Self {
        Tables {
            csv: true,
            other: None,
            write_other: false,
        }
    }
}

impl std::fmt::Debug for Tables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tables")
            .field("csv", &self.csv)
            .field("other", &self.other.as_ref().map(|o| o.extension()))
            .field("write_other", &self.write_other)
            .finish()
    }
}

impl Tables {
    /// CSV (`csv`), `other` (`write_other`) or both; `other` read where the
    /// CSV is missing either way. At least one format is written: with
    /// neither, CSV.
    #[must_use]
    pub fn new(csv: bool, other: Option<Arc<dyn TableFormat>>, write_other: bool) -> Self {
        let write_other = write_other && other.is_some();
        Tables {
            csv: csv || !write_other,
            other,
            write_other,
        }
    }

    /// The other format, where its tables are written.
    #[must_use]
    pub fn writes_other(&self) -> Option<&Arc<dyn TableFormat>> {
        self.other.as_ref().filter(|_| self.write_other)
    }

    /// The file name of table `stem` (`trace`, `metrics`, `frf`, `summary`)
    /// in the other format, where it is written.
    #[must_use]
    pub fn other_name(&self, stem: &str) -> Option<String> {
        self.writes_other()
            .map(|o| format!("{stem}.{}", o.extension()))
    }

    /// The file names of table `stem` this selection writes.
    #[must_use]
    pub fn names(&self, stem: &str) -> Vec<String> {
        let mut v = Vec::new();
        if self.csv {
            v.push(format!("{stem}.csv"));
        }
        v.extend(self.other_name(stem));
        v
    }

    /// The file of table `stem` in folder `dir` to read: its CSV where there
    /// is one, else the other format's (none: neither is there).
    #[must_use]
    pub fn find(&self, dir: &Path, stem: &str) -> Option<PathBuf> {
        let csv = dir.join(format!("{stem}.csv"));
        if csv.is_file() {
            return Some(csv);
        }
        let o = self.other.as_ref()?;
        Some(dir.join(format!("{stem}.{}", o.extension()))).filter(|p| p.is_file())
    }

    /// The format of table file `path`: the other format when its extension
    /// is that format's (none: CSV).
    #[must_use]
    pub fn format_of(&self, path: &Path) -> Option<&Arc<dyn TableFormat>> {
        self.other
            .as_ref()
            .filter(|o| path.extension().is_some_and(|e| e == o.extension()))
    }

    /// The trace file this selection writes into run folder `dir` to read
    /// back: `trace.csv` where CSV is written, else the other format's.
    #[must_use]
    pub fn trace_file(&self, dir: &Path) -> PathBuf {
        match (self.writes_other(), self.csv) {
            (Some(o), false) => dir.join(format!("trace.{}", o.extension())),
            _ => dir.join("trace.csv"),
        }
    }

    /// Reads trace file `path` back (CSV or the other format, by its
    /// extension), decimated to about `max_rows` rows
    /// ([`crate::record::read_csv_file_decimated`] for CSV).
    ///
    /// # Errors
    /// The file cannot be read.
    pub fn read_trace_decimated(
        &self,
        path: &Path,
        max_rows: usize,
    ) -> Result<(Trace, usize), BoxError> {
        match self.format_of(path) {
            Some(o) => o.read_trace_decimated(path, max_rows),
            None => Ok(crate::record::read_csv_file_decimated(path, max_rows)?),
        }
    }

    /// Reads table file `path` (CSV or the other format, by its extension)
    /// row by row as CSV text cells, calling `row` with each; the header.
    ///
    /// # Errors
    /// The file cannot be read, or `row`'s error.
    pub fn read_rows(
        &self,
        path: &Path,
        row: &mut dyn FnMut(&[String]) -> Result<(), BoxError>,
    ) -> Result<Vec<String>, BoxError> {
        if let Some(o) = self.format_of(path) {
            return o.read_table(path, row);
        }
        let mut rdr = csv::Reader::from_path(path)?;
        let header: Vec<String> = rdr.headers()?.iter().map(String::from).collect();
        let mut cells = Vec::new();
        for rec in rdr.records() {
            let rec = rec?;
            cells.clear();
            cells.extend(rec.iter().map(String::from));
            row(&cells)?;
        }
        Ok(header)
    }
}

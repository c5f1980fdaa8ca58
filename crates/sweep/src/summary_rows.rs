//! A sweep's summary rows as a [`Rows`] table, for a format beside the CSV
//! ([`implab_core::tables::TableFormat::write_table`]): read from the
//! partial file line by line (a finished sweep), or from lines held in
//! memory (a merge).

use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

use implab_core::output::OutputError;
use implab_core::tables::Rows;
use implab_core::BoxError;
use implab_scenario::Scenario;

use super::Line;

/// The key-value metadata of a sweep's summary: which table, the scenario's
/// text and file (the format adds the code's version).
#[must_use]
pub(crate) fn metadata(sc: &Scenario) -> Vec<(String, String)> {
    vec![
        ("implab.table".into(), "summary".into()),
        ("implab.scenario".into(), sc.text.clone()),
        ("implab.scenario_file".into(), sc.path.display().to_string()),
    ]
}

/// Calls `row` with the first `n` cells of the CSV line `line`.
fn each_cell(
    line: &[u8],
    n: usize,
    row: &mut dyn FnMut(&[&str]) -> Result<(), BoxError>,
) -> Result<(), BoxError> {
    let rec = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line)
        .records()
        .next()
        .transpose()?
        .ok_or("a run's line is empty")?;
    let cells: Vec<&str> = rec.iter().take(n).collect();
    row(&cells)
}

/// The summary rows of a finished sweep, in run order, from its partial file.
pub(crate) struct PartialRows<'a> {
    file: std::fs::File,
    path: PathBuf,
    header: &'a [String],
    lines: &'a [Option<Line>],
}

impl<'a> PartialRows<'a> {
    /// The rows at `lines` of the partial file `path`.
    pub(crate) fn open(
        path: &Path,
        header: &'a [String],
        lines: &'a [Option<Line>],
    ) -> Result<Self, OutputError> {
        Ok(PartialRows {
            file: std::fs::File::open(path).map_err(OutputError::io("opening", path))?,
            path: path.to_owned(),
            header,
            lines,
        })
    }
}

impl Rows for PartialRows<'_> {
    fn header(&self) -> &[String] {
        self.header
    }

    fn each(&self, row: &mut dyn FnMut(&[&str]) -> Result<(), BoxError>) -> Result<(), BoxError> {
        let mut buf = Vec::new();
        for &(_, at, len) in self.lines.iter().flatten() {
            buf.resize(len as usize, 0);
            self.file
                .read_exact_at(&mut buf, at)
                .map_err(OutputError::io("reading", &self.path))?;
            each_cell(&buf, self.header.len(), row)?;
        }
        Ok(())
    }

    fn integer_columns(&self) -> &[&str] {
        &["seed"]
    }
}

/// Summary rows held as CSV lines (a merge's), in run order.
pub(crate) struct LineRows<'a> {
    pub(crate) header: &'a [String],
    pub(crate) lines: Vec<&'a str>,
}

impl Rows for LineRows<'_> {
    fn header(&self) -> &[String] {
        self.header
    }

    fn each(&self, row: &mut dyn FnMut(&[&str]) -> Result<(), BoxError>) -> Result<(), BoxError> {
        for line in &self.lines {
            each_cell(line.as_bytes(), self.header.len(), row)?;
        }
        Ok(())
    }

    fn integer_columns(&self) -> &[&str] {
        &["seed"]
    }
}

/// The key-value metadata of a merged summary: the sweep's scenario file
/// and text (read again where it is still there), its fingerprint and its
/// base settings (the manifest's, as JSON).
#[must_use]
pub(crate) fn merged_metadata(m: &super::manifest::Manifest) -> Vec<(String, String)> {
    let mut kv = vec![
        ("implab.table".into(), "summary".into()),
        ("implab.scenario_file".into(), m.scenario_file.clone()),
        ("implab.fingerprint".into(), m.fingerprint.clone()),
        (
            "implab.scenario_base".into(),
            serde_json::to_string(&m.base).unwrap_or_default(),
        ),
    ];
    if let Ok(text) = std::fs::read_to_string(&m.scenario_file) {
        kv.push(("implab.scenario".into(), text));
    }
    kv
}

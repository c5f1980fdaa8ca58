//! Parquet beside the CSV: the trace ([`trace`]), the small tables of a run
//! (`metrics.parquet`, `frf.parquet`, this module) and a sweep's summary
//! ([`table`]).
//!
//! Every file's key-value metadata holds `implab.table` (which table),
//! `implab.version` (the code's version and git revision), and, for a run's
//! tables and a sweep's summary, `implab.scenario` (the scenario's text) and
//! `implab.scenario_file`; every numeric column's field metadata holds its
//! `unit` (and a trace column its `frame`). Files are written under a
//! temporary name and renamed into place when complete
//! ([`implab_core::output`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use implab_core::frf::Frf;
use implab_core::metrics::Metrics;
use implab_core::record::{Trace, TraceSink, TraceSinkMaker};
use implab_core::tables::{Rows, TableFormat};
use implab_core::BoxError;
use implab_scenario::Scenario;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};

pub mod table;
pub mod trace;

pub use table::{read_table, write_table};
pub use trace::{read_trace, read_trace_decimated, TraceWriter};

/// Why a Parquet file could not be written or read; every variant names it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParquetError {
    /// Creating, reading or renaming the file.
    #[error("{action} {}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The Parquet library's error.
    #[error("{}: {source}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// Its error.
        source: parquet::errors::ParquetError,
    },
    /// An Arrow array that does not fit the schema.
    #[error("{}: {source}", path.display())]
    Arrow {
        /// The file.
        path: PathBuf,
        /// Its error.
        source: arrow_schema::ArrowError,
    },
    /// A file that is not the table it should be (a missing column, a
    /// column of another type).
    #[error("{}: {why}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
}

impl ParquetError {
    pub(crate) fn parquet(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> Self + '_ {
        move |source| ParquetError::Parquet {
            path: path.to_owned(),
            source,
        }
    }

    pub(crate) fn arrow(path: &Path) -> impl Fn(arrow_schema::ArrowError) -> Self + '_ {
        move |source| ParquetError::Arrow {
            path: path.to_owned(),
            source,
        }
    }

    pub(crate) fn io<'a>(
        action: &'static str,
        path: &'a Path,
    ) -> impl Fn(std::io::Error) -> Self + 'a {
        move |source| ParquetError::Io {
            action,
            path: path.to_owned(),
            source,
        }
    }

    pub(crate) fn format(path: &Path, why: impl Into<String>) -> Self {
        ParquetError::Format {
            path: path.to_owned(),
            why: why.into(),
        }
    }
}

/// The key-value metadata of a file of table `table`: which table, the
/// code's version and, with a scenario, its text and file.
#[must_use]
pub fn metadata(table: &str, sc: Option<&Scenario>) -> Vec<(String, String)> {
    let mut kv = vec![
        ("implab.table".to_string(), table.to_string()),
        ("implab.version".to_string(), crate::code_version()),
    ];
    if let Some(sc) = sc {
        kv.push(("implab.scenario".into(), sc.text.clone()));
        kv.push(("implab.scenario_file".into(), sc.path.display().to_string()));
    }
    kv
}

/// A float column `name` with its unit (and `extra` metadata) in its field
/// metadata.
pub(crate) fn float_field(name: &str, nullable: bool, extra: &[(&str, &str)]) -> Field {
    let mut meta: std::collections::BTreeMap<String, String> = extra
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    if let Some(u) = crate::units::unit_of(name) {
        meta.insert("unit".into(), u.into());
    }
    Field::new(name, DataType::Float64, nullable).with_metadata(meta)
}

/// Writer settings: Snappy, no dictionaries for floats, at most `rows` rows
/// a row group, the key-value metadata `kv`. Data pages of
/// [`trace::BATCH_ROWS`] rows with statistics per column chunk and no page
/// index: what the writer keeps until the footer then grows by about 6 MB
/// an hour of a 1 kHz trace (0.56 MB serialised), and a reader decodes a
/// page of each column at a time.
pub(crate) fn properties(
    rows: usize,
    kv: &[(String, String)],
    dictionary: bool,
) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_dictionary_enabled(dictionary)
        .set_max_row_group_row_count(Some(rows))
        .set_data_page_row_count_limit(trace::BATCH_ROWS)
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_offset_index_disabled(true)
        .set_key_value_metadata(Some(
            kv.iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
        .build()
}

/// Writes one record batch as a whole file `path` (a small table).
fn write_batch(
    path: &Path,
    batch: &RecordBatch,
    kv: &[(String, String)],
) -> Result<(), ParquetError> {
    let f = std::fs::File::create(path).map_err(ParquetError::io("creating", path))?;
    let props = properties(batch.num_rows().max(1), kv, true);
    let mut w = ArrowWriter::try_new(f, batch.schema(), Some(props))
        .map_err(ParquetError::parquet(path))?;
    w.write(batch).map_err(ParquetError::parquet(path))?;
    w.close().map_err(ParquetError::parquet(path))?;
    Ok(())
}

/// Writes a run's figures as `metrics.parquet`: the columns of `metrics.csv`
/// (`metric` text, `value` float, `note` text, null where the CSV's is
/// empty; its last row `code_version`, [`crate::code_version`]), each figure's unit in the key-value metadata `implab.units` (a
/// JSON object by figure name).
///
/// # Errors
/// The file cannot be written.
pub fn write_metrics(
    sc: Option<&Scenario>,
    metrics: &Metrics,
    path: &Path,
) -> Result<(), ParquetError> {
    let rows = metrics.to_rows_with_code_version(&crate::code_version());
    let names: Vec<&str> = rows.iter().map(|r| r.0).collect();
    let values: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let notes: Vec<Option<&str>> = rows.iter().map(|r| r.2.as_deref()).collect();
    let units: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .filter_map(|n| crate::units::unit_of(n).map(|u| (n.to_string(), u.into())))
        .collect();
    let schema = Schema::new(vec![
        Field::new("metric", DataType::Utf8, false),
        Field::new("value", DataType::Float64, false),
        Field::new("note", DataType::Utf8, true),
    ]);
    let cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from(names)),
        Arc::new(Float64Array::from(values)),
        Arc::new(StringArray::from(notes)),
    ];
    let batch = RecordBatch::try_new(Arc::new(schema), cols).map_err(ParquetError::arrow(path))?;
    let mut kv = metadata("metrics", sc);
    kv.push((
        "implab.units".into(),
        serde_json::Value::Object(units).to_string(),
    ));
    write_batch(path, &batch, &kv)
}

/// Writes a run's frequency response as `frf.parquet`: the float
/// columns of `frf.csv` ([`implab_core::frf::CSV_HEADER`]), each with its unit.
///
/// # Errors
/// The file cannot be written.
pub fn write_frf(sc: Option<&Scenario>, frf: &Frf, path: &Path) -> Result<(), ParquetError> {
    let rows = frf.csv_values();
    let names: Vec<&str> = implab_core::frf::CSV_HEADER.split(',').collect();
    let fields: Vec<Field> = names.iter().map(|n| float_field(n, false, &[])).collect();
    let cols: Vec<ArrayRef> = (0..names.len())
        .map(|c| Arc::new(Float64Array::from_iter_values(rows.iter().map(|r| r[c]))) as ArrayRef)
        .collect();
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), cols)
        .map_err(ParquetError::arrow(path))?;
    write_batch(path, &batch, &metadata("frf", sc))
}

/// Reads `frf.parquet` back as the rows `frf.csv` holds (the inverse of
/// [`write_frf`]): one array per bin, in the order of
/// [`implab_core::frf::CSV_HEADER`].
///
/// # Errors
/// The file cannot be read, or lacks a column.
pub fn read_frf(path: &Path) -> Result<Vec<[f64; implab_core::frf::CSV_COLUMNS]>, ParquetError> {
    let names: Vec<&str> = implab_core::frf::CSV_HEADER.split(',').collect();
    let mut out = Vec::new();
    trace::for_each_batch(path, 1024, |batch| {
        let cols = names
            .iter()
            .map(|n| trace::f64_column(path, batch, n))
            .collect::<Result<Vec<_>, _>>()?;
        for r in 0..batch.num_rows() {
            out.push(std::array::from_fn(|c| cols[c].value(r)));
        }
        Ok(())
    })?;
    Ok(out)
}

/// The Parquet tables of a run and a sweep, plugged into implab-core's
/// run ([`implab_core::run::RunOptions::sinks`],
/// [`implab_core::tables::Tables`]) and implab-sweep's summary.
#[derive(Debug, Clone, Copy, Default)]
pub struct Parquet;

impl TraceSinkMaker for Parquet {
    fn start(&self, sc: &Scenario, path: &Path) -> Result<Box<dyn TraceSink>, BoxError> {
        Ok(Box::new(TraceWriter::create(
            path,
            &metadata("trace", Some(sc)),
        )?))
    }
}

impl TableFormat for Parquet {
    fn extension(&self) -> &'static str {
        "parquet"
    }

    fn read_trace_decimated(
        &self,
        path: &Path,
        max_rows: usize,
    ) -> Result<(Trace, usize), BoxError> {
        Ok(read_trace_decimated(path, max_rows)?)
    }

    fn write_metrics(&self, sc: &Scenario, metrics: &Metrics, path: &Path) -> Result<(), BoxError> {
        Ok(write_metrics(Some(sc), metrics, path)?)
    }

    fn write_frf(&self, sc: &Scenario, frf: &Frf, path: &Path) -> Result<(), BoxError> {
        Ok(write_frf(Some(sc), frf, path)?)
    }

    fn write_table(
        &self,
        path: &Path,
        rows: &dyn Rows,
        meta: &[(String, String)],
    ) -> Result<(), BoxError> {
        write_table(path, rows, meta)
    }

    fn read_table(
        &self,
        path: &Path,
        row: &mut dyn FnMut(&[String]) -> Result<(), BoxError>,
    ) -> Result<Vec<String>, BoxError> {
        read_table(path, row)
    }
}

/// The key-value metadata of a Parquet file.
///
/// # Errors
/// The file cannot be read.
pub fn key_value_metadata(path: &Path) -> Result<Vec<(String, String)>, ParquetError> {
    let f = std::fs::File::open(path).map_err(ParquetError::io("opening", path))?;
    let reader =
        parquet::file::reader::SerializedFileReader::new(f).map_err(ParquetError::parquet(path))?;
    let meta = parquet::file::reader::FileReader::metadata(&reader);
    Ok(meta
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default())
}

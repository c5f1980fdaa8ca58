//! `trace.parquet`: the columns of `trace.csv` ([`implab_core::record::header`]),
//! typed (floats, `planned_contact` a boolean) and unrounded, streamed a row
//! group at a time as the run goes ([`TraceWriter`], a
//! [`implab_core::record::TraceSink`]) and read back whole or decimated.

use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, BooleanArray, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use implab_core::record::{header, row_values, Trace, TraceSink};
use implab_core::BoxError;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;

use super::{float_field, properties, ParquetError};

/// Rows a row group holds (an hour at 1 kHz is 110 row groups). The writer
/// keeps the row group being written encoded and compressed in memory (about
/// 10 MB for the M1013's columns), whatever the run's duration.
pub const ROW_GROUP_ROWS: usize = 32_768;

/// Rows gathered before they go to the Parquet writer as one batch (and the
/// rows of a data page, so that a reader decodes about as little at a time).
pub const BATCH_ROWS: usize = 1024;

/// The column of `planned_contact` in [`header`].
const CONTACT: usize = 47;

/// The Arrow schema of a trace of `n_joints` joints: every column a float
/// with its unit and frame, `planned_contact` a boolean.
#[must_use]
pub fn schema(n_joints: usize) -> Schema {
    Schema::new(
        header(n_joints)
            .iter()
            .enumerate()
            .map(|(c, name)| {
                if c == CONTACT {
                    Field::new(name, DataType::Boolean, false)
                } else {
                    let frame = crate::units::frame_of(name);
                    float_field(
                        name,
                        false,
                        &frame.map(|f| ("frame", f)).into_iter().collect::<Vec<_>>(),
                    )
                }
            })
            .collect::<Vec<_>>(),
    )
}

/// A `trace.parquet` written tick by tick: the rows of a row group are
/// gathered column by column and written when it is full; the file is
/// written under its temporary name ([`implab_core::output::temp_path`]) and
/// renamed by [`TraceSink::finish`]; dropped unfinished (a run that failed),
/// the temporary file is removed.
pub struct TraceWriter {
    dest: PathBuf,
    tmp: PathBuf,
    kv: Vec<(String, String)>,
    /// Started at the first row, when the joint count is known.
    writer: Option<(ArrowWriter<BufWriter<std::fs::File>>, SchemaRef)>,
    columns: Vec<Vec<f64>>,
    contact: Vec<bool>,
    row: Vec<f64>,
    finished: bool,
}

impl TraceWriter {
    /// A writer of `dest` with key-value metadata `kv`.
    ///
    /// # Errors
    /// None yet (the file is created at the first row); kept fallible for
    /// the writer's sake.
    pub fn create(dest: &Path, kv: &[(String, String)]) -> Result<Self, ParquetError> {
        Ok(TraceWriter {
            dest: dest.to_owned(),
            tmp: implab_core::output::temp_path(dest),
            kv: kv.to_vec(),
            writer: None,
            columns: Vec::new(),
            contact: Vec::new(),
            row: Vec::new(),
            finished: false,
        })
    }

    /// Opens the temporary file for a trace of `n_joints` joints.
    fn open(&mut self, n_joints: usize) -> Result<(), ParquetError> {
        let schema = Arc::new(schema(n_joints));
        let f =
            std::fs::File::create(&self.tmp).map_err(ParquetError::io("creating", &self.tmp))?;
        let props = properties(ROW_GROUP_ROWS, &self.kv, false);
        let w = ArrowWriter::try_new(
            BufWriter::with_capacity(1 << 16, f),
            schema.clone(),
            Some(props),
        )
        .map_err(ParquetError::parquet(&self.dest))?;
        self.columns = (0..schema.fields().len())
            .map(|_| Vec::with_capacity(BATCH_ROWS))
            .collect();
        self.contact = Vec::with_capacity(BATCH_ROWS);
        self.writer = Some((w, schema));
        Ok(())
    }

    /// Appends one row (the numbers of [`row_values`]).
    fn push_values(&mut self, values: &[f64]) -> Result<(), ParquetError> {
        for (c, v) in values.iter().enumerate() {
            if c == CONTACT {
                self.contact.push(*v != 0.0);
            } else {
                self.columns[c].push(*v);
            }
        }
        if self.contact.len() >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    /// Hands the gathered rows to the writer as one batch (which ends a row
    /// group every [`ROW_GROUP_ROWS`] rows by itself).
    fn flush(&mut self) -> Result<(), ParquetError> {
        let Some((w, schema)) = self.writer.as_mut() else {
            return Ok(());
        };
        if self.contact.is_empty() {
            return Ok(());
        }
        let cols: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .enumerate()
            .map(|(c, col)| {
                if c == CONTACT {
                    Arc::new(BooleanArray::from(std::mem::take(&mut self.contact))) as ArrayRef
                } else {
                    let v = std::mem::replace(col, Vec::with_capacity(BATCH_ROWS));
                    Arc::new(Float64Array::from(v)) as ArrayRef
                }
            })
            .collect();
        self.contact = Vec::with_capacity(BATCH_ROWS);
        let batch =
            RecordBatch::try_new(schema.clone(), cols).map_err(ParquetError::arrow(&self.dest))?;
        w.write(&batch).map_err(ParquetError::parquet(&self.dest))?;
        Ok(())
    }

    /// Where the rows go until the writer finishes.
    #[must_use]
    pub fn partial_path(&self) -> &Path {
        &self.tmp
    }

    /// Writes the last row group and the footer and renames the file into
    /// place.
    ///
    /// # Errors
    /// I/O and Parquet errors naming the file.
    pub fn close(mut self) -> Result<(), ParquetError> {
        if self.writer.is_none() {
            self.open(0)?;
        }
        self.flush()?;
        if let Some((w, _)) = self.writer.take() {
            w.close().map_err(ParquetError::parquet(&self.dest))?;
        }
        std::fs::rename(&self.tmp, &self.dest).map_err(ParquetError::io("writing", &self.dest))?;
        self.finished = true;
        Ok(())
    }
}

impl TraceSink for TraceWriter {
    fn push(&mut self, trace: &Trace, k: usize) -> Result<(), BoxError> {
        if self.writer.is_none() {
            self.open(trace.q_rad.joints())?;
        }
        let mut row = std::mem::take(&mut self.row);
        row_values(trace, k, &mut row);
        let pushed = self.push_values(&row);
        self.row = row;
        Ok(pushed?)
    }

    fn finish(self: Box<Self>) -> Result<(), BoxError> {
        Ok(self.close()?)
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        if !self.finished {
            drop(self.writer.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Calls `f` with each record batch of `path` (`batch_rows` rows at most).
pub(crate) fn for_each_batch(
    path: &Path,
    batch_rows: usize,
    mut f: impl FnMut(&RecordBatch) -> Result<(), ParquetError>,
) -> Result<usize, ParquetError> {
    let file = std::fs::File::open(path).map_err(ParquetError::io("opening", path))?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(ParquetError::parquet(path))?;
    let rows = usize::try_from(builder.metadata().file_metadata().num_rows()).unwrap_or(0);
    let reader = builder
        .with_batch_size(batch_rows)
        .build()
        .map_err(ParquetError::parquet(path))?;
    for batch in reader {
        f(&batch.map_err(ParquetError::arrow(path))?)?;
    }
    Ok(rows)
}

/// The rows of a Parquet file, from its footer.
pub(crate) fn row_count(path: &Path) -> Result<usize, ParquetError> {
    let file = std::fs::File::open(path).map_err(ParquetError::io("opening", path))?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(ParquetError::parquet(path))?;
    Ok(usize::try_from(builder.metadata().file_metadata().num_rows()).unwrap_or(0))
}

/// Column `name` of `batch` as floats.
pub(crate) fn f64_column<'a>(
    path: &Path,
    batch: &'a RecordBatch,
    name: &str,
) -> Result<&'a Float64Array, ParquetError> {
    batch
        .column_by_name(name)
        .ok_or_else(|| ParquetError::format(path, format!("no column `{name}`")))?
        .as_any()
        .downcast_ref::<Float64Array>()
        .ok_or_else(|| ParquetError::format(path, format!("column `{name}` is not of floats")))
}

/// Reads a `trace.parquet` back whole (the accelerations rebuilt from the
/// velocities, as from the CSV).
///
/// # Errors
/// The file cannot be read or lacks a column of [`header`].
pub fn read_trace(path: &Path) -> Result<Trace, ParquetError> {
    read_every(path, 1)
}

/// Reads a `trace.parquet` keeping every `stride`-th row (at most about
/// `max_rows`), a batch in memory at a time; the trace and the stride.
///
/// # Errors
/// As [`read_trace`].
pub fn read_trace_decimated(path: &Path, max_rows: usize) -> Result<(Trace, usize), ParquetError> {
    let rows = row_count(path)?;
    let stride = rows.saturating_sub(1).div_ceil(max_rows.max(1)).max(1);
    Ok((read_every(path, stride)?, stride))
}

fn read_every(path: &Path, stride: usize) -> Result<Trace, ParquetError> {
    let mut tr = Trace::default();
    let mut row = 0usize;
    let mut vals = Vec::new();
    for_each_batch(path, BATCH_ROWS, |batch| {
        let schema = batch.schema();
        let n_joints = (1..)
            .take_while(|i| schema.column_with_name(&format!("q{i}_rad")).is_some())
            .count();
        let names = header(n_joints);
        let mut floats = Vec::with_capacity(names.len());
        for (c, name) in names.iter().enumerate() {
            floats.push(if c == CONTACT {
                None
            } else {
                Some(f64_column(path, batch, name)?)
            });
        }
        let contact = batch
            .column_by_name("planned_contact")
            .and_then(|a| a.as_any().downcast_ref::<BooleanArray>())
            .ok_or_else(|| ParquetError::format(path, "no boolean column `planned_contact`"))?;
        for r in 0..batch.num_rows() {
            if row.is_multiple_of(stride) {
                vals.clear();
                vals.extend(floats.iter().map(|c| match c {
                    Some(c) => c.value(r),
                    None => f64::from(u8::from(contact.value(r) && contact.is_valid(r))),
                }));
                implab_core::record::push_row(&mut tr, &vals, n_joints);
            }
            row += 1;
        }
        Ok(())
    })?;
    tr.a_d_m_s2 = implab_core::record::derivative(&tr.t_s, &tr.v_d_m_s);
    tr.a_m_s2 = implab_core::record::derivative(&tr.t_s, &tr.v_m_s);
    Ok(tr)
}

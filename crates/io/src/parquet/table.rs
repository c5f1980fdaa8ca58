//! A table of text cells (a sweep's `summary.csv`) as a typed Parquet file,
//! and back to the same text.
//!
//! Each column gets the first type whose every cell reads back as the same
//! text: a float (printed as the summary prints it, [`implab_scenario::num`];
//! a signed, else unsigned integer for the columns the table names as
//! integers, a sweep's `seed`), a boolean (`true`/`false`), else text. So a
//! column's type depends on what it holds (numbers, flags, words), never on
//! the values (a figure that is 0 in every run is still a float). An empty
//! cell of a typed column is a null. So the table read back
//! ([`read_table`]) is the CSV's text cell for cell, and a float column's
//! values are the bits the CSV's shortest round-trip digits denote.

use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{
    BooleanBuilder, Float64Builder, Int64Builder, StringBuilder, UInt64Builder,
};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use implab_core::tables::Rows;
use implab_core::BoxError;
use parquet::arrow::ArrowWriter;

use super::{properties, ParquetError};

/// Rows a row group of a table holds.
pub const TABLE_GROUP_ROWS: usize = 4096;

/// The type of a column, from its cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Int,
    UInt,
    Float,
    Bool,
    Text,
}

impl Kind {
    /// Whether `cell` (not empty) reads back as itself in this type.
    fn holds(self, cell: &str) -> bool {
        match self {
            Kind::Int => cell.parse::<i64>().is_ok_and(|v| v.to_string() == cell),
            Kind::UInt => cell.parse::<u64>().is_ok_and(|v| v.to_string() == cell),
            Kind::Float => cell
                .parse::<f64>()
                .is_ok_and(|v| implab_scenario::num(v) == cell),
            Kind::Bool => cell == "true" || cell == "false",
            Kind::Text => true,
        }
    }

    fn data_type(self) -> DataType {
        match self {
            Kind::Int => DataType::Int64,
            Kind::UInt => DataType::UInt64,
            Kind::Float => DataType::Float64,
            Kind::Bool => DataType::Boolean,
            Kind::Text => DataType::Utf8,
        }
    }
}

/// A column being built.
enum Builder {
    Int(Int64Builder),
    UInt(UInt64Builder),
    Float(Float64Builder),
    Bool(BooleanBuilder),
    Text(StringBuilder),
}

impl Builder {
    fn new(kind: Kind) -> Self {
        match kind {
            Kind::Int => Builder::Int(Int64Builder::new()),
            Kind::UInt => Builder::UInt(UInt64Builder::new()),
            Kind::Float => Builder::Float(Float64Builder::new()),
            Kind::Bool => Builder::Bool(BooleanBuilder::new()),
            Kind::Text => Builder::Text(StringBuilder::new()),
        }
    }

    /// Appends a cell the column's kind holds (checked in the first pass).
    fn push(&mut self, cell: &str) {
        let empty = cell.is_empty();
        match self {
            Builder::Text(b) => b.append_value(cell),
            Builder::Int(b) if empty => b.append_null(),
            Builder::UInt(b) if empty => b.append_null(),
            Builder::Float(b) if empty => b.append_null(),
            Builder::Bool(b) if empty => b.append_null(),
            Builder::Int(b) => b.append_option(cell.parse().ok()),
            Builder::UInt(b) => b.append_option(cell.parse().ok()),
            Builder::Float(b) => b.append_option(cell.parse().ok()),
            Builder::Bool(b) => b.append_value(cell == "true"),
        }
    }

    fn finish(&mut self) -> ArrayRef {
        match self {
            Builder::Int(b) => Arc::new(b.finish()),
            Builder::UInt(b) => Arc::new(b.finish()),
            Builder::Float(b) => Arc::new(b.finish()),
            Builder::Bool(b) => Arc::new(b.finish()),
            Builder::Text(b) => Arc::new(b.finish()),
        }
    }
}

/// Writes `rows` as a Parquet table at `path` (atomically: through its
/// temporary name), typing each column from its cells (a first pass over
/// the rows), a row group of [`TABLE_GROUP_ROWS`] in memory at a time;
/// every numeric column carries its unit.
///
/// # Errors
/// The rows cannot be read, or the file written.
pub fn write_table(
    path: &Path,
    rows: &dyn Rows,
    meta: &[(String, String)],
) -> Result<(), BoxError> {
    let header = rows.header().to_vec();
    // the types that still hold every cell seen, per column, in the order tried
    let integers = rows.integer_columns();
    let tried: Vec<[Kind; 2]> = header
        .iter()
        .map(|h| match integers.contains(&h.as_str()) {
            true => [Kind::Int, Kind::UInt],
            false => [Kind::Float, Kind::Bool],
        })
        .collect();
    let mut holding = vec![[true; 2]; header.len()];
    rows.each(&mut |cells| {
        for ((hold, cell), tried) in holding.iter_mut().zip(cells).zip(&tried) {
            if !cell.is_empty() {
                for (h, kind) in hold.iter_mut().zip(tried) {
                    *h = *h && kind.holds(cell);
                }
            }
        }
        Ok(())
    })?;
    let kinds: Vec<Kind> = holding
        .iter()
        .zip(&tried)
        .map(|(hold, tried)| {
            tried
                .iter()
                .zip(hold)
                .find(|(_, &h)| h)
                .map_or(Kind::Text, |(k, _)| *k)
        })
        .collect();
    let fields: Vec<Field> = header
        .iter()
        .zip(&kinds)
        .map(|(name, kind)| {
            let f = Field::new(name, kind.data_type(), true);
            match crate::units::unit_of(name) {
                Some(u) if matches!(kind, Kind::Float | Kind::Int | Kind::UInt) => f.with_metadata(
                    std::collections::BTreeMap::from([("unit".to_string(), u.to_string())]),
                ),
                _ => f,
            }
        })
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let mut meta = meta.to_vec();
    if !meta.iter().any(|(k, _)| k == "implab.version") {
        meta.push(("implab.version".into(), crate::code_version()));
    }
    implab_core::output::write_with(path, |tmp| -> Result<(), BoxError> {
        let f = std::fs::File::create(tmp).map_err(ParquetError::io("creating", path))?;
        let props = properties(TABLE_GROUP_ROWS, &meta, true);
        let mut w = ArrowWriter::try_new(std::io::BufWriter::new(f), schema.clone(), Some(props))
            .map_err(ParquetError::parquet(path))?;
        let mut builders: Vec<Builder> = kinds.iter().map(|&k| Builder::new(k)).collect();
        let mut n = 0usize;
        let flush =
            |builders: &mut Vec<Builder>, w: &mut ArrowWriter<_>| -> Result<(), ParquetError> {
                let cols = builders.iter_mut().map(Builder::finish).collect();
                let batch = RecordBatch::try_new(schema.clone(), cols)
                    .map_err(ParquetError::arrow(path))?;
                w.write(&batch).map_err(ParquetError::parquet(path))?;
                w.flush().map_err(ParquetError::parquet(path))
            };
        rows.each(&mut |cells| {
            for (b, cell) in builders.iter_mut().zip(cells) {
                b.push(cell);
            }
            n += 1;
            if n.is_multiple_of(TABLE_GROUP_ROWS) {
                flush(&mut builders, &mut w)?;
            }
            Ok(())
        })?;
        if !n.is_multiple_of(TABLE_GROUP_ROWS) || n == 0 {
            flush(&mut builders, &mut w)?;
        }
        w.close().map_err(ParquetError::parquet(path))?;
        Ok(())
    })?;
    Ok(())
}

/// One column of a batch, rendered cell by cell as the CSV holds it.
enum Column<'a> {
    Int(&'a Int64Array),
    UInt(&'a UInt64Array),
    Float(&'a Float64Array),
    Bool(&'a BooleanArray),
    Text(&'a StringArray),
}

impl Column<'_> {
    fn of<'a>(path: &Path, name: &str, a: &'a dyn Array) -> Result<Column<'a>, ParquetError> {
        let any = a.as_any();
        let col = match a.data_type() {
            DataType::Int64 => any.downcast_ref().map(Column::Int),
            DataType::UInt64 => any.downcast_ref().map(Column::UInt),
            DataType::Float64 => any.downcast_ref().map(Column::Float),
            DataType::Boolean => any.downcast_ref().map(Column::Bool),
            DataType::Utf8 => any.downcast_ref().map(Column::Text),
            _ => None,
        };
        col.ok_or_else(|| {
            ParquetError::format(
                path,
                format!(
                    "column `{name}` is of type {}, not a table's",
                    a.data_type()
                ),
            )
        })
    }

    fn cell(&self, r: usize, out: &mut String) {
        use std::fmt::Write;
        out.clear();
        let valid = match self {
            Column::Int(a) => a.is_valid(r),
            Column::UInt(a) => a.is_valid(r),
            Column::Float(a) => a.is_valid(r),
            Column::Bool(a) => a.is_valid(r),
            Column::Text(a) => a.is_valid(r),
        };
        if !valid {
            return;
        }
        let _ = match self {
            Column::Int(a) => write!(out, "{}", a.value(r)),
            Column::UInt(a) => write!(out, "{}", a.value(r)),
            Column::Float(a) => {
                out.push_str(&implab_scenario::num(a.value(r)));
                Ok(())
            }
            Column::Bool(a) => write!(out, "{}", a.value(r)),
            Column::Text(a) => {
                out.push_str(a.value(r));
                Ok(())
            }
        };
    }
}

/// Reads a table written by [`write_table`] back as its CSV text cells,
/// calling `row` with each row (a batch of 1024 rows decoded at a time);
/// the header.
///
/// # Errors
/// The file cannot be read, a column is of a type no table has, or `row`'s
/// error.
pub fn read_table(
    path: &Path,
    row: &mut dyn FnMut(&[String]) -> Result<(), BoxError>,
) -> Result<Vec<String>, BoxError> {
    let file = std::fs::File::open(path).map_err(ParquetError::io("opening", path))?;
    let builder = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(ParquetError::parquet(path))?;
    let header: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let reader = builder
        .with_batch_size(1024)
        .build()
        .map_err(ParquetError::parquet(path))?;
    let mut cells = vec![String::new(); header.len()];
    for batch in reader {
        let batch = batch.map_err(ParquetError::arrow(path))?;
        let cols = header
            .iter()
            .zip(batch.columns())
            .map(|(name, a)| Column::of(path, name, a.as_ref()))
            .collect::<Result<Vec<_>, _>>()?;
        for r in 0..batch.num_rows() {
            for (c, col) in cols.iter().enumerate() {
                col.cell(r, &mut cells[c]);
            }
            row(&cells)?;
        }
    }
    Ok(header)
}

/// The whole table of [`read_table`] as CSV text (header first), as
/// `summary.csv` holds it.
///
/// # Errors
/// As [`read_table`].
pub fn table_csv_text(path: &Path) -> Result<String, BoxError> {
    let mut body = String::new();
    let header = read_table(path, &mut |cells| {
        body.push_str(&implab_core::record::csv_line(cells));
        Ok(())
    })?;
    Ok(implab_core::record::csv_line(&header) + &body)
}

/// Rows held in memory as CSV lines' cells.
#[derive(Debug, Clone, Default)]
pub struct MemoryRows {
    /// The column names.
    pub header: Vec<String>,
    /// The rows.
    pub rows: Vec<Vec<String>>,
}

impl Rows for MemoryRows {
    fn header(&self) -> &[String] {
        &self.header
    }

    fn each(&self, row: &mut dyn FnMut(&[&str]) -> Result<(), BoxError>) -> Result<(), BoxError> {
        let mut cells: Vec<&str> = Vec::new();
        for r in &self.rows {
            cells.clear();
            cells.extend(r.iter().map(String::as_str));
            row(&cells)?;
        }
        Ok(())
    }
}

//! Paper-ready plots of a sweep, re-drawn from its summary CSV without re-running, and
//! re-drawing of one run's time-series plots from its `trace.csv`.
//!
//! # The summary CSV
//! One row per run: `run_id`, `seed`, `status` (`ok`, `diverged` or `failed`), then one
//! column per swept parameter named by its dotted scenario key (every column between
//! `status` and the first metric column [`FIRST_METRIC`]), then the metric columns (names
//! of [`crate::metrics::Metrics::to_rows`]) and `diverge_reason`. A column after the
//! parameters is a *metric* when every cell is a number (`NaN`, `inf` and an empty cell
//! included), otherwise (and always for `diverge_reason`) a text *note*. A parameter
//! column is numeric when every cell is a number, otherwise categorical (e.g.
//! `controller.inner`).
//!
//! # Which runs count
//! A metric is aggregated over the runs with status `ok`. Runs that `diverged` are left
//! out (their figures are not trusted), except for the metric `diverged` itself, whose
//! mean is then the fraction of diverged runs; `failed` runs are always left out. Runs
//! whose metric is not finite are skipped. Every plot counts what it left out: a legend
//! label reads e.g. "TDC (3 NaN, 1 diverged)".
//!
//! # What is drawn
//! Every point is the mean over the runs that share its x value (and group): the seeds
//! and every other swept parameter are pooled. The spread is the **min–max range** of
//! those runs (a shaded band; error bars on a categorical x axis), not ±1 std, which is
//! meaningless for the two or three seeds a sweep usually has. An axis is logarithmic
//! when all its values are > 0 and span more than two decades. Units come from the name's
//! suffix (`_m` m, `_n` N, `_s` s, `_n_m` N/m, `_n_s_m` N·s/m, `_nm` N·m, `_m_s` m/s,
//! `_rad` shown in degrees, `_pct` %, `_us` µs, …); a linear axis takes an SI prefix
//! (mm, µm, kN/m, …) so that its tick labels stay short.
//!
//! The figures are [`WIDTH_PX`] px wide: one journal column (3.5 in) at 300 dpi, with
//! type of 7–8 pt and lines of 1.2 pt at that size. The format follows the extension
//! (`.svg` vector, else PNG); the palette is colour-blind safe (Okabe & Ito, viridis for
//! heat maps) and groups differ by marker and dash as well, for grey print.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::metrics::MetricsConfig;
use crate::plot::{self, Dash, Figure, ImageFormat, PlotError, FONT, INK};
use crate::record::read::{self, TraceCsvError};

/// Width of every sweep plot, px (3.5 in at 300 dpi).
pub const WIDTH_PX: u32 = 1050;
/// Height of a metric-against-parameter plot, px.
pub const HEIGHT_PX: u32 = 800;
/// Height of a heat map, px.
pub const HEATMAP_HEIGHT_PX: u32 = 900;
/// The first metric column of the summary: the parameters are the columns between
/// `status` and it.
pub const FIRST_METRIC: &str = "free_track_rms_m";
/// The parameter [`plot_all`] groups by when the summary has it.
pub const GROUP_PARAM: &str = "controller.inner";
/// The metrics [`plot_all`] draws (those with a finite, non-zero value in some run),
/// besides `diverged` when a run diverged.
pub const DEFAULT_METRICS: [&str; 7] = [
    "imp_track_rms_m",
    "imp_resid_rel",
    "force_err_rms_n",
    "force_ss_err_n",
    "impact_peak_n",
    "dish_peak_force_n",
    "free_track_rms_m",
];
/// Columns that are text even when every cell happens to parse as a number.
const NOTE_COLUMNS: [&str; 1] = ["diverge_reason"];

const TICK_PX: u32 = 31;
const DESC_PX: u32 = 34;
const CAPTION_PX: u32 = 26;
const LINE_PX: u32 = 5;
/// Marker radius, px.
const MARKER_R: f64 = 11.0;
/// The legend of the sweep's curves.
const LEGEND: plot::Legend = plot::Legend {
    text_px: 30,
    line_px: 70,
    gap_px: 12,
    row_px: 42,
};
const GRID: RGBColor = RGBColor(215, 215, 215);
const GRID_LIGHT: RGBColor = RGBColor(236, 236, 236);
const CAPTION_INK: RGBColor = RGBColor(70, 70, 70);
const NAN_FILL: RGBColor = RGBColor(205, 205, 205);
const NAN_HATCH: RGBColor = RGBColor(110, 110, 110);

/// Why a sweep plot could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotSweepError {
    /// A file or folder could not be read or created.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The summary is not valid CSV.
    #[error("{path}: {source}")]
    Csv {
        /// The summary.
        path: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// The summary does not have the expected columns or cells.
    #[error("{path}: {msg}")]
    Format {
        /// The summary.
        path: PathBuf,
        /// What is wrong, with the line where it applies.
        msg: String,
    },
    /// A metric or parameter the plot asks for is not in the summary.
    #[error("the summary has no {kind} `{name}` (it has: {have})")]
    NoColumn {
        /// `metric` or `parameter`.
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The names it has, comma-separated.
        have: String,
    },
    /// A summary with nothing to plot.
    #[error("{path}: nothing to plot: {why}")]
    Nothing {
        /// The summary.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// Drawing or writing an image failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A run's trace CSV could not be read.
    #[error(transparent)]
    Trace(#[from] TraceCsvError),
}

// ---------------------------------------------------------------------------------------
// The summary
// ---------------------------------------------------------------------------------------

/// Outcome of one run, from the summary's `status` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `ok`: it ran to its end.
    Ok,
    /// `diverged`: the simulation or the controller diverged.
    Diverged,
    /// `failed`: it could not run.
    Failed,
}

/// A parameter value of one run.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number (a numeric parameter; may be NaN).
    Num(f64),
    /// A category (a parameter with some non-numeric cell, e.g. `controller.inner`).
    Cat(String),
}

impl Value {
    /// The number, for a numeric value.
    #[must_use]
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Num(x) => Some(*x),
            Value::Cat(_) => None,
        }
    }

    /// The text, for a categorical value.
    #[must_use]
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Num(_) => None,
            Value::Cat(s) => Some(s),
        }
    }

    /// Whether `text` names this value: the same category, or a number equal to it.
    #[must_use]
    pub fn matches(&self, text: &str) -> bool {
        match self {
            Value::Num(x) => text.trim().parse::<f64>().is_ok_and(|t| t == *x),
            Value::Cat(s) => s == text,
        }
    }

    /// Same level: equal categories, or equal numbers (NaN is no level).
    fn same(&self, other: &Value) -> bool {
        match (self, other) {
            (Value::Num(a), Value::Num(b)) => a == b,
            (Value::Cat(a), Value::Cat(b)) => a == b,
            _ => false,
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Num(x) => write!(f, "{x}"),
            Value::Cat(s) => f.write_str(s),
        }
    }
}

/// One row of the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// `run_id`, e.g. `run_0007`.
    pub run_id: String,
    /// The run's seed.
    pub seed: u64,
    /// Its outcome.
    pub status: Status,
    /// Its parameter values, in the order of [`Summary::param_names`].
    pub params: Vec<Value>,
    /// Its metric values, in the order of [`Summary::metric_names`] (NaN where missing).
    pub metrics: Vec<f64>,
    /// Its text notes, in the order of [`Summary::note_names`].
    pub notes: Vec<String>,
}

/// A sweep summary CSV, typed: see the [module docs](self) for the format.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    origin: PathBuf,
    params: Vec<String>,
    numeric: Vec<bool>,
    metrics: Vec<String>,
    notes: Vec<String>,
    runs: Vec<Run>,
}

/// Reads a sweep summary CSV.
///
/// # Errors
/// [`PlotSweepError::Io`] when it cannot be read, [`PlotSweepError::Csv`] when it is not
/// CSV, [`PlotSweepError::Format`] when a column is missing (`run_id`, `seed`, `status`,
/// [`FIRST_METRIC`]) or a seed or status cannot be read.
pub fn read_summary(path: &Path) -> Result<Summary, PlotSweepError> {
    let text = std::fs::read_to_string(path).map_err(|source| PlotSweepError::Io {
        path: path.to_owned(),
        source,
    })?;
    Summary::parse(&text, path)
}

/// A cell as a number: Rust's float syntax (`NaN`, `inf` included), empty as NaN.
fn parse_num(s: &str) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() {
        Some(f64::NAN)
    } else {
        s.parse().ok()
    }
}

impl Summary {
    /// Parses summary CSV text; `origin` names it in errors.
    ///
    /// # Errors
    /// As [`read_summary`].
    pub fn parse(text: &str, origin: &Path) -> Result<Self, PlotSweepError> {
        let fmt_err = |msg: String| PlotSweepError::Format {
            path: origin.to_owned(),
            msg,
        };
        let csv_err = |source| PlotSweepError::Csv {
            path: origin.to_owned(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let header: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(|s| s.trim().to_owned())
            .collect();
        for (k, want) in ["run_id", "seed", "status"].iter().enumerate() {
            if header.get(k).map(String::as_str) != Some(*want) {
                return Err(fmt_err(format!(
                    "column {} must be `{want}`, found `{}`",
                    k + 1,
                    header.get(k).map_or("", String::as_str)
                )));
            }
        }
        let first = header
            .iter()
            .position(|h| h == FIRST_METRIC)
            .ok_or_else(|| fmt_err(format!("no metric column `{FIRST_METRIC}`")))?;
        let mut records = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map_or(0, csv::Position::line);
            records.push((line, rec));
        }
        let cell = |rec: &csv::StringRecord, k: usize| rec.get(k).unwrap_or("").trim().to_owned();
        let numeric_col = |k: usize| {
            records
                .iter()
                .all(|(_, r)| parse_num(&cell(r, k)).is_some())
        };

        let params: Vec<String> = header[3..first].to_vec();
        let numeric: Vec<bool> = (3..first).map(numeric_col).collect();
        let (mut metric_cols, mut note_cols) = (Vec::new(), Vec::new());
        for (k, name) in header.iter().enumerate().skip(first) {
            if NOTE_COLUMNS.contains(&name.as_str()) || !numeric_col(k) {
                note_cols.push(k);
            } else {
                metric_cols.push(k);
            }
        }
        let mut runs = Vec::with_capacity(records.len());
        for (line, rec) in &records {
            let seed_text = cell(rec, 1);
            let seed = seed_text
                .parse()
                .map_err(|_| fmt_err(format!("line {line}: seed `{seed_text}` is not a u64")))?;
            let status = match cell(rec, 2).to_ascii_lowercase().as_str() {
                "ok" => Status::Ok,
                "diverged" => Status::Diverged,
                "failed" => Status::Failed,
                other => {
                    return Err(fmt_err(format!(
                        "line {line}: status `{other}` is not ok, diverged or failed"
                    )))
                }
            };
            let params = (3..first)
                .zip(&numeric)
                .map(|(k, &num)| {
                    let c = cell(rec, k);
                    if num {
                        Value::Num(parse_num(&c).unwrap_or(f64::NAN))
                    } else {
                        Value::Cat(c)
                    }
                })
                .collect();
            runs.push(Run {
                run_id: cell(rec, 0),
                seed,
                status,
                params,
                metrics: metric_cols
                    .iter()
                    .map(|&k| parse_num(&cell(rec, k)).unwrap_or(f64::NAN))
                    .collect(),
                notes: note_cols.iter().map(|&k| cell(rec, k)).collect(),
            });
        }
        Ok(Summary {
            origin: origin.to_owned(),
            params,
            numeric,
            metrics: metric_cols.iter().map(|&k| header[k].clone()).collect(),
            notes: note_cols.iter().map(|&k| header[k].clone()).collect(),
            runs,
        })
    }

    /// Where the summary was read from.
    #[must_use]
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    /// The swept parameters (dotted scenario keys), in column order.
    #[must_use]
    pub fn param_names(&self) -> &[String] {
        &self.params
    }

    /// The metric columns, in column order.
    #[must_use]
    pub fn metric_names(&self) -> &[String] {
        &self.metrics
    }

    /// The text columns after the parameters (`diverge_reason`).
    #[must_use]
    pub fn note_names(&self) -> &[String] {
        &self.notes
    }

    /// The runs, in file order.
    #[must_use]
    pub fn runs(&self) -> &[Run] {
        &self.runs
    }

    /// Whether a parameter is numeric (`None` when there is no such parameter).
    #[must_use]
    pub fn is_numeric(&self, param: &str) -> Option<bool> {
        self.param_index(param).map(|i| self.numeric[i])
    }

    /// The numeric parameters with at least two distinct finite values, in column order.
    #[must_use]
    pub fn swept_numeric_params(&self) -> Vec<&str> {
        self.params
            .iter()
            .zip(&self.numeric)
            .filter(|(p, &num)| num && self.levels(p).len() >= 2)
            .map(|(p, _)| p.as_str())
            .collect()
    }

    fn param_index(&self, param: &str) -> Option<usize> {
        self.params.iter().position(|p| p == param)
    }

    fn metric_index(&self, metric: &str) -> Option<usize> {
        self.metrics.iter().position(|m| m == metric)
    }

    fn need_param(&self, param: &str) -> Result<usize, PlotSweepError> {
        self.param_index(param)
            .ok_or_else(|| PlotSweepError::NoColumn {
                kind: "parameter",
                name: param.to_owned(),
                have: self.params.join(", "),
            })
    }

    fn need_metric(&self, metric: &str) -> Result<usize, PlotSweepError> {
        self.metric_index(metric)
            .ok_or_else(|| PlotSweepError::NoColumn {
                kind: "metric",
                name: metric.to_owned(),
                have: self.metrics.join(", "),
            })
    }

    /// A run's value of a parameter.
    #[must_use]
    pub fn param<'a>(&self, run: &'a Run, param: &str) -> Option<&'a Value> {
        self.param_index(param).and_then(|i| run.params.get(i))
    }

    /// A run's value of a metric (NaN where the cell was NaN or empty).
    #[must_use]
    pub fn metric(&self, run: &Run, metric: &str) -> Option<f64> {
        self.metric_index(metric)
            .and_then(|i| run.metrics.get(i).copied())
    }

    /// A run's text in a note column.
    #[must_use]
    pub fn note<'a>(&self, run: &'a Run, note: &str) -> Option<&'a str> {
        self.notes
            .iter()
            .position(|n| n == note)
            .and_then(|i| run.notes.get(i))
            .map(String::as_str)
    }

    /// The distinct values of a parameter: numbers ascending (NaN left out), categories in
    /// order of first appearance. Empty for an unknown parameter.
    #[must_use]
    pub fn levels(&self, param: &str) -> Vec<Value> {
        let Some(i) = self.param_index(param) else {
            return Vec::new();
        };
        let mut out: Vec<Value> = Vec::new();
        for r in &self.runs {
            let v = &r.params[i];
            if matches!(v, Value::Num(x) if !x.is_finite()) {
                continue;
            }
            if !out.iter().any(|o| o.same(v)) {
                out.push(v.clone());
            }
        }
        if self.numeric[i] {
            out.sort_by(|a, b| {
                a.as_f64()
                    .unwrap_or(f64::NAN)
                    .total_cmp(&b.as_f64().unwrap_or(f64::NAN))
            });
        }
        out
    }

    /// The values of `metric` over the runs that count for it (see the module docs),
    /// finite or not.
    fn counted_values(&self, metric: &str) -> Vec<f64> {
        let Some(m) = self.metric_index(metric) else {
            return Vec::new();
        };
        self.runs
            .iter()
            .filter(|r| counts(r, metric))
            .map(|r| r.metrics[m])
            .collect()
    }
}

/// Whether a run counts for a metric: `ok` runs always, `diverged` ones for the metric
/// `diverged` only, `failed` ones never.
fn counts(run: &Run, metric: &str) -> bool {
    match run.status {
        Status::Ok => true,
        Status::Diverged => metric == "diverged",
        Status::Failed => false,
    }
}

// ---------------------------------------------------------------------------------------
// Aggregation
// ---------------------------------------------------------------------------------------

/// Statistics of the finite values of a metric over some runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Number of finite values.
    pub n: usize,
    /// Their mean (NaN when `n` = 0).
    pub mean: f64,
    /// Their sample standard deviation (0 for one value, NaN for none).
    pub std: f64,
    /// Their minimum (NaN when `n` = 0).
    pub min: f64,
    /// Their maximum (NaN when `n` = 0).
    pub max: f64,
}

impl Stats {
    /// Statistics of the finite values among `values`.
    #[must_use]
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Stats {
                n,
                mean: f64::NAN,
                std: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
            };
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Stats {
            n,
            mean,
            std,
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// One point of a curve: a level of the x parameter and the statistics of the metric
/// over the runs that have it.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The x parameter's value.
    pub x: Value,
    /// The metric over those runs.
    pub stats: Stats,
}

/// One curve: the runs sharing a value of the grouping parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The grouping parameter's value (`None` when not grouped).
    pub key: Option<Value>,
    /// The legend label: the value (inner-loop names spelled as in papers), plus what
    /// was left out, e.g. "TDC (1 NaN, 2 diverged)".
    pub label: String,
    /// One point per level of the x parameter, in [`Summary::levels`] order (`n` = 0
    /// where no finite value was left).
    pub points: Vec<Point>,
    /// Counted runs whose metric (or x value) was not finite.
    pub n_nan: usize,
    /// Diverged runs left out.
    pub n_diverged: usize,
    /// Failed runs left out.
    pub n_failed: usize,
}

/// The curves of [`plot_metric_vs_param`]: the metric's statistics at every level of
/// `param`, one [`Group`] per level of `group_by` (one group when `None`).
///
/// # Errors
/// [`PlotSweepError::NoColumn`] for an unknown metric or parameter.
pub fn aggregate(
    summary: &Summary,
    metric: &str,
    param: &str,
    group_by: Option<&str>,
) -> Result<Vec<Group>, PlotSweepError> {
    let m = summary.need_metric(metric)?;
    let p = summary.need_param(param)?;
    let g = group_by.map(|g| summary.need_param(g)).transpose()?;
    let xs = summary.levels(param);
    let keys: Vec<Option<Value>> = match group_by {
        Some(gname) => summary.levels(gname).into_iter().map(Some).collect(),
        None => vec![None],
    };
    let mut out = Vec::with_capacity(keys.len());
    for key in keys {
        let runs: Vec<&Run> = summary
            .runs
            .iter()
            .filter(|r| match (g, &key) {
                (Some(g), Some(k)) => r.params[g].same(k),
                _ => true,
            })
            .collect();
        let n_failed = runs.iter().filter(|r| r.status == Status::Failed).count();
        let n_diverged = runs
            .iter()
            .filter(|r| r.status == Status::Diverged && !counts(r, metric))
            .count();
        let counted: Vec<&&Run> = runs.iter().filter(|r| counts(r, metric)).collect();
        let n_nan = counted
            .iter()
            .filter(|r| !r.metrics[m].is_finite() || !xs.iter().any(|x| x.same(&r.params[p])))
            .count();
        let points = xs
            .iter()
            .map(|x| Point {
                x: x.clone(),
                stats: Stats::of(
                    counted
                        .iter()
                        .filter(|r| r.params[p].same(x))
                        .map(|r| r.metrics[m]),
                ),
            })
            .collect();
        let name = match (&key, group_by) {
            (Some(k), Some(gname)) => group_name(gname, k),
            _ => "all runs".to_owned(),
        };
        let left_out: Vec<String> = [
            (n_nan, "NaN"),
            (n_diverged, "diverged"),
            (n_failed, "failed"),
        ]
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| format!("{n} {what}"))
        .collect();
        let label = if left_out.is_empty() {
            name
        } else {
            format!("{name} ({})", left_out.join(", "))
        };
        out.push(Group {
            key,
            label,
            points,
            n_nan,
            n_diverged,
            n_failed,
        });
    }
    Ok(out)
}

/// The legend name of a group value: a setting by its one label ([`value_label`]:
/// `tdc` → TDC, `joint_pid` → joint PID), other categories as they are, numbers as
/// "name = value unit".
fn group_name(param: &str, key: &Value) -> String {
    match key {
        Value::Cat(_) => value_label(param, key),
        Value::Num(x) => {
            let q = Quantity::of(param);
            let ax = Axis::numeric(&q, &[*x], false, Reference::Max);
            let unit = ax.unit_text();
            let v = sig_label(ax.to_coord(*x), 3);
            if unit.is_empty() {
                format!("{} = {v}", q.name)
            } else {
                format!("{} = {v} {unit}", q.name)
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Names, units and axes
// ---------------------------------------------------------------------------------------

/// The unit of a quantity, from its name's suffix.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unit {
    /// No unit (ratios, counts).
    Plain,
    /// An SI unit that takes a prefix (m → mm, N/m → kN/m).
    Si(&'static str),
    /// A unit shown as it is (%, µs, kg).
    Fixed(&'static str),
    /// Radians, shown in degrees.
    Degrees,
}

/// Name suffixes and their units, longest first.
const SUFFIXES: [(&str, Unit); 18] = [
    ("_n_s_m", Unit::Si("N·s/m")),
    ("_rad_s", Unit::Fixed("rad/s")),
    ("_m_s2", Unit::Si("m/s²")),
    ("_n_m", Unit::Si("N/m")),
    ("_m_s", Unit::Si("m/s")),
    ("_frac", Unit::Plain),
    ("_pct", Unit::Fixed("%")),
    ("_deg", Unit::Fixed("°")),
    ("_rad", Unit::Degrees),
    ("_kg", Unit::Fixed("kg")),
    ("_hz", Unit::Si("Hz")),
    ("_us", Unit::Fixed("µs")),
    ("_ms", Unit::Fixed("ms")),
    ("_nm", Unit::Si("N·m")),
    ("_m", Unit::Si("m")),
    ("_n", Unit::Si("N")),
    ("_s", Unit::Si("s")),
    ("_rel", Unit::Plain),
];

/// Human names of the metrics of the contract and of common parameters.
const NAMES: [(&str, &str); 23] = [
    ("free_track_rms_m", "free-space RMS ‖p − p_d‖"),
    ("imp_track_rms_m", "RMS ‖p − p_r‖ in contact"),
    ("imp_track_max_m", "max ‖p − p_r‖ in contact"),
    ("imp_resid_rms_n", "RMS impedance residual"),
    ("imp_resid_rel", "relative impedance residual"),
    ("k_id_rel_err", "identified K, relative error"),
    ("b_id_rel_err", "identified B, relative error"),
    ("force_err_rms_n", "RMS force error"),
    ("force_ss_err_n", "steady-state force error"),
    ("force_overshoot_pct", "force overshoot"),
    ("force_settle_s", "force settling time"),
    ("impact_peak_n", "impact peak force"),
    ("contact_loss_frac", "contact loss fraction"),
    ("dish_peak_force_n", "peak dish contact force"),
    ("dish_disp_max_m", "max dish displacement"),
    ("pos_converge_s", "position convergence time"),
    ("force_converge_s", "force convergence time"),
    ("ctrl_tick_p50_us", "controller tick, median"),
    ("ctrl_tick_p99_us", "controller tick, 99th pct."),
    ("diverged", "fraction diverged"),
    ("table.stiffness_n_m", "table stiffness k_e"),
    ("table.damping_n_s_m", "table damping b_e"),
    ("controller.inner", "inner loop"),
];

/// A named quantity: its human name (no unit) and its unit.
#[derive(Debug, Clone, PartialEq)]
struct Quantity {
    name: String,
    unit: Unit,
}

impl Quantity {
    /// The quantity a metric or parameter name stands for: `table.rpy_rad[0]` is
    /// "table roll" in degrees, `plan.table_position_m[2]` "planned table position z" in
    /// m, `imp_track_rms_m` "RMS ‖p − p_r‖ in contact" in m.
    fn of(name: &str) -> Self {
        let (base, index) = match name.split_once('[') {
            Some((b, rest)) => (b, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (name, None),
        };
        let (stem, unit) = SUFFIXES
            .iter()
            .find(|(s, _)| base.len() > s.len() && base.ends_with(s))
            .map_or((base, Unit::Plain), |(s, u)| {
                (&base[..base.len() - s.len()], *u)
            });
        if let Some((_, human)) = NAMES.iter().find(|(n, _)| *n == name) {
            return Quantity {
                name: (*human).to_owned(),
                unit,
            };
        }
        let mut words = stem.replace(['.', '_'], " ");
        if let Some(rest) = words.strip_prefix("plan ") {
            words = format!("planned {rest}");
        }
        if let Some(i) = index {
            let axis = if stem.ends_with("rpy") {
                words.truncate(words.len() - 3);
                ["roll", "pitch", "yaw"].get(i).copied()
            } else {
                ["x", "y", "z"].get(i).copied()
            };
            match axis {
                Some(a) => words = format!("{} {a}", words.trim_end()),
                None => words = format!("{words}[{i}]"),
            }
        }
        Quantity { name: words, unit }
    }
}

/// Which magnitude sets the SI prefix of a linear axis.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reference {
    /// The largest |value|: tick labels run from about 0 to it.
    Max,
    /// The geometric mean of the smallest and largest non-zero |value|: for labels of
    /// discrete levels spread over decades.
    Geometric,
}

/// An axis: the map from a value (in the name's base unit) to the plotted coordinate,
/// its range, ticks and labels.
#[derive(Debug, Clone)]
struct Axis {
    /// Logarithmic: coordinates are log10 of the shown value.
    log: bool,
    /// Shown value = value × `mul` (unit conversion and SI prefix).
    mul: f64,
    /// Unit of the shown value, e.g. "mm"; or a scale factor such as "×10⁻³".
    unit: String,
    /// Name for the axis description.
    name: String,
    /// Coordinate range.
    range: (f64, f64),
    /// Labelled ticks, coordinates.
    ticks: Vec<f64>,
    /// Unlabelled (minor) ticks, coordinates.
    minor: Vec<f64>,
    /// Decimals of the linear tick labels.
    decimals: usize,
    /// Labels of a categorical axis (coordinate = index).
    categories: Option<Vec<String>>,
}

const SI_PREFIXES: [(i32, &str); 7] = [
    (-9, "n"),
    (-6, "µ"),
    (-3, "m"),
    (0, ""),
    (3, "k"),
    (6, "M"),
    (9, "G"),
];

/// `10` with a superscript exponent: "10³", "10⁻⁴".
fn pow10_label(e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(SUP[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// `v` with about `sig` significant digits, trailing zeros dropped, a true minus sign.
fn sig_label(v: f64, sig: i32) -> String {
    if !v.is_finite() {
        return "NaN".to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (sig - 1 - mag).clamp(0, 9) as usize;
    plot::tick_label(v, decimals)
}

/// The multiples of `step` within `range`: a handful, or just the two ends when the
/// step is lost in rounding (never billions).
fn linear_ticks(range: (f64, f64), step: f64) -> Vec<f64> {
    let (k0, k1) = ((range.0 / step).ceil(), (range.1 / step).floor());
    if k0.is_finite() && k1.is_finite() && (0.0..=50.0).contains(&(k1 - k0)) {
        (k0 as i64..=k1 as i64).map(|k| k as f64 * step).collect()
    } else {
        vec![range.0, range.1]
    }
}

/// A 1–2–5 step near `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let f = raw / p;
    let m = if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    };
    m * p
}

impl Axis {
    /// A numeric axis over `values` (base unit; non-finite ones ignored): logarithmic
    /// when `allow_log` and the values are all > 0 and span more than two decades, else
    /// linear with an SI prefix (or a ×10ⁿ factor) chosen by `reference`.
    fn numeric(q: &Quantity, values: &[f64], allow_log: bool, reference: Reference) -> Self {
        let conv = if q.unit == Unit::Degrees {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let v: Vec<f64> = values
            .iter()
            .map(|x| x * conv)
            .filter(|x| x.is_finite())
            .collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut ax = Axis {
            log: false,
            mul: conv,
            unit: String::new(),
            name: q.name.clone(),
            range: (0.0, 1.0),
            ticks: Vec::new(),
            minor: Vec::new(),
            decimals: 1,
            categories: None,
        };
        if allow_log && lo > 0.0 && hi / lo > 100.0 {
            ax.log = true;
            ax.unit = Self::unit_string(q.unit, 0);
            let (l, h) = (lo.log10(), hi.log10());
            let pad = 0.05 * (h - l);
            ax.range = (l - pad, h + pad);
            let decades: Vec<f64> = ((ax.range.0.ceil() as i32)..=(ax.range.1.floor() as i32))
                .map(f64::from)
                .collect();
            let thin = decades.len().div_ceil(7).max(1);
            ax.ticks = decades.iter().step_by(thin).copied().collect();
            ax.minor = ((ax.range.0.floor() as i32)..=(ax.range.1.ceil() as i32))
                .flat_map(|d| (1..10).map(move |k| f64::from(d) + f64::from(k).log10()))
                .filter(|c| *c > ax.range.0 && *c < ax.range.1)
                .collect();
            return ax;
        }
        // Linear: an SI prefix (or a power-of-ten factor) for the magnitude.
        let nonzero: Vec<f64> = v.iter().map(|x| x.abs()).filter(|x| *x > 0.0).collect();
        let magnitude = match reference {
            Reference::Max => nonzero.iter().copied().fold(0.0, f64::max),
            Reference::Geometric => {
                let a = nonzero.iter().copied().fold(f64::INFINITY, f64::min);
                let b = nonzero.iter().copied().fold(0.0, f64::max);
                (a * b).sqrt()
            }
        };
        let e = Self::exponent(q.unit, magnitude);
        ax.mul = conv * 10f64.powi(-e);
        ax.unit = Self::unit_string(q.unit, e);
        let (lo, hi) = if v.is_empty() {
            (0.0, 1.0)
        } else {
            (lo * 10f64.powi(-e), hi * 10f64.powi(-e))
        };
        let span = hi - lo;
        let pad = if span > 0.0 {
            0.06 * span
        } else if lo != 0.0 {
            0.1 * lo.abs()
        } else {
            1.0
        };
        ax.range = plot::finite_range(lo - pad, hi + pad);
        let step = nice_step((ax.range.1 - ax.range.0) / 5.0);
        ax.decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
        ax.ticks = linear_ticks(ax.range, step);
        ax
    }

    /// A categorical axis: one slot per label, at coordinates 0, 1, ….
    fn categorical(name: &str, labels: Vec<String>) -> Self {
        let n = labels.len().max(1);
        Axis {
            log: false,
            mul: 1.0,
            unit: String::new(),
            name: name.to_owned(),
            range: (-0.5, n as f64 - 0.5),
            ticks: (0..labels.len()).map(|i| i as f64).collect(),
            minor: Vec::new(),
            decimals: 0,
            categories: Some(labels),
        }
    }

    /// Power of ten shown by the prefix: engineering steps for SI units; for other units
    /// only for magnitudes below 0.01 or from 10⁴ on; none for degrees.
    fn exponent(unit: Unit, magnitude: f64) -> i32 {
        if !(magnitude.is_finite() && magnitude > 0.0) || unit == Unit::Degrees {
            return 0;
        }
        let eng = ((magnitude.log10() / 3.0).floor() as i32) * 3;
        match unit {
            Unit::Si(_) => eng.clamp(-9, 9),
            _ if !(0.01..1e4).contains(&magnitude) => eng,
            _ => 0,
        }
    }

    /// The unit text for a power of ten `e`: "mm", "kN/m", "×10⁻³", "×10³ µs", "°".
    fn unit_string(unit: Unit, e: i32) -> String {
        match unit {
            Unit::Si(u) => {
                let p = SI_PREFIXES
                    .iter()
                    .find(|(x, _)| *x == e)
                    .map_or("", |p| p.1);
                format!("{p}{u}")
            }
            Unit::Degrees => "°".to_owned(),
            Unit::Plain if e == 0 => String::new(),
            Unit::Plain => format!("×{}", pow10_label(e)),
            Unit::Fixed(u) if e == 0 => u.to_owned(),
            Unit::Fixed(u) => format!("×{} {u}", pow10_label(e)),
        }
    }

    /// The unit text of the axis.
    fn unit_text(&self) -> &str {
        &self.unit
    }

    /// The axis description: "name (unit)".
    fn desc(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} ({})", self.name, self.unit)
        }
    }

    /// The coordinate of a value (NaN for a non-positive value on a log axis).
    fn to_coord(&self, v: f64) -> f64 {
        let s = v * self.mul;
        if self.log {
            if s > 0.0 {
                s.log10()
            } else {
                f64::NAN
            }
        } else {
            s
        }
    }

    /// The label of a tick at coordinate `c`.
    fn label(&self, c: f64) -> String {
        if let Some(cats) = &self.categories {
            let i = c.round();
            return if i >= 0.0 && (i as usize) < cats.len() {
                cats[i as usize].clone()
            } else {
                String::new()
            };
        }
        if self.log {
            pow10_label(c.round() as i32)
        } else {
            plot::tick_label(c, self.decimals)
        }
    }

    /// The plotters coordinate of the axis, with its own ticks.
    fn spec(&self) -> Ticked {
        Ticked {
            lo: self.range.0,
            hi: self.range.1,
            ticks: self.ticks.clone(),
            minor: self.minor.clone(),
        }
    }
}

/// A linear plotters coordinate over `lo..hi` whose bold key points (labelled ticks and
/// grid lines) are `ticks` and light ones `minor`; labels come from the chart's formatter.
#[derive(Debug, Clone)]
struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.hi - self.lo;
        let len = f64::from(limit.1 - limit.0);
        if span == 0.0 || !value.is_finite() {
            return limit.0;
        }
        let r = (value - self.lo) / span;
        limit.0 + (len * r + 1e-3).floor() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

// ---------------------------------------------------------------------------------------
// Drawing helpers
// ---------------------------------------------------------------------------------------

/// Marker shapes, one per group.
#[derive(Debug, Clone, Copy)]
enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Pentagon,
}

/// Colour, dash and marker of group `k`.
fn group_style(k: usize) -> (RGBColor, Dash, Marker) {
    const COLORS: [RGBColor; 7] = [
        plot::BLUE,
        plot::VERMILION,
        plot::GREEN,
        plot::ORANGE,
        plot::SKY,
        plot::PURPLE,
        INK,
    ];
    const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Short, Dash::Dotted];
    const MARKERS: [Marker; 6] = [
        Marker::Circle,
        Marker::Square,
        Marker::TriangleUp,
        Marker::Diamond,
        Marker::TriangleDown,
        Marker::Pentagon,
    ];
    (
        COLORS[k % COLORS.len()],
        DASHES[k % DASHES.len()],
        MARKERS[k % MARKERS.len()],
    )
}

/// Vertices of a marker of radius `r` around the origin, px (`None` for a circle).
fn marker_shape(m: Marker, r: f64) -> Option<Vec<(f64, f64)>> {
    let poly = |n: usize, rot: f64, scale: f64| {
        (0..n)
            .map(|k| {
                let a = rot + std::f64::consts::TAU * k as f64 / n as f64;
                (scale * r * a.cos(), scale * r * a.sin())
            })
            .collect()
    };
    use std::f64::consts::FRAC_PI_2;
    match m {
        Marker::Circle => None,
        Marker::Square => Some(vec![
            (-0.9 * r, -0.9 * r),
            (0.9 * r, -0.9 * r),
            (0.9 * r, 0.9 * r),
            (-0.9 * r, 0.9 * r),
        ]),
        Marker::TriangleUp => Some(poly(3, -FRAC_PI_2, 1.25)),
        Marker::TriangleDown => Some(poly(3, FRAC_PI_2, 1.25)),
        Marker::Diamond => Some(poly(4, -FRAC_PI_2, 1.25)),
        Marker::Pentagon => Some(poly(5, -FRAC_PI_2, 1.1)),
    }
}

/// Draws a marker centred at pixel `(x, y)` of `area` (pixel coordinates): filled with
/// `color`, with a white rim that keeps it apart from lines and other markers.
fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    m: Marker,
    color: RGBColor,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    for (r, c) in [(MARKER_R + 2.5, WHITE), (MARKER_R, color)] {
        match marker_shape(m, r) {
            None => area
                .draw(&Circle::new((x, y), r.round() as i32, c.filled()))
                .map_err(e)?,
            Some(pts) => {
                let pts: Vec<(i32, i32)> = pts
                    .iter()
                    .map(|(dx, dy)| (x + dx.round() as i32, y + dy.round() as i32))
                    .collect();
                area.draw(&Polygon::new(pts, c.filled())).map_err(e)?;
            }
        }
    }
    Ok(())
}

/// One legend entry: label, colour, line style (`None`: the marker alone) and marker.
#[derive(Debug, Clone)]
struct LegendEntry {
    label: String,
    color: RGBColor,
    dash: Option<Dash>,
    marker: Marker,
}

/// Draws the sample of a legend entry from `(x, y)`: its line (if any) with its marker
/// in the middle.
fn draw_legend_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entry: &LegendEntry,
    (x, y): (i32, i32),
) -> Result<(), String> {
    if let Some(dash) = entry.dash {
        let pts = [
            (f64::from(x), f64::from(y)),
            (f64::from(x + LEGEND.line_px), f64::from(y)),
        ];
        let style = entry.color.stroke_width(LINE_PX);
        for [a, b] in plot::stroke_pieces(&pts, |p| *p, dash.pattern()) {
            let p = |q: (f64, f64)| (q.0.round() as i32, q.1.round() as i32);
            area.draw(&PathElement::new(vec![p(a), p(b)], style))
                .map_err(|e| e.to_string())?;
        }
    }
    draw_marker(area, (x + LEGEND.line_px / 2, y), entry.marker, entry.color)
}

/// Draws centred text lines at the top of `area`; returns the height used, px.
fn draw_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[(String, u32, RGBColor)],
) -> Result<i32, String> {
    let (w, _) = area.dim_in_pixel();
    let mut y = 0;
    for (text, size, color) in lines {
        let font = (FONT, *size)
            .into_font()
            .color(color)
            .pos(Pos::new(HPos::Center, VPos::Top));
        area.draw(&Text::new(text.as_str(), (w as i32 / 2, y), font))
            .map_err(|e| e.to_string())?;
        y += *size as i32 * 13 / 10;
    }
    Ok(y)
}

/// The mesh style shared by the charts: light grid, thick axes, large labels.
fn style_mesh<'a, DB: DrawingBackend>(
    mesh: &mut plotters::chart::MeshStyle<'a, '_, Ticked, Ticked, DB>,
) {
    mesh.axis_desc_style((FONT, DESC_PX))
        .label_style((FONT, TICK_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(GRID_LIGHT.stroke_width(1))
        .axis_style(INK.stroke_width(2))
        .set_all_tick_mark_size(8)
        .x_labels(64)
        .y_labels(64);
}

// ---------------------------------------------------------------------------------------
// Metric against parameter
// ---------------------------------------------------------------------------------------

/// The picture of [`plot_metric_vs_param`].
struct LineFigure {
    groups: Vec<Group>,
    x: Axis,
    y: Axis,
    /// x coordinate of every level, per group (categorical x axes are dodged).
    xs: Vec<Vec<f64>>,
}

/// Plots `metric` against `param`: one line per value of `group_by` (typically
/// `controller.inner`) through the means at each value of `param`, a shaded min–max band
/// (error bars on a categorical x axis), markers at the means, a legend counting what
/// was left out ("3 NaN", "1 diverged"; see the module docs). Means at an x where no
/// finite value is left are gaps in the line. PNG or SVG by the extension of `path`.
///
/// # Errors
/// [`PlotSweepError::NoColumn`] for unknown names, [`PlotSweepError::Plot`] when the
/// image cannot be drawn or written.
pub fn plot_metric_vs_param(
    summary: &Summary,
    metric: &str,
    param: &str,
    group_by: Option<&str>,
    path: &Path,
) -> Result<(), PlotSweepError> {
    let groups = aggregate(summary, metric, param, group_by)?;
    let levels = summary.levels(param);
    let pq = Quantity::of(param);
    let numeric_x = summary.is_numeric(param) == Some(true);
    let x = if numeric_x {
        let v: Vec<f64> = levels.iter().filter_map(Value::as_f64).collect();
        Axis::numeric(&pq, &v, true, Reference::Max)
    } else {
        let labels = levels.iter().map(|l| group_name(param, l)).collect();
        Axis::categorical(&pq.name, labels)
    };
    let ng = groups.len();
    let xs: Vec<Vec<f64>> = (0..ng)
        .map(|k| {
            levels
                .iter()
                .enumerate()
                .map(|(i, l)| match l.as_f64() {
                    Some(v) if numeric_x => x.to_coord(v),
                    _ => {
                        // Dodge the groups within a category slot.
                        let w = if ng > 1 { 0.5 } else { 0.0 };
                        i as f64 - w / 2.0 + w * k as f64 / (ng.max(2) - 1) as f64
                    }
                })
                .collect()
        })
        .collect();
    let yv: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.points.iter())
        .flat_map(|p| [p.stats.min, p.stats.max, p.stats.mean])
        .collect();
    let y = Axis::numeric(&Quantity::of(metric), &yv, true, Reference::Max);
    let fig = LineFigure { groups, x, y, xs };
    plot::render(path, (WIDTH_PX, HEIGHT_PX), &fig)?;
    Ok(())
}

impl Figure for LineFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (w, _) = root.dim_in_pixel();
        let body = root.margin(10, 6, 6, 6);
        let categorical = self.x.categories.is_some();
        let caption = if categorical {
            "markers: mean over runs · error bars: min–max"
        } else {
            "lines: mean over runs · band: min–max"
        };
        let top = draw_caption(&body, &[(caption.to_owned(), CAPTION_PX, CAPTION_INK)])?;
        let entries: Vec<LegendEntry> = self
            .groups
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let (color, dash, marker) = group_style(k);
                let empty = g.points.iter().all(|p| p.stats.n == 0);
                LegendEntry {
                    label: plot::legend_label(&g.label, empty),
                    color,
                    dash: (!categorical).then_some(dash),
                    marker,
                }
            })
            .collect();
        let (_, body) = body.split_vertically(top + 4);
        let labels: Vec<&str> = entries.iter().map(|e| e.label.as_str()).collect();
        let layout = LEGEND.layout(&body, &labels, w as i32 - 40, w as i32 - 40);
        let (legend, body) = body.split_vertically(LEGEND.height(&layout) + 6);
        LEGEND.draw(&legend, &labels, &layout, 14, |area, k, at| {
            draw_legend_sample(area, &entries[k], at)
        })?;

        let mut chart = ChartBuilder::on(&body)
            .margin(8)
            .margin_right(34)
            .x_label_area_size(104)
            .y_label_area_size(150)
            .build_cartesian_2d(self.x.spec(), self.y.spec())
            .map_err(e)?;
        let (xd, yd) = (self.x.desc(), self.y.desc());
        let xf = |v: &f64| self.x.label(*v);
        let yf = |v: &f64| self.y.label(*v);
        let mut mesh = chart.configure_mesh();
        style_mesh(&mut mesh);
        mesh.x_desc(xd)
            .y_desc(yd)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf);
        if self.x.categories.is_some() {
            mesh.disable_x_mesh();
        }
        mesh.draw().map_err(e)?;

        let yc = |v: f64| self.y.to_coord(v);
        // Bands (or error bars) first, then the lines, then the markers on top.
        for (k, g) in self.groups.iter().enumerate() {
            let (color, _, _) = group_style(k);
            let pts: Vec<(f64, f64, f64)> = g
                .points
                .iter()
                .zip(&self.xs[k])
                .map(|(p, &x)| (x, yc(p.stats.min), yc(p.stats.max)))
                .collect();
            let valid = |p: &(f64, f64, f64)| p.0.is_finite() && p.1.is_finite() && p.2.is_finite();
            for run in pts.split(|p| !valid(p)).filter(|r| !r.is_empty()) {
                if run.len() >= 2 && self.x.categories.is_none() {
                    let poly: Vec<(f64, f64)> = run
                        .iter()
                        .map(|p| (p.0, p.2))
                        .chain(run.iter().rev().map(|p| (p.0, p.1)))
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            poly,
                            color.mix(0.16).filled(),
                        )))
                        .map_err(e)?;
                } else {
                    for &(x, lo, hi) in run {
                        let (px, plo) = chart.backend_coord(&(x, lo));
                        let (_, phi) = chart.backend_coord(&(x, hi));
                        let style = color.stroke_width(3);
                        let cap = 12;
                        for seg in [
                            [(px, plo), (px, phi)],
                            [(px - cap, plo), (px + cap, plo)],
                            [(px - cap, phi), (px + cap, phi)],
                        ] {
                            root.draw(&PathElement::new(seg.to_vec(), style))
                                .map_err(e)?;
                        }
                    }
                }
            }
        }
        for (k, g) in self.groups.iter().enumerate() {
            let (color, dash, _) = group_style(k);
            let mean: Vec<(f64, f64)> = g
                .points
                .iter()
                .zip(&self.xs[k])
                .map(|(p, &x)| (x, yc(p.stats.mean)))
                .collect();
            let style = color.stroke_width(LINE_PX);
            for seg in mean.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                if seg.len() < 2 || self.x.categories.is_some() {
                    continue;
                }
                let to_px = |p: &(f64, f64)| {
                    let (x, y) = chart.backend_coord(p);
                    (f64::from(x), f64::from(y))
                };
                let pieces = plot::stroke_pieces(seg, to_px, dash.pattern());
                chart
                    .draw_series(
                        plot::polylines(pieces, format)
                            .into_iter()
                            .map(|l| PathElement::new(l, style)),
                    )
                    .map_err(e)?;
            }
        }
        for (k, g) in self.groups.iter().enumerate() {
            let (color, _, marker) = group_style(k);
            for (p, &x) in g.points.iter().zip(&self.xs[k]) {
                let y = yc(p.stats.mean);
                if x.is_finite() && y.is_finite() {
                    draw_marker(root, chart.backend_coord(&(x, y)), marker, color)?;
                }
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Heat map
// ---------------------------------------------------------------------------------------

/// Viridis, 11 stops (perceptually uniform, colour-blind safe, prints in grey).
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Viridis at `t` ∈ [0, 1].
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The picture of [`plot_heatmap`].
struct HeatFigure {
    title: String,
    caption: String,
    x: Axis,
    y: Axis,
    /// Colour axis (ticks of the colour bar), over the finite cell means.
    c: Axis,
    /// Colour coordinate range.
    c_range: (f64, f64),
    /// `cells[j][i]`: statistics at x level i, y level j.
    cells: Vec<Vec<Stats>>,
}

/// Plots a heat map of the mean of `metric` over the levels of `param_x` and `param_y`
/// (every other parameter and the seeds pooled in each cell), with a colour bar
/// (viridis; logarithmic when the means are > 0 and span more than two decades), the
/// means written in the cells when the grid is at most 12 × 12, and cells without a
/// finite value grey and hatched. Levels are equally spaced slots labelled with their
/// values. PNG or SVG by the extension of `path`.
///
/// # Errors
/// As [`plot_metric_vs_param`].
pub fn plot_heatmap(
    summary: &Summary,
    metric: &str,
    param_x: &str,
    param_y: &str,
    path: &Path,
) -> Result<(), PlotSweepError> {
    plot_heatmap_where(summary, metric, param_x, param_y, &[], path)
}

/// [`plot_heatmap`] over the runs whose parameters have the given values only (e.g.
/// `&[("controller.inner", "tdc")]`; a number matches an equal number); the condition is
/// stated in the caption.
///
/// # Errors
/// As [`plot_metric_vs_param`], also for an unknown parameter in `only`.
pub fn plot_heatmap_where(
    summary: &Summary,
    metric: &str,
    param_x: &str,
    param_y: &str,
    only: &[(&str, &str)],
    path: &Path,
) -> Result<(), PlotSweepError> {
    let m = summary.need_metric(metric)?;
    let px = summary.need_param(param_x)?;
    let py = summary.need_param(param_y)?;
    let conds: Vec<(usize, &str)> = only
        .iter()
        .map(|(p, v)| summary.need_param(p).map(|i| (i, *v)))
        .collect::<Result<_, _>>()?;
    let runs: Vec<&Run> = summary
        .runs
        .iter()
        .filter(|r| conds.iter().all(|(i, v)| r.params[*i].matches(v)))
        .collect();
    let lx = summary.levels(param_x);
    let ly = summary.levels(param_y);
    let cells: Vec<Vec<Stats>> = ly
        .iter()
        .map(|yv| {
            lx.iter()
                .map(|xv| {
                    Stats::of(
                        runs.iter()
                            .filter(|r| counts(r, metric))
                            .filter(|r| r.params[px].same(xv) && r.params[py].same(yv))
                            .map(|r| r.metrics[m]),
                    )
                })
                .collect()
        })
        .collect();
    let level_axis = |param: &str, levels: &[Value]| {
        let q = Quantity::of(param);
        let nums: Vec<f64> = levels.iter().filter_map(Value::as_f64).collect();
        if nums.len() == levels.len() && !nums.is_empty() {
            let ax = Axis::numeric(&q, &nums, false, Reference::Geometric);
            let labels = nums.iter().map(|&v| sig_label(ax.to_coord(v), 3)).collect();
            let mut cat = Axis::categorical(&q.name, labels);
            cat.unit = ax.unit;
            cat
        } else {
            let labels = levels.iter().map(|l| group_name(param, l)).collect();
            Axis::categorical(&q.name, labels)
        }
    };
    let means: Vec<f64> = cells.iter().flatten().map(|s| s.mean).collect();
    let c = Axis::numeric(&Quantity::of(metric), &means, true, Reference::Max);
    let coords: Vec<f64> = means
        .iter()
        .map(|&v| c.to_coord(v))
        .filter(|v| v.is_finite())
        .collect();
    let lo = coords.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = coords.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let c_range = if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        plot::finite_range(lo, hi)
    } else {
        plot::finite_range(lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
    };
    // Colour-bar ticks inside its range only.
    let mut c = c;
    c.ticks
        .retain(|t| *t >= c_range.0 - 1e-9 && *t <= c_range.1 + 1e-9);
    c.minor.retain(|t| *t >= c_range.0 && *t <= c_range.1);
    if c.ticks.len() < 2 && !c.log {
        let step = nice_step((c_range.1 - c_range.0) / 4.0);
        c.decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
        c.ticks = linear_ticks(c_range, step);
    }

    let counted: Vec<usize> = ly
        .iter()
        .flat_map(|yv| {
            lx.iter().map(|xv| {
                runs.iter()
                    .filter(|r| counts(r, metric))
                    .filter(|r| r.params[px].same(xv) && r.params[py].same(yv))
                    .count()
            })
        })
        .collect();
    let (nmin, nmax) = (
        counted.iter().copied().min().unwrap_or(0),
        counted.iter().copied().max().unwrap_or(0),
    );
    let mut caption = if nmin == nmax {
        format!("mean over {nmin} runs per cell")
    } else {
        format!("mean over {nmin}–{nmax} runs per cell")
    };
    let n_div = runs
        .iter()
        .filter(|r| r.status == Status::Diverged && !counts(r, metric))
        .count();
    let n_failed = runs.iter().filter(|r| r.status == Status::Failed).count();
    for (n, what) in [(n_div, "diverged"), (n_failed, "failed")] {
        if n > 0 {
            caption.push_str(&format!(", {n} {what} left out"));
        }
    }
    if cells.iter().flatten().any(|s| s.n == 0) {
        caption.push_str(" · hatched: no value");
    }
    let mut title = Quantity::of(metric).name;
    let cond: Vec<String> = only
        .iter()
        .map(|(p, v)| {
            let q = Quantity::of(p);
            let val = summary
                .levels(p)
                .into_iter()
                .find(|l| l.matches(v))
                .map_or_else(|| (*v).to_owned(), |l| group_name(p, &l));
            if q.name == "inner loop" {
                val
            } else {
                format!("{} = {val}", q.name)
            }
        })
        .collect();
    if !cond.is_empty() {
        title = format!("{title}: {}", cond.join(", "));
    }
    let fig = HeatFigure {
        title,
        caption,
        x: level_axis(param_x, &lx),
        y: level_axis(param_y, &ly),
        c,
        c_range,
        cells,
    };
    plot::render(path, (WIDTH_PX, HEATMAP_HEIGHT_PX), &fig)?;
    Ok(())
}

/// Diagonal hatch segments of the unit cell at `(i, j)` (cell centred on the integers).
fn hatch(i: f64, j: f64) -> Vec<[(f64, f64); 2]> {
    (-3..=3)
        .map(|k| f64::from(k) * 0.3)
        .filter_map(|c| {
            // u − v = c inside [0, 1]².
            let (u0, u1) = (c.max(0.0), (1.0 + c).min(1.0));
            (u1 - u0 > 1e-6).then_some([
                (i - 0.5 + u0, j - 0.5 + u0 - c),
                (i - 0.5 + u1, j - 0.5 + u1 - c),
            ])
        })
        .collect()
}

impl Figure for HeatFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _format: ImageFormat,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let body = root.margin(10, 6, 6, 6);
        let top = draw_caption(
            &body,
            &[
                (self.title.clone(), DESC_PX, INK),
                (self.caption.clone(), CAPTION_PX, CAPTION_INK),
            ],
        )?;
        let (_, body) = body.split_vertically(top + 8);
        let (bw, _) = body.dim_in_pixel();
        let bar_w = 220;
        let (left, right) = body.split_horizontally(bw as i32 - bar_w);
        let (top_m, x_area) = (10, 104);

        let mut chart = ChartBuilder::on(&left)
            .margin(top_m)
            .margin_right(16)
            .x_label_area_size(x_area)
            .y_label_area_size(180)
            .build_cartesian_2d(self.x.spec(), self.y.spec())
            .map_err(e)?;
        let (xd, yd) = (self.x.desc(), self.y.desc());
        let xf = |v: &f64| self.x.label(*v);
        let yf = |v: &f64| self.y.label(*v);
        let mut mesh = chart.configure_mesh();
        style_mesh(&mut mesh);
        mesh.disable_mesh()
            .x_desc(xd)
            .y_desc(yd)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf);
        mesh.draw().map_err(e)?;

        let span = (self.c_range.1 - self.c_range.0).max(f64::MIN_POSITIVE);
        let t_of = |v: f64| (self.c.to_coord(v) - self.c_range.0) / span;
        let nx = self.cells.first().map_or(0, Vec::len);
        let ny = self.cells.len();
        let (p00, p11) = (
            chart.backend_coord(&(-0.5, -0.5)),
            chart.backend_coord(&(0.5, 0.5)),
        );
        let (cell_w, cell_h) = ((p11.0 - p00.0).abs(), (p11.1 - p00.1).abs());
        let text_px = (cell_h / 3).min(cell_w / 5).clamp(14, 30) as u32;
        let label_cells = nx <= 12 && ny <= 12 && cell_w >= 50;
        for (j, row) in self.cells.iter().enumerate() {
            for (i, s) in row.iter().enumerate() {
                let (x, y) = (i as f64, j as f64);
                let rect = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
                if s.n == 0 || !self.c.to_coord(s.mean).is_finite() {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(rect, NAN_FILL.filled())))
                        .map_err(e)?;
                    chart
                        .draw_series(
                            hatch(x, y).into_iter().map(|seg| {
                                PathElement::new(seg.to_vec(), NAN_HATCH.stroke_width(2))
                            }),
                        )
                        .map_err(e)?;
                } else {
                    let col = viridis(t_of(s.mean));
                    chart
                        .draw_series(std::iter::once(Rectangle::new(rect, col.filled())))
                        .map_err(e)?;
                    if label_cells {
                        let lum = 0.2126 * f64::from(col.0)
                            + 0.7152 * f64::from(col.1)
                            + 0.0722 * f64::from(col.2);
                        let ink = if lum < 128.0 { WHITE } else { INK };
                        let font = (FONT, text_px)
                            .into_font()
                            .color(&ink)
                            .pos(Pos::new(HPos::Center, VPos::Center));
                        let text = if self.c.log {
                            sig_label(s.mean * self.c.mul, 2)
                        } else {
                            sig_label(self.c.to_coord(s.mean), 3)
                        };
                        chart
                            .draw_series(std::iter::once(Text::new(text, (x, y), font)))
                            .map_err(e)?;
                    }
                }
                chart
                    .draw_series(std::iter::once(Rectangle::new(rect, WHITE.stroke_width(2))))
                    .map_err(e)?;
            }
        }

        // Colour bar, aligned with the plotting area of the map.
        let mut bar = ChartBuilder::on(&right)
            .margin_top(top_m)
            .margin_bottom(top_m + x_area)
            .margin_left(14)
            .margin_right(6)
            .set_label_area_size(LabelAreaPosition::Right, 150)
            .build_cartesian_2d(
                Ticked {
                    lo: 0.0,
                    hi: 1.0,
                    ticks: Vec::new(),
                    minor: Vec::new(),
                },
                Ticked {
                    lo: self.c_range.0,
                    hi: self.c_range.1,
                    ticks: self.c.ticks.clone(),
                    minor: self.c.minor.clone(),
                },
            )
            .map_err(e)?;
        let cd = self.c.desc();
        let cf = |v: &f64| self.c.label(*v);
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .axis_desc_style((FONT, DESC_PX))
            .label_style((FONT, TICK_PX))
            .axis_style(INK.stroke_width(2))
            .set_all_tick_mark_size(10)
            .y_labels(64)
            .y_desc(cd)
            .y_label_formatter(&cf)
            .draw()
            .map_err(e)?;
        let steps = 128;
        bar.draw_series((0..steps).map(|k| {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            let c0 = self.c_range.0 + a * span;
            let c1 = self.c_range.0 + b * span;
            Rectangle::new([(0.0, c0), (1.0, c1)], viridis((a + b) / 2.0).filled())
        }))
        .map_err(e)?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, self.c_range.0), (1.0, self.c_range.1)],
            INK.stroke_width(2),
        )))
        .map_err(e)?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Whole sweeps and runs
// ---------------------------------------------------------------------------------------

/// A file-name-safe form of a name: `plan.table_position_m[2]` → `plan.table_position_m_2`.
fn slug(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect();
    t.trim_matches('_').to_owned()
}

/// The metrics [`plot_all`] draws for a summary: those of [`DEFAULT_METRICS`] it has
/// with some finite, non-zero value over the runs that count, then `diverged` when some
/// run diverged.
#[must_use]
pub fn default_metrics(summary: &Summary) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = DEFAULT_METRICS
        .iter()
        .copied()
        .filter(|m| {
            let v = summary.counted_values(m);
            v.iter().any(|x| x.is_finite()) && v.iter().any(|x| x.is_finite() && *x != 0.0)
        })
        .collect();
    if summary.metric_index("diverged").is_some()
        && summary.runs.iter().any(|r| r.status == Status::Diverged)
    {
        out.push("diverged");
    }
    out
}

/// Draws the standard plots of a sweep into `out_dir` (created if needed), each as PNG
/// and SVG:
/// - for every swept numeric parameter ([`Summary::swept_numeric_params`]) × every metric
///   of [`default_metrics`]: `{metric}_vs_{param}` by [`plot_metric_vs_param`], grouped
///   by [`GROUP_PARAM`] when the summary has it;
/// - when there are at least two swept numeric parameters, for every such metric a heat
///   map over the first two, `heatmap_{metric}_{x}_{y}`, one per value of
///   [`GROUP_PARAM`] (`…_{value}`) when the summary has it.
///
/// Returns the files written, in order.
///
/// # Errors
/// Reading the summary, creating the folder, drawing.
pub fn plot_all(summary_path: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    let summary = read_summary(summary_path)?;
    let group = summary.param_index(GROUP_PARAM).map(|_| GROUP_PARAM);
    let params = summary.swept_numeric_params();
    let metrics = default_metrics(&summary);
    // say why there is nothing to draw before creating anything
    let why = if params.is_empty() {
        Some(if summary.params.is_empty() {
            "the sweep has no swept parameter".to_string()
        } else {
            format!(
                "no swept parameter takes two or more numeric values (the axes: {})",
                summary.params.join(", ")
            )
        })
    } else if metrics.is_empty() {
        let ok = summary
            .runs
            .iter()
            .filter(|r| r.status == Status::Ok)
            .count();
        Some(format!(
            "no metric has a finite, non-zero value in a run that finished ok \
             ({ok} of {} runs finished ok)",
            summary.runs.len()
        ))
    } else {
        None
    };
    if let Some(why) = why {
        return Err(PlotSweepError::Nothing {
            path: summary_path.to_owned(),
            why,
        });
    }
    std::fs::create_dir_all(out_dir).map_err(|source| PlotSweepError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let mut written = Vec::new();
    let both = |stem: String| {
        [ImageFormat::Png, ImageFormat::Svg]
            .map(|f| out_dir.join(format!("{stem}.{}", f.extension())))
    };
    for m in &metrics {
        for p in &params {
            for path in both(format!("{m}_vs_{}", slug(p))) {
                plot_metric_vs_param(&summary, m, p, group, &path)?;
                written.push(path);
            }
        }
    }
    if let [px, py, ..] = params[..] {
        for m in &metrics {
            let stem = format!("heatmap_{m}_{}_{}", slug(px), slug(py));
            match group {
                Some(g) => {
                    for level in summary.levels(g) {
                        let text = level.to_string();
                        for path in both(format!("{stem}_{}", slug(&text))) {
                            plot_heatmap_where(&summary, m, px, py, &[(g, text.as_str())], &path)?;
                            written.push(path);
                        }
                    }
                }
                None => {
                    for path in both(stem.clone()) {
                        plot_heatmap(&summary, m, px, py, &path)?;
                        written.push(path);
                    }
                }
            }
        }
    }
    written.extend(crate::plot::zwidth::plot_zwidth_maps(&summary, out_dir)?);
    Ok(written)
}

/// The target impedance of a run from the `[impedance]` section of its copied
/// `scenario.toml` (`mass_kg`, `damping_n_s_m`, `stiffness_n_m`, `active`), the task frame
/// from the planned table tilt (`plan.table_rpy_rad`, else `table.rpy_rad`); `None` when
/// the file or the gains are missing.
fn impedance_target(doc: &toml::Table) -> Option<MetricsConfig> {
    let v3 = |t: &toml::Table, k: &str| -> Option<Vector3<f64>> {
        let a = t.get(k)?.as_array()?;
        let v: Vec<f64> = a
            .iter()
            .filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
            .collect();
        (v.len() == 3 && a.len() == 3).then(|| Vector3::new(v[0], v[1], v[2]))
    };
    let imp = doc.get("impedance")?.as_table()?;
    let (m, k) = (v3(imp, "mass_kg")?, v3(imp, "stiffness_n_m")?);
    let b = v3(imp, "damping_n_s_m").or_else(|| {
        let z = v3(imp, "damping_ratio")?;
        let k_env = imp
            .get("damping_ratio_env_stiffness_n_m")
            .and_then(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
            .unwrap_or(0.0);
        Some(Vector3::from(crate::scenario::damping_from_ratio(
            m.into(),
            k.into(),
            z.into(),
            k_env,
        )))
    })?;
    let mut cfg = MetricsConfig::new(m, b, k);
    if let Some(a) = imp.get("active").and_then(|a| a.as_array()) {
        let b: Vec<bool> = a.iter().filter_map(toml::Value::as_bool).collect();
        if b.len() == 3 {
            cfg.active = [b[0], b[1], b[2]];
        }
    }
    let section = |s: &str, k: &str| doc.get(s).and_then(|t| t.as_table()).and_then(|t| v3(t, k));
    let rpy = section("plan", "table_rpy_rad")
        .or_else(|| section("table", "rpy_rad"))
        .unwrap_or_else(Vector3::zeros);
    cfg.task_rot = Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z);
    Some(cfg)
}

/// Re-draws the time-series plots of one run from `run_dir/trace.csv` into `run_dir`,
/// each as PNG and SVG: `position`, `force`, `wrench` and `impedance_error` (the
/// residual panel with the target impedance of `run_dir/scenario.toml` when it has an
/// `[impedance]` section). The title is the scenario's `name` (and the folder's name
/// when it differs, as for the runs of a sweep). Returns the files written.
///
/// # Errors
/// [`PlotSweepError::Trace`] when `trace.csv` cannot be read, [`PlotSweepError::Plot`]
/// when a plot cannot be written.
pub fn replot_run(run_dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    let trace = read::read_csv_file(&run_dir.join("trace.csv"))?;
    let doc: Option<toml::Table> = std::fs::read_to_string(run_dir.join("scenario.toml"))
        .ok()
        .and_then(|t| t.parse().ok());
    let dir_name = run_dir
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_default();
    let name = doc
        .as_ref()
        .and_then(|d| d.get("name"))
        .and_then(toml::Value::as_str)
        .map(str::to_owned);
    let title = match name {
        Some(n) if !dir_name.is_empty() && n != dir_name => format!("{n} ({dir_name})"),
        Some(n) => n,
        None => dir_name,
    };
    let target = doc.as_ref().and_then(impedance_target);
    let mut written = Vec::new();
    for f in [ImageFormat::Png, ImageFormat::Svg] {
        let p = |stem: &str| run_dir.join(format!("{stem}.{}", f.extension()));
        let path = p("position");
        plot::plot_position(&trace, &path, &title)?;
        written.push(path);
        let path = p("force");
        plot::plot_force(&trace, &path, &title)?;
        written.push(path);
        let path = p("wrench");
        plot::plot_wrench_true_vs_measured(&trace, &path, &title)?;
        written.push(path);
        let path = p("impedance_error");
        plot::plot_impedance_error_with(&trace, target.as_ref(), &path, &title)?;
        written.push(path);
    }
    Ok(written)
}

/// What `implab plot <dir>` draws: [`plot_all`] of `dir/summary.csv` into `dir/plots`
/// when it exists, [`replot_run`] of `dir` when it has a `trace.csv`, and of every
/// sub-folder with a `trace.csv` (the runs of a sweep written with `--trace`). Returns
/// the files written.
///
/// # Errors
/// As [`plot_all`] and [`replot_run`]; [`PlotSweepError::Io`] when `dir` cannot be listed.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    let mut written = Vec::new();
    // a summary with nothing to plot is an error unless the runs' traces are there
    let mut nothing = None;
    if dir.join("summary.csv").is_file() {
        match plot_sweep_dir(dir) {
            Ok(w) => written.extend(w),
            Err(e @ PlotSweepError::Nothing { .. }) => nothing = Some(e),
            Err(e) => return Err(e),
        }
    }
    if dir.join("trace.csv").is_file() {
        written.extend(replot_run(dir)?);
    }
    let io = |source| PlotSweepError::Io {
        path: dir.to_owned(),
        source,
    };
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("trace.csv").is_file())
        .collect();
    subs.sort();
    for s in subs {
        written.extend(replot_run(&s)?);
    }
    match nothing {
        Some(e) if written.is_empty() => Err(e),
        _ => Ok(written),
    }
}

/// The plots of a sweep folder's `summary.csv` into `dir/plots/` (metric against
/// parameter, heat maps, Z-width maps, and the Bode plots of runs that wrote an FRF):
/// what a sweep draws when it finishes. The runs' own folders are left alone.
///
/// # Errors
/// [`PlotSweepError::Nothing`] when no figure can be drawn (the sweep varies nothing
/// numeric), or reading the summary or writing a plot.
pub fn plot_sweep_dir(dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    let summary = dir.join("summary.csv");
    let plots = dir.join("plots");
    let mut written = Vec::new();
    let mut nothing = None;
    match plot_all(&summary, &plots) {
        Ok(w) => written.extend(w),
        Err(e @ PlotSweepError::Nothing { .. }) => nothing = Some(e),
        Err(e) => return Err(e),
    }
    written.extend(crate::plot::bode::plot_sweep_bode(
        &read_summary(&summary)?,
        dir,
        &plots,
    )?);
    match nothing {
        Some(e) if written.is_empty() => Err(e),
        _ => Ok(written),
    }
}

/// How figures show a value of the swept `param`: a setting's one label
/// (`controller.inner = tdc_pid` → `TDC-PID`, see [`crate::kinds`]), any other
/// category as it is, a number as written.
#[must_use]
pub fn value_label(param: &str, value: &Value) -> String {
    match value {
        Value::Cat(s) => crate::kinds::label_of(param, s).map_or_else(|| s.clone(), str::to_owned),
        Value::Num(_) => value.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Trace;
    use nalgebra::Vector6;

    const CONTROLLERS: [&str; 3] = ["tdc", "tdc_pid", "joint_pid"];
    const STIFFNESS: [f64; 4] = [1e3, 1e4, 1e5, 1e6];
    const HEIGHTS: [f64; 3] = [0.09, 0.1, 0.11];

    /// The metric of the synthetic sweep: grows with log k_e, differs per controller and
    /// height, ± 10 % between the two seeds.
    fn imp_track(c: usize, k: f64, h: f64, seed: u64) -> f64 {
        let base = 1e-4 * (1.0 + c as f64) * (1.0 + k.log10() - 3.0) * (1.0 + 10.0 * (h - 0.1));
        base * if seed == 1 { 0.9 } else { 1.1 }
    }

    /// The header of the synthetic summary, as the sweep writes it.
    fn header() -> Vec<String> {
        crate::sweep::header(&[
            "controller.inner".to_string(),
            "table.stiffness_n_m".to_string(),
            "plan.table_position_m[2]".to_string(),
        ])
    }

    /// 3 controllers × 4 stiffness values × 3 heights × 2 seeds; run 5 has a NaN
    /// `imp_track_rms_m`, run 3 diverged (its metrics are garbage), run 50 failed.
    fn synthetic_csv() -> String {
        let h = header();
        let mut rows = vec![h.clone()];
        let mut id = 0;
        for (c, ctrl) in CONTROLLERS.iter().enumerate() {
            for &k in &STIFFNESS {
                for &z in &HEIGHTS {
                    for seed in [1u64, 2] {
                        let status = match id {
                            3 => "diverged",
                            50 => "failed",
                            _ => "ok",
                        };
                        let mut row = vec![
                            format!("run_{id:04}"),
                            seed.to_string(),
                            status.to_owned(),
                            (*ctrl).to_owned(),
                            format!("{k}"),
                            format!("{z}"),
                        ];
                        for name in &h[6..h.len() - 1] {
                            let v = match name.as_str() {
                                "imp_track_rms_m" if id == 5 => f64::NAN,
                                _ if id == 3 => 1e3,
                                _ if id == 50 => f64::NAN,
                                "imp_track_rms_m" => imp_track(c, k, z, seed),
                                "force_err_rms_n" => 0.5 + c as f64 + 1e-6 * k.sqrt(),
                                "impact_peak_n" => 10.0 + 3.0 * k.log10() * (1.0 + c as f64),
                                "imp_resid_rel" => 0.02 * (1.0 + c as f64) * (z / 0.1),
                                "imp_resid_rms_n" => 1e-6 * k * (1.0 + c as f64) * seed as f64,
                                "diverged" => 0.0,
                                _ => f64::NAN,
                            };
                            row.push(format!("{v}"));
                        }
                        let v = |n: &str| h.iter().position(|x| x == n).unwrap();
                        if id == 3 {
                            row[v("diverged")] = "1".into();
                        }
                        row.push(match id {
                            3 => "t = 1.2340 s: joint 3 speed 99 rad/s, limit 10".into(),
                            50 => "crashed: no scene".into(),
                            _ => String::new(),
                        });
                        rows.push(row);
                        id += 1;
                    }
                }
            }
        }
        crate::record::csv_text(rows)
    }

    fn tmp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("implab-plot-sweep-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn keep() -> bool {
        std::env::var_os("IMPLAB_KEEP_PLOTS").is_some()
    }

    /// PNG signature, IHDR size, IEND, more than 10 kB.
    fn check_png(path: &Path, size: (u32, u32)) {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            bytes.len() > 10_000,
            "{}: {} bytes",
            path.display(),
            bytes.len()
        );
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), size, "{}", path.display());
        assert_eq!(&bytes[bytes.len() - 8..bytes.len() - 4], b"IEND");
    }

    /// Text starting with `<svg` or `<?xml`, closed, with text elements.
    fn check_svg(path: &Path) {
        let text = std::fs::read_to_string(path).unwrap();
        let t = text.trim_start();
        assert!(
            t.starts_with("<svg") || t.starts_with("<?xml"),
            "{}",
            &t[..60.min(t.len())]
        );
        assert!(t.trim_end().ends_with("</svg>"));
        assert!(t.contains("<text"), "no text in {}", path.display());
    }

    fn summary() -> Summary {
        Summary::parse(&synthetic_csv(), Path::new("synthetic.csv")).unwrap()
    }

    #[test]
    fn reads_the_summary_typed() {
        let s = summary();
        assert_eq!(
            s.param_names(),
            [
                "controller.inner",
                "table.stiffness_n_m",
                "plan.table_position_m[2]"
            ]
        );
        assert_eq!(s.is_numeric("controller.inner"), Some(false));
        assert_eq!(s.is_numeric("table.stiffness_n_m"), Some(true));
        assert_eq!(s.is_numeric("nope"), None);
        assert_eq!(
            s.metric_names().first().map(String::as_str),
            Some(FIRST_METRIC)
        );
        assert!(s.metric_names().iter().any(|m| m == "diverged"));
        assert!(!s.metric_names().iter().any(|m| m == "diverge_reason"));
        assert_eq!(s.note_names(), ["diverge_reason"]);
        assert_eq!(s.runs().len(), 72);
        let r9 = &s.runs()[3];
        assert_eq!(r9.status, Status::Diverged);
        assert_eq!(s.metric(r9, "diverged"), Some(1.0));
        assert_eq!(
            s.note(r9, "diverge_reason"),
            Some("t = 1.2340 s: joint 3 speed 99 rad/s, limit 10")
        );
        assert_eq!(s.runs()[50].status, Status::Failed);
        assert_eq!(s.runs()[3].seed, 2);
        assert_eq!(s.runs()[3].run_id, "run_0003");
        assert!(s.metric(&s.runs()[5], "imp_track_rms_m").unwrap().is_nan());
        assert_eq!(
            s.param(&s.runs()[0], "controller.inner"),
            Some(&Value::Cat("tdc".into()))
        );
        let levels: Vec<f64> = s
            .levels("table.stiffness_n_m")
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(levels, STIFFNESS);
        assert_eq!(
            s.levels("controller.inner"),
            CONTROLLERS.map(|c| Value::Cat(c.into())).to_vec()
        );
        assert_eq!(
            s.swept_numeric_params(),
            ["table.stiffness_n_m", "plan.table_position_m[2]"]
        );
    }

    #[test]
    fn groups_and_means() {
        let s = summary();
        let g = aggregate(
            &s,
            "imp_track_rms_m",
            "table.stiffness_n_m",
            Some("controller.inner"),
        )
        .unwrap();
        assert_eq!(g.len(), 3);
        assert_eq!(
            g.iter().map(|g| g.label.as_str()).collect::<Vec<_>>(),
            ["TDC (1 NaN, 1 diverged)", "TDC-PID", "joint PID (1 failed)"]
        );
        assert_eq!((g[0].n_nan, g[0].n_diverged, g[0].n_failed), (1, 1, 0));
        for (c, grp) in g.iter().enumerate() {
            assert_eq!(grp.points.len(), 4);
            for (p, &k) in grp.points.iter().zip(&STIFFNESS) {
                assert_eq!(p.x, Value::Num(k));
                // Runs of this cell that count: every height and seed, less the NaN,
                // diverged and failed ones.
                let ids: Vec<usize> = (0..6)
                    .map(|j| {
                        let ki = STIFFNESS.iter().position(|&x| x == k).unwrap();
                        c * 24 + ki * 6 + j
                    })
                    .collect();
                let vals: Vec<f64> = ids
                    .iter()
                    .filter(|&&id| id != 5 && id != 3 && id != 50)
                    .map(|&id| {
                        let j = id % 6;
                        imp_track(c, k, HEIGHTS[j / 2], 1 + (j % 2) as u64)
                    })
                    .collect();
                let want = vals.iter().sum::<f64>() / vals.len() as f64;
                assert_eq!(p.stats.n, vals.len(), "controller {c}, k {k}");
                assert!(
                    (p.stats.mean - want).abs() < 1e-15,
                    "{} vs {want}",
                    p.stats.mean
                );
                let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert_eq!((p.stats.min, p.stats.max), (lo, hi));
                assert!(p.stats.std > 0.0);
            }
        }
        // Run 5 (NaN) and run 3 (diverged) are both at TDC, k = 1e3: 4 runs left.
        assert_eq!(g[0].points[0].stats.n, 4);
        // The diverged run counts for `diverged` itself: 1 of 6 there.
        let d = aggregate(
            &s,
            "diverged",
            "table.stiffness_n_m",
            Some("controller.inner"),
        )
        .unwrap();
        assert!((d[0].points[0].stats.mean - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(d[0].label, "TDC");
        assert_eq!(d[2].label, "joint PID (1 failed)");
        // Ungrouped: one curve over all runs.
        let u = aggregate(&s, "force_err_rms_n", "plan.table_position_m[2]", None).unwrap();
        assert_eq!(u.len(), 1);
        assert_eq!(u[0].label, "all runs (1 diverged, 1 failed)");
        assert_eq!(u[0].points.len(), 3);
        assert_eq!(u[0].points.iter().map(|p| p.stats.n).sum::<usize>(), 70);
        // Against a categorical parameter.
        let c = aggregate(&s, "force_err_rms_n", "controller.inner", None).unwrap();
        assert_eq!(c[0].points.len(), 3);
        assert!(
            (c[0].points[1].stats.mean
                - (1.5 + 1e-6 * STIFFNESS.iter().map(|k| k.sqrt()).sum::<f64>() / 4.0))
                .abs()
                < 1e-12
        );
        // Unknown names.
        assert!(matches!(
            aggregate(&s, "nope", "table.stiffness_n_m", None),
            Err(PlotSweepError::NoColumn { kind: "metric", .. })
        ));
        assert!(matches!(
            aggregate(&s, "imp_track_rms_m", "nope", None),
            Err(PlotSweepError::NoColumn {
                kind: "parameter",
                ..
            })
        ));
    }

    #[test]
    fn bad_summaries_are_named() {
        let o = Path::new("s.csv");
        let e = Summary::parse("run_id,seed,status,a,imp_track_rms_m\n", o).unwrap_err();
        assert!(e.to_string().contains(FIRST_METRIC), "{e}");
        let e = Summary::parse("id,seed,status,free_track_rms_m\n", o).unwrap_err();
        assert!(e.to_string().contains("run_id"), "{e}");
        let e =
            Summary::parse("run_id,seed,status,free_track_rms_m\nr,1,weird,0\n", o).unwrap_err();
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("weird"),
            "{e}"
        );
        let e = Summary::parse("run_id,seed,status,free_track_rms_m\nr,x,ok,0\n", o).unwrap_err();
        assert!(e.to_string().contains("seed"), "{e}");
        // No parameter at all, an empty metric cell.
        let s = Summary::parse(
            "run_id,seed,status,free_track_rms_m,diverged\nr,1,ok,,0\n",
            o,
        )
        .unwrap();
        assert!(s.param_names().is_empty());
        assert!(s.metric(&s.runs()[0], FIRST_METRIC).unwrap().is_nan());
    }

    #[test]
    fn units_and_names() {
        let q = Quantity::of("table.stiffness_n_m");
        assert_eq!(
            (q.name.as_str(), q.unit),
            ("table stiffness k_e", Unit::Si("N/m"))
        );
        let q = Quantity::of("table.rpy_rad[0]");
        assert_eq!((q.name.as_str(), q.unit), ("table roll", Unit::Degrees));
        let q = Quantity::of("plan.table_position_m[2]");
        assert_eq!(
            (q.name.as_str(), q.unit),
            ("planned table position z", Unit::Si("m"))
        );
        assert_eq!(Quantity::of("force_overshoot_pct").unit, Unit::Fixed("%"));
        assert_eq!(Quantity::of("ctrl_tick_p99_us").unit, Unit::Fixed("µs"));
        assert_eq!(Quantity::of("table.damping_n_s_m").unit, Unit::Si("N·s/m"));
        assert_eq!(Quantity::of("impact_peak_n").unit, Unit::Si("N"));
        assert_eq!(Quantity::of("force_settle_s").unit, Unit::Si("s"));
        assert_eq!(Quantity::of("imp_resid_rel").unit, Unit::Plain);
        assert_eq!(Quantity::of("sensor.noise_scale").unit, Unit::Plain);
        assert_eq!(
            Quantity::of("sensor.noise_scale").name,
            "sensor noise scale"
        );

        // Linear metres get a prefix; wide positive spans go logarithmic.
        let q = Quantity::of("imp_track_rms_m");
        let ax = Axis::numeric(&q, &[1e-4, 3e-4], true, Reference::Max);
        assert!(!ax.log);
        assert_eq!(ax.desc(), "RMS ‖p − p_r‖ in contact (µm)");
        assert!((ax.to_coord(3e-4) - 300.0).abs() < 1e-9);
        let ax = Axis::numeric(
            &Quantity::of("table.stiffness_n_m"),
            &STIFFNESS,
            true,
            Reference::Max,
        );
        assert!(ax.log);
        assert_eq!(ax.desc(), "table stiffness k_e (N/m)");
        assert_eq!(ax.ticks, [3.0, 4.0, 5.0, 6.0]);
        assert_eq!(ax.label(4.0), "10⁴");
        assert_eq!(pow10_label(-4), "10⁻⁴");
        // Two decades exactly stay linear; a zero prevents log.
        assert!(!Axis::numeric(&q, &[1e-4, 1e-2], true, Reference::Max).log);
        assert!(!Axis::numeric(&q, &[0.0, 1e-6, 1e-2], true, Reference::Max).log);
        // Degrees, ratios with a power-of-ten factor.
        let ax = Axis::numeric(
            &Quantity::of("table.rpy_rad[1]"),
            &[-0.0523599, 0.0523599],
            true,
            Reference::Max,
        );
        assert_eq!(ax.desc(), "table pitch (°)");
        assert!((ax.to_coord(0.0523599) - 3.0).abs() < 1e-4);
        let ax = Axis::numeric(
            &Quantity::of("imp_resid_rel"),
            &[0.002, 0.006],
            true,
            Reference::Max,
        );
        assert_eq!(ax.unit_text(), "×10⁻³");
        // Level labels over decades use the geometric prefix.
        let ax = Axis::numeric(
            &Quantity::of("table.stiffness_n_m"),
            &STIFFNESS,
            false,
            Reference::Geometric,
        );
        assert_eq!(ax.unit_text(), "kN/m");
        assert_eq!(sig_label(ax.to_coord(1e3), 3), "1");
        assert_eq!(sig_label(ax.to_coord(3162.3), 3), "3.16");
        assert_eq!(sig_label(-0.0123456, 3), "−0.0123");
        assert_eq!(slug("plan.table_position_m[2]"), "plan.table_position_m_2");
        assert_eq!(nice_step(0.23), 0.2);
        assert_eq!(nice_step(37.0), 50.0);
    }

    #[test]
    fn writes_line_plots_and_heat_maps() {
        let s = summary();
        let dir = tmp_dir("plots");
        for ext in ["png", "svg"] {
            let p = dir.join(format!("imp_track_vs_k.{ext}"));
            plot_metric_vs_param(
                &s,
                "imp_track_rms_m",
                "table.stiffness_n_m",
                Some("controller.inner"),
                &p,
            )
            .unwrap();
            let q = dir.join(format!("force_vs_height.{ext}"));
            plot_metric_vs_param(&s, "force_err_rms_n", "plan.table_position_m[2]", None, &q)
                .unwrap();
            let r = dir.join(format!("force_vs_ctrl.{ext}"));
            plot_metric_vs_param(&s, "force_err_rms_n", "controller.inner", None, &r).unwrap();
            let hm = dir.join(format!("heat.{ext}"));
            plot_heatmap_where(
                &s,
                "imp_track_rms_m",
                "table.stiffness_n_m",
                "plan.table_position_m[2]",
                &[("controller.inner", "tdc")],
                &hm,
            )
            .unwrap();
            // Over three decades: logarithmic y axis and colour scale.
            let lg = dir.join(format!("resid_vs_k.{ext}"));
            plot_metric_vs_param(
                &s,
                "imp_resid_rms_n",
                "table.stiffness_n_m",
                Some("controller.inner"),
                &lg,
            )
            .unwrap();
            let hl = dir.join(format!("heat_log.{ext}"));
            plot_heatmap(
                &s,
                "imp_resid_rms_n",
                "table.stiffness_n_m",
                "controller.inner",
                &hl,
            )
            .unwrap();
            let hm2 = dir.join(format!("heat_all.{ext}"));
            plot_heatmap(
                &s,
                "impact_peak_n",
                "table.stiffness_n_m",
                "controller.inner",
                &hm2,
            )
            .unwrap();
            if ext == "png" {
                for f in [&p, &q, &r, &lg] {
                    check_png(f, (WIDTH_PX, HEIGHT_PX));
                }
                for f in [&hm, &hm2, &hl] {
                    check_png(f, (WIDTH_PX, HEATMAP_HEIGHT_PX));
                }
            } else {
                for f in [&p, &q, &r, &lg, &hm, &hm2, &hl] {
                    check_svg(f);
                }
            }
        }
        // A metric with no finite value still plots (marked "no data").
        let p = dir.join("empty.png");
        plot_metric_vs_param(
            &s,
            "k_id_rel_err",
            "table.stiffness_n_m",
            Some("controller.inner"),
            &p,
        )
        .unwrap();
        check_png(&p, (WIDTH_PX, HEIGHT_PX));
        let p = dir.join("empty_heat.png");
        plot_heatmap(
            &s,
            "k_id_rel_err",
            "table.stiffness_n_m",
            "plan.table_position_m[2]",
            &p,
        )
        .unwrap();
        check_png(&p, (WIDTH_PX, HEATMAP_HEIGHT_PX));
        // Unknown names and unwritable paths are errors.
        assert!(matches!(
            plot_heatmap(&s, "imp_track_rms_m", "nope", "controller.inner", &p),
            Err(PlotSweepError::NoColumn { .. })
        ));
        let bad = dir.join("no/such/dir.png");
        assert!(matches!(
            plot_metric_vs_param(&s, "imp_track_rms_m", "table.stiffness_n_m", None, &bad),
            Err(PlotSweepError::Plot(_))
        ));
        if !keep() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    #[test]
    fn plot_all_draws_the_default_set() {
        let dir = tmp_dir("all");
        let csv = dir.join("summary.csv");
        std::fs::write(&csv, synthetic_csv()).unwrap();
        let s = read_summary(&csv).unwrap();
        // dish_peak_force_n and free_track_rms_m are NaN everywhere; force_ss_err_n too.
        assert_eq!(
            default_metrics(&s),
            [
                "imp_track_rms_m",
                "imp_resid_rel",
                "force_err_rms_n",
                "impact_peak_n",
                "diverged"
            ]
        );
        let out = dir.join("plots");
        let files = plot_all(&csv, &out).unwrap();
        // 5 metrics × 2 params × 2 formats + 5 metrics × 3 controllers × 2 formats.
        assert_eq!(files.len(), 20 + 30);
        assert!(files.contains(&out.join("imp_track_rms_m_vs_table.stiffness_n_m.png")));
        assert!(files.contains(&out.join("imp_track_rms_m_vs_plan.table_position_m_2.svg")));
        assert!(files.contains(&out.join(
            "heatmap_imp_track_rms_m_table.stiffness_n_m_plan.table_position_m_2_tdc_pid.png"
        )));
        for f in &files {
            match ImageFormat::from_path(f) {
                ImageFormat::Png => {
                    let bytes = std::fs::read(f).unwrap();
                    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
                    assert!(bytes.len() > 10_000);
                }
                ImageFormat::Svg => check_svg(f),
            }
        }
        // plot_dir finds the summary.
        let again = plot_dir(&dir).unwrap();
        assert_eq!(again.len(), files.len());
        if !keep() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    /// A 2 s press at 1 kHz: contact from 0.8 s, 10 N, p − p_r of a few 0.1 mm.
    fn synthetic_trace() -> Trace {
        let mut tr = Trace::default();
        for i in 0..2000 {
            let t = i as f64 * 1e-3;
            let c = t > 0.8;
            let z = if c { 0.1 } else { 0.14 - 0.05 * t };
            let pd = Vector3::new(0.75 + 0.01 * t, 0.0, if c { 0.09 } else { z });
            let pr = Vector3::new(pd.x, 0.0, if c { 0.1 - 1e-4 } else { z });
            let p = pr + Vector3::new(0.0, 0.0, 2e-4 * (30.0 * t).sin());
            let f = if c {
                10.0 + 2.0 * (-(t - 0.8) / 0.05).exp()
            } else {
                0.0
            };
            tr.t_s.push(t);
            tr.p_m.push(p);
            tr.p_d_m.push(pd);
            tr.p_r_m.push(pr);
            tr.v_m_s
                .push(Vector3::new(0.01, 0.0, if c { 0.0 } else { -0.05 }));
            tr.v_d_m_s
                .push(Vector3::new(0.01, 0.0, if c { 0.0 } else { -0.05 }));
            tr.a_m_s2.push(Vector3::zeros());
            tr.a_d_m_s2.push(Vector3::zeros());
            tr.rot_err_rad.push(Vector3::zeros());
            tr.f_int_true
                .push(Vector6::new(0.3, 0.0, -f, 0.0, 0.0, 0.0));
            tr.f_int_meas.push(Vector6::new(
                0.3,
                0.0,
                -f + 0.2 * (700.0 * t).sin(),
                0.0,
                0.0,
                0.0,
            ));
            tr.ft_true.push(Vector6::new(0.3, 0.0, f, 0.01, 0.0, 0.0));
            tr.ft_meas.push(Vector6::new(
                0.3,
                0.0,
                f + 0.2 * (700.0 * t).sin(),
                0.01,
                0.0,
                0.0,
            ));
            tr.contact_normal_n.push(f);
            tr.f_des_n.push(if c { 10.0 } else { f64::NAN });
            tr.dish_force_n.push(0.0);
            tr.dish_disp_m.push(0.0);
            tr.planned_contact.push(c);
            tr.q_rad.push(vec![0.1; 6]);
            tr.tau_nm.push(vec![1.0; 6]);
        }
        tr
    }

    #[test]
    fn replots_a_run_from_its_csv() {
        let dir = tmp_dir("run").join("run_0003");
        std::fs::create_dir_all(&dir).unwrap();
        crate::record::write_csv_file(&synthetic_trace(), &dir.join("trace.csv")).unwrap();
        std::fs::write(
            dir.join("scenario.toml"),
            "name = \"press\"\n[table]\nrpy_rad = [0.0, 0.0, 0.0]\n\
             [impedance]\nmass_kg = [2.0, 2.0, 2.0]\ndamping_n_s_m = [600, 600, 600]\n\
             stiffness_n_m = [1000.0, 1000.0, 1000.0]\nactive = [false, false, true]\n",
        )
        .unwrap();
        let doc: toml::Table = std::fs::read_to_string(dir.join("scenario.toml"))
            .unwrap()
            .parse()
            .unwrap();
        let cfg = impedance_target(&doc).unwrap();
        assert_eq!(cfg.active, [false, false, true]);
        assert_eq!(cfg.b_d, Vector3::repeat(600.0));
        let files = replot_run(&dir).unwrap();
        assert_eq!(files.len(), 8);
        for f in &files {
            match ImageFormat::from_path(f) {
                ImageFormat::Png => check_png(f, (plot::WIDTH_PX, plot::HEIGHT_PX)),
                ImageFormat::Svg => check_svg(f),
            }
        }
        assert!(files.contains(&dir.join("impedance_error.svg")));
        // Without a scenario the residual panel has no data, and it still plots.
        std::fs::remove_file(dir.join("scenario.toml")).unwrap();
        assert_eq!(plot_dir(&dir).unwrap().len(), 8);
        // From the parent folder: every run folder.
        assert_eq!(plot_dir(dir.parent().unwrap()).unwrap().len(), 8);
        assert!(matches!(
            replot_run(&dir.join("none")),
            Err(PlotSweepError::Trace(_))
        ));
        if !keep() {
            std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
        }
    }
}

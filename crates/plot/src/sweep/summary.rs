//! The summary CSV of a sweep read back typed ([`Summary`]: one [`Run`] per row, its
//! parameters and metrics), and its runs pooled per x value and group ([`aggregate`]).

use std::fmt;
use std::path::{Path, PathBuf};

use super::axis::{sig_label, Axis, Quantity, Reference};
use super::{value_label, PlotSweepError, FIRST_METRIC, NOTE_COLUMNS};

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
    pub(super) fn same(&self, other: &Value) -> bool {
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
    /// The inner and outer loop it ran (`inner_loop`, `outer_loop`: a user's
    /// loop by its name, a built-in one by its key; empty in a summary that
    /// predates those columns).
    pub loops: (String, String),
    /// Its parameter values, in the order of [`Summary::param_names`].
    pub params: Vec<Value>,
    /// Its metric values, in the order of [`Summary::metric_names`] (NaN where missing).
    pub metrics: Vec<f64>,
    /// Its text notes, in the order of [`Summary::note_names`].
    pub notes: Vec<String>,
}

/// A sweep summary CSV, typed: see the [module docs](super) for the format.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub(super) origin: PathBuf,
    pub(super) params: Vec<String>,
    pub(super) numeric: Vec<bool>,
    pub(super) metrics: Vec<String>,
    notes: Vec<String>,
    pub(super) runs: Vec<Run>,
}

/// Reads a sweep summary CSV.
///
/// # Errors
/// [`PlotSweepError::Io`] when it cannot be read, [`PlotSweepError::Csv`] when it is not
/// CSV, [`PlotSweepError::Format`] when a column is missing (`run_id`, `seed`, `status`,
/// [`FIRST_METRIC`]) or a seed or status cannot be read.
pub fn read_summary(path: &Path) -> Result<Summary, PlotSweepError> {
    let text = super::files::summary_text(path)?;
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
        // the loops' columns (a summary written before them has none)
        let named = header
            .get(3..5)
            .is_some_and(|h| h == ["inner_loop", "outer_loop"]);
        let lead = if named { 5 } else { 3 };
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

        let params: Vec<String> = header[lead..first].to_vec();
        let numeric: Vec<bool> = (lead..first).map(numeric_col).collect();
        let (mut metric_cols, mut note_cols) = (Vec::new(), Vec::new());
        for (k, name) in header.iter().enumerate().skip(first) {
            if NOTE_COLUMNS.contains(&name.as_str()) {
                note_cols.push(k);
            } else if numeric_col(k) {
                metric_cols.push(k);
            } else {
                // a metric is a number (or NaN) in every row: a cell that is
                // not is reported, not the metric's plots silently dropped
                let (line, bad) = records
                    .iter()
                    .map(|(l, r)| (l, cell(r, k)))
                    .find(|(_, c)| parse_num(c).is_none())
                    .unwrap_or((&0, String::new()));
                return Err(fmt_err(format!(
                    "line {line}: metric `{name}` is `{bad}`, not a number (NaN, inf or \
                     empty are read as numbers)"
                )));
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
            let params = (lead..first)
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
                loops: if named {
                    (cell(rec, 3), cell(rec, 4))
                } else {
                    Default::default()
                },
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

    pub(super) fn param_index(&self, param: &str) -> Option<usize> {
        self.params.iter().position(|p| p == param)
    }

    pub(super) fn metric_index(&self, metric: &str) -> Option<usize> {
        self.metrics.iter().position(|m| m == metric)
    }

    pub(super) fn need_param(&self, param: &str) -> Result<usize, PlotSweepError> {
        self.param_index(param)
            .ok_or_else(|| PlotSweepError::NoColumn {
                kind: "parameter",
                name: param.to_owned(),
                have: self.params.join(", "),
            })
    }

    pub(super) fn need_metric(&self, metric: &str) -> Result<usize, PlotSweepError> {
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
    pub(super) fn counted_values(&self, metric: &str) -> Vec<f64> {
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
pub(super) fn counts(run: &Run, metric: &str) -> bool {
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

/// The curves of [`plot_metric_vs_param`](super::plot_metric_vs_param): the metric's statistics at every level of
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
pub(super) fn group_name(param: &str, key: &Value) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::tests::{imp_track, summary, CONTROLLERS, HEIGHTS, STIFFNESS};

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

    /// A non-numeric cell in any metric column, in any row, is named with
    /// its line and column; the note column takes text.
    #[test]
    fn a_non_numeric_metric_cell_is_reported_in_every_column() {
        let o = Path::new("s.csv");
        let head = "run_id,seed,status,k,free_track_rms_m,diverged,z_band_hz,diverge_reason\n";
        let rows = ["r0,1,ok,1,0.1,0,5,", "r1,2,ok,2,0.2,0,6,t = 1 s: why"];
        for col in 4..7 {
            for row in 0..rows.len() {
                let mut lines: Vec<Vec<String>> = rows
                    .iter()
                    .map(|r| r.split(',').map(String::from).collect())
                    .collect();
                lines[row][col] = "oops".into();
                let text = head.to_string()
                    + &lines.iter().map(|l| l.join(",") + "\n").collect::<String>();
                let e = Summary::parse(&text, o).unwrap_err().to_string();
                let name = head.trim().split(',').nth(col).unwrap();
                assert!(
                    e.contains(&format!("line {}", row + 2))
                        && e.contains(name)
                        && e.contains("oops"),
                    "{col} {row}: {e}"
                );
            }
        }
        let text = head.to_string() + &rows.map(|r| r.to_string() + "\n").concat();
        Summary::parse(&text, o).unwrap();
    }
}

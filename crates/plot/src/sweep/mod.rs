//! Paper-ready plots of a sweep, re-drawn from its summary CSV without re-running, and
//! re-drawing of one run's time-series plots from its `trace.csv`.
//!
//! # The summary CSV
//! One row per run: `run_id`, `seed`, `status` (`ok`, `diverged` or `failed`), the loops
//! it ran (`inner_loop`, `outer_loop`; a summary written before them has none), then one
//! column per swept parameter named by its dotted scenario key (every column between
//! those and the first metric column [`FIRST_METRIC`]), then the metric columns (names
//! of [`implab_core::metrics::Metrics::to_rows`]) and `diverge_reason`. A column after the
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
//! when all its values are > 0 and span more than two decades. Labels and units come from
//! the scenario's schema ([`implab_scenario::schema::FIELDS`]) and the metrics contract
//! ([`implab_scenario::contract::FIGURES`]); radians are shown in degrees, and a linear
//! axis in an SI unit takes a prefix (mm, µm, kN/m, …) so that its tick labels stay short.
//!
//! The figures are [`WIDTH_PX`] px wide: one journal column (3.5 in) at 300 dpi, with
//! type of 7–8 pt and lines of 1.2 pt at that size. The format follows the extension
//! (`.svg` vector, else PNG); the palette is colour-blind safe (Okabe & Ito, viridis for
//! heat maps) and groups differ by marker and dash as well, for grey print.
//!
//! # Files
//! This module draws whole sweeps and re-draws runs ([`plot_all`], [`plot_dir`],
//! [`replot_run`]); `summary.rs` reads the summary and pools its runs, `axis.rs` names,
//! units and ticks, `style.rs` the markers, legend samples, caption and mesh, `line.rs`
//! the metric-against-parameter figure and `heatmap.rs` the heat map.

use std::path::{Path, PathBuf};

use nalgebra::Rotation3;
use plotters::prelude::*;

use crate::{ImageFormat, PlotError};
use implab_core::metrics::MetricsConfig;
use implab_core::record::read::TraceCsvError;
use implab_scenario::{RawScenario, Scenario};

mod axis;
mod bode;
pub mod files;
mod heatmap;
mod line;
mod style;
mod summary;
pub mod zwidth;
pub mod zwidth_map;

pub use heatmap::{plot_heatmap, plot_heatmap_where};
pub use line::plot_metric_vs_param;
pub use summary::{aggregate, read_summary, Group, Point, Run, Stats, Status, Summary, Value};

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
const LEGEND: crate::Legend = crate::Legend {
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
    written.extend(zwidth::plot_zwidth_maps(&summary, out_dir)?);
    Ok(written)
}

/// The target impedance of a run as its scenario gives it (as the run's own
/// metrics took it: [`implab_core::run::metrics_config`]), the task frame from the
/// planned table tilt (`plan.table_rpy_rad`, else `table.rpy_rad`).
fn impedance_target(r: &RawScenario) -> MetricsConfig {
    let rpy = r
        .plan
        .table_rpy_rad
        .or_else(|| r.table().map(|t| t.rpy_rad))
        .unwrap_or_default();
    implab_core::run::metrics_config(r, Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

/// Re-draws the time-series plots of one run from `run_dir/trace.csv` into `run_dir`,
/// each as PNG and SVG: `position`, `force`, `wrench` and `impedance_error` (the
/// residual panel with the target impedance of the run's own scenario,
/// `run_dir/scenario.toml`, read back typed: [`Scenario::load_record`]; without
/// one, or with one that does not read, the panel has no target). The title is the
/// scenario's `name` (and the folder's name when it differs, as for the runs of a
/// sweep). Returns the files written.
///
/// # Errors
/// [`PlotSweepError::Trace`] when `trace.csv` cannot be read, [`PlotSweepError::Plot`]
/// when a plot cannot be written.
pub fn replot_run(run_dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> {
    let path = files::table_file(run_dir, "trace").unwrap_or_else(|| run_dir.join("trace.csv"));
    let trace = files::read_trace(&path)?;
    let copy = run_dir.join("scenario.toml");
    let run = copy
        .is_file()
        .then(|| Scenario::load_record(&copy))
        .and_then(|r| match r {
            Ok(sc) => Some(sc),
            Err(e) => {
                eprintln!("implab: {e}: the impedance panel has no target");
                None
            }
        });
    let dir_name = run_dir
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_default();
    let name = run.as_ref().map(|sc| sc.raw.name.clone());
    let title = match name {
        Some(n) if !dir_name.is_empty() && n != dir_name => format!("{n} ({dir_name})"),
        Some(n) => n,
        None => dir_name,
    };
    let target = run.as_ref().map(|sc| impedance_target(&sc.raw));
    let mut written = Vec::new();
    for f in [ImageFormat::Png, ImageFormat::Svg] {
        let p = |stem: &str| run_dir.join(format!("{stem}.{}", f.extension()));
        let path = p("position");
        crate::plot_position(&trace, &path, &title)?;
        written.push(path);
        let path = p("force");
        crate::plot_force(&trace, &path, &title)?;
        written.push(path);
        let path = p("wrench");
        crate::plot_wrench_true_vs_measured(&trace, &path, &title)?;
        written.push(path);
        let path = p("impedance_error");
        crate::plot_impedance_error_with(&trace, target.as_ref(), &path, &title)?;
        written.push(path);
    }
    written.extend(replot_bode(run_dir, &title)?);
    Ok(written)
}

/// A run folder's Bode plot (`bode.png`, `bode.svg`) from its `frf.csv`,
/// as the run drew it (none without the file).
///
/// # Errors
/// A malformed `frf.csv` (naming the file and line) or a plot that cannot be written.
pub fn replot_bode(run_dir: &Path, title: &str) -> Result<Vec<PathBuf>, PlotSweepError> {
    let frf = run_dir.join("frf.csv");
    if !frf.is_file() {
        return Ok(Vec::new());
    }
    let rows = implab_core::frf::read_csv(&frf).map_err(|msg| PlotSweepError::Format {
        path: frf.clone(),
        msg,
    })?;
    let curves = [("rendered".to_owned(), rows)];
    let mut written = Vec::new();
    for f in [ImageFormat::Png, ImageFormat::Svg] {
        let path = run_dir.join(format!("bode.{}", f.extension()));
        crate::bode::plot_bode(&curves, &path, title)?;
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
    if files::table_file(dir, "summary").is_some() {
        match plot_sweep_dir(dir) {
            Ok(w) => written.extend(w),
            Err(e @ PlotSweepError::Nothing { .. }) => nothing = Some(e),
            Err(e) => return Err(e),
        }
    }
    if files::table_file(dir, "trace").is_some() {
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
        .filter(|p| files::table_file(p, "trace").is_some())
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
    let summary = files::table_file(dir, "summary").unwrap_or_else(|| dir.join("summary.csv"));
    let plots = dir.join("plots");
    let mut written = Vec::new();
    let mut nothing = None;
    match plot_all(&summary, &plots) {
        Ok(w) => written.extend(w),
        Err(e @ PlotSweepError::Nothing { .. }) => nothing = Some(e),
        Err(e) => return Err(e),
    }
    written.extend(bode::plot_sweep_bode(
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
/// (`controller.inner = tdc_pid` → `TDC-PID`, see [`implab_scenario::kinds`]), any other
/// category as it is, a number as written.
#[must_use]
pub fn value_label(param: &str, value: &Value) -> String {
    match value {
        Value::Cat(s) => {
            implab_scenario::schema::label_of(param, s).map_or_else(|| s.clone(), str::to_owned)
        }
        Value::Num(_) => value.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use implab_core::record::Trace;
    use nalgebra::{Vector3, Vector6};

    pub(super) const CONTROLLERS: [&str; 3] = ["tdc", "tdc_pid", "joint_pid"];
    pub(super) const STIFFNESS: [f64; 4] = [1e3, 1e4, 1e5, 1e6];
    pub(super) const HEIGHTS: [f64; 3] = [0.09, 0.1, 0.11];

    /// The metric of the synthetic sweep: grows with log k_e, differs per controller and
    /// height, ± 10 % between the two seeds.
    pub(super) fn imp_track(c: usize, k: f64, h: f64, seed: u64) -> f64 {
        let base = 1e-4 * (1.0 + c as f64) * (1.0 + k.log10() - 3.0) * (1.0 + 10.0 * (h - 0.1));
        base * if seed == 1 { 0.9 } else { 1.1 }
    }

    /// The header of the synthetic summary, as the sweep writes it.
    pub(super) fn header() -> Vec<String> {
        implab_sweep::header(
            &[
                "controller.inner".to_string(),
                "table.stiffness_n_m".to_string(),
                "plan.table_position_m[2]".to_string(),
            ],
            &implab_sweep::summary_metrics(false),
        )
    }

    /// 3 controllers × 4 stiffness values × 3 heights × 2 seeds; run 5 has a NaN
    /// `imp_track_rms_m`, run 3 diverged (its metrics are garbage), run 50 failed.
    pub(super) fn synthetic_csv() -> String {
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
                            "impedance".to_owned(),
                            (*ctrl).to_owned(),
                            format!("{k}"),
                            format!("{z}"),
                        ];
                        for name in &h[8..h.len() - 1] {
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
        implab_core::record::csv_text(rows)
    }

    pub(super) fn tmp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("implab-plot-sweep-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    pub(super) fn keep() -> bool {
        std::env::var_os("IMPLAB_KEEP_PLOTS").is_some()
    }

    /// PNG signature, IHDR size, IEND, more than 10 kB.
    pub(super) fn check_png(path: &Path, size: (u32, u32)) {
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
    pub(super) fn check_svg(path: &Path) {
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

    pub(super) fn summary() -> Summary {
        Summary::parse(&synthetic_csv(), Path::new("synthetic.csv")).unwrap()
    }

    #[test]
    pub(super) fn writes_line_plots_and_heat_maps() {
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
    pub(super) fn plot_all_draws_the_default_set() {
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
    pub(super) fn synthetic_trace() -> Trace {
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
            tr.q_rad.push(&[0.1; 6]);
            tr.tau_nm.push(&[1.0; 6]);
        }
        tr
    }

    #[test]
    pub(super) fn replots_a_run_from_its_csv() {
        let dir = tmp_dir("run").join("run_0003");
        std::fs::create_dir_all(&dir).unwrap();
        implab_core::record::write_csv_file(&synthetic_trace(), &dir.join("trace.csv")).unwrap();
        // the run's copy of its scenario, as a run writes it (a user's loop named)
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let file = root.join("scenarios/press_and_wipe.toml");
        let sc = Scenario::load(&file).unwrap();
        let mut doc = implab_core::run::rerunnable_doc(&sc);
        implab_core::run::name_loops(
            &mut doc,
            &implab_core::metrics::LoopNames {
                inner: "clik".into(),
                outer: "impedance".into(),
            },
        );
        doc.insert("clik".into(), toml::Value::Table(toml::Table::new()));
        std::fs::write(dir.join("scenario.toml"), toml::to_string(&doc).unwrap()).unwrap();
        let back = Scenario::load_record(&dir.join("scenario.toml")).unwrap();
        assert_eq!(back.raw.controller.inner.key(), "clik");
        let cfg = impedance_target(&back.raw);
        assert_eq!(cfg.active, sc.raw.impedance.active);
        assert_eq!(cfg.b_d, Vector3::from(sc.raw.impedance.damping()));
        let files = replot_run(&dir).unwrap();
        assert_eq!(files.len(), 8);
        for f in &files {
            match ImageFormat::from_path(f) {
                ImageFormat::Png => check_png(f, (crate::WIDTH_PX, crate::HEIGHT_PX)),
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

//! A run's output folder: its tables, figures and rerunnable scenario copy,
//! written together or not at all.

use std::path::Path;

use super::error::RunError;
use super::result::RunResult;
use crate::frf::Frf;
use crate::output::OutputError;
use crate::output::Staged;
use crate::record::Trace;
use crate::tables::{TableFormat, Tables};
use implab_scenario::Scenario;

/// At most this many samples of a bounded run's streamed trace are read back
/// for its plots (every k-th row: a 4 s run at 1 kHz in full, the default
/// 10 s one every third tick, an hour every 901st), whatever its duration.
pub const PLOT_ROWS: usize = 4_000;

/// Every table [`write_outputs`] writes (the streamed trace and its partial
/// name too); the figures add [`RunFigures::files`].
pub const OUTPUT_FILES: [&str; 6] = [
    "trace.csv",
    "trace.csv.partial",
    "metrics.csv",
    "metrics.json",
    "frf.csv",
    "scenario.toml",
];

/// The figures of a run's output folder, drawn into the same staged set as
/// its tables (implab-plot's `RunPlots`; none: tables only).
pub trait RunFigures: Send + Sync {
    /// The file names it may write into a run's folder (checked before the
    /// run that they can be written).
    fn files(&self) -> Vec<String>;

    /// Draws the figures of `result` into `set`; `trace` is the run's trace
    /// (read back from its streamed CSV, decimated, for a bounded run).
    ///
    /// # Errors
    /// A figure that cannot be drawn or written, naming the file.
    fn draw(
        &self,
        set: &mut Staged,
        sc: &Scenario,
        result: &RunResult,
        trace: &Trace,
    ) -> Result<(), OutputError>;

    /// Draws the figures of a run's frequency response alone into `set` (a
    /// sweep keeps them for every run with `[excitation]`).
    ///
    /// # Errors
    /// As [`RunFigures::draw`].
    fn draw_frf(&self, set: &mut Staged, sc: &Scenario, frf: &Frf) -> Result<(), OutputError>;
}

/// Writes a run's frequency response into `dir`: `frf.csv` and the
/// `figures`' Bode plot, together or not at all.
///
/// # Errors
/// I/O errors naming the file.
pub fn write_frf(
    sc: &Scenario,
    frf: &Frf,
    dir: &Path,
    figures: Option<&dyn RunFigures>,
) -> Result<(), OutputError> {
    write_frf_as(sc, frf, dir, figures, &Tables::default())
}

/// [`write_frf`] in the formats of `tables` (`frf.csv`, `frf.parquet`).
///
/// # Errors
/// I/O errors naming the file.
pub fn write_frf_as(
    sc: &Scenario,
    frf: &Frf,
    dir: &Path,
    figures: Option<&dyn RunFigures>,
    tables: &Tables,
) -> Result<(), OutputError> {
    let mut set = Staged::new(dir)?;
    if tables.csv {
        set.write("frf.csv", |p| frf.write_csv(p))?;
    }
    if let (Some(o), Some(name)) = (tables.writes_other(), tables.other_name("frf")) {
        set.write(&name, |p| o.write_frf(sc, frf, p))?;
    }
    if let Some(figures) = figures {
        figures.draw_frf(&mut set, sc, frf)?;
    }
    set.commit()
}

/// Writes a run's outputs into `dir`: `trace.csv`, `metrics.csv`,
/// `metrics.json`, with `[excitation]` `frf.csv`, the `figures` (none:
/// tables only), and `scenario.toml`: the scenario as this run used it (with
/// a sweep's values and seed, and the loops that ran named:
/// `controller.inner = "<name>"`). The metrics end with a `code_version` row
/// and the scenario copy starts with a comment naming it
/// ([`RunResult::code_version`]).
///
/// The outputs appear together or not at all ([`crate::output::Staged`]):
/// each is written under a temporary name and all are renamed at the end.
/// The copied `scenario.toml` names its model files by absolute paths, so
/// `implab run <dir>/scenario.toml` re-runs it from anywhere.
///
/// # Errors
/// I/O errors naming the file.
pub fn write_outputs(
    sc: &Scenario,
    result: &RunResult,
    dir: &Path,
    figures: Option<&dyn RunFigures>,
) -> Result<(), RunError> {
    write_outputs_as(sc, result, dir, figures, &Tables::default())
}

/// [`write_outputs`] with the tables in the formats of `tables`: CSV,
/// another format (`trace.parquet`, `metrics.parquet`, `frf.parquet`;
/// `metrics.json` and `scenario.toml` always) or both. A trace streamed
/// into `dir` while the run went ([`RunResult::trace_csv`],
/// [`RunResult::streamed`]) is in place already.
///
/// # Errors
/// I/O errors naming the file.
pub fn write_outputs_as(
    sc: &Scenario,
    result: &RunResult,
    dir: &Path,
    figures: Option<&dyn RunFigures>,
    tables: &Tables,
) -> Result<(), RunError> {
    let mut set = Staged::new(dir)?;
    // a streamed trace is in place already (renamed when the run ended): it
    // joins the set, so it appears again only with the metrics and plots
    let streamed = if result.trace_csv.as_deref() == Some(dir.join("trace.csv").as_path()) {
        Some(set.adopt("trace.csv")?)
    } else {
        if tables.csv {
            set.write("trace.csv", |p| {
                crate::record::write_csv_file(&result.trace, p)
            })?;
        }
        None
    };
    // the figures, and the code that computed them
    let code = &result.code_version;
    if tables.csv {
        set.write("metrics.csv", |p| {
            std::fs::write(p, result.metrics.to_csv_string_with_code_version(code))
        })?;
    }
    set.write("metrics.json", |p| {
        std::fs::write(p, result.metrics.to_json_string_with_code_version(code))
    })?;
    if let (Some(o), Some(name)) = (tables.writes_other(), tables.other_name("metrics")) {
        let trace = dir.join(tables.other_name("trace").unwrap_or_default());
        if !result.streamed.contains(&trace) {
            let name = tables.other_name("trace").unwrap_or_default();
            set.write(&name, |p| {
                write_trace_with(o.as_ref(), sc, &result.trace, p)
            })?;
        }
        set.write(&name, |p| o.write_metrics(sc, &result.metrics, p))?;
        if let Some(frf) = &result.frf {
            let name = tables.other_name("frf").unwrap_or_default();
            set.write(&name, |p| o.write_frf(sc, frf, p))?;
        }
    }
    if tables.csv {
        if let Some(frf) = &result.frf {
            set.write("frf.csv", |p| frf.write_csv(p))?;
        }
    }
    if let Some(figures) = figures {
        // a bounded run kept no trace: its figures read the streamed one back
        let read_back;
        let tr = if result.trace.is_empty() && result.ticks > 0 {
            let path = streamed.clone().unwrap_or_else(|| tables.trace_file(dir));
            read_back = tables
                .read_trace_decimated(&path, PLOT_ROWS)
                .map_err(|source| RunError::ReadBack { path, source })?
                .0;
            &read_back
        } else {
            &result.trace
        };
        figures.draw(&mut set, sc, result, tr)?;
    }
    let mut doc = rerunnable_doc(sc);
    name_loops(&mut doc, &result.metrics.loops);
    let text = crate::provenance::scenario_comment(code)
        + &toml::to_string(&doc).map_err(RunError::Rerunnable)?;
    set.write("scenario.toml", |p| std::fs::write(p, text))?;
    Ok(set.commit()?)
}

/// Names the loops that ran in a scenario document (`controller.inner`,
/// `controller.outer`), so that a run's copy says which ran (a user's loop by
/// its name); names not set (empty) leave the document as it is.
pub fn name_loops(doc: &mut toml::Table, loops: &crate::metrics::LoopNames) {
    for (key, name) in [("inner", &loops.inner), ("outer", &loops.outer)] {
        if name.is_empty() {
            continue;
        }
        let ctl = doc
            .entry("controller")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(ctl) = ctl.as_table_mut() {
            ctl.insert(key.into(), toml::Value::String(name.clone()));
        }
    }
}

/// Writes a whole trace through a format's streaming sink.
fn write_trace_with(
    format: &dyn TableFormat,
    sc: &Scenario,
    trace: &Trace,
    path: &Path,
) -> Result<(), crate::BoxError> {
    let mut sink = format.start(sc, path)?;
    for k in 0..trace.len() {
        sink.push(trace, k)?;
    }
    sink.finish()
}

/// The file names a run's outputs in the formats of `tables` may take in
/// its folder ([`OUTPUT_FILES`] for CSV), checked before the run.
#[must_use]
pub fn output_files(tables: &Tables) -> Vec<String> {
    let mut v: Vec<String> = if tables.csv {
        OUTPUT_FILES.iter().map(|s| s.to_string()).collect()
    } else {
        vec!["metrics.json".into(), "scenario.toml".into()]
    };
    for stem in ["trace", "metrics", "frf"] {
        v.extend(tables.other_name(stem));
    }
    v
}

/// The scenario document with its model files as absolute paths (a run's
/// copy lives in its output folder, not next to the assets).
pub fn rerunnable_doc(sc: &Scenario) -> toml::Table {
    let mut doc = sc.doc.clone();
    if let Some(robot) = doc.get_mut("robot").and_then(|s| s.as_table_mut()) {
        for (key, path) in [("mjcf", &sc.scene_path), ("urdf", &sc.urdf_path)] {
            let abs = std::path::absolute(path).unwrap_or_else(|_| path.clone());
            robot.insert(key.into(), toml::Value::String(abs.display().to_string()));
        }
    }
    // a default that does nothing in this run (a robot description's drive
    // stiffness on rigid joints) is not written: read back, it would be a
    // setting the file writes and the run ignores, which is refused
    for (key, _, applies, _) in implab_scenario::settings::CONDITIONAL {
        if !applies(&sc.raw) {
            if let Some((section, name)) = key.split_once('.') {
                if let Some(t) = doc.get_mut(section).and_then(|s| s.as_table_mut()) {
                    t.remove(name);
                }
            }
        }
    }
    doc
}

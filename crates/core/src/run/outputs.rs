//! A run's output folder: its tables, figures and rerunnable scenario copy,
//! written together or not at all.

use std::path::Path;

use super::error::RunError;
use super::result::RunResult;
use crate::frf::Frf;
use crate::output::OutputError;
use crate::output::Staged;
use crate::record::Trace;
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
    let mut set = Staged::new(dir)?;
    set.write("frf.csv", |p| frf.write_csv(p))?;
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
    let mut set = Staged::new(dir)?;
    // a streamed trace is in place already (renamed when the run ended)
    if result.trace_csv.as_deref() != Some(dir.join("trace.csv").as_path()) {
        set.write("trace.csv", |p| {
            crate::record::write_csv_file(&result.trace, p)
        })?;
    }
    // the figures, and the code that computed them
    let code = &result.code_version;
    set.write("metrics.csv", |p| {
        std::fs::write(p, result.metrics.to_csv_string_with_code_version(code))
    })?;
    set.write("metrics.json", |p| {
        std::fs::write(p, result.metrics.to_json_string_with_code_version(code))
    })?;
    if let Some(frf) = &result.frf {
        set.write("frf.csv", |p| frf.write_csv(p))?;
    }
    if let Some(figures) = figures {
        // a bounded run kept no trace: its figures read the streamed one back
        let read_back;
        let tr = match (
            &result.trace_csv,
            result.trace.is_empty() && result.ticks > 0,
        ) {
            (Some(p), true) => {
                read_back = crate::record::read_csv_file_decimated(p, PLOT_ROWS)
                    .map_err(|source| RunError::ReadBack {
                        path: p.clone(),
                        source,
                    })?
                    .0;
                &read_back
            }
            _ => &result.trace,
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
    doc
}

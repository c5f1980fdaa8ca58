//! The Bode plots of a sweep: one curve per inner loop for every other
//! combination of the swept parameters.

use std::path::{Path, PathBuf};

use super::{value_label, PlotSweepError, Summary};
use crate::bode::{plot_bode, Curve};

/// The Bode plots of a sweep folder: for every combination of the swept parameters
/// other than `controller.inner`, one plot `out_dir/bode_<combination>.{png,svg}` with
/// one curve per inner loop, from the runs' `<dir>/<run_id>/frf.csv` (written for a
/// run with `[excitation]`). Returns the files written (none when no run has one).
///
/// # Errors
/// A malformed `frf.csv` ([`PlotSweepError::Format`](super::PlotSweepError::Format)), a plot that cannot be written.
pub fn plot_sweep_bode(
    summary: &Summary,
    dir: &Path,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, PlotSweepError> {
    let names = summary.param_names();
    let inner = names.iter().position(|n| n == "controller.inner");
    let mut groups: Vec<(String, Vec<Curve>)> = Vec::new();
    for run in summary.runs() {
        let Some(path) = super::files::table_file(&dir.join(&run.run_id), "frf") else {
            continue;
        };
        let rows = super::files::read_frf(&path)?;
        let key: Vec<String> = names
            .iter()
            .zip(&run.params)
            .enumerate()
            .filter(|(k, _)| Some(*k) != inner)
            .map(|(_, (n, v))| format!("{n}={v}"))
            .collect();
        let key = key.join(", ");
        let label = inner.map_or_else(
            || run.run_id.clone(),
            |k| value_label(&names[k], &run.params[k]),
        );
        match groups.iter_mut().find(|(g, _)| *g == key) {
            Some((_, curves)) => curves.push((label, rows)),
            None => groups.push((key, vec![(label, rows)])),
        }
    }
    let mut written = Vec::new();
    if groups.is_empty() {
        return Ok(written);
    }
    std::fs::create_dir_all(out_dir).map_err(|source| PlotSweepError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    for (i, (key, curves)) in groups.iter().enumerate() {
        let stem = if groups.len() == 1 {
            "bode".to_owned()
        } else {
            format!("bode_{i}")
        };
        let title = if key.is_empty() {
            "rendered impedance".to_owned()
        } else {
            format!("rendered impedance, {key}")
        };
        for ext in ["png", "svg"] {
            let p = out_dir.join(format!("{stem}.{ext}"));
            plot_bode(curves, &p, &title)?;
            written.push(p);
        }
    }
    Ok(written)
}

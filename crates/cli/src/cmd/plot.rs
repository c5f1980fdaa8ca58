//! `implab plot`: re-draws a run's or a sweep's figures from its CSVs.

use std::path::Path;
use std::process::ExitCode;

use anyhow::bail;

/// Re-draws the figures under `dir` (a run's or a sweep's folder).
pub(super) fn plot(dir: &Path) -> anyhow::Result<ExitCode> {
    if !dir.is_dir() {
        bail!(
            "{}: not a folder (give a run's or a sweep's output folder)",
            dir.display()
        );
    }
    let written = implab_plot::sweep::plot_dir(dir)?;
    if written.is_empty() {
        bail!(
            "{} holds no trace.csv or summary.csv (nor run folders with a trace.csv)",
            dir.display()
        );
    }
    eprintln!(
        "implab: wrote {} plots under {}",
        written.len(),
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

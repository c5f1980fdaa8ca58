//! The figures of a run's output folder ([`RunPlots`], drawn into the same
//! staged set as its tables) and of a scenario's cases side by side.

use implab_core::cases::CaseResult;
use implab_core::frf::Frf;
use implab_core::output::{OutputError, Staged};
use implab_core::record::Trace;
use implab_core::run::{RunFigures, RunResult};
use implab_scenario::Scenario;

use crate::bode::plot_bode;
use crate::{
    plot_cases, plot_force, plot_impedance_error_with, plot_position, plot_wrench_true_vs_measured,
};

/// The comparison figure of a scenario's cases, beside `comparison.csv`.
pub const COMPARISON_PNG: &str = "comparison.png";

/// The time-series figures of a run's folder, each as PNG and SVG.
const RUN_FIGURES: [&str; 4] = ["position", "force", "wrench", "impedance_error"];

/// The Bode plot of a run with `[excitation]`, as PNG and SVG.
const BODE: &str = "bode";

/// A run folder's figures: `position`, `force`, `wrench`,
/// `impedance_error` and, with `[excitation]`, `bode`, each as PNG and SVG.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunPlots;

impl RunFigures for RunPlots {
    fn files(&self) -> Vec<String> {
        RUN_FIGURES
            .iter()
            .chain(&[BODE])
            .flat_map(|n| ["png", "svg"].map(|ext| format!("{n}.{ext}")))
            .collect()
    }

    fn draw(
        &self,
        set: &mut Staged,
        sc: &Scenario,
        result: &RunResult,
        trace: &Trace,
    ) -> Result<(), OutputError> {
        let title = &sc.raw.name;
        for ext in ["png", "svg"] {
            let name = |n: &str| format!("{n}.{ext}");
            set.write(&name("position"), |p| plot_position(trace, p, title))?;
            set.write(&name("force"), |p| plot_force(trace, p, title))?;
            set.write(&name("wrench"), |p| {
                plot_wrench_true_vs_measured(trace, p, title)
            })?;
            set.write(&name("impedance_error"), |p| {
                plot_impedance_error_with(trace, Some(&result.metrics_config), p, title)
            })?;
        }
        if let Some(frf) = &result.frf {
            self.draw_frf(set, sc, frf)?;
        }
        Ok(())
    }

    fn draw_frf(&self, set: &mut Staged, sc: &Scenario, frf: &Frf) -> Result<(), OutputError> {
        let rows = frf.rows();
        let curves = [("rendered".to_owned(), rows)];
        for ext in ["png", "svg"] {
            set.write(&format!("{BODE}.{ext}"), |p| {
                plot_bode(&curves, p, &sc.raw.name)
            })?;
        }
        Ok(())
    }
}

/// Stages [`COMPARISON_PNG`] for `cases` in `set`: their contact force and
/// tracking error over time, `title` naming the scenario.
///
/// # Errors
/// The figure cannot be drawn or written.
pub fn draw_comparison(
    set: &mut Staged,
    title: &str,
    cases: &[CaseResult],
) -> Result<(), OutputError> {
    let traces: Vec<(&str, &Trace)> = cases.iter().map(|c| (c.label.as_str(), &c.trace)).collect();
    set.write(COMPARISON_PNG, |p| plot_cases(&traces, p, title))
}

//! A scenario's named `[cases]` compared side by side. Every case is a
//! scenario of its own ([`implab_scenario::Scenario::cases`]) and runs through
//! the same loop into its own folder `<output_dir>/<case>/`; then
//! `comparison.csv` lists every figure of the contract for every case, and
//! implab-plot's `comparison.png` draws the cases' contact force and
//! tracking error over time.

use crate::metrics::{fmt_value, Metrics};
use crate::output::{OutputError, Staged};
use crate::record::Trace;

/// The comparison table [`write_comparison`] writes into the scenario's folder.
pub const COMPARISON_CSV: &str = "comparison.csv";

/// What one case left for the comparison.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case's label (its `[cases.<label>]` and its folder).
    pub label: String,
    /// Its figures.
    pub metrics: Metrics,
    /// Its trace, decimated for plotting (see [`crate::run::PLOT_ROWS`]).
    pub trace: Trace,
}

/// The comparison table: a header `figure,<case>,…` and one row per figure
/// of [`Metrics::to_rows`], each case's value in shortest round-trip form
/// (`NaN` where not computable: the case's `metrics.csv` says why;
/// `diverge_reason` holds the divergence time, s).
#[must_use]
pub fn comparison_csv(cases: &[CaseResult]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["figure".to_string()];
    header.extend(cases.iter().map(|c| c.label.clone()));
    // writing to memory does not fail
    let _ = w.write_record(&header);
    let rows: Vec<_> = cases.iter().map(|c| c.metrics.to_rows()).collect();
    if let Some(first) = rows.first() {
        for (k, (name, _, _)) in first.iter().enumerate() {
            let mut rec = vec![(*name).to_string()];
            rec.extend(rows.iter().map(|r| fmt_value(r[k].1)));
            let _ = w.write_record(&rec);
        }
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// Stages `comparison.csv` for `cases` in `set` (the comparison figure is
/// implab-plot's `plot_cases`, drawn into the same set).
///
/// # Errors
/// The file cannot be written.
pub fn write_comparison(set: &mut Staged, cases: &[CaseResult]) -> Result<(), OutputError> {
    let text = comparison_csv(cases);
    set.write(COMPARISON_CSV, |p| std::fs::write(p, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_one_column_per_case_and_one_row_per_figure() {
        let mut m = crate::metrics::compute(
            &Trace::default(),
            &crate::metrics::MetricsConfig::new(
                nalgebra::Vector3::repeat(1.0),
                nalgebra::Vector3::repeat(1.0),
                nalgebra::Vector3::repeat(1.0),
            ),
            &[],
            None,
        );
        m.force_err_rms_n = crate::metrics::Metric::new(0.25);
        let a = CaseResult {
            label: "pd".into(),
            metrics: m.clone(),
            trace: Trace::default(),
        };
        let mut b = a.clone();
        b.label = "fuzzy".into();
        b.metrics.force_err_rms_n = crate::metrics::Metric::new(0.125);
        let text = comparison_csv(&[a, b]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "figure,pd,fuzzy");
        assert_eq!(lines.len(), 1 + crate::metrics::NAMES.len());
        assert!(lines.contains(&"force_err_rms_n,0.25,0.125"), "{text}");
    }
}

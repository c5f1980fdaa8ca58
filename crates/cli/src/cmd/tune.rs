//! `implab tune`: every inner loop of a scenario's `[tune]` tuned by one
//! procedure (implab-tune), with its report.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::bail;
use implab_scenario::InnerLoopKind;
use implab_tune::TuneOptions;

use super::sweep::jobs_of;

/// Tunes `scenario` into `out` (default `<output_dir>/tune`).
pub(super) fn tune(
    scenario: &Path,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    resume: bool,
    loops: Option<&str>,
) -> anyhow::Result<ExitCode> {
    let jobs = jobs_of(jobs)?;
    // the built-in loops only: the tuning rules are theirs
    let sc = implab_scenario::Scenario::load(scenario)?;
    if sc.raw.tune.is_none() {
        bail!("{} has no [tune] section", scenario.display());
    }
    let loops = loops
        .map(|l| {
            l.split(',')
                .map(|k| k.trim().parse::<InnerLoopKind>())
                .collect::<Result<Vec<_>, _>>()
        })
        .transpose()
        .map_err(|e| anyhow::anyhow!("--loops: {e}"))?;
    let out_dir = out.unwrap_or_else(|| sc.raw.output_dir.join("tune"));
    eprintln!(
        "implab: tuning {} ({}) on {jobs} threads into {}",
        sc.raw.name,
        scenario.display(),
        out_dir.display()
    );
    let start = std::time::Instant::now();
    let outcome = implab_tune::tune(
        &sc,
        &TuneOptions {
            out_dir,
            jobs,
            resume,
            progress: true,
            loops,
        },
    )?;
    for l in &outcome.loops {
        let (s, t) = (&l.shipped, &l.tuned);
        eprintln!(
            "  {:<8} band {:>6.2} Hz → {:>6.2} Hz (free {:.2}, contact {:.2}); {}",
            l.kind.label(),
            s.band_hz(),
            t.band_hz(),
            t.band_free_hz,
            t.band_contact_hz,
            if t.feasible() {
                "every constraint met".to_string()
            } else {
                format!("constraints missed: {}", t.note)
            }
        );
    }
    eprintln!(
        "implab: tuned in {:.1} s; overlay {}, report {}",
        start.elapsed().as_secs_f64(),
        outcome.overlay.display(),
        outcome.report.display()
    );
    Ok(ExitCode::SUCCESS)
}

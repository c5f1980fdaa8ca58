//! `implab check`: every scenario (and case) with `[expect]` run and held
//! against its bounds.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use implab_core::check::Regression;
use implab_core::run::{InnerLoopFactory, OuterLoopFactory};

use super::{cost_of, load, runs_of, within_budget};
use crate::{Loops, EXIT_FAILED};

/// Checks the scenarios under `paths`; exit 1 naming each missed bound.
pub(super) fn check<I, O>(
    paths: &[PathBuf],
    yes: bool,
    loops: &Loops<I, O>,
) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let files = implab_core::check::scenario_files(paths)?;
    let mut scenarios = Vec::new();
    for f in &files {
        for (label, sc) in runs_of(load(f, loops)?)? {
            let Some(e) = &sc.raw.expect else {
                continue;
            };
            within_budget(f, cost_of(&sc)?, yes)?;
            let at = label
                .as_ref()
                .map_or(String::new(), |l| format!("expect.{l}."));
            let bounds = implab_scenario::expect::parse(e)
                .map_err(|(k, m)| anyhow::anyhow!("{}: `{at}{k}`: {m}", f.display()))?;
            scenarios.push((label, sc, bounds));
        }
    }
    if scenarios.is_empty() {
        bail!("no scenario with an [expect] section under the given paths");
    }
    let mut regressions = 0;
    let mut report = |what: String, bounds: usize, missed: &[Regression]| {
        if missed.is_empty() {
            println!("ok    {what} ({bounds} bounds)");
        }
        for r in missed {
            println!("FAIL  {what}: {r}");
        }
        regressions += missed.len();
    };
    for (label, sc, bounds) in &scenarios {
        let (mut inner, mut outer) = (loops.inner.clone(), loops.outer.clone());
        let result = implab_core::run::run_with_loops(sc, &mut inner, &mut outer)?;
        let missed = implab_core::check::evaluate(bounds, &result.metrics);
        let what = match label {
            Some(l) => format!("{} [{l}]", sc.path.display()),
            None => sc.path.display().to_string(),
        };
        report(what, bounds.len(), &missed);
    }
    println!(
        "{} scenarios checked, {regressions} regressions",
        scenarios.len()
    );
    Ok(if regressions == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_FAILED)
    })
}

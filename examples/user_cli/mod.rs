//! The command line of an example controller: `run`, `sweep` and `check` as
//! `implab` has them, with the example's loops in place of the scenario's.
//!
//! ```text
//! <example> run <scenario.toml> [--out DIR]
//! <example> sweep <scenario.toml> [--jobs N] [--out DIR] [--case LABEL]
//! <example> check <files or folders>…
//! ```
//!
//! Exit codes as `implab`'s: 0 ok, 1 a run diverged or a bound was missed,
//! 2 bad input (the message names the file, line and key).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use implab::check::Regression;
use implab::run::{InnerLoopFactory, OuterLoopFactory, RunResult};
use implab::scenario::Scenario;

#[derive(Parser)]
#[command(about = "implab's run, sweep and check with this example's controller")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (every case of one with [cases]) and write its outputs.
    Run {
        /// The scenario file.
        scenario: PathBuf,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a scenario's [sweep]: summary.csv, manifest.json and the plots.
    Sweep {
        /// The scenario file.
        scenario: PathBuf,
        /// Worker threads (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The case to sweep, of a scenario with [cases].
        #[arg(long)]
        case: Option<String>,
    },
    /// Run every scenario with an [expect] section and list the bounds missed.
    Check {
        /// Scenario files, or folders of them (one level deep).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

/// Parses the command line and runs it with the loops from `inner` and
/// `outer` (`implab::run::Builtin` for the scenario's own).
pub fn main<I, O>(inner: I, outer: O) -> ExitCode
where
    I: InnerLoopFactory + Clone + Sync,
    O: OuterLoopFactory + Clone + Sync,
{
    let cli = Cli::parse();
    let done = match cli.command {
        Command::Run { scenario, out } => run(&scenario, out, &inner, &outer).map(|ok| ok.is_ok()),
        Command::Sweep {
            scenario,
            jobs,
            out,
            case,
        } => sweep(&scenario, jobs, out, case.as_deref(), &inner, &outer),
        Command::Check { files } => check(&files, &inner, &outer).map(|missed| {
            let n: usize = missed.iter().map(|(_, m)| m.len()).sum();
            println!("{} scenarios checked, {n} regressions", missed.len());
            n == 0
        }),
    };
    match done {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// A scenario's own runs: the scenario itself, or each of its cases (with its label).
fn runs_of(sc: Scenario) -> anyhow::Result<Vec<(Option<String>, Scenario)>> {
    let cases = sc.cases()?;
    Ok(if cases.is_empty() {
        vec![(None, sc)]
    } else {
        cases.into_iter().map(|(l, c)| (Some(l), c)).collect()
    })
}

/// Runs `path` (each of its cases into `<out>/<case>`, then their
/// comparison) with the user's loops and writes the outputs into `out`
/// (default: the scenario's `output_dir`). The results, or the first
/// divergence's message.
///
/// # Errors
/// A bad scenario, a run that cannot be built, an output that cannot be written.
pub fn run<I, O>(
    path: &Path,
    out: Option<PathBuf>,
    inner: &I,
    outer: &O,
) -> anyhow::Result<Result<Vec<RunResult>, String>>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let sc = Scenario::load(path)?;
    let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let name = sc.raw.name.clone();
    let mut results = Vec::new();
    let mut cases = Vec::new();
    let mut diverged = None;
    for (label, sc) in runs_of(sc)? {
        let here = label.as_ref().map_or(dir.clone(), |l| dir.join(l));
        let result = implab::run::run_with_loops(&sc, &mut inner.clone(), &mut outer.clone())?;
        implab::run::write_outputs(&sc, &result, &here)?;
        eprintln!(
            "{}: imp_track_rms_m = {:.3e}, outputs in {}",
            label.as_deref().unwrap_or(&name),
            result.metrics.imp_track_rms_m.value,
            here.display()
        );
        if let Some((t, why)) = &result.divergence {
            diverged.get_or_insert(format!("diverged at t = {t:.3} s: {why}"));
        }
        if let Some(label) = label {
            // the comparison plots a case's trace decimated, as `implab run` does
            let (trace, _) = implab::record::read_csv_file_decimated(
                &here.join("trace.csv"),
                implab::run::PLOT_ROWS,
            )?;
            cases.push(implab::cases::CaseResult {
                label,
                metrics: result.metrics.clone(),
                trace,
            });
        }
        results.push(result);
    }
    if !cases.is_empty() {
        implab::cases::write_comparison(&dir, &name, &cases)?;
    }
    Ok(match diverged {
        Some(why) => {
            eprintln!("{why}");
            Err(why)
        }
        None => Ok(results),
    })
}

/// Runs the `[sweep]` of `path` (of its case `case`) on `jobs` threads with
/// the user's loops into `out` (default: the scenario's `output_dir`) and
/// draws its plots; whether every run finished without diverging.
///
/// # Errors
/// A bad scenario or sweep, a locked or foreign output folder, a write.
pub fn sweep<I, O>(
    path: &Path,
    jobs: Option<usize>,
    out: Option<PathBuf>,
    case: Option<&str>,
    inner: &I,
    outer: &O,
) -> anyhow::Result<bool>
where
    I: InnerLoopFactory + Clone + Sync,
    O: OuterLoopFactory + Clone + Sync,
{
    let base = Scenario::load(path)?;
    let sc = match case {
        None => base,
        Some(c) => match runs_of(base)?
            .into_iter()
            .find(|(l, _)| l.as_deref() == Some(c))
        {
            Some((_, sc)) => sc,
            None => bail!("--case {c}: {} has no such case", path.display()),
        },
    };
    if sc.raw.sweep.is_none() {
        bail!("{} has no [sweep] section", path.display());
    }
    let sweep = implab::sweep::Sweep::new(&sc)?;
    // an axis over a loop this controller replaces repeats the same runs
    for (key, replaced) in [
        ("controller.inner", !inner.is_builtin()),
        ("controller.outer", !outer.is_builtin()),
    ] {
        if replaced && sweep.param_names().iter().any(|k| k == key) {
            eprintln!("note: this controller replaces the loop of the sweep's `{key}` axis");
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let mut opts = implab::sweep::SweepOptions::new(jobs.unwrap_or(cores).max(1), dir);
    opts.progress = true;
    let outcome = implab::sweep::run_sweep_with(&sweep, &opts, inner, outer)?;
    let ok = outcome.count(implab::sweep::Status::Ok);
    eprintln!(
        "{ok} of {} runs ok; summary {}",
        outcome.status.len(),
        outcome.summary.display()
    );
    if let Some(dir) = outcome.summary.parent() {
        match implab::plot::sweep::plot_sweep_dir(dir) {
            Ok(written) => eprintln!("{} plots under {}", written.len(), dir.display()),
            Err(e @ implab::plot::sweep::PlotSweepError::Nothing { .. }) => {
                eprintln!("no sweep plots: {e}")
            }
            Err(e) => return Err(e).context("drawing the sweep's plots"),
        }
    }
    Ok(ok == outcome.status.len())
}

/// Runs every scenario (every case) with an `[expect]` under `paths` with
/// the user's loops: each run's name and the bounds it missed, printed as
/// `ok` or `FAIL` lines.
///
/// # Errors
/// A path that is not there, a bad scenario or bound, a run that cannot be built.
pub fn check<I, O>(
    paths: &[PathBuf],
    inner: &I,
    outer: &O,
) -> anyhow::Result<Vec<(String, Vec<Regression>)>>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let files = implab::check::scenario_files(paths)?;
    let mut report = Vec::new();
    for f in &files {
        for (label, sc) in runs_of(Scenario::load(f)?)? {
            if sc.raw.expect.is_none() {
                continue;
            }
            let what = match label {
                Some(l) => format!("{} [{l}]", f.display()),
                None => f.display().to_string(),
            };
            let missed =
                implab::check::check_with_loops(&sc, &mut inner.clone(), &mut outer.clone())?;
            if missed.is_empty() {
                println!("ok    {what}");
            }
            for r in &missed {
                println!("FAIL  {what}: {r}");
            }
            report.push((what, missed));
        }
    }
    if report.is_empty() {
        bail!("no scenario with an [expect] section under the given paths");
    }
    Ok(report)
}

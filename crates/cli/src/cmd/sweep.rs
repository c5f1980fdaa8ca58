//! `implab sweep` and `implab merge`: a scenario's `[sweep]` on every core
//! (or one shard of it), and the shards joined.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context};
use implab_core::run::{InnerLoopFactory, OuterLoopFactory};
use implab_scenario::Scenario;
use implab_sweep::{self as sweeps, Status, SweepOptions};

use super::{load, within_budget};
use crate::{Loops, EXIT_FAILED, EXIT_INTERRUPTED};

/// Where a sweep writes: its folder, its shard, whether to break a lock,
/// whether to draw its plots when it finishes.
pub(super) struct Placement {
    /// The output folder (default: the scenario's `output_dir`).
    pub(super) out: Option<PathBuf>,
    /// This machine's shard, if the sweep is split.
    pub(super) shard: Option<sweeps::shard::Shard>,
    /// Take the folder over even if a lock names another holder.
    pub(super) break_lock: bool,
    /// Draw the sweep's plots when it finishes.
    pub(super) plots: bool,
    /// The case to sweep, of a scenario with `[cases]`.
    pub(super) case: Option<String>,
    /// The formats of the summary and the runs' tables.
    pub(super) tables: implab_core::tables::Tables,
}

/// Draws a finished sweep's plots into `dir/plots/`; a sweep with nothing to
/// plot says why and is no failure (its summary is what it produced).
fn sweep_plots(dir: &Path) -> anyhow::Result<()> {
    match implab_plot::sweep::plot_sweep_dir(dir) {
        Ok(written) => {
            eprintln!(
                "implab: wrote {} plots under {} (skip with --no-plots)",
                written.len(),
                dir.join("plots").display()
            );
            Ok(())
        }
        Err(e @ implab_plot::sweep::PlotSweepError::Nothing { .. }) => {
            eprintln!("implab: no sweep plots: {e}");
            Ok(())
        }
        Err(e) => Err(anyhow::Error::new(e).context(format!(
            "the runs and summary are saved in {}, but drawing their plots failed",
            dir.display()
        ))),
    }
}

/// Joins the shards under `dirs` into one summary (and draws its plots).
pub(super) fn merge(
    dirs: &[PathBuf],
    out: Option<&Path>,
    break_lock: bool,
    plots: bool,
    tables: &implab_core::tables::Tables,
) -> anyhow::Result<ExitCode> {
    let m = sweeps::merge::merge_as(dirs, out, break_lock, tables)?;
    let status: Vec<String> = m.status.iter().map(|(s, n)| format!("{n} {s}")).collect();
    eprintln!(
        "implab: merged {} runs from {} shards ({}) into {}",
        m.runs,
        m.shards.len(),
        status.join(", "),
        m.out.join(tables.names("summary").join(" and ")).display()
    );
    if plots {
        sweep_plots(&m.out)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The labels of a scenario's cases, comma-separated.
fn cases_list(cases: &[(String, Scenario)]) -> String {
    cases
        .iter()
        .map(|(l, _)| l.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The worker threads of `--jobs` (none or 0: every core), bounded.
pub(super) fn jobs_of(jobs: Option<usize>) -> anyhow::Result<usize> {
    let cores = std::thread::available_parallelism()
        .map(usize::from)
        .unwrap_or(1);
    let most = implab_scenario::limits::MAX_JOBS.min(64 * cores);
    Ok(match jobs {
        None | Some(0) => cores,
        Some(n) if n > most => {
            bail!("--jobs {n}: at most {most} worker threads on this machine ({cores} cores)")
        }
        Some(n) => n,
    })
}

/// The scenario a sweep sweeps: the file, or the case `--case` names.
fn swept<I, O>(scenario: &Path, case: Option<&str>, loops: &Loops<I, O>) -> anyhow::Result<Scenario>
where
    I: InnerLoopFactory,
    O: OuterLoopFactory,
{
    let base = load(scenario, loops)?;
    let mut cases = base.cases()?;
    let labels = cases_list(&cases);
    Ok(match case {
        None if cases.is_empty() => base,
        None => bail!(
            "{}: the scenario has cases ({labels}); choose the one to sweep with --case",
            scenario.display()
        ),
        Some(c) => match cases.iter().position(|(l, _)| l == c) {
            Some(k) => cases.swap_remove(k).1,
            None if cases.is_empty() => {
                bail!("--case {c}: {} has no [cases]", scenario.display())
            }
            None => bail!(
                "--case {c}: {} has no such case; its cases are {labels}",
                scenario.display()
            ),
        },
    })
}

/// Ctrl-C (or SIGTERM, as a batch system's time limit sends it, or SIGHUP):
/// finish the runs in flight, start no new one, keep every row, release the
/// lock; a second one leaves at once (the finished rows are on disk already).
pub(super) fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
        eprintln!("\nimplab: stopping after the runs in flight (Ctrl-C again to quit now)");
    })
    .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

/// Runs the sweep of `scenario` (or of its case) with `loops`.
#[allow(clippy::too_many_arguments)] // the command's flags, passed on as they are
pub(super) fn sweep<I, O>(
    scenario: &Path,
    place: Placement,
    jobs: Option<usize>,
    trace: bool,
    yes: bool,
    resume: bool,
    video_runs: Vec<usize>,
    loops: &Loops<I, O>,
    code: &str,
) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    // bounds first: nothing is read, expanded or spawned for an absurd --jobs
    let jobs = jobs_of(jobs)?;
    let sc = swept(scenario, place.case.as_deref(), loops)?;
    let Some(sw) = &sc.raw.sweep else {
        bail!("{} has no [sweep] section", scenario.display());
    };
    let n = sweeps::count(sw);
    if n == 0 {
        bail!("{}: the sweep expands to no run", scenario.display());
    }
    if n > sw.max_runs && !yes {
        bail!(
            "{}: the sweep expands to {}, more than its max_runs = {}; \
             pass --yes to run them all or raise sweep.max_runs",
            scenario.display(),
            sweeps::runs_text(n),
            sw.max_runs
        );
    }
    let runs = sweeps::Sweep::new(&sc)?;
    if let Some(&i) = video_runs.iter().find(|&&i| i >= runs.len()) {
        bail!(
            "{}: --video-runs names run {i}, but the sweep has runs 0 to {}",
            scenario.display(),
            runs.len() - 1
        );
    }
    let cost = runs.cost();
    within_budget(scenario, cost, yes)?;
    // a robot whose models disagree is refused before the sweep writes anything
    // (each run checks its own robot too, once per distinct one)
    implab_core::robot::ensure_fit(&sc, &implab_mujoco::Model::from_xml(&sc.scene_path)?)?;
    let out_dir = place.out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let (mine, of) = match place.shard {
        Some(s) => (
            (0..runs.len()).filter(|&i| s.contains(i)).count(),
            format!(" (shard {s} of {})", runs.len()),
        ),
        None => (runs.len(), String::new()),
    };
    eprintln!(
        "implab: {mine} runs{of} of {} on {jobs} threads into {} (the longest: {} control ticks)",
        sc.raw.name,
        out_dir
            .join(place.shard.map(|s| s.dir_name()).unwrap_or_default())
            .display(),
        cost.ticks
    );
    let start = std::time::Instant::now();
    let mut opts = SweepOptions::new(jobs, out_dir);
    opts.trace = trace;
    opts.progress = true;
    opts.resume = resume;
    opts.stop = Some(stop_flag()?);
    opts.video_runs = video_runs;
    opts.film = Some(Arc::new(implab_video::Films::new(code)));
    opts.code_version = code.to_owned();
    opts.figures = Some(Arc::new(implab_plot::RunPlots));
    opts.shard = place.shard;
    opts.break_lock = place.break_lock;
    opts.tables = place.tables;
    let outcome = sweeps::run_sweep_with(&runs, &opts, &loops.inner, &loops.outer)?;
    if let Some(h) = &outcome.took_over {
        eprintln!("implab: took over the stale lock of {h} (that process is gone)");
    }
    if let Some(mib) = crate::bench::peak_rss_mib() {
        eprintln!("implab: peak memory {mib:.1} MiB");
    }
    let finished = outcome.status.iter().flatten().count();
    if outcome.interrupted() {
        eprintln!(
            "implab: interrupted after {finished} of {mine} runs; their rows are in {}; \
             the same command with --resume runs the rest",
            outcome
                .summary
                .with_file_name("summary.partial.csv")
                .display()
        );
        return Ok(ExitCode::from(EXIT_INTERRUPTED));
    }
    eprintln!(
        "implab: {} ok, {} diverged, {} failed ({} resumed) in {:.1} s; summary {}",
        outcome.count(Status::Ok),
        outcome.count(Status::Diverged),
        outcome.count(Status::Failed),
        outcome.resumed,
        start.elapsed().as_secs_f64(),
        outcome.summary.display()
    );
    if place.plots && place.shard.is_none() {
        if let Some(dir) = outcome.summary.parent() {
            sweep_plots(dir)?;
        }
    }
    Ok(if outcome.count(Status::Ok) == outcome.status.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_FAILED)
    })
}

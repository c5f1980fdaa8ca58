//! The `implab` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use implab::scenario::Scenario;
use implab::sweep::{self, Status, SweepOptions};

/// Testbed for robot force and impedance control on MuJoCo 2.2.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one scenario headlessly and write its CSV, metrics and plots.
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also film the run as its `[video]` section says: `video.mp4`
        /// (or PNG frames in `frames/` without ffmpeg).
        #[arg(long)]
        video: bool,
        /// Run even if the run costs more than the budget (see the README's limits).
        #[arg(long)]
        yes: bool,
    },
    /// Write PNG stills of a scenario's scene at given simulated times.
    Snapshot {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Simulated times of the stills, s, comma-separated (e.g. 3.5,6.0).
        #[arg(long, required = true)]
        at: String,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// `scene` (the sky of the scene), `white` or `transparent`
        /// (default: the `[video]` section's).
        #[arg(long)]
        background: Option<String>,
        /// Print the time and the normal force on the stills.
        #[arg(long)]
        overlay: bool,
        /// Image width, px (default: the `[video]` section's).
        #[arg(long)]
        width_px: Option<usize>,
        /// Image height, px (default: the `[video]` section's).
        #[arg(long)]
        height_px: Option<usize>,
    },
    /// Run a scenario's `[sweep]` on every core and write `summary.csv`.
    Sweep {
        /// The scenario file (TOML) with a `[sweep]` section.
        scenario: PathBuf,
        /// Output folder (default: the scenario's `output_dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default, or 0: every core; at most 1024).
        #[arg(long)]
        jobs: Option<usize>,
        /// Also write every run's trace, metrics and plots.
        #[arg(long)]
        trace: bool,
        /// Run even if the sweep expands to more than its `max_runs`, or a run
        /// costs more than the budget.
        #[arg(long)]
        yes: bool,
        /// Keep the runs an interrupted sweep finished and run only the rest.
        #[arg(long)]
        resume: bool,
        /// Film these runs (indices, comma-separated, e.g. 0,17) into their
        /// run folders, as the `[video]` section says.
        #[arg(long)]
        video_runs: Option<String>,
        /// Run only shard K of N (K 0-based; run i belongs to shard i mod N),
        /// into `<out>/shard_K_of_N/`; `env` takes it from a Slurm job array
        /// or a Kubernetes Indexed Job.
        #[arg(long, value_name = "K/N|env")]
        shard: Option<String>,
        /// The number of shards for `--shard env` (default: the
        /// IMPLAB_SHARD_COUNT variable, else SLURM_ARRAY_TASK_COUNT).
        #[arg(long, value_name = "N")]
        shard_count: Option<usize>,
        /// Take the output folder over even if a lock names another holder
        /// (one on another host that is known to be gone).
        #[arg(long)]
        break_lock: bool,
        /// The case of a scenario with `[cases]` whose sweep to run (its
        /// runs go to the case's folder).
        #[arg(long)]
        case: Option<String>,
        /// Do not draw the sweep's plots when it finishes (`implab plot` draws
        /// them later; a shard never draws them, its merge does).
        #[arg(long)]
        no_plots: bool,
    },
    /// Join the shards of a sweep into one `summary.csv`, identical to the
    /// single-machine sweep's, and draw its plots.
    Merge {
        /// Shard folders (`shard_K_of_N/`), or folders that hold them.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: the folder the shards lie in).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Take the output folder over even if a lock names another holder.
        #[arg(long)]
        break_lock: bool,
        /// Do not draw the merged sweep's plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Re-draw the plots of a run folder or a sweep folder from its CSVs
    /// (PNG and SVG), without re-running.
    Plot {
        /// A run's output folder (with `trace.csv`) or a sweep's (with `summary.csv`).
        dir: PathBuf,
    },
    /// Measure the loop against bare `mj_step`, the controllers' tick times,
    /// sweep scaling and sweep memory.
    Bench {
        /// The scenario to measure on.
        #[arg(default_value = "scenarios/press_and_wipe.toml")]
        scenario: PathBuf,
        /// Skip the memory measurement (sweeps of 100, 1 000 and 10 000 short
        /// runs, and an hour-long run, in child processes).
        #[arg(long)]
        no_memory: bool,
        /// Only the memory measurement.
        #[arg(long, conflicts_with = "no_memory")]
        memory_only: bool,
    },
    /// Run scenarios with an `[expect]` section and fail naming each figure
    /// that misses its bound.
    Check {
        /// Scenario files or folders of them.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Run even if a scenario costs more than the budget.
        #[arg(long)]
        yes: bool,
    },
}

/// Exit code: a run diverged, or a checked figure regressed.
const EXIT_FAILED: u8 = 1;
/// Exit code: bad input (scenario, model, paths) or an I/O failure.
const EXIT_ERROR: u8 = 2;
/// Exit code: a sweep stopped by Ctrl-C (128 + SIGINT).
const EXIT_INTERRUPTED: u8 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    quiet_panics();
    // MuJoCo's large buffers are mappings of their own, freed to the system:
    // a run's and a sweep's peak memory do not depend on the heap's history
    implab_mujoco::alloc::fix_mmap_threshold(128 * 1024);
    // a MuJoCo fatal error arrives as a panic (see implab_mujoco::handlers)
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::from(EXIT_ERROR)
        }
        Err(panic) => {
            eprintln!(
                "error: {} (an internal failure, not bad input)",
                sweep::panic_message(panic.as_ref())
            );
            ExitCode::from(EXIT_FAILED)
        }
    }
}

/// A panic prints one line (where it happened) instead of the default
/// message and backtrace note; a MuJoCo fatal error prints nothing here, its
/// catcher reports it. `RUST_BACKTRACE=1` (or `full`) keeps the default hook
/// with its backtrace.
fn quiet_panics() {
    if std::env::var_os("RUST_BACKTRACE").is_some_and(|v| v != "0") {
        return;
    }
    implab_mujoco::handlers::set_report_fatal(false);
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        if payload
            .downcast_ref::<implab_mujoco::handlers::MjFatal>()
            .is_some()
        {
            return;
        }
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "implab: internal error{at}: {} (RUST_BACKTRACE=1 shows a backtrace)",
            sweep::panic_message(payload)
        );
    }));
}

/// An error with its causes, each once (an I/O error is often both a cause
/// and part of its context's text).
fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if !text.contains(&c) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&c);
        }
    }
    text
}

/// Refuses a run above the budget unless `yes`.
fn within_budget(path: &Path, cost: implab::limits::Cost, yes: bool) -> anyhow::Result<()> {
    if !cost.within_budget() && !yes {
        bail!(
            "{}: a run of {} costs more than the budget; pass --yes to run it anyway \
             (or shorten the trajectory, or raise sim.timestep_s)",
            path.display(),
            cost.describe()
        );
    }
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run {
            scenario,
            out,
            video,
            yes,
        } => run_one(&scenario, out, video, yes),
        Command::Snapshot {
            scenario,
            at,
            out,
            background,
            overlay,
            width_px,
            height_px,
        } => snapshot(
            &scenario,
            &at,
            out,
            background.as_deref(),
            overlay,
            (width_px, height_px),
        ),
        Command::Sweep {
            scenario,
            out,
            jobs,
            trace,
            yes,
            resume,
            shard,
            shard_count,
            break_lock,
            video_runs,
            case,
            no_plots,
        } => {
            let shard = match shard.as_deref() {
                None => None,
                Some("env") => Some(sweep::shard::Shard::from_env(
                    |v| std::env::var(v).ok(),
                    shard_count,
                )?),
                Some(text) => Some(sweep::shard::Shard::parse(text)?),
            };
            let place = Placement {
                out,
                shard,
                break_lock,
                plots: !no_plots,
                case,
            };
            let video_runs = match video_runs {
                Some(v) => implab::video::parse_runs(&v)?,
                None => Vec::new(),
            };
            run_sweep(&scenario, place, jobs, trace, yes, resume, video_runs)
        }
        Command::Merge {
            dirs,
            out,
            break_lock,
            no_plots,
        } => merge(&dirs, out.as_deref(), break_lock, !no_plots),
        Command::Check { paths, yes } => check(&paths, yes),
        Command::Plot { dir } => {
            if !dir.is_dir() {
                bail!(
                    "{}: not a folder (give a run's or a sweep's output folder)",
                    dir.display()
                );
            }
            let written = implab::plot::sweep::plot_dir(&dir)?;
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
        Command::Bench {
            scenario,
            no_memory,
            memory_only,
        } => {
            let exe = std::env::current_exe().context("locating the implab binary")?;
            let rows = if memory_only {
                implab::bench::memory_rows(&Scenario::load(&scenario)?, &exe)?
            } else {
                implab::bench::bench(&scenario, &exe, !no_memory)?
            };
            println!("| measurement | value | target |\n|---|---|---|");
            for r in rows {
                println!("| {} | {} | {} |", r.what, r.value, r.target);
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn run_one(
    scenario: &Path,
    out: Option<PathBuf>,
    video: bool,
    yes: bool,
) -> anyhow::Result<ExitCode> {
    let text = implab::scenario::read_text(scenario)?;
    let sc = Scenario::parse(scenario, &text)?;
    let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let cases = sc.cases()?;
    if cases.is_empty() {
        return Ok(run_and_write(&sc, &dir, video, yes)?.1);
    }
    // every case on its own, into its own folder; then the comparison
    implab::output::check_targets(&dir, &implab::cases::COMPARISON_FILES)?;
    let mut results = Vec::new();
    let mut code = ExitCode::SUCCESS;
    for (label, case) in &cases {
        eprintln!("implab: case `{label}`");
        let case_dir = dir.join(label);
        let (result, c) = run_and_write(case, &case_dir, video, yes)?;
        if c != ExitCode::SUCCESS {
            code = c;
        }
        let Some(result) = result else {
            continue;
        };
        let (trace, _) = implab::record::read_csv_file_decimated(
            &case_dir.join("trace.csv"),
            implab::run::PLOT_ROWS,
        )?;
        results.push(implab::cases::CaseResult {
            label: label.clone(),
            metrics: result.metrics,
            trace,
        });
    }
    if !results.is_empty() {
        implab::cases::write_comparison(&dir, &sc.raw.name, &results)?;
        eprintln!(
            "implab: {} cases compared in {}",
            results.len(),
            dir.join(implab::cases::COMPARISON_FILES[0]).display()
        );
    }
    Ok(code)
}

/// Runs one scenario into `dir` and writes its outputs; the result (none if
/// the run failed in a MuJoCo fatal error) and the exit code.
fn run_and_write(
    sc: &Scenario,
    dir: &Path,
    video: bool,
    yes: bool,
) -> anyhow::Result<(Option<implab::run::RunResult>, ExitCode)> {
    let scenario = sc.path.as_path();
    let cost = implab::limits::cost(&sc.raw)
        .map_err(|(k, m)| implab::scenario::key_error(scenario, &sc.text, &k, m))?;
    within_budget(scenario, cost, yes)?;
    eprintln!(
        "implab: running {} ({}): {} control ticks, {} physics steps",
        sc.raw.name,
        scenario.display(),
        cost.ticks,
        cost.steps
    );
    // a folder in the way is refused before anything is written; a run that
    // fails takes its streamed trace (or the folder it created) with it
    implab::output::check_targets(dir, &implab::run::OUTPUT_FILES)?;
    let streamed = implab::output::Streamed::new(dir, &["trace.csv", "trace.csv.partial"]);
    let opts = implab::run::RunOptions {
        trace_csv: Some(dir.join("trace.csv")),
        bounded: true,
        ..implab::run::RunOptions::default()
    };
    // a MuJoCo fatal error (a panic) fails this run: one line, exit 1
    let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
        || -> anyhow::Result<implab::run::RunResult> {
            let world = implab::run::World::load(sc)?;
            if !video {
                return Ok(implab::run::run_in_with(sc, world, &opts, None)?);
            }
            let mut rec = implab::video::Recorder::new(sc, &world, dir)?;
            let result = implab::run::run_in_with(sc, world, &opts, Some(&mut rec))?;
            eprintln!("implab: {}", rec.finish()?.message());
            Ok(result)
        },
    ));
    let result = match attempt {
        Ok(r) => r?,
        Err(panic) => {
            eprintln!(
                "implab: the run failed: {}",
                sweep::panic_message(panic.as_ref())
            );
            return Ok((None, ExitCode::from(EXIT_FAILED)));
        }
    };
    implab::run::write_outputs(sc, &result, dir)?;
    streamed.keep();
    if let Some(mib) = implab::bench::peak_rss_mib() {
        eprintln!("implab: peak memory {mib:.1} MiB");
    }
    if let Some(s) = result.sleep {
        eprintln!(
            "implab: dinnerware asleep (robot-only model) for {} of {} ticks, {} wake-ups",
            s.robot_only_ticks, s.ticks, s.wakes
        );
    }
    eprintln!(
        "implab: {} ticks ({:.2} s simulated) in {:.3} s wall; outputs in {}",
        result.ticks,
        result.end_s,
        result.wall_s,
        dir.display()
    );
    for (name, value, note) in result.metrics.to_rows() {
        match note {
            Some(n) => eprintln!("  {name:<20} {value:>12.6e}  ({n})"),
            None => eprintln!("  {name:<20} {value:>12.6e}"),
        }
    }
    let code = if let Some((t, why)) = &result.divergence {
        eprintln!("implab: the run diverged at t = {t:.4} s: {why}");
        ExitCode::from(EXIT_FAILED)
    } else {
        ExitCode::SUCCESS
    };
    Ok((Some(result), code))
}

/// `implab snapshot`: stills at the given times.
fn snapshot(
    scenario: &Path,
    at: &str,
    out: Option<PathBuf>,
    background: Option<&str>,
    overlay: bool,
    size_px: (Option<usize>, Option<usize>),
) -> anyhow::Result<ExitCode> {
    let text = implab::scenario::read_text(scenario)?;
    let times = implab::video::parse_times(at)?;
    let background = background
        .map(|b| {
            implab::video::parse_background(b).with_context(|| {
                format!("--background: unknown `{b}`; one of scene, white, transparent")
            })
        })
        .transpose()?;
    let mut sc = Scenario::parse(scenario, &text)?;
    let cost = implab::limits::cost(&sc.raw)
        .map_err(|(k, m)| implab::scenario::key_error(scenario, &text, &k, m))?;
    within_budget(scenario, cost, false)?;
    if size_px.0.is_some() || size_px.1.is_some() {
        let mut v = sc.raw.video.clone().unwrap_or_default();
        v.width_px = size_px.0.unwrap_or(v.width_px);
        v.height_px = size_px.1.unwrap_or(v.height_px);
        implab::video::validate(&v).map_err(|(k, m)| {
            anyhow::anyhow!(
                "--{}: {m}",
                k.trim_start_matches("video.").replace('_', "-")
            )
        })?;
        sc.raw.video = Some(v);
    }
    let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let world = implab::run::World::load(&sc)?;
    let mut shots = implab::video::Snapshots::new(&sc, &world, &times, background, overlay, &dir)?;
    let result = implab::run::run_observed(&sc, world, Some(&mut shots))?;
    for p in &shots.written {
        eprintln!("implab: wrote {}", p.display());
    }
    if !shots.missing().is_empty() {
        let (t, why) = result.divergence.clone().unwrap_or_default();
        eprintln!(
            "implab: no still at {:?} s: the run diverged at t = {t:.4} s: {why}",
            shots.missing()
        );
        return Ok(ExitCode::from(EXIT_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}

/// Where a sweep writes: its folder, its shard, whether to break a lock,
/// whether to draw its plots when it finishes.
struct Placement {
    out: Option<PathBuf>,
    shard: Option<sweep::shard::Shard>,
    break_lock: bool,
    plots: bool,
    /// The case to sweep, of a scenario with `[cases]`.
    case: Option<String>,
}

/// Draws a finished sweep's plots into `dir/plots/`; a sweep with nothing to
/// plot says why and is no failure (its summary is what it produced).
fn sweep_plots(dir: &Path) -> anyhow::Result<()> {
    match implab::plot::sweep::plot_sweep_dir(dir) {
        Ok(written) => {
            eprintln!(
                "implab: wrote {} plots under {} (skip with --no-plots)",
                written.len(),
                dir.join("plots").display()
            );
            Ok(())
        }
        Err(e @ implab::plot::sweep::PlotSweepError::Nothing { .. }) => {
            eprintln!("implab: no sweep plots: {e}");
            Ok(())
        }
        Err(e) => Err(anyhow::Error::new(e).context(format!(
            "the runs and summary are saved in {}, but drawing their plots failed",
            dir.display()
        ))),
    }
}

fn merge(
    dirs: &[PathBuf],
    out: Option<&Path>,
    break_lock: bool,
    plots: bool,
) -> anyhow::Result<ExitCode> {
    let m = sweep::merge::merge(dirs, out, break_lock)?;
    let status: Vec<String> = m.status.iter().map(|(s, n)| format!("{n} {s}")).collect();
    eprintln!(
        "implab: merged {} runs from {} shards ({}) into {}",
        m.runs,
        m.shards.len(),
        status.join(", "),
        m.out.join("summary.csv").display()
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

fn run_sweep(
    scenario: &Path,
    place: Placement,
    jobs: Option<usize>,
    trace: bool,
    yes: bool,
    resume: bool,
    video_runs: Vec<usize>,
) -> anyhow::Result<ExitCode> {
    // bounds first: nothing is read, expanded or spawned for an absurd --jobs
    let cores = std::thread::available_parallelism()
        .map(usize::from)
        .unwrap_or(1);
    let jobs = match jobs {
        None | Some(0) => cores,
        Some(n) if n > implab::limits::MAX_JOBS.min(64 * cores) => bail!(
            "--jobs {n}: at most {} worker threads on this machine ({cores} cores)",
            implab::limits::MAX_JOBS.min(64 * cores)
        ),
        Some(n) => n,
    };
    let text = implab::scenario::read_text(scenario)?;
    let base = Scenario::parse(scenario, &text)?;
    let mut cases = base.cases()?;
    let labels = || cases_list(&cases);
    let sc = match &place.case {
        None if cases.is_empty() => base,
        None => bail!(
            "{}: the scenario has cases ({}); choose the one to sweep with --case",
            scenario.display(),
            labels()
        ),
        Some(c) => match cases.iter().position(|(l, _)| l == c) {
            Some(k) => cases.swap_remove(k).1,
            None if cases.is_empty() => {
                bail!("--case {c}: {} has no [cases]", scenario.display())
            }
            None => bail!(
                "--case {c}: {} has no such case; its cases are {}",
                scenario.display(),
                labels()
            ),
        },
    };
    let Some(sw) = &sc.raw.sweep else {
        bail!("{} has no [sweep] section", scenario.display());
    };
    let n = sweep::count(sw);
    if n == 0 {
        bail!("{}: the sweep expands to no run", scenario.display());
    }
    if n > sw.max_runs && !yes {
        bail!(
            "{}: the sweep expands to {n} runs, more than its max_runs = {}; \
             pass --yes to run them all or raise sweep.max_runs",
            scenario.display(),
            sw.max_runs
        );
    }
    let runs = sweep::Sweep::new(&sc)?;
    if let Some(&i) = video_runs.iter().find(|&&i| i >= runs.len()) {
        bail!(
            "{}: --video-runs names run {i}, but the sweep has runs 0 to {}",
            scenario.display(),
            runs.len() - 1
        );
    }
    let cost = runs.cost();
    within_budget(scenario, cost, yes)?;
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
    // Ctrl-C (or SIGTERM, as a batch system's time limit sends it, or SIGHUP):
    // finish the runs in flight, start no new one, keep every row, release the
    // lock; a second one leaves at once (the finished rows are on disk already)
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
        eprintln!("\nimplab: stopping after the runs in flight (Ctrl-C again to quit now)");
    })
    .context("installing the Ctrl-C handler")?;
    let start = std::time::Instant::now();
    let outcome = sweep::run_sweep(
        &runs,
        &SweepOptions {
            jobs,
            trace,
            out_dir: out_dir.clone(),
            progress: true,
            resume,
            stop: Some(stop),
            video_runs,
            shard: place.shard,
            break_lock: place.break_lock,
        },
    )?;
    if let Some(h) = &outcome.took_over {
        eprintln!("implab: took over the stale lock of {h} (that process is gone)");
    }
    if let Some(mib) = implab::bench::peak_rss_mib() {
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

fn check(paths: &[PathBuf], yes: bool) -> anyhow::Result<ExitCode> {
    let files = implab::check::scenario_files(paths)?;
    let mut scenarios = Vec::new();
    for f in &files {
        let text = implab::scenario::read_text(f)?;
        let base = Scenario::parse(f, &text)?;
        let cases = base.cases()?;
        let runs: Vec<(Option<String>, Scenario)> = if cases.is_empty() {
            vec![(None, base)]
        } else {
            cases.into_iter().map(|(l, c)| (Some(l), c)).collect()
        };
        for (label, sc) in runs {
            let Some(e) = &sc.raw.expect else {
                continue;
            };
            let cost = implab::limits::cost(&sc.raw)
                .map_err(|(k, m)| implab::scenario::key_error(f, &text, &k, m))?;
            within_budget(f, cost, yes)?;
            let at = label
                .as_ref()
                .map_or(String::new(), |l| format!("expect.{l}."));
            let bounds = implab::check::parse(e)
                .map_err(|(k, m)| anyhow::anyhow!("{}: `{at}{k}`: {m}", f.display()))?;
            scenarios.push((label, sc, bounds));
        }
    }
    if scenarios.is_empty() {
        bail!("no scenario with an [expect] section under the given paths");
    }
    let mut regressions = 0;
    let mut report = |what: String, bounds: usize, missed: &[implab::check::Regression]| {
        if missed.is_empty() {
            println!("ok    {what} ({bounds} bounds)");
        }
        for r in missed {
            println!("FAIL  {what}: {r}");
        }
        regressions += missed.len();
    };
    for (label, sc, bounds) in &scenarios {
        let result = implab::run::run(sc)?;
        let missed = implab::check::evaluate(bounds, &result.metrics);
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

//! `implab run`: one scenario (or each of its cases) into its folder, with
//! the metrics table.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use implab_core::cases::CaseResult;
use implab_core::output::{check_targets, Staged, Streamed};
use implab_core::record::SinkTo;
use implab_core::run::{
    self, InnerLoopFactory, OuterLoopFactory, RunFigures, RunOptions, RunResult, World,
};
use implab_plot::RunPlots;
use implab_scenario::Scenario;
use implab_video::Recorder;

use super::{cost_of, load, within_budget};
use crate::{Loops, EXIT_FAILED};

/// What a run records beside its metrics: a film, an MCAP recording, its
/// tables in which formats.
pub(super) struct Records {
    /// Film it (`video.mp4`).
    pub(super) video: bool,
    /// Record it as `run.mcap`.
    pub(super) mcap: bool,
    /// The formats of its tables.
    pub(super) tables: implab_core::tables::Tables,
}

/// The MCAP recording of a run.
const MCAP_FILE: &str = "run.mcap";

/// Runs a scenario (each of its cases into `<dir>/<case>/`, then their
/// comparison) into `out` (default: its `output_dir`), filmed with `video`.
pub(super) fn run<I, O>(
    scenario: &Path,
    out: Option<PathBuf>,
    records: Records,
    yes: bool,
    loops: &Loops<I, O>,
    code_version: &str,
) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let sc = load(scenario, loops)?;
    let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
    let cases = sc.cases()?;
    if cases.is_empty() {
        return Ok(run_and_write(&sc, &dir, &records, yes, loops, code_version)?.1);
    }
    // every case on its own, into its own folder; then the comparison
    check_targets(
        &dir,
        &[
            implab_core::cases::COMPARISON_CSV,
            implab_plot::COMPARISON_PNG,
        ],
    )?;
    let mut results = Vec::new();
    let mut code = ExitCode::SUCCESS;
    for (label, case) in &cases {
        eprintln!("implab: case `{label}`");
        let case_dir = dir.join(label);
        let (result, c) = run_and_write(case, &case_dir, &records, yes, loops, code_version)?;
        if c != ExitCode::SUCCESS {
            code = c;
        }
        let Some(result) = result else {
            continue;
        };
        let tables = &records.tables;
        let (trace, _) = tables
            .read_trace_decimated(&tables.trace_file(&case_dir), run::PLOT_ROWS)
            .map_err(|e| anyhow::anyhow!(e))?;
        results.push(CaseResult {
            label: label.clone(),
            metrics: result.metrics,
            trace,
        });
    }
    if records.video && cases.len() > 1 {
        super::video::compose_cases(&sc, &dir, &cases, code_version);
    }
    if !results.is_empty() {
        let mut set = Staged::new(&dir)?;
        implab_core::cases::write_comparison(&mut set, &results)?;
        implab_plot::draw_comparison(&mut set, &sc.raw.name, &results)?;
        set.commit()?;
        eprintln!(
            "implab: {} cases compared in {}",
            results.len(),
            dir.join(implab_core::cases::COMPARISON_CSV).display()
        );
    }
    Ok(code)
}

/// Runs one scenario into `dir` and writes its outputs; the result (none if
/// the run failed in a MuJoCo fatal error) and the exit code.
fn run_and_write<I, O>(
    sc: &Scenario,
    dir: &Path,
    records: &Records,
    yes: bool,
    loops: &Loops<I, O>,
    code: &str,
) -> anyhow::Result<(Option<RunResult>, ExitCode)>
where
    I: InnerLoopFactory + Clone,
    O: OuterLoopFactory + Clone,
{
    let scenario = sc.path.as_path();
    let cost = cost_of(sc)?;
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
    let figures = RunPlots;
    let tables = &records.tables;
    let video = records.video;
    let mut names = run::output_files(tables);
    names.extend(figures.files());
    if records.mcap {
        names.push(MCAP_FILE.into());
    }
    check_targets(dir, &names.iter().map(String::as_str).collect::<Vec<_>>())?;
    // the Parquet trace and the recording remove their own temporary files
    let streamed = Streamed::new(dir, &["trace.csv", "trace.csv.partial"]);
    let mcap = records.mcap.then(implab_io::mcap::Mcap::new);
    let mut sinks = Vec::new();
    if let (Some(o), Some(name)) = (tables.writes_other(), tables.other_name("trace")) {
        sinks.push(SinkTo::new(o.clone(), dir.join(name)));
    }
    if let Some(m) = &mcap {
        sinks.push(SinkTo::new(Arc::new(m.clone()), dir.join(MCAP_FILE)));
    }
    let opts = RunOptions {
        trace_csv: tables.csv.then(|| dir.join("trace.csv")),
        bounded: true,
        sinks,
        code_version: code.to_owned(),
        ..RunOptions::default()
    };
    // a MuJoCo fatal error (a panic) fails this run: one line, exit 1
    let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
        || -> anyhow::Result<RunResult> {
            let world = World::load(sc)?;
            let (mut inner, mut outer) = (loops.inner.clone(), loops.outer.clone());
            if !video {
                return Ok(run::run_in_with_loops(
                    sc, world, &opts, None, &mut inner, &mut outer,
                )?);
            }
            let mut rec = Recorder::with_code_version(sc, &world, dir, code)?;
            if let Some(m) = mcap.clone() {
                rec = rec.with_tap(Box::new(move |t, frame| {
                    m.push_image(t, frame.width, frame.height, &frame.rgba)
                }));
            }
            let result =
                run::run_in_with_loops(sc, world, &opts, Some(&mut rec), &mut inner, &mut outer)?;
            eprintln!("implab: {}", rec.finish()?.message());
            Ok(result)
        },
    ));
    let result = match attempt {
        Ok(r) => r?,
        Err(panic) => {
            eprintln!(
                "implab: the run failed: {}",
                implab_sweep::panic_message(panic.as_ref())
            );
            return Ok((None, ExitCode::from(EXIT_FAILED)));
        }
    };
    run::write_outputs_as(sc, &result, dir, Some(&figures), tables)?;
    streamed.keep();
    if records.mcap {
        eprintln!("implab: recording in {}", dir.join(MCAP_FILE).display());
    }
    if let Some(mib) = crate::bench::peak_rss_mib() {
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
    print_metrics(&result);
    let code = if let Some((t, why)) = &result.divergence {
        eprintln!("implab: the run diverged at t = {t:.4} s: {why}");
        ExitCode::from(EXIT_FAILED)
    } else {
        ExitCode::SUCCESS
    };
    Ok((Some(result), code))
}

/// The metrics table of a run, one figure a line with its reason where NaN,
/// after the loops that ran.
fn print_metrics(result: &RunResult) {
    let loops = &result.metrics.loops;
    eprintln!("  {:<20} {:>12}", "inner_loop", loops.inner);
    eprintln!("  {:<20} {:>12}", "outer_loop", loops.outer);
    for (name, value, note) in result.metrics.to_rows() {
        match note {
            Some(n) => eprintln!("  {name:<20} {value:>12.6e}  ({n})"),
            None => eprintln!("  {name:<20} {value:>12.6e}"),
        }
    }
}

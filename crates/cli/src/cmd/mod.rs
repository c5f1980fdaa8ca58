//! The commands, one module each, and what they share.

mod check;
mod guards;
mod plot;
mod robot;
mod run;
mod snapshot;
mod sweep;
mod tune;
mod video;
mod zwidth;

use std::path::Path;
use std::process::ExitCode;

use anyhow::{bail, Context};
use implab_core::run::{InnerLoopFactory, OuterLoopFactory};
use implab_scenario::limits::Cost;
use implab_scenario::Scenario;

use crate::args::{Cli, Command};
use crate::Loops;

/// Runs one command; `code` is the code version its outputs record.
pub(crate) fn dispatch<I, O>(cli: Cli, loops: &Loops<I, O>, code: &str) -> anyhow::Result<ExitCode>
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    match cli.command {
        Command::Run {
            scenario,
            out,
            video,
            yes,
            format,
            mcap,
        } => run::run(
            &scenario,
            out,
            run::Records {
                video,
                mcap,
                tables: format.tables(),
            },
            yes,
            loops,
            code,
        ),
        Command::Snapshot {
            scenario,
            at,
            out,
            background,
            overlay,
            width_px,
            height_px,
        } => snapshot::snapshot(
            &scenario,
            &at,
            out,
            background.as_deref(),
            overlay,
            (width_px, height_px),
            loops,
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
            format,
        } => {
            let shard = shard_of(shard.as_deref(), shard_count)?;
            let place = sweep::Placement {
                out,
                shard,
                break_lock,
                plots: !no_plots,
                case,
                tables: format.tables(),
            };
            let video_runs = match video_runs {
                Some(v) => implab_video::parse_runs(&v)?,
                None => Vec::new(),
            };
            sweep::sweep(
                &scenario, place, jobs, trace, yes, resume, video_runs, loops, code,
            )
        }
        Command::Merge {
            dirs,
            out,
            break_lock,
            no_plots,
            format,
        } => sweep::merge(
            &dirs,
            out.as_deref(),
            break_lock,
            !no_plots,
            &format.tables(),
        ),
        Command::Zwidth {
            scenario,
            out,
            jobs,
            resume,
            shard,
            shard_count,
            merge,
            tuning,
            set,
            break_lock,
            no_plots,
        } => {
            let shard = shard_of(shard.as_deref(), shard_count)?;
            zwidth::zwidth(
                &scenario,
                zwidth::Request {
                    out,
                    jobs,
                    resume,
                    shard,
                    merge,
                    tuning,
                    set,
                    break_lock,
                    plots: !no_plots,
                    code_version: code.to_owned(),
                },
                loops,
            )
        }
        Command::Video { command } => video::video(command, code),
        Command::Check { paths, yes } => check::check(&paths, yes, loops),
        Command::Robot { action } => robot::robot(action, loops),
        Command::Tune {
            scenario,
            out,
            jobs,
            resume,
            loops,
        } => tune::tune(&scenario, out, jobs, resume, loops.as_deref()),
        Command::Plot { dir } => plot::plot(&dir),
        Command::Bench {
            scenario,
            no_memory,
            memory_only,
            quick,
            python,
            json,
        } => {
            let exe = std::env::current_exe().context("locating the implab binary")?;
            let report = if memory_only {
                crate::bench::Report {
                    rows: crate::bench::memory_rows(&Scenario::load(&scenario)?, &exe)?,
                    python: None,
                }
            } else {
                let opts = crate::bench::BenchOptions {
                    memory: !no_memory && !quick,
                    quick,
                    python,
                };
                crate::bench::bench(&scenario, &exe, &opts)?
            };
            println!("| measurement | value | target |\n|---|---|---|");
            for r in &report.rows {
                println!("| {} | {} | {} |", r.what, r.value, r.target);
            }
            if let Some(path) = json {
                let text = serde_json::to_string_pretty(&report.to_json())?;
                std::fs::write(&path, text + "\n")
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Refuses a run above the budget unless `yes`.
fn within_budget(path: &Path, cost: Cost, yes: bool) -> anyhow::Result<()> {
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

/// A scenario's cost, refused by key when it cannot be counted.
fn cost_of(sc: &Scenario) -> anyhow::Result<Cost> {
    Ok(implab_scenario::limits::cost(&sc.raw)
        .map_err(|(k, m)| implab_scenario::key_error(&sc.path, &sc.text, &k, m))?)
}

/// A scenario file read once and parsed, with the user's loops of `loops`
/// registered (it may name them and hold their sections).
fn load<I, O>(path: &Path, loops: &Loops<I, O>) -> anyhow::Result<Scenario>
where
    I: InnerLoopFactory,
    O: OuterLoopFactory,
{
    let registry = loops.registry()?;
    let text = implab_scenario::document::read_text(path)?;
    Ok(Scenario::parse_with(path, &text, &registry)?)
}

/// A scenario's runs: itself, or each of its cases with its label.
fn runs_of(sc: Scenario) -> anyhow::Result<Vec<(Option<String>, Scenario)>> {
    let cases = sc.cases()?;
    Ok(if cases.is_empty() {
        vec![(None, sc)]
    } else {
        cases.into_iter().map(|(l, c)| (Some(l), c)).collect()
    })
}

/// The shard of `--shard K/N|env` (with `--shard-count N` for `env`).
fn shard_of(
    shard: Option<&str>,
    shard_count: Option<usize>,
) -> anyhow::Result<Option<implab_sweep::shard::Shard>> {
    guards::shard_count_needs_env(shard, shard_count)?;
    Ok(match shard {
        None => None,
        Some("env") => Some(implab_sweep::shard::Shard::from_env(
            |v| std::env::var(v).ok(),
            shard_count,
        )?),
        Some(text) => Some(implab_sweep::shard::Shard::parse(text)?),
    })
}

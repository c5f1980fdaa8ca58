//! The `implab` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use implab::scenario::Scenario;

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
    },
}

/// Exit code: the run diverged (its outputs are written and flag it).
const EXIT_DIVERGED: u8 = 1;
/// Exit code: bad input (scenario, model, paths) or an I/O failure.
const EXIT_ERROR: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run { scenario, out } => {
            let sc = Scenario::load(&scenario)?;
            let dir = out.unwrap_or_else(|| sc.raw.output_dir.clone());
            eprintln!("implab: running {} ({})", sc.raw.name, scenario.display());
            let result = implab::run::run(&sc)?;
            implab::run::write_outputs(&sc, &result, &dir)?;
            let ticks = result.trace.len();
            eprintln!(
                "implab: {ticks} ticks ({:.2} s simulated) in {:.3} s wall; outputs in {}",
                result.trace.t_s.last().copied().unwrap_or(0.0),
                result.wall_s,
                dir.display()
            );
            for (name, value, note) in result.metrics.to_rows() {
                match note {
                    Some(n) => eprintln!("  {name:<20} {value:>12.6e}  ({n})"),
                    None => eprintln!("  {name:<20} {value:>12.6e}"),
                }
            }
            if let Some((t, why)) = &result.divergence {
                eprintln!("implab: the run diverged at t = {t:.4} s: {why}");
                return Ok(ExitCode::from(EXIT_DIVERGED));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

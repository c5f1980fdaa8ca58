//! implab's command line: `run`, `snapshot`, `sweep`, `merge`, `plot`,
//! `check` and `bench`, with the scenario's own controllers ([`main`]) or a
//! user's ([`main_with`]: the same commands, output and exit codes, from the
//! user's own `main`).
//!
//! Exit codes: 0 success; 1 a run diverged or failed, or `check` found a
//! regression; 2 bad input (the message names the file, line and key); 130 a
//! sweep stopped by Ctrl-C.

pub mod args;
pub mod bench;
mod cmd;
pub mod formats;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches};
use implab_core::run::{Builtin, InnerLoopFactory, OuterLoopFactory};

pub use args::{Cli, Command};
pub use implab_core::BuildInfo;

/// Exit code: a run diverged, or a checked figure regressed.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input (scenario, model, paths) or an I/O failure.
pub const EXIT_ERROR: u8 = 2;
/// Exit code: a sweep stopped by Ctrl-C (128 + SIGINT).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The loops every command runs: the user's inner and outer loop factories
/// ([`Builtin`] for either: the one the scenario names).
#[derive(Debug, Clone, Copy)]
pub struct Loops<I, O> {
    /// Builds each run's inner loop.
    pub inner: I,
    /// Builds each run's outer loop.
    pub outer: O,
}

impl<I: InnerLoopFactory, O: OuterLoopFactory> Loops<I, O> {
    /// The user loops these factories bring, for reading scenarios that
    /// name them ([`implab_core::run::registry`]).
    ///
    /// # Errors
    /// A loop's name or section that cannot be registered.
    pub fn registry(
        &self,
    ) -> Result<implab_scenario::Registry, implab_scenario::registry::RegistryError> {
        implab_core::run::registry(&self.inner, &self.outer)
    }
}

/// `implab` with the scenario's own controllers: parses the process's
/// arguments, runs the command and returns its exit code.
#[must_use]
pub fn main() -> ExitCode {
    main_with(Builtin, Builtin)
}

/// `implab` with a user's inner loop, outer loop or both ([`Builtin`] for
/// either): every command as `implab` has it, the same output files, metrics
/// table and exit codes, the user's loops in place of those the scenario
/// names. The code version is unknown here: `implab::cli::main_with` (the
/// root package's) passes its build's to [`main_built`].
#[must_use]
pub fn main_with<I, O>(inner: I, outer: O) -> ExitCode
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    main_built(BuildInfo::UNKNOWN, inner, outer)
}

/// [`main_with`] for the build `build`: `implab --version` shows its
/// version, git revision and dirty flag, and every output records its
/// [`BuildInfo::code_version`].
#[must_use]
pub fn main_built<I, O>(build: BuildInfo, inner: I, outer: O) -> ExitCode
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    let matches = command_of(&build).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    run_cli_built(cli, &Loops { inner, outer }, &build)
}

/// The command line's definition with the version texts of `build`:
/// `implab -V` prints the code version, `implab --version` also the git
/// revision, the dirty flag and the engine.
#[must_use]
pub fn command_of(build: &BuildInfo) -> clap::Command {
    let long = format!(
        "{}\n{}\n{}",
        build.version,
        build.describe(),
        // the simulation engine: the library this binary runs on
        format_args!(
            "engine: MuJoCo {} (native sleeping: {})",
            implab_mujoco::version_string(),
            if implab_mujoco::engine().native_sleep {
                "yes"
            } else {
                "no"
            }
        )
    );
    // clap keeps 'static texts; a process makes its command once
    let short: &'static str = Box::leak(build.code_version().into_boxed_str());
    let long: &'static str = Box::leak(long.into_boxed_str());
    Cli::command()
        .name("implab")
        .version(short)
        .long_version(long)
}

/// Runs parsed arguments with `loops`; the exit code. The code version is
/// unknown ([`run_cli_built`] names it).
#[must_use]
pub fn run_cli<I, O>(cli: Cli, loops: &Loops<I, O>) -> ExitCode
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    run_cli_built(cli, loops, &BuildInfo::UNKNOWN)
}

/// Runs parsed arguments with `loops`, recording `build`'s code version in
/// every output; the exit code.
#[must_use]
pub fn run_cli_built<I, O>(cli: Cli, loops: &Loops<I, O>, build: &BuildInfo) -> ExitCode
where
    I: InnerLoopFactory + Clone + Send + Sync,
    O: OuterLoopFactory + Clone + Send + Sync,
{
    let code = build.code_version();
    // the Parquet tables and MCAP recordings record it too
    implab_io::set_code_version(&code);
    quiet_panics();
    // MuJoCo's large buffers are mappings of their own, freed to the system:
    // a run's and a sweep's peak memory do not depend on the heap's history
    implab_mujoco::alloc::fix_mmap_threshold(128 * 1024);
    // a MuJoCo fatal error arrives as a panic (see implab_mujoco::handlers)
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        cmd::dispatch(cli, loops, &code)
    })) {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::from(EXIT_ERROR)
        }
        Err(panic) => {
            eprintln!(
                "error: {} (an internal failure, not bad input)",
                implab_sweep::panic_message(panic.as_ref())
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
            implab_sweep::panic_message(payload)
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

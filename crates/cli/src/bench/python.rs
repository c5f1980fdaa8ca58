//! The Python user's loop (`bench/python_loop.py`: MuJoCo from PyPI and
//! numpy, the default scenario's scene, tick and substeps) run by the bench
//! in the same process's minutes, so that implab's loop and the Python one
//! meet the same machine.
//!
//! Python is optional: an interpreter that is missing or cannot import
//! `mujoco` and `numpy`, a script that is not found or a run that fails
//! gives [`PythonOutcome::Skipped`] with the reason, never a bench error.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The script, relative to the repository root.
pub const SCRIPT: &str = "bench/python_loop.py";

/// What one run of the Python loop reported (the last line of its stdout,
/// a JSON object: bench/README.md).
#[derive(Debug, Clone, PartialEq)]
pub struct PythonLoop {
    /// The interpreter that ran it.
    pub interpreter: PathBuf,
    /// The version of MuJoCo's Python bindings (`mujoco.__version__`).
    pub mujoco: String,
    /// Control ticks per second of wall-clock time (the loop alone), 1/s.
    pub ticks_per_s: f64,
    /// Control ticks run.
    pub ticks: u64,
    /// Wall-clock time of the loop, s.
    pub wall_s: f64,
    /// Whether MuJoCo's own sleeping was on.
    pub sleep: bool,
    /// Mean normal force on the pad in the second half of the hold, N
    /// (`None`: the run stopped before the hold).
    pub hold_normal_force_n: Option<f64>,
}

/// The Python loop's figure, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum PythonOutcome {
    /// The fastest of the runs.
    Ran(PythonLoop),
    /// Not run, with the reason.
    Skipped(String),
}

/// Where the script is: under the working directory (the repository root,
/// as for the default scenario's path), else in the source tree this binary
/// was built from.
#[must_use]
pub fn script_path() -> Option<PathBuf> {
    let here = PathBuf::from(SCRIPT);
    if here.is_file() {
        return Some(here);
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(SCRIPT);
    built.is_file().then_some(built)
}

/// Whether `python` imports `mujoco` and `numpy`; the reason if not.
fn usable(python: &Path) -> Result<(), String> {
    let out = Command::new(python)
        .args(["-c", "import mujoco, numpy"])
        .output()
        .map_err(|e| format!("{} could not be started: {e}", python.display()))?;
    if out.status.success() {
        return Ok(());
    }
    let err = String::from_utf8_lossy(&out.stderr);
    Err(format!(
        "{} cannot import mujoco and numpy ({})",
        python.display(),
        err.lines().last().unwrap_or("no message").trim()
    ))
}

/// The interpreter to use: `given`, or the first of `python3` and `python`
/// on `PATH` that imports `mujoco` and `numpy`.
///
/// # Errors
/// The reason none is usable (to print as the skip's reason).
pub fn find_interpreter(given: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = given {
        return usable(p).map(|()| p.to_path_buf());
    }
    let mut why = Vec::new();
    for name in ["python3", "python"] {
        match usable(Path::new(name)) {
            Ok(()) => return Ok(PathBuf::from(name)),
            Err(e) => why.push(e),
        }
    }
    Err(format!(
        "no interpreter with mujoco and numpy on PATH ({}); pass --python <interpreter> \
         (bench/README.md installs one)",
        why.join("; ")
    ))
}

/// Reads the script's report: the last non-empty line of its stdout.
///
/// # Errors
/// A line that is not a JSON object with a positive `ticks_per_s`.
pub fn parse_report(interpreter: &Path, stdout: &str) -> Result<PythonLoop, String> {
    let line = stdout
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .ok_or("the script printed nothing on stdout")?;
    let v: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("its last line is not JSON ({e})"))?;
    let num = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let ticks_per_s = num("ticks_per_s")
        .filter(|t| t.is_finite() && *t > 0.0)
        .ok_or("its report has no positive ticks_per_s")?;
    Ok(PythonLoop {
        interpreter: interpreter.to_path_buf(),
        mujoco: v
            .get("mujoco")
            .and_then(serde_json::Value::as_str)
            .unwrap_or("unknown")
            .to_owned(),
        ticks_per_s,
        ticks: v
            .get("ticks")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0),
        wall_s: num("wall_s").unwrap_or(f64::NAN),
        sleep: v
            .get("sleep")
            .and_then(serde_json::Value::as_bool)
            .unwrap_or(false),
        hold_normal_force_n: num("hold_normal_force_n"),
    })
}

/// One run of the script for `duration_s` of simulated time, MuJoCo's
/// sleeping on or off.
///
/// # Errors
/// The reason the run gave no figure.
pub fn run_once(
    interpreter: &Path,
    script: &Path,
    duration_s: f64,
    sleep: bool,
) -> Result<PythonLoop, String> {
    let mut cmd = Command::new(interpreter);
    // to the nanosecond: a sum of segment durations prints as itself
    let duration_s = (duration_s * 1e9).round() / 1e9;
    cmd.arg(script)
        .arg("--duration-s")
        .arg(duration_s.to_string());
    if !sleep {
        cmd.arg("--no-sleep");
    }
    let out = cmd
        .output()
        .map_err(|e| format!("{} could not be started: {e}", interpreter.display()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(format!(
            "{} {} failed ({}): {}",
            interpreter.display(),
            script.display(),
            out.status,
            err.lines().last().unwrap_or("no message").trim()
        ));
    }
    parse_report(interpreter, &String::from_utf8_lossy(&out.stdout))
}

/// The Python loop timed `repeats` times (the fastest counts, as for
/// implab's loops), or the reason it was skipped.
#[must_use]
pub fn measure(
    given: Option<&Path>,
    duration_s: f64,
    sleep: bool,
    repeats: usize,
) -> PythonOutcome {
    let Some(script) = script_path() else {
        return PythonOutcome::Skipped(format!("{SCRIPT} not found"));
    };
    let python = match find_interpreter(given) {
        Ok(p) => p,
        Err(why) => return PythonOutcome::Skipped(why),
    };
    let mut best: Option<PythonLoop> = None;
    for _ in 0..repeats.max(1) {
        match run_once(&python, &script, duration_s, sleep) {
            Ok(r) => {
                if best
                    .as_ref()
                    .map_or(true, |b| r.ticks_per_s > b.ticks_per_s)
                {
                    best = Some(r);
                }
            }
            Err(why) => return PythonOutcome::Skipped(why),
        }
    }
    best.map_or_else(
        || PythonOutcome::Skipped("no run".into()),
        PythonOutcome::Ran,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_is_the_last_line_of_stdout() {
        let out = "warming up\n{\"loop\": \"python\", \"mujoco\": \"4.2.0\", \"sleep\": true, \
                   \"ticks\": 200, \"wall_s\": 0.08, \"ticks_per_s\": 2500.0, \
                   \"hold_normal_force_n\": null}\n\n";
        let r = parse_report(Path::new("py"), out).unwrap();
        assert_eq!(r.mujoco, "4.2.0");
        assert_eq!(r.ticks, 200);
        assert!(r.sleep);
        assert_eq!(r.ticks_per_s, 2500.0);
        assert_eq!(r.hold_normal_force_n, None);
        assert!(parse_report(Path::new("py"), "").is_err());
        assert!(parse_report(Path::new("py"), "{\"ticks_per_s\": 0}").is_err());
        assert!(parse_report(Path::new("py"), "ticks 2500").is_err());
    }

    #[test]
    fn a_missing_interpreter_is_a_reason_not_an_error() {
        let why = find_interpreter(Some(Path::new("/nonexistent/python3"))).unwrap_err();
        assert!(why.contains("could not be started"), "{why}");
        match measure(Some(Path::new("/nonexistent/python3")), 0.01, true, 1) {
            PythonOutcome::Skipped(why) => assert!(why.contains("/nonexistent/python3"), "{why}"),
            PythonOutcome::Ran(r) => panic!("ran {r:?}"),
        }
    }
}

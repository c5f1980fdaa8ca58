//! Bad input costs seconds, not a night of results: every bad input is a clear
//! error with exit code 2 and no output; a diverging run is recorded and the
//! sweep goes on; a MuJoCo fatal error fails only its own run; a killed sweep
//! keeps its finished rows and `--resume` completes it to the same summary.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{implab, implab_on, short_scenario_text, temp_dir};

/// Writes a scenario made from the short one with `edit`, runs `implab run` on
/// it, and checks exit code 2, a message that contains `expect`, and no output.
fn rejects(tag: &str, edit: impl Fn(String) -> String, expect: &str) {
    let dir = temp_dir(tag);
    let file = dir.join("scenario.toml");
    std::fs::write(&file, edit(short_scenario_text())).unwrap();
    let out_dir = dir.join("out");
    let out = implab_on("run", &file, &out_dir, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{tag}: {stderr}");
    assert!(
        stderr.contains(expect),
        "{tag}: `{expect}` not in: {stderr}"
    );
    assert!(!out_dir.exists(), "{tag}: output written for a bad input");
    std::fs::remove_dir_all(&dir).ok();
}

fn replace(from: &'static str, to: &'static str) -> impl Fn(String) -> String {
    move |t: String| {
        assert!(t.contains(from), "{from}");
        t.replacen(from, to, 1)
    }
}

#[test]
fn malformed_toml() {
    rejects("malformed", replace("[table]", "[table"), "scenario.toml:");
}

#[test]
fn unknown_key() {
    rejects(
        "unknown",
        replace("[table]\n", "[table]\nstifness = 1.0\n"),
        "stifness",
    );
}

#[test]
fn wrong_type() {
    rejects(
        "type",
        replace("seed = 1", "seed = \"one\""),
        "scenario.toml:",
    );
}

#[test]
fn missing_file() {
    let out = implab(&["run", "/nonexistent/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/scenario.toml"));
}

#[test]
fn negative_stiffness() {
    rejects(
        "stiffness",
        replace("stiffness_n_m = 1.0e5", "stiffness_n_m = -1.0e5"),
        "table.stiffness_n_m",
    );
}

#[test]
fn zero_mass() {
    rejects(
        "mass",
        replace("mass_kg = [2.0, 2.0, 2.0]", "mass_kg = [2.0, 2.0, 0.0]"),
        "impedance.mass_kg",
    );
}

#[test]
fn zero_period() {
    rejects(
        "period",
        replace("control_period_s = 0.001", "control_period_s = 0.0"),
        "sim.control_period_s",
    );
}

#[test]
fn period_not_a_multiple_of_the_step() {
    rejects(
        "multiple",
        replace("control_period_s = 0.001", "control_period_s = 0.0012"),
        "whole multiple",
    );
}

#[test]
fn pose_out_of_reach() {
    rejects(
        "reach",
        replace("wipe_end_m = [-0.20, -0.05]", "wipe_end_m = [0.45, 0.39]"),
        "m, set by `trajectory.wipe_end_m` and the planned table",
    );
    rejects(
        "reach-high",
        replace("approach_height_m = 0.05", "approach_height_m = 1.5"),
        "set by `trajectory.wipe_start_m, trajectory.approach_height_m` and the planned table",
    );
}

#[test]
fn sweep_that_expands_to_nothing_or_to_millions() {
    let dir = temp_dir("sweep-size");
    for (name, sweep, expect) in [
        ("empty", "[sweep]\n[[sweep.grid]]\nkey = \"table.stiffness_n_m\"\nvalues = []\n", "has no values"),
        (
            "huge",
            "[sweep]\n[[sweep.grid]]\nkey = \"table.stiffness_n_m\"\nfrom = 1e3\nto = 1e6\nsteps = 2000\n\
             [[sweep.grid]]\nkey = \"table.damping_n_s_m\"\nfrom = 1\nto = 100\nsteps = 2000\n",
            "4000000 runs",
        ),
    ] {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, short_scenario_text() + "\n" + sweep).unwrap();
        let out_dir = dir.join(format!("out-{name}"));
        let out = implab_on("sweep", &file, &out_dir, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(expect), "{name}: {stderr}");
        assert!(!out_dir.exists(), "{name}: output written");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn output_folder_that_cannot_be_written() {
    let dir = temp_dir("unwritable");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, short_scenario_text()).unwrap();
    // a regular file where the output folder's parent should be
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, "").unwrap();
    let out_dir = blocker.join("out");
    let out = implab_on("run", &file, &out_dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("blocker/out"));
    std::fs::remove_dir_all(&dir).ok();
}

/// A scenario whose inner loop is absurdly stiff, so the simulation blows up.
fn diverging(text: &str) -> String {
    text.replace(
        "k2 = [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]",
        "k2 = [4.0e9, 4.0e9, 4.0e9, 4.0e9, 4.0e9, 4.0e9]",
    )
}

#[test]
fn a_diverging_run_is_recorded_with_its_reason_and_the_sweep_goes_on() {
    let dir = temp_dir("diverge");
    let file = dir.join("diverge.toml");
    std::fs::write(&file, diverging(&short_scenario_text())).unwrap();
    let out_dir = dir.join("run");
    let out = implab_on("run", &file, &out_dir, &[]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metrics = std::fs::read_to_string(out_dir.join("metrics.csv")).unwrap();
    assert!(metrics.contains("diverged,1"), "{metrics}");
    // a sweep over a stable and the absurd gain: one row each
    let sweep = short_scenario_text()
        + "\n[sweep]\n[[sweep.grid]]\nkey = \"tdc.k2[2]\"\nvalues = [400.0, 4.0e9]\n";
    let file = dir.join("sweep.toml");
    std::fs::write(&file, sweep).unwrap();
    let out_dir = dir.join("sweep");
    let out = implab_on("sweep", &file, &out_dir, &["--jobs", "2"]);
    assert_eq!(out.status.code(), Some(1));
    let summary = std::fs::read_to_string(out_dir.join("summary.csv")).unwrap();
    let rows: Vec<&str> = summary.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{summary}");
    assert!(rows[0].contains(",ok,"), "{}", rows[0]);
    assert!(
        rows[1].contains(",diverged,") && rows[1].contains("t = "),
        "{}",
        rows[1]
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `implab bench` on a scenario that diverges stops with a message naming it
/// and exit 2, instead of a table of meaningless rates.
#[test]
fn a_bench_on_a_diverging_scenario_says_so_and_fails() {
    let dir = temp_dir("bench_diverge");
    let file = dir.join("diverge.toml");
    std::fs::write(&file, diverging(&short_scenario_text())).unwrap();
    let out = common::implab(&["bench", file.to_str().unwrap(), "--no-memory"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("diverged at t =") && stderr.contains("diverge.toml"),
        "{stderr}"
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The scratch memory, bytes, with which the table scene compiles but its
/// first step overflows MuJoCo's stack (a fatal error), on this engine: 2.2
/// sizes the stack alone (2300 mjtNums). 4.x's arena also holds the step's
/// contacts: a bare `mj_step` of the scene overflows at 5.0–5.5 kB (4.2.0),
/// but in implab's run MuJoCo first warns that it dropped constraints, which
/// ends the run as diverged before the overflow: these tests fail on 4.x.
fn tiny_stack_size() -> String {
    let e = implab_mujoco::engine();
    let bytes = match e.scratch_size_attribute {
        "nstack" => 2300 * 8,
        _ => 5000,
    };
    format!(
        "<size {}=\"{}\"/>",
        e.scratch_size_attribute,
        bytes / e.scratch_size_unit_bytes
    )
}

/// The scene with a MuJoCo stack big enough to compile but too small to step,
/// written into `dir`.
fn tiny_stack_scene(dir: &Path) -> std::path::PathBuf {
    let root = common::root();
    let scene = std::fs::read_to_string(root.join("assets/doosan_m1013/scene_table.xml")).unwrap();
    // MuJoCo 2.2 resolves an include against the including file's folder, even an absolute one
    let up = "../".repeat(dir.components().count() - 1);
    let robot = format!(
        "{up}{}/assets/doosan_m1013/m1013.xml",
        root.display().to_string().trim_start_matches('/')
    );
    let scene = scene
        .replace(
            "<include file=\"m1013.xml\"/>",
            &format!("<include file=\"{robot}\"/>"),
        )
        .replacen("<option ", &format!("{}\n  <option ", tiny_stack_size()), 1);
    let bad = dir.join("tiny_stack.xml");
    std::fs::write(&bad, scene).unwrap();
    bad
}

#[test]
fn a_fatal_error_unwinds_through_mujoco_and_the_next_run_in_the_process_works() {
    let dir = temp_dir("unwind");
    let bad = tiny_stack_scene(&dir);
    let text = short_scenario_text();
    let good = implab::scenario::Scenario::parse(&dir.join("good.toml"), &text).unwrap();
    assert!(text.contains("[robot]\n"));
    let bad_text = text.replace(
        "[robot]\n",
        &format!("[robot]\nmjcf = \"{}\"\n", bad.display()),
    );
    let bad = implab::scenario::Scenario::parse(&dir.join("bad.toml"), &bad_text).unwrap();
    implab_mujoco::handlers::set_report_fatal(false);
    let caught = std::panic::catch_unwind(|| implab::run::run(&bad)).unwrap_err();
    let fatal = caught
        .downcast_ref::<implab_mujoco::handlers::MjFatal>()
        .expect("a MuJoCo fatal error");
    assert!(fatal.0.to_lowercase().contains("stack"), "{}", fatal.0);
    implab_mujoco::handlers::set_report_fatal(true);
    let result = implab::run::run(&good).unwrap();
    assert!(result.divergence.is_none());
    assert!(result.trace.len() > 1000);
    // the CLI: one line, exit 1, no backtrace, nothing written
    let file = dir.join("bad.toml");
    std::fs::write(&file, &bad_text).unwrap();
    let out_dir = dir.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_implab"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .env_remove("RUST_BACKTRACE") // as a user runs it
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the run failed: MuJoCo fatal error"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{stderr}"
    );
    assert_eq!(stderr.matches("MuJoCo fatal error").count(), 1, "{stderr}");
    assert!(!out_dir.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_copy_of_the_scenario_reruns_from_anywhere_to_the_same_trace() {
    let dir = temp_dir("rerun");
    let file = dir.join("scenario.toml");
    // relative model paths, as a user writes them next to the assets
    let text = short_scenario_text().replace(
        &format!("{}/assets/", common::root().display()),
        "../assets/",
    );
    std::os::unix::fs::symlink(common::root().join("assets"), dir.join("assets")).unwrap();
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    let relative = dir.join("scenarios/short.toml");
    std::fs::write(&relative, &text).unwrap();
    let first = dir.join("first");
    let out = implab_on("run", &relative, &first, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::copy(first.join("scenario.toml"), &file).unwrap();
    let second = dir.join("second");
    let out = implab_on("run", &first.join("scenario.toml"), &second, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(first.join("trace.csv")).unwrap(),
        std::fs::read(second.join("trace.csv")).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `implab` with the file size limited to `kib` KiB (SIGXFSZ ignored, so
/// a write past it fails with EFBIG, as on a full disk).
fn implab_with_file_limit(kib: u64, args: &[&str]) -> std::process::Output {
    let cmd = format!(
        "trap '' XFSZ; ulimit -f {}; exec \"$0\" \"$@\"",
        kib * 2 // 512-byte blocks
    );
    Command::new("sh")
        .arg("-c")
        .arg(cmd)
        .arg(env!("CARGO_BIN_EXE_implab"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_full_disk_leaves_no_partial_output_and_stops_a_sweep() {
    let dir = temp_dir("full-disk");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, short_scenario_text()).unwrap();
    // a run: the trace (about 3 MB) does not fit; nothing may appear
    let out_dir = dir.join("run");
    let out = implab_with_file_limit(
        64,
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("trace.csv"), "{stderr}");
    assert!(
        !out_dir.exists(),
        "partial output left: {:?}",
        std::fs::read_dir(&out_dir).map(|d| d.count())
    );
    // a sweep: once its appends fail it stops with a message, not silently
    // short runs, more rows than fit
    let sweep = short_scenario_text()
        .replace("approach_s = 0.5", "approach_s = 0.1")
        .replace("descend_s = 1.0", "descend_s = 0.1")
        + "\n[sweep]\nseeds = 60\n";
    std::fs::write(&file, sweep).unwrap();
    let out_dir = dir.join("sweep");
    let out = implab_with_file_limit(
        8,
        &[
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--jobs",
            "2",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    // the sweep's manifest grows with its runs, so which file meets the limit first
    // depends on the sweep's size; either way the sweep fails loudly, naming it
    assert!(
        (stderr.contains("summary.partial.csv") && stderr.contains("stopped"))
            || stderr.contains("manifest.json"),
        "{stderr}"
    );
    assert!(!out_dir.join("summary.csv").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_folder_in_the_way_of_an_output_leaves_nothing_behind() {
    let dir = temp_dir("blocked");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, short_scenario_text()).unwrap();
    let out_dir = dir.join("out");
    std::fs::create_dir_all(out_dir.join("metrics.json")).unwrap();
    let out = implab_on("run", &file, &out_dir, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("metrics.json"), "{stderr}");
    let left: Vec<_> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_finished_sweep_draws_its_plots_naming_each_controller_by_its_label() {
    let dir = temp_dir("sweep-plots");
    let file = dir.join("sweep.toml");
    let sweep = short_scenario_text()
        + "\n[sweep]\n[[sweep.grid]]\nkey = \"controller.inner\"\nvalues = [\"tdc\", \"joint_pd\"]\n\
           [[sweep.grid]]\nkey = \"table.stiffness_n_m\"\nvalues = [5.0e4, 1.0e5]\n";
    std::fs::write(&file, sweep).unwrap();
    let out_dir = dir.join("out");
    let out = implab_on("sweep", &file, &out_dir, &["--jobs", "2", "--plots"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("plots under"), "{stderr}");
    let svg =
        std::fs::read_to_string(out_dir.join("plots/imp_track_rms_m_vs_table.stiffness_n_m.svg"))
            .unwrap();
    assert!(svg.contains("TDC") && svg.contains("joint PD"), "legend");
    assert!(!svg.contains("joint_pd"), "a scenario spelling in a legend");
    // --no-plots (the test helper's default) draws none
    let quiet = dir.join("quiet");
    let out = implab_on("sweep", &file, &quiet, &["--jobs", "2"]);
    assert!(out.status.success());
    assert!(quiet.join("summary.csv").is_file() && !quiet.join("plots").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plotting_a_sweep_with_nothing_to_plot_says_why_and_creates_nothing() {
    let dir = temp_dir("plot-nothing");
    let file = dir.join("sweep.toml");
    let sweep = short_scenario_text()
        + "\n[sweep]\n[[sweep.grid]]\nkey = \"controller.inner\"\nvalues = [\"tdc\", \"tdc_pid\"]\n";
    std::fs::write(&file, sweep).unwrap();
    let out_dir = dir.join("out");
    let out = implab_on("sweep", &file, &out_dir, &["--jobs", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = implab(&["plot", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("nothing to plot") && stderr.contains("controller.inner"),
        "{stderr}"
    );
    assert!(!out_dir.join("plots").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_trace_with_values_near_f64_max_plots_in_seconds() {
    let dir = temp_dir("plot-huge");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, short_scenario_text()).unwrap();
    let out_dir = dir.join("out");
    let out = implab_on("run", &file, &out_dir, &[]);
    assert!(out.status.success());
    let trace = out_dir.join("trace.csv");
    let text = std::fs::read_to_string(&trace).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for (row, col, v) in [
        (100, 5, "1.7e308"),
        (101, 5, "-1.7e308"),
        (200, 3, "inf"),
        (300, 40, "1e300"),
    ] {
        let mut cells: Vec<&str> = lines[row].split(',').collect();
        cells[col] = v;
        lines[row] = cells.join(",");
    }
    std::fs::write(&trace, lines.join("\n") + "\n").unwrap();
    let start = Instant::now();
    let out = implab(&["plot", out_dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{:?}",
        start.elapsed()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_mujoco_fatal_error_fails_only_its_own_run() {
    let dir = temp_dir("fatal");
    let root = common::root();
    // the scene with a MuJoCo stack big enough to compile but too small to step:
    // mj_stackAlloc raises a fatal error in the first steps (tiny_stack_size)
    let bad = tiny_stack_scene(&dir);
    let good = root.join("assets/doosan_m1013/scene_table.xml");
    let sweep = short_scenario_text()
        + &format!(
            "\n[sweep]\n[[sweep.grid]]\nkey = \"robot.mjcf\"\nvalues = [\"{}\", \"{}\"]\n",
            good.display(),
            bad.display()
        );
    let file = dir.join("sweep.toml");
    std::fs::write(&file, sweep).unwrap();
    let out_dir = dir.join("out");
    let out = implab_on("sweep", &file, &out_dir, &["--jobs", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let summary = std::fs::read_to_string(out_dir.join("summary.csv")).unwrap();
    let rows: Vec<&str> = summary.lines().skip(1).collect();
    assert!(rows[0].contains(",ok,"), "{summary}");
    assert!(
        rows[1].contains(",failed,") && rows[1].contains("MuJoCo fatal error"),
        "{summary}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Starts `implab sweep` on one thread and returns once `rows` finished rows
/// are on disk (stderr piped, for the caller to read).
fn sweep_until_rows(file: &Path, out: &Path, rows: usize) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_implab"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = out.join("summary.partial.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count().saturating_sub(1))
        < rows
    {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// Lines of a CSV file whose field count differs from its header's.
fn malformed_lines(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let n = lines.next().map_or(0, |h| h.split(',').count());
    lines.filter(|l| l.split(',').count() != n).count()
}

#[test]
fn a_killed_sweep_keeps_its_rows_and_resume_finishes_it_identically() {
    let dir = temp_dir("resume");
    let sweep = short_scenario_text()
        + "\n[sweep]\nseeds = 6\n[[sweep.grid]]\nkey = \"controller.inner\"\nvalues = [\"tdc\", \"tdc_pid\"]\n";
    let file = dir.join("sweep.toml");
    std::fs::write(&file, &sweep).unwrap();
    // the reference: the same sweep, uninterrupted
    let full = dir.join("full");
    let out = implab_on("sweep", &file, &full, &["--jobs", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the same sweep, killed (SIGKILL) once a few rows are on disk
    let cut = dir.join("cut");
    let mut child = sweep_until_rows(&file, &cut, 3);
    let partial = cut.join("summary.partial.csv");
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(malformed_lines(&partial), 0, "a kept row is cut");
    assert!(!cut.join("summary.csv").exists());
    let out = implab_on("sweep", &file, &cut, &["--jobs", "2", "--resume"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("(0 resumed)"), "{stderr}");
    assert_eq!(
        std::fs::read(cut.join("summary.csv")).unwrap(),
        std::fs::read(full.join("summary.csv")).unwrap(),
        "a resumed sweep must give the summary of an uninterrupted one"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ctrl_c_stops_a_sweep_cleanly_and_keeps_its_rows() {
    let dir = temp_dir("sigint");
    let sweep = short_scenario_text() + "\n[sweep]\nseeds = 12\n";
    let file = dir.join("sweep.toml");
    std::fs::write(&file, &sweep).unwrap();
    let out = dir.join("out");
    let child = sweep_until_rows(&file, &out, 2);
    let partial = out.join("summary.partial.csv");
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    assert!(
        !out.join("summary.csv").exists(),
        "an interrupted sweep writes no summary"
    );
    let kept = std::fs::read_to_string(&partial).unwrap().lines().count() - 1;
    assert!((2..12).contains(&kept), "{kept} rows kept");
    assert_eq!(malformed_lines(&partial), 0);
    std::fs::remove_dir_all(&dir).ok();
}

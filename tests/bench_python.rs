//! `implab bench` times the Python user's loop (`bench/python_loop.py`) in
//! the same run when it is given an interpreter, records implab's ticks/s
//! over Python's with each side's engine, and skips it with the reason when
//! the interpreter is missing, without failing. The interpreter here is a
//! stand-in script that answers as the real one does (no mujoco needed).

mod common;

use std::path::{Path, PathBuf};

use common::{implab, root, temp_dir};

/// The default scenario (the one the Python script writes out), shortened
/// to 2 s of simulated time, with its asset paths made absolute.
fn short_default(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("scenarios/press_and_wipe.toml")).unwrap();
    // gentle enough to run to the end: a 5 cm wipe
    for (key, value) in [
        ("approach_s", "1.0"),
        ("descend_s", "0.4"),
        ("press_s", "0.1"),
        ("wipe_s", "0.2"),
        ("hold_s", "0.1"),
        ("retract_s", "0.2"),
        ("wipe_end_m", "[-0.15, -0.05]"),
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("{key}"))
            .to_owned();
        text = text.replace(&line, &format!("{key} = {value}"));
    }
    let text = text.replace("../assets/", &format!("{}/assets/", root().display()));
    let text = text.split("\n[expect]").next().unwrap().to_string();
    let file = dir.join("press_and_wipe.toml");
    std::fs::write(&file, text).unwrap();
    file
}

/// A stand-in interpreter: imports anything, and for the script prints a
/// line of progress and the report line, writing its arguments to `args.txt`.
fn fake_python(dir: &Path) -> PathBuf {
    let file = dir.join("python");
    let args = dir.join("args.txt");
    std::fs::write(
        &file,
        format!(
            "#!/bin/sh\n\
             [ \"$1\" = \"-c\" ] && exit 0\n\
             echo \"$@\" >> '{}'\n\
             echo 'starting' >&2\n\
             echo '{{\"loop\": \"python\", \"mujoco\": \"9.9.9\", \"sleep\": true, \
             \"ticks\": 300, \"wall_s\": 0.3, \"ticks_per_s\": 1000.0, \
             \"hold_normal_force_n\": null}}'\n",
            args.display()
        ),
    )
    .unwrap();
    let mut perm = std::fs::metadata(&file).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o755);
    std::fs::set_permissions(&file, perm).unwrap();
    file
}

fn bench(scenario: &Path, python: &Path, json: &Path) -> (String, serde_json::Value) {
    let out = implab(&[
        "bench",
        scenario.to_str().unwrap(),
        "--quick",
        "--python",
        python.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    (stdout, v)
}

#[test]
fn the_python_loop_runs_beside_implabs_and_its_ratio_is_recorded() {
    let dir = temp_dir("bench-python");
    let scenario = short_default(&dir);
    let python = fake_python(&dir);
    let (stdout, v) = bench(&scenario, &python, &dir.join("bench.json"));
    assert!(stdout.contains("over the Python loop"), "{stdout}");
    let p = &v["python"];
    let engine = implab::mujoco::engine().version;
    assert_eq!(v["engine"], engine);
    assert_eq!(p["implab_engine"], engine);
    assert_eq!(p["python"]["mujoco"], "9.9.9");
    assert_eq!(p["python"]["ticks_per_s"], 1000.0);
    let implab_ticks = p["implab_ticks_per_s"].as_f64().unwrap();
    assert!(implab_ticks > 0.0, "{p}");
    // (JSON's decimal round trip may move the last bit)
    let ratio = p["ratio"].as_f64().unwrap();
    assert!(
        (ratio - implab_ticks / 1000.0).abs() <= 1e-12 * ratio,
        "{p}"
    );
    // the script, once per repetition, for the scenario's own duration, with
    // MuJoCo's sleeping as the scenario's (on)
    let args = std::fs::read_to_string(dir.join("args.txt")).unwrap();
    let runs: Vec<&str> = args.lines().collect();
    assert_eq!(runs.len(), 5, "{args}");
    for r in runs {
        assert!(r.contains("bench/python_loop.py --duration-s 2"), "{r}");
        assert!(!r.contains("--no-sleep"), "{r}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_missing_interpreter_skips_the_python_loop_with_the_reason() {
    let dir = temp_dir("bench-no-python");
    let scenario = short_default(&dir);
    let missing = dir.join("no-such-python");
    let (stdout, v) = bench(&scenario, &missing, &dir.join("bench.json"));
    assert!(stdout.contains("skipped:"), "{stdout}");
    assert!(!stdout.contains("over the Python loop"), "{stdout}");
    let p = &v["python"];
    assert!(p["ratio"].is_null(), "{p}");
    let why = p["python_skipped"].as_str().unwrap();
    assert!(why.contains("no-such-python"), "{why}");
    std::fs::remove_dir_all(&dir).ok();
}

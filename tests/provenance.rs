//! The code version: `implab --version` shows the git revision and the
//! dirty flag; a run's metrics and scenario copy and a sweep's manifest
//! record the same code version; shards of different code versions are not
//! merged (each version named with its shards), nor resumed into; a lock of
//! another host whose heartbeat stopped is taken over without `squeue`.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, SystemTime};

use common::{implab, implab_on, short_scenario_text, temp_dir};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// The binary's code version (`implab -V`).
fn code_version() -> String {
    let out = implab(&["-V"]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout).trim().to_owned();
    text.strip_prefix("implab ")
        .unwrap_or_else(|| panic!("`implab -V` printed {text}"))
        .to_owned()
}

#[test]
fn version_shows_the_git_revision_and_the_dirty_flag() {
    let out = implab(&["--version"]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("implab "), "{text}");
    for line in [
        "git revision: ",
        "dirty: ",
        "code version: ",
        "engine: MuJoCo ",
    ] {
        assert!(text.contains(line), "no `{line}` in:\n{text}");
    }
    let code = code_version();
    assert!(code.starts_with(env!("CARGO_PKG_VERSION")), "{code}");
    assert!(text.contains(&format!("code version: {code}")), "{text}");
    // the revision is the checkout's when git can tell
    let head = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    if let Some(h) = head.ok().filter(|h| h.status.success()) {
        let h = String::from_utf8_lossy(&h.stdout).trim().to_owned();
        assert!(code.contains(&h), "{code} is not of revision {h}");
        assert!(
            text.contains("dirty: no") != code.contains(".dirty"),
            "the flag and the code version disagree:\n{text}"
        );
    }
}

#[test]
fn a_runs_outputs_and_a_sweeps_manifest_record_the_code_version() {
    let dir = temp_dir("prov-run");
    let file = dir.join("s.toml");
    std::fs::write(&file, short_scenario_text()).unwrap();
    let out = dir.join("run");
    ok(&implab_on("run", &file, &out, &[]));
    let code = code_version();
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(
        csv.lines().any(|l| l == format!("code_version,NaN,{code}")),
        "{csv}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(json["code_version"]["note"], code.as_str());
    // the copy names it in a comment and stays a scenario that runs
    let copy = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(copy.lines().next().unwrap().starts_with('#') && copy.contains(&code));
    implab::scenario::Scenario::load(&out.join("scenario.toml")).unwrap();
    // a sweep's manifest
    std::fs::write(&file, short_scenario_text() + "\n[sweep]\nseeds = 2\n").unwrap();
    ok(&implab_on(
        "sweep",
        &file,
        &dir.join("sweep"),
        &["--jobs", "2"],
    ));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["code_version"], code.as_str());
    std::fs::remove_dir_all(&dir).ok();
}

/// Rewrites the code version a folder's manifest records.
fn set_code_version(dir: &Path, code: &str) {
    let p = dir.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    m["code_version"] = serde_json::Value::String(code.into());
    std::fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

#[test]
fn shards_of_different_code_versions_are_not_merged_nor_resumed_into() {
    let dir = temp_dir("prov-merge");
    let file = dir.join("s.toml");
    std::fs::write(&file, short_scenario_text() + "\n[sweep]\nseeds = 4\n").unwrap();
    let out = dir.join("out");
    for k in 0..2 {
        ok(&implab_on(
            "sweep",
            &file,
            &out,
            &["--jobs", "2", "--shard", &format!("{k}/2")],
        ));
    }
    let code = code_version();
    // shard 1 as if another build had run it
    set_code_version(&out.join("shard_1_of_2"), "0.1.0+0123456789ab");
    let merged = implab(&["merge", out.to_str().unwrap()]);
    assert_eq!(merged.status.code(), Some(2), "{}", stderr(&merged));
    let e = stderr(&merged);
    for says in [
        "different code",
        &format!("code version {code}: shard 0/2"),
        "code version 0.1.0+0123456789ab: shard 1/2",
        "shard_1_of_2",
    ] {
        assert!(e.contains(says), "no `{says}` in: {e}");
    }
    assert!(!out.join("summary.csv").exists(), "nothing is merged");
    // resuming a shard of other code is refused too, naming both versions
    let resumed = implab_on("sweep", &file, &out, &["--shard", "1/2", "--resume"]);
    assert_eq!(resumed.status.code(), Some(2));
    assert!(
        stderr(&resumed).contains(&format!(
            "code version: 0.1.0+0123456789ab in the folder, {code} now"
        )),
        "{}",
        stderr(&resumed)
    );
    // the same code: merged
    set_code_version(&out.join("shard_1_of_2"), &code);
    ok(&implab(&["merge", out.to_str().unwrap()]));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["code_version"], code.as_str());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_dead_holders_lock_of_another_host_is_taken_over_without_squeue() {
    let dir = temp_dir("prov-lock");
    let file = dir.join("s.toml");
    std::fs::write(&file, short_scenario_text() + "\n[sweep]\nseeds = 2\n").unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // a lock a task of a Slurm job on another node left when it died
    let lock = out.join("lock");
    std::fs::write(
        &lock,
        r#"{"pid": 4242, "host": "node-that-died", "started_unix_s": 1, "proc_start_ticks": 7,
            "slurm_job": "987654", "heartbeat_ms": 30000}"#,
    )
    .unwrap();
    // no squeue on this PATH (as in the container image)
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sweep = |stale_s: &str| {
        Command::new(env!("CARGO_BIN_EXE_implab"))
            .args([
                "sweep",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--jobs", "2", "--no-plots"])
            .env("PATH", &bin)
            .env("IMPLAB_LOCK_STALE_S", stale_s)
            .output()
            .unwrap()
    };
    let age = |s: u64| {
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(&lock)
            .unwrap();
        f.set_modified(SystemTime::now() - Duration::from_secs(s))
            .unwrap();
    };
    // its heartbeat stopped a minute ago: still within the timeout of 5 min
    age(60);
    let held = sweep("300");
    assert_eq!(held.status.code(), Some(2), "{}", stderr(&held));
    assert!(
        stderr(&held).contains("heartbeat is 60 s old") && stderr(&held).contains("--break-lock"),
        "{}",
        stderr(&held)
    );
    // ten minutes: stale, taken over and said so
    age(600);
    let taken = sweep("300");
    ok(&taken);
    assert!(
        stderr(&taken).contains("took over the stale lock of pid 4242 on host node-that-died"),
        "{}",
        stderr(&taken)
    );
    assert!(!lock.exists(), "the lock is released at the end");
    std::fs::remove_dir_all(&dir).ok();
}

//! A controller crate outside this repository, as a user writes one: its own
//! inner loop with its own settings section, implab's whole command line
//! from its `main`, a sweep over its own setting and against a built-in loop.
//!
//! The test writes the crate into a temporary folder and builds it with
//! cargo (offline, with this repository's lock file and target folder, so
//! only the crate itself and its link are new). It compiles a binary, so it
//! is ignored by default (CI does not run it); run it with
//! `cargo test --release --test user_crate -- --ignored`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The crate's `Cargo.toml`: implab by path without its default features
/// but the command line.
fn manifest(root: &Path) -> String {
    format!(
        r#"[package]
name = "clik-lab"
version = "0.1.0"
edition = "2021"
publish = false

[dependencies]
implab = {{ path = "{}", default-features = false, features = ["cli"] }}

# a workspace of its own; the profile as implab's, so that the shared target
# folder's artifacts are reused
[workspace]

[profile.release]
debug = 1
"#,
        root.display()
    )
}

/// The crate's `src/main.rs`: a task-space PD whose stiffness a gain of its
/// own `[clik]` section scales.
const MAIN: &str = r#"use implab::prelude::*;
use implab::serde::{Deserialize, Serialize};

/// `[clik]`: the loop's settings.
#[derive(Deserialize, Serialize)]
#[serde(crate = "implab::serde", deny_unknown_fields)]
struct Clik {
    /// Factor on the task stiffness (> 0).
    #[serde(default = "one")]
    gain: f64,
}

fn one() -> f64 {
    1.0
}

impl LoopSettings for Clik {
    const SECTION: &'static str = "clik";
    fn validate(&self) -> Result<(), (String, String)> {
        if self.gain.is_finite() && self.gain > 0.0 {
            Ok(())
        } else {
            Err(("gain".into(), format!("must be > 0, got {}", self.gain)))
        }
    }
}

struct Loop<const N: usize> {
    rows: TaskRows<N>,
    kp: SVector<f64, N>,
    kd: SVector<f64, N>,
    model: NominalModel<N>,
}

impl<const N: usize> InnerLoop<N> for Loop<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let (x, j) = chain.fk_jacobian(&meas.q_rad);
        let jt = self.rows.jacobian(&j);
        let e = self.rows.error(&target.x_r, &x, &meas.q_rad);
        let f = self.kp.component_mul(&e)
            + self.kd.component_mul(&(target.v_r - jt * meas.qd_rad_s))
            + self.rows.select(f_int);
        InnerOutput {
            tau_nm: jt.transpose() * f + self.model.gravity(&meas.q_rad),
            e,
        }
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "clik"
    }
}

#[derive(Clone, Copy)]
struct Factory;

impl InnerLoopFactory for Factory {
    fn name(&self) -> &str {
        "clik"
    }
    fn settings(&self) -> Option<SettingsSection> {
        Some(SettingsSection::of::<Clik>())
    }
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        let s: Clik = ctx.settings()?;
        let kp = [3000.0, 3000.0, 3000.0, 300.0, 300.0, 300.0].map(|k| k * s.gain);
        let kd = [300.0, 300.0, 300.0, 25.0, 25.0, 25.0];
        Ok(Box::new(Loop {
            rows: ctx.task_rows,
            kp: ctx.task_rows.pick(&kp, 300.0),
            kd: ctx.task_rows.pick(&kd, 25.0),
            model: NominalModel::from_chain(ctx.chain),
        }))
    }
}

fn main() -> std::process::ExitCode {
    implab::cli::main_with(Factory, Builtin)
}
"#;

/// The target folder this test was built into (`<target>/release/deps/…`).
fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.ancestors().nth(3).unwrap().to_path_buf()
}

/// A summary's column by name.
fn column<'a>(header: &[&str], rows: &'a [Vec<&'a str>], name: &str) -> Vec<&'a str> {
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{name}"));
    rows.iter().map(|r| r[k]).collect()
}

#[test]
#[ignore = "builds a crate of its own: `cargo test --release --test user_crate -- --ignored`"]
fn a_user_crate_sweeps_its_own_setting_with_its_own_loop() {
    let root = common::root();
    let dir = common::temp_dir("user-crate");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("Cargo.toml"), manifest(root)).unwrap();
    std::fs::write(dir.join("src/main.rs"), MAIN).unwrap();
    std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    let target = target_dir();
    let started = Instant::now();
    let built = Command::new(env!("CARGO"))
        .args([
            "build",
            "--release",
            "--offline",
            "--quiet",
            "--manifest-path",
        ])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .unwrap();
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    eprintln!(
        "the user crate built in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let exe = target.join("release/clik-lab");

    // its own section, swept, and its loop against TDC
    let scenario = dir.join("clik.toml");
    // an ideal sensor: each run of a sweep has its own seed, and the measured
    // sensor's noise alone would make the two TDC runs differ
    let base = common::short_scenario_text().replace("preset = \"measured\"", "preset = \"ideal\"");
    assert!(base.contains("preset = \"ideal\""));
    let text = format!(
        "{base}\n[clik]\ngain = 1.0\n\n[sweep]\n\n[[sweep.grid]]\nkey = \"controller.inner\"\n\
         values = [\"clik\", \"tdc\"]\n\n[[sweep.grid]]\nkey = \"clik.gain\"\nvalues = [0.5, 2.0]\n"
    );
    std::fs::write(&scenario, &text).unwrap();
    let out = dir.join("sweep");
    let started = Instant::now();
    let swept = Command::new(&exe)
        .args([
            "sweep",
            scenario.to_str().unwrap(),
            "--jobs",
            "2",
            "--no-plots",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        swept.status.success(),
        "{}",
        String::from_utf8_lossy(&swept.stderr)
    );
    eprintln!(
        "the sweep of 4 runs took {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{summary}");
    assert_eq!(column(&header, &rows, "status"), ["ok"; 4], "{summary}");
    assert_eq!(
        column(&header, &rows, "inner_loop"),
        ["clik", "clik", "tdc", "tdc"]
    );
    assert_eq!(
        column(&header, &rows, "clik.gain"),
        ["0.5", "2", "0.5", "2"]
    );
    let track: Vec<f64> = column(&header, &rows, "imp_track_rms_m")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    // the gain reached the loop: 4 times the stiffness tracks x_r closer; TDC
    // ignores it (the same figure bit for bit)
    assert!(track[1] < 0.7 * track[0], "{track:?}");
    assert_eq!(track[2], track[3], "{track:?}");
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("inner clik"), "{manifest}");

    // one run: its copy of the scenario and its metrics name the loop
    let one = dir.join("one.toml");
    std::fs::write(
        &one,
        format!("{}\n[clik]\ngain = 2.0\n", common::short_scenario_text()),
    )
    .unwrap();
    let ran = Command::new(&exe)
        .args(["run", one.to_str().unwrap(), "--out"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert!(ran.status.success(), "{stderr}");
    assert!(
        stderr.contains("inner_loop") && stderr.contains("imp_track_rms_m"),
        "{stderr}"
    );
    let copy = std::fs::read_to_string(dir.join("run/scenario.toml")).unwrap();
    assert!(
        copy.contains("inner = \"clik\"") && copy.contains("[clik]"),
        "{copy}"
    );
    let metrics = std::fs::read_to_string(dir.join("run/metrics.csv")).unwrap();
    assert!(metrics.contains("inner_loop,,clik"), "{metrics}");
    // a misspelt key of its section is refused by file, line and key
    std::fs::write(
        &one,
        format!("{}\n[clik]\ngian = 2.0\n", common::short_scenario_text()),
    )
    .unwrap();
    let bad = Command::new(&exe)
        .args(["run", one.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("one.toml:") && stderr.contains("`clik.gian`"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

//! Shared by the integration tests: short scenarios in temporary folders.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary folder for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("implab-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The press-and-hold scenario, shortened to about 2.6 s of simulated time,
/// with its asset paths made absolute so it can live anywhere.
pub fn short_scenario_text() -> String {
    let mut text = std::fs::read_to_string(root().join("scenarios/press_and_hold.toml")).unwrap();
    for (from, to) in [
        ("approach_s = 2.0", "approach_s = 0.5"),
        ("descend_s = 2.0", "descend_s = 1.0"),
        ("press_s = 3.0", "press_s = 0.5"),
        ("retract_s = 1.0", "retract_s = 0.3"),
    ] {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let text = text.replace("../assets/", &format!("{}/assets/", root().display()));
    // the loops' own sections, not the tuned values the shipped file includes
    // (a test that edits `[tdc]` or `[joint]` would otherwise edit nothing)
    let text = without_tuned(&text);
    // the shipped bounds belong to the full-length scenario
    text.split("\n[expect]").next().unwrap().to_string()
}

/// Runs the implab binary.
/// A sweep or a merge draws no plots here unless the arguments say
/// `--plots` (a test-only word, dropped before the binary sees it).
pub fn implab(args: &[&str]) -> Output {
    let mut args = args.to_vec();
    let plots = args.contains(&"--plots");
    args.retain(|&a| a != "--plots");
    if !plots && matches!(args.first(), Some(&"sweep" | &"merge")) {
        args.push("--no-plots");
    }
    Command::new(env!("CARGO_BIN_EXE_implab"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs `implab <command> <file> --out <out> <extra…>`.
pub fn implab_on(command: &str, file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        command,
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    implab(&args)
}

/// `text` without its `include` of the tuned values
/// (`assets/doosan_m1013/tuned.toml`), so the loops run their own sections.
pub fn without_tuned(text: &str) -> String {
    text.lines()
        .filter(|l| !(l.starts_with("include = ") && l.contains("tuned.toml")))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// The markdown files: the README and every chapter of the book
/// (`docs/src`, its subfolders too), sorted.
pub fn markdown_documents() -> Vec<PathBuf> {
    let mut docs = vec![root().join("README.md")];
    let mut stack = vec![root().join("docs/src")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().filter_map(Result::ok) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                docs.push(p);
            }
        }
    }
    docs.sort();
    docs
}

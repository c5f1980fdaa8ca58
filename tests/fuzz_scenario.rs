//! Fuzzing the scenario parser: mutations of the corpus in `tests/fuzz_corpus/`
//! (shipped scenarios and malformed ones) never panic, and every rejection is
//! an error naming the file. `IMPLAB_FUZZ_CASES` sets the number of cases
//! (256 by default; run with e.g. 100000 for a long session); proptest keeps
//! any failing input in `proptest-regressions/`.

use std::path::{Path, PathBuf};

use implab::scenario::Scenario;
use proptest::prelude::*;

fn corpus() -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let t = std::fs::read_to_string(&p).unwrap();
            // paths in the corpus resolve as if the file were in scenarios/
            (
                Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("scenarios")
                    .join(p.file_name().unwrap()),
                t,
            )
        })
        .collect()
}

/// One edit of a text: (kind, position fraction, length, replacement).
fn mutate(text: &str, edits: &[(u8, f64, usize, String)]) -> String {
    let mut t: Vec<char> = text.chars().collect();
    for (kind, at, len, with) in edits {
        let n = t.len();
        let i = ((at * n as f64) as usize).min(n);
        let j = (i + len).min(n);
        match kind % 4 {
            0 => {
                t.drain(i..j);
            }
            1 => {
                t.splice(i..i, with.chars());
            }
            2 => {
                t.splice(i..j, with.chars());
            }
            _ => {
                let copy: Vec<char> = t[i..j].to_vec();
                t.splice(i..i, copy);
            }
        }
    }
    t.into_iter().collect()
}

fn cases() -> u32 {
    std::env::var("IMPLAB_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenarios_never_panic_and_errors_name_the_file(
        which in 0usize..16,
        edits in prop::collection::vec(
            (any::<u8>(), 0.0f64..1.0, 0usize..40, "[ -~\n\\[\\]=\"#.]{0,12}"),
            1..6,
        ),
    ) {
        let corpus = corpus();
        let (path, text) = &corpus[which % corpus.len()];
        let mutated = mutate(text, &edits);
        let result = std::panic::catch_unwind(|| Scenario::parse(path, &mutated));
        prop_assert!(result.is_ok(), "the parser panicked on:\n{mutated}");
        if let Err(e) = result.unwrap() {
            let msg = e.to_string();
            prop_assert!(msg.contains(path.file_name().unwrap().to_str().unwrap()), "{msg}");
            prop_assert!(!e.message.is_empty(), "empty message for:\n{mutated}\n=> {msg}");
        }
    }

    #[test]
    fn any_value_in_any_key_is_handled(
        key in prop::sample::select(vec![
            "seed", "table.stiffness_n_m", "sim.timestep_s", "sim.control_period_s",
            "impedance.mass_kg", "tdc.k1", "sensor.rate_hz", "sensor.preset",
            "controller.inner", "world.payload_kg", "trajectory.wipe_s",
        ]),
        value in prop_oneof![
            any::<f64>().prop_map(|v| if v.is_finite() { format!("{v:e}") } else { "nan".into() }),
            any::<i64>().prop_map(|v| v.to_string()),
            "[a-z_]{0,10}".prop_map(|s| format!("\"{s}\"")),
            Just("[]".to_string()),
            Just("true".to_string()),
        ],
    ) {
        let corpus = corpus();
        let (path, text) = corpus.iter().find(|(p, _)| p.ends_with("press_and_wipe.toml")).unwrap();
        let (section, name) = key.split_once('.').unwrap_or(("", key));
        let mut out = String::new();
        let mut in_section = section.is_empty();
        let mut replaced = false;
        for line in text.lines() {
            if line.starts_with('[') {
                in_section = line.trim() == format!("[{section}]");
            }
            if in_section && !replaced && line.split('=').next().map(str::trim) == Some(name) {
                out.push_str(&format!("{name} = {value}\n"));
                replaced = true;
            } else {
                out.push_str(line);
                out.push('\n');
            }
        }
        let result = std::panic::catch_unwind(|| Scenario::parse(path, &out));
        prop_assert!(result.is_ok(), "the parser panicked on {key} = {value}");
    }
}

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

/// Numeric fields of the short scenario, by section, key and element count.
const NUMERIC_KEYS: [(&str, &str, usize); 24] = [
    ("sim", "timestep_s", 1),
    ("sim", "control_period_s", 1),
    ("table", "position_m", 3),
    ("table", "rpy_rad", 3),
    ("table", "stiffness_n_m", 1),
    ("table", "damping_n_s_m", 1),
    ("table", "friction", 1),
    ("trajectory", "approach_height_m", 1),
    ("trajectory", "press_depth_m", 1),
    ("trajectory", "wipe_start_m", 2),
    ("trajectory", "approach_s", 1),
    ("trajectory", "descend_s", 1),
    ("trajectory", "press_s", 1),
    ("trajectory", "retract_s", 1),
    ("impedance", "mass_kg", 3),
    ("impedance", "damping_n_s_m", 3),
    ("impedance", "stiffness_n_m", 3),
    ("tdc", "m_bar", 6),
    ("tdc", "k1", 6),
    ("tdc", "k2", 6),
    ("sensor", "noise_scale", 1),
    ("sensor", "bias", 6),
    ("world", "payload_kg", 1),
    ("controller", "tool_mass_kg", 1),
];

/// The short scenario, cut to 0.2 s of simulated time so that a case that
/// runs costs a fraction of a second.
fn tiny_scenario() -> toml::Table {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/press_and_hold.toml"),
    )
    .unwrap();
    let mut doc: toml::Table = toml::from_str(&text).unwrap();
    doc.remove("expect");
    let t = doc["trajectory"].as_table_mut().unwrap();
    for (k, v) in [
        ("approach_s", 0.05),
        ("descend_s", 0.05),
        ("press_s", 0.05),
        ("wipe_s", 0.02),
        ("hold_s", 0.0),
        ("retract_s", 0.03),
    ] {
        t.insert(k.into(), toml::Value::Float(v));
    }
    doc
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases() / 16, ..ProptestConfig::default() })]

    /// Any number, finite or not, in any numeric field either runs (to its end
    /// or to a divergence) within the budget, is over the budget (which the CLI
    /// refuses without --yes), or is refused naming the key, and
    /// never panics.
    #[test]
    fn any_number_in_a_numeric_field_runs_or_names_its_key(
        which in 0usize..NUMERIC_KEYS.len(),
        element in 0usize..6,
        value in prop_oneof![
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MAX),
            Just(-f64::MIN_POSITIVE),
            (-12i32..12).prop_map(|e| 10f64.powi(e)),
            (-12i32..12).prop_map(|e| -(10f64.powi(e))),
        ],
    ) {
        let (section, key, n) = NUMERIC_KEYS[which];
        let mut doc = tiny_scenario();
        let table = doc
            .entry(section)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap();
        let slot = if n == 1 {
            table.insert(key.into(), toml::Value::Float(value));
            format!("{section}.{key}")
        } else {
            let i = element % n;
            let mut arr = table
                .get(key)
                .and_then(|a| a.as_array().cloned())
                .unwrap_or_else(|| vec![toml::Value::Float(0.0); n]);
            arr[i] = toml::Value::Float(value);
            table.insert(key.into(), toml::Value::Array(arr));
            format!("{section}.{key}")
        };
        let text = toml::to_string(&doc).unwrap();
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/prop.toml");
        let parsed = std::panic::catch_unwind(|| Scenario::parse(&path, &text));
        prop_assert!(parsed.is_ok(), "the parser panicked on {slot} = {value:e}");
        match parsed.unwrap() {
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains(&slot), "{slot} = {value:e}: {msg}");
                prop_assert!(msg.len() < 400, "{msg}");
            }
            Ok(sc) => {
                let cost = implab::limits::cost(&sc.raw).unwrap();
                // a valid but long run (e.g. a 1e4 s approach): not an error of
                // the file, `implab run` refuses it without --yes, saying what
                // it costs (the hostile corpus, `c2_over_budget.toml`); nothing
                // to run here
                if !cost.within_budget() {
                    prop_assert!(!cost.describe().is_empty());
                    return Ok(());
                }
                let run = std::panic::catch_unwind(|| implab::run::run(&sc));
                prop_assert!(run.is_ok(), "the run panicked on {slot} = {value:e}");
                match run.unwrap() {
                    // (plots of huge values: tests/reliability.rs)
                    Ok(result) => prop_assert!(!result.trace.is_empty()),
                    // bad input found only when the model is there: it names the key
                    Err(e) => {
                        let msg = format!("{e:#}");
                        prop_assert!(msg.contains(&slot), "{slot} = {value:e}: {msg}");
                    }
                }
            }
        }
    }
}

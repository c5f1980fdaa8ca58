use std::collections::BTreeSet;
use std::path::Path;

use super::*;

/// A value of `f`'s kind and shape that its serde type accepts.
fn sample(f: &Field) -> toml::Value {
    use toml::Value as V;
    let one = match f.kind {
        Kind::Number => V::Float(1.0),
        Kind::Integer => V::Integer(1),
        Kind::Bool => V::Boolean(true),
        Kind::Text | Kind::Path => V::String("x".into()),
        Kind::Choice { keys, .. } => V::String(keys().split(", ").next().unwrap().to_string()),
        Kind::Table => return V::Table(toml::Table::new()),
        Kind::Values => return V::Array(vec![V::Float(1.0)]),
        Kind::Named => {
            let inner = Field {
                kind: Kind::Number,
                ..*f
            };
            let mut t = toml::Table::new();
            t.insert("a".into(), sample(&inner));
            return V::Table(t);
        }
    };
    match f.elements {
        Elements::One => one,
        e => V::Array(vec![one; e.count().unwrap_or(2)]),
    }
}

/// A document that gives every key of the description.
fn full_document() -> toml::Table {
    let mut doc = toml::Table::new();
    for f in FIELDS {
        let parts: Vec<&str> = f.key.split('.').collect();
        let (last, path) = parts.split_last().unwrap();
        let mut t = &mut doc;
        for p in path {
            t = match p.strip_suffix("[]") {
                Some(name) => {
                    let a = t.entry(name.to_string()).or_insert_with(|| {
                        toml::Value::Array(vec![toml::Value::Table(toml::Table::new())])
                    });
                    a.as_array_mut().unwrap()[0].as_table_mut().unwrap()
                }
                None => t
                    .entry(p.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                    .unwrap(),
            };
        }
        t.insert(last.to_string(), sample(f));
    }
    doc
}

/// The leaf keys of a serialised scenario: a described key is a leaf; an
/// undescribed table is walked into, an array of tables with `[]`.
fn leaves(at: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    if !at.is_empty() && FIELDS.iter().any(|f| f.key == at) {
        out.insert(at.to_string());
        return;
    }
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                leaves(&join(k), x, out);
            }
        }
        serde_json::Value::Array(items)
            if items.iter().all(serde_json::Value::is_object) && !items.is_empty() =>
        {
            for x in items {
                leaves(&format!("{at}[]"), x, out);
            }
        }
        _ => {
            out.insert(at.to_string());
        }
    }
}

#[test]
fn the_description_and_the_serde_types_name_the_same_keys() {
    let keys: BTreeSet<String> = FIELDS.iter().map(|f| f.key.to_string()).collect();
    assert_eq!(keys.len(), FIELDS.len(), "a key described twice");
    // every described key is one the types accept (they refuse unknown ones)
    let doc = full_document();
    let raw: RawScenario = crate::deserialize_doc(&doc).unwrap_or_else(|(k, m)| panic!("{k}: {m}"));
    // and every key the types have is described (an absent value serialises as null)
    let json = serde_json::to_value(&raw).unwrap();
    let mut found = BTreeSet::new();
    leaves("", &json, &mut found);
    let undescribed: Vec<_> = found.difference(&keys).collect();
    assert!(
        undescribed.is_empty(),
        "keys of the types without a description: {undescribed:?}"
    );
    let unread: Vec<_> = keys.difference(&found).collect();
    assert!(
        unread.is_empty(),
        "described keys the types do not have: {unread:?}"
    );
}

#[test]
fn every_rule_is_well_formed() {
    for f in FIELDS {
        if let Range::Within(lo, hi) = f.range {
            assert!(lo < hi, "{}", f.key);
        }
        let numeric = matches!(f.kind, Kind::Number | Kind::Integer | Kind::Named);
        assert!(
            numeric || (f.range == Range::None && f.sign == Sign::Free),
            "{}: a rule on a value that is no number",
            f.key
        );
        assert!(!f.label.is_empty(), "{}", f.key);
    }
    // the defaults of every section satisfy their rules
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    for file in [
        "press_and_wipe.toml",
        "scara_fuzzy_vs_pd.toml",
        "zwidth.toml",
    ] {
        let sc = crate::Scenario::load(&dir.join(file)).unwrap();
        check_fields(&sc.raw).unwrap();
    }
}

#[test]
fn keys_find_their_description() {
    assert_eq!(generic_key("tdc.k1[2]"), "tdc.k1");
    assert_eq!(
        generic_key("waypoints.point[3].p_m[0]"),
        "waypoints.point[].p_m"
    );
    assert_eq!(
        field("world.dish_xy_m.dish_plate").unwrap().key,
        "world.dish_xy_m"
    );
    assert_eq!(field("expect.imp_track_rms_m").unwrap().key, "expect");
    assert!(field("table.stifness_n_m").is_none());
    assert_eq!(
        quantity("table.stiffness_n_m"),
        Some(("table stiffness k_e".to_string(), "N/m"))
    );
    assert_eq!(quantity("table.rpy_rad[0]").unwrap().0, "table roll");
    assert_eq!(
        quantity("plan.table_position_m[2]").unwrap().0,
        "planned table position z"
    );
    assert_eq!(quantity("sensor.bias[4]").unwrap().1, "N·m");
    assert_eq!(quantity("tdc.m_bar[1]").unwrap().0, "TDC M̄ joint 2");
    assert_eq!(
        quantity("imp_track_rms_m").unwrap().0,
        "RMS ‖p − p_r‖ in contact"
    );
    assert_eq!(quantity("clik.gain"), None);
    assert_eq!(
        field("controller.inner").unwrap().value_label("tdc_pid"),
        Some("TDC-PID")
    );
    assert_eq!(field("controller.inner").unwrap().value_label("clik"), None);
}

#[test]
fn a_sweep_axis_must_be_a_key_a_sweep_may_vary() {
    let user = vec!["clik.gain".to_string()];
    sweepable("table.stiffness_n_m", &[]).unwrap();
    sweepable("plan.table_position_m[2]", &[]).unwrap();
    sweepable("controller.inner", &[]).unwrap();
    sweepable("clik.gain", &user).unwrap();
    assert_eq!(
        sweepable("clik.gain", &[]).unwrap_err(),
        "not a scenario key"
    );
    assert_eq!(
        sweepable("table.stifness_n_m", &[]).unwrap_err(),
        "not a scenario key"
    );
    assert!(sweepable("seed", &[]).unwrap_err().contains("sweep.seeds"));
    assert!(sweepable("task", &[]).unwrap_err().contains("sections"));
    assert!(sweepable("expect.imp_track_rms_m", &[])
        .unwrap_err()
        .contains("checks"));
    assert!(sweepable("table.friction[1]", &[])
        .unwrap_err()
        .contains("not an array"));
}

/// The default scenario with `line` added under `[section]` (replacing the
/// key it sets).
fn with(section: &str, line: &str) -> Result<crate::Scenario, crate::ScenarioError> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    // without the tuned values it includes: they would set the loops'
    // sections over the line given here
    let text = std::fs::read_to_string(dir.join("press_and_wipe.toml"))
        .unwrap()
        .replace("include = \"../assets/doosan_m1013/tuned.toml\"\n", "");
    let key = line.split(' ').next().unwrap();
    let header = format!("[{section}]\n");
    let text = if text.contains(&header) {
        let (head, rest) = text.split_once(&header).unwrap();
        let end = rest.find("\n[").map_or(rest.len(), |i| i + 1);
        let (body, tail) = rest.split_at(end);
        let body: String = body
            .lines()
            .filter(|l| !l.starts_with(&format!("{key} ")))
            .map(|l| format!("{l}\n"))
            .collect();
        format!("{head}{header}{line}\n{body}{tail}")
    } else {
        format!("{text}\n{header}{line}\n")
    };
    crate::Scenario::parse(&dir.join("test.toml"), &text)
}

#[test]
fn a_value_out_of_its_rule_names_its_key_and_element() {
    let bad = |section: &str, line: &str| with(section, line).unwrap_err().message;
    let m = bad("table", "stiffness_n_m = -5.0");
    assert!(
        m.starts_with("`table.stiffness_n_m`: must be a positive number"),
        "{m}"
    );
    let m = bad("table", "stiffness_n_m = 2e9");
    assert!(
        m.contains("outside its physical range [0, 1000000000] N/m"),
        "{m}"
    );
    let m = bad("tdc", "k1 = [40.0, 40.0, -1.0, 40.0, 40.0, 40.0]");
    assert!(
        m.starts_with("`tdc.k1[2]`: must be zero or positive"),
        "{m}"
    );
    let m = bad("sensor", "bias = [0.0, 0.0, 0.0, 0.0, 0.0, 500.0]");
    assert!(
        m.starts_with("`sensor.bias[5]`") && m.contains("N·m"),
        "{m}"
    );
    // the video section's values (its own validate has the rest)
    for (line, key) in [
        ("height_px = 0", "video.height_px"),
        ("fps = 0.0", "video.fps"),
        ("distance_m = -1.0", "video.distance_m"),
        ("elevation_deg = 95.0", "video.elevation_deg"),
        ("lookat_m = [nan, 0.0, 0.0]", "video.lookat_m[0]"),
    ] {
        let m = bad("video", line);
        assert!(m.starts_with(&format!("`{key}`")), "{line}: {m}");
    }
    with("video", "fps = 25.0").unwrap();
}

/// Every count that sizes a buffer or a loop has an upper bound, and one
/// above it is refused naming its key (before anything is built); one at
/// the bound passes that check.
#[test]
fn every_count_is_bounded_and_refused_above_its_bound() {
    let counts: Vec<&Field> = FIELDS
        .iter()
        .filter(|f| matches!(f.kind, Kind::Integer) && f.range != Range::None)
        .collect();
    for key in [
        "excitation.lines",
        "excitation.settle_periods",
        "sensor.latency_samples",
        "robot.encoder_counts_per_turn",
    ] {
        assert!(counts.iter().any(|f| f.key == key), "{key} is not bounded");
    }
    let m = with("sensor", "latency_samples = 10001")
        .unwrap_err()
        .message;
    assert!(m.starts_with("`sensor.latency_samples`"), "{m}");
    assert!(m.contains("[0, 10000]"), "{m}");
    let excitation = "signal = \"multisine\"\nband_hz = [1.0, 20.0]\namplitude_n = 1.0\n\
                      axis = \"z\"\nstart_s = 2.0\nduration_s = 3.0\nsettle_periods = 1";
    let m = with("excitation", &format!("lines = 100000\n{excitation}"))
        .unwrap_err()
        .message;
    assert!(m.starts_with("`excitation.lines`"), "{m}");
    let m = with("excitation", &format!("lines = 10\n{excitation}00000"))
        .unwrap_err()
        .message;
    assert!(m.starts_with("`excitation.settle_periods`"), "{m}");
}

/// A setting's value is labelled as its enum labels it; a value that is
/// none of its spellings, or a key that is no setting, has no label.
#[test]
fn a_setting_value_has_its_enum_label() {
    for &v in InnerLoopKind::ALL {
        assert_eq!(label_of("controller.inner", v.key()), Some(v.label()));
    }
    assert_eq!(label_of("controller.inner", "tdcc"), None);
    assert_eq!(label_of("table.friction", "tdc"), None);
}

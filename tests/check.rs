//! The CI regression on impedance error: `implab check` passes on the shipped
//! scenarios and turns red, naming the figure, its value and its bound, when a
//! bound is missed.

use std::path::Path;
use std::process::Command;

fn implab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_implab"))
}

#[test]
fn shipped_scenarios_meet_their_bounds() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let out = implab().arg("check").arg(&dir).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("0 regressions"), "{text}");
    // a scenario with cases is checked per case
    for case in ["[pd]", "[fuzzy]"] {
        assert!(
            text.contains(&format!("scara_fuzzy_vs_pd.toml {case} (")),
            "{text}"
        );
    }
}

#[test]
fn a_bound_is_checked_per_case_and_a_bad_one_refused_by_name() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenarios/scara_fuzzy_vs_pd.toml")).unwrap();
    let text = text
        .replace("../assets/", &format!("{}/assets/", root.display()))
        .replace("duration_s = 10.0", "duration_s = 2.5");
    assert!(text.contains("duration_s = 2.5"));
    let dir = std::env::temp_dir().join(format!("implab-check-scara-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("scara.toml");
    // an impossible force accuracy for the fuzzy controller only
    let (head, _) = text.split_once("[expect.pd]").unwrap();
    std::fs::write(
        &file,
        format!("{head}[expect.pd]\ndiverged = \"== 0\"\n\n[expect.fuzzy]\nforce_err_rms_late_n = \"< 1e-9\"\n"),
    )
    .unwrap();
    let out = implab().arg("check").arg(&file).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("ok    ") && stdout.contains("[pd] (1 bounds)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("[fuzzy]: force_err_rms_late_n = ")
            && stdout.contains("bound: force_err_rms_late_n < 1e-9"),
        "{stdout}"
    );
    // a figure the contract does not have, and a case the scenario does not have
    for (bad, key) in [
        ("[expect.pd]\nforce_rms = \"< 1\"\n", "expect.pd.force_rms"),
        ("[expect.tdc]\ndiverged = \"== 0\"\n", "expect.tdc"),
    ] {
        std::fs::write(&file, format!("{head}{bad}")).unwrap();
        let out = implab().arg("check").arg(&file).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(key) && stderr.contains("scara.toml:"),
            "{stderr}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_missed_bound_fails_and_names_figure_value_and_bound() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenarios/press_and_hold.toml")).unwrap();
    // an impossible accuracy: the run is what it is, the bound must catch it
    assert!(text.contains("\nimp_track_rms_m = \""));
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("imp_track_rms_m = ") {
                "imp_track_rms_m = \"< 1e-9\"\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let dir = std::env::temp_dir().join(format!("implab-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // keep the relative scene paths valid: write next to the shipped scenarios' assets
    let text = text.replace("../assets/", &format!("{}/assets/", root.display()));
    let file = dir.join("tight.toml");
    std::fs::write(&file, text).unwrap();
    let out = implab().arg("check").arg(&file).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAIL") && stdout.contains("imp_track_rms_m = "),
        "{stdout}"
    );
    assert!(stdout.contains("bound: imp_track_rms_m < 1e-9"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}

//! The rendered impedance of the simulated M1013 against its sampled-data linear
//! prediction, and the validity figures of the frequency response on the simulator:
//! each where it must fire and where it must not.
//!
//! The scenario is `scenarios/impedance_response.toml` (free space: the true table
//! 100 mm below the planned one), edited per case: the *friction-free* plant has
//! `[world] joint_frictionloss_nm` zero (the model's joint damping stays) and the
//! `ideal` sensor (still in `physical` mode: the tool's inertia beyond the sensor is
//! in the reading).

use std::path::PathBuf;

use implab::frf::{Frf, MAX_DISTORTION_DB, MAX_ID_RESIDUAL, MAX_REL_ERR};
use implab::metrics::Metrics;
use implab::scenario::Scenario;

fn scenario_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/impedance_response.toml")
}

/// The shipped scenario without its bounds, with `edits` (`from → to`, or
/// `("", text)` to append a section) and the inner loop `inner`.
fn variant(inner: &str, edits: &[(&str, &str)]) -> Scenario {
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let mut text = text.split("\n[expect]").next().unwrap().to_owned();
    // the loops' untuned values (the robot file's defaults): the figures below were
    // measured on them (the tuned TDC is passive and nearly second order)
    text = text.replace("include = \"../assets/doosan_m1013/tuned.toml\"", "");
    text = text.replace(
        "[tdc]",
        &format!("[controller]\ninner = \"{inner}\"\n\n[tdc]"),
    );
    for (from, to) in edits {
        if from.is_empty() {
            text.push_str(&format!("\n{to}\n"));
        } else {
            assert!(text.contains(from), "{from}");
            text = text.replace(from, to);
        }
    }
    Scenario::parse(&scenario_path(), &text).unwrap_or_else(|e| panic!("{e}"))
}

const FRICTION_FREE: (&str, &str) = (
    "",
    "[world]\njoint_frictionloss_nm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
);
const IDEAL_SENSOR: (&str, &str) = ("preset = \"measured\"", "preset = \"ideal\"");
const IN_CONTACT: (&str, &str) = (
    "position_m = [0.75, 0.0, 0.0]",
    "position_m = [0.75, 0.0, 0.10]",
);

fn run(sc: &Scenario) -> (Metrics, Frf) {
    let r = implab::run::run(sc).unwrap();
    assert!(!r.metrics.diverged, "{}", r.metrics.diverge_reason);
    let frf = r.frf.expect("an excitation run has a frequency response");
    (r.metrics, frf)
}

#[test]
fn the_prediction_holds_a_friction_free_simulation_to_0_2_db_and_1_degree() {
    // every position-based loop the prediction covers (fuzzy_pd's gains change with
    // the error, dbic is not position-based); measured worst over 1–29 Hz:
    // tdc 0.033 dB / 0.28°, tdc_pid 0.023 dB / 0.20°, joint_pid 0.035 dB / 0.32°,
    // joint_pd 0.035 dB / 0.33°
    for inner in ["tdc", "tdc_pid", "joint_pid", "joint_pd"] {
        let (m, frf) = run(&variant(inner, &[FRICTION_FREE, IDEAL_SENSOR]));
        let (mut db, mut deg) = (0.0_f64, 0.0_f64);
        for b in frf.bins.iter().filter(|b| b.f_hz <= 30.0) {
            let p = b
                .z_pred
                .unwrap_or_else(|| panic!("{inner}: no prediction at {} Hz", b.f_hz));
            let r = b.z / p;
            db = db.max((20.0 * r.norm().log10()).abs());
            deg = deg.max(r.arg().to_degrees().abs());
        }
        eprintln!("{inner}: worst {db:.4} dB, {deg:.4}° against the prediction");
        assert!(db < 0.2 && deg < 1.0, "{inner}: {db} dB, {deg}°");
        assert_eq!(m.z_pred_err_db_max.value, db, "{inner}");
        assert_eq!(m.z_pred_err_deg_max.value, deg, "{inner}");
    }
}

#[test]
fn the_prediction_is_refused_where_it_does_not_model_the_run() {
    let (m, frf) = run(&variant("dbic", &[FRICTION_FREE, IDEAL_SENSOR]));
    assert!(frf.bins.iter().all(|b| b.z_pred.is_none()));
    assert!(m
        .z_pred_err_db_max
        .reason
        .as_deref()
        .unwrap()
        .contains("dbic"));
    let (m, _) = run(&variant("tdc", &[FRICTION_FREE, IDEAL_SENSOR, IN_CONTACT]));
    assert!(m
        .z_pred_err_db_max
        .reason
        .as_deref()
        .unwrap()
        .contains("in contact"));
}

#[test]
fn joint_friction_at_a_small_amplitude_is_distortion() {
    // the shipped plant (Coulomb friction 2/2/1/0.5/0.5/0.5 N·m) pushed with 1 N:
    // coherence stays near 1, the unexcited lines do not (measured −11.5 dB); the
    // friction-free plant stays far below the level (measured −53.8 dB)
    let amp = ("amplitude_n = 4.0", "amplitude_n = 1.0");
    let (m, _) = run(&variant("tdc", &[IDEAL_SENSOR, amp]));
    assert!(m.z_coherence_min.value > 0.99, "{:?}", m.z_coherence_min);
    assert!(
        m.z_distortion_db.value > MAX_DISTORTION_DB,
        "{:?}",
        m.z_distortion_db
    );
    for f in [&m.z_band_hz, &m.k_id_rel_err] {
        assert!(f.reason.as_deref().unwrap().contains("distortion"), "{f:?}");
    }
    let (m, _) = run(&variant("tdc", &[IDEAL_SENSOR, amp, FRICTION_FREE]));
    assert!(
        m.z_distortion_db.value < MAX_DISTORTION_DB - 15.0,
        "{:?}",
        m.z_distortion_db
    );
    assert!(m.z_band_hz.is_finite(), "{:?}", m.z_band_hz);
    // the measured sensor's noise on the friction-free plant at 1 N puts power on the
    // unexcited lines too (measured estimate −26.6 dB over four periods), but within
    // two standard errors of the noise: not called distortion (the band is refused for
    // its accuracy instead, 3.6 % at 1 Hz)
    let (m, _) = run(&variant("tdc", &[amp, FRICTION_FREE]));
    assert!(
        m.z_distortion_db.value > MAX_DISTORTION_DB,
        "{:?}",
        m.z_distortion_db
    );
    let why = m.z_band_hz.reason.as_deref().unwrap_or("");
    assert!(
        !why.contains("distortion") && why.contains("accurate"),
        "{:?}",
        m.z_band_hz
    );
}

#[test]
fn the_linearity_check_sees_friction_and_passes_the_friction_free_plant() {
    // two windows, 4 N then 1 N, on a press long enough for both
    let edits = [
        IDEAL_SENSOR,
        ("press_s = 7.5", "press_s = 13.5"),
        ("lines = 20", "lines = 20\nlinearity_amplitude_n = 1.0"),
    ];
    let (m, frf) = run(&variant("tdc", &edits));
    assert!(frf.bins.iter().all(|b| b.z_lin.is_some()));
    assert!(
        m.z_linearity_err_db.value > 1.0,
        "{:?}",
        m.z_linearity_err_db
    );
    assert!(m.z_band_hz.value.is_nan());
    let mut ff = edits.to_vec();
    ff.push(FRICTION_FREE);
    let (m, _) = run(&variant("tdc", &ff));
    assert!(
        m.z_linearity_err_db.value < 0.1,
        "{:?}",
        m.z_linearity_err_db
    );
    assert!(
        m.z_linearity_err_deg.value < 1.0,
        "{:?}",
        m.z_linearity_err_deg
    );
}

#[test]
fn an_active_rendering_is_flagged_and_a_passive_one_is_not() {
    // TDC as shipped renders negative damping from 19 Hz (friction-free, measured
    // −632 N·s/m at the worst bin); below 12 Hz it is passive; DB-IC with its exact
    // model is passive over the whole band (measured min 582 N·s/m)
    let (m, _) = run(&variant("tdc", &[FRICTION_FREE, IDEAL_SENSOR]));
    assert_eq!(m.z_active_band_hz.value, 19.0, "{:?}", m.z_active_band_hz);
    assert!(m.z_re_min_n_s_m.value < 0.0);
    let low = ("band_hz = [1.0, 30.0]", "band_hz = [1.0, 12.0]");
    let (m, _) = run(&variant("tdc", &[FRICTION_FREE, IDEAL_SENSOR, low]));
    assert!(
        m.z_active_band_hz.value.is_nan(),
        "{:?}",
        m.z_active_band_hz
    );
    assert!(m.z_re_min_n_s_m.value > 0.0);
    let (m, _) = run(&variant("dbic", &[FRICTION_FREE, IDEAL_SENSOR]));
    assert!(
        m.z_active_band_hz.value.is_nan(),
        "{:?}",
        m.z_active_band_hz
    );
    assert!(m.z_re_min_n_s_m.value > 500.0, "{:?}", m.z_re_min_n_s_m);
}

#[test]
fn a_response_that_is_not_second_order_identifies_nothing() {
    // TDC's rendering (a lag behind a mass) is not second order: the fit leaves 37 %
    // unexplained; DB-IC's is (1 %), and K̂ comes out at K_d
    let (m, _) = run(&variant("tdc", &[FRICTION_FREE, IDEAL_SENSOR]));
    assert!(
        m.id_fit_residual_rel.value > MAX_ID_RESIDUAL,
        "{:?}",
        m.id_fit_residual_rel
    );
    for f in [&m.k_id_rel_err, &m.b_id_rel_err, &m.m_id_rel_err] {
        assert!(
            f.reason.as_deref().unwrap().contains("second-order"),
            "{f:?}"
        );
    }
    assert_eq!((m.id_band_lo_hz.value, m.id_band_hi_hz.value), (1.0, 29.0));
    let (m, _) = run(&variant("dbic", &[FRICTION_FREE, IDEAL_SENSOR]));
    assert!(
        m.id_fit_residual_rel.value < 0.02,
        "{:?}",
        m.id_fit_residual_rel
    );
    assert!(m.k_id_rel_err.value.abs() < 0.01, "{:?}", m.k_id_rel_err);
}

#[test]
fn a_stiff_contact_with_sensor_noise_is_ill_conditioned() {
    // the measured sensor's noise, friction-free: in free space every bin is accurate
    // (measured worst 1.6 %); pressed on the 1e5 N/m table the robot is a few % of
    // what the hand feels and the low bins are not (measured worst 17 %, 126 periods
    // needed), so the band cannot be stated
    let (m, _) = run(&variant("tdc", &[FRICTION_FREE]));
    assert!(m.z_rel_err_max.value < MAX_REL_ERR, "{:?}", m.z_rel_err_max);
    assert!((m.z_condition_max.value - 1.0).abs() < 1e-6);
    let (m, frf) = run(&variant("tdc", &[FRICTION_FREE, IN_CONTACT]));
    assert!(frf.in_contact);
    assert!(m.z_condition_max.value > 10.0, "{:?}", m.z_condition_max);
    assert!(m.z_rel_err_max.value > MAX_REL_ERR, "{:?}", m.z_rel_err_max);
    assert!(m.z_periods_needed.value > 4.0, "{:?}", m.z_periods_needed);
    assert!(
        m.z_band_hz
            .reason
            .as_deref()
            .unwrap()
            .contains("not accurate"),
        "{:?}",
        m.z_band_hz
    );
    // every bin still judged is accurate, and the worst ones are not among them
    let worst = frf
        .bins
        .iter()
        .max_by(|a, b| a.rel_err.total_cmp(&b.rel_err))
        .unwrap();
    assert!(!worst.judged());
    // without sensor noise (the M1013's encoders still quantise) the estimate is
    // accurate even in contact: measured 4.4e-4
    let (m, _) = run(&variant("tdc", &[FRICTION_FREE, IDEAL_SENSOR, IN_CONTACT]));
    assert!(
        m.z_rel_err_max.value < 0.1 * MAX_REL_ERR,
        "{:?}",
        m.z_rel_err_max
    );
}

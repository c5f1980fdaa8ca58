//! Engine against engine: the figures a conclusion rests on, on the engine
//! this build runs on (`implab --version`; CI runs the suite on MuJoCo 2.2.2
//! and 4.2.0). Each test asserts what every engine must agree on (statics,
//! the impedance oracle, the sensor's statistics) and prints one line of the
//! README's engine table (`cargo test --release --test engine_study --
//! --nocapture`); the numbers where the engines may differ (contact sets,
//! impacts, tracking) are printed, with bounds that hold on both.

mod common;

use std::sync::Arc;

use implab::scenario::Scenario;
use implab_mujoco::{Data, Model};

fn engine() -> String {
    implab_mujoco::version_string()
}

/// The dishes of the default scene resting on the table, the arm held at
/// its home pose: each dish's table contacts carry its weight (statics), on
/// whatever contact set the engine builds.
#[test]
fn resting_dishes_carry_their_weight_on_any_contact_set() {
    let path = common::root().join("assets/doosan_m1013/scene_table.xml");
    let model = Arc::new(Model::from_xml(&path).unwrap());
    let key = model.keys().next().expect("the scene's home keyframe");
    let mut d = Data::new(model.clone()).unwrap();
    d.reset_keyframe(key);
    let arm: Vec<f64> = d.qpos()[..6].to_vec();
    // 1 s of settling, the arm pinned at home (its joints are the first six)
    for _ in 0..2000 {
        d.step();
        d.qpos_mut()[..6].copy_from_slice(&arm);
        d.qvel_mut()[..6].fill(0.0);
    }
    d.forward();
    let g = model.gravity()[2].abs();
    let mut line = format!("engine {}: resting contacts {}", engine(), d.ncon());
    for name in ["dish_plate", "dish_bowl", "dish_cup"] {
        let body = model.body(name).unwrap();
        let (mut n, mut fz) = (0, 0.0);
        for c in d.contacts() {
            let (b1, b2) = (model.geom_body(c.geom1), model.geom_body(c.geom2));
            if b1 != body && b2 != body {
                continue;
            }
            n += 1;
            // the normal force along the contact normal (frame row 0), on geom2
            let f = d.contact_force(c.index);
            let on_2 = f[0] * c.frame[2];
            fz += if b2 == body { on_2 } else { -on_2 };
        }
        let weight = model.body_mass(body) * g;
        line += &format!(", {name} {n} contacts {fz:.4} N of {weight:.4} N");
        assert!(n >= 3, "{name}: {n} contacts cannot hold a flat dish");
        assert!(
            (fz - weight).abs() < 1e-3 * weight,
            "{name}: the table carries {fz} N of its {weight} N weight"
        );
    }
    eprintln!("{line}");
}

/// The default scenario once: the steady press force against the impedance
/// oracle `K_d·k_e/(K_d + k_e)·(s − z_d)` (within 2 %, on either engine); the
/// sensor's reading against the true wrench in free space (its noise σ is
/// the preset's, whatever the engine: within 10 %); and the metrics of the
/// README table.
#[test]
fn the_default_scenario_meets_its_oracles_on_this_engine() {
    let path = common::root().join("scenarios/press_and_wipe.toml");
    let sc = Scenario::load(&path).unwrap();
    let result = implab::run::run(&sc).unwrap();
    assert!(result.divergence.is_none(), "{:?}", result.divergence);
    let r = &sc.raw;
    let tr = r.trajectory.as_ref().unwrap();
    let k_d = r.impedance.stiffness_n_m[2];
    let k_e = r.table.as_ref().unwrap().stiffness_n_m;
    let oracle = k_d * k_e / (k_d + k_e) * tr.press_depth_m;
    let t = &result.trace;
    let in_window = |a: f64, b: f64| (0..t.len()).filter(move |&k| t.t_s[k] >= a && t.t_s[k] < b);
    let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len() as f64;
    let hold_end = tr.approach_s + tr.descend_s + tr.press_s;
    let press = mean(
        in_window(hold_end - 0.5 * tr.press_s, hold_end)
            .map(|k| t.contact_normal_n[k])
            .collect(),
    );
    assert!(
        (press - oracle).abs() < 0.02 * oracle,
        "steady press {press} N, oracle {oracle} N"
    );
    // free space, the second half of the approach: the reading's error
    let free: Vec<usize> = in_window(0.5 * tr.approach_s, tr.approach_s).collect();
    let err_z: Vec<f64> = free
        .iter()
        .map(|&k| t.ft_meas[k][2] - t.ft_true[k][2])
        .collect();
    let mu = mean(err_z.clone());
    let sigma = mean(err_z.iter().map(|e| (e - mu).powi(2)).collect()).sqrt();
    // the scenario's preset `measured`: σ_z 0.24 N
    assert!((sigma - 0.24).abs() < 0.024, "σ_z {sigma} N");
    let rows = result.metrics.to_rows();
    let metric = |name: &str| {
        rows.iter()
            .find(|row| row.0 == name)
            .map(|row| row.1)
            .unwrap_or_else(|| panic!("no metric {name}"))
    };
    eprintln!(
        "engine {}: press {press:.4} N (oracle {oracle:.4} N, {:+.3} %), free-space σ_z {sigma:.4} N; free_track_rms_m {:.3e}, imp_track_rms_m {:.3e}, \
         imp_resid_rel {:.4}, impact_peak_n {:.2}, contact_loss_frac {:.4}, force_err_rms_n {:.4}",
        engine(),
        100.0 * (press - oracle) / oracle,
        metric("free_track_rms_m"),
        metric("imp_track_rms_m"),
        metric("imp_resid_rel"),
        metric("impact_peak_n"),
        metric("contact_loss_frac"),
        metric("force_err_rms_n"),
    );
}

//! The default scenario end to end: it runs without diverging, and while the
//! tool presses the stiff table its steady normal force is the metrics
//! oracle `K_d·k_e/(K_d + k_e)·(s − z_d)` within 5 %.

use std::path::Path;

use implab::scenario::Scenario;

fn default_scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/press_and_wipe.toml");
    Scenario::load(&path).unwrap()
}

#[test]
fn press_hold_force_matches_the_impedance_oracle() {
    let sc = default_scenario();
    let result = implab::run::run(&sc).unwrap();
    assert!(result.divergence.is_none(), "{:?}", result.divergence);

    let r = &sc.raw;
    let k_d = r.impedance.stiffness_n_m[2];
    let k_e = r.table.as_ref().unwrap().stiffness_n_m;
    let depth = r.trajectory.as_ref().unwrap().press_depth_m;
    let oracle = k_d * k_e / (k_d + k_e) * depth;
    // the last half of the press hold, before the wipe starts
    let tr = r.trajectory.as_ref().unwrap();
    let hold_end = tr.approach_s + tr.descend_s + tr.press_s;
    let window = (hold_end - 0.5 * tr.press_s)..hold_end;
    let forces: Vec<f64> = result
        .trace
        .t_s
        .iter()
        .zip(&result.trace.contact_normal_n)
        .filter(|(t, _)| window.contains(*t))
        .map(|(_, f)| *f)
        .collect();
    assert!(forces.len() > 100);
    assert!(
        forces.iter().all(|&f| f > 0.5),
        "contact held through the press window"
    );
    let mean = forces.iter().sum::<f64>() / forces.len() as f64;
    assert!(
        (mean - oracle).abs() < 0.05 * oracle,
        "steady normal force {mean:.3} N, oracle {oracle:.3} N"
    );
    // the controller's F_int (the AFT200 reading, tool-compensated) agrees with
    // the contacts on average over the same window (its noise averages out)
    let tr = &result.trace;
    let in_window: Vec<usize> = (0..tr.len())
        .filter(|&k| window.contains(&tr.t_s[k]))
        .collect();
    let mean_z = |v: &Vec<nalgebra::Vector6<f64>>| {
        in_window.iter().map(|&k| v[k][2]).sum::<f64>() / in_window.len() as f64
    };
    let (meas, truth) = (mean_z(&tr.f_int_meas), mean_z(&tr.f_int_true));
    assert!(
        (meas - truth).abs() < 0.02 * truth.abs(),
        "measured {meas} N, true {truth} N"
    );
    assert!(
        truth < 0.0,
        "the robot pushes the table down: F_int,z = {truth} N"
    );
}

#[test]
fn every_scenario_file_and_every_run_of_its_sweep_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut n = 0;
    for f in std::fs::read_dir(dir).unwrap() {
        let f = f.unwrap().path();
        if f.extension().is_some_and(|e| e == "toml") {
            let sc = Scenario::load(&f).unwrap_or_else(|e| panic!("{e}"));
            // every case, and every run of its sweep, is a valid scenario too
            let mut all = vec![sc.clone()];
            all.extend(sc.cases().unwrap().into_iter().map(|c| c.1));
            for sc in &all {
                let runs = implab::sweep::expand(sc).unwrap_or_else(|e| panic!("{e}"));
                assert!(!runs.is_empty(), "{}", f.display());
            }
            n += 1;
        }
    }
    assert!(n >= 1);
}

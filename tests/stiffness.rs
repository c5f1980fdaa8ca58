//! The environment stiffness means N/m.
//!
//! 1. Open loop: the arm, held against gravity, pushes the tool onto the table
//!    with two known forces; the realised stiffness ΔF/Δδ (δ: penetration of
//!    the pad face from MuJoCo's ground truth) is the set k_e within 5 %, for
//!    k_e from 1e3 to 1e6 N/m.
//! 2. Closed loop: pure impedance (eq. 1 over TDC) presses x_d a fixed depth
//!    below the surface, with B_d from a damping ratio of the contact mode
//!    (`[impedance] damping_ratio` with the guess = the true k_e); the steady
//!    normal force is the metrics oracle `K_d·k_e/(K_d + k_e)·depth` within 5 %
//!    over the same range, and it is quiet: its standard deviation over the
//!    window is below [`MAX_CHATTER`] of its mean (a chattering contact can
//!    have the right mean).

mod common;

use std::path::Path;
use std::sync::Arc;

use implab::scenario::Scenario;
use implab_mujoco::Model;
use implab_sim::{
    Aft200Config, EnvKind, EnvSpec, Plant, Scene, SurfaceParams, TablePose, TableSpec,
};
use nalgebra::Vector3;

/// The M1013's joints.
const NJ: usize = 6;

const STIFFNESSES_N_M: [f64; 4] = [1e3, 1e4, 1e5, 1e6];

/// Largest accepted standard deviation / mean of the steady normal force: half the
/// contract's chatter level (≳ 0.3). Measured with the `measured` sensor preset:
/// 0.0035, 0.0026, 0.015, 0.094 at k_e = 1e3 … 1e6 N/m (at 1e6 the closed contact
/// mode reaches ~110 Hz and passes the sensor noise on as real force); a fixed
/// B_d = 600 N·s/m at 1e6 N/m chatters and loses contact most of the time.
const MAX_CHATTER: f64 = 0.15;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Mean normal force (N) and penetration (m) over the last half of a push.
fn push(plant: &mut Plant<NJ>, surface_z: f64, force_n: f64) -> (f64, f64) {
    let nv = plant.data().model().nv();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let ticks = 1500;
    let (mut f_sum, mut d_sum, mut n) = (0.0, 0.0, 0);
    for k in 0..ticks {
        plant.observe();
        let d = plant.data();
        d.jac_site(plant.scene().tcp, &mut jacp, &mut jacr);
        let bias = d.qfrc_bias();
        let tau: [f64; NJ] = std::array::from_fn(|i| {
            let dof = plant.scene().dof_adr[i];
            // gravity/Coriolis from the simulator (ground truth is fine in a test) + Jᵀ·(0, 0, −F)
            bias[dof] - jacp[2 * nv + dof] * force_n
        });
        if k >= ticks / 2 {
            let t = plant.truth();
            f_sum += t.contact.surface_normal_n;
            d_sum += surface_z - t.tcp_pos_m.z;
            n += 1;
        }
        plant.actuate(&tau).unwrap();
    }
    (f_sum / n as f64, d_sum / n as f64)
}

#[test]
fn realised_surface_stiffness_is_the_set_value_in_n_per_m() {
    let sc = Scenario::load(&root().join("scenarios/press_and_wipe.toml")).unwrap();
    let base = Model::from_xml(&sc.scene_path).unwrap();
    let scene = Scene::resolve(&base, &sc.raw.robot.names(), EnvKind::Table).unwrap();
    for k_e in STIFFNESSES_N_M {
        // the surface at the pad face of the home pose
        let surface_z = 0.30;
        let spec = EnvSpec::Table(TableSpec {
            table: TablePose {
                position_m: Vector3::new(0.75, 0.0, surface_z),
                rpy_rad: Vector3::zeros(),
            },
            surface: SurfaceParams {
                stiffness_n_m: k_e,
                damping_n_s_m: 2.0 * (k_e * 10.0).sqrt(),
                ..SurfaceParams::default()
            },
        });
        let mut model = base.clone();
        scene.apply(&mut model, &spec).unwrap();
        let mut plant = Plant::new(
            Arc::new(model),
            scene.clone(),
            spec,
            1e-3,
            Aft200Config::default(),
        )
        .unwrap();
        let (f1, d1) = push(&mut plant, surface_z, 5.0);
        let (f2, d2) = push(&mut plant, surface_z, 15.0);
        let realised = (f2 - f1) / (d2 - d1);
        assert!(
            (realised - k_e).abs() < 0.05 * k_e,
            "k_e = {k_e:e} N/m: realised {realised:e} N/m (F {f1:.3} → {f2:.3} N, δ {d1:e} → {d2:e} m)"
        );
        // joint dry friction takes part of an open-loop push; the two pushes must still differ
        assert!(
            f2 - f1 > 5.0,
            "pushes of 5 and 15 N gave {f1:.3} and {f2:.3} N"
        );
    }
}

#[test]
fn pure_impedance_steady_force_follows_the_series_stiffness_oracle() {
    // TDC's own [tdc] values: the tuned ones (tuned on the 1e5 N/m table)
    // chatter at 1e6 N/m even with this damping (force std 1.8 N over 10 N;
    // the table-uncertainty study: contact lost 15 % there), and the oracle
    // is about the impedance's series stiffness, not that limit
    let path = root().join("scenarios/press_and_hold.toml");
    let text = common::without_tuned(&std::fs::read_to_string(&path).unwrap());
    let base = Scenario::parse(&path, &text).unwrap();
    for k_e in STIFFNESSES_N_M {
        let mut sc = base.clone();
        sc.raw.table.as_mut().unwrap().stiffness_n_m = k_e;
        // damp the contact mode of the target impedance (M_d with K_d + k_e) at ζ = 0.7
        let k_d = sc.raw.impedance.stiffness_n_m[2];
        sc.raw.impedance.damping_n_s_m = None;
        sc.raw.impedance.damping_ratio = Some([0.7; 3]);
        sc.raw.impedance.damping_ratio_env_stiffness_n_m = Some(k_e);
        let result = implab::run::run(&sc).unwrap();
        assert!(
            result.divergence.is_none(),
            "k_e = {k_e:e}: {:?}",
            result.divergence
        );
        let t = sc.raw.trajectory.as_ref().unwrap();
        let end = t.approach_s + t.descend_s + t.press_s;
        let window = (end - 1.0)..end;
        let f: Vec<f64> = result
            .trace
            .t_s
            .iter()
            .zip(&result.trace.contact_normal_n)
            .filter(|(t, _)| window.contains(*t))
            .map(|(_, f)| *f)
            .collect();
        let mean = f.iter().sum::<f64>() / f.len() as f64;
        let oracle = k_d * k_e / (k_d + k_e) * t.press_depth_m;
        assert!(
            (mean - oracle).abs() < 0.05 * oracle,
            "k_e = {k_e:e} N/m: steady force {mean:.4} N, oracle {oracle:.4} N"
        );
        let std = (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f.len() as f64).sqrt();
        eprintln!(
            "k_e = {k_e:e} N/m: steady force {mean:.4} N, std/mean {:.4}",
            std / mean
        );
        assert!(
            std < MAX_CHATTER * mean,
            "k_e = {k_e:e} N/m: the contact chatters: force std {std:.4} N over mean {mean:.4} N"
        );
    }
}

//! The divergence time is the time the state went bad, even when MuJoCo 2.2
//! resets `mjData` (its clock included) on a bad velocity or acceleration.

use std::path::Path;
use std::sync::Arc;

use implab_mujoco::Model;
use implab_sim::{
    Aft200Config, EnvKind, EnvSpec, Plant, Scene, SimError, SurfaceParams, TablePose, TableSpec,
};
use nalgebra::Vector3;

mod common;

/// The M1013's joints.
const NJ: usize = 6;

#[test]
fn a_mujoco_reset_is_reported_at_the_tick_it_happens() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/scene_table.xml");
    let model = Model::from_xml(path).unwrap();
    let scene = Scene::resolve(&model, &common::m1013_names(), EnvKind::Table).unwrap();
    let spec = EnvSpec::Table(TableSpec {
        table: TablePose {
            position_m: Vector3::new(0.75, 0.0, 0.10),
            rpy_rad: Vector3::zeros(),
        },
        surface: SurfaceParams::default(),
    });
    let mut model = model;
    scene.apply(&mut model, &spec).unwrap();
    let period = 1e-3;
    let mut p = Plant::new(
        Arc::new(model),
        scene,
        spec,
        period,
        Aft200Config::default(),
    )
    .unwrap();
    let ticks = 200;
    for _ in 0..ticks {
        p.observe();
        p.actuate(&[0.0; NJ]).unwrap();
    }
    let t_bad = p.data().time();
    assert!((t_bad - ticks as f64 * period).abs() < 1e-9, "{t_bad}");
    // a velocity MuJoCo refuses: it warns and resets the whole state, time = 0
    let q = p.observe().q_rad;
    p.set_robot_state(&q, &[1e12; NJ]);
    p.observe();
    let err = p.actuate(&[0.0; NJ]).unwrap_err();
    let SimError::Diverged { time_s, reason } = err else {
        panic!("{err}");
    };
    assert!(
        time_s > t_bad && time_s <= t_bad + period + 1e-12,
        "diverged at {time_s} s, the state went bad at {t_bad} s"
    );
    assert!(reason.contains("MuJoCo warning"), "{reason}");
}

//! Elastic joints (`[world] joint_elastic`): a locked motor and a torque on the link
//! give the set stiffness, Δq = τ/k.
//!
//! The motors are locked at the link angles of the home pose (every spring unloaded),
//! and gravity loads the links: at rest `k (θ − q) = g(q)` per joint, with g the gravity
//! torque MuJoCo computes at the settled pose. Joint dry friction is set to zero (it
//! would take up to 2 N·m of the load).

use std::path::Path;
use std::sync::Arc;

use implab::scenario::Scenario;
use implab_mujoco::Model;
use implab_sim::{
    Aft200Config, EnvKind, EnvSpec, Plant, RobotTruth, Scene, SurfaceParams, TablePose, TableSpec,
};

/// The M1013's joints.
const NJ: usize = 6;
use nalgebra::Vector3;

#[test]
fn locked_motor_and_link_torque_give_the_set_stiffness() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // the M1013 as its description gives it (names and drive stiffness)
    let sc = Scenario::load(&root.join("scenarios/press_and_wipe.toml")).unwrap();
    let base = Model::from_xml(&sc.scene_path).unwrap();
    let scene = Scene::resolve(&base, &sc.raw.robot.names(), EnvKind::Table).unwrap();
    // the table far below the tool: no contact
    let spec = EnvSpec::Table(TableSpec {
        table: TablePose {
            position_m: Vector3::new(0.75, 0.0, -0.5),
            rpy_rad: Vector3::zeros(),
        },
        surface: SurfaceParams::default(),
    });
    let mut model = base.clone();
    scene.apply(&mut model, &spec).unwrap();
    let truth = RobotTruth {
        frictionloss_nm: Some(vec![0.0; NJ]),
        ..RobotTruth::default()
    };
    scene.apply_robot_truth(&mut model, &truth).unwrap();
    let armature: Vec<f64> = scene
        .dof_adr
        .iter()
        .map(|&d| model.dof_armature()[d])
        .collect();
    let k = sc.raw.world.joint_stiffness_nm_rad.clone().unwrap();
    let params = scene
        .make_joints_elastic(&mut model, &k, &[100.0; NJ])
        .unwrap();
    // the armature moved to the rotors
    for (i, a) in armature.iter().enumerate() {
        assert_eq!(params.rotor_inertia_kg_m2[i], *a);
        assert_eq!(model.dof_armature()[scene.dof_adr[i]], 0.0);
    }
    let mut plant: Plant<NJ> =
        Plant::new(Arc::new(model), scene, spec, 1e-3, Aft200Config::default()).unwrap();
    plant.set_joint_elasticity(params).unwrap();
    let q0: [f64; NJ] = std::array::from_fn(|i| plant.data().qpos()[plant.scene().qpos_adr[i]]);
    plant.set_motor_state(&q0, &[0.0; NJ]);
    plant.set_motors_locked(true);
    for _ in 0..3000 {
        let obs = plant.observe();
        // the encoders read the locked motors
        assert_eq!(obs.q_rad, q0);
        plant.actuate(&[0.0; NJ]).unwrap();
    }
    plant.observe();
    let d = plant.data();
    let mut checked = 0;
    for i in 0..NJ {
        let (a, v) = (plant.scene().qpos_adr[i], plant.scene().dof_adr[i]);
        assert!(d.qvel()[v].abs() < 1e-6, "joint {} still moving", i + 1);
        let g = d.qfrc_bias()[v]; // gravity torque at rest, N·m
        if g.abs() < 5.0 {
            continue;
        }
        let dq = d.qpos()[a] - q0[i];
        let want = -g / k[i];
        assert!(
            (dq - want).abs() < 0.01 * want.abs(),
            "joint {}: Δq = {dq:e} rad, τ/k = {want:e} rad (τ = {g:.2} N·m, k = {:e})",
            i + 1,
            k[i]
        );
        checked += 1;
    }
    assert!(
        checked >= 2,
        "gravity loads at least the shoulder and elbow"
    );
}

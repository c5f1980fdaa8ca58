//! The generic plant in the ring and free-space environments, on the planar
//! SCARA of `assets/scara/` (names from its `robot.toml`): steady states
//! checked against statics, the sensor's frame and sign against geometry.
//!
//! Both joints turn about vertical axes, so gravity does no work in the arm's
//! plane; the joints are damped (1.0 and 0.5 N·m·s/rad). Constant joint
//! torques τ = Jᵀ(q*)·F·u (u the outward radial direction at the wall point of
//! indentation F/k_e, q* the joints that put the tool there) balance the wall
//! exactly at q*: the wall's normal force is then F and the indentation F/k_e.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use implab_mujoco::Model;
use implab_sim::{
    Aft200Config, EnvKind, EnvSpec, Plant, RingSurface, Scene, SleepParams, SurfaceParams,
};
use nalgebra::{Matrix3, Rotation3, Vector3};

mod common;

/// The SCARA's joints.
const NJ: usize = 2;

/// The normal force the torques hold, N.
const F_N: f64 = 3.0;

/// Wall stiffness, N/m.
const K_N_M: f64 = 5000.0;

fn scara_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scara")
}

fn load() -> (Model, Scene, Scene) {
    let model = Model::from_xml(scara_dir().join("scene_wall.xml")).unwrap();
    let names = common::names_from(&scara_dir().join("robot.toml"));
    let ring = Scene::resolve(&model, &names, EnvKind::Ring).unwrap();
    let free = Scene::resolve(&model, &names, EnvKind::FreeSpace).unwrap();
    (model, ring, free)
}

/// The scenario's ring (centre, radius) at the tool height `z_m`, with more
/// wall damping than the scenario's so the contact settles within a second
/// (the steady state does not depend on it).
fn ring(z_m: f64) -> RingSurface {
    RingSurface {
        centre_m: Vector3::new(0.8, 0.0, z_m),
        radius_m: 0.3,
        half_height_m: 0.03,
        params: SurfaceParams {
            stiffness_n_m: K_N_M,
            damping_n_s_m: 200.0,
            friction: 0.2,
            slip_speed_m_s: 1e-3,
        },
    }
}

fn plant(model: &Model, scene: Scene, spec: EnvSpec) -> Plant<NJ> {
    let mut model = model.clone();
    scene.apply(&mut model, &spec).unwrap();
    Plant::new(Arc::new(model), scene, spec, 1e-3, Aft200Config::ideal()).unwrap()
}

/// Joints (elbow with q2 > 0, as the keyframe) that put the tool point at
/// world (x, y), from the model's link offsets.
fn ik(model: &Model, xy: [f64; 2]) -> [f64; NJ] {
    let l1 = Vector3::from(model.body_pos(model.body("link_2").unwrap()))
        .xy()
        .norm();
    let l2 = Vector3::from(model.body_pos(model.body("quill").unwrap()))
        .xy()
        .norm();
    let (x, y) = (xy[0], xy[1]);
    let c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    let q2 = c2.acos();
    let q1 = y.atan2(x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
    [q1, q2]
}

fn tcp(p: &Plant<NJ>) -> Vector3<f64> {
    Vector3::from(p.data().site_xpos(p.scene().tcp))
}

/// The outward radial direction at angle `phi` and the tool point `depth_m`
/// beyond the undeformed wall there.
fn wall_point(r: &RingSurface, phi: f64, depth_m: f64) -> (Vector3<f64>, Vector3<f64>) {
    let u = Vector3::new(phi.cos(), phi.sin(), 0.0);
    (u, r.centre_m + u * (r.radius_m + depth_m))
}

/// τ = Jᵀ·F·u at the current state, J the tool point's translational Jacobian (MuJoCo).
fn torques_pushing(p: &Plant<NJ>, f: Vector3<f64>) -> [f64; NJ] {
    let nv = p.data().model().nv();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    p.data().jac_site(p.scene().tcp, &mut jacp, &mut jacr);
    let adr = &p.scene().dof_adr;
    std::array::from_fn(|i| (0..3).map(|r| jacp[r * nv + adr[i]] * f[r]).sum())
}

/// The sensor frame's rotation from the joints alone: the quill turns by
/// q1 + q2 about z; the sensing site is turned by π about its x axis.
fn sensor_rotation(q: &[f64; NJ]) -> Matrix3<f64> {
    (Rotation3::from_axis_angle(&Vector3::z_axis(), q[0] + q[1])
        * Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
    .into_inner()
}

#[test]
fn constant_torques_hold_the_tool_against_the_ring_at_f_over_k() {
    let (model, scene, free) = load();
    // the tool height, from the keyframe's forward pass
    let z = tcp(&plant(&model, free, EnvSpec::FreeSpace)).z;
    let wall = ring(z);
    let mut p = plant(&model, scene, EnvSpec::Ring(wall));
    let phi = 1.2;
    let (u, target) = wall_point(&wall, phi, F_N / K_N_M);
    let q_star = ik(&model, [target.x, target.y]);
    p.set_robot_state(&q_star, &[0.0; NJ]);
    assert!((tcp(&p) - target).norm() < 1e-9, "IK: {}", tcp(&p) - target);
    let tau = torques_pushing(&p, u * F_N);
    // start at rest on the undeformed wall
    let (_, on_wall) = wall_point(&wall, phi, 0.0);
    let q0 = ik(&model, [on_wall.x, on_wall.y]);
    p.set_robot_state(&q0, &[0.0; NJ]);
    let mut obs = p.observe();
    for _ in 0..2000 {
        p.actuate(&tau).unwrap();
        obs = p.observe();
    }
    let truth = p.truth();
    let c = &truth.contact;
    let normal = c.surface_normal_n;
    eprintln!(
        "normal {normal} N, indentation {} m, reading {:?}",
        (truth.tcp_pos_m - wall.centre_m).xy().norm() - wall.radius_m,
        obs.ft.wrench.as_slice()
    );
    assert!(
        (normal - F_N).abs() < 0.01 * F_N,
        "normal force {normal} N, expected {F_N} N"
    );
    let d = truth.tcp_pos_m - wall.centre_m;
    let indentation = d.xy().norm() - wall.radius_m;
    let expected = F_N / K_N_M;
    assert!(
        (indentation - expected).abs() < 0.01 * expected,
        "indentation {indentation} m, expected {expected} m"
    );
    // the wall pushes the tool towards the axis; the tool hangs 0.2 m below the sensor
    let r_s = sensor_rotation(&obs.q_rad);
    let f_world = -u * F_N;
    let arm = Vector3::new(0.0, 0.0, -0.2);
    let f_expected = r_s.transpose() * f_world;
    let m_expected = r_s.transpose() * arm.cross(&f_world);
    let w = obs.ft.wrench;
    for k in 0..3 {
        assert!(
            (w[k] - f_expected[k]).abs() < 0.01 * F_N,
            "force axis {k}: read {} N, expected {} N",
            w[k],
            f_expected[k]
        );
        assert!(
            (w[3 + k] - m_expected[k]).abs() < 0.01 * F_N * 0.2,
            "moment axis {k}: read {} N·m, expected {} N·m",
            w[3 + k],
            m_expected[k]
        );
    }
    // the reading is in the sensor frame: its z axis points down, so the
    // in-plane force has no z component there and the moment is in-plane
    assert!(w[2].abs() < 1e-9 && w[5].abs() < 1e-9, "{w:?}");
    assert!((r_s - c.r_sensor).norm() < 1e-9);
}

#[test]
fn in_free_space_the_tool_meets_no_force_where_the_wall_would_be() {
    let (model, _, free) = load();
    let z = tcp(&plant(&model, free.clone(), EnvSpec::FreeSpace)).z;
    let wall = ring(z);
    let mut p = plant(&model, free, EnvSpec::FreeSpace);
    // nothing to sleep without dinnerware
    p.enable_sleep(SleepParams::default(), None).unwrap();
    assert!(p.sleep_stats().is_none());
    let (u, inside_wall) = wall_point(&wall, 1.2, F_N / K_N_M);
    let q = ik(&model, [inside_wall.x, inside_wall.y]);
    p.set_robot_state(&q, &[0.0; NJ]);
    let tau = torques_pushing(&p, u * F_N);
    for _ in 0..200 {
        let obs = p.observe();
        let c = p.truth().contact;
        assert_eq!(c.surface_normal_n, 0.0);
        assert_eq!(c.wrench_sensor, implab_sim::Wrench::zeros());
        assert_eq!(obs.ft.wrench, implab_sim::Wrench::zeros());
        p.actuate(&tau).unwrap();
    }
    // no wall: in 0.2 s the same torques carried the tool several times past
    // the indentation F/k_e at which the wall would have held it
    let past = (tcp(&p) - wall.centre_m).xy().norm() - wall.radius_m;
    assert!(past > 5.0 * F_N / K_N_M, "only {past} m past the wall");
}

#[test]
fn a_spec_of_another_environment_is_refused_naming_both() {
    let (model, ring_scene, _) = load();
    let mut m = model.clone();
    let err = ring_scene
        .apply(&mut m, &EnvSpec::FreeSpace)
        .unwrap_err()
        .to_string();
    assert!(err.contains("ring") && err.contains("free space"), "{err}");
    let err = Plant::<NJ>::new(
        Arc::new(model.clone()),
        ring_scene,
        EnvSpec::FreeSpace,
        1e-3,
        Aft200Config::ideal(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("ring") && err.contains("free space"), "{err}");
    // a table needs a pad, which the SCARA has not
    let names = common::names_from(&scara_dir().join("robot.toml"));
    let err = Scene::resolve(&model, &names, EnvKind::Table)
        .unwrap_err()
        .to_string();
    assert!(err.contains("tool_pad"), "{err}");
}

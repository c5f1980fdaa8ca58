//! Frames and signs of the emulated sensor on the real scene: a tool pressed
//! with a known force reads that force in the right axis and sign, turning the
//! tool turns the reading, and in physical mode a still tool reads its weight.

use std::path::Path;
use std::sync::Arc;

use approx::assert_relative_eq;
use implab_mujoco::Model;
use implab_sim::{
    Aft200Config, EnvKind, EnvSpec, Plant, Scene, SurfaceParams, TablePose, TableSpec, WrenchSource,
};
use nalgebra::{Matrix3, Rotation3, Vector3};

mod common;

/// The M1013's joints.
const NJ: usize = 6;

const HOME_TCP_Z_M: f64 = 0.30;

fn plant(table_z_m: f64, rpy: Vector3<f64>) -> (Plant<NJ>, TableSpec) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/scene_table.xml");
    let mut model = Model::from_xml(path).unwrap();
    let scene = Scene::resolve(&model, &common::m1013_names(), EnvKind::Table).unwrap();
    let table = TableSpec {
        table: TablePose {
            position_m: Vector3::new(0.75, 0.0, table_z_m),
            rpy_rad: rpy,
        },
        surface: SurfaceParams {
            stiffness_n_m: 1e5,
            damping_n_s_m: 0.0,
            ..SurfaceParams::default()
        },
    };
    let spec = EnvSpec::Table(table);
    scene.apply(&mut model, &spec).unwrap();
    let p = Plant::new(Arc::new(model), scene, spec, 1e-3, Aft200Config::default()).unwrap();
    (p, table)
}

fn home_q(p: &Plant<NJ>) -> [f64; NJ] {
    let m = p.data().model();
    let key = m.key_qpos(p.scene().home);
    std::array::from_fn(|i| key[p.scene().qpos_adr[i]])
}

#[test]
fn pressed_tool_reads_the_known_force_along_minus_sensor_z() {
    // the surface 1 mm above the pad face at home: every pad corner 1 mm deep
    let depth = 1e-3;
    let (mut p, spec) = plant(HOME_TCP_Z_M + depth, Vector3::zeros());
    let obs = p.observe();
    let expected = spec.surface.stiffness_n_m * depth; // 100 N
    let w = obs.ft.wrench;
    // the table pushes the tool up (world +z); the tool points down, so that is sensor −z
    assert_relative_eq!(w[2], -expected, max_relative = 1e-3);
    assert!(
        w[0].abs() < 1e-3 * expected && w[1].abs() < 1e-3 * expected,
        "{w}"
    );
    assert!(
        w.fixed_rows::<3>(3).norm() < 1e-3,
        "a centred push has no moment: {w}"
    );
    let truth = p.truth();
    assert_relative_eq!(
        truth.contact.surface_normal_n,
        expected,
        max_relative = 1e-3
    );
}

#[test]
fn turning_the_tool_about_its_axis_turns_the_reading() {
    // a tilted table pushes along its tilted normal: a lateral component in the sensor frame
    let (mut p, _) = plant(HOME_TCP_Z_M + 1e-3, Vector3::new(0.05, 0.0, 0.0));
    let q = home_q(&p);
    // the sensor holds its sample within one output period, so compare what it is fed
    p.set_robot_state(&q, &[0.0; NJ]);
    p.observe();
    let before = p.truth().contact.wrench_sensor;
    assert!(
        before[1].abs() > 0.5,
        "tilt gives a lateral force: {before}"
    );
    let mut turned = q;
    turned[5] += std::f64::consts::FRAC_PI_2;
    p.set_robot_state(&turned, &[0.0; NJ]);
    p.observe();
    let after = p.truth().contact.wrench_sensor;
    // the sensor frame turned by +90° about its z axis: readings turn by −90°
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let f_before: Vector3<f64> = before.fixed_rows::<3>(0).into_owned();
    let f_after: Vector3<f64> = after.fixed_rows::<3>(0).into_owned();
    assert_relative_eq!(
        f_after,
        r.transpose() * f_before,
        epsilon = 1e-6 * f_before.norm()
    );
    let m_before: Vector3<f64> = before.fixed_rows::<3>(3).into_owned();
    let m_after: Vector3<f64> = after.fixed_rows::<3>(3).into_owned();
    assert_relative_eq!(
        m_after,
        r.transpose() * m_before,
        epsilon = 1e-6 * (1.0 + m_before.norm())
    );
}

#[test]
fn physical_mode_reads_the_still_tool_weight() {
    let (mut p, _) = plant(0.10, Vector3::zeros());
    p.set_wrench_source(WrenchSource::Physical);
    // hold the arm still with the simulator's own gravity torques (ground truth is fine in a test)
    let mut obs = p.observe();
    for _ in 0..200 {
        let bias = p.data().qfrc_bias().to_vec();
        let tau: [f64; NJ] = std::array::from_fn(|i| bias[p.scene().dof_adr[i]]);
        p.actuate(&tau).unwrap();
        obs = p.observe();
    }
    let v = obs.qd_rad_s.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(v < 1e-6, "arm still: {v} rad/s");
    let m = p.data().model();
    let mass = m.body_subtreemass(p.scene().tool);
    let g = Vector3::from(m.gravity());
    let xmat = p.data().site_xmat(p.scene().ft_site);
    let r = Matrix3::from_row_slice(&xmat);
    let weight_in_sensor = r.transpose() * (g * mass);
    let f: Vector3<f64> = obs.ft.wrench.fixed_rows::<3>(0).into_owned();
    assert_relative_eq!(f, weight_in_sensor, epsilon = 1e-4);
    // the tool points down, so its weight pulls along sensor +z
    assert!(f.z > 4.0, "{f}");
}

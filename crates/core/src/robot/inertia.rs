//! Mass properties: every moving body the controller models, the MJCF's
//! against the URDF's, and the gravity torques of both.
//!
//! The controller's chain merges every URDF link fixed to the child link of a
//! joint into one body; MuJoCo keeps the bodies of the MJCF apart, but a body
//! without a joint moves with its parent. So body `i` of the comparison is,
//! in the URDF, joint `i`'s child link with the links fixed to it, and in the
//! MJCF, every body that joint `i` is the last joint to move (the body whose
//! last joint it is, with the bodies welded below it). Both are compared in
//! the base frame at several poses, where neither body frame matters.

use implab_control::{Chain, LinkInertial, NominalModel};
use implab_mujoco::{BodyId, Data, Model};
use implab_sim::Scene;
use nalgebra::Matrix3;

use super::kinematics::{base_pose, gravity, isometry, q_text, urdf_frames};
use super::{
    pose, random_poses, CheckLine, Subject, COM_TOL_M, GRAVITY_TOL_NM, GRAVITY_TOL_REL,
    INERTIA_TOL_KG_M2, INERTIA_TOL_REL, MASS_TOL_REL, POSES,
};

/// Poses of the body comparison (mass properties are rigid: a few suffice).
const INERTIA_POSES: usize = 10;

/// Which controller body each MJCF body belongs to: `Some(i)` for the body
/// joint `i` is the last robot joint to move, `None` for the fixed base, the
/// bodies outside the robot and those moved by a joint the controller does
/// not know.
fn groups(m: &Model, scene: &Scene) -> Vec<Option<usize>> {
    m.bodies()
        .map(|b| {
            if b.index() == 0 || !m.body_in_subtree(b, scene.base) {
                return None;
            }
            let mut at = b;
            loop {
                if at == scene.base {
                    return None;
                }
                let joints: Vec<_> = m.body_joints(at).collect();
                if !joints.is_empty() {
                    let idx: Option<Vec<usize>> = joints
                        .iter()
                        .map(|j| scene.joints.iter().position(|r| r == j))
                        .collect();
                    return idx.and_then(|v| v.into_iter().max());
                }
                at = m.body_parent(at);
            }
        })
        .collect()
}

/// The mass properties of one MJCF body in the robot's base frame, now.
fn mjcf_body(m: &Model, data: &Data, scene: &Scene, b: BodyId) -> LinkInertial {
    let (_, _, principal) = m.body_inertial(b);
    let frame = base_pose(data, scene).inverse() * isometry(data.xipos(b), data.ximat(b));
    LinkInertial {
        mass_kg: m.body_mass(b),
        com_m: nalgebra::Vector3::zeros(),
        inertia_kg_m2: Matrix3::from_diagonal(&principal.into()),
    }
    .transformed(&frame)
}

/// How far two bodies' mass properties are apart: relative mass, centre of
/// mass (m), inertia relative to the larger body's largest principal moment
/// (and absolute, kg·m²).
fn deviation(a: &LinkInertial, b: &LinkInertial) -> (f64, f64, f64, f64) {
    let m = a.mass_kg.max(b.mass_kg);
    let dm = if m > 0.0 {
        (a.mass_kg - b.mass_kg).abs() / m
    } else {
        0.0
    };
    let dc = if a.mass_kg > 0.0 && b.mass_kg > 0.0 {
        (a.com_m - b.com_m).norm()
    } else {
        0.0
    };
    let di = (a.inertia_kg_m2 - b.inertia_kg_m2).amax();
    let scale = a
        .inertia_kg_m2
        .symmetric_eigenvalues()
        .amax()
        .max(b.inertia_kg_m2.symmetric_eigenvalues().amax());
    (dm, dc, if scale > 0.0 { di / scale } else { 0.0 }, di)
}

/// `inertials` and `gravity`.
pub fn bodies_and_gravity<const N: usize>(
    s: &Subject<'_>,
    scene: &Scene,
    chain: &Chain<N>,
) -> Vec<CheckLine> {
    let mut data = match Data::new(s.model.clone()) {
        Ok(d) => d,
        Err(e) => return vec![CheckLine::fail("inertials", e.to_string())],
    };
    vec![
        bodies(s, scene, chain, &mut data),
        gravity_torques(s, scene, chain, &mut data),
    ]
}

/// `inertials`: body by body, in joint order.
fn bodies<const N: usize>(
    s: &Subject<'_>,
    scene: &Scene,
    chain: &Chain<N>,
    data: &mut Data,
) -> CheckLine {
    const CHECK: &str = "inertials";
    let m = &*s.model;
    let group = groups(m, scene);
    let mjcf_names = |i: usize| -> String {
        let v: Vec<String> = m
            .bodies()
            .filter(|b| group[b.index()] == Some(i))
            .filter_map(|b| m.body_name(b))
            .collect();
        if v.is_empty() {
            "no body".into()
        } else {
            format!("`{}`", v.join("` + `"))
        }
    };
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for q in random_poses(chain, INERTIA_POSES) {
        pose(data, scene, &q);
        let urdf = urdf_frames(chain, &q);
        for (i, (body_frame, _, _)) in urdf.iter().enumerate() {
            let parts: Vec<LinkInertial> = m
                .bodies()
                .filter(|b| group[b.index()] == Some(i))
                .map(|b| mjcf_body(m, data, scene, b))
                .collect();
            let mj = LinkInertial::merge(&parts);
            let ur = chain.inertials()[i].transformed(body_frame);
            let (dm, dc, di_rel, di) = deviation(&mj, &ur);
            worst = (worst.0.max(dm), worst.1.max(dc), worst.2.max(di_rel));
            let bad_i = di_rel > INERTIA_TOL_REL && di > INERTIA_TOL_KG_M2;
            if dm > MASS_TOL_REL || dc > COM_TOL_M || bad_i {
                let what = if dm > MASS_TOL_REL {
                    format!(
                        "mass {} kg in the MJCF, {} kg in the URDF ({:+.2} %)",
                        mj.mass_kg,
                        ur.mass_kg,
                        (mj.mass_kg / ur.mass_kg - 1.0) * 100.0
                    )
                } else if dc > COM_TOL_M {
                    format!("centres of mass {:.3} mm apart", dc * 1e3)
                } else {
                    format!(
                        "inertia tensors differ by {di:.3e} kg·m² ({:.2} % of the largest \
                         principal moment)",
                        di_rel * 100.0
                    )
                };
                return CheckLine::fail(
                    CHECK,
                    format!(
                        "the body that `{}` moves (URDF link `{}` with the links fixed to it; MJCF \
                         {}): {what}",
                        s.robot.joints[i],
                        chain.body_links()[i],
                        mjcf_names(i)
                    ),
                );
            }
        }
    }
    CheckLine::ok(
        CHECK,
        format!(
            "{N} bodies: worst mass {:.1e} (relative), centre of mass {:.1e} m, inertia \
             {:.1e} (relative) (tolerance {MASS_TOL_REL:.0e}, {COM_TOL_M:.0e} m, \
             {INERTIA_TOL_REL:.0e})",
            worst.0, worst.1, worst.2
        ),
    )
}

/// `gravity`: the controller's gravity torques (URDF, the MJCF's gravity)
/// against MuJoCo's bias forces at rest, over [`POSES`] random poses.
fn gravity_torques<const N: usize>(
    s: &Subject<'_>,
    scene: &Scene,
    chain: &Chain<N>,
    data: &mut Data,
) -> CheckLine {
    const CHECK: &str = "gravity";
    let nominal = NominalModel::from_chain(chain).with_gravity(gravity(&s.model));
    let poses = random_poses(chain, POSES);
    let (mut worst, mut g_max, mut at) = (0.0f64, 0.0f64, (0usize, 0usize, 0.0, 0.0));
    for (k, q) in poses.iter().enumerate() {
        pose(data, scene, q);
        data.forward();
        let g = nominal.gravity(q);
        for i in 0..N {
            let mj = data.qfrc_bias()[scene.dof_adr[i]];
            g_max = g_max.max(g[i].abs()).max(mj.abs());
            let d = (mj - g[i]).abs();
            if d > worst {
                worst = d;
                at = (k, i, mj, g[i]);
            }
        }
    }
    let tol = GRAVITY_TOL_REL * g_max + GRAVITY_TOL_NM;
    let (k, i, mj, ur) = at;
    CheckLine::judged(
        CHECK,
        worst <= tol,
        if worst <= tol {
            format!(
                "worst {worst:.1e} N·m of torques up to {g_max:.1} N·m over {POSES} poses \
                 (tolerance {tol:.1e} N·m)"
            )
        } else {
            format!(
                "`{}`: {mj:.4} N·m in the MJCF, {ur:.4} N·m in the URDF at q = {} rad \
                 (worst of {POSES} poses; torques up to {g_max:.1} N·m, tolerance {tol:.1e} N·m)",
                s.robot.joints[i],
                q_text(&poses[k])
            )
        },
    )
}

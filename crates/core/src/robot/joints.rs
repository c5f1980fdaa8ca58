//! Joints: the MJCF's joints from the base to the tool point, their types,
//! axes and limits against the URDF's.

use implab_control::{Chain, JointKind};
use implab_mujoco::{Data, JointType};
use implab_sim::Scene;
use nalgebra::{SVector, Vector3};

use super::kinematics::{base_pose, urdf_frames};
use super::{pose, CheckLine, Subject, LIMIT_TOL, POS_TOL_M, ROT_TOL_RAD};

/// The MJCF's joints on the path from the base body down to the tool point's
/// body, base first (every joint of every body on it).
fn mjcf_path_joints(s: &Subject<'_>, scene: &Scene) -> Vec<String> {
    let m = &*s.model;
    let mut bodies = Vec::new();
    let mut b = m.site_body(scene.tcp);
    while b != scene.base && b.index() != 0 {
        bodies.push(b);
        b = m.body_parent(b);
    }
    bodies
        .iter()
        .rev()
        .flat_map(|&b| m.body_joints(b).filter_map(|j| m.joint_name(j)))
        .collect()
}

/// `joint order`: the MJCF's joints from the base to the tool point are
/// exactly `robot.joints`, in order (no joint the controller does not know).
pub fn order(s: &Subject<'_>, scene: &Scene) -> CheckLine {
    let path = mjcf_path_joints(s, scene);
    let ok = path == s.robot.joints;
    CheckLine::judged(
        "joint order",
        ok,
        if ok {
            format!(
                "the MJCF's and the URDF's joints from `{}` to `{}`: {}",
                s.robot.base,
                s.robot.tool_point,
                path.join(", ")
            )
        } else {
            format!(
                "{}: the joints from `{}` to `{}` are [{}], `robot.joints` (and the URDF) \
                 [{}]: every joint the arm moves is the controller's, base to tool, in order",
                s.mjcf_name(),
                s.robot.base,
                s.robot.tool_point,
                path.join(", "),
                s.robot.joints.join(", ")
            )
        },
    )
}

/// `joint types`: hinge ↔ revolute or continuous, slide ↔ prismatic.
pub fn types<const N: usize>(s: &Subject<'_>, scene: &Scene, chain: &Chain<N>) -> CheckLine {
    let m = &*s.model;
    for (i, (&j, cj)) in scene.joints.iter().zip(chain.joints()).enumerate() {
        let mj = m.jnt_type(j);
        let fits = matches!(
            (mj, cj.kind),
            (JointType::Hinge, JointKind::Revolute) | (JointType::Slide, JointKind::Prismatic)
        );
        if !fits {
            let urdf = match cj.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            };
            return CheckLine::fail(
                "joint types",
                format!(
                    "`{}`: a `{mj}` joint in {}, `{urdf}` in {} (hinge ↔ revolute or \
                     continuous, slide ↔ prismatic)",
                    s.robot.joints[i],
                    s.mjcf_name(),
                    s.urdf_name()
                ),
            );
        }
    }
    CheckLine::ok(
        "joint types",
        format!("{N} joints, each a hinge ↔ revolute or a slide ↔ prismatic"),
    )
}

/// `joint axes`: every joint's axis direction and (for a hinge) the line it
/// turns about, in the base frame at the zero pose, MJCF against URDF.
pub fn axes<const N: usize>(s: &Subject<'_>, scene: &Scene, chain: &Chain<N>) -> CheckLine {
    let mut data = match Data::new(s.model.clone()) {
        Ok(d) => d,
        Err(e) => return CheckLine::fail("joint axes", e.to_string()),
    };
    let zero = SVector::<f64, N>::zeros();
    pose(&mut data, scene, &zero);
    let base_inv = base_pose(&data, scene).inverse();
    let urdf = urdf_frames(chain, &zero);
    let (mut worst_dir, mut worst_line) = (0.0f64, 0.0f64);
    for (i, (&j, (_, axis_u, at_u))) in scene.joints.iter().zip(&urdf).enumerate() {
        let axis_m = base_inv.rotation * Vector3::from(data.xaxis(j));
        let at_m = base_inv.transform_point(&data.xanchor(j).into()).coords;
        let dir = axis_m.cross(axis_u).norm().atan2(axis_m.dot(axis_u));
        // a hinge turns about a line: the MJCF's anchor off the URDF's line
        let line = if chain.joints()[i].kind == JointKind::Revolute {
            (at_m - at_u).cross(axis_u).norm()
        } else {
            0.0
        };
        worst_dir = worst_dir.max(dir);
        worst_line = worst_line.max(line);
        if dir > ROT_TOL_RAD || line > POS_TOL_M {
            let v = |a: &Vector3<f64>| format!("({:.4}, {:.4}, {:.4})", a.x, a.y, a.z);
            let agree = if i == 0 {
                String::new()
            } else {
                format!(
                    "; {} agree: what lies between `{}` and `{}` differs",
                    s.robot.joints[..i].join(", "),
                    s.robot.joints[i - 1],
                    s.robot.joints[i]
                )
            };
            return CheckLine::fail(
                "joint axes",
                format!(
                    "`{}` (base frame, zero pose): axis {} in {}, {} in {} ({:.4} rad apart{}), \
                     its line {:.3} mm from the URDF's{agree}",
                    s.robot.joints[i],
                    v(&axis_m),
                    s.mjcf_name(),
                    v(axis_u),
                    s.urdf_name(),
                    dir,
                    if dir > 3.0 { ": flipped" } else { "" },
                    line * 1e3
                ),
            );
        }
    }
    CheckLine::ok(
        "joint axes",
        format!(
            "{N} axes: worst {worst_dir:.1e} rad apart, lines {worst_line:.1e} m apart \
             (tolerance {ROT_TOL_RAD:.0e} rad, {POS_TOL_M:.0e} m)"
        ),
    )
}

/// A limit for a message.
fn range_text(r: Option<(f64, f64)>) -> String {
    match r {
        Some((lo, hi)) => format!("[{lo}, {hi}]"),
        None => "none".into(),
    }
}

/// `joint limits`: the MJCF's `range` against the URDF's `<limit>` (a
/// continuous URDF joint against an unlimited MJCF joint).
pub fn limits<const N: usize>(s: &Subject<'_>, scene: &Scene, chain: &Chain<N>) -> CheckLine {
    let m = &*s.model;
    let mut worst = 0.0f64;
    for (i, (&j, l)) in scene.joints.iter().zip(chain.joint_limits()).enumerate() {
        let urdf = (l.lower.is_finite() || l.upper.is_finite()).then_some((l.lower, l.upper));
        let mj = m.jnt_range(j);
        let d = match (mj, urdf) {
            (None, None) => 0.0,
            (Some(a), Some(b)) => (a.0 - b.0).abs().max((a.1 - b.1).abs()),
            _ => f64::INFINITY,
        };
        worst = worst.max(d);
        if d > LIMIT_TOL {
            return CheckLine::fail(
                "joint limits",
                format!(
                    "`{}`: range {} in {}, limits {} in {}",
                    s.robot.joints[i],
                    range_text(mj),
                    s.mjcf_name(),
                    range_text(urdf),
                    s.urdf_name()
                ),
            );
        }
    }
    CheckLine::ok(
        "joint limits",
        format!("{N} joints: worst {worst:.1e} apart (tolerance {LIMIT_TOL:.0e} rad or m)"),
    )
}

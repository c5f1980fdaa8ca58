//! Kinematics: the base frame, and the flange, the sensing frame and the tool
//! point of both models over random poses within the joint limits.

use implab_control::Chain;
use implab_mujoco::{Data, Model};
use implab_sim::Scene;
use nalgebra::{Isometry3, Matrix3, Rotation3, SVector, Translation3, UnitQuaternion, Vector3};

use super::{pose, random_poses, Chains, CheckLine, Subject, POSES, POS_TOL_M, ROT_TOL_RAD};

/// A pose from MuJoCo's position and row-major rotation matrix.
pub(crate) fn isometry(p: [f64; 3], r: [f64; 9]) -> Isometry3<f64> {
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(&r));
    Isometry3::from_parts(
        Translation3::from(Vector3::from(p)),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// The pose of the MJCF's base body in the world.
pub(crate) fn base_pose(data: &Data, scene: &Scene) -> Isometry3<f64> {
    isometry(data.xpos(scene.base), data.xmat(scene.base))
}

/// The URDF chain's body frames, joint axes and joint origins at `q`, base
/// frame: per joint, the pose of its body, its unit axis and a point on it.
pub(crate) fn urdf_frames<const N: usize>(
    chain: &Chain<N>,
    q: &SVector<f64, N>,
) -> Vec<(Isometry3<f64>, Vector3<f64>, Vector3<f64>)> {
    let mut t = Isometry3::identity();
    let mut out = Vec::with_capacity(N);
    for (j, &qi) in chain.joints().iter().zip(q.iter()) {
        t *= j.origin;
        let axis = t.rotation * j.axis.into_inner();
        let at = t.translation.vector;
        t = j.apply_motion(&t, qi);
        out.push((t, axis, at));
    }
    out
}

/// The angle between two orientations, rad.
pub(crate) fn angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b)
}

/// A vector for a message, mm.
fn mm(v: &Vector3<f64>) -> String {
    format!("({:.2}, {:.2}, {:.2}) mm", v.x * 1e3, v.y * 1e3, v.z * 1e3)
}

/// Joint positions for a message, rad.
pub(crate) fn q_text<const N: usize>(q: &SVector<f64, N>) -> String {
    let v: Vec<String> = q.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", v.join(", "))
}

/// `base frame`, then `fk flange`, `fk sensor` and `fk tool point`: each
/// frame of the MJCF (in its base body's frame) against the URDF's at
/// [`POSES`] random poses.
pub fn frames<const N: usize>(
    s: &Subject<'_>,
    scene: &Scene,
    chains: &Chains<N>,
) -> Vec<CheckLine> {
    let (m, r) = (&*s.model, s.robot);
    let mut data = match Data::new(s.model.clone()) {
        Ok(d) => d,
        Err(e) => return vec![CheckLine::fail("base frame", e.to_string())],
    };
    pose(&mut data, scene, &SVector::<f64, N>::zeros());
    let base = base_pose(&data, scene);
    let (dp, dr) = (base.translation.vector.norm(), base.rotation.angle());
    let mut lines = vec![CheckLine::judged(
        "base frame",
        dp <= POS_TOL_M && dr <= ROT_TOL_RAD,
        if dp <= POS_TOL_M && dr <= ROT_TOL_RAD {
            format!(
                "the base body `{}` is at the world origin, axes the world's ({dp:.1e} m, \
                 {dr:.1e} rad)",
                r.base
            )
        } else {
            format!(
                "the base body `{}` is at {} in the world, turned by {dr:.4} rad: implab \
                 takes the robot's base frame as the world frame (the table, the plan and the \
                 metrics are in it); put the base at the world origin and move the environment",
                r.base,
                mm(&base.translation.vector)
            )
        },
    )];
    // the frames: (check, what, the MJCF's frame at the current state, chain)
    type Frame<'a, const N: usize> = (
        &'static str,
        String,
        Box<dyn Fn(&Data) -> Isometry3<f64> + 'a>,
        &'a Chain<N>,
    );
    let (Ok(flange), Ok(ft), Ok(tcp)) = (
        m.body(&r.flange),
        m.site(&r.sensor_site),
        m.site(&r.tool_point),
    ) else {
        return lines;
    };
    let frames: [Frame<'_, N>; 3] = [
        (
            "fk flange",
            format!("flange (MJCF body, URDF link `{}`)", r.flange),
            Box::new(move |d: &Data| isometry(d.xpos(flange), d.xmat(flange))),
            &chains.flange,
        ),
        (
            "fk sensor",
            format!("sensing frame `{}`", r.sensor_site),
            Box::new(move |d: &Data| isometry(d.site_xpos(ft), d.site_xmat(ft))),
            &chains.sensor,
        ),
        (
            "fk tool point",
            format!("tool point `{}`", r.tool_point),
            Box::new(move |d: &Data| isometry(d.site_xpos(tcp), d.site_xmat(tcp))),
            &chains.tool,
        ),
    ];
    let poses = random_poses(&chains.tool, POSES);
    let mut worst = [(0.0f64, 0.0f64, 0usize); 3];
    for (k, q) in poses.iter().enumerate() {
        pose(&mut data, scene, q);
        let base_inv = base_pose(&data, scene).inverse();
        for (w, (_, _, mj, chain)) in worst.iter_mut().zip(&frames) {
            let (a, b) = (base_inv * mj(&data), chain.fk(q));
            let dp = (a.translation.vector - b.translation.vector).norm();
            let dr = angle(&a.rotation, &b.rotation);
            if dp / POS_TOL_M + dr / ROT_TOL_RAD > w.0 / POS_TOL_M + w.1 / ROT_TOL_RAD {
                *w = (dp, dr, k);
            }
        }
    }
    for ((check, what, _, _), (dp, dr, k)) in frames.iter().zip(worst) {
        let ok = dp <= POS_TOL_M && dr <= ROT_TOL_RAD;
        lines.push(CheckLine::judged(
            check,
            ok,
            if ok {
                format!(
                    "{what}: worst {dp:.1e} m, {dr:.1e} rad over {POSES} poses \
                     (tolerance {POS_TOL_M:.0e} m, {ROT_TOL_RAD:.0e} rad)"
                )
            } else {
                format!(
                    "{what}: the MJCF's and the URDF's differ by up to {:.3} mm and {:.4} rad \
                     (at q = {} rad; tolerance {POS_TOL_M:.0e} m, {ROT_TOL_RAD:.0e} rad)",
                    dp * 1e3,
                    dr,
                    q_text(&poses[k])
                )
            },
        ));
    }
    lines
}

/// The model gravity, for the controller's model.
pub(crate) fn gravity(m: &Model) -> Vector3<f64> {
    Vector3::from(m.gravity())
}

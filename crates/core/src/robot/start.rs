//! The start: the start pose within both files' limits, every task axis
//! movable there, and (for a scenario) every planned pose within reach.

use implab_control::{Chain, TaskRow, TaskRows};
use implab_scenario::Scenario;
use implab_sim::Scene;
use nalgebra::{DMatrix, SMatrix, SVector};

use super::kinematics::q_text;
use super::{CheckLine, Subject, COND_MAX};

pub use crate::run::plan::AXIS_NAMES;

/// The name of a task row: its axis, or the posture of its joint.
fn row_name(row: &TaskRow, joints: &[String]) -> String {
    match *row {
        TaskRow::Cartesian(k) => AXIS_NAMES[k].to_string(),
        TaskRow::Posture { joint, .. } => format!("the posture of `{}`", joints[joint]),
    }
}

/// The task rows the arm cannot move at joint positions `q`: `None` if the
/// task Jacobian's condition number is within [`COND_MAX`], else the
/// condition number and the rows of its weakest direction (those with at
/// least a third of its largest component).
pub fn stuck_rows<const N: usize>(
    chain: &Chain<N>,
    rows: &TaskRows<N>,
    q: &SVector<f64, N>,
    joints: &[String],
) -> (f64, Option<Vec<String>>) {
    let j: SMatrix<f64, N, N> = rows.jacobian(&chain.jacobian(q));
    let svd = DMatrix::from_column_slice(N, N, j.as_slice()).svd(true, false);
    let sv = &svd.singular_values;
    let (mut k_min, mut s_min, mut s_max) = (0, f64::INFINITY, 0.0f64);
    for (k, &s) in sv.iter().enumerate() {
        s_max = s_max.max(s);
        if s < s_min {
            (k_min, s_min) = (k, s);
        }
    }
    let cond = if s_min > 0.0 {
        s_max / s_min
    } else {
        f64::INFINITY
    };
    if cond <= COND_MAX {
        return (cond, None);
    }
    let Some(u) = svd.u.as_ref() else {
        return (cond, Some(vec!["?".into()]));
    };
    let dir = u.column(k_min);
    let big = dir.amax();
    let names = rows
        .rows()
        .iter()
        .enumerate()
        .filter(|&(r, _)| dir[r].abs() >= big / 3.0)
        .map(|(_, row)| row_name(row, joints))
        .collect();
    (cond, Some(names))
}

/// The start joint positions of a robot: `robot.start_q_rad`, else the
/// keyframe's.
fn start_q<const N: usize>(s: &Subject<'_>, scene: &Scene) -> (SVector<f64, N>, String) {
    match &s.robot.start_q_rad {
        Some(q) if q.len() == N => (SVector::from_column_slice(q), "`robot.start_q_rad`".into()),
        _ => {
            let key = s.model.key_qpos(scene.home);
            (
                SVector::from_fn(|i, _| key[scene.qpos_adr[i]]),
                format!("keyframe `{}`", s.robot.keyframe),
            )
        }
    }
}

/// `start pose`: within the MJCF's ranges and the URDF's limits, and every
/// task row movable there (the task Jacobian's condition number within
/// [`COND_MAX`]).
pub fn start_pose<const N: usize>(s: &Subject<'_>, scene: &Scene, chain: &Chain<N>) -> CheckLine {
    const CHECK: &str = "start pose";
    let (q, from) = start_q::<N>(s, scene);
    let m = &*s.model;
    for (i, (&j, l)) in scene.joints.iter().zip(chain.joint_limits()).enumerate() {
        let name = &s.robot.joints[i];
        // the key that sets this joint's start
        let from = match &s.robot.start_q_rad {
            Some(q) if q.len() == N => format!("`robot.start_q_rad[{i}]`"),
            _ => from.clone(),
        };
        if let Some((lo, hi)) = m.jnt_range(j) {
            if !(lo..=hi).contains(&q[i]) {
                return CheckLine::fail(
                    CHECK,
                    format!(
                        "{from}: `{name}` at {} rad is outside its MJCF range [{lo}, {hi}]",
                        q[i]
                    ),
                );
            }
        }
        if !(l.lower..=l.upper).contains(&q[i]) {
            return CheckLine::fail(
                CHECK,
                format!(
                    "{from}: `{name}` at {} rad is outside its URDF limits [{}, {}]",
                    q[i], l.lower, l.upper
                ),
            );
        }
    }
    let q_arr: [f64; N] = q.into();
    let rows = s.robot.task_rows::<N>(&q_arr);
    let axes: Vec<String> = rows
        .rows()
        .iter()
        .map(|r| row_name(r, &s.robot.joints))
        .collect();
    match stuck_rows(chain, &rows, &q, &s.robot.joints) {
        (cond, None) => CheckLine::ok(
            CHECK,
            format!(
                "{from}: q = {} rad within both files' limits; the task ({}) movable there \
                 (condition {cond:.1} ≤ {COND_MAX:.0e})",
                q_text(&q),
                axes.join(", ")
            ),
        ),
        (cond, Some(stuck)) => CheckLine::fail(
            CHECK,
            format!(
                "{from}: at q = {} rad the arm cannot move its tool along or about {} (the \
                 task Jacobian of {} has condition {cond:.2e} > {COND_MAX:.0e}): a task axis \
                 this arm has no joint for (`robot.task_axes`), a joint axis wrong in both \
                 files, or a singular start pose",
                q_text(&q),
                stuck.join(", "),
                axes.join(", ")
            ),
        ),
    }
}

/// `task reach`: every pose a scenario's plan goes through within the arm's
/// reach from its start, as the run checks it before its first tick.
#[must_use]
pub fn task_reach(sc: &Scenario) -> CheckLine {
    let n = sc.raw.robot.n_joints();
    let r = match n {
        2 => reach::<2>(sc),
        3 => reach::<3>(sc),
        4 => reach::<4>(sc),
        5 => reach::<5>(sc),
        6 => reach::<6>(sc),
        7 => reach::<7>(sc),
        _ => Err(format!("{n} joints: implab drives 2 to 7")),
    };
    match r {
        Ok(k) => CheckLine::ok(
            "task reach",
            format!(
                "{k} planned poses of the `{}` task within reach",
                sc.raw.task.key()
            ),
        ),
        Err(e) => CheckLine::fail("task reach", e),
    }
}

/// The reach of an `N`-joint arm's plan; the number of poses checked.
fn reach<const N: usize>(sc: &Scenario) -> Result<usize, String> {
    let rb = &sc.raw.robot;
    let chain = Chain::<N>::from_urdf_file(&sc.urdf_path, &rb.base, &rb.tool_point)
        .map_err(|e| e.to_string())?;
    let model = implab_mujoco::Model::from_xml(&sc.scene_path).map_err(|e| e.to_string())?;
    let key = model.key(&rb.keyframe).map_err(|e| e.to_string())?;
    let q0: [f64; N] = match &rb.start_q_rad {
        Some(q) => q
            .as_slice()
            .try_into()
            .map_err(|_| "start_q_rad".to_string())?,
        None => {
            let qpos = model.key_qpos(key);
            let mut q = [0.0; N];
            for (qi, name) in q.iter_mut().zip(&rb.joints) {
                let j = model.joint(name).map_err(|e| e.to_string())?;
                *qi = qpos[model.jnt_qposadr(j)];
            }
            q
        }
    };
    let rows = rb.task_rows::<N>(&q0);
    let mut q = SVector::from(q0);
    if let Some(start) =
        crate::run::plan::circle_start(sc, &chain, rows, &q).map_err(|e| e.to_string())?
    {
        q = SVector::from(start);
    }
    let plan = crate::run::plan::plan_of(sc, chain.fk(&q)).map_err(|e| e.to_string())?;
    crate::run::plan::check_reach(sc, &chain, rows, &q, &plan).map_err(|e| e.to_string())?;
    Ok(plan.checkpoints().len())
}

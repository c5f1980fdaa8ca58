//! A Python inner or outer loop in an implab run: implab-core's
//! [`InnerLoopFactory`] and [`OuterLoopFactory`] over a Python object with
//! an `update(tick)` method (and, optionally, `start(n_joints, period_s)`,
//! called once before the first tick).
//!
//! Every tick takes the GIL for the one call, hands the loop an
//! [`InnerTick`] or [`OuterTick`] (what a real controller has: encoders, its
//! own kinematics, the measured wrench, the reference) and reads its answer
//! back. A Python exception stops the run: the loop answers NaN, the plant
//! diverges at that tick, and `implab.run` raises the exception.

use std::sync::{Arc, Mutex};

use implab_control::{
    CartesianState, Chain, InnerLoop, InnerOutput, JointMeasurement, NominalModel, OuterInput,
    OuterLoop, TaskRows, TaskTarget, TipKinematics,
};
use implab_core::run::{ControllerContext, InnerLoopFactory, OuterLoopFactory, RunError};
use nalgebra::{Isometry3, Quaternion, SVector, Translation3, UnitQuaternion, Vector6};
use pyo3::intern;
use pyo3::prelude::*;

/// The first Python exception of a run's loops, raised when the run returns.
#[derive(Clone, Default)]
pub(crate) struct Failure(Arc<Mutex<Option<PyErr>>>);

impl Failure {
    fn set(&self, e: PyErr) {
        if let Ok(mut slot) = self.0.lock() {
            slot.get_or_insert(e);
        }
    }

    fn failed(&self) -> bool {
        self.0.lock().map_or(true, |s| s.is_some())
    }

    pub(crate) fn take(&self) -> Option<PyErr> {
        self.0.lock().ok().and_then(|mut s| s.take())
    }
}

/// What a Python inner loop gets every tick (base frame, SI units).
#[pyclass(frozen, get_all, module = "implab._native")]
pub struct InnerTick {
    /// Joint positions from the encoders, rad.
    q_rad: Vec<f64>,
    /// Joint velocities from the encoders, rad/s.
    qd_rad_s: Vec<f64>,
    /// Tool-point position by forward kinematics of the encoders, m.
    position_m: Vec<f64>,
    /// Tool orientation by forward kinematics, quaternion (w, x, y, z).
    quat_wxyz: Vec<f64>,
    /// Geometric Jacobian at the tool point, 6 rows (v; ω) of N.
    jacobian: Vec<Vec<f64>>,
    /// The task Jacobian, N rows (the task rows) of N.
    task_jacobian: Vec<Vec<f64>>,
    /// Task error x_r − x on the task rows, m and rad.
    e: Vec<f64>,
    /// Reference position x_r, m.
    x_r_m: Vec<f64>,
    /// Reference orientation, quaternion (w, x, y, z).
    x_r_quat_wxyz: Vec<f64>,
    /// Reference velocity on the task rows, m/s and rad/s.
    v_r: Vec<f64>,
    /// Reference acceleration on the task rows, m/s² and rad/s².
    a_r: Vec<f64>,
    /// Measured interaction wrench [force N; moment N·m] the robot exerts.
    f_int: Vec<f64>,
    /// Gravity torque of the URDF's model at q, N·m.
    gravity_nm: Vec<f64>,
}

/// What a Python outer loop gets every tick (base frame, SI units).
#[pyclass(frozen, get_all, module = "implab._native")]
pub struct OuterTick {
    /// Desired position x_d, m.
    desired_position_m: Vec<f64>,
    /// Desired orientation, quaternion (w, x, y, z).
    desired_quat_wxyz: Vec<f64>,
    /// Desired twist [v m/s; ω rad/s].
    desired_twist: Vec<f64>,
    /// Desired acceleration [a m/s²; α rad/s²].
    desired_accel: Vec<f64>,
    /// Task frame rotation, 3 rows of 3 (columns: task axes; z the contact normal).
    task_frame: Vec<Vec<f64>>,
    /// Measured tool position (forward kinematics of the encoders), m.
    position_m: Vec<f64>,
    /// Measured tool orientation, quaternion (w, x, y, z).
    quat_wxyz: Vec<f64>,
    /// Measured interaction wrench [force N; moment N·m] the robot exerts.
    f_int: Vec<f64>,
    /// Desired normal force, N (pressing positive; 0 where none is asked).
    f_des_n: f64,
}

fn quat(q: &UnitQuaternion<f64>) -> Vec<f64> {
    vec![q.w, q.i, q.j, q.k]
}

/// Calls `start(n_joints, period_s)` where the object has it.
fn start(obj: &Py<PyAny>, n: usize, period_s: f64) -> Result<(), RunError> {
    Python::attach(|py| {
        let o = obj.bind(py);
        if o.hasattr(intern!(py, "start"))? {
            o.call_method1(intern!(py, "start"), (n, period_s))?;
        }
        Ok::<_, PyErr>(())
    })
    .map_err(|e| RunError::user(e.to_string()))
}

/// The name a Python loop goes by in a run's outputs (`controller.inner`,
/// `inner_loop` in the metrics).
const LOOP_NAME: &str = "python";

/// Builds a run's inner loop from a Python object.
pub(crate) struct PyInner {
    obj: Py<PyAny>,
    failure: Failure,
}

impl PyInner {
    pub(crate) fn new(obj: Py<PyAny>, failure: Failure) -> Self {
        PyInner { obj, failure }
    }
}

impl InnerLoopFactory for PyInner {
    fn name(&self) -> &str {
        LOOP_NAME
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        start(&self.obj, N, ctx.period_s)?;
        let obj = Python::attach(|py| self.obj.clone_ref(py));
        Ok(Box::new(PyInnerLoop {
            obj,
            rows: ctx.task_rows,
            model: NominalModel::from_chain(ctx.chain),
            failure: self.failure.clone(),
        }))
    }
}

struct PyInnerLoop<const N: usize> {
    obj: Py<PyAny>,
    rows: TaskRows<N>,
    model: NominalModel<N>,
    failure: Failure,
}

fn matrix<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|r| (0..C).map(|c| m[(r, c)]).collect())
        .collect()
}

impl<const N: usize> InnerLoop<N> for PyInnerLoop<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        self.update_with_tip(
            chain,
            meas,
            &chain.tip_kinematics(&meas.q_rad),
            target,
            f_int_base,
        )
    }

    // the run's own pass of the chain (the same figures as `fk` and `jacobian`)
    fn update_with_tip(
        &mut self,
        _chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let q = meas.q_rad;
        let (x, j6) = (tip.pose, tip.jacobian);
        let e = self.rows.error(&target.x_r, &x, &q);
        let nan = InnerOutput {
            tau_nm: SVector::repeat(f64::NAN),
            e,
        };
        if self.failure.failed() {
            return nan;
        }
        let tick = InnerTick {
            q_rad: q.iter().copied().collect(),
            qd_rad_s: meas.qd_rad_s.iter().copied().collect(),
            position_m: x.translation.vector.iter().copied().collect(),
            quat_wxyz: quat(&x.rotation),
            jacobian: matrix(&j6),
            task_jacobian: matrix(&self.rows.jacobian(&j6)),
            e: e.iter().copied().collect(),
            x_r_m: target.x_r.translation.vector.iter().copied().collect(),
            x_r_quat_wxyz: quat(&target.x_r.rotation),
            v_r: target.v_r.iter().copied().collect(),
            a_r: target.a_r.iter().copied().collect(),
            f_int: f_int_base.iter().copied().collect(),
            gravity_nm: self.model.gravity(&q).iter().copied().collect(),
        };
        let answer = Python::attach(|py| -> PyResult<Vec<f64>> {
            let tau = self
                .obj
                .bind(py)
                .call_method1(intern!(py, "update"), (tick,))?;
            tau.extract()
        });
        match answer {
            Ok(tau) if tau.len() == N => InnerOutput {
                tau_nm: SVector::from_column_slice(&tau),
                e,
            },
            Ok(tau) => {
                self.failure
                    .set(pyo3::exceptions::PyValueError::new_err(format!(
                        "the inner loop's update returned {} torques for a robot of {N} joints",
                        tau.len()
                    )));
                nan
            }
            Err(err) => {
                self.failure.set(err);
                nan
            }
        }
    }

    fn reset(&mut self) {}

    fn name(&self) -> &'static str {
        "python"
    }
}

/// Builds a run's outer loop from a Python object.
pub(crate) struct PyOuter {
    obj: Py<PyAny>,
    failure: Failure,
}

impl PyOuter {
    pub(crate) fn new(obj: Py<PyAny>, failure: Failure) -> Self {
        PyOuter { obj, failure }
    }
}

impl OuterLoopFactory for PyOuter {
    fn name(&self) -> &str {
        LOOP_NAME
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError> {
        start(&self.obj, N, ctx.period_s)?;
        let obj = Python::attach(|py| self.obj.clone_ref(py));
        Ok(Box::new(PyOuterLoop {
            obj,
            failure: self.failure.clone(),
        }))
    }
}

struct PyOuterLoop {
    obj: Py<PyAny>,
    failure: Failure,
}

/// The reference an outer loop returned: `(position, quat_wxyz)` or
/// `(position, quat_wxyz, twist, accel)`.
fn reference(v: &Bound<'_, PyAny>) -> PyResult<CartesianState> {
    let parts: Vec<Vec<f64>> = v.extract()?;
    let bad = || {
        pyo3::exceptions::PyValueError::new_err(
            "the outer loop's update returns (position[3], quat_wxyz[4]) \
             or (position[3], quat_wxyz[4], twist[6], accel[6])",
        )
    };
    let sized = |k: usize, n: usize| parts.get(k).filter(|p| p.len() == n);
    let (p, q) = match (sized(0, 3), sized(1, 4)) {
        (Some(p), Some(q)) if parts.len() == 2 || parts.len() == 4 => (p, q),
        _ => return Err(bad()),
    };
    let six = |k: usize| -> PyResult<Vector6<f64>> {
        match parts.get(k) {
            None => Ok(Vector6::zeros()),
            Some(v) if v.len() == 6 => Ok(Vector6::from_column_slice(v)),
            Some(_) => Err(bad()),
        }
    };
    Ok(CartesianState {
        pose: Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        ),
        twist: six(2)?,
        accel: six(3)?,
    })
}

impl OuterLoop for PyOuterLoop {
    fn update(&mut self, input: &OuterInput) -> CartesianState {
        let mut nan = input.desired;
        nan.pose.translation.vector.fill(f64::NAN);
        if self.failure.failed() {
            return nan;
        }
        let d = &input.desired;
        let tick = OuterTick {
            desired_position_m: d.pose.translation.vector.iter().copied().collect(),
            desired_quat_wxyz: quat(&d.pose.rotation),
            desired_twist: d.twist.iter().copied().collect(),
            desired_accel: d.accel.iter().copied().collect(),
            task_frame: matrix(input.task_frame.matrix()),
            position_m: input.pose.translation.vector.iter().copied().collect(),
            quat_wxyz: quat(&input.pose.rotation),
            f_int: input.f_int_base.iter().copied().collect(),
            f_des_n: input.f_des_n,
        };
        let answer = Python::attach(|py| {
            let r = self
                .obj
                .bind(py)
                .call_method1(intern!(py, "update"), (tick,))?;
            reference(&r)
        });
        match answer {
            Ok(r) => r,
            Err(e) => {
                self.failure.set(e);
                nan
            }
        }
    }

    fn reset(&mut self) {}

    fn name(&self) -> &'static str {
        "python"
    }
}

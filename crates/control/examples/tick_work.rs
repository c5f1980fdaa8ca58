//! The work of one inner-loop update on the M1013 (six task rows), to be
//! counted in instructions, which a shared machine does not blur:
//!
//! ```text
//! cargo build --release -p implab-control --example tick_work
//! valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
//!     target/release/examples/tick_work joint_pd 2000
//! ```
//!
//! runs `joint_pd` (or `tdc`, `tdc_pid`, `joint_pid`, `fuzzy_pd`, `dbic`) for
//! the given number of 1 kHz ticks of a smooth joint-space reference (each
//! joint a sinusoid of 0.2–0.3 rad at 1.3 rad/s, the arm 10 ms behind it, a
//! 10 N push); `none` builds the same inputs and runs no loop. The difference
//! of the two counts over the ticks is the loop's instructions per tick. The
//! sum of the first torque is printed, so that nothing is optimised away.

use std::path::Path;

use implab_control::{
    CartesianState, Chain, DbIc, DbIcParams, FuzzyPd, FuzzyPdParams, IkParams, InnerLoop,
    JointMeasurement, JointPd, JointPid, JointPidParams, NominalModel, TaskTarget, Tdc, TdcParams,
    TdcPid,
};
use nalgebra::{SVector, Vector6};

type V6 = SVector<f64, 6>;
const ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "none".into());
    let ticks: usize = args
        .next()
        .map_or(2000, |a| a.parse().expect("a tick count"));
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/m1013.urdf");
    let chain = Chain::<6>::from_urdf_file(&urdf, "base_link", "tcp").expect("the M1013 URDF");
    let armature = V6::from([4.956, 4.956, 1.839, 0.633664, 0.633664, 0.63424]);
    let model = NominalModel::from_chain(&chain)
        .with_armature(armature)
        .expect("armature");
    let period = 1e-3;
    let kp = V6::from([7200.0, 7200.0, 2700.0, 630.0, 630.0, 630.0]);
    let ki = V6::from([21600.0, 21600.0, 8100.0, 1890.0, 1890.0, 1890.0]);
    let kd = V6::from([480.0, 480.0, 180.0, 42.0, 42.0, 42.0]);
    let tdc = TdcParams::new(
        V6::from([1.0, 1.0, 0.5, 0.1, 0.1, 0.1]),
        V6::repeat(40.0),
        V6::repeat(400.0),
        period,
    );
    let ik = IkParams::default();
    let mut inner: Option<Box<dyn InnerLoop<6>>> = match name.as_str() {
        "none" => None,
        "tdc" => Some(Box::new(Tdc::new(tdc, ROWS).expect("tdc"))),
        "tdc_pid" => Some(Box::new(TdcPid::new(tdc, ROWS).expect("tdc_pid"))),
        "joint_pid" => Some(Box::new(
            JointPid::new(JointPidParams::new(kp, ki, kd, period), ROWS, ik)
                .expect("joint_pid")
                .with_gravity_compensation(model.clone()),
        )),
        "joint_pd" => Some(Box::new(
            JointPd::new(kp, kd, ROWS, ik)
                .expect("joint_pd")
                .with_gravity_compensation(model.clone()),
        )),
        "fuzzy_pd" => Some(Box::new(
            FuzzyPd::new(
                FuzzyPdParams::new(kp, kd, V6::repeat(0.05), V6::repeat(0.5)),
                ROWS,
                ik,
            )
            .expect("fuzzy_pd")
            .with_gravity_compensation(model.clone()),
        )),
        "dbic" => Some(Box::new(
            DbIc::new(
                DbIcParams::new(
                    V6::from([2.0, 2.0, 2.0, 0.1, 0.1, 0.1]),
                    V6::repeat(600.0),
                    V6::repeat(1000.0),
                ),
                ROWS,
                model.clone(),
            )
            .expect("dbic"),
        )),
        other => panic!("unknown loop `{other}`"),
    };
    let home = V6::from([-0.046, 0.398, 1.6, 0.0, 1.144, -0.046]);
    let amp = V6::from([0.3, 0.2, 0.2, 0.3, 0.2, 0.3]);
    let w = 1.3;
    let inputs: Vec<_> = (0..ticks)
        .map(|k| {
            let t = k as f64 * period;
            let q_r = home + amp * (w * t).sin();
            let state = CartesianState {
                pose: chain.fk(&q_r),
                twist: chain.jacobian(&q_r) * (amp * (w * (w * t).cos())),
                accel: Vector6::zeros(),
            };
            let meas = JointMeasurement {
                q_rad: home + amp * (w * (t - 0.01)).sin(),
                qd_rad_s: amp * (w * (w * (t - 0.01)).cos()),
            };
            (meas, TaskTarget::from_cartesian(&state, &ROWS.into()))
        })
        .collect();
    let push = Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0);
    let mut sum = 0.0;
    if let Some(inner) = inner.as_mut() {
        for (meas, target) in &inputs {
            sum += inner.update(&chain, meas, target, &push).tau_nm[0];
        }
    }
    println!("{name}: {} ticks, Σ τ₁ = {sum:.6e} N·m", inputs.len());
}

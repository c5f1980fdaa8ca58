//! Wall time of one controller update on the M1013 (6 task rows), median and
//! 99th percentile over 5000 ticks, printed (`--nocapture`) for the notes.
//! The bound asserted is loose (a 1 kHz loop must leave room for the rest).

use std::path::PathBuf;
use std::time::Instant;

use implab_control::{
    CartesianState, Chain, DbIc, DbIcParams, FuzzyImpedanceParams, FuzzyImpedanceRegulator,
    FuzzyPd, FuzzyPdParams, IkParams, ImpedanceFilter, ImpedanceParams, InnerLoop,
    JointMeasurement, JointPd, JointPid, JointPidParams, NominalModel, TaskTarget, Tdc, TdcParams,
    TdcPid,
};
use nalgebra::{SVector, Vector6};

mod common;

type V6 = SVector<f64, 6>;
const ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

fn percentiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[(v.len() * 99) / 100])
}

#[test]
fn controller_tick_times() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/m1013.urdf");
    let chain = Chain::<6>::from_urdf_file(&path, "base_link", "tcp").unwrap();
    let model = NominalModel::from_chain(&chain)
        .with_armature(V6::from(common::m1013_armature()))
        .unwrap();
    let q0 = V6::new(-0.046, 0.398, 1.6, 0.0, 1.144, -0.046);
    let kp = V6::repeat(1000.0);
    let kd = V6::repeat(50.0);
    let tdc_p = TdcParams::new(V6::repeat(1.0), V6::repeat(40.0), V6::repeat(400.0), 1e-3);
    let mut loops: Vec<Box<dyn InnerLoop<6>>> = vec![
        Box::new(Tdc::new(tdc_p, ROWS).unwrap()),
        Box::new(TdcPid::new(tdc_p, ROWS).unwrap()),
        Box::new(
            JointPid::new(
                JointPidParams::new(kp, kp, kd, 1e-3),
                ROWS,
                IkParams::default(),
            )
            .unwrap()
            .with_gravity_compensation(model.clone()),
        ),
        Box::new(JointPd::new(kp, kd, ROWS, IkParams::default()).unwrap()),
        Box::new(
            FuzzyPd::new(
                FuzzyPdParams::new(kp, kd, V6::repeat(0.1), V6::repeat(1.0)),
                ROWS,
                IkParams::default(),
            )
            .unwrap(),
        ),
        Box::new(
            DbIc::new(
                DbIcParams::new(V6::repeat(2.0), V6::repeat(100.0), V6::repeat(1000.0)),
                ROWS,
                model.clone(),
            )
            .unwrap(),
        ),
    ];
    let base = ImpedanceParams::new(
        Vector6::repeat(2.0),
        Vector6::repeat(100.0),
        Vector6::repeat(1000.0),
    );
    let f = Vector6::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0);
    let x0 = chain.fk(&q0);
    for ctrl in &mut loops {
        for fuzzy_outer in [false, true] {
            let mut filt = ImpedanceFilter::new(base, 1e-3).unwrap();
            let mut reg = FuzzyImpedanceRegulator::new(
                FuzzyImpedanceParams::new(base, Vector6::repeat(0.01), Vector6::repeat(0.1)),
                1e-3,
            )
            .unwrap();
            ctrl.reset();
            let mut times = Vec::with_capacity(5000);
            for k in 0..5000 {
                let s = f64::from(k) * 1e-3;
                let q = q0 + V6::repeat(0.01 * (s * 3.0).sin());
                let meas = JointMeasurement {
                    q_rad: q,
                    qd_rad_s: V6::repeat(0.03 * (s * 3.0).cos()),
                };
                let mut x_d = CartesianState::at_rest(x0);
                x_d.pose.translation.x += 0.02 * (s * 2.0).sin();
                let t0 = Instant::now();
                if fuzzy_outer {
                    let e = Vector6::repeat(0.001 * (s * 5.0).sin());
                    reg.apply(&mut filt, &e).unwrap();
                }
                let dev = filt.step_base(&f);
                let x_r = filt.reference(&x_d, &dev);
                let target = TaskTarget::from_cartesian(&x_r, &ROWS.into());
                std::hint::black_box(ctrl.update(&chain, &meas, &target, &f));
                times.push(t0.elapsed().as_secs_f64() * 1e6);
            }
            let (p50, p99) = percentiles(times);
            println!(
                "{:<10} outer {:<13}: p50 {p50:6.2} µs, p99 {p99:6.2} µs",
                ctrl.name(),
                if fuzzy_outer {
                    "filter+fuzzy"
                } else {
                    "filter"
                }
            );
            assert!(p50 < 500.0, "{} too slow: {p50} µs", ctrl.name());
        }
    }
}

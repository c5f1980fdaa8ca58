//! Every per-tick function of every controller is allocation-free once built.
//!
//! `allocation-counter` installs a counting global allocator in this test
//! binary (thread-local counts, so parallel tests do not interfere); each
//! controller is built outside the measured closure and then ticked inside it.

use std::path::PathBuf;

use allocation_counter::measure;
use implab_control::fuzzy::Defuzzifier;
use implab_control::{
    AxisMode, CartesianState, Chain, DbIc, DbIcParams, DlsIk, FuzzyImpedanceParams,
    FuzzyImpedanceRegulator, FuzzyPd, FuzzyPdParams, IkParams, ImpedanceFilter, ImpedanceParams,
    InnerLoop, JointMeasurement, JointPd, JointPid, JointPidParams, NominalModel, TaskTarget, Tdc,
    TdcParams, TdcPid,
};
use nalgebra::{SVector, Vector3, Vector6};

mod common;

type V6 = SVector<f64, 6>;
const ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

fn setup() -> (Chain<6>, NominalModel<6>, V6) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/doosan_m1013/m1013.urdf");
    let chain = Chain::<6>::from_urdf_file(&path, "base_link", "tcp").unwrap();
    let model = NominalModel::from_chain(&chain)
        .with_armature(V6::from(common::m1013_armature()))
        .unwrap()
        .with_viscous_friction(V6::repeat(1.0))
        .unwrap()
        .with_coulomb_friction(V6::repeat(0.5), 0.01)
        .unwrap();
    let q = V6::new(0.2, 0.3, 1.4, 0.1, 1.0, -0.3);
    (chain, model, q)
}

fn ticks(ctrl: &mut dyn InnerLoop<6>, chain: &Chain<6>, q0: &V6) -> u64 {
    let target = TaskTarget::from_cartesian(
        &CartesianState::at_rest(chain.fk(&(q0 + V6::repeat(0.01)))),
        &ROWS.into(),
    );
    let f = Vector6::new(0.0, 0.0, -5.0, 0.1, 0.0, 0.0);
    let info = measure(|| {
        for k in 0..200 {
            let meas = JointMeasurement {
                q_rad: q0 + V6::repeat(1e-4 * f64::from(k)),
                qd_rad_s: V6::repeat(0.01),
            };
            std::hint::black_box(ctrl.update(chain, &meas, &target, &f));
        }
        ctrl.reset();
        let meas = JointMeasurement {
            q_rad: *q0,
            qd_rad_s: V6::zeros(),
        };
        std::hint::black_box(ctrl.update(chain, &meas, &target, &f));
    });
    info.count_total
}

#[test]
fn inner_loops_do_not_allocate_per_tick() {
    let (chain, model, q) = setup();
    let kp = V6::repeat(1000.0);
    let kd = V6::repeat(50.0);
    let tdc_p = TdcParams::new(V6::repeat(1.0), V6::repeat(40.0), V6::repeat(400.0), 1e-3);
    let mut fuzzy_centroid = FuzzyPdParams::new(kp, kd, V6::repeat(0.1), V6::repeat(1.0));
    fuzzy_centroid.defuzzifier = Defuzzifier::Centroid;
    let mut loops: Vec<Box<dyn InnerLoop<6>>> = vec![
        Box::new(Tdc::new(tdc_p, ROWS).unwrap()),
        Box::new(TdcPid::new(tdc_p, ROWS).unwrap()),
        Box::new(JointPd::new(kp, kd, ROWS, IkParams::default()).unwrap()),
        Box::new(
            JointPid::new(
                JointPidParams::new(kp, kp, kd, 1e-3),
                ROWS,
                IkParams::default(),
            )
            .unwrap()
            .with_gravity_compensation(model.clone()),
        ),
        Box::new(
            FuzzyPd::new(
                FuzzyPdParams::new(kp, kd, V6::repeat(0.1), V6::repeat(1.0)),
                ROWS,
                IkParams::default(),
            )
            .unwrap()
            .with_gravity_compensation(model.clone()),
        ),
        Box::new(FuzzyPd::new(fuzzy_centroid, ROWS, IkParams::default()).unwrap()),
        Box::new(
            DbIc::new(
                DbIcParams::new(V6::repeat(2.0), V6::repeat(100.0), V6::repeat(1000.0)),
                ROWS,
                model.clone(),
            )
            .unwrap(),
        ),
    ];
    for ctrl in &mut loops {
        let n = ticks(ctrl.as_mut(), &chain, &q);
        assert_eq!(n, 0, "{} allocated {n} times", ctrl.name());
    }
}

#[test]
fn outer_loop_model_and_ik_do_not_allocate_per_tick() {
    let (chain, model, q) = setup();
    let base = ImpedanceParams::new(
        Vector6::repeat(2.0),
        Vector6::repeat(100.0),
        Vector6::repeat(1000.0),
    );
    let mut modes = [AxisMode::Impedance; 6];
    modes[2] = AxisMode::ForceTracking;
    let mut filt = ImpedanceFilter::new(base, 1e-3)
        .unwrap()
        .with_axis_modes(modes);
    let mut reg = FuzzyImpedanceRegulator::new(
        FuzzyImpedanceParams::new(base, Vector6::repeat(0.01), Vector6::repeat(0.1)),
        1e-3,
    )
    .unwrap();
    let ik = DlsIk::new(IkParams::default(), ROWS).unwrap();
    let desired = CartesianState::at_rest(chain.fk(&q));
    let goal = chain.fk(&(q + V6::repeat(0.05)));
    let f = Vector6::new(0.0, 0.0, -5.0, 0.1, 0.0, 0.0);
    let f_des = Vector6::new(0.0, 0.0, -4.0, 0.0, 0.0, 0.0);
    let qd = V6::repeat(0.3);
    let info = measure(|| {
        for k in 0..100 {
            let e = Vector6::repeat(1e-4 * f64::from(k));
            std::hint::black_box(reg.apply(&mut filt, &e).unwrap());
            let dev = filt.step_base_with_desired(&f, &f_des);
            std::hint::black_box(filt.reference(&desired, &dev));
            std::hint::black_box(filt.step_base(&f));
            std::hint::black_box(model.inverse_dynamics(&q, &qd, &qd));
            std::hint::black_box(model.mass_matrix(&q));
            std::hint::black_box(model.gravity(&q));
            std::hint::black_box(model.forward_dynamics(&q, &qd, &qd));
            std::hint::black_box(model.tip_bias_acceleration(&q, &qd));
            std::hint::black_box(model.potential_energy(&q) + model.kinetic_energy(&q, &qd));
            std::hint::black_box(ik.solve(&chain, &goal, &q));
        }
    });
    assert_eq!(info.count_total, 0);
    // Sanity: the counter does count.
    let info = measure(|| {
        std::hint::black_box(Vector3::<f64>::zeros().iter().collect::<Vec<_>>());
        std::hint::black_box(vec![1u8; 10]);
    });
    assert!(info.count_total >= 1);
}

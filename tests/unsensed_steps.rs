//! The acceleration-stage sensors only on the physics step whose reading is
//! read: a control period's earlier steps skip `mj_sensorAcc`
//! (`Data::step2_unsensed`), and the state, the sensors' reading at the end
//! of every period and everything after it are the same bit for bit as with
//! the sensors on every step.

use std::path::Path;
use std::sync::Arc;

use implab::mujoco::{Data, Model};
use implab::run::{self, World};
use implab::scenario::Scenario;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A state of its own model (the sensors are switched off on the model).
fn own_data(world: &World) -> Data {
    let mut d = Data::new(Arc::new(Model::clone(&world.model))).unwrap();
    world.scene.reset(&mut d, &world.spec);
    d.forward();
    d
}

#[test]
fn the_default_scenarios_torques_replayed_give_the_same_states_and_readings() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/press_and_wipe.toml");
    let mut sc = Scenario::load(&path).unwrap();
    // every dish awake: the full scene, its contacts among the dishes and
    // the table, at every step
    sc.raw.sim.sleep = false;
    let world = World::load(&sc).unwrap();
    let substeps =
        implab::sim::substeps(sc.raw.sim.control_period_s, sc.raw.sim.timestep_s).unwrap();
    assert!(
        substeps > 1,
        "the default scenario steps {substeps} per period"
    );
    let r = run::run_in(&sc, World::load(&sc).unwrap()).unwrap();
    let (mut every, mut last) = (own_data(&world), own_data(&world));
    let ticks = 1500.min(r.trace.tau_nm.len());
    let (mut skipped, mut stale) = (0, 0);
    for tau in r.trace.tau_nm.iter().take(ticks) {
        for d in [&mut every, &mut last] {
            for (a, t) in world.scene.actuators.iter().zip(tau) {
                d.ctrl_mut()[a.index()] = *t;
            }
        }
        for k in 0..substeps {
            every.step1();
            every.step2();
            last.step1();
            if k + 1 == substeps {
                last.step2();
            } else {
                let before = bits(last.sensordata());
                skipped += usize::from(last.step2_unsensed());
                // skipped indeed: the reading is the last period's, where
                // the sensed step has a fresh one
                assert_eq!(bits(last.sensordata()), before);
                stale += usize::from(bits(every.sensordata()) != before);
            }
            assert_eq!(bits(every.qpos()), bits(last.qpos()));
            assert_eq!(bits(every.qvel()), bits(last.qvel()));
            assert_eq!(bits(every.qacc()), bits(last.qacc()));
        }
        // the reading the next observation takes
        assert_eq!(bits(every.sensordata()), bits(last.sensordata()));
        assert_eq!(bits(every.qacc_warmstart()), bits(last.qacc_warmstart()));
    }
    assert_eq!(skipped, ticks * (substeps - 1), "a step that did not skip");
    assert!(
        stale > ticks / 2,
        "{stale} of {ticks} skipped readings differ"
    );
    // the sensors came back on: the model reads as it was
    assert!(!last.model().sensors_disabled());
    // the replay pressed on the table and read a force: the test is not of
    // an idle sensor
    let f_max = every
        .sensordata()
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(f_max > 1.0, "sensor reading {f_max}");
}

#[test]
fn on_a_shared_model_the_step_keeps_its_sensors() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/press_and_wipe.toml");
    let sc = Scenario::load(&path).unwrap();
    let world = World::load(&sc).unwrap();
    let mut d = Data::new(world.model.clone()).unwrap();
    world.scene.reset(&mut d, &world.spec);
    d.step1();
    // another owner of the model: it is not switched, the step is whole
    assert!(!d.step2_unsensed());
    assert!(!world.model.sensors_disabled());
}

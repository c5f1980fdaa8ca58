//! implab as a library: the example's own inner loop (`examples/cartesian_pd.rs`)
//! runs the default scenario through [`implab::run::run_with_inner_loop`].

mod common;

#[path = "../examples/cartesian_pd.rs"]
mod cartesian_pd;

use implab::run::{ControllerContext, InnerLoopFactory};
use implab::scenario::Scenario;
use implab::InnerLoop;

/// The example's factory, counting its calls and checking what it is given.
struct Counting<'a> {
    scenario: &'a Scenario,
    built: usize,
}

impl InnerLoopFactory for Counting<'_> {
    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, implab::run::RunError> {
        self.built += 1;
        assert_eq!(ctx.period_s, self.scenario.raw.sim.control_period_s);
        assert_eq!(ctx.task_rows.len(), self.scenario.raw.robot.n_joints());
        cartesian_pd::Factory.build(ctx)
    }
}

#[test]
fn a_user_inner_loop_runs_the_default_scenario() {
    let sc = Scenario::load(&common::root().join("scenarios/press_and_wipe.toml")).unwrap();
    let mut factory = Counting {
        scenario: &sc,
        built: 0,
    };
    let result = implab::run::run_with_inner_loop(&sc, &mut factory).unwrap();
    assert_eq!(factory.built, 1);
    assert!(result.divergence.is_none(), "{:?}", result.divergence);
    let m = &result.metrics;
    // measured 2.66e-3 m: a plain PD tracks x_r far worse than TDC (4e-5 m), which
    // also shows that the user's loop, not the scenario's TDC, ran
    let track = m.imp_track_rms_m.value;
    assert!((1e-3..5e-3).contains(&track), "imp_track_rms_m = {track}");
    // measured 0: the tool stays on the table through press and wipe
    assert_eq!(m.contact_loss_frac.value, 0.0);
    // the TDC margin belongs to TDC
    assert!(m.tdc_stability_margin_min.value.is_nan());
}

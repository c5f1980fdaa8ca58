//! The ways into a run: the scenario's own loops, a user's, a prepared world,
//! options and an observer.

use implab_control::{InnerLoop, OuterLoop};
use implab_scenario::Role;

use super::controllers::{
    loop_names, runs_user, Builtin, ControllerContext, InnerLoopFactory, OuterLoopFactory,
};
use super::dispatch::with_joints;
use super::error::RunError;
use super::observer::TickObserver;
use super::result::{RunOptions, RunResult};
use super::tick::run_joints;
use super::world::World;
use implab_scenario::Scenario;

/// Runs a scenario to its end (or its divergence), loading its scene.
///
/// # Errors
/// Bad models or parameters (before the loop starts).
pub fn run(sc: &Scenario) -> Result<RunResult, RunError> {
    run_in(sc, World::load(sc)?)
}

/// Runs a scenario in a world already built for it.
///
/// # Errors
/// Bad models or parameters (before the loop starts).
pub fn run_in(sc: &Scenario, world: World) -> Result<RunResult, RunError> {
    run_in_with(sc, world, &RunOptions::default(), None)
}

/// Runs a scenario in a world already built for it, with an optional
/// observer called once per control tick (none: the loop of [`run_in`]; the
/// observer is one `Option` test per tick).
///
/// # Errors
/// Bad models or parameters (before the loop starts), or the observer's error.
pub fn run_observed(
    sc: &Scenario,
    world: World,
    observer: Option<&mut dyn TickObserver>,
) -> Result<RunResult, RunError> {
    run_in_with(sc, world, &RunOptions::default(), observer)
}

/// Runs a scenario in a world already built for it, with options and an
/// optional per-tick observer, which sees the full scene's state at every
/// tick (the robot's current pose, the dinnerware where it is, sleeping or
/// not).
///
/// # Errors
/// Bad models or parameters (before the loop starts); writing the streamed
/// trace (naming the file); the observer's error.
pub fn run_in_with(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    observer: Option<&mut dyn TickObserver>,
) -> Result<RunResult, RunError> {
    run_in_with_loops(sc, world, opts, observer, &mut Builtin, &mut Builtin)
}

/// Runs a scenario with the user's own inner loop (where the scenario names
/// it or names no inner loop; see [`InnerLoopFactory`]): the same world,
/// plan, sensor, outer loop
/// (`[impedance]`, `controller.outer`, `fuzzy_impedance`) and metrics. The
/// loop receives the reference x_r of the outer loop on the robot's task rows
/// ([`ControllerContext::task_rows`]), the encoders and the measured
/// interaction wrench, and returns joint torques, N·m. The TDC stability
/// margin is not sampled (it belongs to TDC).
///
/// # Errors
/// Bad models or parameters (before the loop starts), or the factory's error.
pub fn run_with_inner_loop<F: InnerLoopFactory>(
    sc: &Scenario,
    make: &mut F,
) -> Result<RunResult, RunError> {
    run_with_loops(sc, make, &mut Builtin)
}

/// Runs a scenario with the user's own outer loop (where the scenario names
/// it or names no outer loop): the same world, plan, sensor, inner loop and
/// metrics (which judge the run against `[impedance]`, the target it
/// names). The loop receives, every tick, the desired motion x_d, the task
/// frame (with its angular velocity while it turns), the measured tool pose
/// and interaction wrench, and the desired normal force (`controller.f_des_n`
/// with `outer = "force_tracking"` where the plan expects contact, else 0),
/// and returns the reference x_r the inner loop tracks
/// ([`implab_control::OuterInput`]).
///
/// # Errors
/// Bad models or parameters (before the loop starts), the factory's error,
/// or `controller.inner = "dbic"` (it takes x_d, no outer loop).
pub fn run_with_outer_loop<F: OuterLoopFactory>(
    sc: &Scenario,
    make: &mut F,
) -> Result<RunResult, RunError> {
    run_with_loops(sc, &mut Builtin, make)
}

/// Runs a scenario with the inner loop from `inner` and the outer loop from
/// `outer` ([`Builtin`] for either: the one the scenario names); see
/// [`run_with_inner_loop`] and [`run_with_outer_loop`].
///
/// # Errors
/// As those two.
pub fn run_with_loops<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    inner: &mut I,
    outer: &mut O,
) -> Result<RunResult, RunError> {
    run_in_with_loops(
        sc,
        World::load(sc)?,
        &RunOptions::default(),
        None,
        inner,
        outer,
    )
}

/// [`run_in_with`] with the loops from `inner` and `outer` ([`Builtin`] for
/// either: the one the scenario names; see [`run_with_loops`]): what a sweep
/// runs.
///
/// # Errors
/// As [`run_in_with`], or a factory's error.
pub fn run_in_with_loops<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    world: World,
    opts: &RunOptions,
    observer: Option<&mut dyn TickObserver>,
    inner: &mut I,
    outer: &mut O,
) -> Result<RunResult, RunError> {
    let names = loop_names(sc, &*inner, &*outer);
    let mut inner = Picked {
        runs: runs_user(sc, Role::Inner, inner.is_builtin(), inner.name()),
        user: inner,
    };
    let mut outer = Picked {
        runs: runs_user(sc, Role::Outer, outer.is_builtin(), outer.name()),
        user: outer,
    };
    // the run loop compiled for the robot's joint count
    let mut result = with_joints!(
        world.scene.joints.len(),
        run_joints(sc, world, opts, observer, &mut inner, &mut outer)
    )?;
    result.metrics.loops = names;
    Ok(result)
}

/// The loop a run builds of one role: the user's (`runs`), or the one the
/// scenario names.
struct Picked<'a, F> {
    user: &'a mut F,
    runs: bool,
}

impl<F: InnerLoopFactory> InnerLoopFactory for Picked<'_, F> {
    fn name(&self) -> &str {
        self.user.name()
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        if self.runs {
            self.user.build(ctx)
        } else {
            InnerLoopFactory::build(&mut Builtin, ctx)
        }
    }

    fn is_builtin(&self) -> bool {
        !self.runs
    }
}

impl<F: OuterLoopFactory> OuterLoopFactory for Picked<'_, F> {
    fn name(&self) -> &str {
        self.user.name()
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError> {
        if self.runs {
            self.user.build(ctx)
        } else {
            OuterLoopFactory::build(&mut Builtin, ctx)
        }
    }

    fn is_builtin(&self) -> bool {
        !self.runs
    }
}

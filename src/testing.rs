//! Test helpers for a user's own loops (feature `testing`).
//!
//! The feature installs a counting global allocator (the
//! `allocation-counter` crate) in every program that links it, so enable it
//! for tests only:
//!
//! ```toml
//! [dev-dependencies]
//! implab = { version = "…", default-features = false, features = ["testing"] }
//! ```
//!
//! [`assert_no_alloc_per_tick`] runs a scenario with the user's loops and
//! counts the heap allocations made inside every `update` call: a loop that
//! allocates per tick costs time at 1 kHz and can stall on a real robot.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use implab_control::{
    CartesianState, Chain, InnerLoop, InnerOutput, JointMeasurement, OuterInput, OuterLoop,
    TaskTarget, TipKinematics,
};
use implab_core::run::{self, ControllerContext, InnerLoopFactory, OuterLoopFactory, RunError};
use implab_scenario::{Scenario, SettingsSection};
use nalgebra::Vector6;

/// What [`assert_no_alloc_per_tick`] counted, per loop.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AllocCount {
    /// `update` calls counted (every one but the first of each loop built).
    pub ticks: u64,
    /// Of those, the calls that allocated.
    pub allocating_ticks: u64,
    /// Heap allocations made by those calls in all.
    pub allocations: u64,
    /// Heap allocations of the first `update` call of each loop built (not
    /// held against it: a loop may set up on its first tick).
    pub first_tick_allocations: u64,
}

/// The counts of the user's inner and outer loop (zeros for [`run::Builtin`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AllocReport {
    /// The user's inner loop.
    pub inner: AllocCount,
    /// The user's outer loop.
    pub outer: AllocCount,
}

#[derive(Debug, Default)]
struct Counts {
    ticks: AtomicU64,
    allocating: AtomicU64,
    allocations: AtomicU64,
    first: AtomicU64,
}

impl Counts {
    fn add(&self, first: bool, n: u64) {
        if first {
            self.first.fetch_add(n, Ordering::Relaxed);
            return;
        }
        self.ticks.fetch_add(1, Ordering::Relaxed);
        if n > 0 {
            self.allocating.fetch_add(1, Ordering::Relaxed);
            self.allocations.fetch_add(n, Ordering::Relaxed);
        }
    }

    fn get(&self) -> AllocCount {
        AllocCount {
            ticks: self.ticks.load(Ordering::Relaxed),
            allocating_ticks: self.allocating.load(Ordering::Relaxed),
            allocations: self.allocations.load(Ordering::Relaxed),
            first_tick_allocations: self.first.load(Ordering::Relaxed),
        }
    }
}

/// `f`, and the heap allocations it made on this thread.
fn counted<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let mut out = None;
    let info = allocation_counter::measure(|| out = Some(f()));
    (out.expect("the closure ran"), info.count_total)
}

/// A factory whose loops count the allocations of their `update`.
struct Counting<'a, F> {
    user: &'a mut F,
    counts: Arc<Counts>,
}

struct CountedInner<const N: usize> {
    inner: Box<dyn InnerLoop<N>>,
    counts: Arc<Counts>,
    first: bool,
}

impl<const N: usize> InnerLoop<N> for CountedInner<N> {
    fn update(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let (out, n) = counted(|| self.inner.update(chain, meas, target, f_int_base));
        self.counts.add(std::mem::take(&mut self.first), n);
        out
    }

    // the run calls this one: the count is of the path the run takes
    fn update_with_tip(
        &mut self,
        chain: &Chain<N>,
        meas: &JointMeasurement<N>,
        tip: &TipKinematics<N>,
        target: &TaskTarget<N>,
        f_int_base: &Vector6<f64>,
    ) -> InnerOutput<N> {
        let (out, n) = counted(|| {
            self.inner
                .update_with_tip(chain, meas, tip, target, f_int_base)
        });
        self.counts.add(std::mem::take(&mut self.first), n);
        out
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn name(&self) -> &'static str {
        self.inner.name()
    }
}

struct CountedOuter {
    outer: Box<dyn OuterLoop>,
    counts: Arc<Counts>,
    first: bool,
}

impl OuterLoop for CountedOuter {
    fn update(&mut self, input: &OuterInput) -> CartesianState {
        let (out, n) = counted(|| self.outer.update(input));
        self.counts.add(std::mem::take(&mut self.first), n);
        out
    }

    fn reset(&mut self) {
        self.outer.reset();
    }

    fn name(&self) -> &'static str {
        self.outer.name()
    }
}

impl<F: InnerLoopFactory> InnerLoopFactory for Counting<'_, F> {
    fn name(&self) -> &str {
        self.user.name()
    }

    fn settings(&self) -> Option<SettingsSection> {
        self.user.settings()
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn InnerLoop<N>>, RunError> {
        Ok(Box::new(CountedInner {
            inner: self.user.build(ctx)?,
            counts: self.counts.clone(),
            first: true,
        }))
    }

    fn is_builtin(&self) -> bool {
        self.user.is_builtin()
    }
}

impl<F: OuterLoopFactory> OuterLoopFactory for Counting<'_, F> {
    fn name(&self) -> &str {
        self.user.name()
    }

    fn settings(&self) -> Option<SettingsSection> {
        self.user.settings()
    }

    fn build<const N: usize>(
        &mut self,
        ctx: &ControllerContext<'_, N>,
    ) -> Result<Box<dyn OuterLoop>, RunError> {
        Ok(Box::new(CountedOuter {
            outer: self.user.build(ctx)?,
            counts: self.counts.clone(),
            first: true,
        }))
    }

    fn is_builtin(&self) -> bool {
        self.user.is_builtin()
    }
}

/// Runs `sc` with the user's loops from `inner` and `outer` ([`run::Builtin`]
/// for either: not counted) and counts the heap allocations inside every
/// `update` call of theirs but the first of each loop (a loop may set up on
/// its first tick); the counts.
///
/// # Errors
/// The run's error.
pub fn count_allocations_per_tick<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    inner: &mut I,
    outer: &mut O,
) -> Result<AllocReport, RunError> {
    let (ci, co) = (Arc::new(Counts::default()), Arc::new(Counts::default()));
    let mut i = Counting {
        user: inner,
        counts: ci.clone(),
    };
    let mut o = Counting {
        user: outer,
        counts: co.clone(),
    };
    run::run_with_loops(sc, &mut i, &mut o)?;
    Ok(AllocReport {
        inner: ci.get(),
        outer: co.get(),
    })
}

/// Asserts that the user's loops from `inner` and `outer` ([`run::Builtin`]
/// for either) allocate nothing in `update` over a run of `sc`, but on
/// their first tick; the counts.
///
/// # Panics
/// If the run fails, if no user loop ran (the scenario names built-in loops
/// only), or if an `update` after the first allocated, with the counts.
pub fn assert_no_alloc_per_tick<I: InnerLoopFactory, O: OuterLoopFactory>(
    sc: &Scenario,
    inner: &mut I,
    outer: &mut O,
) -> AllocReport {
    let names = (inner.name().to_string(), outer.name().to_string());
    let report = count_allocations_per_tick(sc, inner, outer)
        .unwrap_or_else(|e| panic!("{}: the run failed: {e}", sc.path.display()));
    assert!(
        report.inner.ticks + report.outer.ticks > 0,
        "{}: no user loop ran (the scenario names built-in loops only)",
        sc.path.display()
    );
    for (what, name, c) in [
        ("inner", &names.0, report.inner),
        ("outer", &names.1, report.outer),
    ] {
        assert!(
            c.allocating_ticks == 0,
            "the {what} loop `{name}` allocated in {} of {} updates ({} allocations in all)",
            c.allocating_ticks,
            c.ticks,
            c.allocations
        );
    }
    report
}

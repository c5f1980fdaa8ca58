//! The per-tick functions allocate nothing: checked with a counting allocator.
//!
//! The library itself forbids `unsafe`; this test binary needs it only to
//! install a global allocator that delegates to the system allocator.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::{M1013_URDF, Q_NOMINAL};
use implab_control::{
    CartesianState, Chain, ImpedanceFilter, ImpedanceParams, InnerLoop, JointMeasurement,
    TaskTarget, Tdc, TdcParams, TdcPid,
};
use nalgebra::{SVector, Vector6};

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn note_alloc() {
    // `try_with` keeps this safe during thread teardown.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments, so
// `System`'s guarantees are passed through unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_alloc();
        // SAFETY: same contract as `GlobalAlloc::alloc`, upheld by our caller.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_alloc();
        // SAFETY: same contract as `GlobalAlloc::alloc_zeroed`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_alloc();
        // SAFETY: same contract as `GlobalAlloc::realloc`; `ptr` came from `System`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

#[test]
fn control_ticks_do_not_allocate() {
    let chain = Chain::<6>::from_urdf_str(M1013_URDF, "base_link", "tcp").unwrap();
    let rows = [0, 1, 2, 3, 4, 5];
    let params = TdcParams::new(
        SVector::repeat(1.0),
        SVector::repeat(40.0),
        SVector::repeat(400.0),
        1e-3,
    );
    let mut tdc = Tdc::new(params, rows).unwrap();
    let mut pid = TdcPid::new(params, rows).unwrap();
    let mut filt = ImpedanceFilter::new(
        ImpedanceParams::new(
            Vector6::repeat(2.0),
            Vector6::repeat(90.0),
            Vector6::repeat(1000.0),
        ),
        1e-3,
    )
    .unwrap();
    let q = SVector::<f64, 6>::from_column_slice(&Q_NOMINAL);
    let desired = CartesianState::at_rest(chain.fk(&q));
    let loops: [&mut dyn InnerLoop<6>; 2] = [&mut tdc, &mut pid];

    let before = allocations();
    let mut sink = 0.0;
    for inner in loops {
        for k in 0..100 {
            let f_int = Vector6::new(0.0, 0.0, -10.0 - f64::from(k) * 0.01, 0.0, 0.1, 0.0);
            let dev = filt.step_base(&f_int);
            let reference = filt.reference(&desired, &dev);
            let target = TaskTarget::from_cartesian(&reference, &rows);
            let meas = JointMeasurement {
                q_rad: q + SVector::repeat(1e-4 * f64::from(k)),
                qd_rad_s: SVector::repeat(0.1),
            };
            let out = inner.update(&chain, &meas, &target, &f_int);
            let (x, jac) = chain.fk_jacobian(&meas.q_rad);
            sink += out.tau_nm[0] + x.translation.x + jac[(0, 0)];
        }
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "per-tick code allocated {} times",
        after - before
    );
}

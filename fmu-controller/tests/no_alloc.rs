//! `AdaptiveController::sample` must not touch the heap: it runs in the FMU's `doStep` at 500 Hz.
//!
//! A counting global allocator records the allocations made by the current thread; the test harness's own
//! threads do not disturb the count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fmu_controller::{AdaptiveController, ControllerConfig, ControllerInputs, Scheme};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct CountingAllocator;

fn count_one() {
    // `try_with` because the allocator can be called while the thread-local is being torn down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: every method forwards to `System`, which upholds the `GlobalAlloc` contract; the added bookkeeping
// touches only a const-initialised thread-local `Cell` and never allocates, so it cannot recurse.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller guarantees `layout` has nonzero size, as `System.alloc` requires.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: the caller guarantees `ptr` was allocated by this allocator (hence by `System`) with `layout`,
        // and that `new_size` is valid.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller guarantees `ptr` was allocated by this allocator (hence by `System`) with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn counter_sees_heap_allocations() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before);
    drop(v);
}

#[test]
fn control_sample_allocates_nothing_in_any_scheme() {
    for scheme in Scheme::ALL {
        let mut ctl = AdaptiveController::from_scheme_name(scheme.name()).expect("known scheme");
        let before = allocations();
        // A full run of 2.6 s with a lagging, wobbling measurement so every branch (adaptation, factors,
        // saturation checks) is exercised.
        for k in 0..1300u64 {
            let t = k as f64 * ctl.config.ts;
            let r = ctl.config.trajectory.sample(t - 0.02);
            let inputs = ControllerInputs {
                q: [
                    r.q[0] + 1e-3 * (31.0 * t).sin(),
                    r.q[1] - 1e-3 * (17.0 * t).cos(),
                ],
            };
            std::hint::black_box(ctl.sample(k, std::hint::black_box(&inputs)));
        }
        // Saving and restoring the FMU state and resetting are plain copies too.
        let saved = ctl.state;
        ctl.reset();
        ctl.state = saved;
        assert_eq!(allocations(), before, "{scheme} allocated in sample()");
    }
}

#[test]
fn control_sample_allocates_nothing_with_the_safeguards_and_repeated_cycles() {
    for scheme in [Scheme::AffGmv, Scheme::ModgeoGmv] {
        let mut config = ControllerConfig::for_scheme(scheme);
        config.trajectory.cycles = 2;
        config.aff.enabled = true;
        for j in &mut config.joints {
            j.rgls.constant_trace = true;
            j.rgls.hold_b = true;
        }
        let mut ctl = AdaptiveController::new(config).expect("valid configuration");
        let before = allocations();
        for k in 0..2600u64 {
            let t = k as f64 * ctl.config.ts;
            let r = ctl.config.trajectory.sample(t - 0.02);
            let inputs = ControllerInputs {
                q: [r.q[0] + 2e-3 * (23.0 * t).sin(), r.q[1] - 1e-3],
            };
            std::hint::black_box(ctl.sample(k, std::hint::black_box(&inputs)));
        }
        assert_eq!(allocations(), before, "{scheme} allocated in sample()");
        // The factors did learn, so the update path ran.
        assert_ne!(ctl.state.joints[0].factors.gamma, [1.0, 1.0]);
    }
}

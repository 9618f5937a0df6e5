//! `fmi2DoStep` of the FMU must not touch the heap, in any scheme, with and without the external reference and
//! the computation delay. Same counting allocator as `no_alloc.rs`; the library's `#![deny(unsafe_code)]` does not
//! apply to this test crate, whose unsafe code only forwards to the system allocator.

mod fmu_common;

use fmu_common::*;
use fmu_controller::Scheme;
use fmu_controller::trajectory::QuinticTrajectory;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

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
fn do_step_allocates_nothing() {
    let traj = QuinticTrajectory::default();
    let ts = 2e-3;
    for (n, scheme) in Scheme::ALL.iter().enumerate() {
        for (external, delay) in [(false, false), (true, true)] {
            let created = allocations();
            let mut host = Host::new();
            assert!(
                allocations() > created,
                "the counter sees the instance being created"
            );
            assert_eq!(host.set_integer("scheme", n as i32 + 1), OK);
            assert_eq!(host.set_boolean("reference.external", external), OK);
            assert_eq!(host.set_boolean("comp_delay", delay), OK);
            assert_eq!(host.init(0.0), OK);
            let q_vrs = [real_vr("joint[1].q"), real_vr("joint[2].q")];
            let ref_vrs = [real_vr("ref_in[1].q"), real_vr("ref_in[2].q")];
            let u_vrs = [real_vr("valve[1].u"), real_vr("valve[2].u")];
            let mut u = [0.0; 2];
            let before = allocations();
            for step in 0..1300u32 {
                let t = host.fmu.time();
                let r = traj.sample(t);
                let q = [
                    r.q[0] + 1e-3 * (31.0 * t).sin(),
                    r.q[1] - 1e-3 * (17.0 * t).cos(),
                ];
                assert_eq!(host.fmu.set_real(&q_vrs, &q), OK);
                assert_eq!(host.fmu.set_real(&ref_vrs, &r.q), OK);
                // Ts, Ts/2, Ts/2, …: a sample in every full step and every other half step.
                let h = if step % 3 == 0 { ts } else { ts / 2.0 };
                let status = host.fmu.do_step(t, h);
                assert_eq!(host.fmu.get_real(&u_vrs, &mut u), OK);
                assert_eq!(status, OK);
            }
            assert_eq!(
                allocations(),
                before,
                "{scheme} (external {external}, delay {delay}) allocated"
            );
            std::hint::black_box(u);
        }
    }
}

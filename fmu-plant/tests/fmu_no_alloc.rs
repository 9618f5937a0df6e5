//! A communication step of the plant FMU (set inputs, DoStep, get outputs) allocates nothing.
//!
//! A counting global allocator needs `unsafe impl GlobalAlloc`; integration tests are separate crates, so the
//! library's `#![forbid(unsafe_code)]` does not apply here. The unsafe code only forwards to the system allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fmi2_export::fmi2_sys::fmi2Status;
use fmi2_export::{Instance, Logger};
use fmu_plant::fmu::{HydraulicRobotFmu, INFO, solver_item, vr};

struct Counting;

thread_local! {
    // Per thread, so that the test harness's own threads do not disturb the count.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every method forwards unchanged to `System`, which upholds the `GlobalAlloc` contract; the extra
// bookkeeping is a thread-local counter that neither allocates nor touches the memory handed out.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same layout contract as the caller's, forwarded to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (all allocations go through `alloc` above).
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded unchanged; `ptr` and `layout` come from this allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn communication_steps_do_not_allocate() {
    for solver in [solver_item::DOPRI5, solver_item::RK4] {
        let mut inst =
            Instance::<HydraulicRobotFmu>::new(Logger::silent("plant"), &INFO.guid(), None)
                .expect("instance");
        assert_eq!(
            inst.set_integer(&[vr::SOLVER], &[solver]),
            fmi2Status::fmi2OK
        );
        assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
        assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
        let mut y = [0.0; 2];
        let h = 2e-3;
        let before = allocations();
        for k in 0..200 {
            let t = k as f64 * h;
            let u = [2.0 * (10.0 * t).sin(), -1.0];
            assert_eq!(inst.set_real(&vr::U, &u), fmi2Status::fmi2OK);
            assert_eq!(inst.do_step(t, h), fmi2Status::fmi2OK);
            assert_eq!(inst.get_real(&vr::Q, &mut y), fmi2Status::fmi2OK);
        }
        let during = allocations() - before;
        assert_eq!(
            during, 0,
            "solver {solver}: {during} allocations in 200 steps"
        );
        assert!(y[0].is_finite() && y[1].is_finite());
    }
    // The counter does count on this thread, so the zero above means something.
    let before = allocations();
    let v = std::hint::black_box(Box::new(3u8));
    assert!(allocations() > before && *v == 3);
}

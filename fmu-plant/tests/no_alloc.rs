//! The right-hand side and a full integration step allocate nothing.
//!
//! A counting global allocator needs `unsafe impl GlobalAlloc`. Integration tests are separate crates, so the
//! library's `#![forbid(unsafe_code)]` does not apply here; the unsafe code only forwards to the system allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fmu_plant::{HeldInput, HydraulicRobot, N_STATES, PlantSimulator, SolverChoice};
use ode::Dopri5;

struct Counting;

thread_local! {
    // Counted per thread so that the test harness's own threads do not disturb the count.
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
fn derivatives_and_steps_do_not_allocate() {
    let robot = HydraulicRobot::default();
    let x0 = robot
        .static_equilibrium([-0.26, 1.22])
        .expect("equilibrium");
    let mut dx = [0.0; N_STATES];
    let mut solver = Dopri5::new(HydraulicRobot::tolerances(1e-9));
    let mut x = x0;
    let mut sim = PlantSimulator::new(robot, SolverChoice::default(), 0.0, x0);
    let mut rk = PlantSimulator::new(robot, SolverChoice::Rk4 { h_max: 5e-4 }, 0.0, x0);

    // The counter is checked against itself, so it must count something when allocation does happen.
    let before = allocations();
    let probe = vec![1u8; 16];
    assert!(allocations() > before);
    drop(probe);

    let before = allocations();
    for k in 0..200 {
        let u = [2.0 * (k as f64 * 0.1).sin(), -1.0];
        robot.derivatives(&x, &u, &mut dx);
        let sys = HeldInput { robot: &robot, u };
        solver
            .integrate(&sys, k as f64 * 2e-3, (k + 1) as f64 * 2e-3, &mut x)
            .expect("integrates");
        sim.u = u;
        sim.step(2e-3).expect("integrates");
        rk.u = u;
        rk.step(2e-3).expect("integrates");
        std::hint::black_box(sim.outputs());
    }
    assert_eq!(allocations(), before, "the hot path allocated");
}

//! The stepping path allocates nothing: counted with a thread-local counting allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use crate::common::*;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator unchanged; only a thread-local counter is added.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn set_step_get_does_not_allocate() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("hot");
    let inputs = [VR_U];
    let outputs = [VR_TIME, VR_Y];
    let mut values = [0.0; 2];
    let h = 1e-3;

    // The counter must see allocations, or the assertion below would prove nothing.
    let probe = allocations();
    drop(std::hint::black_box(Box::new(7u64)));
    assert!(
        allocations() > probe,
        "the counting allocator is not active"
    );

    let before = allocations();
    for n in 0..1000u32 {
        fmu.set_real(&inputs, &[1.0]).expect("set");
        fmu.do_step(f64::from(n) * h, h, true).expect("step");
        fmu.get_real(&outputs, &mut values).expect("get");
    }
    let during = allocations() - before;
    assert_eq!(during, 0, "{during} heap allocations in 1000 macro steps");
    assert!((values[0] - 1.0).abs() < 1e-9 && (values[1] - f64::from(RESOURCE_GAIN)).abs() < 1e-9);
}

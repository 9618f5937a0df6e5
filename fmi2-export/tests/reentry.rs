//! A host that calls an instance while a call on it is still running: from inside the logger
//! callback of that call, or from another thread. FMI forbids both; the export layer refuses the
//! second call with an error instead of giving the model a second `&mut` to the instance, logs the
//! refusal once, and never frees an instance under a running call. The FMI 3.0 logger is a plain
//! C function, so these tests also run under Miri, which checks the aliasing.

#[allow(
    dead_code,
    reason = "each test binary uses a different part of the example"
)]
#[path = "../examples/lag/model.rs"]
mod lag;

use fmi2_export::CoSimModel;
use fmi2_export::ffi::{self, fmi3 as f3};
use fmi2_export::fmi2_sys::fmi3::*;
use lag::Lag;
use std::ffi::{CStr, CString, c_int, c_void};
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::{Arc, Condvar, Mutex};

const OK: c_int = fmi3Status::fmi3OK as c_int;
const ERROR: c_int = fmi3Status::fmi3Error as c_int;

/// What the logger sees and does: the messages, and, while `instance` is set, a call back into it
/// (Reset and FreeInstance) from inside every message, whose statuses it records.
#[derive(Default)]
struct Host {
    instance: AtomicPtr<c_void>,
    messages: Mutex<Vec<String>>,
    reentered: Mutex<Vec<c_int>>,
    /// For the thread test: the logger says it is inside a call, then waits to be let go.
    gate: Option<Gate>,
}

#[derive(Default)]
struct Gate {
    state: Mutex<(bool, bool)>,
    changed: Condvar,
}

/// # Safety
/// `env` is the `Host` the test passed to instantiate; the strings are NUL-terminated.
unsafe extern "C" fn logger(
    env: *mut c_void,
    _status: c_int,
    _category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the test passes a live `Host` as the environment, and the FMU passes a live string.
    let (host, message) = unsafe {
        (
            &*env.cast::<Host>(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    host.messages.lock().unwrap().push(message);
    let c = host.instance.load(Ordering::SeqCst);
    if !c.is_null() {
        // SAFETY: `c` is the live instance whose call is logging; the export layer must refuse
        // these calls, which is what the test checks.
        let status = unsafe { ffi::reset::<Lag>(c) };
        host.reentered.lock().unwrap().push(status);
        // SAFETY: as above; the instance must survive this.
        unsafe { ffi::free_instance::<Lag>(c) };
    }
    if let Some(gate) = &host.gate {
        let mut state = gate.state.lock().unwrap();
        if state.0 {
            // Only the first message (the stepping thread's) waits; the refusal's, logged by
            // the other thread meanwhile, must not.
            return;
        }
        state.0 = true;
        gate.changed.notify_all();
        while !state.1 {
            state = gate.changed.wait(state).unwrap();
        }
    }
}

struct Instance {
    c: fmi3Instance,
    host: Arc<Host>,
}

// SAFETY: the test shares the pointer between threads on purpose: the export layer must make a
// second, concurrent call harmless.
unsafe impl Send for Instance {}
// SAFETY: as for `Send`.
unsafe impl Sync for Instance {}

impl Drop for Instance {
    fn drop(&mut self) {
        self.host
            .instance
            .store(std::ptr::null_mut(), Ordering::SeqCst);
        // SAFETY: the test's live instance, no call running, not used again.
        unsafe { ffi::free_instance::<Lag>(self.c) }
    }
}

fn instantiate(host: Host) -> Instance {
    let host = Arc::new(host);
    let name = CString::new("lag").unwrap();
    let token = CString::new(Lag::INFO.guid()).unwrap();
    // SAFETY: live NUL-terminated strings; the logger's environment outlives the instance.
    let c = unsafe {
        f3::instantiate_co_simulation::<Lag>(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            1,
            0,
            0,
            std::ptr::null(),
            0,
            Arc::as_ptr(&host).cast_mut().cast(),
            Some(logger),
            None,
        )
    };
    assert!(!c.is_null());
    Instance { c, host }
}

fn illegal_step(c: fmi3Instance) -> c_int {
    let (mut a, mut b, mut e, mut last) = (0, 0, 0, 0.0);
    // SAFETY: a live instance; every out-pointer is writable. Stepping before initialization is
    // an illegal call, which the FMU logs.
    unsafe { f3::do_step::<Lag>(c, 0.0, 0.1, 1, &mut a, &mut b, &mut e, &mut last) }
}

fn refusals(host: &Host) -> usize {
    host.messages
        .lock()
        .unwrap()
        .iter()
        .filter(|m| {
            m.contains(
                "refused, another call on this instance is still running (from another thread, \
                 or from inside one of its callbacks); FMI allows one call at a time per instance",
            )
        })
        .count()
}

#[test]
fn a_call_from_inside_the_logger_is_refused_and_the_instance_survives() {
    let fmu = instantiate(Host::default());
    fmu.host.instance.store(fmu.c, Ordering::SeqCst);
    assert_eq!(illegal_step(fmu.c), ERROR);
    // The illegal step logged; its re-entrant Reset was refused and logged (under the FMI 3.0
    // name), which logged again: that Reset was refused too, without a message, so the
    // recursion ended.
    let reentered = fmu.host.reentered.lock().unwrap().clone();
    assert_eq!(reentered, vec![ERROR, ERROR], "{:?}", fmu.host.messages);
    assert_eq!(refusals(&fmu.host), 1, "{:?}", fmu.host.messages);
    assert!(
        fmu.host
            .messages
            .lock()
            .unwrap()
            .iter()
            .any(|m| m.starts_with("fmi3Reset: refused")),
        "{:?}",
        fmu.host.messages
    );
    // The FreeInstance calls from the logger freed nothing: the instance works on.
    fmu.host
        .instance
        .store(std::ptr::null_mut(), Ordering::SeqCst);
    // SAFETY: a live instance, no call running.
    unsafe {
        assert_eq!(ffi::reset::<Lag>(fmu.c), OK);
        assert_eq!(
            f3::enter_initialization_mode::<Lag>(fmu.c, 0, 0.0, 0.0, 0, 0.0),
            OK
        );
        assert_eq!(ffi::exit_initialization_mode::<Lag>(fmu.c), OK);
    }
    let (mut a, mut b, mut e, mut last) = (0, 0, 0, 0.0);
    // SAFETY: as above.
    let st = unsafe { f3::do_step::<Lag>(fmu.c, 0.0, 0.1, 1, &mut a, &mut b, &mut e, &mut last) };
    assert_eq!(st, OK);
}

#[test]
fn a_call_from_another_thread_during_a_call_is_refused() {
    let fmu = Arc::new(instantiate(Host {
        gate: Some(Gate::default()),
        ..Host::default()
    }));
    let stepping = {
        let fmu = Arc::clone(&fmu);
        std::thread::spawn(move || illegal_step(fmu.c))
    };
    let gate = fmu.host.gate.as_ref().unwrap();
    let mut state = gate.state.lock().unwrap();
    while !state.0 {
        state = gate.changed.wait(state).unwrap();
    }
    drop(state);
    // The other thread is inside fmi3DoStep (in its logger): this call must not wait for it or
    // touch the instance, and FreeInstance must leave it alone.
    let vr = [0u32];
    let mut out = [0.0];
    // SAFETY: a live instance; both arrays have the lengths passed.
    let st = unsafe { f3::get_float64::<Lag>(fmu.c, vr.as_ptr(), 1, out.as_mut_ptr(), 1) };
    assert_eq!(st, ERROR);
    // SAFETY: as above.
    unsafe { ffi::free_instance::<Lag>(fmu.c) };
    let mut state = gate.state.lock().unwrap();
    state.1 = true;
    gate.changed.notify_all();
    drop(state);
    assert_eq!(stepping.join().unwrap(), ERROR);
    assert_eq!(refusals(&fmu.host), 1, "{:?}", fmu.host.messages);
    // Once the step has returned, the instance answers again.
    // SAFETY: as above, no call running now.
    let st = unsafe { f3::get_float64::<Lag>(fmu.c, vr.as_ptr(), 1, out.as_mut_ptr(), 1) };
    assert_eq!(st, OK);
}

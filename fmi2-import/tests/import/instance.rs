//! Driving instances: values, stepping, logging, errors, FMU state.

use std::sync::Arc;

use fmi2_import::{FmiError, Instance, StepOutcome, fmi2Status};

use crate::common::*;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn steps_integrate_the_input_with_the_gain_from_resources() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    assert_eq!(fmu.name(), "plant");

    let mut gain = [0];
    fmu.get_integer(&[VR_GAIN], &mut gain).expect("get gain");
    assert_eq!(
        gain[0], RESOURCE_GAIN,
        "the FMU did not find resources/gain.txt via the URI"
    );

    fmu.set_real(&[VR_U], &[2.0]).expect("set u");
    let h = 0.1;
    for n in 0..10 {
        assert_eq!(
            fmu.do_step(f64::from(n) * h, h, true).expect("step"),
            StepOutcome::Ok
        );
    }
    let mut values = [0.0; 3];
    fmu.get_real(&[VR_TIME, VR_U, VR_Y], &mut values)
        .expect("get");
    assert!(close(values[0], 1.0), "time {}", values[0]);
    assert_eq!(values[1], 2.0);
    let expected_y = f64::from(RESOURCE_GAIN) * 2.0 * 1.0;
    assert!(
        close(values[2], expected_y),
        "y = {} instead of {expected_y}",
        values[2]
    );
    assert!(close(fmu.last_successful_time().expect("status"), 1.0));
    assert!(!fmu.terminated().expect("status"));

    let mut steps = [0];
    fmu.get_integer(&[VR_STEPS], &mut steps).expect("steps");
    assert_eq!(steps[0], 10);

    // A frozen integrator (flag = true) keeps y.
    fmu.set_boolean(&[VR_FLAG], &[true]).expect("set flag");
    let mut flag = [false];
    fmu.get_boolean(&[VR_FLAG], &mut flag).expect("get flag");
    assert!(flag[0]);
    fmu.do_step(1.0, h, true).expect("step");
    let mut y = [0.0];
    fmu.get_real(&[VR_Y], &mut y).expect("get y");
    assert!(close(y[0], expected_y));

    fmu.set_string(&[VR_LABEL], &["joint-1"])
        .expect("set label");
    let mut label = [String::from("old")];
    fmu.get_string(&[VR_LABEL], &mut label).expect("get label");
    assert_eq!(label[0], "joint-1");

    fmu.terminate().expect("terminate");
}

#[test]
fn reset_returns_to_the_instantiated_state() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    fmu.set_real(&[VR_U], &[1.0]).expect("set u");
    fmu.do_step(0.0, 0.5, true).expect("step");
    fmu.reset().expect("reset");
    let mut values = [1.0; 2];
    fmu.get_real(&[VR_Y, VR_U], &mut values).expect("get");
    assert_eq!(values, [0.0, 0.0]);
}

#[test]
fn error_carries_the_formatted_log_message() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("arm");
    fmu.set_real(&[VR_FAIL_AT], &[0.5]).expect("set fail_at");
    let h = 0.25;
    fmu.do_step(0.0, h, true).expect("first step");
    fmu.do_step(0.25, h, true).expect("second step");
    let error = fmu.do_step(0.5, h, true).expect_err("injected failure");

    let expected = "injected 100% failure at t=0.5 in stage-two";
    match &error {
        FmiError::Status {
            instance,
            function,
            status,
            message,
        } => {
            assert_eq!(instance, "arm");
            assert_eq!(*function, "fmi2DoStep");
            assert_eq!(*status, fmi2Status::fmi2Error);
            assert_eq!(message.as_deref(), Some(expected));
        }
        other => panic!("expected Status, got {other}"),
    }
    let text = error.to_string();
    for part in ["fmi2DoStep", "`arm`", "fmi2Error", expected] {
        assert!(text.contains(part), "{part:?} missing in {text:?}");
    }
    assert_eq!(error.status(), Some(fmi2Status::fmi2Error));
    assert_eq!(fmu.last_error_message().as_deref(), Some(expected));

    let logged = fixture.sink.all();
    let entry = logged
        .iter()
        .find(|m| m.status == fmi2Status::fmi2Error)
        .expect("error was logged");
    assert_eq!(
        entry,
        &Logged {
            instance: "arm".into(),
            status: fmi2Status::fmi2Error,
            category: "logStatusError".into(),
            message: expected.into(),
        }
    );
}

#[test]
fn stale_error_messages_are_not_attached_to_later_failures() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("arm");
    let mut out = [0.0];
    let first = fmu
        .get_real(&[99], &mut out)
        .expect_err("unknown value reference");
    assert_eq!(
        first.logged_message(),
        Some("no Real variable with value reference 99")
    );
    // A failure that logs nothing must not pick up the earlier message.
    let silent = fmu
        .get_integer(&[1000], &mut [0])
        .expect_err("silent failure");
    assert_eq!(silent.status(), Some(fmi2Status::fmi2Error));
    assert_eq!(silent.logged_message(), None);
    // The instance still remembers its last error message for diagnostics.
    assert_eq!(
        fmu.last_error_message().as_deref(),
        Some("no Real variable with value reference 99")
    );
    let garbage = fmu
        .deserialize_fmu_state(&[1, 2, 3])
        .expect_err("garbage state");
    assert!(
        garbage
            .logged_message()
            .is_some_and(|m| m.starts_with("serialized state has 3 bytes, expected ")),
        "{garbage}"
    );
}

#[test]
fn long_messages_and_null_categories_are_delivered() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    let long_label: String = "abcdefghij".repeat(700);
    fmu.set_string(&[VR_LABEL], &[long_label.as_str()])
        .expect("set label");
    let logged = fixture.sink.all();

    // fmi2Instantiate logged with a NULL category.
    let hello = logged
        .iter()
        .find(|m| m.message.starts_with("instantiated"))
        .expect("instantiate log");
    assert_eq!(hello.category, "");
    assert_eq!(
        hello.message,
        format!("instantiated with gain {RESOURCE_GAIN}")
    );

    let label = logged
        .iter()
        .find(|m| m.message.starts_with("label set to"))
        .expect("label log");
    assert_eq!(label.message.len(), "label set to ".len() + 7000);
    assert!(label.message.ends_with(&long_label));
    assert_eq!(label.category, "logEvents");
}

#[test]
fn guid_mismatch_reports_the_fmu_message() {
    let fixture = fixture();
    let error = Instance::instantiate(
        Arc::clone(&fixture.lib),
        "wrong",
        "{not-the-guid}",
        &fixture.fmu.resources_uri(),
        false,
        false,
        fixture.sink.clone(),
    )
    .expect_err("GUID mismatch");
    assert!(matches!(error, FmiError::Instantiate { .. }));
    let text = error.to_string();
    assert!(
        text.contains("fmi2Instantiate") && text.contains("`wrong`"),
        "{text}"
    );
    assert!(
        text.contains(&format!(
            "GUID mismatch: expected {GUID}, got {{not-the-guid}}"
        )),
        "{text}"
    );
}

#[test]
fn instantiate_failure_names_the_model_identifier_and_the_library() {
    let fixture = fixture();
    let error = Instance::instantiate(
        Arc::clone(&fixture.lib),
        "wrong",
        "{not-the-guid}",
        &fixture.fmu.resources_uri(),
        false,
        false,
        fixture.sink.clone(),
    )
    .expect_err("GUID mismatch");
    let text = error.to_string();
    let library = fixture.lib.path().display().to_string();
    for part in ["`wrong`", "model identifier `feedthrough`", &library] {
        assert!(text.contains(part), "{part:?} missing in {text:?}");
    }
}

/// An initialised instance whose DoStep misbehaves as `quirk` says (see feedthrough.c).
fn quirky(fixture: &Fixture, quirk: i32, polls: i32) -> Instance {
    let mut fmu = fixture.initialised("async");
    fmu.set_integer(&[VR_QUIRK, VR_POLLS], &[quirk, polls])
        .expect("set quirk");
    fmu
}

fn status_calls(fmu: &mut Instance) -> i32 {
    let mut calls = [0];
    fmu.get_integer(&[VR_STATUS_CALLS], &mut calls)
        .expect("status calls");
    calls[0]
}

#[test]
fn a_pending_step_is_awaited_until_fmi2_get_status_reports_its_end() {
    let fixture = fixture();
    let mut fmu = quirky(&fixture, QUIRK_PENDING, 200);
    fmu.set_real(&[VR_U], &[1.0]).expect("set u");
    for n in 0..3 {
        assert_eq!(
            fmu.do_step(f64::from(n) * 0.5, 0.5, true)
                .expect("an asynchronous step is not a failure"),
            StepOutcome::Ok
        );
    }
    // 200 polls that say fmi2Pending and the one that says fmi2OK, per step.
    assert_eq!(status_calls(&mut fmu), 3 * 201);
    let mut time = [0.0];
    fmu.get_real(&[VR_TIME], &mut time).expect("time");
    assert_eq!(time[0], 1.5);
}

#[test]
fn a_pending_step_that_ends_in_discard_is_a_discard() {
    let fixture = fixture();
    let mut fmu = quirky(&fixture, QUIRK_PENDING_DISCARD, 5);
    assert_eq!(
        fmu.do_step(0.0, 0.5, true).expect("discard is no error"),
        StepOutcome::Discard {
            last_successful_time: Some(0.0),
            terminated: true,
        }
    );
}

#[test]
fn a_pending_step_whose_status_cannot_be_read_is_an_error_saying_so() {
    let fixture = fixture();
    let mut fmu = quirky(&fixture, QUIRK_PENDING_STATUS_FAILS, 0);
    let error = fmu.do_step(0.0, 0.5, true).expect_err("unknown outcome");
    assert!(matches!(error, FmiError::BadResult { .. }), "{error:?}");
    let text = error.to_string();
    for part in [
        "fmi2DoStep",
        "fmi2Pending",
        "fmi2GetStatus(fmi2DoStepStatus)",
        "returned fmi2Error",
        "the step's status is lost",
    ] {
        assert!(text.contains(part), "{part:?} missing in {text:?}");
    }
}

#[test]
fn an_invalid_status_is_named_as_such_and_taken_as_an_error_not_fatal() {
    let fixture = fixture();
    let mut fmu = quirky(&fixture, QUIRK_RETURN_42, 0);
    let error = fmu.do_step(0.0, 0.5, true).expect_err("42 is no success");
    assert!(matches!(error, FmiError::BadResult { .. }), "{error:?}");
    let text = error.to_string();
    for part in ["fmi2DoStep", "the invalid status 42", "returning 42 at t=0"] {
        assert!(text.contains(part), "{part:?} missing in {text:?}");
    }
    assert!(!text.contains("fmi2Fatal"), "{text}");
    // Not fatal: the instance can still be asked for its values (and is freed on drop).
    let mut time = [1.0];
    fmu.get_real(&[VR_TIME], &mut time)
        .expect("get after an error");
}

#[test]
fn a_message_with_an_invalid_status_is_not_shown_as_fatal() {
    let fixture = fixture();
    let mut fmu = quirky(&fixture, QUIRK_LOG_STATUS_9, 0);
    assert_eq!(fmu.do_step(0.0, 0.5, true).expect("step"), StepOutcome::Ok);
    let logged = fixture.sink.all();
    let entry = logged
        .iter()
        .find(|m| m.message.contains("logged with status 9"))
        .expect("the message reached the sink");
    assert_eq!(entry.status, fmi2Status::fmi2Error, "{entry:?}");
    assert!(entry.message.starts_with("[status 9] "), "{entry:?}");
}

#[test]
fn nul_in_arguments_is_refused_before_the_call() {
    let fixture = fixture();
    let error = Instance::instantiate(
        Arc::clone(&fixture.lib),
        "bad\0name",
        GUID,
        &fixture.fmu.resources_uri(),
        false,
        false,
        fixture.sink.clone(),
    )
    .expect_err("NUL in name");
    assert!(matches!(error, FmiError::Argument { .. }));
    let mut fmu = fixture.initialised("plant");
    let error = fmu
        .set_string(&[VR_LABEL], &["a\0b"])
        .expect_err("NUL in value");
    assert!(matches!(
        error,
        FmiError::Argument {
            function: "fmi2SetString",
            ..
        }
    ));
}

#[test]
fn slice_lengths_are_checked_and_empty_calls_succeed() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    let mut two = [0.0; 2];
    let error = fmu
        .get_real(&[VR_Y], &mut two)
        .expect_err("length mismatch");
    match &error {
        FmiError::Argument {
            function, detail, ..
        } => {
            assert_eq!(*function, "fmi2GetReal");
            assert!(detail.contains('1') && detail.contains('2'), "{detail}");
        }
        other => panic!("expected Argument, got {other}"),
    }
    assert!(fmu.set_real(&[VR_U, VR_Y], &[1.0]).is_err());
    assert!(fmu.get_integer(&[], &mut [0]).is_err());
    assert!(fmu.set_boolean(&[VR_FLAG], &[]).is_err());
    assert!(fmu.get_string(&[VR_LABEL], &mut []).is_err());

    fmu.get_real(&[], &mut []).expect("nvr = 0");
    fmu.set_real(&[], &[]).expect("nvr = 0");
    fmu.get_boolean(&[], &mut []).expect("nvr = 0");
    fmu.set_string::<&str>(&[], &[]).expect("nvr = 0");
}

#[test]
fn many_booleans_cross_the_stack_buffer_in_chunks() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    let vrs = [VR_FLAG; 150];
    let values: Vec<bool> = (0..150).map(|i| i == 149).collect();
    fmu.set_boolean(&vrs, &values).expect("set");
    let mut out = [false; 150];
    fmu.get_boolean(&vrs, &mut out).expect("get");
    // The last value written wins; every read returns it.
    assert!(out.iter().all(|v| *v));
}

#[test]
fn discard_reports_last_successful_time_and_termination() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    fmu.set_real(&[VR_DISCARD_AT], &[0.2]).expect("set");
    assert_eq!(fmu.do_step(0.0, 0.2, true).expect("step"), StepOutcome::Ok);
    assert_eq!(
        fmu.do_step(0.2, 0.2, true)
            .expect("discard is not an error"),
        StepOutcome::Discard {
            last_successful_time: Some(0.2),
            terminated: true,
        }
    );
}

#[test]
fn fatal_stops_all_further_calls() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("doomed");
    let mut sibling = fixture.initialised("sibling");
    fmu.set_real(&[VR_FATAL_AT], &[0.0]).expect("set");
    let error = fmu.do_step(0.0, 0.1, true).expect_err("fatal");
    assert_eq!(error.status(), Some(fmi2Status::fmi2Fatal));
    assert_eq!(error.logged_message(), Some("injected fatal at t=0"));

    let mut y = [0.0];
    let refused = fmu
        .get_real(&[VR_Y], &mut y)
        .expect_err("no calls after fatal");
    assert!(refused.to_string().contains("not called"), "{refused}");
    // Fatal applies to every instance of the FMU.
    let refused = sibling
        .get_real(&[VR_Y], &mut y)
        .expect_err("sibling is unusable too");
    assert_eq!(refused.status(), Some(fmi2Status::fmi2Fatal));
    assert!(refused.to_string().contains("not called"), "{refused}");
    let refused = sibling.set_real(&[VR_U], &[1.0]).expect_err("no set");
    assert_eq!(refused.status(), Some(fmi2Status::fmi2Fatal));
    let refused = sibling.do_step(0.0, 0.1, true).expect_err("no step");
    assert_eq!(refused.status(), Some(fmi2Status::fmi2Fatal));
    // Dropping must not call fmi2FreeInstance (and must not crash).
    drop(fmu);
    drop(sibling);
}

#[test]
fn two_instances_are_independent() {
    let fixture = fixture();
    let mut left = fixture.initialised("left");
    let mut right = fixture.initialised("right");
    left.set_real(&[VR_U], &[1.0]).expect("set");
    right.set_real(&[VR_U], &[-4.0]).expect("set");
    for n in 0..4 {
        let t = f64::from(n) * 0.25;
        left.do_step(t, 0.25, true).expect("step");
        right.do_step(t, 0.25, true).expect("step");
    }
    let (mut yl, mut yr) = ([0.0], [0.0]);
    left.get_real(&[VR_Y], &mut yl).expect("get");
    right.get_real(&[VR_Y], &mut yr).expect("get");
    let gain = f64::from(RESOURCE_GAIN);
    assert!(
        close(yl[0], gain) && close(yr[0], -4.0 * gain),
        "{yl:?} {yr:?}"
    );

    // Messages are routed per instance.
    let _ = right.get_real(&[42], &mut yr);
    assert!(left.last_error_message().is_none());
    assert!(right.last_error_message().is_some_and(|m| m.contains("42")));
}

#[test]
fn instances_keep_the_library_loaded_and_move_between_threads() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("mover");
    let lib = Arc::downgrade(&fixture.lib);
    drop(fixture.lib);
    assert!(
        lib.upgrade().is_some(),
        "the instance must hold the library"
    );
    let handle = std::thread::spawn(move || {
        fmu.set_real(&[VR_U], &[1.0]).expect("set");
        fmu.do_step(0.0, 1.0, true).expect("step");
        let mut y = [0.0];
        fmu.get_real(&[VR_Y], &mut y).expect("get");
        y[0]
    });
    let y = handle.join().expect("thread");
    assert!(close(y, f64::from(RESOURCE_GAIN)));
    assert!(
        lib.upgrade().is_none(),
        "the library must be closed with its last instance"
    );
}

#[test]
fn fmu_state_round_trips_through_get_set_and_serialization() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    fmu.set_real(&[VR_U], &[1.0]).expect("set");
    fmu.do_step(0.0, 0.5, true).expect("step");
    let saved = fmu.get_fmu_state().expect("get state");
    let bytes = fmu.serialize_fmu_state(&saved).expect("serialize");
    assert!(
        bytes.starts_with(&0x4654_5331u32.to_ne_bytes()),
        "state magic missing"
    );

    let read_y = |fmu: &mut Instance| {
        let mut y = [0.0];
        fmu.get_real(&[VR_Y], &mut y).expect("get y");
        y[0]
    };
    let y_saved = read_y(&mut fmu);
    fmu.do_step(0.5, 0.5, true).expect("step");
    assert!(!close(read_y(&mut fmu), y_saved));

    fmu.set_fmu_state(&saved).expect("set state");
    assert!(close(read_y(&mut fmu), y_saved));
    fmu.free_fmu_state(saved).expect("free state");

    fmu.do_step(0.5, 0.5, true).expect("step");
    let restored = fmu.deserialize_fmu_state(&bytes).expect("deserialize");
    fmu.set_fmu_state(&restored).expect("set state");
    assert!(close(read_y(&mut fmu), y_saved));
    // A state dropped without free_fmu_state is freed later by the instance.
    drop(restored);
    let again = fmu.get_fmu_state().expect("get state");

    // A state of one instance cannot be applied to another.
    let mut other = fixture.initialised("other");
    let error = other.set_fmu_state(&again).expect_err("foreign state");
    assert!(
        error.to_string().contains("belongs to instance `plant`"),
        "{error}"
    );

    // The state keeps the component alive past the instance.
    drop(fmu);
    drop(again);
}

#[test]
fn fmu_state_is_saved_into_an_existing_state_in_place() {
    let fixture = fixture();
    let mut fmu = fixture.initialised("plant");
    let read_y = |fmu: &mut Instance| {
        let mut y = [0.0];
        fmu.get_real(&[VR_Y], &mut y).expect("get y");
        y[0]
    };
    fmu.set_real(&[VR_U], &[1.0]).expect("set");
    let mut state = fmu.get_fmu_state().expect("get state");
    let y_first = read_y(&mut fmu);
    // Saved into twice: the state is the newest point, not the first.
    fmu.do_step(0.0, 0.5, true).expect("step");
    fmu.get_fmu_state_into(&mut state).expect("save into");
    fmu.do_step(0.5, 0.5, true).expect("step");
    fmu.get_fmu_state_into(&mut state).expect("save into again");
    let y_saved = read_y(&mut fmu);
    assert_ne!(y_saved, y_first);
    let bytes = fmu.serialize_fmu_state(&state).expect("serialize");
    fmu.do_step(1.0, 0.5, true).expect("step");
    let y_next = read_y(&mut fmu);
    assert_ne!(y_next, y_saved);

    fmu.set_fmu_state(&state).expect("set state");
    assert_eq!(read_y(&mut fmu).to_bits(), y_saved.to_bits());
    // The same bytes as a state taken afresh at that point, and the same next step.
    let fresh = fmu.get_fmu_state().expect("get state");
    assert_eq!(fmu.serialize_fmu_state(&fresh).expect("serialize"), bytes);
    fmu.free_fmu_state(fresh).expect("free");
    fmu.do_step(1.0, 0.5, true).expect("step");
    assert_eq!(read_y(&mut fmu).to_bits(), y_next.to_bits());

    // Only the owner may save into a state.
    let mut other = fixture.initialised("other");
    let error = other
        .get_fmu_state_into(&mut state)
        .expect_err("foreign state");
    assert!(
        error.to_string().contains("belongs to instance `plant`"),
        "{error}"
    );
    fmu.set_fmu_state(&state).expect("still the plant's");
    assert_eq!(read_y(&mut fmu).to_bits(), y_saved.to_bits());
    fmu.free_fmu_state(state).expect("free");
}

#[test]
fn error_messages_of_other_instances_are_not_attached_to_a_failure() {
    let fixture = fixture();
    let mut noisy = fixture.initialised("noisy");
    let mut quiet = fixture.initialised("quiet");
    let mut out = [0.0];
    noisy.get_real(&[99], &mut out).expect_err("logged failure");
    // The error count is shared by the instances of a library; the message is not.
    let silent = quiet
        .get_integer(&[1000], &mut [0])
        .expect_err("silent failure");
    assert_eq!(silent.logged_message(), None);
    assert_eq!(
        quiet
            .get_real(&[99], &mut out)
            .expect_err("logged failure")
            .logged_message(),
        Some("no Real variable with value reference 99")
    );
    let silent = noisy
        .get_integer(&[1000], &mut [0])
        .expect_err("silent failure");
    assert_eq!(silent.logged_message(), None);
}

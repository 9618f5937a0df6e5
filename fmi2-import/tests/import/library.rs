//! Loading the shared library of an FMU.

use std::fs;

use fmi2_import::{ExtractLimits, ExtractedFmu, Fmi2Library, FmiError};

use crate::common::{
    MODEL_IDENTIFIER, Variant, compiled_library, fixture, model_description, write_fmu, write_zip,
};

#[test]
fn complete_library_loads_and_reports_version() {
    let fixture = fixture();
    assert_eq!(fixture.lib.version(), "2.0");
    assert_eq!(fixture.lib.types_platform(), "default");
    assert_eq!(
        fixture.lib.path(),
        fixture.fmu.binary_path(MODEL_IDENTIFIER)
    );
}

#[test]
fn missing_binary_names_the_fmu_and_the_expected_path() {
    let work = tempfile::tempdir().expect("work dir");
    let path = work.path().join("nobinary.fmu");
    let description = model_description();
    write_zip(&path, &[("modelDescription.xml", description.as_bytes())]);
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let error = Fmi2Library::load_from_fmu(&fmu, MODEL_IDENTIFIER).expect_err("no binary");
    assert!(matches!(error, FmiError::Load { .. }));
    let text = error.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(text.contains("binaries/linux64/feedthrough.so"), "{text}");
    assert!(text.contains("no binaries/ directory"), "{text}");
}

/// The load error for an FMU with `entries` besides its model description.
fn load_error(file: &str, entries: &[(&str, &[u8])]) -> (String, String) {
    let work = tempfile::tempdir().expect("work dir");
    let path = work.path().join(file);
    let description = model_description();
    let mut all = vec![("modelDescription.xml", description.as_bytes())];
    all.extend_from_slice(entries);
    write_zip(&path, &all);
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let error = Fmi2Library::load_from_fmu(&fmu, MODEL_IDENTIFIER).expect_err("no binary");
    assert!(matches!(error, FmiError::Load { .. }), "{error:?}");
    (error.to_string(), path.display().to_string())
}

#[test]
fn a_binary_named_in_another_case_is_named_as_such() {
    let (text, fmu) = load_error(
        "wrongcase.fmu",
        &[("binaries/linux64/Feedthrough.so", b"\x7fELF")],
    );
    assert!(text.contains(&fmu), "{text}");
    assert!(
        text.contains(
            "binaries/linux64 has Feedthrough.so; the modelIdentifier `feedthrough` needs \
             feedthrough.so"
        ),
        "{text}"
    );
}

#[test]
fn a_directory_in_place_of_the_binary_is_named_as_such() {
    let (text, _) = load_error(
        "bindir.fmu",
        &[("binaries/linux64/feedthrough.so/inner.txt", b"x")],
    );
    assert!(
        text.contains("binaries/linux64/feedthrough.so is a directory"),
        "{text}"
    );
    assert!(!text.contains("missing"), "{text}");
}

#[test]
fn a_missing_binary_lists_what_the_platform_directory_has_bounded() {
    let names: Vec<String> = (0..12)
        .map(|n| format!("binaries/linux64/m{n:02}.so"))
        .collect();
    let entries: Vec<(&str, &[u8])> = names.iter().map(|n| (n.as_str(), &b"x"[..])).collect();
    let (text, _) = load_error("others.fmu", &entries);
    assert!(
        text.contains(
            "binaries/linux64/feedthrough.so is missing: binaries/linux64/ has m00.so, m01.so, \
             m02.so, m03.so, m04.so, m05.so, m06.so, m07.so and 4 more"
        ),
        "{text}"
    );
    let (text, _) = load_error("win.fmu", &[("binaries/win64/feedthrough.dll", b"MZ")]);
    assert!(
        text.contains("binaries/ has no linux64/ directory, only win64"),
        "{text}"
    );
}

#[test]
fn a_types_platform_other_than_default_is_refused_at_load() {
    let work = tempfile::tempdir().expect("work dir");
    let path = write_fmu(work.path(), Variant::WeirdTypesPlatform);
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let error = Fmi2Library::load_from_fmu(&fmu, MODEL_IDENTIFIER).expect_err("other C types");
    assert!(matches!(error, FmiError::Load { .. }), "{error:?}");
    let text = error.to_string();
    for part in [
        path.display().to_string().as_str(),
        "feedthrough.so",
        "fmi2GetTypesPlatform() returned \"x86_64-weird\"",
        "\"default\"",
    ] {
        assert!(text.contains(part), "{part:?} missing in {text:?}");
    }
}

#[test]
fn a_missing_required_symbol_is_named() {
    let work = tempfile::tempdir().expect("work dir");
    let path = write_fmu(work.path(), Variant::WithoutReset);
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let error = Fmi2Library::load_from_fmu(&fmu, MODEL_IDENTIFIER).expect_err("symbol missing");
    match &error {
        FmiError::Symbol { symbol, reason, .. } => {
            assert_eq!(*symbol, "fmi2Reset");
            assert!(!reason.is_empty());
        }
        other => panic!("expected Symbol, got {other}"),
    }
    let text = error.to_string();
    assert!(
        text.contains(&path.display().to_string()) && text.contains("fmi2Reset"),
        "{text}"
    );
}

/// A library without the functions only capabilities need (FMI 2.0 asks for them, some tools
/// leave them out, fmpy runs such FMUs) loads and steps; a call of a missing one is an error
/// that says the library does not export it, and a step still works after it.
#[test]
fn a_library_without_the_capability_functions_loads_and_says_what_is_missing() {
    let work = tempfile::tempdir().expect("work dir");
    let path = write_fmu(work.path(), Variant::WithoutOptional);
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let lib = Fmi2Library::load_from_fmu(&fmu, MODEL_IDENTIFIER).expect("loads");
    let mut missing = lib.missing_functions().to_vec();
    missing.sort_unstable();
    assert_eq!(
        missing,
        [
            "fmi2CancelStep",
            "fmi2DeSerializeFMUstate",
            "fmi2FreeFMUstate",
            "fmi2GetBooleanStatus",
            "fmi2GetDirectionalDerivative",
            "fmi2GetFMUstate",
            "fmi2GetIntegerStatus",
            "fmi2GetRealOutputDerivatives",
            "fmi2GetRealStatus",
            "fmi2GetStatus",
            "fmi2GetStringStatus",
            "fmi2SerializeFMUstate",
            "fmi2SerializedFMUstateSize",
            "fmi2SetFMUstate",
            "fmi2SetRealInputDerivatives",
        ]
    );
    assert!(fixture().lib.missing_functions().is_empty());

    let lib = std::sync::Arc::new(lib);
    let mut instance = fmi2_import::Instance::instantiate(
        lib,
        "minimal",
        crate::common::GUID,
        &fmu.resources_uri(),
        false,
        false,
        std::sync::Arc::new(fmi2_import::StderrSink),
    )
    .expect("instantiate");
    instance.setup_experiment(None, 0.0, None).expect("setup");
    instance.enter_initialization_mode().expect("enter");
    instance.exit_initialization_mode().expect("exit");
    let error = instance.get_fmu_state().expect_err("no fmi2GetFMUstate");
    let text = error.to_string();
    assert!(
        text.contains("fmi2GetFMUstate") && text.contains("does not export fmi2GetFMUstate"),
        "{text}"
    );
    instance
        .set_real(&[crate::common::VR_U], &[2.0])
        .expect("set");
    assert_eq!(
        instance.do_step(0.0, 0.1, true).expect("step"),
        fmi2_import::StepOutcome::Ok
    );
    let mut y = [0.0];
    instance
        .get_real(&[crate::common::VR_Y], &mut y)
        .expect("get");
    assert!(y[0] != 0.0, "the step ran: y = {}", y[0]);
}

#[test]
fn non_elf_binary_reports_dlerror_text() {
    let work = tempfile::tempdir().expect("work dir");
    let path = work.path().join("garbage.fmu");
    let description = model_description();
    write_zip(
        &path,
        &[
            ("modelDescription.xml", description.as_bytes()),
            (
                "binaries/linux64/feedthrough.so",
                b"not an ELF file, just text padding it out",
            ),
        ],
    );
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let error = Fmi2Library::load_from_fmu(&fmu, MODEL_IDENTIFIER).expect_err("garbage binary");
    match &error {
        // Refused before dlopen, which says "invalid ELF header" or "file too short".
        FmiError::Load { reason, .. } => assert!(
            reason.starts_with("not a loadable 64-bit ELF library (")
                && reason.ends_with("; 41 bytes"),
            "{reason}"
        ),
        other => panic!("expected Load, got {other}"),
    }
    let text = error.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(text.contains("binaries/linux64/feedthrough.so"), "{text}");
}

#[test]
fn a_truncated_binary_is_refused_before_dlopen_maps_past_its_end() {
    // dlopen of a binary cut in half maps segments beyond the end of the file; the first touch
    // of such a page raised SIGBUS in this process.
    let whole = fs::read(compiled_library(Variant::Complete)).expect("read the compiled library");
    let (text, path) = load_error(
        "truncated.fmu",
        &[("binaries/linux64/feedthrough.so", &whole[..whole.len() / 2])],
    );
    assert!(
        text.contains("the file is truncated: a loadable segment spans bytes"),
        "{text}"
    );
    assert!(
        text.contains(&format!("of a {}-byte file", whole.len() / 2)),
        "{text}"
    );
    assert!(text.contains(&path), "{text}");
}

#[test]
fn model_identifier_must_name_a_file_inside_the_platform_directory() {
    let fixture = fixture();
    for bad in [
        "",
        "../feedthrough",
        "feed through",
        "a/b",
        "..",
        ".hidden",
        "a\\b",
    ] {
        let error = Fmi2Library::load_from_fmu(&fixture.fmu, bad).expect_err("bad identifier");
        assert!(matches!(error, FmiError::Load { .. }), "{bad:?}: {error}");
        assert!(
            error.to_string().contains("cannot name a library file"),
            "{bad:?}: {error}"
        );
    }
}

/// Binary FMUs of real tools use `-` and `.` in the model identifier
/// (`watertankController-Standalone`, `reversed.fmu`); FMI asks for a C identifier, but the
/// library is found by its file name, and fmpy loads them.
#[test]
fn a_model_identifier_with_dashes_and_dots_loads() {
    let work = tempfile::tempdir().expect("work dir");
    let path = work.path().join("dashed.fmu");
    let binary = fs::read(crate::common::compiled_library(Variant::Complete)).expect("binary");
    let description = model_description().replace(
        &format!("modelIdentifier=\"{MODEL_IDENTIFIER}\""),
        "modelIdentifier=\"feed-through.v1\"",
    );
    assert!(description.contains("feed-through.v1"));
    write_zip(
        &path,
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/linux64/feed-through.v1.so", &binary),
        ],
    );
    let fmu = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    let lib = Fmi2Library::load_from_fmu(&fmu, "feed-through.v1").expect("loads");
    assert_eq!(lib.version(), "2.0");
}

#[test]
fn direct_load_of_a_missing_path_fails_with_dlerror() {
    let work = tempfile::tempdir().expect("work dir");
    let missing = work.path().join("nothing.so");
    let error = Fmi2Library::load(&missing).expect_err("missing library");
    let text = error.to_string();
    assert!(text.contains(&missing.display().to_string()), "{text}");
    assert!(!fs::exists(&missing).expect("stat"));
}

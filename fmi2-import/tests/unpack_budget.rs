//! One budget of unpacked bytes for the whole process (`fmi2_import::MAX_LIVE_BYTES`): each
//! archive has its own cap, but an `.ssp` holds FMUs that are zips themselves and a system may
//! unpack one FMU many times, so a file of a few megabytes could otherwise fill the disk. Its own
//! test binary: the budget is the process's.

use fmi2_import::{ExtractLimits, ExtractedFmu, ImportError, MAX_LIVE_BYTES, Reservation};

/// The budget is the process's: the tests of this binary take turns.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn turn() -> std::sync::MutexGuard<'static, ()> {
    TURN.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

#[path = "c_fmu/fixture.rs"]
#[allow(dead_code, reason = "only the zip helper is used here")]
mod fixture;

#[test]
fn archives_unpacked_together_share_one_budget_given_back_on_drop() {
    let _turn = turn();
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("small.fmu");
    let payload = vec![7u8; 64 * 1024];
    fixture::write_zip(
        &path,
        &[
            ("modelDescription.xml", b"<fmiModelDescription/>".as_slice()),
            ("resources/data.bin", &payload),
        ],
    );
    let first = ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract");
    assert!(first.bytes() >= payload.len() as u64);
    // Everything but a few bytes taken: the next archive does not fit.
    let held = Reservation::take(MAX_LIVE_BYTES - first.bytes() - 1000).expect("the rest");
    let error = ExtractedFmu::extract(&path, &ExtractLimits::default())
        .expect_err("over the process's budget");
    assert!(
        matches!(error, ImportError::LimitExceeded { .. })
            && error
                .to_string()
                .contains("all archives this process has unpacked"),
        "{error}"
    );
    // Reading the description unpacks nothing, so it needs no budget.
    assert_eq!(
        fmi2_import::read_model_description_xml(&path, &ExtractLimits::default())
            .expect("read without unpacking"),
        "<fmiModelDescription/>"
    );
    // An FMU without binaries/ has nothing to copy.
    let shared = std::sync::Arc::new(first);
    assert!(
        ExtractedFmu::binaries_copy(&shared).is_err(),
        "no binaries/ to copy"
    );
    drop(held);
    let again =
        ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("the budget was given back");
    drop((again, shared));
    assert!(
        Reservation::take(MAX_LIVE_BYTES).is_some(),
        "everything given back"
    );
}

/// Reading the description alone checks the archive as unpacking would: a `./` spelling is the
/// same file, and an unsafe entry anywhere refuses the archive.
#[test]
fn the_description_is_read_from_an_archive_unpacking_would_accept_and_only_from_one() {
    let _turn = turn();
    let dir = tempfile::tempdir().expect("dir");
    let read = |name: &str, entries: &[(&str, &[u8])]| {
        let path = dir.path().join(name);
        fixture::write_zip(&path, entries);
        (
            fmi2_import::read_model_description_xml(&path, &ExtractLimits::default()),
            ExtractedFmu::extract(&path, &ExtractLimits::default()).map(|_| ()),
        )
    };
    let (text, unpacked) = read(
        "dot.fmu",
        &[(
            "./modelDescription.xml",
            b"<fmiModelDescription/>".as_slice(),
        )],
    );
    assert_eq!(text.expect("a ./ spelling"), "<fmiModelDescription/>");
    assert!(unpacked.is_ok());
    for (name, entries) in [
        (
            "slip.fmu",
            vec![
                ("modelDescription.xml", b"<a/>".as_slice()),
                ("../evil", b"x".as_slice()),
            ],
        ),
        (
            "twice.fmu",
            vec![
                ("modelDescription.xml", b"<a/>".as_slice()),
                ("./modelDescription.xml", b"<b/>".as_slice()),
            ],
        ),
    ] {
        let (text, unpacked) = read(name, &entries);
        assert!(
            matches!(text, Err(ImportError::UnsafeEntry { .. })),
            "{name}: {text:?}"
        );
        assert!(unpacked.is_err(), "{name}: unpacking refuses it too");
    }
    let (text, _) = read("none.fmu", &[("resources/x", b"x".as_slice())]);
    assert!(matches!(text, Err(ImportError::Missing { .. })), "{text:?}");
}

/// A copy of a copy (a third in-process instance of a once-per-process FMU) still finds the
/// first unpacking's description and resources.
#[test]
fn a_copy_of_a_copy_shares_the_first_unpacking() {
    let _turn = turn();
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("copied.fmu");
    fixture::write_zip(
        &path,
        &[
            ("modelDescription.xml", b"<fmiModelDescription/>".as_slice()),
            ("binaries/linux64/m.so", b"not really".as_slice()),
            ("resources/table.csv", b"1,2".as_slice()),
        ],
    );
    let first = std::sync::Arc::new(
        ExtractedFmu::extract(&path, &ExtractLimits::default()).expect("extract"),
    );
    let second = std::sync::Arc::new(ExtractedFmu::binaries_copy(&first).expect("copy"));
    let third = ExtractedFmu::binaries_copy(&second).expect("copy of the copy");
    for copy in [&*second, &third] {
        assert!(copy.dir().join("binaries/linux64/m.so").is_file());
        assert!(!copy.dir().join("resources").exists());
        assert_eq!(copy.resources_uri(), first.resources_uri());
        assert_eq!(
            copy.model_description_xml().expect("description"),
            "<fmiModelDescription/>"
        );
        assert!(copy.bytes() >= 10, "the copied binary is counted");
    }
    // The copies keep the first unpacking's files alive after its own handle is gone.
    let resources = first.dir().join("resources/table.csv");
    drop((first, second));
    assert!(resources.is_file());
    drop(third);
    assert!(!resources.exists());
}

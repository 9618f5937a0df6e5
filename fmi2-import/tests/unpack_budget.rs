//! One budget of unpacked bytes for the whole process (`fmi2_import::MAX_LIVE_BYTES`): each
//! archive has its own cap, but an `.ssp` holds FMUs that are zips themselves and a system may
//! unpack one FMU many times, so a file of a few megabytes could otherwise fill the disk. Its own
//! test binary: the budget is the process's.

use fmi2_import::{ExtractLimits, ExtractedFmu, ImportError, MAX_LIVE_BYTES, Reservation};

#[path = "c_fmu/fixture.rs"]
#[allow(dead_code, reason = "only the zip helper is used here")]
mod fixture;

#[test]
fn archives_unpacked_together_share_one_budget_given_back_on_drop() {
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

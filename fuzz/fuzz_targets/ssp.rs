//! Arbitrary text as a SystemStructure.ssd for the SSP reader: it must return `Ok` or `Err`, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|text: &str| {
    // read_ssd resolves component sources against the file's directory and requires them to exist, so the
    // directory holds the two FMU names the corpus uses.
    let Ok(dir) = tempfile::tempdir() else { return };
    for name in ["HydraulicRobot.fmu", "AdaptiveController.fmu"] {
        let _ = std::fs::File::create(dir.path().join(name));
    }
    let path = dir.path().join("SystemStructure.ssd");
    let Ok(mut f) = std::fs::File::create(&path) else {
        return;
    };
    if f.write_all(text.as_bytes()).is_err() {
        return;
    }
    drop(f);
    let _ = orchestrator::ssp::read_ssd(&path);
});

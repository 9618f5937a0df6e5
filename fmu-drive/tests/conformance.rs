//! The export layer's conformance kit on the HydraulicDrive FMU: every FMI entry point in every reachable
//! state, NULL and bad arguments, FMU-state ownership and leaks, logging, Reset, threads.

use fmi2_export::conformance::{self, Config};
use fmu_drive::fmu::{HydraulicDriveFmu, vr};

#[test]
fn passes_the_conformance_kit() {
    let cfg = Config::<HydraulicDriveFmu>::derive();
    assert_eq!((cfg.input, cfg.output), (vr::U[0], vr::TAU[0]));
    let report = conformance::run_with(&cfg);
    assert!(report.total() > 300, "{report:?}");
}

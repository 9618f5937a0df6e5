//! The export layer's conformance kit on the Arm FMU: every FMI entry point in every reachable
//! state, NULL and bad arguments, FMU-state ownership and leaks, logging, Reset, threads.

use fmi2_export::conformance::{self, Config};
use fmu_arm::fmu::{ArmFmu, vr};

#[test]
fn passes_the_conformance_kit() {
    let cfg = Config::<ArmFmu>::derive();
    assert_eq!((cfg.input, cfg.output), (vr::TAU[0], vr::Q[0]));
    let report = conformance::run_with(&cfg);
    assert!(report.total() > 300, "{report:?}");
}

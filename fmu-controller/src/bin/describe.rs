//! `describe-controller DIR`: writes the `AdaptiveController` FMU's modelDescription.xml and
//! documentation/index.html into DIR, from the same table the shared library is built from.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use fmi2_export::CoSimModel;
use fmu_controller::fmu::AdaptiveControllerFmu;

fn main() -> ExitCode {
    fmi2_export::description::describe_main(&<AdaptiveControllerFmu as CoSimModel>::INFO)
}

//! `describe-drive DIR`: writes the HydraulicDrive FMU's modelDescription.xml and documentation/index.html into
//! DIR (used by the packager; generated from the same table the shared library is built from).
#![forbid(unsafe_code)]

use fmi2_export::CoSimModel;
use fmu_drive::fmu::HydraulicDriveFmu;
use std::process::ExitCode;

fn main() -> ExitCode {
    fmi2_export::description::describe_main(&<HydraulicDriveFmu as CoSimModel>::INFO)
}

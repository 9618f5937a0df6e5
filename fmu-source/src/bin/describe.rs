//! `describe-source DIR`: writes the VoltageSource FMU's modelDescription.xml and
//! documentation/index.html into DIR (used by the packager; generated from the same table the
//! shared library is built from).
#![forbid(unsafe_code)]

use fmi2_export::CoSimModel;
use fmu_source::VoltageSource;
use std::process::ExitCode;

fn main() -> ExitCode {
    fmi2_export::description::describe_main(&<VoltageSource as CoSimModel>::INFO)
}

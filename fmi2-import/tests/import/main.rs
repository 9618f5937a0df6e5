//! Integration tests of the importer against a small C FMU built by the tests themselves
//! (tests/c_fmu/feedthrough.c); no external FMUs are needed.

mod archive;
mod common;
mod hot_path;
mod instance;
mod library;

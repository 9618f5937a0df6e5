//! Building blocks of the C test FMUs, shared by the `fmi2-import` and `orchestrator` test
//! fixtures (each includes this file with `#[path]`): compiling a C file into a shared library
//! and zipping entries into an `.fmu`.

use std::fs;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

/// Compiles `source` with `cc <flags> -o … <source> <libs>` into `<out_dir>/<stem>.so`.
pub fn compile_c_library(
    source: &Path,
    out_dir: &Path,
    stem: &str,
    flags: &[&str],
    libs: &[&str],
) -> PathBuf {
    fs::create_dir_all(out_dir).expect("create test output directory");
    // Compile to a per-process name and rename, so concurrent test runs never see half a file.
    let staging = out_dir.join(format!("{stem}.{}.so", std::process::id()));
    let status = Command::new("cc")
        .args(flags)
        .arg("-o")
        .arg(&staging)
        .arg(source)
        .args(libs)
        .status()
        .expect("run cc");
    assert!(status.success(), "cc failed on {}", source.display());
    let target = out_dir.join(format!("{stem}.so"));
    fs::rename(&staging, &target).expect("rename compiled FMU binary");
    target
}

/// Writes a zip with the given (name, content) entries, deflated.
pub fn write_zip(path: &Path, entries: &[(&str, &[u8])]) {
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    for (name, content) in entries {
        zip.start_file(*name, options).expect("start zip entry");
        zip.write_all(content).expect("write zip entry");
    }
    let bytes = zip.finish().expect("finish zip").into_inner();
    fs::write(path, bytes).expect("write .fmu");
}

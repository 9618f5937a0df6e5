//! Packaging: cdylib + generated XML + documentation → `.fmu`; the paper system → `.ssp`.

use crate::{cargo, root, run};
use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// One FMU this workspace builds.
struct Model {
    /// Cargo package.
    package: &'static str,
    /// Library target name (cargo writes `lib<lib>.so`).
    lib: &'static str,
    /// The `describe` binary of the package.
    describe: &'static str,
    /// modelIdentifier = file stem of the FMU and of the shared library inside it.
    identifier: &'static str,
}

const MODELS: [Model; 2] = [
    Model {
        package: "fmu-plant",
        lib: "fmu_plant",
        describe: "describe-plant",
        identifier: "HydraulicRobot",
    },
    Model {
        package: "fmu-controller",
        lib: "fmu_controller",
        describe: "describe-controller",
        identifier: "AdaptiveController",
    },
];

/// Where the packaged FMUs go.
pub fn out_dir() -> PathBuf {
    root().join("target").join("fmu")
}

/// Builds and packages every FMU, then the paper system. Returns the written files.
pub fn package_all() -> Result<Vec<PathBuf>> {
    let mut build = cargo();
    build.args(["build", "--release"]);
    for m in &MODELS {
        build.args(["-p", m.package]);
    }
    run(&mut build)?;
    let release = root().join("target").join("release");
    let out = out_dir();
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    for m in &MODELS {
        let fmu = out.join(format!("{}.fmu", m.identifier));
        package(m, &release, &fmu)?;
        eprintln!("xtask: wrote {}", fmu.display());
        written.push(fmu);
    }
    let ssd = root().join("systems").join("paper.ssd");
    if ssd.exists() {
        let ssp = out.join("paper.ssp");
        package_ssp(&ssd, &written, &ssp)?;
        eprintln!("xtask: wrote {}", ssp.display());
        written.push(ssp);
    }
    Ok(written)
}

fn options() -> SimpleFileOptions {
    // Deflate, set explicitly: FMI allows only store or deflate.
    SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644)
}

fn package(m: &Model, release: &Path, fmu: &Path) -> Result<()> {
    let stage = release.join(format!("{}-describe", m.identifier));
    let _ = std::fs::remove_dir_all(&stage);
    run(std::process::Command::new(release.join(m.describe)).arg(&stage))?;
    let so = release.join(format!("lib{}.so", m.lib));
    if !so.exists() {
        bail!("{} was not built", so.display());
    }
    let file =
        std::fs::File::create(fmu).with_context(|| format!("cannot create {}", fmu.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let entries: [(String, PathBuf); 3] = [
        (
            "modelDescription.xml".into(),
            stage.join("modelDescription.xml"),
        ),
        (format!("binaries/linux64/{}.so", m.identifier), so),
        (
            "documentation/index.html".into(),
            stage.join("documentation").join("index.html"),
        ),
    ];
    for (name, path) in entries {
        let bytes =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        zip.start_file(name.as_str(), options())?;
        zip.write_all(&bytes)?;
    }
    zip.finish()
        .with_context(|| format!("cannot finish {}", fmu.display()))?;
    Ok(())
}

fn package_ssp(ssd: &Path, fmus: &[PathBuf], ssp: &Path) -> Result<()> {
    let file =
        std::fs::File::create(ssp).with_context(|| format!("cannot create {}", ssp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    zip.start_file("SystemStructure.ssd", options())?;
    zip.write_all(&std::fs::read(ssd).with_context(|| format!("cannot read {}", ssd.display()))?)?;
    for fmu in fmus {
        let name = fmu
            .file_name()
            .and_then(|n| n.to_str())
            .context("FMU path without a file name")?;
        zip.start_file(format!("resources/{name}").as_str(), options())?;
        zip.write_all(&std::fs::read(fmu)?)?;
    }
    zip.finish()?;
    Ok(())
}

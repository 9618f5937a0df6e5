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
    /// Also packaged as FMI 3.0 (not the split plant's FMUs, which interpolate their inputs: FMI 3.0
    /// Co-Simulation has no input derivatives).
    fmi3: bool,
}

const MODELS: [Model; 5] = [
    Model {
        package: "fmu-plant",
        lib: "fmu_plant",
        describe: "describe-plant",
        identifier: "HydraulicRobot",
        fmi3: true,
    },
    Model {
        package: "fmu-controller",
        lib: "fmu_controller",
        describe: "describe-controller",
        identifier: "AdaptiveController",
        fmi3: true,
    },
    Model {
        package: "fmu-drive",
        lib: "fmu_drive",
        describe: "describe-drive",
        identifier: "HydraulicDrive",
        fmi3: false,
    },
    Model {
        package: "fmu-arm",
        lib: "fmu_arm",
        describe: "describe-arm",
        identifier: "Arm",
        fmi3: false,
    },
    Model {
        package: "fmu-source",
        lib: "fmu_source",
        describe: "describe-source",
        identifier: "VoltageSource",
        fmi3: true,
    },
];

/// The packaged systems: the `.ssd` under `systems/`, the `.ssp` under `target/fmu/`, and the FMUs
/// (model identifiers) it carries under `resources/`.
const SYSTEMS: [(&str, &str, &[&str]); 4] = [
    (
        "paper.ssd",
        "paper.ssp",
        &["HydraulicRobot", "AdaptiveController"],
    ),
    (
        "split.ssd",
        "split.ssp",
        &["VoltageSource", "HydraulicDrive", "Arm"],
    ),
    (
        "openloop.ssd",
        "openloop.ssp",
        &["VoltageSource", "HydraulicRobot"],
    ),
    (
        "split_paper.ssd",
        "split_paper.ssp",
        &["AdaptiveController", "HydraulicDrive", "Arm"],
    ),
];

/// Where the packaged FMUs go.
pub fn out_dir() -> PathBuf {
    root().join("target").join("fmu")
}

/// The cargo profile the shipped shared libraries are built with (root `Cargo.toml`: release without
/// debug info or static symbols).
pub const PROFILE: &str = "fmu-release";

/// What to do when the XML an FMU would ship differs from its committed copy.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Committed {
    /// Refuse to package (the default: the committed XML is the reviewed interface).
    Check,
    /// Rewrite the committed copy (`cargo xtask fmu --bless`), then package.
    Bless,
}

/// Builds and packages every FMU, then the paper system. Returns the written files.
pub fn package_all(committed: Committed) -> Result<Vec<PathBuf>> {
    let mut build = cargo();
    build.args(["build", "--profile", PROFILE]);
    for m in &MODELS {
        build.args(["-p", m.package]);
    }
    run(&mut build)?;
    let release = root().join("target").join(PROFILE);
    let out = out_dir();
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    let mut written3 = Vec::new();
    for m in &MODELS {
        let fmu = out.join(format!("{}.fmu", m.identifier));
        package(m, &release, &fmu, committed)?;
        if m.fmi3 {
            let fmu3 = fmi3_fmu(m.identifier);
            eprintln!("xtask: wrote {} and {}", fmu.display(), fmu3.display());
            written3.push(fmu3);
        } else {
            eprintln!("xtask: wrote {}", fmu.display());
        }
        written.push(fmu);
    }
    let mut systems = Vec::new();
    for (ssd, ssp, carried) in SYSTEMS {
        let ssd = root().join("systems").join(ssd);
        let fmus = |list: &[PathBuf]| -> Vec<PathBuf> {
            list.iter()
                .filter(|p| {
                    p.file_stem()
                        .and_then(|s| s.to_str())
                        .is_some_and(|s| carried.contains(&s))
                })
                .cloned()
                .collect()
        };
        let ssp_path = out.join(ssp);
        package_ssp(&ssd, &fmus(&written), &ssp_path)?;
        eprintln!("xtask: wrote {}", ssp_path.display());
        systems.push(ssp_path);
        // The paper system also with the FMI 3.0 archives (same SystemStructure.ssd, same resource
        // names), so that one system runs on either version. The split systems are FMI 2.0 only.
        let all3 = fmus(&written3);
        if all3.len() == carried.len() {
            let ssp3 = out.join(Version::Fmi3.subdir()).join(ssp);
            package_ssp(&ssd, &all3, &ssp3)?;
            eprintln!("xtask: wrote {}", ssp3.display());
            systems.push(ssp3);
        }
    }
    written.extend(written3);
    written.extend(systems);
    Ok(written)
}

fn options() -> SimpleFileOptions {
    // Deflate, set explicitly: FMI allows only store or deflate.
    SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644)
}

/// The FMI versions every FMU is packaged for, from the same shared library.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Version {
    /// `target/fmu/<id>.fmu`, `binaries/linux64/`.
    Fmi2,
    /// `target/fmu/fmi3/<id>.fmu`, `binaries/x86_64-linux/`.
    Fmi3,
}

impl Version {
    /// The subdirectory of the describe output, of `modelDescription/generated/` and of
    /// `target/fmu/` that holds this version's files.
    fn subdir(self) -> &'static str {
        match self {
            Version::Fmi2 => "",
            Version::Fmi3 => "fmi3",
        }
    }

    /// The platform directory under `binaries/`.
    fn platform(self) -> &'static str {
        match self {
            Version::Fmi2 => "linux64",
            Version::Fmi3 => "x86_64-linux",
        }
    }
}

/// Where the FMI 3.0 archive of `identifier` goes.
pub fn fmi3_fmu(identifier: &str) -> PathBuf {
    out_dir()
        .join(Version::Fmi3.subdir())
        .join(format!("{identifier}.fmu"))
}

fn package(m: &Model, release: &Path, fmu: &Path, committed: Committed) -> Result<()> {
    let stage = release.join(format!("{}-describe", m.identifier));
    let _ = std::fs::remove_dir_all(&stage);
    run(std::process::Command::new(release.join(m.describe)).arg(&stage))?;
    let so = release.join(format!("lib{}.so", m.lib));
    if !so.exists() {
        bail!("{} was not built", so.display());
    }
    let versions = [
        (Version::Fmi2, fmu.to_path_buf()),
        (Version::Fmi3, fmi3_fmu(m.identifier)),
    ];
    for (version, archive) in versions
        .into_iter()
        .filter(|(v, _)| m.fmi3 || *v == Version::Fmi2)
    {
        let generated = stage.join(version.subdir()).join("modelDescription.xml");
        let reviewed = root()
            .join("modelDescription")
            .join("generated")
            .join(version.subdir())
            .join(format!("{}.xml", m.identifier));
        match committed {
            Committed::Check => check_committed(&generated, &reviewed)?,
            Committed::Bless => {
                std::fs::copy(&generated, &reviewed).with_context(|| {
                    format!(
                        "cannot copy {} to {}",
                        generated.display(),
                        reviewed.display()
                    )
                })?;
                eprintln!("xtask: blessed {}", reviewed.display());
            }
        }
        let entries: [(String, PathBuf); 3] = [
            ("modelDescription.xml".into(), generated),
            (
                format!("binaries/{}/{}.so", version.platform(), m.identifier),
                so.clone(),
            ),
            (
                "documentation/index.html".into(),
                stage.join("documentation").join("index.html"),
            ),
        ];
        write_zip(&archive, &entries)?;
    }
    Ok(())
}

fn write_zip(archive: &Path, entries: &[(String, PathBuf)]) -> Result<()> {
    if let Some(dir) = archive.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let file = std::fs::File::create(archive)
        .with_context(|| format!("cannot create {}", archive.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, path) in entries {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        zip.start_file(name.as_str(), options())?;
        zip.write_all(&bytes)?;
    }
    zip.finish()
        .with_context(|| format!("cannot finish {}", archive.display()))?;
    Ok(())
}

/// Fails unless the XML about to be packaged (`generated`) equals the committed copy (`reviewed`).
fn check_committed(generated: &Path, reviewed: &Path) -> Result<()> {
    let read = |p: &Path| {
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))
    };
    let new = read(generated)?;
    let old = read(reviewed).with_context(|| {
        "every FMU's interface is committed under modelDescription/generated/; create it with `cargo xtask fmu --bless`"
    })?;
    match first_difference(&old, &new) {
        None => Ok(()),
        Some((line, old_line, new_line)) => bail!(
            "the modelDescription.xml to be packaged ({}) differs from the committed {} at line {line}:\n  committed: {}\n  generated: {}\nif the interface change is intended, run `cargo xtask fmu --bless` and commit the file",
            generated.display(),
            reviewed.display(),
            old_line.unwrap_or("<end of file>"),
            new_line.unwrap_or("<end of file>"),
        ),
    }
}

/// The first line (1-based) where two texts differ, with that line of each (`None` past the end).
fn first_difference<'a>(
    a: &'a str,
    b: &'a str,
) -> Option<(usize, Option<&'a str>, Option<&'a str>)> {
    if a == b {
        return None;
    }
    let (mut la, mut lb) = (a.split('\n'), b.split('\n'));
    let mut n = 0;
    loop {
        n += 1;
        let (x, y) = (la.next(), lb.next());
        if x != y {
            return Some((n, x, y));
        }
    }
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
        // Stored, not deflated: an FMU is a deflated archive already, so deflating it again
        // saves nothing and makes every reader of the SSP inflate it before unzipping it.
        zip.start_file(
            format!("resources/{name}").as_str(),
            options().compression_method(zip::CompressionMethod::Stored),
        )?;
        zip.write_all(&std::fs::read(fmu)?)?;
    }
    zip.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_difference_names_the_line() {
        assert_eq!(first_difference("a\nb\nc", "a\nb\nc"), None);
        assert_eq!(
            first_difference("a\nb\nc", "a\nB\nc"),
            Some((2, Some("b"), Some("B")))
        );
        assert_eq!(
            first_difference("a\nb", "a\nb\nc"),
            Some((3, None, Some("c")))
        );
        // A difference only in the final newline is still a difference.
        assert_eq!(first_difference("a\n", "a"), Some((2, Some(""), None)));
    }

    #[test]
    fn a_differing_xml_is_an_error_naming_both_files() {
        let dir = tempfile::tempdir().unwrap();
        let generated = dir.path().join("modelDescription.xml");
        let reviewed = dir.path().join("Committed.xml");
        std::fs::write(&generated, "<a>\n<b x=\"1\"/>\n</a>\n").unwrap();
        std::fs::write(&reviewed, "<a>\n<b x=\"1\"/>\n</a>\n").unwrap();
        check_committed(&generated, &reviewed).unwrap();
        std::fs::write(&reviewed, "<a>\n<b x=\"2\"/>\n</a>\n").unwrap();
        let e = format!("{:#}", check_committed(&generated, &reviewed).unwrap_err());
        assert!(e.contains("modelDescription.xml"), "{e}");
        assert!(e.contains("Committed.xml"), "{e}");
        assert!(e.contains("line 2"), "{e}");
        assert!(e.contains("cargo xtask fmu --bless"), "{e}");
        std::fs::remove_file(&reviewed).unwrap();
        assert!(check_committed(&generated, &reviewed).is_err());
    }
}

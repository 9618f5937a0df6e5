//! `.ssp` archives: a zip with `SystemStructure.ssd` at its root and the FMUs (usually under
//! `resources/`), unpacked into a private temporary directory.
//!
//! The archive is untrusted input: entry names are checked part by part before anything is
//! written (no absolute paths, no `..`, no backslashes), links and encrypted entries are refused,
//! and the unpacked size is counted while copying so that a lying header cannot exceed the cap.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufReader, Read, Seek};
use std::path::{Component as PathPart, Path, PathBuf};

use tempfile::TempDir;
use zip::ZipArchive;

use super::SspError;
use super::read::{Place, parse_ssd, read_text};
use crate::spec::SystemSpec;

/// Total uncompressed bytes an archive may unpack to.
const MAX_TOTAL_BYTES: u64 = 2 * 1024 * 1024 * 1024;
/// Number of entries an archive may hold.
const MAX_ENTRIES: usize = 10_000;
/// The SSD every `.ssp` has at its root.
const ROOT_SSD: &str = "SystemStructure.ssd";

/// An unpacked `.ssp` and the system it describes. The component sources of `spec` point into the
/// temporary directory, which is removed when this value is dropped: keep it alive until the FMUs
/// have been loaded.
#[derive(Debug)]
pub struct SspArchive {
    dir: TempDir,
    /// The system, with sources resolved inside the unpacked archive.
    pub spec: SystemSpec,
}

impl SspArchive {
    /// The directory the archive was unpacked into.
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }
}

/// Unpacks the `.ssp` at `path` and reads its `SystemStructure.ssd`.
///
/// Files inside the archive are named `archive.ssp!/entry` in errors.
pub fn read_ssp(path: &Path) -> Result<SspArchive, SspError> {
    let label = path.display().to_string();
    let err = |message: String| SspError::at(&label, 0, message);
    let file = File::open(path).map_err(|e| err(format!("cannot open: {e}")))?;
    let mut zip = ZipArchive::new(BufReader::new(file))
        .map_err(|e| err(format!("not a valid zip archive: {e}")))?;
    let dir = tempfile::Builder::new()
        .prefix("hydroarm-ssp-")
        .tempdir()
        .map_err(|e| err(format!("cannot create a temporary directory: {e}")))?;
    // Canonical, so that every resolved source is absolute and free of symlinks.
    let root = fs::canonicalize(dir.path())
        .map_err(|e| err(format!("cannot resolve the temporary directory: {e}")))?;
    unpack(&mut zip, &root, &label)?;

    let ssd = root.join(ROOT_SSD);
    if !ssd.is_file() {
        return Err(err(format!("the archive has no {ROOT_SSD} at its root")));
    }
    let ssd_label = format!("{label}!/{ROOT_SSD}");
    let text = read_text(&ssd, &ssd_label)?;
    let spec = parse_ssd(
        &text,
        &ssd_label,
        &Place {
            dir: root,
            archive: Some(label),
        },
    )?;
    Ok(SspArchive { dir, spec })
}

/// `S_IFMT` and the file types allowed in an archive.
const S_IFMT: u32 = 0o170_000;
const S_IFREG: u32 = 0o100_000;
const S_IFDIR: u32 = 0o040_000;

fn unpack<R: Read + Seek>(
    zip: &mut ZipArchive<R>,
    root: &Path,
    label: &str,
) -> Result<(), SspError> {
    let fail =
        |entry: &str, message: String| SspError::at(&format!("{label}!/{entry}"), 0, message);
    let zip_err =
        |e: zip::result::ZipError| SspError::at(label, 0, format!("corrupt archive: {e}"));
    if zip.len() > MAX_ENTRIES {
        return Err(SspError::at(
            label,
            0,
            format!("more than {MAX_ENTRIES} entries"),
        ));
    }
    let too_large = || {
        SspError::at(
            label,
            0,
            format!("unpacks to more than {MAX_TOTAL_BYTES} bytes"),
        )
    };
    // Honest oversized archives fail before anything is written; the count below catches
    // dishonest headers.
    let mut declared: u64 = 0;
    for index in 0..zip.len() {
        declared = declared.saturating_add(zip.by_index(index).map_err(zip_err)?.size());
    }
    if declared > MAX_TOTAL_BYTES {
        return Err(too_large());
    }
    let mut written: u64 = 0;
    for index in 0..zip.len() {
        let mut entry = zip.by_index(index).map_err(zip_err)?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let relative = safe_relative_path(&name)
            .map_err(|reason| fail(&name, format!("unsafe entry name: {reason}")))?;
        if entry.encrypted() {
            return Err(fail(
                &name,
                "encrypted entries are not supported".to_owned(),
            ));
        }
        let file_type = entry.unix_mode().map(|m| m & S_IFMT).filter(|&t| t != 0);
        if entry.is_symlink() || file_type.is_some_and(|t| t != S_IFREG && t != S_IFDIR) {
            return Err(fail(
                &name,
                "only regular files and directories are allowed".to_owned(),
            ));
        }
        let target = root.join(&relative);
        let io_fail = |e: io::Error| fail(&name, format!("cannot unpack: {e}"));
        if entry.is_dir() || file_type == Some(S_IFDIR) {
            fs::create_dir_all(&target).map_err(io_fail)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(io_fail)?;
        }
        // `create_new` refuses a second entry of the same name instead of letting it win.
        let mut out = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(io_fail)?;
        let budget = MAX_TOTAL_BYTES - written;
        let copied = io::copy(&mut (&mut entry).take(budget + 1), &mut out).map_err(io_fail)?;
        if copied > budget {
            return Err(too_large());
        }
        written += copied;
    }
    Ok(())
}

/// Turns a zip entry name into a relative path that stays inside the extraction directory.
fn safe_relative_path(name: &str) -> Result<PathBuf, &'static str> {
    if name.contains('\\') {
        return Err("backslash (zip entries use `/`)");
    }
    if name.contains('\0') {
        return Err("NUL byte");
    }
    if name.starts_with('/') {
        return Err("absolute path");
    }
    if name.as_bytes().get(1) == Some(&b':') {
        return Err("drive letter");
    }
    let mut relative = PathBuf::new();
    for part in name.split('/') {
        match part {
            "" | "." => {}
            ".." => return Err("`..` component"),
            _ => relative.push(part),
        }
    }
    if relative.as_os_str().is_empty()
        || !relative
            .components()
            .all(|c| matches!(c, PathPart::Normal(_)))
    {
        return Err("empty path");
    }
    Ok(relative)
}

#[cfg(test)]
mod tests {
    use super::safe_relative_path;
    use std::path::PathBuf;

    #[test]
    fn entry_names() {
        assert_eq!(
            safe_relative_path("./resources//a.fmu"),
            Ok(PathBuf::from("resources/a.fmu"))
        );
        for bad in ["../x", "a/../../x", "/etc/passwd", "C:/x", "a\\b", "", "./"] {
            assert!(safe_relative_path(bad).is_err(), "{bad:?} accepted");
        }
    }
}

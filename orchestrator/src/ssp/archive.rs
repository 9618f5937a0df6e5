//! `.ssp` archives: a zip with `SystemStructure.ssd` at its root and the FMUs (usually under
//! `resources/`), unpacked into a private temporary directory.
//!
//! The archive is untrusted input. It is unpacked by the same routine as an FMU
//! ([`fmi2_import::extract_zip_into`]): entry names are checked part by part before anything is
//! written (no absolute paths, no `..`, no backslashes), links and encrypted entries are refused,
//! and the unpacked size is counted while copying so that a lying header cannot exceed the cap.

use std::fs;
use std::path::Path;

use fmi2_import::{ExtractLimits, ImportError, Reservation, ScratchDir, extract_zip_into};

use super::SspError;
use super::read::{Place, parse_ssd, read_text};
use crate::spec::SystemSpec;

/// Caps for an archive: SSPs bundle several FMUs, hence more room than a single FMU gets.
const LIMITS: ExtractLimits = ExtractLimits {
    max_total_bytes: 2 * 1024 * 1024 * 1024,
    max_entries: 10_000,
};
/// The SSD every `.ssp` has at its root.
const ROOT_SSD: &str = "SystemStructure.ssd";

/// An unpacked `.ssp` and the system it describes. The component sources of `spec` point into the
/// temporary directory, which is removed when this value is dropped: keep it alive until the FMUs
/// have been loaded.
#[derive(Debug)]
pub struct SspArchive {
    /// Removed on drop by this process only (a forked child's drop must not remove it).
    dir: ScratchDir,
    /// The system, with sources resolved inside the unpacked archive.
    pub spec: SystemSpec,
    /// Its share of the process's budget of unpacked bytes (`fmi2_import::MAX_LIVE_BYTES`),
    /// given back with the directory.
    _reservation: Reservation,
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
    let dir = ScratchDir::new_in("hydroarm-ssp-", &std::env::temp_dir())
        .map_err(|e| err(format!("cannot create a temporary directory: {e}")))?;
    // Canonical, so that every resolved source is absolute and free of symlinks.
    let root = fs::canonicalize(dir.path())
        .map_err(|e| err(format!("cannot resolve the temporary directory: {e}")))?;
    let reservation =
        extract_zip_into(path, &root, &LIMITS).map_err(|e| unpack_error(e, &label))?;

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
    Ok(SspArchive {
        dir,
        spec,
        _reservation: reservation,
    })
}

/// Restates an unpacking error in the SSP reader's terms: the archive, or `archive!/entry`.
fn unpack_error(error: ImportError, label: &str) -> SspError {
    let at_entry =
        |entry: &str, message: String| SspError::at(&format!("{label}!/{entry}"), 0, message);
    match error {
        ImportError::Open { source, .. } => {
            SspError::at(label, 0, format!("cannot open: {source}"))
        }
        ImportError::Zip { source, .. } => {
            SspError::at(label, 0, format!("not a valid zip archive: {source}"))
        }
        ImportError::UnsafeEntry { entry, reason, .. } => {
            at_entry(&entry, format!("unsafe entry name or kind: {reason}"))
        }
        ImportError::LimitExceeded { what, limit, .. } => {
            SspError::at(label, 0, format!("{what} exceeds the limit of {limit}"))
        }
        ImportError::Extract { entry, source, .. } => {
            at_entry(&entry, format!("cannot unpack: {source}"))
        }
        other => SspError::at(label, 0, other.to_string()),
    }
}

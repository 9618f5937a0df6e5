//! Where results go: a locked `<target>.partial` file beside the target, renamed into place only
//! when the run reached its stop time.
//!
//! Why this shape: a run that fails, is interrupted or is killed must leave every completed row
//! on disk, clearly marked as incomplete, and must never replace a good result with a broken
//! one. Writing into `<target>.partial` and renaming on success gives both: the target is either
//! the previous file or a complete new one (rename is atomic on one file system), and the
//! `.partial` file is what a failed run leaves. The same file carries the lock (an exclusive
//! advisory lock taken before it is truncated), so two runs writing one target cannot interleave
//! rows: the second one is refused at once.

use std::fs::{File, OpenOptions, TryLockError};
use std::io;
use std::os::unix::fs::MetadataExt as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Why an output file cannot be opened.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The output would overwrite one of the run's own inputs.
    #[error("refusing to write results to {path}: it is {what}; choose another output file")]
    IsInput {
        /// The output path as given.
        path: PathBuf,
        /// Which input it is ("the system file", "the FMU of component `plant`", ...).
        what: String,
    },
    /// The output exists and is not a regular file (a directory, a device, a FIFO, a socket):
    /// the rename of `<output>.partial` would replace it (`/dev/null` itself, as root).
    #[error(
        "refusing to write results to {path}: it is {what}, not a regular file (results are \
         written beside it and renamed over it); choose a file name"
    )]
    NotRegular {
        /// The output path as given.
        path: PathBuf,
        /// What it is ("a directory", "a character device", ...).
        what: &'static str,
    },
    /// The output's directory does not exist or cannot be written.
    #[error("cannot write results to {path}: {reason}")]
    Location {
        /// The output path as given.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// Another run holds the lock.
    #[error(
        "{target} is being written by another run (its {partial} is locked); wait for it or \
         choose another --output"
    )]
    Locked {
        /// The target.
        target: PathBuf,
        /// The locked partial file.
        partial: PathBuf,
    },
    /// The target itself is locked: another command is writing it in place (a sweep's summary)
    /// or it is another run's `.partial` file. Renaming onto it would replace that command's
    /// file under it: it would go on writing to a file no longer on disk.
    #[error(
        "{target} is being written by another command (it is locked); wait for it or choose \
         another output file"
    )]
    TargetLocked {
        /// The target.
        target: PathBuf,
    },
    /// `<target>.partial` is no longer the file this run wrote: another process replaced or
    /// removed it, so the rows written are not at that name and renaming would commit another
    /// command's file under this run's target.
    #[error(
        "{partial} was replaced or removed by another process while this run wrote it; the \
         result was not put at {target}"
    )]
    PartialReplaced {
        /// The target.
        target: PathBuf,
        /// The partial file.
        partial: PathBuf,
    },
    /// `<target>.partial` is a link or no regular file (see [`LockError::NotOwn`]).
    #[error(
        "refusing to write results for {target} through {partial}: it is {what}; remove it or \
         choose another output file"
    )]
    NotOwn {
        /// The target.
        target: PathBuf,
        /// The partial file.
        partial: PathBuf,
        /// What it is.
        what: String,
    },
    /// The file system refused.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
}

/// Files and directories a result must not overwrite or be written into.
#[derive(Debug, Default, Clone)]
pub struct Inputs {
    files: Vec<(PathBuf, String)>,
    trees: Vec<(PathBuf, String)>,
}

impl Inputs {
    /// No protected paths.
    pub fn new() -> Self {
        Self::default()
    }

    /// A file the output must not be (the system file, an FMU archive).
    pub fn file(&mut self, path: &Path, what: impl Into<String>) -> &mut Self {
        self.files.push((path.to_path_buf(), what.into()));
        self
    }

    /// A directory the output must not be inside (an unpacked FMU or SSP tree).
    pub fn tree(&mut self, path: &Path, what: impl Into<String>) -> &mut Self {
        self.trees.push((path.to_path_buf(), what.into()));
        self
    }

    /// The first protected path that `output` would overwrite or write into.
    pub fn conflict(&self, output: &Path) -> Option<&str> {
        let output = absolute(output);
        let same = |input: &Path| same_file(&output, input);
        for (file, what) in &self.files {
            if same(file) {
                return Some(what);
            }
        }
        // The output usually does not exist yet: compare its canonical parent.
        let parent = output.parent().and_then(|p| p.canonicalize().ok());
        for (tree, what) in &self.trees {
            let Ok(tree) = tree.canonicalize() else {
                continue;
            };
            if output.starts_with(&tree) || parent.as_ref().is_some_and(|p| p.starts_with(&tree)) {
                return Some(what);
            }
        }
        None
    }
}

/// Whether `a` and `b` name one file: the same device and inode when both exist (which sees
/// through symlinks and hard links), else the same resolved path (an output that does not exist
/// yet is compared by its canonical parent and name).
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        return ma.dev() == mb.dev() && ma.ino() == mb.ino();
    }
    resolved(a) == resolved(b)
}

/// `path` made absolute, with its parent canonicalized when it exists.
fn resolved(path: &Path) -> PathBuf {
    let path = absolute(path);
    if let Ok(canonical) = path.canonicalize() {
        return canonical;
    }
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) => parent
            .canonicalize()
            .map_or_else(|_| path.clone(), |p| p.join(name)),
        _ => path,
    }
}

/// What a non-regular file is, for the message.
fn kind(file_type: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if file_type.is_dir() {
        "a directory"
    } else if file_type.is_char_device() {
        "a character device"
    } else if file_type.is_block_device() {
        "a block device"
    } else if file_type.is_fifo() {
        "a FIFO"
    } else if file_type.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// The checks every result writer makes before any simulation, so that a bad output is refused
/// at once (exit code 2) instead of after the whole run: `target` is none of the `inputs`, is a
/// regular file if it exists (the rename of `<target>.partial` would replace a device or FIFO,
/// and fails on a directory only after the run), and its directory exists and can be written
/// (probed by creating and removing a file there, which also covers read-only mounts).
///
/// Writing to standard output (`-`, `/dev/stdout`) is refused like any device: the result is
/// written beside the target and renamed, which a device cannot take.
pub fn check_target(target: &Path, inputs: &Inputs) -> Result<(), OutputError> {
    if target == Path::new("-") {
        // Else a file named `-` would appear, which is not what `-` asks for.
        return Err(OutputError::Location {
            path: target.to_path_buf(),
            reason: "standard output is not supported (results are written to a file and \
                     renamed into place); give a file name"
                .to_owned(),
        });
    }
    if let Some(what) = inputs.conflict(target) {
        return Err(OutputError::IsInput {
            path: target.to_path_buf(),
            what: what.to_owned(),
        });
    }
    // symlink_metadata would judge the link; the rename replaces the link, but what the user
    // named is what it points to, so a link to a device is refused too.
    if let Ok(metadata) = std::fs::metadata(target)
        && !metadata.is_file()
    {
        return Err(OutputError::NotRegular {
            path: target.to_path_buf(),
            what: kind(metadata.file_type()),
        });
    }
    let location = |reason: String| OutputError::Location {
        path: target.to_path_buf(),
        reason,
    };
    if target.file_name().is_none() {
        return Err(location("it names no file".to_owned()));
    }
    // `Path` drops a trailing slash (`out.csv/` has the file name `out.csv`), which the open of
    // the results would then trip over after the whole run.
    if target.as_os_str().as_encoded_bytes().ends_with(b"/") {
        return Err(location(
            "it ends with `/`, which names a directory; give a file name".to_owned(),
        ));
    }
    // The results go to `<name>.partial` first, which must be a legal name too.
    let name = target.file_name().map_or(0, |n| n.len());
    if name + PARTIAL_SUFFIX.len() > MAX_NAME {
        return Err(location(format!(
            "its file name has {name} bytes; with `{PARTIAL_SUFFIX}` (where results are written \
             first) that is more than the {MAX_NAME} a file name may have"
        )));
    }
    let parent = match absolute(target).parent() {
        Some(parent) => parent.to_path_buf(),
        None => return Err(location("it names no file".to_owned())),
    };
    match std::fs::metadata(&parent) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(location(format!("{} is not a directory", parent.display())));
        }
        Err(e) => {
            return Err(location(format!(
                "its directory {} cannot be used: {e}",
                parent.display()
            )));
        }
    }
    match tempfile::Builder::new()
        .prefix(".orchestrator-probe")
        .tempfile_in(&parent)
    {
        Ok(_probe) => Ok(()),
        Err(e) => Err(location(format!(
            "its directory {} cannot be written: {e}",
            parent.display()
        ))),
    }
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// `out.csv` → `out.csv.partial`.
pub fn partial_path(target: &Path) -> PathBuf {
    let mut name = target.file_name().unwrap_or_default().to_os_string();
    name.push(PARTIAL_SUFFIX);
    target.with_file_name(name)
}

/// What a result file is called while it is written.
const PARTIAL_SUFFIX: &str = ".partial";

/// The longest file name (bytes) of Linux file systems (`NAME_MAX`).
const MAX_NAME: usize = 255;

/// `options` that neither follow a symbolic link (the open refuses it) nor block on a FIFO.
fn unfollowed(options: &mut OpenOptions) -> &mut OpenOptions {
    use std::os::unix::fs::OpenOptionsExt as _;
    let flags = rustix::fs::OFlags::NOFOLLOW | rustix::fs::OFlags::NONBLOCK;
    options.custom_flags(flags.bits() as i32)
}

/// Refuses `target` if another open file holds a lock on it (see
/// [`OutputError::TargetLocked`]); a target that does not exist, or is no regular file (which
/// [`check_target`] refuses), is not locked.
pub fn refuse_locked_target(target: &Path) -> Result<(), OutputError> {
    // Read-only: only a look at the lock.
    let Ok(file) = unfollowed(OpenOptions::new().read(true)).open(target) else {
        return Ok(());
    };
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Ok(());
    }
    match file.try_lock_shared() {
        // Released when `file` is dropped.
        Ok(()) => Ok(()),
        Err(TryLockError::WouldBlock) => Err(OutputError::TargetLocked {
            target: target.to_path_buf(),
        }),
        Err(TryLockError::Error(source)) => Err(OutputError::Io {
            path: target.to_path_buf(),
            source,
        }),
    }
}

/// Why [`open_locked`] gave no file.
#[derive(Debug)]
pub enum LockError {
    /// Another process (or another handle in this one) holds the lock.
    Held,
    /// What is at the path is not a file of this run's own: a symbolic link, a file with other
    /// names (a hard link) or no regular file. Writing through it would change another file
    /// (a link planted at `<output>.partial` could point at an input).
    NotOwn(String),
    /// Opening or locking failed.
    Io(std::io::Error),
}

/// Opens `path` for writing (created if missing, not truncated: a second writer must not wipe
/// the first one's rows before it finds the lock taken) and takes its exclusive lock without
/// waiting. The lock is taken on what was opened, which may no longer be at `path` by the
/// time the lock is had: the holder renamed it away or removed it, then let go. So the locked
/// file must still be the one at the path (the same device and inode), else it opens again: only
/// a lock holder moves or removes the file, so once it matches it stays.
pub fn open_locked(path: &Path) -> Result<File, LockError> {
    // What was opened is then checked to be a regular file with no other name.
    for _ in 0..8 {
        let file = unfollowed(OpenOptions::new().write(true).create(true).truncate(false))
            .open(path)
            .map_err(|e| match std::fs::symlink_metadata(path) {
                Ok(m) if m.file_type().is_symlink() => {
                    LockError::NotOwn("a symbolic link".to_owned())
                }
                // A FIFO without a reader fails the non-blocking open (ENXIO).
                Ok(m) if !m.is_file() => LockError::NotOwn("not a regular file".to_owned()),
                _ => LockError::Io(e),
            })?;
        let opened = file.metadata().map_err(LockError::Io)?;
        if !opened.is_file() {
            return Err(LockError::NotOwn("not a regular file".to_owned()));
        }
        if opened.nlink() > 1 {
            return Err(LockError::NotOwn(format!(
                "a file with {} names (a hard link: writing it would change the others)",
                opened.nlink()
            )));
        }
        if let Some(file) = lock_if_still_at(file, path)? {
            return Ok(file);
        }
    }
    // Moved under the lock eight times in a row: someone keeps taking it.
    Err(LockError::Held)
}

/// Locks `file`, opened at `path`; `None` (the lock released again) if `path` no longer names
/// it, because the process that held the lock moved or removed it in between.
fn lock_if_still_at(file: File, path: &Path) -> Result<Option<File>, LockError> {
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => return Err(LockError::Held),
        Err(TryLockError::Error(e)) => return Err(LockError::Io(e)),
    }
    let opened = file.metadata().map_err(LockError::Io)?;
    let here = std::fs::metadata(path).ok();
    Ok(here
        .is_some_and(|m| (m.dev(), m.ino()) == (opened.dev(), opened.ino()))
        .then_some(file))
}

/// The open, locked `.partial` file of one target; [`ResultFile::commit`] renames it into place.
///
/// Dropping it without `commit` leaves the `.partial` file (with whatever was written) on disk:
/// that is the failure path.
#[derive(Debug)]
pub struct ResultFile {
    target: PathBuf,
    partial: PathBuf,
    file: File,
}

impl ResultFile {
    /// Refuses a target that is one of `inputs`, locks `<target>.partial` (refusing if another
    /// run holds it) and truncates it.
    pub fn create(target: &Path, inputs: &Inputs) -> Result<Self, OutputError> {
        check_target(target, inputs)?;
        refuse_locked_target(target)?;
        let partial = partial_path(target);
        let io = |source| OutputError::Io {
            path: partial.clone(),
            source,
        };
        let file = match open_locked(&partial) {
            Ok(file) => file,
            Err(LockError::Held) => {
                return Err(OutputError::Locked {
                    target: target.to_path_buf(),
                    partial,
                });
            }
            Err(LockError::NotOwn(what)) => {
                return Err(OutputError::NotOwn {
                    target: target.to_path_buf(),
                    partial,
                    what,
                });
            }
            Err(LockError::Io(source)) => return Err(io(source)),
        };
        file.set_len(0).map_err(io)?;
        Ok(Self {
            target: target.to_path_buf(),
            partial,
            file,
        })
    }

    /// The file rows are written to.
    pub fn file(&mut self) -> &mut File {
        &mut self.file
    }

    /// A second handle on the same open file (for a writer that owns its handle); the lock
    /// stays with `self`.
    pub fn try_clone(&self) -> Result<File, OutputError> {
        self.file.try_clone().map_err(|source| OutputError::Io {
            path: self.partial.clone(),
            source,
        })
    }

    /// The final name.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where the rows are until [`ResultFile::commit`].
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Renames the partial file onto the target (atomically replacing an older result), then
    /// releases the lock.
    ///
    /// Removing a `.partial` that holds nothing is [`ResultFile::discard`].
    pub fn commit(self) -> Result<PathBuf, OutputError> {
        self.file.sync_data().map_err(|source| OutputError::Io {
            path: self.partial.clone(),
            source,
        })?;
        // Both checked again now: another command may have started on either name during the
        // run (the time between these checks and the rename is microseconds, not the run's).
        let opened = self.file.metadata().map_err(|source| OutputError::Io {
            path: self.partial.clone(),
            source,
        })?;
        let here = std::fs::symlink_metadata(&self.partial).ok();
        if here.is_none_or(|m| (m.dev(), m.ino()) != (opened.dev(), opened.ino())) {
            return Err(OutputError::PartialReplaced {
                target: self.target,
                partial: self.partial,
            });
        }
        refuse_locked_target(&self.target)?;
        std::fs::rename(&self.partial, &self.target).map_err(|source| OutputError::Io {
            path: self.target.clone(),
            source,
        })?;
        Ok(self.target)
    }

    /// Removes the `.partial` file (it holds no result), then releases the lock: removed after
    /// the release, another run could have taken the lock and the path in between, and lost
    /// its file.
    pub fn discard(self) {
        let _ = std::fs::remove_file(&self.partial);
    }
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    /// A run that opened `.partial` just before the run holding it committed it (renamed it
    /// onto the target) gets the lock on the committed file: it must notice and not truncate it.
    #[test]
    fn a_lock_won_on_a_moved_file_is_given_up() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        let mut first = ResultFile::create(&target, &Inputs::default()).unwrap();
        first.file().write_all(b"result\n").unwrap();
        let opened_early = File::options()
            .write(true)
            .open(partial_path(&target))
            .unwrap();
        first.commit().unwrap();
        assert!(
            lock_if_still_at(opened_early, &partial_path(&target))
                .unwrap()
                .is_none()
        );
        // A second run then starts on a fresh `.partial`, and the result is untouched.
        let second = ResultFile::create(&target, &Inputs::default()).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"result\n");
        second.discard();
        assert!(!partial_path(&target).exists());
        assert_eq!(std::fs::read(&target).unwrap(), b"result\n");
    }

    #[test]
    fn commit_renames_and_a_dropped_file_stays_partial() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        std::fs::write(&target, "old\n").unwrap();

        let mut failed = ResultFile::create(&target, &Inputs::new()).unwrap();
        failed.file().write_all(b"time\n0\n").unwrap();
        drop(failed);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old\n");
        assert_eq!(
            std::fs::read_to_string(partial_path(&target)).unwrap(),
            "time\n0\n"
        );

        let mut ok = ResultFile::create(&target, &Inputs::new()).unwrap();
        ok.file().write_all(b"time\n1\n").unwrap();
        ok.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "time\n1\n");
        assert!(!partial_path(&target).exists());
    }

    #[test]
    fn a_second_writer_is_refused_and_the_first_keeps_its_rows() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        let mut first = ResultFile::create(&target, &Inputs::new()).unwrap();
        first.file().write_all(b"time\n0\n").unwrap();
        let second = ResultFile::create(&target, &Inputs::new());
        assert!(
            matches!(second, Err(OutputError::Locked { .. })),
            "{second:?}"
        );
        first.file().write_all(b"1\n").unwrap();
        first.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "time\n0\n1\n");
    }

    #[test]
    fn a_target_another_command_writes_in_place_is_refused_before_and_after_the_run() {
        // A sweep writes its summary in place, under a lock on the summary itself; a run
        // renaming its result onto that name took the file from under the sweep, which went on
        // writing rows to a file no longer on disk. The same for a target that is another run's
        // `.partial`.
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("s.csv");
        let summary = open_locked(&target).unwrap();
        let refused = ResultFile::create(&target, &Inputs::new());
        assert!(
            matches!(refused, Err(OutputError::TargetLocked { .. })),
            "{refused:?}"
        );
        drop(summary);
        // Taken while the run writes: the rename is refused, and the rows stay in `.partial`.
        let mut run = ResultFile::create(&target, &Inputs::new()).unwrap();
        run.file().write_all(b"time\n0\n").unwrap();
        let mut summary = open_locked(&target).unwrap();
        summary.write_all(b"run,status\n").unwrap();
        let refused = run.commit();
        assert!(
            matches!(refused, Err(OutputError::TargetLocked { .. })),
            "{refused:?}"
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "run,status\n");
        assert_eq!(
            std::fs::read_to_string(partial_path(&target)).unwrap(),
            "time\n0\n"
        );
        drop(summary);
        // Another run's `.partial` as this run's target.
        let first = ResultFile::create(&target, &Inputs::new()).unwrap();
        let refused = ResultFile::create(first.partial(), &Inputs::new());
        assert!(
            matches!(refused, Err(OutputError::TargetLocked { .. })),
            "{refused:?}"
        );
    }

    #[test]
    fn a_partial_file_replaced_during_the_run_is_not_committed() {
        // Another process renamed its own file onto this run's `.partial`: committing would have
        // put that file at this run's target and reported success.
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        let mut run = ResultFile::create(&target, &Inputs::new()).unwrap();
        run.file().write_all(b"time\n0\n").unwrap();
        let other = dir.path().join("other.csv");
        std::fs::write(&other, "someone else's\n").unwrap();
        std::fs::rename(&other, partial_path(&target)).unwrap();
        let refused = run.commit();
        assert!(
            matches!(refused, Err(OutputError::PartialReplaced { .. })),
            "{refused:?}"
        );
        assert!(!target.exists());
        // Removed instead of replaced: the same.
        let run = ResultFile::create(&target, &Inputs::new()).unwrap();
        std::fs::remove_file(partial_path(&target)).unwrap();
        assert!(matches!(
            run.commit(),
            Err(OutputError::PartialReplaced { .. })
        ));
        assert!(!target.exists());
    }

    #[test]
    fn inputs_and_unpacked_trees_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let system = dir.path().join("victim.ssp");
        std::fs::write(&system, "zip").unwrap();
        let tree = dir.path().join("unpacked");
        std::fs::create_dir(&tree).unwrap();
        let mut inputs = Inputs::new();
        inputs
            .file(&system, "the system file")
            .tree(&tree, "inside the unpacked FMU of `plant`");

        let err = ResultFile::create(&system, &inputs).unwrap_err();
        assert!(err.to_string().contains("the system file"), "{err}");
        // Through another spelling of the same path.
        let other = dir.path().join(".").join("victim.ssp");
        assert!(ResultFile::create(&other, &inputs).is_err());
        let err = ResultFile::create(&tree.join("out.csv"), &inputs).unwrap_err();
        assert!(err.to_string().contains("unpacked"), "{err}");
        assert_eq!(std::fs::read_to_string(&system).unwrap(), "zip");
        assert!(ResultFile::create(&dir.path().join("out.csv"), &inputs).is_ok());
    }
}

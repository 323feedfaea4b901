//! Every file and folder twincar writes goes through here, under three rules:
//!
//! - **Whole or not at all.** Output is written into a staging folder `.twincar-tmp-XXXXXXXX` beside
//!   its target and renamed into place when complete; a run that fails, or is interrupted by
//!   SIGINT or SIGTERM, removes its staging folder and leaves an existing target as it was.
//! - **Never over a user's data.** A report folder (`check`, `converge`, `envelope --out DIR`)
//!   replaces its target only if that folder is empty or twincar wrote it, as the marker file
//!   [`MARKER`] in it shows; any other folder is refused before a build starts. A single file
//!   output (`simulate --out traces.csv`, `ride.csv`, …) is the file the user named: it is
//!   replaced, atomically, but a folder in its place is refused.
//! - **The old report is never unreachable.** On Linux the new folder and the old one change
//!   places in one `renameat2(RENAME_EXCHANGE)`; elsewhere (or on a file system without it) the
//!   old folder is moved aside first, a window in which a kill leaves it at `.twincar-tmp-…old`.
//!
//! Staging folders a killed run could not remove (SIGKILL, power loss) are removed by the next run
//! writing beside them: only folders named `.twincar-tmp-*` that hold a marker naming a process
//! that no longer runs, so a user's look-alike folder, or a concurrent run's, is never touched.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The file that marks a folder as written by twincar (hidden, in every report folder and
/// staging folder).
pub const MARKER: &str = ".twincar-report";
/// The first line of [`MARKER`]; the second is `pid <id>` of the run that wrote it.
const MARKER_TEXT: &str = "written by twincar: this folder is replaced as a whole by its next run";
/// Name prefix of staging folders.
const TEMP_PREFIX: &str = ".twincar-tmp-";

/// Why an output file or folder could not be written; nothing of the user's is lost.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An operation on `path` failed.
    // `error`, not `source`: the message carries it, and a source would print it twice.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// The folder an output goes in does not take new files.
    #[error("cannot create files in {}: {error}", dir.display())]
    CannotCreate {
        /// The folder.
        dir: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    #[error(
        "{}: refusing to replace this folder: it is not empty and twincar did not write it (it has \
         no {MARKER}); give --out a new or empty folder, or one an earlier run wrote",
        path.display()
    )]
    /// A non-empty folder that twincar did not write.
    Foreign {
        /// The output asked for.
        path: PathBuf,
    },
    #[error(
        "{}: an output needs a name of its own, not `.`, `..` or a root; give --out a new folder or \
         file name",
        path.display()
    )]
    /// A path without a name of its own (`.`, `..`, a root).
    NoName {
        /// The output asked for.
        path: PathBuf,
    },
    /// A folder output where a file or other non-folder exists.
    #[error("{}: exists and is not a folder (a report folder cannot replace it)", path.display())]
    NotAFolder {
        /// The output asked for.
        path: PathBuf,
    },
    /// A file output where a folder exists.
    #[error("{}: is a folder, not a file (an output file cannot replace it)", path.display())]
    IsAFolder {
        /// The output asked for.
        path: PathBuf,
    },
    /// An output below something that is not a folder.
    #[error("{}: cannot be created: {} is not a folder", path.display(), ancestor.display())]
    UnderAFile {
        /// The output asked for.
        path: PathBuf,
        /// The ancestor that is not a folder.
        ancestor: PathBuf,
    },
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |error| OutputError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Staging folders of this process that are not yet in place: removed by the signal handler.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// On SIGINT or SIGTERM, removes every staging folder of this process and exits with 128 + the
/// signal's number (130, 143), as a shell does. Called once, by the command line.
pub(crate) fn clean_up_on_signals() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            // The lock is held until exit, so no staging folder is made after this sweep.
            let live = live();
            for dir in live.iter() {
                let _ = fs::remove_dir_all(dir);
            }
            eprintln!("interrupted: unfinished output removed, earlier output left as it was");
            std::process::exit(128 + signal);
        }
    });
    Ok(())
}

/// A staging folder `.twincar-tmp-XXXXXXXX` with the marker in it, removed when dropped (by then it
/// is either gone, renamed into place, or holds the report it replaced).
struct Staging {
    path: PathBuf,
}

impl Staging {
    fn new(parent: &Path) -> Result<Staging, OutputError> {
        remove_stale(parent);
        let mut live = live();
        let path = loop {
            let path = parent.join(format!("{TEMP_PREFIX}{:08x}", rand::random::<u32>()));
            match fs::create_dir(&path) {
                Ok(()) => break path,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(error) => {
                    return Err(OutputError::CannotCreate {
                        dir: parent.to_path_buf(),
                        error,
                    })
                }
            }
        };
        let staging = Staging { path };
        let marker = staging.path.join(MARKER);
        fs::write(
            &marker,
            format!("{MARKER_TEXT}\npid {}\n", std::process::id()),
        )
        .map_err(io_error(&marker))?;
        live.push(staging.path.clone());
        Ok(staging)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.path);
        live().retain(|p| p != &self.path);
    }
}

/// The process that wrote a marker, if `dir` holds one of twincar's.
fn marker_pid(dir: &Path) -> Option<u32> {
    let text = fs::read_to_string(dir.join(MARKER)).ok()?;
    let mut lines = text.lines();
    if lines.next()? != MARKER_TEXT {
        return None;
    }
    lines.next()?.strip_prefix("pid ")?.parse().ok()
}

fn running(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return true;
        };
        // Signal 0 only asks whether the process exists; EPERM means it does, as another user's.
        let alive = unsafe { libc::kill(pid, 0) } == 0;
        alive || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        // Without a way to ask, every staging folder is taken for a live one and kept.
        let _ = pid;
        true
    }
}

/// Removes the staging folders in `parent` that twincar runs no longer running left behind.
fn remove_stale(parent: &Path) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let ours = name.to_string_lossy().starts_with(TEMP_PREFIX)
            && entry.file_type().is_ok_and(|t| t.is_dir());
        if !ours {
            continue;
        }
        let path = entry.path();
        if marker_pid(&path).is_some_and(|pid| !running(pid)) {
            let _ = fs::remove_dir_all(&path);
        }
    }
}

/// `target` with a name of its own (not `.`, `..`, a root or empty) and no file among the
/// folders above it.
fn named(target: &Path) -> Result<(), OutputError> {
    if !matches!(
        target.components().next_back(),
        Some(std::path::Component::Normal(_))
    ) {
        return Err(OutputError::NoName {
            path: target.to_path_buf(),
        });
    }
    let existing = target
        .ancestors()
        .skip(1)
        .find(|a| !a.as_os_str().is_empty() && fs::symlink_metadata(a).is_ok());
    match existing {
        Some(a) if !a.is_dir() => Err(OutputError::UnderAFile {
            path: target.to_path_buf(),
            ancestor: a.to_path_buf(),
        }),
        _ => Ok(()),
    }
}

fn parent_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Creates `dir` and its missing ancestors; returns the folders it created, deepest first.
fn create_parents(dir: &Path) -> Result<Vec<PathBuf>, OutputError> {
    let mut missing = Vec::new();
    let mut at = dir;
    while fs::symlink_metadata(at).is_err() {
        missing.push(at.to_path_buf());
        match at.parent() {
            Some(p) if !p.as_os_str().is_empty() => at = p,
            _ => break,
        }
    }
    for d in missing.iter().rev() {
        if let Err(e) = fs::create_dir(d) {
            remove_created(&missing);
            return Err(io_error(d)(e));
        }
    }
    Ok(missing)
}

/// Removes folders [`create_parents`] made, deepest first, as long as they are empty.
fn remove_created(created: &[PathBuf]) {
    for d in created {
        if fs::remove_dir(d).is_err() {
            break;
        }
    }
}

/// Whether twincar may replace the folder `target`: missing, empty, or holding the marker.
fn check_folder(target: &Path) -> Result<(), OutputError> {
    named(target)?;
    let meta = match fs::symlink_metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_error(target)(e)),
    };
    if !meta.is_dir() {
        return Err(OutputError::NotAFolder {
            path: target.to_path_buf(),
        });
    }
    let empty = fs::read_dir(target)
        .map_err(io_error(target))?
        .next()
        .is_none();
    let marked = fs::symlink_metadata(target.join(MARKER)).is_ok_and(|m| m.is_file());
    if empty || marked {
        Ok(())
    } else {
        Err(OutputError::Foreign {
            path: target.to_path_buf(),
        })
    }
}

/// Whether a file may be written at `target`: it has a name and no folder is in its place.
fn check_file(target: &Path) -> Result<(), OutputError> {
    named(target)?;
    if fs::symlink_metadata(target).is_ok_and(|m| m.is_dir()) {
        return Err(OutputError::IsAFolder {
            path: target.to_path_buf(),
        });
    }
    Ok(())
}

enum Kind {
    Folder(PathBuf),
    Files(Vec<PathBuf>),
}

/// An output being written: checked, staged, and put in place by [`Output::commit`]. Dropped
/// without a commit (an error, a failed build), it removes its staging folder and any parent
/// folders it created.
pub struct Output {
    staging: Staging,
    created: Vec<PathBuf>,
    kind: Kind,
    committed: bool,
}

impl Output {
    /// A report folder to replace `target` as a whole: fill [`Output::dir`], then commit. Checks
    /// the target now, so that a refusal comes before any work, and again at commit.
    pub fn folder(target: &Path) -> Result<Output, OutputError> {
        check_folder(target)?;
        Output::stage(&parent_of(target), Kind::Folder(target.to_path_buf()))
    }

    /// Files to put in place together, all in one folder: write each at `Output::staged`.
    pub fn files(targets: &[PathBuf]) -> Result<Output, OutputError> {
        let first = targets.first().expect("at least one output file");
        let parent = parent_of(first);
        for t in targets {
            check_file(t)?;
            debug_assert_eq!(parent_of(t), parent, "files staged together share a folder");
        }
        Output::stage(&parent, Kind::Files(targets.to_vec()))
    }

    /// Stages the one output file `target`, as [`Output::files`] does.
    pub fn file(target: &Path) -> Result<Output, OutputError> {
        Output::files(&[target.to_path_buf()])
    }

    fn stage(parent: &Path, kind: Kind) -> Result<Output, OutputError> {
        let created = create_parents(parent)?;
        match Staging::new(parent) {
            Ok(staging) => Ok(Output {
                staging,
                created,
                kind,
                committed: false,
            }),
            Err(e) => {
                remove_created(&created);
                Err(e)
            }
        }
    }

    /// The staging folder: the report folder's content goes here.
    pub fn dir(&self) -> &Path {
        &self.staging.path
    }

    /// Where the output file `target` is written until the commit.
    pub(crate) fn staged(&self, target: &Path) -> PathBuf {
        let name = target.file_name().expect("checked to have a name");
        self.staging.path.join(name)
    }

    /// The staged file of `target`, created empty and buffered, to write as it goes.
    pub fn create(&self, target: &Path) -> Result<std::io::BufWriter<fs::File>, OutputError> {
        let file = fs::File::create(self.staged(target)).map_err(io_error(target))?;
        Ok(std::io::BufWriter::with_capacity(1 << 16, file))
    }

    /// Writes the staged file of `target` through `fill`, buffered; errors name `target`.
    pub fn write(
        &self,
        target: &Path,
        fill: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let mut out = self.create(target)?;
        fill(&mut out)
            .and_then(|()| std::io::Write::flush(&mut out))
            .map_err(io_error(target))
    }

    /// Puts the output in place: the folder replaces its target (checked again), or each staged
    /// file that was written is renamed onto its target.
    pub fn commit(mut self) -> Result<(), OutputError> {
        match &self.kind {
            Kind::Folder(target) => {
                check_folder(target)?;
                swap_in(&self.staging.path, target)?;
            }
            Kind::Files(targets) => {
                for t in targets {
                    check_file(t)?;
                    let staged = self.staged(t);
                    if staged.exists() {
                        fs::rename(&staged, t).map_err(io_error(t))?;
                    }
                }
            }
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if !self.committed {
            // The staging folder goes first (its own drop runs after this), so clear it here for
            // the parents to be empty.
            let _ = fs::remove_dir_all(&self.staging.path);
            remove_created(&self.created);
        }
    }
}

/// Moves the finished folder `staged` to `target`. An existing `target` ends up at `staged`,
/// where the staging folder's drop removes it.
fn swap_in(staged: &Path, target: &Path) -> Result<(), OutputError> {
    if fs::symlink_metadata(target).is_err() {
        return fs::rename(staged, target).map_err(io_error(target));
    }
    match exchange(staged, target) {
        Ok(()) => return Ok(()),
        Err(e) if !exchange_unsupported(&e) => return Err(io_error(target)(e)),
        Err(_) => {}
    }
    // Without an exchange: the old folder aside, the new one in, the old one into the staging
    // folder's place for its drop to remove.
    let mut aside = staged.as_os_str().to_owned();
    aside.push(".old");
    let aside = PathBuf::from(aside);
    fs::rename(target, &aside).map_err(io_error(target))?;
    if let Err(e) = fs::rename(staged, target) {
        let _ = fs::rename(&aside, target);
        return Err(io_error(target)(e));
    }
    fs::rename(&aside, staged).map_err(io_error(&aside))
}

#[cfg(any(target_os = "linux", target_os = "android"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| {
        std::ffi::CString::new(p.as_os_str().as_bytes())
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))
    };
    let (a, b) = (c(a)?, c(b)?);
    let done = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if done == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// The kernel or file system offers no exchange (EINVAL from a file system without it, ENOSYS
/// from an old kernel).
fn exchange_unsupported(e: &std::io::Error) -> bool {
    #[cfg(any(target_os = "linux", target_os = "android"))]
    if matches!(e.raw_os_error(), Some(libc::EINVAL) | Some(libc::ENOSYS)) {
        return true;
    }
    e.kind() == std::io::ErrorKind::Unsupported
}

/// Writes a report folder at `target` whole: `fill` writes into the staging folder.
pub fn write_folder<E>(target: &Path, fill: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E>
where
    E: From<OutputError>,
{
    let out = Output::folder(target)?;
    fill(out.dir())?;
    Ok(out.commit()?)
}

/// Writes the file `target` whole through `fill`.
pub(crate) fn write_file_with(
    target: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let out = Output::file(target)?;
    out.write(target, fill)?;
    out.commit()
}

/// Writes `contents` to the file `target`, whole.
pub(crate) fn write_file(target: &Path, contents: impl AsRef<[u8]>) -> Result<(), OutputError> {
    write_file_with(target, |f| std::io::Write::write_all(f, contents.as_ref()))
}

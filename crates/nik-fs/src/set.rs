//! A set of output files written together: staged as temporary files, then
//! committed all at once, or not at all.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{FsError, io_err};
use crate::target::{FileId, Target, resolve};

/// One file staged in a set: complete and synced under `tmp`, waiting to
/// be renamed over `target.real`.
#[derive(Debug)]
struct Staged {
    target: Target,
    tmp: PathBuf,
}

/// The outputs of one command, written all together or not at all.
///
/// [`OutputSet::stage`] writes each file completely under a hidden
/// temporary name in its own directory (`.<name>.nik-tmp-<pid>-<n>`) and
/// fsyncs it; nothing the user can see changes yet. [`OutputSet::commit`]
/// then renames every staged file into place and fsyncs the directories.
/// A set dropped without a commit (an error on the way, a panic) removes
/// its temporary files and the directories it created.
///
/// The guarantee, honestly: **any failure before `commit` — a render that
/// fails, a full disk, a refused path — leaves no output file behind and
/// every existing file untouched.** During `commit`, each file that will be
/// replaced is first hard-linked (or, where links are unsupported, copied)
/// to a hidden backup, so if a later rename fails, the files already
/// renamed are put back (restored from their backups, or removed when they
/// are new) and the commit reports the error. What no user-space program
/// can promise: a power cut or `kill -9` *during* `commit` (a few renames,
/// microseconds) can leave some files new and some old, plus hidden
/// `.nik-tmp-`/`.nik-old-` files; each file on its own is still either its
/// whole old or its whole new content.
///
/// Every staged path is checked like [`crate::check_output`]: a path that
/// is not a regular file, or that is one of the [`OutputSet::input`]s, is
/// refused, and so is staging one file twice.
#[derive(Debug, Default)]
pub struct OutputSet {
    inputs: Vec<(PathBuf, FileId)>,
    staged: Vec<Staged>,
    created_dirs: Vec<PathBuf>,
    committed: bool,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// `.<name>.nik-<what>-<pid>-<n>` beside `real`.
pub(crate) fn hidden_sibling(target: &Target, what: &str) -> PathBuf {
    let name = target
        .real
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    target
        .dir
        .join(format!(".{name}.nik-{what}-{}-{n}", std::process::id()))
}

/// fsyncs a directory so that renames in it survive a crash. File systems
/// that cannot sync a directory (EINVAL, unsupported) are not an error.
pub(crate) fn sync_dir(dir: &Path) -> Result<(), FsError> {
    #[cfg(unix)]
    {
        let result = File::open(dir).and_then(|d| d.sync_all());
        match result {
            Ok(()) => Ok(()),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::InvalidInput | io::ErrorKind::Unsupported
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(io_err("sync the directory", dir)(e)),
        }
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

impl OutputSet {
    /// An empty set without inputs.
    pub fn new() -> OutputSet {
        OutputSet::default()
    }

    /// Records `path` as an input of the command: no output of this set may
    /// be the same file (compared by device and inode, so a symbolic or hard
    /// link to it is recognised too). A path that does not exist is ignored
    /// (it cannot be overwritten, and reading it fails on its own).
    pub fn input(&mut self, path: impl AsRef<Path>) -> Result<&mut OutputSet, FsError> {
        let path = path.as_ref();
        if let Some(id) = FileId::of(path)? {
            self.inputs.push((path.to_path_buf(), id));
        }
        Ok(self)
    }

    /// Checks that `path` could be staged now, without writing anything:
    /// for refusing a bad output before a long computation.
    pub fn check(&self, path: impl AsRef<Path>) -> Result<(), FsError> {
        self.target(path.as_ref()).map(|_| ())
    }

    fn target(&self, path: &Path) -> Result<Target, FsError> {
        let target = resolve(path)?;
        if let Some(existing) = &target.existing
            && let Some((input, _)) = self.inputs.iter().find(|(_, id)| id == existing)
        {
            return Err(FsError::IsInput {
                path: path.to_path_buf(),
                input: input.clone(),
            });
        }
        if self.staged.iter().any(|s| s.target.key == target.key) {
            return Err(FsError::Duplicate {
                path: path.to_path_buf(),
            });
        }
        Ok(target)
    }

    /// Creates `dir` and its missing parents now; the ones created are
    /// removed again (when empty) if the set is not committed.
    pub fn create_dir_all(&mut self, dir: impl AsRef<Path>) -> Result<(), FsError> {
        let dir = dir.as_ref();
        let mut missing = Vec::new();
        let mut at = Some(dir);
        while let Some(d) = at {
            if d.as_os_str().is_empty() || d.exists() {
                break;
            }
            missing.push(d.to_path_buf());
            at = d.parent();
        }
        for d in missing.into_iter().rev() {
            match fs::create_dir(&d) {
                Ok(()) => self.created_dirs.push(d),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && d.is_dir() => {}
                Err(e) => return Err(io_err("create the directory", &d)(e)),
            }
        }
        match fs::metadata(dir) {
            Ok(m) if m.is_dir() => Ok(()),
            Ok(m) => Err(FsError::NotADirectory {
                path: dir.to_path_buf(),
                kind: crate::target::describe(&m),
            }),
            Err(e) => Err(io_err("create the directory", dir)(e)),
        }
    }

    /// Stages `bytes` as the new content of `path`.
    pub fn stage(&mut self, path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), FsError> {
        let path = path.as_ref();
        let shown = path.to_path_buf();
        self.stage_with(path, |f| {
            f.write_all(bytes).map_err(io_err("write", &shown))
        })
    }

    /// Stages the new content of `path` as written by `fill` into the
    /// temporary file. On any error (from `fill` or the file system) the
    /// temporary file is removed and the error returned.
    pub fn stage_with<E: From<FsError>>(
        &mut self,
        path: impl AsRef<Path>,
        fill: impl FnOnce(&mut File) -> Result<(), E>,
    ) -> Result<(), E> {
        let path = path.as_ref();
        let target = self.target(path)?;
        let tmp = hidden_sibling(&target, "tmp");
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io_err("create", path))?;
        let result = (|| {
            if target.existing.is_some()
                && let Ok(meta) = fs::metadata(&target.real)
            {
                // The new file keeps the permissions of the one it replaces.
                fs::set_permissions(&tmp, meta.permissions()).map_err(io_err("write", path))?;
            }
            fill(&mut file)?;
            file.sync_all().map_err(io_err("write", path))?;
            Ok(())
        })();
        drop(file);
        match result {
            Ok(()) => {
                self.staged.push(Staged { target, tmp });
                Ok(())
            }
            Err(e) => {
                let _ = fs::remove_file(&tmp);
                Err(e)
            }
        }
    }

    /// The paths staged so far, as given.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.staged.iter().map(|s| s.target.given.clone()).collect()
    }

    /// Number of staged files.
    pub fn len(&self) -> usize {
        self.staged.len()
    }

    /// Whether nothing is staged.
    pub fn is_empty(&self) -> bool {
        self.staged.is_empty()
    }

    /// Renames every staged file into place and fsyncs the directories;
    /// returns the paths as given. On failure every file is as before (see
    /// the type's documentation for what a crash during the commit can do).
    pub fn commit(mut self) -> Result<Vec<PathBuf>, FsError> {
        let staged = std::mem::take(&mut self.staged);
        // (target, backup of the file it replaced) of the renames done.
        let mut done: Vec<(&Target, Option<PathBuf>)> = Vec::with_capacity(staged.len());
        let mut failure = None;
        for (k, s) in staged.iter().enumerate() {
            match commit_one(s) {
                Ok(backup) => done.push((&s.target, backup)),
                Err(e) => {
                    failure = Some(e);
                    for later in &staged[k..] {
                        let _ = fs::remove_file(&later.tmp);
                    }
                    break;
                }
            }
        }
        if failure.is_none() {
            let mut dirs: Vec<&Path> = staged.iter().map(|s| s.target.dir.as_path()).collect();
            dirs.sort();
            dirs.dedup();
            failure = dirs.into_iter().find_map(|d| sync_dir(d).err());
        }
        if let Some(e) = failure {
            for (target, backup) in done.into_iter().rev() {
                match backup {
                    Some(b) => {
                        let _ = fs::rename(&b, &target.real);
                    }
                    None => {
                        let _ = fs::remove_file(&target.real);
                    }
                }
            }
            // self drops uncommitted: created directories go too.
            return Err(e);
        }
        for (_, backup) in done {
            if let Some(b) = backup {
                let _ = fs::remove_file(b);
            }
        }
        self.committed = true;
        Ok(staged.into_iter().map(|s| s.target.given).collect())
    }
}

/// Renames one staged file into place, first keeping the file it replaces
/// under a hidden backup name; returns that name.
fn commit_one(s: &Staged) -> Result<Option<PathBuf>, FsError> {
    let t = &s.target;
    // The path was checked when staged; check again in case it changed.
    let now = resolve(&t.given)?;
    if now.real != t.real {
        return Err(FsError::Io {
            action: "write",
            path: t.given.clone(),
            source: io::Error::other("the path changed while the command ran"),
        });
    }
    let backup = if now.existing.is_some() {
        let b = hidden_sibling(t, "old");
        if fs::hard_link(&t.real, &b).is_err() {
            fs::copy(&t.real, &b).map_err(io_err("back up", &t.real))?;
        }
        Some(b)
    } else {
        None
    };
    match fs::rename(&s.tmp, &t.real) {
        Ok(()) => Ok(backup),
        Err(e) => {
            if let Some(b) = backup {
                let _ = fs::remove_file(b);
            }
            Err(io_err("replace", &t.given)(e))
        }
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for s in &self.staged {
            let _ = fs::remove_file(&s.tmp);
        }
        for d in self.created_dirs.iter().rev() {
            let _ = fs::remove_dir(d);
        }
    }
}

//! Atomic output folders: a command that writes a folder writes into a sibling temporary
//! folder and renames it into place at the end, so the destination holds either nothing, the
//! complete previous result, or the complete new result, never a mix; a lock file beside the
//! destination refuses a concurrent writer.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::IoError;

/// The prefix of every temporary file or folder rocktrack writes (a folder holding one was
/// left behind by a killed run).
pub const TMP_PREFIX: &str = ".rocktrack-tmp-";

/// An output folder being written: write everything into [`OutputDir::path`], then call
/// [`OutputDir::commit`]. Dropping it without committing removes the temporary folder and
/// leaves the destination as it was.
///
/// The destination `dir` is refused when it exists, unless `force`, which replaces it whole
/// (the old folder is renamed away, the new one renamed into place, the old one removed: a
/// run killed in between leaves nothing at `dir`, never a mix). A lock file
/// `.<name>.rocktrack-lock` beside `dir`, held with an advisory lock for the writer's lifetime,
/// refuses a second concurrent writer; the operating system releases it when the process
/// dies, so a killed run never blocks the next one. Temporary folders of killed runs
/// (`.rocktrack-tmp-<name>-*` beside `dir`) are removed by the next writer.
#[derive(Debug)]
pub struct OutputDir {
    dest: PathBuf,
    tmp: PathBuf,
    parent: PathBuf,
    stem: String,
    committed: bool,
    _lock: File,
}

impl OutputDir {
    /// Prepares to write the folder `dir` (creating its parent folders).
    ///
    /// # Errors
    /// [`IoError::Write`] when `dir` has no name, its parent cannot be created, it exists and
    /// `force` is off (or it exists and is not a folder), another process is writing it, or the
    /// temporary folder cannot be created.
    pub fn create(dir: &Path, force: bool) -> Result<Self, IoError> {
        Self::open(dir, force, false)
    }

    /// As [`OutputDir::create`], but waits for a concurrent writer (in this or another
    /// process) to finish instead of refusing: for shared caches, whose caller checks after
    /// this returns whether the writer it waited for already produced `dir`.
    ///
    /// # Errors
    /// As [`OutputDir::create`], except for a concurrent writer.
    pub fn create_waiting(dir: &Path, force: bool) -> Result<Self, IoError> {
        Self::open(dir, force, true)
    }

    fn open(dir: &Path, force: bool, wait: bool) -> Result<Self, IoError> {
        let err = |message: String| IoError::Write {
            path: dir.to_path_buf(),
            source: std::io::Error::other(message),
        };
        let Some(name) = dir.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            return Err(err("an output folder needs a name".into()));
        };
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|source| IoError::Write {
            path: parent.clone(),
            source,
        })?;
        let lock_path = parent.join(format!(".{name}.rocktrack-lock"));
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(|source| IoError::Write {
                path: lock_path.clone(),
                source,
            })?;
        let locked = if wait {
            lock.lock().map_err(std::fs::TryLockError::Error)
        } else {
            lock.try_lock()
        };
        match locked {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(err(format!(
                    "another rocktrack process is writing it (lock {})",
                    lock_path.display()
                )));
            }
            Err(std::fs::TryLockError::Error(source)) => {
                return Err(IoError::Write {
                    path: lock_path,
                    source,
                });
            }
        }
        match std::fs::symlink_metadata(dir) {
            Ok(m) if !m.is_dir() => {
                return Err(err(
                    "exists and is not a folder; remove it or choose another output".into(),
                ));
            }
            Ok(_) if !force => {
                return Err(err(
                    "exists; pass --force to replace it whole, or choose another output".into(),
                ));
            }
            _ => {}
        }
        let stem = format!("{TMP_PREFIX}{name}-");
        // We hold the lock: any temporary folder of this destination is a killed run's.
        if let Ok(entries) = std::fs::read_dir(&parent) {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(&stem)
                    && e.file_type().is_ok_and(|t| t.is_dir())
                {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let tmp = unique_dir(&parent, &stem).map_err(|source| IoError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
        Ok(Self {
            dest: dir.to_path_buf(),
            tmp,
            parent,
            stem,
            committed: false,
            _lock: lock,
        })
    }

    /// The temporary folder to write into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The destination.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Renames the temporary folder into place (replacing the old folder when forced).
    ///
    /// # Errors
    /// [`IoError::Write`] when a rename fails; the destination then holds its previous
    /// content or nothing.
    pub fn commit(mut self) -> Result<(), IoError> {
        let wrap = |source| IoError::Write {
            path: self.dest.clone(),
            source,
        };
        let old = if std::fs::symlink_metadata(&self.dest).is_ok() {
            let old = unique_name(&self.parent, &format!("{}old-", self.stem));
            std::fs::rename(&self.dest, &old).map_err(wrap)?;
            Some(old)
        } else {
            None
        };
        std::fs::rename(&self.tmp, &self.dest).map_err(wrap)?;
        self.committed = true;
        if let Ok(d) = File::open(&self.parent) {
            let _ = d.sync_all();
        }
        if let Some(old) = old {
            let _ = std::fs::remove_dir_all(old);
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// The first entry of `dir` whose name starts with [`TMP_PREFIX`] (the leftover of a killed
/// writer), if any.
pub fn holds_tmp_entry(dir: &Path) -> Option<PathBuf> {
    std::fs::read_dir(dir).ok()?.flatten().find_map(|e| {
        e.file_name()
            .to_string_lossy()
            .starts_with(TMP_PREFIX)
            .then(|| e.path())
    })
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn unique_name(parent: &Path, stem: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    parent.join(format!("{stem}{}-{nanos:x}-{k}", std::process::id()))
}

/// Creates a fresh folder `parent/<stem>…` with the default mode, so the umask applies.
fn unique_dir(parent: &Path, stem: &str) -> std::io::Result<PathBuf> {
    loop {
        let p = unique_name(parent, stem);
        match std::fs::create_dir(&p) {
            Ok(()) => return Ok(p),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_replaces_only_when_forced_and_drop_cleans_up() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("out");
        let w = OutputDir::create(&dest, false).unwrap();
        std::fs::write(w.path().join("a.txt"), "1").unwrap();
        assert!(!dest.exists());
        w.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dest.join("a.txt")).unwrap(), "1");

        let err = OutputDir::create(&dest, false).unwrap_err().to_string();
        assert!(err.contains("--force"), "{err}");

        // Dropped without commit: the old folder stays, no temporary folder is left.
        let w = OutputDir::create(&dest, true).unwrap();
        std::fs::write(w.path().join("b.txt"), "2").unwrap();
        drop(w);
        assert!(dest.join("a.txt").exists() && !dest.join("b.txt").exists());

        let w = OutputDir::create(&dest, true).unwrap();
        std::fs::write(w.path().join("b.txt"), "2").unwrap();
        w.commit().unwrap();
        assert!(!dest.join("a.txt").exists() && dest.join("b.txt").exists());
        let leftovers: Vec<_> = std::fs::read_dir(root.path())
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(TMP_PREFIX))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }

    #[test]
    fn a_second_writer_is_refused_and_stale_temporaries_are_removed() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("seq");
        let stale = root.path().join(format!("{TMP_PREFIX}seq-killed"));
        std::fs::create_dir(&stale).unwrap();
        let first = OutputDir::create(&dest, false).unwrap();
        assert!(!stale.exists());
        let err = OutputDir::create(&dest, false).unwrap_err().to_string();
        assert!(err.contains("another rocktrack process"), "{err}");
        drop(first);
        assert!(OutputDir::create(&dest, false).is_ok());
    }

    #[test]
    fn a_waiting_writer_runs_after_the_first_one() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("cache-entry");
        let first = OutputDir::create(&dest, false).unwrap();
        std::fs::write(first.path().join("a.txt"), "1").unwrap();
        let waiter = {
            let dest = dest.clone();
            std::thread::spawn(move || {
                let w = OutputDir::create_waiting(&dest, true).unwrap();
                // The first writer committed before this one got the lock.
                dest.join("a.txt").exists() && std::fs::read_dir(w.path()).unwrap().next().is_none()
            })
        };
        std::thread::sleep(std::time::Duration::from_millis(50));
        first.commit().unwrap();
        assert!(waiter.join().unwrap());
        // The waiter was dropped without committing: the first result stays.
        assert_eq!(std::fs::read_to_string(dest.join("a.txt")).unwrap(), "1");
    }

    #[test]
    fn a_file_at_the_destination_is_refused_even_when_forced() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("f");
        std::fs::write(&dest, "x").unwrap();
        let err = OutputDir::create(&dest, true).unwrap_err().to_string();
        assert!(err.contains("not a folder"), "{err}");
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "x");
        assert!(holds_tmp_entry(root.path()).is_none());
    }
}

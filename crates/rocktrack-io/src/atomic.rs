//! Atomic file output: write a temporary file in the destination's directory, then rename it
//! over the destination, so an error never leaves a half-written file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::IoError;

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
///
/// * A symlink at `path` is followed: its target is replaced, the link is kept.
/// * A FIFO, character device or socket at `path` is written through (opened for writing,
///   never replaced by a regular file).
/// * A replaced regular file keeps its permission bits; a new file gets `0666` minus the
///   umask (`0644` with the usual umask 022), like any other program's output.
///
/// Hard links to a replaced file are not preserved (the rename gives it a new inode).
///
/// # Errors
/// [`IoError::Write`] when the temporary file cannot be created, written or renamed, or the
/// destination is a folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let wrap = |source: std::io::Error| IoError::Write {
        path: path.to_path_buf(),
        source,
    };
    let target = resolve_symlinks(path);
    let existing = std::fs::metadata(&target).ok();
    if let Some(m) = &existing {
        if m.is_dir() {
            return Err(wrap(std::io::Error::other("is a folder")));
        }
        if !m.is_file() {
            // A FIFO or device: write through, as a shell redirection would.
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(wrap)?;
            return f.write_all(bytes).map_err(wrap);
        }
    }
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(crate::outdir::TMP_PREFIX);
    if let Some(p) = default_permissions() {
        builder.permissions(p);
    }
    let mut tmp = builder.tempfile_in(dir).map_err(wrap)?;
    tmp.write_all(bytes).map_err(wrap)?;
    if let Some(m) = &existing {
        // An explicit chmod ignores the umask: the old file's mode is kept exactly.
        tmp.as_file()
            .set_permissions(m.permissions())
            .map_err(wrap)?;
    }
    tmp.as_file().sync_all().map_err(wrap)?;
    tmp.persist(&target).map_err(|e| wrap(e.error))?;
    Ok(())
}

/// `path` with every symlink (of the final component, repeatedly) replaced by its target;
/// `path` itself when it is not a symlink. A dangling link resolves to the missing target.
fn resolve_symlinks(path: &Path) -> PathBuf {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::read_link(&p) {
            Ok(t) if t.is_absolute() => p = t,
            Ok(t) => p = p.parent().map_or_else(|| t.clone(), |d| d.join(&t)),
            Err(_) => break,
        }
    }
    p
}

/// `0666`: the create call applies the umask (instead of the temporary file's `0600`).
#[cfg(unix)]
fn default_permissions() -> Option<std::fs::Permissions> {
    use std::os::unix::fs::PermissionsExt;
    Some(std::fs::Permissions::from_mode(0o666))
}

#[cfg(not(unix))]
fn default_permissions() -> Option<std::fs::Permissions> {
    None
}

#[cfg(all(test, unix))]
mod tests {
    use std::os::unix::fs::{FileTypeExt, PermissionsExt};

    use super::*;

    #[test]
    fn keeps_modes_follows_symlinks_and_writes_through_devices() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.txt");
        write_atomic(&f, b"1").unwrap();
        let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
        // Whatever the umask, a new file is not the 0600 of a bare temporary file unless the
        // umask says so, and never has bits outside 0666.
        assert_eq!(mode & !0o666, 0, "{mode:o}");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&f, b"2").unwrap();
        let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);

        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink("a.txt", &link).unwrap();
        write_atomic(&link, b"3").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "3");

        write_atomic(Path::new("/dev/null"), b"x").unwrap();
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );

        let err = write_atomic(dir.path(), b"x").unwrap_err().to_string();
        assert!(err.contains("is a folder"), "{err}");
    }
}

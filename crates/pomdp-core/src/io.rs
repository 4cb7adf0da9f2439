//! Writing output files so that a failure never leaves a truncated file where a good one was.
//!
//! [`write_atomic`] writes one file: the bytes go to a temporary file in the target's directory, which
//! is flushed to disk and renamed over the target (a rename within one directory is atomic on POSIX
//! file systems). Readers see either the old file or the new one, never a mixture or a truncation.
//!
//! [`PendingFile`] splits that in two, for programs that write several outputs after a long
//! computation: [`PendingFile::create`] opens the temporary file *before* the work starts, so an
//! unwritable place fails at once, and [`commit_all`] replaces every target or, when one replacement
//! fails, puts the old files back, so that a set of outputs (a policy and its drawing, say) is either
//! all new or all old.
//!
//! ```
//! use pomdp_core::io::{PendingFile, commit_all, write_atomic};
//! let dir = std::env::temp_dir().join(format!("pomdp-core-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! write_atomic(dir.join("a.txt"), "old").unwrap();
//! let mut a = PendingFile::create(dir.join("a.txt")).unwrap(); // fails here for a bad place
//! let mut b = PendingFile::create(dir.join("b.txt")).unwrap();
//! a.write_all(b"new a").unwrap();
//! b.write_all(b"new b").unwrap();
//! commit_all(vec![a, b]).unwrap();
//! assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "new a");
//! assert_eq!(std::fs::read_to_string(dir.join("b.txt")).unwrap(), "new b");
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{Error, Result};

/// Distinguishes the temporary files of one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

fn io_error(path: &Path, what: &str, e: &std::io::Error) -> Error {
    Error::Io { path: path.to_path_buf(), message: format!("{what}: {e}") }
}

/// A sibling of `target` named `.NAME.PID-N.TAG` that does not exist yet.
fn sibling(dir: &Path, name: &str, tag: &str) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.{}-{n}.{tag}", std::process::id()))
}

/// An output file being written: the bytes go to a temporary file beside the target, which replaces
/// the target only on [`PendingFile::commit`] or [`commit_all`]. Dropping it uncommitted removes the
/// temporary file and leaves the target as it was.
#[derive(Debug)]
pub struct PendingFile {
    /// The path as given (for messages).
    target: PathBuf,
    /// The file replaced: the target, or what it links to.
    real: PathBuf,
    temp: PathBuf,
    file: Option<File>,
}

impl PendingFile {
    /// Open a temporary file in the directory of `target`, so that a place that cannot be written
    /// fails now rather than after the work.
    ///
    /// # Errors
    /// [`Error::Io`] naming `target` when it has no file name, is a directory, or its directory does
    /// not exist or cannot be written.
    pub fn create(target: impl AsRef<Path>) -> Result<Self> {
        let target = target.as_ref();
        if target.file_name().is_none() {
            return Err(Error::Io { path: target.to_path_buf(), message: "not a file name".into() });
        }
        let refuse = |message: &str| Err(Error::Io { path: target.to_path_buf(), message: message.into() });
        match std::fs::metadata(target) {
            Ok(meta) if meta.is_dir() => return refuse("is a directory"),
            Ok(meta) if !meta.is_file() => {
                return refuse("is not a regular file (outputs are written beside it and renamed over it)");
            }
            _ => {}
        }
        // A symbolic link is followed: the file it points to is replaced, the link kept.
        let real = match std::fs::symlink_metadata(target) {
            Ok(meta) if meta.file_type().is_symlink() => match target.canonicalize() {
                Ok(real) => real,
                Err(_) => return refuse("is a symbolic link to a missing file"),
            },
            _ => target.to_path_buf(),
        };
        let Some(name) = real.file_name().and_then(|n| n.to_str()).map(str::to_owned) else {
            return refuse("not a file name");
        };
        let dir = match real.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut last = None;
        for _ in 0..16 {
            let temp = sibling(&dir, &name, "tmp");
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(file) => return Ok(PendingFile { target: target.to_path_buf(), real, temp, file: Some(file) }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(io_error(target, "cannot create a file in its directory", &e)),
            }
        }
        let e = last.unwrap_or_else(|| std::io::Error::other("no free temporary name"));
        Err(io_error(target, "cannot create a file in its directory", &e))
    }

    /// The file this will replace.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Append bytes to the pending contents.
    ///
    /// # Errors
    /// [`Error::Io`] naming the target (a full disk, say); the target is untouched.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<()> {
        let file = self.file.as_mut().ok_or_else(|| Error::Io {
            path: self.target.clone(),
            message: "the pending file is already closed".into(),
        })?;
        file.write_all(bytes).map_err(|e| io_error(&self.target, "write failed", &e))
    }

    /// Flush the contents to disk and close the temporary file.
    fn finish(&mut self) -> Result<()> {
        if let Some(mut file) = self.file.take() {
            file.flush().map_err(|e| io_error(&self.target, "write failed", &e))?;
            file.sync_all().map_err(|e| io_error(&self.target, "write failed", &e))?;
        }
        Ok(())
    }

    /// Replace the target with the contents written.
    ///
    /// # Errors
    /// [`Error::Io`] naming the target; the target is then as it was.
    pub fn commit(self) -> Result<()> {
        commit_all(vec![self])
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        self.file = None;
        // Best effort: after a commit the temporary file no longer exists.
        let _ = std::fs::remove_file(&self.temp);
    }
}

/// The same file whatever the spelling: the canonical directory and the file name.
fn identity(path: &Path) -> PathBuf {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    dir.join(path.file_name().unwrap_or_default())
}

/// Replace every target of `files` with its pending contents, or none of them.
///
/// The contents are flushed to disk first; each existing target is kept under a temporary name
/// (a hard link, or a copy where links are not supported) while the new files are renamed into place,
/// and when a rename fails the targets already replaced get their old contents back. The kept copies
/// are removed at the end. A new file takes the permissions of the file it replaces.
///
/// # Errors
/// [`Error::Io`] naming the target that failed (or appearing twice); every target is then as it was
/// (unless restoring itself fails, which the message says).
pub fn commit_all(mut files: Vec<PendingFile>) -> Result<()> {
    for (i, f) in files.iter().enumerate() {
        let id = identity(&f.real);
        if files[..i].iter().any(|g| identity(&g.real) == id) {
            return Err(Error::Io { path: f.target.clone(), message: "is named twice among the outputs".into() });
        }
    }
    for f in &mut files {
        f.finish()?;
    }
    // Keep the old files.
    let mut backups: Vec<Option<PathBuf>> = Vec::with_capacity(files.len());
    let remove_backups = |backups: &[Option<PathBuf>]| {
        for b in backups.iter().flatten() {
            let _ = std::fs::remove_file(b);
        }
    };
    for f in &files {
        let backup = match std::fs::symlink_metadata(&f.real) {
            Ok(meta) if meta.is_file() => {
                let dir = f.temp.parent().unwrap_or(Path::new("."));
                let name = f.real.file_name().and_then(|n| n.to_str()).unwrap_or("out");
                let b = sibling(dir, name, "old");
                let kept = std::fs::hard_link(&f.real, &b).or_else(|_| std::fs::copy(&f.real, &b).map(|_| ()));
                if let Err(e) = kept {
                    remove_backups(&backups);
                    return Err(io_error(&f.target, "cannot keep a copy of the old file", &e));
                }
                let _ = std::fs::set_permissions(&f.temp, meta.permissions());
                Some(b)
            }
            Ok(_) => {
                remove_backups(&backups);
                return Err(Error::Io { path: f.target.clone(), message: "exists and is not a regular file".into() });
            }
            Err(_) => None,
        };
        backups.push(backup);
    }
    for i in 0..files.len() {
        if let Err(e) = std::fs::rename(&files[i].temp, &files[i].real) {
            let mut message = format!("cannot replace it: {e}");
            for j in 0..i {
                let restored = match &backups[j] {
                    Some(b) => std::fs::rename(b, &files[j].real),
                    None => std::fs::remove_file(&files[j].real),
                };
                if let Err(e2) = restored {
                    message.push_str(&format!("; and {} could not be restored: {e2}", files[j].target.display()));
                }
            }
            remove_backups(&backups[i..]);
            return Err(Error::Io { path: files[i].target.clone(), message });
        }
    }
    remove_backups(&backups);
    // Make the renames durable (best effort: not every platform can sync a directory).
    for f in &files {
        if let Some(dir) = f.temp.parent()
            && let Ok(d) = File::open(if dir.as_os_str().is_empty() { Path::new(".") } else { dir })
        {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Write `contents` to `path` atomically: a temporary file in the same directory, flushed and renamed
/// over `path`. On failure `path` is as it was.
///
/// ```
/// let path = std::env::temp_dir().join(format!("pomdp-core-write-atomic-{}.txt", std::process::id()));
/// pomdp_core::io::write_atomic(&path, "hello").unwrap();
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "hello");
/// assert!(pomdp_core::io::write_atomic("/nonexistent-dir/x.txt", "hello").is_err());
/// # std::fs::remove_file(&path).unwrap();
/// ```
///
/// # Errors
/// [`Error::Io`] naming `path`.
pub fn write_atomic(path: impl AsRef<Path>, contents: impl AsRef<[u8]>) -> Result<()> {
    let mut f = PendingFile::create(path)?;
    f.write_all(contents.as_ref())?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pomdp-core-io-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_and_leaves_no_temporary_file() {
        let d = dir("replace");
        let p = d.join("x.json");
        write_atomic(&p, "one").unwrap();
        write_atomic(&p, "two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(entries(&d), vec!["x.json"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn bad_places_fail_at_create_naming_the_target() {
        let d = dir("bad");
        for bad in [d.join("missing/x.json"), d.clone(), PathBuf::from("/")] {
            let err = PendingFile::create(&bad).unwrap_err();
            match &err {
                Error::Io { path, .. } => assert_eq!(path, &bad),
                other => panic!("{other:?}"),
            }
        }
        assert!(entries(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_uncommitted_file_leaves_the_target_alone() {
        let d = dir("drop");
        let p = d.join("x");
        write_atomic(&p, "old").unwrap();
        let mut f = PendingFile::create(&p).unwrap();
        f.write_all(b"half").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(entries(&d), vec!["x"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_rename_puts_every_old_file_back() {
        let d = dir("rollback");
        let (a, b, c) = (d.join("a"), d.join("b"), d.join("c"));
        write_atomic(&a, "old a").unwrap();
        let mut fa = PendingFile::create(&a).unwrap();
        let mut fb = PendingFile::create(&b).unwrap();
        let mut fc = PendingFile::create(&c).unwrap();
        fa.write_all(b"new a").unwrap();
        fb.write_all(b"new b").unwrap();
        fc.write_all(b"new c").unwrap();
        // The last rename fails (its temporary file vanished): a and b are put back as they were.
        std::fs::remove_file(&fc.temp).unwrap();
        let err = commit_all(vec![fa, fb, fc]).unwrap_err();
        assert!(matches!(&err, Error::Io { path, .. } if path == &c), "{err:?}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert!(!b.exists() && !c.exists());
        assert_eq!(entries(&d), vec!["a"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_target_that_became_a_directory_changes_nothing() {
        let d = dir("became-dir");
        let (a, c) = (d.join("a"), d.join("c"));
        write_atomic(&a, "old a").unwrap();
        let mut fa = PendingFile::create(&a).unwrap();
        let fc = PendingFile::create(&c).unwrap();
        fa.write_all(b"new a").unwrap();
        std::fs::create_dir_all(c.join("inside")).unwrap();
        let err = commit_all(vec![fa, fc]).unwrap_err();
        assert!(matches!(&err, Error::Io { path, .. } if path == &c), "{err:?}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(entries(&d), vec!["a", "c"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn the_same_target_twice_is_refused() {
        let d = dir("twice");
        let f1 = PendingFile::create(d.join("x")).unwrap();
        let f2 = PendingFile::create(d.join(".").join("x")).unwrap();
        assert!(commit_all(vec![f1, f2]).is_err());
        assert!(entries(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn links_are_followed_and_special_files_refused_at_create() {
        let d = dir("links");
        let (real, link, dangling) = (d.join("real"), d.join("link"), d.join("dangling"));
        write_atomic(&real, "old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        std::os::unix::fs::symlink(d.join("nowhere"), &dangling).unwrap();
        write_atomic(&link, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        let err = PendingFile::create(&dangling).unwrap_err().to_string();
        assert!(err.contains("missing file"), "{err}");
        let err = PendingFile::create("/dev/null").unwrap_err().to_string();
        assert!(err.contains("not a regular file"), "{err}");
        // The same file through a link and directly is named twice.
        let (f1, f2) = (PendingFile::create(&real).unwrap(), PendingFile::create(&link).unwrap());
        assert!(commit_all(vec![f1, f2]).is_err());
        assert_eq!(entries(&d), vec!["dangling", "link", "real"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn the_new_file_keeps_the_old_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("perm");
        let p = d.join("x");
        write_atomic(&p, "old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&p, "new").unwrap();
        assert_eq!(std::fs::metadata(&p).unwrap().permissions().mode() & 0o777, 0o640);
        std::fs::remove_dir_all(&d).unwrap();
    }
}

//! Writing an output file all or nothing.
//!
//! [`AtomicFile::create`] checks the path before a run starts and opens a
//! temporary file beside it; [`AtomicFile::commit`] renames the finished
//! file into place. Dropping it instead (a failure, an interrupt) removes
//! the temporary file, so the path never holds a partial log.
//!
//! The rename replaces what is at the path, so the checks refuse what a
//! rename would destroy rather than write: a device, a pipe or a socket
//! (`-o /dev/null` would otherwise replace the device node when run as
//! root). A symbolic link is followed: the file it names is replaced and
//! the link kept.

use std::fs::File;
use std::path::{Path, PathBuf};

/// A temporary file that becomes `target` on [`AtomicFile::commit`].
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    tmp: tempfile::NamedTempFile,
}

impl AtomicFile {
    /// Checks `out` and opens the temporary file beside it. The error says
    /// what is wrong with the path, naming it.
    pub fn create(out: &Path) -> Result<Self, String> {
        let shown = out.display();
        if out.as_os_str().is_empty() {
            return Err("the output path is empty".into());
        }
        if out
            .as_os_str()
            .to_string_lossy()
            .ends_with(std::path::MAIN_SEPARATOR)
        {
            return Err(format!("cannot write {shown}: it names a directory"));
        }
        let target = resolve_link(out)?;
        match std::fs::metadata(&target) {
            Ok(m) if m.is_dir() => {
                return Err(format!("cannot write {shown}: it is a directory"));
            }
            Ok(m) if !m.is_file() => {
                return Err(format!(
                    "cannot write {shown}: it is not a regular file (a device, pipe or socket); \
                     give the path of a file"
                ));
            }
            _ => {}
        }
        let dir = parent_dir(&target);
        match std::fs::metadata(&dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(format!(
                    "cannot write {shown}: {} is not a directory",
                    dir.display()
                ));
            }
            Err(_) => {
                return Err(format!(
                    "cannot write {shown}: directory {} does not exist",
                    dir.display()
                ));
            }
        }
        let tmp = tempfile::Builder::new()
            .prefix(".coop-")
            .suffix(".tmp")
            .tempfile_in(&dir)
            .map_err(|e| {
                format!(
                    "cannot write {shown}: cannot create a file in {}: {e}",
                    dir.display()
                )
            })?;
        Ok(Self { target, tmp })
    }

    /// The temporary file, to write the contents into.
    pub fn file(&mut self) -> &mut File {
        self.tmp.as_file_mut()
    }

    /// Renames the written file into place, readable by all (tempfile
    /// creates 0600 files; a log is an ordinary document).
    pub fn commit(self) -> Result<(), String> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = self
                .tmp
                .as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644));
        }
        let target = self.target;
        self.tmp
            .persist(&target)
            .map(|_| ())
            .map_err(|e| format!("cannot write {}: {}", target.display(), e.error))
    }
}

/// The path a rename at `out` should replace: `out` itself, or, for a
/// symbolic link, the file it names (followed to the end of a chain).
fn resolve_link(out: &Path) -> Result<PathBuf, String> {
    let mut path = out.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&path)
                    .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
                path = parent_dir(&path).join(to);
            }
            _ => return Ok(path),
        }
    }
    Err(format!(
        "cannot write {}: too many levels of symbolic links",
        out.display()
    ))
}

/// The directory a file at `out` goes in (`.` for a bare name).
fn parent_dir(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("coop-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn commit_writes_and_drop_leaves_nothing() {
        let d = scratch("commit");
        let out = d.join("x.mcap");
        let mut f = AtomicFile::create(&out).unwrap();
        f.file().write_all(b"abc").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"abc");
        let mut f = AtomicFile::create(&out).unwrap();
        f.file().write_all(b"partial").unwrap();
        drop(f);
        assert_eq!(std::fs::read(&out).unwrap(), b"abc", "unchanged");
        let names: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file left: {names:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn links_are_followed_and_special_files_refused() {
        let d = scratch("links");
        let real = d.join("real.mcap");
        std::fs::write(&real, b"old").unwrap();
        let link = d.join("link.mcap");
        std::os::unix::fs::symlink("real.mcap", &link).unwrap();
        let mut f = AtomicFile::create(&link).unwrap();
        f.file().write_all(b"new").unwrap();
        f.commit().unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        // A device (or pipe, or socket) would be replaced by the rename.
        let e = AtomicFile::create(Path::new("/dev/null")).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        let e = AtomicFile::create(&d.join("sub/")).unwrap_err();
        assert!(e.contains("names a directory"), "{e}");
        let e = AtomicFile::create(&real.join("x.mcap")).unwrap_err();
        assert!(e.contains("is not a directory"), "{e}");
        let e = AtomicFile::create(&d.join("missing/x.mcap")).unwrap_err();
        assert!(e.contains("does not exist"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}

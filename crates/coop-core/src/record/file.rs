//! Writing an output file all or nothing: the one place coop-core touches
//! the file system.
//!
//! [`AtomicFile::create`] checks the path before a run starts and opens a
//! temporary file in the same directory; [`AtomicFile::commit`] puts the
//! finished file in place. Dropping it instead (a failure, an interrupt)
//! removes the temporary file, so the path never holds a partial log.
//! [`write_atomically`] does all of it around one writing function, for the
//! CLI and the Python module alike.
//!
//! On Linux the temporary file has no name (`O_TMPFILE`): a process killed
//! with SIGKILL leaves nothing behind. It is linked into place at the end.
//! Where that is not available (another system, or a file system without
//! it), the temporary file is named `.coop-PID-XXXXXX.tmp`, and creating
//! one removes those that a dead process left in that directory.
//!
//! The final rename replaces what is at the path, so the checks refuse
//! what a rename would destroy rather than write: a device, a pipe or a
//! socket (`-o /dev/null` would otherwise replace the device node when run
//! as root). A symbolic link is followed: the file it names is replaced and
//! the link kept.

use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The temporary file behind an [`AtomicFile`].
#[derive(Debug)]
enum Temp {
    /// Linux `O_TMPFILE`: no name until it is linked into place.
    #[cfg(target_os = "linux")]
    Unnamed(File),
    /// A named file beside the target, removed on drop.
    Named(tempfile::NamedTempFile),
}

/// A temporary file that becomes `target` on [`AtomicFile::commit`].
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    shown: String,
    temp: Temp,
}

/// Prefix of coop's named temporary files.
const TEMP_PREFIX: &str = ".coop-";
/// Suffix of coop's named temporary files.
const TEMP_SUFFIX: &str = ".tmp";

impl AtomicFile {
    /// Checks `out` and opens the temporary file beside it. The error says
    /// what is wrong with the path, naming it.
    pub fn create(out: &Path) -> Result<Self, String> {
        let shown = out.display().to_string();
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
            Ok(_) => {}
            // The name itself is checked here, before any run: a name or
            // path too long for the file system fails now, not at the end.
            Err(e) if is_name_too_long(&e) => return Err(name_too_long(&shown, &target)),
            Err(_) => {}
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
        let temp = open_temp(&dir).map_err(|e| {
            format!(
                "cannot write {shown}: cannot create a file in {}: {}",
                dir.display(),
                io_message(&e, &dir)
            )
        })?;
        Ok(Self {
            target,
            shown,
            temp,
        })
    }

    /// The temporary file, to write the contents into.
    pub fn file(&mut self) -> &mut File {
        match &mut self.temp {
            #[cfg(target_os = "linux")]
            Temp::Unnamed(f) => f,
            Temp::Named(t) => t.as_file_mut(),
        }
    }

    /// Puts the written file in place, readable by all (a log is an
    /// ordinary document).
    pub fn commit(self) -> Result<(), String> {
        let shown = self.shown;
        let target = self.target;
        let fail = |e: io::Error| format!("cannot write {shown}: {}", io_message(&e, &target));
        match self.temp {
            #[cfg(target_os = "linux")]
            Temp::Unnamed(f) => link_into_place(&f, &target).map_err(fail),
            Temp::Named(t) => {
                #[cfg(unix)]
                {
                    use std::os::unix::fs::PermissionsExt;
                    let _ = t
                        .as_file()
                        .set_permissions(std::fs::Permissions::from_mode(0o644));
                }
                t.persist(&target).map(drop).map_err(|e| fail(e.error))
            }
        }
    }
}

/// Why a [`write_atomically`] failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WriteError {
    /// The cancel flag was set: nothing was put in place.
    Cancelled,
    /// The path cannot take the file, or writing failed; names the path
    /// (and says when the disk is full).
    Failed(String),
}

/// Writes `out` all or nothing: `write` fills an [`AtomicFile`] through a
/// buffer; the file is put in place only when it succeeded and `cancel`
/// was not set. A write that fails for lack of space says so, naming the
/// directory, whatever error `write` made of it.
pub fn write_atomically<F>(
    out: &Path,
    cancel: Option<&AtomicBool>,
    write: F,
) -> Result<(), WriteError>
where
    F: FnOnce(&mut BufWriter<Tracked<'_>>) -> Result<(), String>,
{
    let mut file = AtomicFile::create(out).map_err(WriteError::Failed)?;
    let shown = file.shown.clone();
    let target = file.target.clone();
    let mut io_error = None;
    let result = {
        let mut w = BufWriter::new(Tracked {
            file: file.file(),
            error: &mut io_error,
        });
        write(&mut w).and_then(|()| w.flush().map_err(|e| e.to_string()))
    };
    if let Err(e) = result {
        let why = match io_error {
            Some(io) => io_message(&io, &target),
            None => e,
        };
        return Err(WriteError::Failed(format!("cannot write {shown}: {why}")));
    }
    if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
        return Err(WriteError::Cancelled);
    }
    file.commit().map_err(WriteError::Failed)
}

/// Writes `result` as an MCAP log at `out`, all or nothing
/// ([`write_atomically`] around [`super::mcap::write_log`]): what `coop run
/// -o`, `coop.run(log=...)` and the learning environment's episode logs
/// all write through. Returns how many messages the log holds.
pub fn write_log_file(
    out: &Path,
    result: &super::RunResult,
    cancel: Option<&AtomicBool>,
) -> Result<u64, WriteError> {
    let mut messages = 0;
    write_atomically(out, cancel, |w| {
        messages = super::mcap::write_log(w, result).map_err(|e| e.to_string())?;
        Ok(())
    })?;
    Ok(messages)
}

/// The file behind [`write_atomically`]'s buffer: it keeps the first I/O
/// error, which encoders tend to wrap beyond recognition.
pub struct Tracked<'a> {
    file: &'a mut File,
    error: &'a mut Option<io::Error>,
}

impl Tracked<'_> {
    fn keep<T>(&mut self, r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r {
            if self.error.is_none() {
                *self.error = Some(match e.raw_os_error() {
                    Some(code) => io::Error::from_raw_os_error(code),
                    None => io::Error::new(e.kind(), e.to_string()),
                });
            }
        }
        r
    }
}

impl Write for Tracked<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.file.write(buf);
        self.keep(r)
    }

    fn flush(&mut self) -> io::Result<()> {
        let r = self.file.flush();
        self.keep(r)
    }
}

impl Seek for Tracked<'_> {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        let r = self.file.seek(pos);
        self.keep(r)
    }
}

/// Whether `e` means the disk (or the user's quota) is full.
fn is_disk_full(e: &io::Error) -> bool {
    #[cfg(unix)]
    {
        matches!(e.raw_os_error(), Some(libc::ENOSPC | libc::EDQUOT))
    }
    #[cfg(windows)]
    {
        // ERROR_HANDLE_DISK_FULL, ERROR_DISK_FULL.
        matches!(e.raw_os_error(), Some(39 | 112))
    }
    #[cfg(not(any(unix, windows)))]
    {
        let _ = e;
        false
    }
}

/// `e` in words, saying plainly when the disk is full and where.
fn io_message(e: &io::Error, near: &Path) -> String {
    if is_disk_full(e) {
        let dir = if near.is_dir() {
            near.to_path_buf()
        } else {
            parent_dir(near)
        };
        return format!("the disk is full (no space left in {}; {e})", dir.display());
    }
    e.to_string()
}

/// Whether `e` says a name or path is too long for the file system.
fn is_name_too_long(e: &io::Error) -> bool {
    #[cfg(unix)]
    {
        e.raw_os_error() == Some(libc::ENAMETOOLONG)
    }
    #[cfg(windows)]
    {
        // ERROR_FILENAME_EXCED_RANGE.
        e.raw_os_error() == Some(206)
    }
    #[cfg(not(any(unix, windows)))]
    {
        let _ = e;
        false
    }
}

fn name_too_long(shown: &str, target: &Path) -> String {
    let name = target.file_name().map_or(0, |n| n.len());
    format!(
        "cannot write {shown}: the file name ({name} bytes) or the path ({} bytes) \
         is longer than the file system allows (most allow 255 bytes a name)",
        target.as_os_str().len()
    )
}

#[cfg(target_os = "linux")]
fn open_temp(dir: &Path) -> io::Result<Temp> {
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    let unnamed = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .mode(0o644)
        .custom_flags(libc::O_TMPFILE)
        .open(dir);
    match unnamed {
        // Linking goes through /proc; without it, use a named file.
        Ok(f) if Path::new(&format!("/proc/self/fd/{}", f.as_raw_fd())).exists() => {
            Ok(Temp::Unnamed(f))
        }
        Ok(_) => open_named(dir),
        Err(e) if is_disk_full(&e) => Err(e),
        // No O_TMPFILE on this file system (or kernel): a named file.
        Err(_) => open_named(dir),
    }
}

#[cfg(not(target_os = "linux"))]
fn open_temp(dir: &Path) -> io::Result<Temp> {
    open_named(dir)
}

fn open_named(dir: &Path) -> io::Result<Temp> {
    remove_stale(dir);
    tempfile::Builder::new()
        .prefix(&format!("{TEMP_PREFIX}{}-", std::process::id()))
        .suffix(TEMP_SUFFIX)
        .tempfile_in(dir)
        .map(Temp::Named)
}

/// Removes the named temporary files that processes no longer running
/// left in `dir` (a SIGKILL skips every clean-up). Best effort: a file
/// that cannot be examined or removed stays.
fn remove_stale(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(TEMP_PREFIX))
            .filter(|n| n.ends_with(TEMP_SUFFIX))
            .and_then(|n| n.split_once('-'))
            .and_then(|(pid, _)| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if !process_alive(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Whether process `pid` runs on this machine (when unsure: yes).
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return true;
        };
        // Signal 0 checks existence; EPERM means it exists as another user.
        // SAFETY: kill with signal 0 sends nothing and touches no memory.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// Links the unnamed file `f` at `target`: straight to it when nothing is
/// there, else to a fresh name beside it and renamed over it.
#[cfg(target_os = "linux")]
fn link_into_place(f: &File, target: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    use std::os::unix::io::AsRawFd;
    let from = CString::new(format!("/proc/self/fd/{}", f.as_raw_fd())).expect("no NUL");
    let link = |to: &Path| -> io::Result<()> {
        let to = CString::new(to.as_os_str().as_bytes())
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "path contains NUL"))?;
        // SAFETY: both are valid NUL-terminated paths; linkat reads them only.
        let r = unsafe {
            libc::linkat(
                libc::AT_FDCWD,
                from.as_ptr(),
                libc::AT_FDCWD,
                to.as_ptr(),
                libc::AT_SYMLINK_FOLLOW,
            )
        };
        if r == 0 {
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    };
    match link(target) {
        Ok(()) => return Ok(()),
        Err(e) if e.kind() != io::ErrorKind::AlreadyExists => return Err(e),
        Err(_) => {}
    }
    let dir = parent_dir(target);
    for n in 0u32.. {
        let name = dir.join(format!(
            "{TEMP_PREFIX}{}-{n}{TEMP_SUFFIX}",
            std::process::id()
        ));
        match link(&name) {
            Ok(()) => {
                return std::fs::rename(&name, target).inspect_err(|_| {
                    let _ = std::fs::remove_file(&name);
                });
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
    unreachable!("u32 names run out only after 4 billion collisions")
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

    #[test]
    fn a_run_killed_while_writing_leaves_no_file() {
        let d = scratch("killed");
        let out = d.join("x.mcap");
        let mut f = AtomicFile::create(&out).unwrap();
        f.file().write_all(&[7; 100_000]).unwrap();
        // A SIGKILL runs no destructor: neither does forget.
        std::mem::forget(f);
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        if cfg!(target_os = "linux") {
            assert!(names.is_empty(), "an unnamed temporary file: {names:?}");
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn named_temporary_files_of_dead_processes_are_removed() {
        let d = scratch("stale");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = d.join(format!(".coop-{dead}-AbC123.tmp"));
        let mine = d.join(format!(".coop-{}-XyZ789.tmp", std::process::id()));
        let other = d.join("notes.tmp");
        for p in [&stale, &mine, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        let t = open_named(&d).unwrap();
        if cfg!(unix) {
            assert!(!stale.exists(), "a dead process's file is removed");
        }
        assert!(mine.exists() && other.exists(), "only stale coop files go");
        drop(t);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn names_too_long_are_refused_before_anything_runs() {
        let d = scratch("long");
        let e = AtomicFile::create(&d.join(format!("{}.mcap", "a".repeat(300)))).unwrap_err();
        assert!(e.contains("longer than the file system allows"), "{e}");
        assert!(AtomicFile::create(&d.join(format!("{}.mcap", "a".repeat(200)))).is_ok());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_full_disk_is_named_as_such() {
        let e = io::Error::from_raw_os_error(libc::ENOSPC);
        let m = io_message(&e, Path::new("/tmp/x.mcap"));
        assert!(
            m.starts_with("the disk is full (no space left in /tmp;"),
            "{m}"
        );
        assert_eq!(
            io_message(&io::Error::from_raw_os_error(libc::EACCES), Path::new("/x")),
            io::Error::from_raw_os_error(libc::EACCES).to_string()
        );
    }

    #[test]
    fn write_atomically_commits_or_leaves_nothing() {
        let d = scratch("write");
        let out = d.join("x.mcap");
        write_atomically(&out, None, |w| {
            w.write_all(b"log").map_err(|e| e.to_string())
        })
        .unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"log");
        let e = write_atomically(&out, None, |w| {
            w.write_all(b"partial").unwrap();
            Err("encoder failed".into())
        })
        .unwrap_err();
        assert_eq!(
            e,
            WriteError::Failed(format!("cannot write {}: encoder failed", out.display()))
        );
        let cancel = AtomicBool::new(true);
        let e = write_atomically(&out, Some(&cancel), |w| {
            w.write_all(b"new").map_err(|e| e.to_string())
        });
        assert_eq!(e, Err(WriteError::Cancelled));
        assert_eq!(std::fs::read(&out).unwrap(), b"log", "unchanged");
        let names: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
        assert_eq!(names.len(), 1, "{names:?}");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&out).unwrap().permissions().mode();
            assert_eq!(mode & 0o044, 0o044, "readable by all: {mode:o}");
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}

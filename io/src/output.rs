//! Every file the svrl binaries write.
//!
//! What [`write_with`] does depends on what is at the path:
//!
//! * nothing, or a regular file: the new content goes to a hidden temporary
//!   file `.svrl-*.tmp` in the same directory (registered with
//!   [`crate::cleanup`]), is flushed and synced, gets the old file's mode
//!   (0644 for a new file), and is renamed over the path; the directory is
//!   synced. A failed or interrupted write leaves the old file as it was.
//! * a symbolic link: followed. If it ends at a regular file, that file is
//!   replaced as above and the link stays a link (so `latest.bin ->
//!   runs/7.bin` keeps pointing where it did, with the new model in
//!   `runs/7.bin`); if it ends at a device or FIFO, that is written through.
//!   A link to nothing is refused (there is no file to replace, and creating
//!   one at the end of a dangling link is rarely what was meant).
//! * a character or block device, or a FIFO: opened for writing (never
//!   created, truncated or replaced) and written through: `--out /dev/null`
//!   discards, `--trace /dev/stdout` prints, a FIFO feeds its reader (the
//!   open waits for one, as a shell redirection would). A write-through is
//!   not atomic: a failure can leave part of the content written.
//! * a directory or a socket: refused.
//!
//! [`check`] does the same resolution without writing and tells whether the
//! write could succeed (the directory exists and a file can be created in
//! it, or the device or FIFO is writable), so commands check every output
//! before any work starts.

use std::fs::{File, Metadata, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::cleanup::TempGuard;

/// A file could not be written (or would not be writable).
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The destination as given.
    pub path: PathBuf,
    /// Why (its text is part of this error's message).
    pub source: std::io::Error,
}

impl WriteError {
    fn new(path: &Path, source: std::io::Error) -> Self {
        Self {
            path: path.to_path_buf(),
            source,
        }
    }

    /// The underlying I/O error.
    #[must_use]
    pub fn io_error(&self) -> &std::io::Error {
        &self.source
    }
}

/// Where a write to a path goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// A regular file (existing or not) replaced atomically.
    Replace(PathBuf),
    /// A device or FIFO written through.
    Through(PathBuf),
}

fn refused(msg: &str) -> std::io::Error {
    std::io::Error::other(msg.to_string())
}

fn classify(m: &Metadata, path: PathBuf) -> std::io::Result<Destination> {
    use std::os::unix::fs::FileTypeExt;
    let t = m.file_type();
    if t.is_dir() {
        Err(refused("is a directory"))
    } else if t.is_file() {
        Ok(Destination::Replace(path))
    } else if t.is_socket() {
        Err(refused("is a socket"))
    } else {
        Ok(Destination::Through(path))
    }
}

/// What a write to `path` would do (see the module doc).
///
/// # Errors
///
/// `path` is a directory, a socket or a dangling symbolic link, or its
/// metadata cannot be read.
pub fn destination(path: &Path) -> std::io::Result<Destination> {
    if path.as_os_str().is_empty() {
        return Err(refused("the path is empty"));
    }
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            use std::os::unix::ffi::OsStrExt;
            if path.file_name().is_none() || path.as_os_str().as_bytes().ends_with(b"/") {
                return Err(refused("the path names a directory, not a file"));
            }
            Ok(Destination::Replace(path.to_path_buf()))
        }
        Err(e) => Err(e),
        Ok(m) if m.file_type().is_symlink() => {
            let tm = std::fs::metadata(path).map_err(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    refused("is a symbolic link to a file that does not exist")
                } else {
                    e
                }
            })?;
            if tm.is_file() {
                classify(&tm, std::fs::canonicalize(path)?)
            } else {
                // A device, a FIFO, or what `/dev/stdout` names when it is
                // a pipe (no path of its own): opened through the link.
                classify(&tm, path.to_path_buf())
            }
        }
        Ok(m) => classify(&m, path.to_path_buf()),
    }
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn writable(path: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes())
        .map_err(|_| refused("the path contains a NUL byte"))?;
    // SAFETY: `c` is a valid NUL-terminated string; access(2) only reads it.
    if unsafe { libc::access(c.as_ptr(), libc::W_OK) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Checks, without writing, that a write to `path` could succeed: for a
/// regular file, that its directory exists and a temporary file can be
/// created there (it is created and removed); for a device or FIFO, that
/// it is writable by this process.
///
/// # Errors
///
/// A [`WriteError`] naming `path` and what is wrong.
pub fn check(path: &Path) -> Result<Destination, WriteError> {
    let err = |e| WriteError::new(path, e);
    let dest = destination(path).map_err(err)?;
    match &dest {
        Destination::Replace(target) => {
            let dir = parent_dir(target);
            match std::fs::metadata(dir) {
                Ok(m) if m.is_dir() => {}
                Ok(_) => {
                    return Err(err(refused(&format!(
                        "{} is not a directory",
                        dir.display()
                    ))));
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    return Err(err(refused(&format!(
                        "directory {} does not exist",
                        dir.display()
                    ))));
                }
                Err(e) => return Err(err(e)),
            }
            temp_in(dir).map_err(err)?;
        }
        Destination::Through(target) => writable(target).map_err(err)?,
    }
    Ok(dest)
}

fn temp_in(dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    tempfile::Builder::new()
        .prefix(".svrl-")
        .suffix(".tmp")
        .tempfile_in(dir)
        // tempfile appends the temporary path; the error names the
        // destination instead.
        .map_err(|e| {
            let text = e.to_string();
            match text.split_once(" at path ") {
                Some((cause, _)) => std::io::Error::new(e.kind(), cause.to_string()),
                None => e,
            }
        })
}

/// Writes `bytes` to `path` (see the module doc).
///
/// # Errors
///
/// A [`WriteError`] naming `path`.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_with(path, |w| w.write_all(bytes))
}

/// Writes to `path` (see the module doc) what `fill` writes into a
/// buffered writer.
///
/// # Errors
///
/// A [`WriteError`] naming `path`: it cannot be written, or `fill` failed.
pub fn write_with<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let mut f = OutputFile::create(path)?;
    fill(&mut f).map_err(|e| WriteError::new(path, e))?;
    f.finish()
}

/// An output being written, for content produced piece by piece (see the
/// module doc): [`OutputFile::finish`] puts a regular file in place; dropped
/// without it, the temporary file is removed and the destination is left
/// as it was.
#[derive(Debug)]
pub struct OutputFile {
    path: PathBuf,
    sink: Sink,
}

#[derive(Debug)]
enum Sink {
    Temp {
        out: BufWriter<tempfile::NamedTempFile>,
        guard: TempGuard,
        target: PathBuf,
    },
    Through(BufWriter<File>),
}

impl OutputFile {
    /// Opens the output at `path`: a temporary file next to a regular
    /// destination, or the device or FIFO itself.
    ///
    /// # Errors
    ///
    /// A [`WriteError`] naming `path`.
    pub fn create(path: &Path) -> Result<Self, WriteError> {
        let err = |e| WriteError::new(path, e);
        let sink = match destination(path).map_err(err)? {
            Destination::Replace(target) => {
                let tmp = temp_in(parent_dir(&target)).map_err(err)?;
                let guard = TempGuard::register(tmp.path());
                Sink::Temp {
                    out: BufWriter::with_capacity(1 << 16, tmp),
                    guard,
                    target,
                }
            }
            Destination::Through(target) => {
                let f = OpenOptions::new().write(true).open(&target).map_err(err)?;
                Sink::Through(BufWriter::with_capacity(1 << 16, f))
            }
        };
        Ok(Self {
            path: path.to_path_buf(),
            sink,
        })
    }

    /// Flushes the content; a regular file is synced, given its mode and
    /// renamed over the destination (and the directory synced).
    ///
    /// # Errors
    ///
    /// A [`WriteError`] naming the destination.
    pub fn finish(self) -> Result<(), WriteError> {
        let err = |e| WriteError::new(&self.path, e);
        match self.sink {
            Sink::Through(mut w) => w.flush().map_err(err),
            Sink::Temp { out, guard, target } => {
                let tmp = out.into_inner().map_err(|e| err(e.into_error()))?;
                set_final_permissions(tmp.as_file(), &target).map_err(err)?;
                tmp.as_file().sync_all().map_err(err)?;
                guard
                    .persist(|| tmp.persist(&target).map_err(|e| e.error))
                    .map_err(err)?;
                // The rename is durable once the directory is synced; a
                // directory that cannot be synced (some file systems) does
                // not undo it.
                if let Ok(d) = File::open(parent_dir(&target)) {
                    let _ = d.sync_all();
                }
                Ok(())
            }
        }
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.sink {
            Sink::Temp { out, .. } => out.write(buf),
            Sink::Through(w) => w.write(buf),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match &mut self.sink {
            Sink::Temp { out, .. } => out.write_all(buf),
            Sink::Through(w) => w.write_all(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.sink {
            Sink::Temp { out, .. } => out.flush(),
            Sink::Through(w) => w.flush(),
        }
    }
}

/// A temp file is created private (0600); the result looks like any file
/// the user writes: the replaced file's mode, or 0644 for a new one.
fn set_final_permissions(file: &File, target: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(target).map_or(0o644, |m| m.permissions().mode() & 0o7777);
    file.set_permissions(std::fs::Permissions::from_mode(mode))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn count(dir: &Path) -> usize {
        std::fs::read_dir(dir).unwrap().count()
    }

    #[test]
    fn failed_write_keeps_the_old_file_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.bin");
        write(&path, b"old").unwrap();
        let r = write_with(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.unwrap_err().to_string().contains("boom"));
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(count(dir.path()), 1);
    }

    #[test]
    fn new_files_are_0644_and_replaced_files_keep_their_mode() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.bin");
        write(&path, b"a").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&path), 0o644);
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        write(&path, b"b").unwrap();
        assert_eq!(mode(&path), 0o640);
    }

    #[test]
    fn a_symlink_keeps_pointing_at_its_replaced_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("runs-7.bin");
        let link = dir.path().join("latest.bin");
        std::fs::write(&target, b"old").unwrap();
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        let dangling = dir.path().join("dangling");
        std::os::unix::fs::symlink(dir.path().join("nothing"), &dangling).unwrap();
        let e = write(&dangling, b"x").unwrap_err().to_string();
        assert!(e.contains("does not exist"), "{e}");
        assert!(check(&dangling).is_err());
    }

    #[test]
    fn devices_are_written_through_and_their_errors_reported() {
        assert_eq!(
            check(Path::new("/dev/null")).unwrap(),
            Destination::Through("/dev/null".into())
        );
        write(Path::new("/dev/null"), b"discarded").unwrap();
        let e = write(Path::new("/dev/full"), &[0u8; 1 << 17]).unwrap_err();
        assert_eq!(e.io_error().raw_os_error(), Some(libc::ENOSPC));
        assert!(e.to_string().starts_with("cannot write /dev/full: "), "{e}");
    }

    #[test]
    fn a_fifo_is_written_through_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid path string.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(&fifo).unwrap())
        };
        write(&fifo, b"through the fifo").unwrap();
        assert_eq!(reader.join().unwrap(), b"through the fifo");
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
    }

    #[test]
    fn check_names_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let e = check(&dir.path().join("no/such/m.bin"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not exist"), "{e}");
        let e = check(dir.path()).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let file = dir.path().join("f");
        std::fs::write(&file, b"").unwrap();
        let e = check(&file.join("m.bin")).unwrap_err().to_string();
        assert!(e.to_lowercase().contains("not a directory"), "{e}");
        assert!(check(&dir.path().join("ok.bin")).is_ok());
        assert_eq!(count(dir.path()), 1, "check leaves nothing behind");
    }
}

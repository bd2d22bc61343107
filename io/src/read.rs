//! Reading files with a limit on their length, checked before the bytes
//! are read: a 2 GB file, `/dev/zero` or an endless FIFO is refused at
//! once instead of filling memory.
//!
//! * [`read_limited`]: any file, at most `limit` bytes (for a regular file
//!   its length is checked first; anything else is read until the limit is
//!   passed, then refused).
//! * [`read_model`]: an svrl model file, header first: the 16-byte header
//!   gives the payload length, and nothing past it is read (one byte more,
//!   so the loader can report trailing bytes). A header that is not an
//!   svrl header ends the read there; the loader then reports it.

use std::io::Read;
use std::path::{Path, PathBuf};

use svrl_core::model::{HEADER_LEN, MAGIC};

/// A file could not be read, or is larger than allowed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (its text is part of this message).
        source: std::io::Error,
    },
    /// The file is larger than the limit.
    #[error("{} is {} than {limit} bytes, the most {what}", path.display(), if *exact { format!("{size} bytes, more") } else { "more".to_string() })]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size (or what was read before giving up).
        size: u64,
        /// Whether `size` is the file's whole size.
        exact: bool,
        /// The limit.
        limit: u64,
        /// What the limit is, e.g. "the memory budget allows (--memory)".
        what: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> ReadError + '_ {
    move |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn open(path: &Path) -> Result<std::fs::File, ReadError> {
    let f = std::fs::File::open(path).map_err(io(path))?;
    let m = f.metadata().map_err(io(path))?;
    if m.is_dir() {
        return Err(io(path)(std::io::Error::from_raw_os_error(libc::EISDIR)));
    }
    Ok(f)
}

fn read_to(path: &Path, mut r: impl Read, buf: &mut Vec<u8>, max: u64) -> Result<(), ReadError> {
    (&mut r)
        .take(max.saturating_sub(buf.len() as u64))
        .read_to_end(buf)
        .map_err(io(path))?;
    Ok(())
}

/// Reads all of `path`, refusing it when it is longer than `limit` bytes
/// (`what` says what the limit is, for the message).
///
/// # Errors
///
/// [`ReadError::Io`], or [`ReadError::TooLarge`] before reading when the
/// file's length is known, else as soon as `limit` is passed.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, ReadError> {
    let f = open(path)?;
    let too_large = |size, exact| ReadError::TooLarge {
        path: path.to_path_buf(),
        size,
        exact,
        limit,
        what: what.to_string(),
    };
    let m = f.metadata().map_err(io(path))?;
    if m.is_file() && m.len() > limit {
        return Err(too_large(m.len(), true));
    }
    let mut buf = Vec::new();
    if m.is_file() {
        buf.try_reserve_exact(usize::try_from(m.len()).unwrap_or(usize::MAX))
            .map_err(|e| io(path)(std::io::Error::other(e)))?;
    }
    read_to(path, f, &mut buf, limit.saturating_add(1))?;
    if buf.len() as u64 > limit {
        return Err(too_large(buf.len() as u64, false));
    }
    Ok(buf)
}

/// Reads an svrl model file header first (see the module doc); a file
/// whose header declares more than `limit` bytes in all is refused before
/// its payload is read.
///
/// # Errors
///
/// [`ReadError::Io`], or [`ReadError::TooLarge`].
pub fn read_model(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, ReadError> {
    let mut f = open(path)?;
    let mut buf = Vec::with_capacity(HEADER_LEN);
    read_to(path, &mut f, &mut buf, HEADER_LEN as u64)?;
    if buf.len() < HEADER_LEN || buf[..4] != MAGIC {
        return Ok(buf);
    }
    let declared = u64::from(u32::from_le_bytes([buf[8], buf[9], buf[10], buf[11]]));
    let total = HEADER_LEN as u64 + declared;
    if total > limit {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            size: total,
            exact: true,
            limit,
            what: what.to_string(),
        });
    }
    buf.try_reserve_exact(usize::try_from(declared + 1).unwrap_or(usize::MAX))
        .map_err(|e| io(path)(std::io::Error::other(e)))?;
    read_to(path, f, &mut buf, total + 1)?;
    Ok(buf)
}

/// `std::fs::read_to_string` with a limit: the errors are those of the
/// standard library, and one more when the file has more than `limit`
/// bytes ("more than LIMIT bytes, the most WHAT"), found without reading
/// past the limit.
///
/// # Errors
///
/// Opening or reading failed, the text is not UTF-8, or it is too long.
pub fn read_to_string_limited(path: &Path, limit: u64, what: &str) -> std::io::Result<String> {
    let f = std::fs::File::open(path)?;
    let mut buf = Vec::new();
    Limited::new(f, limit, what).read_to_end(&mut buf)?;
    String::from_utf8(buf).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

/// A reader that fails once more than `limit` bytes have come through it
/// (for parsers that stream a file, so that `/dev/zero` or an endless FIFO
/// ends with an error instead of filling memory).
#[derive(Debug)]
pub struct Limited<R> {
    inner: R,
    left: u64,
    limit: u64,
    what: String,
}

impl<R: Read> Limited<R> {
    /// `inner`, limited to `limit` bytes; `what` says what the limit is
    /// (the error reads "more than LIMIT bytes, the most WHAT").
    pub fn new(inner: R, limit: u64, what: impl Into<String>) -> Self {
        Self {
            inner,
            left: limit,
            limit,
            what: what.into(),
        }
    }
}

impl<R: Read> Read for Limited<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            // One byte more tells a file of exactly `limit` bytes from a
            // longer one.
            let mut probe = [0u8; 1];
            return match self.inner.read(&mut probe)? {
                0 => Ok(0),
                _ => Err(std::io::Error::other(format!(
                    "more than {} bytes, the most {}",
                    self.limit, self.what
                ))),
            };
        }
        let cap = buf
            .len()
            .min(usize::try_from(self.left).unwrap_or(usize::MAX));
        let n = self.inner.read(&mut buf[..cap])?;
        self.left -= n as u64;
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_and_large_inputs_are_refused_at_the_limit() {
        let e = read_limited(Path::new("/dev/zero"), 1000, "allowed").unwrap_err();
        assert!(matches!(e, ReadError::TooLarge { size: 1001, .. }), "{e}");
        // /dev/zero has no svrl header: only the header is read.
        assert_eq!(
            read_model(Path::new("/dev/zero"), 1000, "x").unwrap().len(),
            HEADER_LEN
        );
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(3 << 30).unwrap(); // sparse: no disk used
        let e = read_limited(&big, 1 << 20, "allowed")
            .unwrap_err()
            .to_string();
        assert!(e.contains("3221225472 bytes"), "{e}");
        let e = read_limited(dir.path(), 10, "x").unwrap_err().to_string();
        assert!(e.contains("Is a directory"), "{e}");
    }

    #[test]
    fn a_limited_reader_stops_an_endless_input() {
        let zero = std::fs::File::open("/dev/zero").unwrap();
        let mut buf = Vec::new();
        let e = Limited::new(zero, 5000, "a log may have")
            .read_to_end(&mut buf)
            .unwrap_err();
        assert!(e.to_string().contains("more than 5000 bytes"), "{e}");
        let mut buf = Vec::new();
        Limited::new(&b"12345"[..], 5, "x")
            .read_to_end(&mut buf)
            .unwrap();
        assert_eq!(buf, b"12345");
    }

    #[test]
    fn a_model_is_read_no_further_than_its_header_says() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.bin");
        let mut bytes = MAGIC.to_vec();
        bytes.extend([2, 0, 0, 0]);
        bytes.extend(4u32.to_le_bytes());
        bytes.extend([0; 4]);
        bytes.extend([9; 100]);
        std::fs::write(&p, &bytes).unwrap();
        assert_eq!(read_model(&p, 1 << 20, "x").unwrap().len(), HEADER_LEN + 5);
        bytes[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
        std::fs::write(&p, &bytes).unwrap();
        let e = read_model(&p, 1 << 20, "the memory budget allows").unwrap_err();
        assert!(e.to_string().contains("4294967311 bytes"), "{e}");
    }
}

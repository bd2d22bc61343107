//! File output, through [`svrl_io`]: a regular file is replaced atomically
//! (temporary file in the same directory, synced, renamed over it, mode
//! kept; removed on SIGINT/SIGTERM), a symbolic link is followed to the
//! file it names, a device or FIFO is written through and never replaced
//! (see [`svrl_io::output`]). A failed or interrupted write never destroys
//! an existing model or log.

use std::path::Path;

pub use svrl_io::output::{WriteError, check};

/// Writes `bytes` to `path`: atomically for a regular file, through for a
/// device or FIFO.
///
/// # Errors
///
/// A [`WriteError`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    svrl_io::write(path, bytes)
}

/// Writes to `path` what `fill` writes into a buffered writer: atomically
/// for a regular file, through for a device or FIFO.
///
/// # Errors
///
/// A [`WriteError`] naming `path`: it cannot be written, or `fill` failed.
pub fn write_atomic_with<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
{
    svrl_io::write_with(path, fill)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_directory_is_an_error_naming_the_path() {
        let r = write_atomic(Path::new("/nonexistent-dir-svrl/x.bin"), b"x");
        let msg = r.unwrap_err().to_string();
        assert!(msg.contains("/nonexistent-dir-svrl/x.bin"), "{msg}");
    }
}

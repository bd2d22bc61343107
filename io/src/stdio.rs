//! Standard output and error without panics.
//!
//! `println!` and `eprintln!` panic when the write fails (a closed pipe, a
//! full device). Here every write returns its error instead:
//!
//! * [`out`] writes to stdout; its error says "cannot write to stdout".
//!   When the reader of a pipe went away, [`is_broken_pipe`] recognizes the
//!   error anywhere in a chain, and [`die_of_broken_pipe`] ends the process
//!   as a Unix filter ends on a closed pipe: killed by SIGPIPE, without a
//!   message (the shell sees status 141).
//! * [`err`] writes a line to stderr. There is nowhere to report a failed
//!   write to stderr, so it is remembered ([`stderr_failed`]) and the
//!   binary exits non-zero at the end.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static STDERR_FAILED: AtomicBool = AtomicBool::new(false);

/// Writing to stdout failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to stdout: {source}")]
pub struct StdoutError {
    source: std::io::Error,
}

/// Writes `text` to stdout and flushes it.
///
/// # Errors
///
/// The write or the flush failed.
pub fn out(text: &str) -> Result<(), StdoutError> {
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes())
        .and_then(|()| o.flush())
        .map_err(|source| StdoutError { source })
}

/// Writes `line` and a newline to stdout (see [`out`]).
///
/// # Errors
///
/// The write or the flush failed.
pub fn outln(line: &str) -> Result<(), StdoutError> {
    let mut s = String::with_capacity(line.len() + 1);
    s.push_str(line);
    s.push('\n');
    out(&s)
}

/// Writes `line` and a newline to stderr; a failure is remembered (see
/// [`stderr_failed`]).
pub fn err(line: &str) {
    let mut e = std::io::stderr().lock();
    if e.write_all(line.as_bytes())
        .and_then(|()| e.write_all(b"\n"))
        .and_then(|()| e.flush())
        .is_err()
    {
        STDERR_FAILED.store(true, Ordering::Relaxed);
    }
}

/// Whether a write to stderr has failed in this process.
#[must_use]
pub fn stderr_failed() -> bool {
    STDERR_FAILED.load(Ordering::Relaxed)
}

/// Whether `e` or one of its sources is an I/O error of kind
/// `BrokenPipe`.
#[must_use]
pub fn is_broken_pipe(e: &(dyn std::error::Error + 'static)) -> bool {
    let mut next = Some(e);
    while let Some(e) = next {
        if let Some(io) = e.downcast_ref::<std::io::Error>()
            && io.kind() == std::io::ErrorKind::BrokenPipe
        {
            return true;
        }
        next = e.source();
    }
    false
}

/// Ends the process as SIGPIPE's default action does (the Rust runtime
/// ignores SIGPIPE, so writes fail with `BrokenPipe` instead).
pub fn die_of_broken_pipe() -> ! {
    let _ = signal_hook::low_level::emulate_default_handler(signal_hook::consts::SIGPIPE);
    std::process::exit(128 + signal_hook::consts::SIGPIPE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broken_pipe_is_found_in_a_chain() {
        let e = StdoutError {
            source: std::io::Error::from(std::io::ErrorKind::BrokenPipe),
        };
        assert!(is_broken_pipe(&e));
        let e = StdoutError {
            source: std::io::Error::from_raw_os_error(libc::ENOSPC),
        };
        assert!(!is_broken_pipe(&e));
    }
}

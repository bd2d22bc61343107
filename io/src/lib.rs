//! svrl-io: how the svrl binaries (`trainer`, `firmware-sim`) touch the
//! file system and their standard streams, so that bad paths, full devices,
//! closed pipes and interrupts never lose data, panic or hang.
//!
//! * [`output`]: every file a binary writes. A regular file (or the regular
//!   file a symbolic link points to) is replaced atomically: a temporary file
//!   in the same directory, flushed, synced, given the old file's mode, then
//!   renamed over it. A device, a FIFO or a socket is written through, never
//!   replaced. [`output::check`] tells before any work starts whether a
//!   write could succeed.
//! * [`paths`]: inputs and outputs resolved (through symbolic links, and by
//!   device and inode where the file exists) so that an output that is an
//!   input, or another output, is refused before any work starts.
//! * [`cleanup`]: the temporary files being written, removed when the
//!   process gets SIGINT, SIGTERM or SIGHUP.
//! * [`stdio`]: fallible writes to stdout and stderr; a closed pipe ends the
//!   program as a Unix filter does (SIGPIPE), any other write error is an
//!   error.
//! * [`read`]: reading a file with a limit on its length, checked before
//!   the bytes are read.
//! * [`memory`]: the default memory budget, from the machine's memory.
//! * [`error_line`]: an error and its sources on one line, no text repeated.
#![warn(missing_docs)]

pub mod cleanup;
pub mod memory;
pub mod output;
pub mod paths;
pub mod read;
pub mod stdio;

pub use output::{OutputFile, WriteError, write, write_with};
pub use paths::{ClashError, check_distinct};

/// `e` and its chain of sources on one line, `: `-separated, leaving out a
/// source whose text the line already holds (many error types put their
/// source's text in their own message and also return it as `source()`).
pub fn error_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = e.to_string();
    let mut next = e.source();
    while let Some(s) = next {
        let text = s.to_string();
        if !text.is_empty() && !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        next = s.source();
    }
    line.replace('\n', " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("cannot write x: {source}")]
    struct Doubled {
        source: std::io::Error,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] std::io::Error);

    #[test]
    fn a_source_already_in_the_message_is_not_repeated() {
        let e = Doubled {
            source: std::io::Error::from_raw_os_error(21),
        };
        let line = error_line(&e);
        assert_eq!(line.matches("os error 21").count(), 1, "{line}");
        let e = Outer(std::io::Error::other("inner"));
        assert_eq!(error_line(&e), "outer: inner");
    }
}

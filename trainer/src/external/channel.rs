//! The lines from the simulator: a reader thread that cuts its stdout into
//! lines of at most [`MAX_LINE`] bytes.

use std::io::{BufRead, BufReader, Read};
use std::sync::mpsc;

use super::MAX_LINE;

/// What the reader thread passes on.
pub(crate) enum Line {
    Text(String),
    TooLong,
    NotUtf8,
    Eof,
    Io(std::io::Error),
}

/// Reads `out` line by line into `tx`, each line at most [`MAX_LINE`]
/// bytes; stops after the first thing that is not a line.
pub(crate) fn read_lines(out: impl Read, tx: mpsc::Sender<Line>) {
    let mut r = BufReader::new(out);
    loop {
        let mut buf = Vec::new();
        let limit = MAX_LINE as u64 + 2;
        let msg = match r.by_ref().take(limit).read_until(b'\n', &mut buf) {
            Err(e) => Line::Io(e),
            Ok(0) => Line::Eof,
            Ok(_) if buf.last() != Some(&b'\n') && buf.len() as u64 >= limit => Line::TooLong,
            Ok(_) => {
                while matches!(buf.last(), Some(b'\n' | b'\r')) {
                    buf.pop();
                }
                if buf.len() > MAX_LINE {
                    Line::TooLong
                } else {
                    match String::from_utf8(buf) {
                        Ok(s) => Line::Text(s),
                        Err(_) => Line::NotUtf8,
                    }
                }
            }
        };
        let last = !matches!(msg, Line::Text(_));
        if tx.send(msg).is_err() || last {
            return;
        }
    }
}

//! The simulator's process: its stderr kept (the end of it) and copied.

use std::collections::VecDeque;
use std::io::{BufReader, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::STDERR_TAIL;

/// Keeps the last [`STDERR_TAIL`] bytes of `err` (and copies all of it to
/// `copy`, if given, as long as that can be written); sets `done` at its
/// end.
pub(crate) fn keep_tail(
    err: impl Read,
    tail: Arc<Mutex<VecDeque<u8>>>,
    done: Arc<AtomicBool>,
    mut copy: Option<std::fs::File>,
) {
    let mut r = BufReader::new(err);
    let mut buf = [0u8; 1024];
    loop {
        let n = r.read(&mut buf).unwrap_or(0);
        if n == 0 {
            done.store(true, Ordering::Release);
            return;
        }
        if let Some(f) = copy.as_mut()
            && f.write_all(&buf[..n]).is_err()
        {
            copy = None;
        }
        let Ok(mut t) = tail.lock() else { return };
        t.extend(&buf[..n]);
        let excess = t.len().saturating_sub(STDERR_TAIL);
        t.drain(..excess);
    }
}

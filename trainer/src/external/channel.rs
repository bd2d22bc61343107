//! Lines to and from the simulator without either direction blocking the
//! other, in bounded memory, every wait bounded by the timeout.
//!
//! A reader thread cuts the simulator's stdout into lines of at most
//! [`MAX_LINE`] bytes and hands them over through a channel of
//! [`QUEUED_LINES`] places: when it is full the reader stops reading, so a
//! simulator that writes without end fills its pipe and blocks, and the
//! trainer holds at most that many lines. A writer thread writes the
//! trainer's messages to the simulator's stdin; one message is in flight at
//! a time, so a simulator that does not read blocks only the writer, and
//! the next message waits at most the timeout for it
//! ([`Failure::NotReading`]).

use std::io::{BufRead, BufReader, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TryRecvError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use super::{Failure, MAX_LINE};

/// Lines the reader holds for the trainer before it stops reading.
pub const QUEUED_LINES: usize = 4;

/// What the reader thread passes on.
pub(crate) enum Line {
    Text(String),
    TooLong,
    NotUtf8,
    Eof,
    Io(std::io::Error),
}

/// The receiving end of the simulator's stdout.
#[derive(Debug)]
pub(crate) struct Lines {
    rx: Receiver<Line>,
}

impl std::fmt::Debug for Line {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Text(_) => "Text",
            Self::TooLong => "TooLong",
            Self::NotUtf8 => "NotUtf8",
            Self::Eof => "Eof",
            Self::Io(_) => "Io",
        })
    }
}

impl Lines {
    /// Starts the reader thread on `out`.
    pub(crate) fn start(out: impl Read + Send + 'static) -> Self {
        let (tx, rx) = mpsc::sync_channel(QUEUED_LINES);
        thread::spawn(move || read_lines(out, tx));
        Self { rx }
    }

    /// The next line, waiting at most `timeout`.
    pub(crate) fn recv(&self, timeout: Duration) -> Result<String, Failure> {
        match self.rx.recv_timeout(timeout) {
            Ok(line) => text(line),
            Err(RecvTimeoutError::Disconnected) => Err(Failure::Closed(None)),
            Err(RecvTimeoutError::Timeout) => Err(Failure::Timeout(timeout)),
        }
    }

    /// A line that has arrived already, if any (`Ok(None)` at the end of
    /// the output too).
    pub(crate) fn try_recv(&self) -> Result<Option<String>, Failure> {
        match self.rx.try_recv() {
            Ok(Line::Eof) | Err(TryRecvError::Disconnected | TryRecvError::Empty) => Ok(None),
            Ok(line) => text(line).map(Some),
        }
    }

    /// Waits at most `wait` for the end of the output; a line before it is
    /// returned (a line that no message asked for).
    pub(crate) fn expect_end(&self, wait: Duration) -> Result<Option<String>, Failure> {
        match self.rx.recv_timeout(wait) {
            Ok(Line::Eof) | Err(_) => Ok(None),
            Ok(line) => text(line).map(Some),
        }
    }
}

fn text(line: Line) -> Result<String, Failure> {
    match line {
        Line::Text(s) => Ok(s),
        Line::TooLong => Err(Failure::LineTooLong),
        Line::NotUtf8 => Err(Failure::Malformed("a line is not UTF-8".into())),
        Line::Io(e) => Err(Failure::Malformed(format!("cannot read: {e}"))),
        Line::Eof => Err(Failure::Closed(None)),
    }
}

/// Reads `out` line by line into `tx`, each line at most [`MAX_LINE`]
/// bytes; stops after the first thing that is not a line, or when the
/// receiver is gone.
fn read_lines(out: impl Read, tx: SyncSender<Line>) {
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

/// The sending end of the simulator's stdin: a writer thread, one message
/// in flight at a time.
#[derive(Debug)]
pub(crate) struct Writer {
    tx: Option<SyncSender<String>>,
    /// A message is handed over and not yet written.
    busy: Arc<AtomicBool>,
    /// Why writing failed, once it has.
    failed: Arc<Mutex<Option<std::io::Error>>>,
}

impl Writer {
    /// Starts the writer thread on `input`.
    pub(crate) fn start(mut input: impl Write + Send + 'static) -> Self {
        let (tx, rx) = mpsc::sync_channel::<String>(1);
        let busy = Arc::new(AtomicBool::new(false));
        let failed = Arc::new(Mutex::new(None));
        let (b, f) = (Arc::clone(&busy), Arc::clone(&failed));
        thread::spawn(move || {
            for msg in rx {
                let r = input
                    .write_all(msg.as_bytes())
                    .and_then(|()| input.write_all(b"\n"))
                    .and_then(|()| input.flush());
                if let Err(e) = r {
                    if let Ok(mut slot) = f.lock() {
                        *slot = Some(e);
                    }
                    b.store(false, Ordering::Release);
                    return;
                }
                b.store(false, Ordering::Release);
            }
            // The sender is gone: dropping `input` closes the pipe.
        });
        Self {
            tx: Some(tx),
            busy,
            failed,
        }
    }

    /// Hands `msg` to the writer, waiting at most `timeout` for the
    /// previous message to be written.
    pub(crate) fn send(&self, msg: String, timeout: Duration) -> Result<(), Failure> {
        let t0 = Instant::now();
        let mut nap = Duration::from_micros(50);
        while self.busy.load(Ordering::Acquire) {
            if t0.elapsed() >= timeout {
                return Err(Failure::NotReading(timeout));
            }
            thread::sleep(nap);
            nap = (nap * 2).min(Duration::from_millis(5));
        }
        if let Some(e) = self.failed.lock().ok().and_then(|mut s| s.take()) {
            return Err(Failure::Write(e, None));
        }
        let Some(tx) = &self.tx else {
            return Err(broken_pipe());
        };
        self.busy.store(true, Ordering::Release);
        tx.send(msg).map_err(|_| {
            self.busy.store(false, Ordering::Release);
            let e = self.failed.lock().ok().and_then(|mut s| s.take());
            Failure::Write(
                e.unwrap_or_else(|| std::io::ErrorKind::BrokenPipe.into()),
                None,
            )
        })
    }

    /// Waits at most `wait` for the last message to be written, then closes
    /// the simulator's stdin (the writer ends when its message is out).
    pub(crate) fn close(&mut self, wait: Duration) {
        let t0 = Instant::now();
        while self.busy.load(Ordering::Acquire) && t0.elapsed() < wait {
            thread::sleep(Duration::from_millis(1));
        }
        self.tx = None;
    }
}

fn broken_pipe() -> Failure {
    Failure::Write(std::io::ErrorKind::BrokenPipe.into(), None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reader that hands out `n`-byte lines without end.
    struct Endless(usize);

    impl Read for Endless {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            for (i, b) in buf.iter_mut().enumerate() {
                *b = if (i + 1) % self.0 == 0 { b'\n' } else { b'x' };
            }
            Ok(buf.len() / self.0 * self.0)
        }
    }

    /// A writer that never returns once it has `limit` bytes.
    struct Stuck(usize);

    impl Write for Stuck {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.0 == 0 {
                thread::sleep(Duration::from_secs(3600));
            }
            let n = buf.len().min(self.0);
            self.0 -= n;
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn an_endless_output_is_read_only_as_far_as_it_is_taken() {
        let lines = Lines::start(Endless(10));
        for _ in 0..100 {
            assert_eq!(lines.recv(Duration::from_secs(60)).unwrap(), "xxxxxxxxx");
        }
        // The reader is blocked on the full channel, not reading on: what
        // is queued is at most QUEUED_LINES lines (plus one being sent).
        let mut queued = 0;
        while lines.try_recv().unwrap().is_some() {
            queued += 1;
        }
        assert!(queued <= QUEUED_LINES + 1, "{queued}");
    }

    #[test]
    fn a_reader_that_does_not_read_holds_up_only_the_next_message() {
        let w = Writer::start(Stuck(5));
        // The first message is taken by the writer, which blocks inside it;
        // the second waits the timeout and fails.
        w.send("0123456789".into(), Duration::from_secs(60))
            .unwrap();
        let e = w
            .send("next".into(), Duration::from_millis(200))
            .unwrap_err();
        assert!(matches!(e, Failure::NotReading(_)), "{e}");
    }
}

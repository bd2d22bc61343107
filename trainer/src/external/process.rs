//! The simulator's process: started as the leader of a process group of
//! its own, so that it and everything it starts are ended together — when
//! the world is dropped (success, error, timeout) and when a signal ends
//! the trainer (the group is registered with [`svrl_io::cleanup`]); its
//! stderr's end kept for messages and copied to `--env-log`.

use std::collections::VecDeque;
use std::io::{BufReader, Read, Write};
use std::os::unix::process::CommandExt;
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use svrl_io::cleanup::GroupGuard;

use super::{EXIT_GRACE, Failure, STDERR_TAIL};

/// A running simulator: its process (group) and the end of its stderr.
#[derive(Debug)]
pub(crate) struct Process {
    child: Child,
    group: GroupGuard,
    stderr: Arc<Mutex<VecDeque<u8>>>,
    stderr_done: Arc<AtomicBool>,
}

impl Process {
    /// Starts `words[0]` with the arguments `words[1..]` in a new process
    /// group, its stdin and stdout piped (returned), its stderr kept (and
    /// copied to `stderr_copy`).
    pub(crate) fn spawn(
        words: &[String],
        stderr_copy: Option<std::fs::File>,
    ) -> Result<(Self, ChildStdin, ChildStdout), Failure> {
        let mut child = Command::new(&words[0])
            .args(&words[1..])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
            .map_err(Failure::Spawn)?;
        let group = GroupGuard::register(child.id());
        let stderr = Arc::new(Mutex::new(VecDeque::new()));
        let stderr_done = Arc::new(AtomicBool::new(false));
        if let Some(err) = child.stderr.take() {
            let (tail, done) = (Arc::clone(&stderr), Arc::clone(&stderr_done));
            thread::spawn(move || keep_tail(err, tail, done, stderr_copy));
        } else {
            stderr_done.store(true, Ordering::Release);
        }
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(Failure::Spawn(std::io::Error::other("no pipes")));
        };
        let p = Self {
            child,
            group,
            stderr,
            stderr_done,
        };
        Ok((p, stdin, stdout))
    }

    /// The exit status, waiting at most [`EXIT_GRACE`] for it.
    pub(crate) fn wait_exit(&mut self) -> Option<ExitStatus> {
        self.wait_exit_for(EXIT_GRACE)
    }

    /// The exit status, waiting at most `wait` for it.
    pub(crate) fn wait_exit_for(&mut self, wait: Duration) -> Option<ExitStatus> {
        let t0 = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return Some(s),
                Ok(None) if t0.elapsed() < wait => thread::sleep(Duration::from_millis(10)),
                _ => return None,
            }
        }
    }

    /// Whether the process has exited.
    pub(crate) fn exited(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(Some(_)))
    }

    /// The last line of the simulator's stderr, if any.
    pub(crate) fn stderr_line(&mut self) -> Option<String> {
        // The reader may still be copying what the process wrote last:
        // wait for the end of stderr if the process has exited, else a
        // moment.
        let exited = self.exited();
        let t0 = Instant::now();
        let wait = Duration::from_millis(if exited { 500 } else { 50 });
        while !self.stderr_done.load(Ordering::Acquire) && t0.elapsed() < wait {
            thread::sleep(Duration::from_millis(5));
        }
        let t = self.stderr.lock().ok()?;
        let bytes: Vec<u8> = t.iter().copied().collect();
        let text = String::from_utf8_lossy(&bytes);
        let line = text.lines().rev().find(|l| !l.trim().is_empty())?.trim();
        let mut s: String = line.chars().take(300).collect();
        if s.len() < line.len() {
            s.push('…');
        }
        Some(s)
    }
}

impl Drop for Process {
    /// Kills the whole group (the simulator and what it started) and reaps
    /// the simulator.
    fn drop(&mut self) {
        self.group.kill();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Keeps the last [`STDERR_TAIL`] bytes of `err` (and copies all of it to
/// `copy`, if given, as long as that can be written); sets `done` at its
/// end.
fn keep_tail(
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

/// Opens `path` for `--env-log`: created or truncated, and, if it is a
/// FIFO, only if a reader has it open (otherwise opening would wait for
/// one without end). Writes to a FIFO that stops taking data are given up
/// rather than waited for.
pub fn open_log(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| {
            if e.raw_os_error() == Some(libc::ENXIO) {
                std::io::Error::other("a FIFO that no process is reading")
            } else {
                e
            }
        })
}

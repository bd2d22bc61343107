//! The temporary files being written, removed when the process is asked to
//! stop, and the child process groups running, ended then.
//!
//! [`install`] starts a thread that waits for SIGINT, SIGTERM and SIGHUP;
//! on one it kills every registered process group ([`GroupGuard`]: a
//! simulator and whatever it started), removes every registered temporary
//! file and then ends the
//! process as the signal would have (the default action, so the shell sees
//! "killed by SIGINT"). A write registers its temporary file for as long as
//! the file exists ([`TempGuard`]), and puts it in place under the same
//! lock ([`TempGuard::persist`]), so a signal either finds the complete file
//! renamed into place or removes the temporary one; the destination is
//! never touched.
//!
//! SIGKILL cannot be caught: a process killed by it can leave one hidden
//! `.svrl-*.tmp` file per output it was writing, next to that output (the
//! destination itself is never partial).

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, OnceLock};

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static GROUPS: Mutex<Vec<i32>> = Mutex::new(Vec::new());
static INSTALLED: OnceLock<()> = OnceLock::new();

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn groups() -> MutexGuard<'static, Vec<i32>> {
    GROUPS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Sends SIGKILL to every process of process group `pgid` (nothing if
/// `pgid` is not a group id above 1).
pub fn kill_group(pgid: i32) {
    if pgid > 1 {
        // SAFETY: kill(2) with a negative pid signals a process group; it
        // touches no memory of this process.
        unsafe {
            libc::kill(-pgid, libc::SIGKILL);
        }
    }
}

/// A registered child process group: killed if a signal ends this process
/// while the guard lives, and killed when the guard is dropped.
#[derive(Debug)]
pub struct GroupGuard {
    pgid: i32,
}

impl GroupGuard {
    /// Registers process group `pgid` (a child started as the leader of a
    /// new group: its process id).
    #[must_use]
    pub fn register(pgid: u32) -> Self {
        let pgid = i32::try_from(pgid).unwrap_or(0);
        groups().push(pgid);
        Self { pgid }
    }

    /// Kills the group now (it stays registered until dropped).
    pub fn kill(&self) {
        kill_group(self.pgid);
    }
}

impl Drop for GroupGuard {
    fn drop(&mut self) {
        kill_group(self.pgid);
        let mut g = groups();
        if let Some(i) = g.iter().position(|&p| p == self.pgid) {
            g.swap_remove(i);
        }
    }
}

/// Starts the signal thread (once; later calls do nothing).
///
/// # Errors
///
/// When the signal handlers cannot be registered or the thread cannot
/// start.
pub fn install() -> std::io::Result<()> {
    if INSTALLED.get().is_some() {
        return Ok(());
    }
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("svrl-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                for &g in groups().iter() {
                    kill_group(g);
                }
                let paths = live();
                for p in paths.iter() {
                    let _ = std::fs::remove_file(p);
                }
                // Keep the lock: no new temp file is put in place after
                // this point.
                let _ = signal_hook::low_level::emulate_default_handler(sig);
                std::process::exit(128 + sig);
            }
        })?;
    let _ = INSTALLED.set(());
    Ok(())
}

/// A registered temporary file: removed from the registry when dropped.
#[derive(Debug)]
pub struct TempGuard {
    path: PathBuf,
}

impl TempGuard {
    /// Registers `path` (a temporary file that exists now).
    pub fn register(path: &Path) -> Self {
        live().push(path.to_path_buf());
        Self {
            path: path.to_path_buf(),
        }
    }

    /// Runs `rename` (which puts the temporary file in place) while no
    /// signal can remove files, and unregisters the file.
    pub fn persist<T>(self, rename: impl FnOnce() -> T) -> T {
        let mut paths = live();
        let r = rename();
        if let Some(i) = paths.iter().position(|p| *p == self.path) {
            paths.swap_remove(i);
        }
        drop(paths);
        std::mem::forget(self);
        r
    }

    /// The registered paths (for tests).
    #[must_use]
    pub fn live_count() -> usize {
        live().len()
    }
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        let mut paths = live();
        if let Some(i) = paths.iter().position(|p| *p == self.path) {
            paths.swap_remove(i);
        }
    }
}

//! The per-step trace of a closed-loop replay (`--trace trace.csv`).
//!
//! Columns: `episode,step,d1,th1,d2,th2,g0,…,g{n-1},action,random,x,y,heading,goal,collided,reset`.
//!
//! * `episode` counts from 0 (the index [`svrl_core::control::replay`]
//!   passes), `step` from 1 within the episode ([`StepRecord::step`]).
//! * `d1..th2` is the observation the decision was made on (before the
//!   action); `g0..` its decision values; `action` the chosen action;
//!   `random` 1 if it was drawn at random.
//! * `x,y,heading` is the robot's pose **after** the action, with the
//!   outcome flags `goal`, `collided`, `reset` (0/1) of that action (after a
//!   reset, the pose is the new start).
//!
//! Floats are in Rust's shortest round-trip form. The trace goes through
//! [`svrl_io::OutputFile`]: a regular file is written to a temporary file in
//! the destination's directory and renamed over the destination only when
//! the whole replay succeeded, so a reader never sees a partial trace; a
//! device or FIFO (`--trace /dev/stdout`) is written through as the replay
//! runs.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use svrl_core::StepRecord;
use svrl_core::world::NavWorld;
use svrl_io::OutputFile;

use crate::Obs;

/// Streams trace rows into a temporary file; [`TraceWriter::finish`] puts
/// it in place.
#[derive(Debug)]
pub struct TraceWriter {
    path: PathBuf,
    out: OutputFile,
    /// The first write error; later rows are dropped and `finish` reports it.
    error: Option<std::io::Error>,
    line: String,
}

/// The header line for a model with `n_actions` actions (without newline).
pub fn header(n_actions: usize) -> String {
    let mut h = String::from("episode,step,d1,th1,d2,th2");
    for k in 0..n_actions {
        let _ = write!(h, ",g{k}");
    }
    h.push_str(",action,random,x,y,heading,goal,collided,reset");
    h
}

impl TraceWriter {
    /// Opens the output at `path` and writes the header.
    pub fn create(path: &Path, n_actions: usize) -> anyhow::Result<Self> {
        let out = OutputFile::create(path).context("--trace")?;
        let mut w = Self {
            path: path.to_path_buf(),
            out,
            error: None,
            line: String::with_capacity(256),
        };
        let h = header(n_actions);
        w.write_line(&h);
        Ok(w)
    }

    fn write_line(&mut self, line: &str) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self
            .out
            .write_all(line.as_bytes())
            .and_then(|()| self.out.write_all(b"\n"))
        {
            self.error = Some(e);
        }
    }

    /// Appends the row of one step.
    pub fn step(&mut self, episode: u32, rec: &StepRecord<Obs>, world: &NavWorld) {
        if self.error.is_some() {
            return;
        }
        let mut line = std::mem::take(&mut self.line);
        line.clear();
        format_row(&mut line, episode, rec, world);
        self.write_line(&line);
        self.line = line;
    }

    /// Flushes the trace and puts a regular file in place.
    pub fn finish(self) -> anyhow::Result<()> {
        if let Some(e) = self.error {
            return Err(anyhow::Error::from(e)
                .context(format!("--trace: cannot write {}", self.path.display())));
        }
        self.out.finish().context("--trace")?;
        Ok(())
    }
}

/// Formats one row (without newline) into `line`.
pub fn format_row(line: &mut String, episode: u32, rec: &StepRecord<Obs>, world: &NavWorld) {
    let [d1, th1, d2, th2] = rec.observation;
    let _ = write!(line, "{episode},{},{d1},{th1},{d2},{th2}", rec.step);
    for v in rec.decision.values.as_slice() {
        let _ = write!(line, ",{v}");
    }
    let pose = world.pose();
    let o = &rec.outcome;
    let _ = write!(
        line,
        ",{},{},{},{},{},{},{},{}",
        rec.decision.action,
        u8::from(rec.decision.random),
        pose.x,
        pose.y,
        pose.heading,
        u8::from(o.goal),
        u8::from(o.collided),
        u8::from(o.reset),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_has_one_column_per_action() {
        assert_eq!(
            header(2),
            "episode,step,d1,th1,d2,th2,g0,g1,action,random,x,y,heading,goal,collided,reset"
        );
        assert_eq!(header(4).split(',').count(), 6 + 4 + 8);
    }

    #[test]
    fn nothing_appears_until_finish() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let w = TraceWriter::create(&path, 4).unwrap();
        assert!(!path.exists());
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("{}\n", header(4)));
        // Only the trace is left in the directory (the temp file was renamed).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}

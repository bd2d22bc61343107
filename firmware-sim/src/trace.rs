//! The per-step trace of a closed-loop replay (`--trace trace.csv`).
//!
//! Columns: `episode,step,<observation names>,g0,…,g{n-1},action,random,<state>,goal,collided,reset`;
//! for the navigation world
//! `episode,step,d1,th1,d2,th2,g0,…,g{n-1},action,random,x,y,heading,goal,collided,reset`
//! (the state is the robot's pose), for Mountain Car
//! `episode,step,position,velocity,g0,g1,g2,action,random,goal,collided,reset`
//! (the observation is the whole state).
//!
//! * `episode` counts from 0 (the index [`svrl_core::control::replay`]
//!   passes), `step` from 1 within the episode ([`StepRecord::step`]).
//! * the observation columns hold the observation the decision was made on
//!   (before the action); `g0..` its decision values; `action` the chosen
//!   action; `random` 1 if it was drawn at random.
//! * the state columns ([`TraceState`]; `x,y,heading` of the navigation
//!   robot) hold the state **after** the action, with the outcome flags
//!   `goal`, `collided`, `reset` (0/1) of that action (after a reset, the
//!   pose is the new start).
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
use svrl_core::mountain_car::MountainCar;
use svrl_core::world::{NavWorld, World};
use svrl_io::OutputFile;

/// A world whose state after each step the trace records beside the
/// observation.
pub trait TraceState: World {
    /// Names of the state columns.
    fn state_columns(&self) -> &'static [&'static str];
    /// Appends `,v` for each state column.
    fn write_state(&self, line: &mut String);
}

impl TraceState for NavWorld {
    fn state_columns(&self) -> &'static [&'static str] {
        &["x", "y", "heading"]
    }
    fn write_state(&self, line: &mut String) {
        let p = self.pose();
        let _ = write!(line, ",{},{},{}", p.x, p.y, p.heading);
    }
}

impl TraceState for MountainCar {
    /// None: the observation is the state.
    fn state_columns(&self) -> &'static [&'static str] {
        &[]
    }
    fn write_state(&self, _line: &mut String) {}
}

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
pub fn header<W: TraceState>(world: &W, n_actions: usize) -> String {
    let mut h = String::from("episode,step");
    for i in 0..world.obs_dim() {
        let _ = write!(h, ",{}", world.observation_name(i).unwrap_or("?"));
    }
    for k in 0..n_actions {
        let _ = write!(h, ",g{k}");
    }
    h.push_str(",action,random");
    for c in world.state_columns() {
        let _ = write!(h, ",{c}");
    }
    h.push_str(",goal,collided,reset");
    h
}

impl TraceWriter {
    /// Opens the output at `path` and writes the header.
    pub fn create<W: TraceState>(path: &Path, world: &W, n_actions: usize) -> anyhow::Result<Self> {
        let out = OutputFile::create(path).context("--trace")?;
        let mut w = Self {
            path: path.to_path_buf(),
            out,
            error: None,
            line: String::with_capacity(256),
        };
        let h = header(world, n_actions);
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
    pub fn step<W: TraceState>(&mut self, episode: u32, rec: &StepRecord<W::Obs>, world: &W) {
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
pub fn format_row<W: TraceState>(
    line: &mut String,
    episode: u32,
    rec: &StepRecord<W::Obs>,
    world: &W,
) {
    let _ = write!(line, "{episode},{}", rec.step);
    for v in rec.observation.as_ref() {
        let _ = write!(line, ",{v}");
    }
    for v in rec.decision.values.as_slice() {
        let _ = write!(line, ",{v}");
    }
    let _ = write!(
        line,
        ",{},{}",
        rec.decision.action,
        u8::from(rec.decision.random)
    );
    world.write_state(line);
    let o = &rec.outcome;
    let _ = write!(
        line,
        ",{},{},{}",
        u8::from(o.goal),
        u8::from(o.collided),
        u8::from(o.reset),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use svrl_core::NavConfig;

    fn nav() -> NavWorld {
        NavWorld::new(NavConfig::default()).unwrap()
    }

    #[test]
    fn header_has_one_column_per_action() {
        assert_eq!(
            header(&nav(), 2),
            "episode,step,d1,th1,d2,th2,g0,g1,action,random,x,y,heading,goal,collided,reset"
        );
        assert_eq!(header(&nav(), 4).split(',').count(), 6 + 4 + 8);
        assert_eq!(
            header(&MountainCar::default(), 3),
            "episode,step,position,velocity,g0,g1,g2,action,random,goal,collided,reset"
        );
    }

    #[test]
    fn nothing_appears_until_finish() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let w = TraceWriter::create(&path, &nav(), 4).unwrap();
        assert!(!path.exists());
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("{}\n", header(&nav(), 4)));
        // Only the trace is left in the directory (the temp file was renamed).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}

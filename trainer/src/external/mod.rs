//! A world simulated by another process (`trainer learn --env-cmd`), driven
//! over the line protocol of `docs/env-protocol.md`: one JSON object per
//! line on the simulator's stdin and stdout, protocol version 1 or 2.
//!
//! [`ExternalWorld::spawn`] starts the command, reads its declaration
//! (world name, dimension, action count, names, optional bounds and trial
//! cap; in protocol 2 also periodic bounds, a reward threshold and
//! parameter defaults) and checks it; the world then implements
//! [`World`](svrl_core::world::World), so the learning loop drives it
//! through the same code as the built-in worlds. Every reply is awaited at
//! most the timeout, is at most [`MAX_LINE`] bytes, and must be
//! well-formed, of the declared dimension and finite, carry only the fields
//! of the message it answers and (protocol 2) echo its sequence number. A
//! failure of any kind is returned to the loop as
//! [`WorldError::External`](svrl_core::world::WorldError::External)
//! (svrl-core's error carries no text) and kept in full, naming the trial
//! and step, for [`ExternalWorld::take_error`]. The child is killed and
//! reaped when the world is dropped, whatever ended the run.
//!
//! The parts: [`command`] splits the command line into words, [`process`]
//! starts and ends the child, [`channel`] moves lines to and from it with
//! the timeout, [`protocol`] reads and checks the messages, [`world`]
//! is the [`World`](svrl_core::world::World) that drives it, and
//! [`params`] resolves a run's parameters over what the simulator declares.

pub mod channel;
pub mod command;
pub mod params;
pub mod process;
pub mod protocol;
pub mod world;

use std::fmt;
use std::process::ExitStatus;
use std::time::Duration;

pub use command::split_command;
pub use protocol::Declaration;
pub use world::ExternalWorld;

/// The newest protocol version this trainer speaks (the declaration's
/// `protocol`); it speaks every version from 1 up to it.
pub const PROTOCOL: u32 = 2;
/// Longest line the simulator may send, in bytes (without the newline).
pub const MAX_LINE: usize = 64 * 1024;
/// The default of `--env-timeout`: how long one reply may take.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);
/// How long the simulator has to exit after `close` (or after it closed its
/// output) before it is killed.
pub(crate) const EXIT_GRACE: Duration = Duration::from_secs(2);
/// Bytes of the simulator's stderr kept for error messages.
pub(crate) const STDERR_TAIL: usize = 4096;

/// Where in the session a failure happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Starting the command.
    Start,
    /// The simulator's first line, its declaration.
    Declaration,
    /// The reset that starts trial `trial` (from 1).
    Reset {
        /// The trial.
        trial: u32,
    },
    /// After the last message, `close`.
    Close,
    /// Step `step` (from 1) of trial `trial`, action `action`.
    Step {
        /// The trial.
        trial: u32,
        /// The step within the trial.
        step: u32,
        /// The action sent.
        action: usize,
    },
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Start => f.write_str("at start"),
            Self::Declaration => f.write_str("at the declaration (its first line)"),
            Self::Reset { trial } => write!(f, "at trial {trial}, reset"),
            Self::Close => f.write_str("at close (after the last reply)"),
            Self::Step {
                trial,
                step,
                action,
            } => write!(f, "at trial {trial}, step {step} (action {action})"),
        }
    }
}

/// What went wrong.
#[derive(Debug)]
#[non_exhaustive]
pub enum Failure {
    /// The command line is empty or its quotes do not close.
    BadCommand(String),
    /// The command could not be started.
    Spawn(std::io::Error),
    /// No complete line arrived within the timeout.
    Timeout(Duration),
    /// The simulator's output ended (it exited, crashed or closed stdout);
    /// its exit status if it had exited.
    Closed(Option<ExitStatus>),
    /// The simulator has not read the previous message within the timeout.
    NotReading(Duration),
    /// The simulator exited, but a process it started holds its output
    /// open, so no end of it comes.
    ExitedHoldingOutput(ExitStatus),
    /// Writing to the simulator failed (it had exited or closed stdin).
    Write(std::io::Error, Option<ExitStatus>),
    /// A line longer than [`MAX_LINE`] bytes.
    LineTooLong,
    /// A line that is not UTF-8, not JSON, or not the message expected.
    Malformed(String),
    /// An observation of the wrong dimension.
    WrongDimension {
        /// Components received.
        got: usize,
        /// The declared dimension.
        want: usize,
    },
    /// An observation component that is NaN, infinite or out of f32 range.
    NotFinite {
        /// Its index.
        index: usize,
    },
    /// The declaration is well-formed but not acceptable.
    Declaration(String),
    /// The simulator answered with an `error` message.
    Simulator(String),
    /// A protocol-2 reply whose sequence number is not the message's (a
    /// stray or repeated line), or that has none.
    Sequence {
        /// The reply's, if it had one.
        got: Option<u64>,
        /// The message's.
        want: u64,
    },
    /// A step's reward that is not a finite f32.
    BadReward(f64),
    /// A step reply whose fields contradict each other.
    Contradiction(&'static str),
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadCommand(why) => write!(f, "cannot parse the command: {why}"),
            Self::Spawn(e) => write!(f, "cannot start it: {e}"),
            Self::Timeout(t) => write!(f, "no reply within {} s (--env-timeout)", t.as_secs_f64()),
            Self::Closed(status) => {
                f.write_str("its output ended before the reply")?;
                fmt_status(f, *status)
            }
            Self::NotReading(t) => write!(
                f,
                "it has not read its stdin for {} s (--env-timeout): the previous message is still unread",
                t.as_secs_f64()
            ),
            Self::ExitedHoldingOutput(status) => {
                f.write_str("no reply, and the simulator has ended")?;
                fmt_status(f, Some(*status))?;
                f.write_str(": a process it started still holds its stdout")
            }
            Self::Write(e, status) => {
                write!(f, "cannot send the message: {e}")?;
                fmt_status(f, *status)
            }
            Self::LineTooLong => write!(f, "a line is longer than {MAX_LINE} bytes"),
            Self::Malformed(why) => write!(f, "malformed line: {why}"),
            Self::WrongDimension { got, want } => write!(
                f,
                "the observation has {got} components, the declared dimension is {want}"
            ),
            Self::NotFinite { index } => write!(
                f,
                "observation component {index} is not a finite f32 (NaN, infinite or out of range)"
            ),
            Self::Declaration(why) => write!(f, "invalid declaration: {why}"),
            Self::Simulator(msg) => write!(f, "the simulator reported an error: {msg}"),
            Self::Sequence { got: None, want } => write!(
                f,
                "the reply has no `seq` (protocol 2 replies echo the message's, here {want})"
            ),
            Self::Sequence {
                got: Some(got),
                want,
            } => write!(
                f,
                "the reply carries seq {got}, the message sent was seq {want} \
                 (a stray or repeated line)"
            ),
            Self::BadReward(r) => write!(
                f,
                "the reward {r:e} is not a finite f32 (NaN, infinite or out of range)"
            ),
            Self::Contradiction(what) => write!(f, "contradictory reply: {what}"),
        }
    }
}

fn fmt_status(f: &mut fmt::Formatter<'_>, status: Option<ExitStatus>) -> fmt::Result {
    match status {
        None => f.write_str(" (the process is still running)"),
        Some(s) if s.success() => f.write_str(" (it exited with status 0)"),
        Some(s) => match s.code() {
            Some(c) => write!(f, " (it exited with status {c})"),
            None => write!(f, " (it was ended by a signal: {s})"),
        },
    }
}

/// A failure of the simulator, where it happened, and the end of what it
/// wrote to stderr.
#[derive(Debug)]
pub struct ExternalError {
    /// The command line as given.
    pub command: String,
    /// Where.
    pub stage: Stage,
    /// What.
    pub failure: Failure,
    /// The simulator's last stderr line, if it wrote one.
    pub stderr: Option<String>,
}

impl fmt::Display for ExternalError {
    /// One line: control characters from the simulator's text (an `error`
    /// message, a quoted line, stderr) are shown as spaces.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut text = format!(
            "simulator `{}` {}: {}",
            self.command, self.stage, self.failure
        );
        if let Some(line) = &self.stderr {
            text.push_str("; its stderr ended with: ");
            text.push_str(line);
        }
        let one_line: String = text
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        f.write_str(&one_line)
    }
}

impl std::error::Error for ExternalError {}

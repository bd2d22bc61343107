//! A world simulated by another process (`trainer learn --env-cmd`), driven
//! over the line protocol of `docs/env-protocol.md`: one JSON object per
//! line on the simulator's stdin and stdout.
//!
//! [`ExternalWorld::spawn`] starts the command, reads its declaration
//! (world name, dimension, action count, names, optional bounds and trial
//! cap) and checks it; the world then implements [`World`], so the learning
//! loop drives it through the same code as the built-in worlds. Every reply
//! is awaited at most the timeout, is at most [`MAX_LINE`] bytes, and must
//! be well-formed, of the declared dimension and finite. A failure of any
//! kind is returned to the loop as [`WorldError::External`] (svrl-core's
//! error carries no text) and kept in full, naming the trial and step, for
//! [`ExternalWorld::take_error`]. The child is killed and reaped when the
//! world is dropped, whatever ended the run.

use std::collections::VecDeque;
use std::fmt;
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use rand::Rng;
use serde::Deserialize;
use svrl_core::model::NAME_MAX;
use svrl_core::world::{Bounds, Observation, StepOutcome, World, WorldError};
use svrl_core::{MAX_ACTIONS, MAX_DIM};

use crate::task::WorldKind;

/// The protocol version this trainer speaks (the declaration's `protocol`).
pub const PROTOCOL: u32 = 1;
/// Longest line the simulator may send, in bytes (without the newline).
pub const MAX_LINE: usize = 64 * 1024;
/// The default of `--env-timeout`: how long one reply may take.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);
/// How long the simulator has to exit after `close` (or after it closed its
/// output) before it is killed.
const EXIT_GRACE: Duration = Duration::from_secs(2);
/// Bytes of the simulator's stderr kept for error messages.
const STDERR_TAIL: usize = 4096;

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

/// Splits a command line into words: whitespace separates them, single
/// quotes keep everything up to the next one, double quotes keep
/// everything but `\"` and `\\` escapes, and a backslash outside quotes
/// keeps the next character. No variables, globs or pipes.
pub fn split_command(line: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            '\'' => {
                in_word = true;
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(c) => word.push(c),
                        None => return Err("a single quote is not closed".into()),
                    }
                }
            }
            '"' => {
                in_word = true;
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('\\') => match chars.next() {
                            Some(c @ ('"' | '\\')) => word.push(c),
                            Some(c) => {
                                word.push('\\');
                                word.push(c);
                            }
                            None => return Err("a double quote is not closed".into()),
                        },
                        Some(c) => word.push(c),
                        None => return Err("a double quote is not closed".into()),
                    }
                }
            }
            '\\' => {
                in_word = true;
                match chars.next() {
                    Some(c) => word.push(c),
                    None => return Err("the line ends with a backslash".into()),
                }
            }
            c => {
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    if words.is_empty() {
        return Err("it is empty".into());
    }
    Ok(words)
}

/// The simulator's declaration, as sent.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDeclaration {
    protocol: u32,
    world: String,
    obs_dim: usize,
    n_actions: usize,
    #[serde(default)]
    observation_names: Option<Vec<String>>,
    #[serde(default)]
    action_names: Option<Vec<String>>,
    #[serde(default)]
    bounds: Option<Vec<Option<[f64; 2]>>>,
    #[serde(default)]
    trial_cap: Option<u32>,
}

/// A reply to `reset` or `step`, as sent.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReply {
    #[serde(default)]
    observation: Option<Vec<f64>>,
    #[serde(default)]
    goal: Option<bool>,
    #[serde(default)]
    reset: Option<bool>,
    #[serde(default)]
    collided: Option<bool>,
    #[serde(default)]
    error: Option<String>,
}

/// A checked declaration: what the simulator's world is.
#[derive(Debug, Clone, PartialEq)]
pub struct Declaration {
    /// The world's name (recorded in the model).
    pub world: String,
    /// Observation component names (`x0…` if not declared).
    pub observation_names: Vec<String>,
    /// Action names (`a0…` if not declared).
    pub action_names: Vec<String>,
    /// Declared range of each component.
    pub bounds: Vec<Option<Bounds>>,
    /// Declared trial cap, if any.
    pub trial_cap: Option<u32>,
}

/// Why `name` cannot be a model-file name, if it cannot (the rules of
/// svrl-core's model format).
fn name_problem(name: &str) -> Option<&'static str> {
    if name.is_empty() || name.len() > NAME_MAX {
        Some("must be 1 to 32 bytes")
    } else if name
        .bytes()
        .any(|c| c < 0x20 || c == 0x7f || c == b',' || c == b'"')
    {
        Some("must not contain control characters, commas or double quotes")
    } else {
        None
    }
}

fn names(
    given: Option<Vec<String>>,
    n: usize,
    what: &str,
    prefix: &str,
) -> Result<Vec<String>, String> {
    let Some(list) = given else {
        return Ok((0..n).map(|i| format!("{prefix}{i}")).collect());
    };
    if list.len() != n {
        return Err(format!("{} {what} names for {n}", list.len()));
    }
    for (i, name) in list.iter().enumerate() {
        if let Some(why) = name_problem(name) {
            return Err(format!("{what} name {i} `{name}` {why}"));
        }
        if list[..i].contains(name) {
            return Err(format!("{what} name `{name}` appears twice"));
        }
    }
    Ok(list)
}

impl Declaration {
    /// Checks a declaration line.
    fn parse(line: &str) -> Result<Self, Failure> {
        let raw: RawDeclaration = serde_json::from_str(line).map_err(|e| malformed(line, &e))?;
        let bad = Failure::Declaration;
        if raw.protocol != PROTOCOL {
            return Err(bad(format!(
                "protocol {} (this trainer speaks {PROTOCOL})",
                raw.protocol
            )));
        }
        if let Some(why) = name_problem(&raw.world) {
            return Err(bad(format!("world name `{}` {why}", raw.world)));
        }
        if WorldKind::from_name(&raw.world).is_some() {
            return Err(bad(format!(
                "world name `{}` is that of a built-in world; name the simulator's world otherwise",
                raw.world
            )));
        }
        if !(1..=MAX_DIM).contains(&raw.obs_dim) {
            return Err(bad(format!(
                "obs_dim {} is not in 1..={MAX_DIM}",
                raw.obs_dim
            )));
        }
        if !(1..=MAX_ACTIONS).contains(&raw.n_actions) {
            return Err(bad(format!(
                "n_actions {} is not in 1..={MAX_ACTIONS}",
                raw.n_actions
            )));
        }
        let observation_names =
            names(raw.observation_names, raw.obs_dim, "observation", "x").map_err(bad)?;
        let action_names = names(raw.action_names, raw.n_actions, "action", "a").map_err(bad)?;
        let bounds = match raw.bounds {
            None => vec![None; raw.obs_dim],
            Some(b) if b.len() != raw.obs_dim => {
                return Err(bad(format!(
                    "{} bounds for dimension {}",
                    b.len(),
                    raw.obs_dim
                )));
            }
            Some(b) => b
                .into_iter()
                .enumerate()
                .map(|(i, r)| match r {
                    None => Ok(None),
                    Some([low, high]) => {
                        let (l, h) = (low as f32, high as f32);
                        if l.is_finite() && h.is_finite() && l < h {
                            Ok(Some(Bounds {
                                low: l,
                                high: h,
                                periodic: false,
                            }))
                        } else {
                            Err(bad(format!(
                                "bounds {i} [{low}, {high}] are not finite with low < high"
                            )))
                        }
                    }
                })
                .collect::<Result<_, _>>()?,
        };
        if raw.trial_cap == Some(0) {
            return Err(bad("trial_cap must be at least 1".into()));
        }
        Ok(Self {
            world: raw.world,
            observation_names,
            action_names,
            bounds,
            trial_cap: raw.trial_cap,
        })
    }
}

/// A line quoted for an error message (long ones cut).
fn quote(line: &str) -> String {
    const SHOW: usize = 80;
    match line.char_indices().nth(SHOW) {
        Some((i, _)) => format!("`{}…`", &line[..i]),
        None => format!("`{line}`"),
    }
}

/// Whether `line` has a bare `NaN` or `Infinity` outside strings (what
/// Python's `json.dumps` writes for non-finite floats).
fn has_non_finite_literal(line: &str) -> bool {
    let mut in_string = false;
    let mut escaped = false;
    let b = line.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
        } else if c == b'"' {
            in_string = true;
        } else if b[i..].starts_with(b"NaN") || b[i..].starts_with(b"Infinity") {
            return true;
        }
    }
    false
}

fn malformed(line: &str, e: &serde_json::Error) -> Failure {
    if has_non_finite_literal(line) {
        return Failure::Malformed(format!(
            "{} holds NaN or Infinity, which is not JSON: observations must be finite",
            quote(line)
        ));
    }
    Failure::Malformed(format!("{}: {e}", quote(line)))
}

/// A checked reply: the observation and the step's flags.
#[derive(Debug, Clone, Copy)]
struct Reply {
    observation: Observation,
    goal: bool,
    reset: bool,
    collided: bool,
}

impl Reply {
    /// Checks a reply line; `step` says whether `goal` is required.
    fn parse(line: &str, dim: usize, step: bool) -> Result<Self, Failure> {
        let raw: RawReply = serde_json::from_str(line).map_err(|e| malformed(line, &e))?;
        if let Some(msg) = raw.error {
            return Err(Failure::Simulator(msg));
        }
        let Some(values) = raw.observation else {
            return Err(Failure::Malformed(format!(
                "{} has no `observation`",
                quote(line)
            )));
        };
        if values.len() != dim {
            return Err(Failure::WrongDimension {
                got: values.len(),
                want: dim,
            });
        }
        let mut v = [0f32; MAX_DIM];
        for (i, (slot, x)) in v.iter_mut().zip(&values).enumerate() {
            *slot = *x as f32;
            if !slot.is_finite() {
                return Err(Failure::NotFinite { index: i });
            }
        }
        let observation = Observation::from_slice(&v[..dim])
            .ok_or_else(|| Failure::Malformed("observation too long".into()))?;
        let goal = match (raw.goal, step) {
            (Some(g), _) => g,
            (None, false) => false,
            (None, true) => {
                return Err(Failure::Malformed(format!("{} has no `goal`", quote(line))));
            }
        };
        Ok(Self {
            observation,
            goal,
            reset: raw.reset.unwrap_or(false),
            collided: raw.collided.unwrap_or(false),
        })
    }
}

/// What the reader thread passes on.
enum Line {
    Text(String),
    TooLong,
    NotUtf8,
    Eof,
    Io(std::io::Error),
}

/// Reads `out` line by line into `tx`, each line at most [`MAX_LINE`]
/// bytes; stops after the first thing that is not a line.
fn read_lines(out: impl Read, tx: mpsc::Sender<Line>) {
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

/// A world simulated by a child process (see the [module](self) doc).
#[derive(Debug)]
pub struct ExternalWorld {
    command: String,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<Line>,
    stderr: Arc<Mutex<VecDeque<u8>>>,
    stderr_done: Arc<AtomicBool>,
    timeout: Duration,
    decl: Declaration,
    obs: Observation,
    goal_obs: Option<Observation>,
    trial: u32,
    step: u32,
    error: Option<ExternalError>,
}

impl ExternalWorld {
    /// Starts `command` (split by [`split_command`]) and reads its
    /// declaration, waiting at most `timeout` for it (and for each reply
    /// later). The simulator's stderr is copied to `stderr_copy` if given.
    pub fn spawn(
        command: &str,
        timeout: Duration,
        stderr_copy: Option<std::fs::File>,
    ) -> Result<Self, ExternalError> {
        let fail = |failure| ExternalError {
            command: command.to_string(),
            stage: Stage::Start,
            failure,
            stderr: None,
        };
        let words = split_command(command).map_err(|e| fail(Failure::BadCommand(e)))?;
        let mut child = Command::new(&words[0])
            .args(&words[1..])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| fail(Failure::Spawn(e)))?;
        let (tx, rx) = mpsc::channel();
        let stderr = Arc::new(Mutex::new(VecDeque::new()));
        let stderr_done = Arc::new(AtomicBool::new(false));
        if let Some(out) = child.stdout.take() {
            thread::spawn(move || read_lines(out, tx));
        }
        if let Some(err) = child.stderr.take() {
            let (tail, done) = (Arc::clone(&stderr), Arc::clone(&stderr_done));
            thread::spawn(move || keep_tail(err, tail, done, stderr_copy));
        }
        let mut w = Self {
            command: command.to_string(),
            stdin: child.stdin.take(),
            child,
            lines: rx,
            stderr,
            stderr_done,
            timeout,
            decl: Declaration {
                world: String::new(),
                observation_names: Vec::new(),
                action_names: Vec::new(),
                bounds: Vec::new(),
                trial_cap: None,
            },
            obs: Observation::default(),
            goal_obs: None,
            trial: 0,
            step: 0,
            error: None,
        };
        let decl = w
            .recv()
            .and_then(|line| Declaration::parse(&line))
            .map_err(|f| w.error_at(Stage::Declaration, f))?;
        w.decl = decl;
        Ok(w)
    }

    /// The simulator's declaration.
    pub fn declaration(&self) -> &Declaration {
        &self.decl
    }

    /// The failure that made the last call return
    /// [`WorldError::External`], with where it happened (taken once).
    pub fn take_error(&mut self) -> Option<ExternalError> {
        self.error.take()
    }

    /// Sends `close`, closes the simulator's stdin and waits a moment for
    /// it to exit (then it is killed, as on drop).
    pub fn close(mut self) {
        let _ = self.send(r#"{"op":"close"}"#);
        self.stdin = None;
        let _ = self.wait_exit();
    }

    /// The last line of the simulator's stderr, if any.
    fn stderr_line(&mut self) -> Option<String> {
        // The reader may still be copying what the process wrote last:
        // wait for the end of stderr if the process has exited, else a
        // moment.
        let exited = matches!(self.child.try_wait(), Ok(Some(_)));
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

    fn error_at(&mut self, stage: Stage, failure: Failure) -> ExternalError {
        // A process that stopped talking may be about to exit: report how.
        let failure = match failure {
            Failure::Closed(None) => Failure::Closed(self.wait_exit()),
            Failure::Write(e, None) => Failure::Write(e, self.wait_exit()),
            f => f,
        };
        ExternalError {
            command: self.command.clone(),
            stage,
            failure,
            stderr: self.stderr_line(),
        }
    }

    /// The exit status, waiting at most [`EXIT_GRACE`] for it.
    fn wait_exit(&mut self) -> Option<ExitStatus> {
        let t0 = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return Some(s),
                Ok(None) if t0.elapsed() < EXIT_GRACE => thread::sleep(Duration::from_millis(10)),
                _ => return None,
            }
        }
    }

    fn send(&mut self, msg: &str) -> Result<(), Failure> {
        let Some(stdin) = self.stdin.as_mut() else {
            return Err(Failure::Write(
                std::io::Error::from(std::io::ErrorKind::BrokenPipe),
                None,
            ));
        };
        stdin
            .write_all(msg.as_bytes())
            .and_then(|()| stdin.write_all(b"\n"))
            .and_then(|()| stdin.flush())
            .map_err(|e| Failure::Write(e, None))
    }

    fn recv(&mut self) -> Result<String, Failure> {
        match self.lines.recv_timeout(self.timeout) {
            Ok(Line::Text(s)) => Ok(s),
            Ok(Line::TooLong) => Err(Failure::LineTooLong),
            Ok(Line::NotUtf8) => Err(Failure::Malformed("a line is not UTF-8".into())),
            Ok(Line::Io(e)) => Err(Failure::Malformed(format!("cannot read: {e}"))),
            Ok(Line::Eof) | Err(RecvTimeoutError::Disconnected) => Err(Failure::Closed(None)),
            Err(RecvTimeoutError::Timeout) => Err(Failure::Timeout(self.timeout)),
        }
    }

    /// Sends `msg` and checks the reply, recording a failure at `stage`.
    fn exchange(&mut self, stage: Stage, msg: &str, step: bool) -> Result<Reply, WorldError> {
        let dim = self.decl.observation_names.len();
        let r = self
            .send(msg)
            .and_then(|()| self.recv())
            .and_then(|line| Reply::parse(&line, dim, step));
        r.map_err(|f| {
            let e = self.error_at(stage, f);
            self.error = Some(e);
            WorldError::External
        })
    }
}

impl Drop for ExternalWorld {
    fn drop(&mut self) {
        self.stdin = None;
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

impl World for ExternalWorld {
    type Obs = Observation;

    fn name(&self) -> &str {
        &self.decl.world
    }

    fn obs_dim(&self) -> usize {
        self.decl.observation_names.len()
    }

    fn n_actions(&self) -> usize {
        self.decl.action_names.len()
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        self.decl.observation_names.get(i).map(String::as_str)
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        self.decl.action_names.get(k).map(String::as_str)
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        self.decl.bounds.get(i).copied().flatten()
    }

    /// The declared cap, else the navigation task's default.
    fn trial_cap(&self) -> u32 {
        self.decl
            .trial_cap
            .unwrap_or(svrl_core::NavConfig::default().trial_cap)
    }

    /// Sends `reset` with a seed drawn from `rng` (so a deterministic
    /// simulator gives the same run for the same trainer seed).
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Observation, WorldError> {
        self.trial += 1;
        self.step = 0;
        let seed = rng.next_u32();
        let msg = format!(r#"{{"op":"reset","seed":{seed}}}"#);
        let reply = self.exchange(Stage::Reset { trial: self.trial }, &msg, false)?;
        self.obs = reply.observation;
        Ok(self.obs)
    }

    fn observe(&self) -> Observation {
        self.obs
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        _rng: &mut R,
    ) -> Result<StepOutcome<Observation>, WorldError> {
        if action >= self.n_actions() {
            return Err(WorldError::InvalidAction {
                action,
                n_actions: self.n_actions(),
            });
        }
        self.step += 1;
        let stage = Stage::Step {
            trial: self.trial,
            step: self.step,
            action,
        };
        let msg = format!(r#"{{"op":"step","action":{action}}}"#);
        let reply = self.exchange(stage, &msg, true)?;
        self.obs = reply.observation;
        self.goal_obs = reply.goal.then_some(reply.observation);
        Ok(StepOutcome {
            observation: reply.observation,
            reward: svrl_core::world::STEP_REWARD,
            terminated: reply.goal,
            truncated: false,
            goal: reply.goal,
            collided: reply.collided,
            reset: reply.reset,
        })
    }

    /// Whether `obs` is the observation the simulator last reported as a
    /// goal (the goal is the simulator's to decide; no reply is asked for).
    fn is_goal(&self, obs: &Observation) -> bool {
        self.goal_obs.as_ref() == Some(obs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_split_like_a_shell_without_expansion() {
        assert_eq!(
            split_command(r#"python3 'my sim.py' --name "a \"b\"" x\ y"#).unwrap(),
            ["python3", "my sim.py", "--name", r#"a "b""#, "x y"]
        );
        assert_eq!(split_command("  a   ''  ").unwrap(), ["a", ""]);
        assert!(split_command("   ").is_err());
        assert!(split_command("a 'b").is_err());
        assert!(split_command(r#"a "b"#).is_err());
    }

    #[test]
    fn declarations_are_checked() {
        let d = Declaration::parse(
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":3,"bounds":[[-1,1],null],"trial_cap":9}"#,
        )
        .unwrap();
        assert_eq!(d.observation_names, ["x0", "x1"]);
        assert_eq!(d.action_names, ["a0", "a1", "a2"]);
        assert_eq!(d.trial_cap, Some(9));
        assert_eq!(d.bounds[1], None);
        for (line, needle) in [
            (
                r#"{"protocol":2,"world":"w","obs_dim":2,"n_actions":3}"#,
                "protocol 2",
            ),
            (
                r#"{"protocol":1,"world":"navigation","obs_dim":2,"n_actions":3}"#,
                "built-in",
            ),
            (
                r#"{"protocol":1,"world":"a,b","obs_dim":2,"n_actions":3}"#,
                "commas",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":17,"n_actions":3}"#,
                "obs_dim 17",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":9}"#,
                "n_actions 9",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"action_names":["l","l"]}"#,
                "twice",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"observation_names":["a"]}"#,
                "1 observation names for 2",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"bounds":[[1,0]]}"#,
                "low < high",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"trial_cap":0}"#,
                "trial_cap",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"colour":1}"#,
                "unknown field `colour`",
            ),
        ] {
            let e = Declaration::parse(line).unwrap_err().to_string();
            assert!(e.contains(needle), "{line}: {e}");
        }
    }

    #[test]
    fn errors_are_one_line() {
        let e = ExternalError {
            command: "sim".into(),
            stage: Stage::Step {
                trial: 2,
                step: 3,
                action: 1,
            },
            failure: Failure::Simulator("two\nlines\r".into()),
            stderr: Some("tab\there".into()),
        };
        assert_eq!(
            e.to_string(),
            "simulator `sim` at trial 2, step 3 (action 1): the simulator reported an error: \
             two lines ; its stderr ended with: tab here"
        );
    }

    #[test]
    fn replies_are_checked() {
        let r = Reply::parse(r#"{"observation":[1,2.5],"goal":true}"#, 2, true).unwrap();
        assert_eq!(r.observation.as_slice(), [1.0, 2.5]);
        assert!(r.goal && !r.reset && !r.collided);
        for (line, needle) in [
            (r#"{"observation":[1]}"#, "1 components"),
            (r#"{"observation":[1,NaN],"goal":false}"#, "NaN or Infinity"),
            (
                r#"{"observation":[1,-Infinity],"goal":false}"#,
                "NaN or Infinity",
            ),
            (r#"{"observation":[1,1e39],"goal":false}"#, "component 1"),
            (r#"{"observation":[1,2]}"#, "no `goal`"),
            (r#"{"goal":true}"#, "no `observation`"),
            (r#"{"error":"motor fault"}"#, "motor fault"),
            (r#"{"error":"two\nlines"}"#, "two\nlines"),
            ("hello", "malformed"),
            (r#"{"observation":"NaN","goal":false}"#, "invalid type"),
        ] {
            let e = Reply::parse(line, 2, true).unwrap_err().to_string();
            assert!(e.contains(needle), "{line}: {e}");
        }
    }
}

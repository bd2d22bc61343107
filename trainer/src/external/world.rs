//! [`ExternalWorld`]: the [`World`] a simulator process is, driven over the
//! protocol.

use std::collections::VecDeque;
use std::io::Write;
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use rand::Rng;
use svrl_core::world::{Bounds, Observation, StepOutcome, World, WorldError};

use super::channel::{Line, read_lines};
use super::process::keep_tail;
use super::protocol::{Asked, Declaration, Reply, close_message, reset_message, step_message};
use super::{EXIT_GRACE, ExternalError, Failure, Stage, split_command};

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
    /// Sequence number of the last message sent (protocol 2).
    seq: u64,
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
                protocol: 1,
                world: String::new(),
                observation_names: Vec::new(),
                action_names: Vec::new(),
                bounds: Vec::new(),
                trial_cap: None,
                reward_threshold: None,
                defaults: None,
            },
            obs: Observation::default(),
            goal_obs: None,
            trial: 0,
            step: 0,
            seq: 0,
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
        self.seq += 1;
        let msg = close_message(self.decl.protocol, self.seq);
        let _ = self.send(&msg);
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
    fn exchange(&mut self, stage: Stage, msg: &str, asked: Asked) -> Result<Reply, WorldError> {
        let dim = self.decl.observation_names.len();
        let (protocol, seq) = (self.decl.protocol, self.seq);
        let r = self
            .send(msg)
            .and_then(|()| self.recv())
            .and_then(|line| Reply::parse(&line, dim, protocol, asked, seq));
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
        self.seq += 1;
        let msg = reset_message(self.decl.protocol, seed, self.seq);
        let reply = self.exchange(Stage::Reset { trial: self.trial }, &msg, Asked::Reset)?;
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
        self.seq += 1;
        let msg = step_message(self.decl.protocol, action, self.seq);
        let reply = self.exchange(stage, &msg, Asked::Step)?;
        self.obs = reply.observation;
        self.goal_obs = reply.goal.then_some(reply.observation);
        Ok(StepOutcome {
            observation: reply.observation,
            reward: reply.reward,
            terminated: reply.terminated,
            truncated: reply.truncated,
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
}

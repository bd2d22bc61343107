//! [`ExternalWorld`]: the [`World`] a simulator process is, driven over the
//! protocol.

use std::process::ExitStatus;
use std::time::{Duration, Instant};

use rand::Rng;
use svrl_core::world::{Bounds, Observation, StepOutcome, World, WorldError};

use super::channel::{Lines, Writer};
use super::process::Process;
use super::protocol::{
    Asked, Declaration, Reply, close_message, quote, reset_message, step_message,
};
use super::{EXIT_GRACE, ExternalError, Failure, Stage, split_command};

/// A world simulated by a child process (see the [module](super) doc).
#[derive(Debug)]
pub struct ExternalWorld {
    command: String,
    process: Process,
    writer: Writer,
    lines: Lines,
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
    /// Starts `command` (split by [`split_command`]) in a process group of
    /// its own and reads its declaration, waiting at most `timeout` for it
    /// (and for each reply later). The simulator's stderr is copied to
    /// `stderr_copy` if given ([`super::process::open_log`] opens it).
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
        let (process, stdin, stdout) = Process::spawn(&words, stderr_copy).map_err(fail)?;
        let mut w = Self {
            command: command.to_string(),
            process,
            writer: Writer::start(stdin),
            lines: Lines::start(stdout),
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
    /// the simulator to exit (then its group is killed, as on drop). A line
    /// the simulator writes before its output ends answers no message: an
    /// error (in protocol 1, a repeated reply is found here at the latest).
    pub fn close(mut self) -> Result<(), ExternalError> {
        self.seq += 1;
        let msg = close_message(self.decl.protocol, self.seq);
        let sent = self.writer.send(msg, self.timeout);
        self.writer.close(EXIT_GRACE);
        let stray = match sent {
            Ok(()) => {
                let t0 = Instant::now();
                let pending = self.lines.try_recv();
                match pending {
                    Ok(None) => self
                        .lines
                        .expect_end(EXIT_GRACE.saturating_sub(t0.elapsed())),
                    other => other,
                }
            }
            Err(_) => self.lines.try_recv(),
        };
        let _ = self.process.wait_exit();
        match stray {
            Ok(None) => Ok(()),
            Ok(Some(line)) => Err(self.error_at(
                Stage::Close,
                Failure::Malformed(format!(
                    "{} answers no message (a stray or repeated line)",
                    quote(&line)
                )),
            )),
            Err(f) => Err(self.error_at(Stage::Close, f)),
        }
    }

    fn error_at(&mut self, stage: Stage, failure: Failure) -> ExternalError {
        // A process that stopped talking may be about to exit: report how.
        let failure = match failure {
            Failure::Closed(None) => Failure::Closed(self.process.wait_exit()),
            Failure::Write(e, None) => Failure::Write(e, self.process.wait_exit()),
            f => f,
        };
        ExternalError {
            command: self.command.clone(),
            stage,
            failure,
            stderr: self.process.stderr_line(),
        }
    }

    /// The next line, within the timeout; if the simulator exits without
    /// its output ending (a process it started holds it), at most
    /// [`EXIT_GRACE`] after the exit.
    fn recv(&mut self) -> Result<String, Failure> {
        let t0 = Instant::now();
        let mut exited: Option<(Instant, ExitStatus)> = None;
        loop {
            let left = self.timeout.saturating_sub(t0.elapsed());
            let slice = left.min(Duration::from_millis(100));
            match self.lines.recv(slice) {
                Err(Failure::Timeout(_)) if !left.is_zero() => {}
                Err(Failure::Timeout(_)) => return Err(Failure::Timeout(self.timeout)),
                other => return other,
            }
            if exited.is_none() {
                exited = self
                    .process
                    .wait_exit_for(Duration::ZERO)
                    .map(|s| (Instant::now(), s));
            }
            if let Some((at, status)) = exited
                && at.elapsed() >= EXIT_GRACE
            {
                return Err(Failure::ExitedHoldingOutput(status));
            }
        }
    }

    /// Sends `msg` and checks the reply, recording a failure at `stage`.
    fn exchange(&mut self, stage: Stage, msg: String, asked: Asked) -> Result<Reply, WorldError> {
        let dim = self.decl.observation_names.len();
        let (protocol, seq) = (self.decl.protocol, self.seq);
        let r = self
            .writer
            .send(msg, self.timeout)
            .and_then(|()| self.recv())
            .and_then(|line| Reply::parse(&line, dim, protocol, asked, seq));
        r.map_err(|f| {
            let e = self.error_at(stage, f);
            self.error = Some(e);
            WorldError::External
        })
    }
}

impl World for ExternalWorld {
    type Obs = Observation;

    fn name(&self) -> &str {
        &self.decl.world
    }

    fn obs_dim(&self) -> usize {
        self.decl.obs_dim()
    }

    fn n_actions(&self) -> usize {
        self.decl.n_actions()
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        self.decl.observation_name(i)
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        self.decl.action_name(k)
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        self.decl.observation_bounds(i)
    }

    /// The declared cap, else the navigation task's default.
    fn trial_cap(&self) -> u32 {
        self.decl.cap()
    }

    /// Sends `reset` with a seed drawn from `rng` (so a deterministic
    /// simulator gives the same run for the same trainer seed).
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Observation, WorldError> {
        self.trial += 1;
        self.step = 0;
        let seed = rng.next_u32();
        self.seq += 1;
        let msg = reset_message(self.decl.protocol, seed, self.seq);
        let reply = self.exchange(Stage::Reset { trial: self.trial }, msg, Asked::Reset)?;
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
        let reply = self.exchange(stage, msg, Asked::Step)?;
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

//! Closed loop: the firmware's replay protocol on the host, and its report.
//!
//! [`run`] builds the world of [`Options::world`] (navigation:
//! `NavWorld::new(nav)`, by default `NavConfig::default()`; Mountain Car:
//! `MountainCar::new(trial_cap)`) and ONE `SvrlRng::seed_from_u64(seed)`,
//! and runs the episodes consecutively through
//! [`svrl_core::control::replay`] with the trial cap, timing each decision
//! on an [`InstantClock`] (nanoseconds). This is exactly what the firmware
//! does, so with the default world the `action_hash` (and episodes,
//! successes, total and max steps) equal the firmware's bit for bit for the
//! same model, policy and seed.
//!
//! The report adds what only the host measures: decision time per step (mean
//! and worst case, in µs), the ticks whose decision exceeds the period
//! `1/hz`, collisions and resets.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use rand::SeedableRng;
use serde::Serialize;
use svrl_core::control;
use svrl_core::mountain_car::MountainCar;
use svrl_core::world::StartHeading;
use svrl_core::{Model, NavConfig, NavWorld, Policy, ReplayReport, ReportLine, SvrlRng};

use crate::WorldName;
use crate::clock::InstantClock;
use crate::trace::{TraceState, TraceWriter};

/// Closed-loop settings.
#[derive(Debug, Clone)]
pub struct Options {
    /// Episodes to run (≥ 1).
    pub episodes: u32,
    /// Seed of the one generator.
    pub seed: u64,
    /// How actions are chosen.
    pub policy: Policy,
    /// Control rate; a decision longer than `1/hz` s is a deadline miss.
    pub hz: f64,
    /// The world.
    pub world: WorldName,
    /// The navigation world's constants (its trial cap is `nav.trial_cap`).
    pub nav: NavConfig,
    /// Mountain Car's trial cap.
    pub mc_trial_cap: u32,
    /// Where to write the per-step trace, if anywhere.
    pub trace: Option<PathBuf>,
}

/// The report of a closed-loop replay (`--json` prints it as one object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Model file path.
    pub model: String,
    /// Model file size in bytes.
    pub model_bytes: usize,
    /// The world replayed in.
    pub world: &'static str,
    /// Actions of the model.
    pub actions: usize,
    /// Support vectors over all actions.
    pub support_vectors: usize,
    /// `epsilon-greedy`, `greedy` or `paper`.
    pub policy: &'static str,
    /// ε of `epsilon-greedy` or `paper` (`null` for greedy).
    pub epsilon: Option<f32>,
    /// Seed of the generator.
    pub seed: u64,
    /// Episodes run.
    pub episodes: u32,
    /// Episodes that reached the goal.
    pub successes: u32,
    /// `successes / episodes`, in [0, 1].
    pub success_rate: f64,
    /// Steps over all episodes.
    pub total_steps: u64,
    /// `total_steps / episodes`.
    pub mean_steps: f64,
    /// Longest episode in steps.
    pub max_steps: u32,
    /// Steps after which an episode fails.
    pub trial_cap: u32,
    /// Advance/retreat length of the navigation world (`null` for another).
    pub step: Option<f32>,
    /// `random` or `north` (`null` for a world other than navigation).
    pub heading: Option<String>,
    /// The world has the firmware's constants (navigation:
    /// `NavConfig::default()`; Mountain Car: its default trial cap), so the
    /// figures are comparable with the firmware's.
    pub firmware_world: bool,
    /// Moves blocked by the obstacle, over all episodes.
    pub collisions: u64,
    /// Times the robot left the arena and was put back, over all episodes.
    pub resets: u64,
    /// Decisions timed (= `total_steps`).
    pub decisions: u64,
    /// Mean decision time per step in µs.
    pub decision_us_mean: f64,
    /// Worst decision time per step in µs.
    pub decision_us_max: f64,
    /// Control rate in Hz.
    pub hz: f64,
    /// The period `1/hz` in µs.
    pub deadline_us: f64,
    /// Decisions that took longer than the period.
    pub deadline_misses: u64,
    /// [`svrl_core::ActionHash`] of all actions, 16 lowercase hex digits.
    pub action_hash: String,
    /// Trace file written, if any.
    pub trace: Option<String>,
    /// The replay's totals (in the JSON as the fields above).
    #[serde(skip)]
    pub totals: ReplayReport,
    /// The policy (in the JSON as `policy` and `epsilon`).
    #[serde(skip)]
    pub rule: Policy,
}

/// Decision-time and outcome statistics gathered per step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// Decisions seen.
    pub decisions: u64,
    /// Sum of decision times in ns.
    pub total_ns: u128,
    /// Worst decision time in ns.
    pub max_ns: u64,
    /// Decisions longer than the deadline.
    pub misses: u64,
    /// Blocked moves.
    pub collisions: u64,
    /// Resets to a start.
    pub resets: u64,
}

impl StepStats {
    /// Adds one step: its decision time, the deadline (ns) and its outcome.
    pub fn add(&mut self, ns: u64, deadline_ns: f64, collided: bool, reset: bool) {
        self.decisions += 1;
        self.total_ns += u128::from(ns);
        self.max_ns = self.max_ns.max(ns);
        // u64 → f64 rounds only above 2^53 ns (104 days).
        if ns as f64 > deadline_ns {
            self.misses += 1;
        }
        self.collisions += u64::from(collided);
        self.resets += u64::from(reset);
    }

    /// Mean decision time in µs (0 without decisions).
    pub fn mean_us(&self) -> f64 {
        if self.decisions == 0 {
            0.0
        } else {
            self.total_ns as f64 / self.decisions as f64 / 1000.0
        }
    }

    /// Worst decision time in µs.
    pub fn max_us(&self) -> f64 {
        self.max_ns as f64 / 1000.0
    }
}

/// The period of `hz` in ns.
pub fn deadline_ns(hz: f64) -> f64 {
    1.0e9 / hz
}

impl Options {
    /// The trial cap of the chosen world.
    pub fn trial_cap(&self) -> u32 {
        match self.world {
            WorldName::Navigation => self.nav.trial_cap,
            WorldName::MountainCar => self.mc_trial_cap,
        }
    }
}

/// Runs the closed-loop replay and gathers the report.
pub fn run(
    model: &Model<'_>,
    model_path: &Path,
    model_bytes: usize,
    opts: &Options,
) -> anyhow::Result<Report> {
    match opts.world {
        WorldName::Navigation => {
            let world = NavWorld::new(opts.nav).context("invalid world configuration")?;
            run_in(world, model, model_path, model_bytes, opts)
        }
        WorldName::MountainCar => run_in(
            MountainCar::new(opts.mc_trial_cap),
            model,
            model_path,
            model_bytes,
            opts,
        ),
    }
}

/// [`run`] in `world`.
fn run_in<W: TraceState>(
    mut world: W,
    model: &Model<'_>,
    model_path: &Path,
    model_bytes: usize,
    opts: &Options,
) -> anyhow::Result<Report> {
    let mut rng = SvrlRng::seed_from_u64(opts.seed);
    let mut clock = InstantClock::new();
    let mut trace = match &opts.trace {
        Some(p) => Some(TraceWriter::create(p, &world, model.n_actions())?),
        None => None,
    };
    let deadline = deadline_ns(opts.hz);
    let mut stats = StepStats::default();
    let mut at = (0u32, 0u32);
    let replay = control::replay(
        &mut world,
        Some(model),
        opts.policy,
        &mut rng,
        &mut clock,
        opts.episodes,
        opts.trial_cap(),
        |episode, rec, w| {
            at = (episode, rec.step);
            stats.add(
                rec.decision_ticks,
                deadline,
                rec.outcome.collided,
                rec.outcome.reset,
            );
            if let Some(t) = trace.as_mut() {
                t.step(episode, rec, w);
            }
        },
    );
    let replay = replay.map_err(anyhow::Error::from).with_context(|| {
        format!(
            "replay stopped after {} steps (last completed: episode {}, step {})",
            stats.decisions, at.0, at.1
        )
    })?;
    if let Some(t) = trace {
        t.finish()?;
    }
    Ok(build_report(
        model,
        model_path,
        model_bytes,
        opts,
        &replay,
        &stats,
    ))
}

/// Assembles the [`Report`] from the replay totals and the step statistics.
pub fn build_report(
    model: &Model<'_>,
    model_path: &Path,
    model_bytes: usize,
    opts: &Options,
    r: &ReplayReport,
    stats: &StepStats,
) -> Report {
    let episodes = r.episodes.max(1);
    Report {
        model: model_path.display().to_string(),
        model_bytes,
        world: opts.world.name(),
        actions: model.n_actions(),
        support_vectors: model.total_support_vectors(),
        policy: opts.policy.name(),
        epsilon: match opts.policy {
            Policy::Paper { epsilon } | Policy::EpsilonGreedy { epsilon } => Some(epsilon),
            Policy::Greedy | Policy::Guarded { .. } => None,
        },
        seed: opts.seed,
        episodes: r.episodes,
        successes: r.successes,
        success_rate: f64::from(r.successes) / f64::from(episodes),
        total_steps: r.total_steps,
        mean_steps: r.total_steps as f64 / f64::from(episodes),
        max_steps: r.max_steps,
        trial_cap: opts.trial_cap(),
        step: (opts.world == WorldName::Navigation).then_some(opts.nav.step),
        heading: (opts.world == WorldName::Navigation).then(|| match opts.nav.start_heading {
            StartHeading::Random => "random".to_string(),
            StartHeading::Fixed(h) if h == std::f32::consts::FRAC_PI_2 => "north".to_string(),
            StartHeading::Fixed(h) => format!("{h}"),
        }),
        firmware_world: match opts.world {
            WorldName::Navigation => opts.nav == NavConfig::default(),
            WorldName::MountainCar => opts.mc_trial_cap == MountainCar::DEFAULT_TRIAL_CAP,
        },
        collisions: stats.collisions,
        resets: stats.resets,
        decisions: stats.decisions,
        decision_us_mean: stats.mean_us(),
        decision_us_max: stats.max_us(),
        hz: opts.hz,
        deadline_us: deadline_ns(opts.hz) / 1000.0,
        deadline_misses: stats.misses,
        action_hash: format!("{:016x}", r.action_hash),
        trace: opts.trace.as_ref().map(|p| p.display().to_string()),
        totals: *r,
        rule: opts.policy,
    }
}

/// The firmware's own report line for this replay (svrl-core's
/// [`ReportLine`]).
pub fn firmware_line(r: &Report) -> ReportLine<'_> {
    r.totals.line(r.rule)
}

/// Writes the report as one JSON object on one line.
pub fn write_json<W: Write>(w: &mut W, r: &Report) -> anyhow::Result<()> {
    serde_json::to_writer(&mut *w, r)?;
    writeln!(w)?;
    w.flush()?;
    Ok(())
}

/// Writes the human-readable report; the last line is [`firmware_line`].
pub fn write_text<W: Write>(w: &mut W, r: &Report) -> anyhow::Result<()> {
    let policy = match r.epsilon {
        Some(e) => format!("{} (epsilon {e})", r.policy),
        None => r.policy.to_string(),
    };
    writeln!(
        w,
        "model            {} ({} bytes, {} actions)",
        r.model, r.model_bytes, r.actions
    )?;
    let nav = match (r.step, &r.heading) {
        (Some(step), Some(_)) => format!("step {step}, "),
        _ => String::new(),
    };
    let heading = r
        .heading
        .as_ref()
        .map_or(String::new(), |h| format!(", heading {h}"));
    writeln!(
        w,
        "world            {} ({nav}trial cap {}{heading}){}",
        r.world,
        r.trial_cap,
        if r.firmware_world {
            " (firmware defaults)"
        } else {
            " (NOT the firmware's world: hashes will differ)"
        }
    )?;
    writeln!(w, "policy           {policy}")?;
    writeln!(w, "seed             {}", r.seed)?;
    writeln!(w, "episodes         {}", r.episodes)?;
    writeln!(
        w,
        "successes        {} ({:.1} %)",
        r.successes,
        100.0 * r.success_rate
    )?;
    writeln!(
        w,
        "steps            mean {:.1}, max {}, total {}",
        r.mean_steps, r.max_steps, r.total_steps
    )?;
    writeln!(w, "collisions       {}, resets {}", r.collisions, r.resets)?;
    writeln!(
        w,
        "decision time    mean {:.3} us, worst {:.3} us ({} decisions)",
        r.decision_us_mean, r.decision_us_max, r.decisions
    )?;
    writeln!(
        w,
        "deadline misses  {} at {} Hz (period {:.1} us)",
        r.deadline_misses, r.hz, r.deadline_us
    )?;
    writeln!(w, "support vectors  {}", r.support_vectors)?;
    writeln!(w, "action_hash      {}", r.action_hash)?;
    if let Some(t) = &r.trace {
        writeln!(w, "trace            {t} ({} rows)", r.total_steps)?;
    }
    writeln!(w, "{}", firmware_line(r))?;
    w.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Report {
        Report {
            model: "m.bin".into(),
            model_bytes: 1372,
            world: "navigation",
            actions: 4,
            support_vectors: 64,
            policy: "paper",
            epsilon: Some(0.3),
            seed: 1,
            episodes: 20,
            successes: 20,
            success_rate: 1.0,
            total_steps: 14045,
            mean_steps: 702.25,
            max_steps: 2490,
            trial_cap: 3000,
            step: Some(0.1),
            heading: Some("random".into()),
            firmware_world: true,
            collisions: 3,
            resets: 2,
            decisions: 14045,
            decision_us_mean: 0.5,
            decision_us_max: 12.0,
            hz: 50.0,
            deadline_us: 20000.0,
            deadline_misses: 0,
            action_hash: format!("{:016x}", 0x0076_b50b_1bda_0437_u64),
            trace: None,
            totals: ReplayReport {
                episodes: 20,
                successes: 20,
                total_steps: 14045,
                max_steps: 2490,
                action_hash: 0x0076_b50b_1bda_0437,
            },
            rule: Policy::Paper { epsilon: 0.3 },
        }
    }

    #[test]
    fn json_is_one_object_with_the_keys() {
        let mut buf = Vec::new();
        write_json(&mut buf, &sample()).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(text.lines().count(), 1);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        svrl_tests::assert_keys(&v, svrl_tests::keys::REPLAY_REPORT, "the JSON report");
        // Leading zeros kept: always 16 lowercase hex digits, as a string.
        assert_eq!(v["action_hash"], "0076b50b1bda0437");
        assert_eq!(v["policy"], "paper");
        assert_eq!(v["episodes"], 20);
        assert_eq!(v["success_rate"], 1.0);
        assert!(v["trace"].is_null());
    }

    #[test]
    fn text_ends_with_the_firmware_line() {
        let mut buf = Vec::new();
        write_text(&mut buf, &sample()).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(
            text.lines().last().unwrap(),
            "policy=paper episodes=20 successes=20 total_steps=14045 max_steps=2490 action_hash=0076b50b1bda0437"
        );
    }

    #[test]
    fn deadline_misses_are_strictly_longer_than_the_period() {
        let d = deadline_ns(50.0);
        assert_eq!(d, 20_000_000.0);
        let mut s = StepStats::default();
        s.add(20_000_000, d, false, false);
        s.add(20_000_001, d, true, false);
        s.add(1_000, d, false, true);
        assert_eq!(s.misses, 1);
        assert_eq!(s.decisions, 3);
        assert_eq!(s.max_ns, 20_000_001);
        assert_eq!(s.collisions, 1);
        assert_eq!(s.resets, 1);
        assert!((s.mean_us() - 40_001_001.0 / 3.0 / 1000.0).abs() < 1e-9);
        assert_eq!(StepStats::default().mean_us(), 0.0);
    }
}

//! `trainer evaluate`: a model scored closed loop in a built-in world or a
//! simulator (`--env-cmd`), through svrl-core's policy and control loop:
//! mean ± std of the return and of the episode length over seeded
//! episodes, the success rate and the worst episode, like
//! Stable-Baselines3's `evaluate_policy`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use serde::Serialize;
use svrl_core::{Model, Policy};
use svrl_trainer::evaluate::{Score, score};
use svrl_trainer::external::{self, ExternalWorld};
use svrl_trainer::task::WorldKind;
use svrl_trainer::world::WorldSpec;

use crate::flags::choice;

/// The deploy rules of `--policy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolicyKind {
    /// The recommended deploy rule (the default): with probability
    /// `--epsilon` (default 0.1) a uniformly random action, otherwise the
    /// greedy one.
    EpsilonGreedy,
    /// The largest decision value, ties to the lowest index; deterministic.
    Greedy,
    /// Greedy with a memory of the episode's last 16 observations: never
    /// the action already taken at a remembered observation within
    /// `--radius` (default 0); deterministic.
    Guarded,
    /// The paper's rule with ε = `--epsilon` (default 0.3).
    Paper,
}

/// `trainer evaluate`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvaluateArgs {
    /// The model file.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// The built-in world to run in [default: the model's world].
    #[arg(long, value_parser = choice::<WorldKind>(), conflicts_with = "env_cmd")]
    pub world: Option<WorldKind>,
    /// Run in a simulator run as this command, over the line protocol of
    /// docs/env-protocol.md (the model must be of the world it declares).
    #[arg(long, value_name = "\"CMD ARGS\"")]
    pub env_cmd: Option<String>,
    /// Seconds the simulator may take for its declaration and each reply.
    #[arg(long, value_name = "SECS", default_value_t = external::DEFAULT_TIMEOUT.as_secs_f64(),
          requires = "env_cmd")]
    pub env_timeout: f64,
    /// Episodes to run.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub episodes: u32,
    /// Seed of the start states and of the deploy rule's draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The deploy rule.
    #[arg(long, value_enum, default_value_t = PolicyKind::EpsilonGreedy)]
    pub policy: PolicyKind,
    /// ε of `--policy epsilon-greedy` [default: 0.1] or `paper` [default: 0.3].
    #[arg(long)]
    pub epsilon: Option<f32>,
    /// `--policy guarded`: how close (Euclidean, observation units) a
    /// remembered observation must be to count as this one [default: 0].
    #[arg(long)]
    pub radius: Option<f32>,
    /// Steps after which an episode ends [default: the simulator's
    /// declared time limit, or the built-in world's trial cap].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub trial_cap: Option<u32>,
    /// Print the score as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// What `trainer evaluate` prints.
#[derive(Debug, Serialize)]
struct Report<'a> {
    model: String,
    world: &'a str,
    policy: &'static str,
    epsilon: Option<f32>,
    seed: u64,
    trial_cap: u32,
    #[serde(flatten)]
    score: &'a Score,
}

impl EvaluateArgs {
    fn policy(&self) -> anyhow::Result<Policy> {
        if self.radius.is_some() && self.policy != PolicyKind::Guarded {
            bail!("--radius only applies to --policy guarded");
        }
        Ok(match (self.policy, self.epsilon) {
            (PolicyKind::Greedy, None) => Policy::Greedy,
            (PolicyKind::Guarded, None) => {
                Policy::guarded(self.radius.unwrap_or(0.0)).context("--radius")?
            }
            (PolicyKind::Guarded, Some(_)) => {
                bail!("--epsilon only applies to --policy paper or epsilon-greedy")
            }
            (PolicyKind::Greedy, Some(_)) => {
                bail!("--epsilon only applies to --policy paper or epsilon-greedy")
            }
            (PolicyKind::EpsilonGreedy, e) => {
                Policy::epsilon_greedy(e.unwrap_or(Policy::RECOMMENDED_EPSILON))
                    .context("--epsilon")?
            }
            (PolicyKind::Paper, e) => {
                Policy::paper(e.unwrap_or(Policy::PAPER_EPSILON)).context("--epsilon")?
            }
        })
    }
}

/// Runs `trainer evaluate`.
pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let policy = args.policy()?;
    let bytes = svrl_io::read::read_limited(&args.model, 64 << 20, "a model file may have")
        .with_context(|| args.model.display().to_string())?;
    let model = Model::from_bytes(&bytes).with_context(|| format!("{}", args.model.display()))?;
    let (score, world, cap) = match &args.env_cmd {
        Some(cmd) => {
            let timeout = Duration::from_secs_f64(args.env_timeout);
            let mut w = ExternalWorld::spawn(cmd, timeout, None)?;
            let declared = w.declaration().world.clone();
            if declared != model.world() {
                bail!(
                    "{}: the model is of the world `{}`, the simulator declares `{declared}`",
                    args.model.display(),
                    model.world()
                );
            }
            let cap = args
                .trial_cap
                .or(w.declaration().trial_cap)
                .unwrap_or(svrl_trainer::learn::LearnParams::default().trial_cap);
            let s = score(&mut w, &model, policy, args.episodes, args.seed, cap)
                .map_err(|e| w.take_error().map_or_else(|| e.into(), anyhow::Error::new))?;
            w.close()?;
            (s, declared, cap)
        }
        None => {
            let kind = match args.world {
                Some(k) => k,
                None => WorldKind::from_name(model.world()).with_context(|| {
                    format!(
                        "{}: the model is of the world `{}`, which is not built in: run it in its simulator with --env-cmd",
                        args.model.display(),
                        model.world()
                    )
                })?,
            };
            let spec = WorldSpec::default_of(kind);
            let mut w = spec.build()?;
            let cap = args.trial_cap.unwrap_or_else(|| spec.trial_cap());
            (
                score(&mut w, &model, policy, args.episodes, args.seed, cap)?,
                kind.name().to_string(),
                cap,
            )
        }
    };
    let report = Report {
        model: args.model.display().to_string(),
        world: &world,
        policy: policy.name(),
        epsilon: match policy {
            Policy::EpsilonGreedy { epsilon } | Policy::Paper { epsilon } => Some(epsilon),
            _ => None,
        },
        seed: args.seed,
        trial_cap: cap,
        score: &score,
    };
    if args.json {
        let line = serde_json::to_string(&report).context("the JSON summary")?;
        outln!("{line}");
        return Ok(());
    }
    let (r, l) = (&score.total_reward, &score.length);
    outln!(
        "{} episodes of {} in {world} (seed {}, at most {cap} steps), policy {}",
        score.episodes,
        args.model.display(),
        args.seed,
        report.policy
    );
    outln!(
        "return   {:.2} ± {:.2}  (min {}, max {})",
        r.mean,
        r.std,
        r.min,
        r.max
    );
    outln!(
        "length   {:.2} ± {:.2}  (min {}, max {})",
        l.mean,
        l.std,
        l.min,
        l.max
    );
    outln!(
        "success  {:.1} %  (terminated {}, truncated {}, at the cap {})",
        100.0 * score.success_rate,
        score.terminated,
        score.truncated,
        score.capped
    );
    outln!("action_hash {:016x}", score.action_hash);
    Ok(())
}

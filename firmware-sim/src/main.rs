//! `firmware-sim`: runs an svrl model through svrl-core alone, exactly as the
//! firmware does, on the host.
//!
//! ```text
//! firmware-sim replay --model model.bin [--world navigation|mountain-car]
//!     [--episodes 100] [--seed 1]
//!     [--policy epsilon-greedy|greedy|guarded|paper] [--epsilon E] [--radius R] [--hz 50]
//!     [--trace trace.csv] [--trial-cap 3000] [--step 0.1]
//!     [--heading random|north] [--json]
//! firmware-sim replay --model model.bin --observations obs.csv
//!     [--policy epsilon-greedy|greedy|guarded|paper] [--epsilon E] [--radius R] [--seed 1] [--json]
//! ```
//!
//! The default policy is svrl-core's recommended deploy rule,
//! [`Policy::RECOMMENDED`]: ε-greedy with ε = 0.1.
//!
//! The model file is read into one byte buffer and loaded zero-copy with
//! [`svrl_core::Model::from_bytes`], then checked against the world (by
//! default the one the model records; `--world` names it, and a model of
//! another world is refused) with [`svrl_core::control::check_model`], as on
//! the chip.
//!
//! * Closed loop (no `--observations`, [`replay`]): the episodes run through
//!   [`svrl_core::control::replay`] with one `SvrlRng::seed_from_u64(seed)`,
//!   the world with its default constants (`NavWorld::new(NavConfig::default())`,
//!   `MountainCar::default()`) and the default trial cap, so the reported
//!   `action_hash` equals the firmware's bit for bit.
//! * Open loop (`--observations`, [`open_loop`]): the decision values and the
//!   action for each recorded observation.
//!
//! Every failure (unreadable or corrupt model, bad CSV row, invalid
//! observation, bad flag) ends the program with a non-zero exit status and
//! one `error: …` line on stderr: 2 for command-line errors, 1 otherwise.

mod clock;
mod model_file;
mod observations;
mod open_loop;
mod replay;
mod trace;

use std::f32::consts::FRAC_PI_2;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};
use svrl_core::world::StartHeading;
use svrl_core::{NavConfig, Policy};
use svrl_io::stdio;

/// An observation of the navigation world, `(d1, θ1, d2, θ2)`.
pub type Obs = [f32; svrl_core::NavWorld::OBS_DIM];

/// A built-in world (`--world`): its name is the one model files record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WorldName {
    /// The paper's point-robot navigation.
    Navigation,
    /// Mountain Car.
    MountainCar,
}

impl WorldName {
    /// The name in model files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Navigation => svrl_core::model::NAVIGATION,
            Self::MountainCar => svrl_core::mountain_car::MOUNTAIN_CAR,
        }
    }

    /// The built-in world a model file names, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Navigation, Self::MountainCar]
            .into_iter()
            .find(|w| w.name() == name)
    }
}

/// ε of the paper's rule when `--policy paper` is given without `--epsilon`
/// (the paper's, as the firmware replays it).
pub const DEFAULT_EPSILON: f32 = Policy::PAPER_EPSILON;

/// Command line of `firmware-sim`.
#[derive(Debug, Parser)]
#[command(
    name = "firmware-sim",
    version,
    about = "Runs an svrl model through svrl-core alone, in the fixed-step loop, as the firmware would."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Replay a model: closed loop in the navigation world (default), or open
    /// loop over recorded observations (`--observations`).
    ///
    /// Closed loop prints episodes, successes, steps, decision time per step,
    /// deadline misses at `--hz`, support vectors and the action hash; the last
    /// line is the firmware's own report line (`policy=… action_hash=…`), so it
    /// can be compared verbatim with the chip's output.
    ///
    /// Open loop prints a CSV header `row,g0,…,g{n-1},action` and one line per
    /// observation row (row 1 = the first line after the header).
    Replay(ReplayArgs),
}

/// Flags of `firmware-sim replay`.
#[derive(Debug, Args)]
// So that `--episodes -1` is reported as a bad `--episodes` value rather
// than as an unknown flag `-1`.
#[command(allow_negative_numbers = true)]
struct ReplayArgs {
    /// Model file (svrl model format, as written by the trainer).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,

    /// The world to replay in [default: the world the model records]; a
    /// model trained on another world is refused.
    #[arg(long, value_enum)]
    world: Option<WorldName>,

    /// Open loop: CSV of observations with a header naming the columns
    /// `d1,th1,d2,th2` (any order; other columns are ignored, so a
    /// `--trace` file can be fed back).
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = ["episodes", "hz", "trace", "trial_cap", "step", "heading"]
    )]
    observations: Option<PathBuf>,

    /// Episodes to run (closed loop), at least 1.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    episodes: u32,

    /// Seed of the one generator (`SvrlRng::seed_from_u64`) that draws start
    /// states and the policy's random choices.
    #[arg(long, default_value_t = 1)]
    seed: u64,

    /// Action selection: `epsilon-greedy` (the recommended deploy rule:
    /// ε-random, else the largest decision value), `greedy` (the largest
    /// decision value, no randomness), `guarded` (greedy, but never the
    /// action already taken at an observation among the last 16 within
    /// `--radius` of this one; no randomness) or `paper` (ε-random, else
    /// random among the actions with a positive decision value).
    #[arg(long, value_enum, default_value_t = PolicyKind::EpsilonGreedy)]
    policy: PolicyKind,

    #[arg(long, help = format!(
        "ε of `--policy epsilon-greedy` [default: {DEFAULT_EPSILON_GREEDY}] or `--policy \
         paper` [default: {DEFAULT_EPSILON}], in [0, 1]. Rejected with `--policy greedy`, \
         which has no randomness"
    ))]
    epsilon: Option<f32>,

    /// `--policy guarded`: how close (Euclidean, in observation units) a
    /// remembered observation must be to count as this one [default: 0, the
    /// same observation]. Finite and ≥ 0; rejected with other policies.
    #[arg(long)]
    radius: Option<f32>,

    /// Control rate in Hz: a decision longer than 1/hz seconds counts as a
    /// deadline miss. Finite and > 0. Times are measured on this host (with
    /// its scheduling noise), not on the chip.
    #[arg(long, default_value_t = 50.0, value_parser = parse_hz)]
    hz: f64,

    /// Write every step to this CSV file (atomically: temp file + rename).
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,

    /// Steps after which an episode fails [default: the world's: 3000 for
    /// navigation (the SPEC's), 10000 for Mountain Car].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    trial_cap: Option<u32>,

    /// Length of an advance/retreat (default: the SPEC's step).
    #[arg(long, default_value_t = NavConfig::default().step, value_parser = parse_step)]
    step: f32,

    /// Start heading: uniformly random (the SPEC's choice) or always north.
    #[arg(long, value_enum, default_value_t = HeadingKind::Random)]
    heading: HeadingKind,

    /// Print the report as one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// `--policy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PolicyKind {
    /// The recommended deploy rule (the default): with probability
    /// `--epsilon` (default 0.1) a uniformly random action, otherwise the
    /// greedy one.
    EpsilonGreedy,
    /// The largest decision value, ties to the lowest index; deterministic.
    Greedy,
    /// Greedy with a memory of the episode's last 16 observations: never
    /// the action already taken at a remembered observation within
    /// `--radius` (default 0); deterministic, and it cannot loop within
    /// the memory.
    Guarded,
    /// The paper's rule (SPEC §2, §4.4) with ε = `--epsilon` (default 0.3).
    Paper,
}

/// ε of `--policy epsilon-greedy` when `--epsilon` is not given: that of
/// svrl-core's recommended deploy rule, so the default policy is
/// [`Policy::RECOMMENDED`].
const DEFAULT_EPSILON_GREEDY: f32 = Policy::RECOMMENDED_EPSILON;

/// `--heading`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum HeadingKind {
    /// Uniform in (−π, π].
    Random,
    /// Fixed π/2.
    North,
}

fn parse_hz(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be finite and greater than 0, got {v}"))
    }
}

fn parse_step(s: &str) -> Result<f32, String> {
    let v: f32 = s.trim().parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be finite and greater than 0, got {v}"))
    }
}

/// A command-line error found after parsing (exit status 2, like clap's).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct UsageError(String);

impl ReplayArgs {
    /// The checked policy (`Policy::paper` validates ε).
    fn policy(&self) -> Result<Policy, UsageError> {
        if self.radius.is_some() && self.policy != PolicyKind::Guarded {
            return Err(UsageError(
                "--radius only applies to --policy guarded".into(),
            ));
        }
        match (self.policy, self.epsilon) {
            (PolicyKind::Guarded, None) => Policy::guarded(self.radius.unwrap_or(0.0))
                .map_err(|e| UsageError(format!("--radius: {e}"))),
            (PolicyKind::Guarded, Some(_)) => Err(UsageError(
                "--epsilon only applies to --policy paper or epsilon-greedy (guarded has no randomness)"
                    .into(),
            )),
            (PolicyKind::Greedy, None) => Ok(Policy::Greedy),
            (PolicyKind::Greedy, Some(_)) => Err(UsageError(
                "--epsilon only applies to --policy paper or epsilon-greedy (greedy has no randomness)"
                    .into(),
            )),
            (PolicyKind::EpsilonGreedy, eps) => {
                Policy::epsilon_greedy(eps.unwrap_or(DEFAULT_EPSILON_GREEDY))
                    .map_err(|e| UsageError(format!("--epsilon: {e}")))
            }
            (PolicyKind::Paper, eps) => Policy::paper(eps.unwrap_or(DEFAULT_EPSILON))
                .map_err(|e| UsageError(format!("--epsilon: {e}"))),
        }
    }

    /// The world's constants: the SPEC's defaults with the flags applied.
    fn nav_config(&self) -> NavConfig {
        NavConfig {
            trial_cap: self.trial_cap.unwrap_or(NavConfig::default().trial_cap),
            step: self.step,
            start_heading: match self.heading {
                HeadingKind::Random => StartHeading::Random,
                HeadingKind::North => StartHeading::Fixed(FRAC_PI_2),
            },
            ..NavConfig::default()
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Replay(args) => {
            let policy = args.policy()?;
            let mut inputs = vec![("--model", args.model.as_path())];
            if let Some(o) = &args.observations {
                inputs.push(("--observations", o.as_path()));
            }
            if let Some(t) = &args.trace {
                svrl_io::check_distinct(&inputs, &[("--trace", t.as_path())])?;
                svrl_io::output::check(t).context("--trace")?;
            }
            let bytes = model_file::read(&args.model)?;
            let (model, world) = model_file::load(&args.model, &bytes, args.world)?;
            let stdout = &mut std::io::stdout().lock();
            if let Some(obs_path) = &args.observations {
                let opts = open_loop::Options {
                    policy,
                    seed: args.seed,
                    world,
                };
                let out = open_loop::run(&model, obs_path, &opts)?;
                if args.json {
                    open_loop::write_json(stdout, &args.model, &opts, &out)
                        .context("cannot write to stdout")?;
                } else {
                    open_loop::write_csv(stdout, &out).context("cannot write to stdout")?;
                }
            } else {
                let world = world.ok_or_else(|| {
                    anyhow::anyhow!(
                        "{}: the model was trained on world `{}`, which firmware-sim cannot \
                         simulate; replay it open loop with --observations",
                        args.model.display(),
                        model.world()
                    )
                })?;
                let opts = replay::Options {
                    episodes: args.episodes,
                    seed: args.seed,
                    policy,
                    hz: args.hz,
                    world,
                    nav: args.nav_config(),
                    mc_trial_cap: args
                        .trial_cap
                        .unwrap_or(svrl_core::MountainCar::DEFAULT_TRIAL_CAP),
                    trace: args.trace.clone(),
                };
                let report = replay::run(&model, &args.model, bytes.len(), &opts)?;
                if args.json {
                    replay::write_json(stdout, &report).context("cannot write to stdout")?;
                } else {
                    replay::write_text(stdout, &report).context("cannot write to stdout")?;
                }
            }
            Ok(())
        }
    }
}

/// The first paragraph of a clap error on one line, without `error: `
/// (e.g. "the following required arguments were not provided: `--model <FILE>`").
fn clap_error_line(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let paragraph: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .skip_while(|l| l.is_empty())
        .take_while(|l| !l.is_empty())
        .collect();
    let line = paragraph.join(" ");
    match line.strip_prefix("error: ") {
        Some(rest) => rest.to_string(),
        None if line.is_empty() => "invalid command line".to_string(),
        None => line,
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    if e.print().is_err() {
                        return ExitCode::FAILURE;
                    }
                    ExitCode::SUCCESS
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = e.print();
                    ExitCode::from(2)
                }
                _ => {
                    stdio::err(&format!(
                        "error: {} (see `firmware-sim replay --help`)",
                        clap_error_line(&e)
                    ));
                    ExitCode::from(2)
                }
            };
        }
    };
    if let Err(e) = svrl_io::cleanup::install() {
        stdio::err(&format!("error: cannot install the signal handlers: {e}"));
        return ExitCode::FAILURE;
    }
    match run(cli) {
        Ok(()) if stdio::stderr_failed() => ExitCode::FAILURE,
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if stdio::is_broken_pipe(e.as_ref()) => stdio::die_of_broken_pipe(),
        Err(e) if e.is::<UsageError>() => {
            stdio::err(&format!("error: {e} (see `firmware-sim replay --help`)"));
            ExitCode::from(2)
        }
        Err(e) => {
            // The error and its sources on one line, none repeated.
            stdio::err(&format!("error: {}", svrl_io::error_line(e.as_ref())));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn policy_names_are_svrl_cores() {
        for (kind, policy) in [
            (PolicyKind::Greedy, Policy::Greedy),
            (PolicyKind::Paper, Policy::Paper { epsilon: 0.3 }),
            (
                PolicyKind::EpsilonGreedy,
                Policy::EpsilonGreedy { epsilon: 0.1 },
            ),
        ] {
            let value = kind.to_possible_value().expect("listed");
            assert_eq!(value.get_name(), policy.name());
        }
    }

    #[test]
    fn epsilon_rules() {
        let parse = |args: &[&str]| {
            let mut v = vec!["firmware-sim", "replay", "--model", "m.bin"];
            v.extend_from_slice(args);
            match Cli::try_parse_from(v) {
                Ok(Cli {
                    command: Command::Replay(a),
                }) => a,
                Err(e) => panic!("{e}"),
            }
        };
        assert_eq!(parse(&[]).policy().ok(), Some(Policy::RECOMMENDED));
        assert_eq!(
            parse(&[]).policy().ok(),
            Some(Policy::EpsilonGreedy { epsilon: 0.1 })
        );
        assert_eq!(
            parse(&["--epsilon", "0.2"]).policy().ok(),
            Some(Policy::EpsilonGreedy { epsilon: 0.2 })
        );
        assert_eq!(
            parse(&["--policy", "greedy"]).policy().ok(),
            Some(Policy::Greedy)
        );
        assert_eq!(
            parse(&["--policy", "paper"]).policy().ok(),
            Some(Policy::Paper { epsilon: 0.3 })
        );
        assert!(
            parse(&["--policy", "paper", "--epsilon", "1.5"])
                .policy()
                .is_err()
        );
        assert!(parse(&["--epsilon", "1.5"]).policy().is_err());
        assert!(
            parse(&["--policy", "greedy", "--epsilon", "0.1"])
                .policy()
                .is_err()
        );
        let nav = parse(&["--heading", "north", "--step", "0.2", "--trial-cap", "7"]).nav_config();
        assert_eq!(nav.start_heading, StartHeading::Fixed(FRAC_PI_2));
        assert_eq!(nav.step, 0.2);
        assert_eq!(nav.trial_cap, 7);
        assert_eq!(parse(&[]).nav_config(), NavConfig::default());
    }

    #[test]
    fn bad_flags_are_rejected_by_the_parser() {
        for args in [
            &["--episodes", "0"][..],
            &["--hz", "0"],
            &["--hz", "-5"],
            &["--hz", "inf"],
            &["--hz", "NaN"],
            &["--step", "0"],
            &["--trial-cap", "0"],
            &["--policy", "random"],
            &["--observations", "o.csv", "--episodes", "3"],
        ] {
            let mut v = vec!["firmware-sim", "replay", "--model", "m.bin"];
            v.extend_from_slice(args);
            let e = Cli::try_parse_from(v).expect_err("must be rejected");
            assert!(!clap_error_line(&e).is_empty());
        }
    }
}

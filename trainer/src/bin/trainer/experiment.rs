//! `trainer experiment`: the paper's Fig. 5 protocol for the chosen
//! methods, its files written into `--out-dir`, a table of the headline
//! figures printed; `--replot` only redraws the figures.

use std::fmt::Write as _;
use std::path::PathBuf;

use indicatif::ProgressBar;
use svrl_trainer::experiment::{
    self, DEFAULT_DEPLOY_EPISODES, DEFAULT_GREEDY_EPISODES, DEFAULT_RUNS, ExperimentConfig, Method,
    MethodResult, Progress,
};

use std::time::Duration;

use anyhow::Context;
use svrl_trainer::external::ExternalWorld;
use svrl_trainer::task::WorldKind;
use svrl_trainer::world::{Simulator, WorldSource};

use crate::flags::{choice, defaults, help, resolve, simulator_params};
use crate::outputs::Paths;
use crate::svm_q_flags::SvmQFlags;
use crate::terminal;

/// `trainer experiment`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExperimentArgs {
    /// Runs per method; run r learns from scratch with seed `seed + r`.
    #[arg(long, default_value_t = DEFAULT_RUNS)]
    pub runs: u32,
    #[arg(long, help = help("Trials per run (`trials` of the config)", defaults().trials))]
    pub trials: Option<u32>,
    #[arg(long, help = help("Seed of the first run (`seed` of the config)", defaults().seed))]
    pub seed: Option<u64>,
    /// The world [default: navigation, or the config's `world`]; its
    /// parameter defaults apply under the config.
    #[arg(long, value_parser = choice::<WorldKind>(), conflicts_with = "env_cmd")]
    pub world: Option<WorldKind>,
    /// Run in a simulator started as this command (as for `trainer learn
    /// --env-cmd`): one process for each run's learning and one for each
    /// of its evaluations, its declared trial cap and parameter defaults
    /// under the config and flags. The learning baselines learn from the
    /// simulator's rewards.
    #[arg(long, value_name = "\"CMD ARGS\"")]
    pub env_cmd: Option<String>,
    /// Seconds the simulator may take for its declaration and for each
    /// reply.
    #[arg(long, value_name = "SECS", default_value_t = svrl_trainer::external::DEFAULT_TIMEOUT.as_secs_f64(),
          value_parser = crate::learn::parse_timeout, requires = "env_cmd")]
    pub env_timeout: f64,
    /// Method to run; repeat for several (they share one figure).
    #[arg(long = "method", value_parser = choice::<Method>(), default_values_t = [Method::Svm])]
    pub methods: Vec<Method>,
    /// Learning and world parameters (TOML, as for `trainer learn`);
    /// SPEC defaults otherwise.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Directory for curve.csv, summary.json, runs.csv, curve.svg,
    /// curve.png and models/ (created if missing).
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Fresh start states of the greedy evaluation of each final policy.
    #[arg(long, default_value_t = DEFAULT_GREEDY_EPISODES)]
    pub greedy_episodes: u32,
    /// Fresh start states of the deployed evaluation (SPEC §6) of each
    /// final policy, with the deploy rule of `--deploy-epsilon`, seed
    /// `1_000_000 + run seed`.
    #[arg(long, default_value_t = DEFAULT_DEPLOY_EPISODES)]
    pub deploy_episodes: u32,
    /// ε of the deploy rule of the deployed evaluation: above 0 ε-greedy
    /// (`firmware-sim replay --epsilon ε`), 0 greedy (`firmware-sim replay
    /// --policy greedy`). The default is svrl-core's recommended rule, the
    /// one `firmware-sim replay` and the firmware use by default.
    #[arg(long, default_value_t = svrl_core::Policy::RECOMMENDED_EPSILON)]
    pub deploy_epsilon: f32,
    /// Worker threads [default: one per core]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run nothing: redraw curve.svg and curve.png from the curve.csv (and
    /// summary.json) already in --out-dir.
    #[arg(long)]
    pub replot: bool,
    /// The parameters of method `svm-q` (as for `trainer learn`).
    #[command(flatten)]
    pub svm_q: SvmQFlags,
}

/// The experiment's progress on a bar: the method as its message, one
/// step per trial.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn method(&self, method: Method) {
        self.0.set_message(method.name());
    }
    fn trial(&self) {
        self.0.inc(1);
    }
}

/// Runs `trainer experiment`.
pub fn run(args: &ExperimentArgs) -> anyhow::Result<()> {
    let dir = &args.out_dir;
    let file = |name: &str| dir.join(name);
    if args.replot {
        let (csv, json, svg, png) = (
            file("curve.csv"),
            file("summary.json"),
            file("curve.svg"),
            file("curve.png"),
        );
        Paths::new()
            .input("--out-dir", Some(&csv))
            .input("--out-dir", json.exists().then_some(json.as_path()))
            .output("--out-dir", Some(&svg))
            .output("--out-dir", Some(&png))
            .check()?;
        for f in experiment::replot(&args.out_dir)? {
            outln!("wrote {}", f.display());
        }
        return Ok(());
    }
    let apply = |p: &mut svrl_trainer::learn::LearnParams| {
        if let Some(t) = args.trials {
            p.trials = t;
        }
        if let Some(s) = args.seed {
            p.seed = s;
        }
        args.svm_q.apply(p);
    };
    let mut simulator = None;
    let params = match &args.env_cmd {
        None => resolve(args.config.as_deref(), args.world, apply)?,
        Some(cmd) => {
            // The declaration, read once here, gives the parameters; every
            // run starts its own process.
            let timeout = Duration::from_secs_f64(args.env_timeout);
            let w = ExternalWorld::spawn(cmd, timeout, None)?;
            let params = simulator_params(args.config.as_deref(), w.declaration(), &[], apply)
                .with_context(|| format!("simulator `{cmd}`"))?;
            let name = w.declaration().world.clone();
            w.close()?;
            let source = WorldSource::Simulator(Simulator {
                command: cmd.clone(),
                timeout,
            });
            simulator = Some((source, name));
            params
        }
    };
    let mut config = ExperimentConfig::new(
        params,
        args.runs,
        &args.methods,
        args.greedy_episodes,
        args.threads,
    )?
    .with_deploy_episodes(args.deploy_episodes)?
    .with_deploy_epsilon(args.deploy_epsilon)?;
    if let Some((source, name)) = simulator {
        config = config.with_source(source, &name);
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--out-dir: cannot create {}", dir.display()))?;
    let mut files: Vec<PathBuf> = svrl_trainer::experiment::output::FILES.map(file).into();
    let models = file("models");
    if models.is_dir() {
        let p = config.params();
        for m in &args.methods {
            for r in 0..u64::from(config.runs()) {
                let seed = p.seed.wrapping_add(r);
                files.push(models.join(format!("{}-seed{seed}.bin", m.name())));
            }
        }
    }
    files
        .iter()
        .fold(
            Paths::new().input("--config", args.config.as_deref()),
            |paths, f| paths.output("--out-dir", Some(f)),
        )
        .check()?;
    let records = config
        .total_trials()
        .saturating_mul(size_of::<svrl_trainer::trial_record::TrialRecord>() as u64);
    svrl_trainer::budget::check(
        || format!("the records of {} trials in all", config.total_trials()),
        records,
        |_| Some("use fewer --runs or --trials".into()),
    )?;
    let bar = Bar(terminal::experiment(config.total_trials(), args.quiet));
    let out = experiment::run(&config, &args.out_dir, &bar)?;
    bar.0.finish_and_clear();
    terminal::iteration_cap_hits();
    out!("{}", summary_table(&out.methods));
    for f in &out.files {
        outln!("wrote {}", f.display());
    }
    Ok(())
}

/// A plain-text table of the headline numbers (the deployed return: mean
/// / worst run; last, the mean optimum on the deployed start states and the deployed mean steps ÷ it, mean over
/// runs, in brackets of the successful episodes), then the deployed figures
/// of every run.
fn summary_table(methods: &[MethodResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<12} {:>8} {:>11} {:>14} {:>14} {:>12} {:>17} {:>14} {:>19} {:>10} {:>8} {:>17}",
        "method",
        "plateau",
        "converged",
        "SVs",
        "greedy succ.",
        "greedy steps",
        "deployed succ.",
        "deployed steps",
        "deployed return",
        "wall s",
        "optimum",
        "÷ optimal (succ.)"
    );
    for m in methods {
        let m = &m.summary;
        let conv = m
            .convergence_trial
            .map_or("never".into(), |t| t.to_string());
        let svs = match (m.support_vectors_mean, m.support_vectors_std) {
            (Some(mean), Some(sd)) => format!("{mean:.0} ± {sd:.0}"),
            (Some(mean), None) => format!("{mean:.0}"),
            _ => "-".into(),
        };
        let d = &m.deployed;
        let _ = writeln!(
            s,
            "{:<12} {:>8.1} {:>11} {:>14} {:>13.1}% {:>12.1} {:>17} {:>14.1} {:>19} {:>10.1} {:>8} {:>17}",
            m.method.name(),
            m.plateau_steps,
            conv,
            svs,
            100.0 * m.greedy_success_rate,
            m.greedy_mean_steps,
            format!(
                "{:.1}% / {:.1}%",
                100.0 * d.success_rate_mean,
                100.0 * d.success_rate_worst
            ),
            d.mean_steps,
            match (d.mean_return, d.mean_return_worst) {
                (Some(r), Some(w)) => format!("{r:.1} / {w:.1}"),
                _ => "-".into(),
            },
            m.wall_time_s,
            d.optimal_mean_steps
                .map_or("-".into(), |o| format!("{o:.2}")),
            match (d.gap_mean, d.gap_success_mean) {
                (Some(g), Some(gs)) => format!("{g:.2} ({gs:.2})"),
                (Some(g), None) => format!("{g:.2}"),
                _ => "-".into(),
            }
        );
    }
    if let Some(first) = methods.first() {
        let d = &first.summary.deployed;
        let _ = writeln!(
            s,
            "\ndeployed ({}, {} fresh starts per run; succ. = mean / worst run), per run: \
             seed success % / mean steps / mean steps of successes / worst steps \
             / mean steps ÷ the optimum on the same starts (exact shortest paths)",
            d.rule, d.episodes
        );
    }
    for m in methods {
        let runs: Vec<String> = m
            .summary
            .deployed
            .per_run
            .iter()
            .map(|r| {
                format!(
                    "s{} {:.1}/{:.1}/{}/{}/{}",
                    r.seed,
                    100.0 * r.success_rate,
                    r.mean_steps,
                    r.mean_steps_success
                        .map_or("-".into(), |v| format!("{v:.1}")),
                    r.worst_steps,
                    r.optimality.map_or("-".into(), |o| format!("{:.2}", o.gap))
                )
            })
            .collect();
        let _ = writeln!(s, "{:<12} {}", m.summary.method.name(), runs.join("  "));
    }
    s
}

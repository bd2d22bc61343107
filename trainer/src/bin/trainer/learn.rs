//! `trainer learn`: the learning loop of the selected mode (`svm-q` by
//! default, `--method paper` for SPEC §2 exactly) with the given
//! parameters, its model written atomically, a summary printed.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use serde::Serialize;
use svrl_trainer::deploy::fidelity::Fidelity;
use svrl_trainer::external::{self, ExternalWorld};
use svrl_trainer::io::{write_atomic, write_atomic_with};
use svrl_trainer::learn;
use svrl_trainer::learn::{LearnMethod, LearnParams};
use svrl_trainer::trial_record::{TrialRecord, write_curve};

use svrl_trainer::task::WorldKind;

use crate::flags::{MethodFlags, RunFlags, choice, resolve, simulator_params};
use crate::outputs::Paths;
use crate::quantize::{QuantizeFormat, finish_model};
use crate::svm_q_flags::{MethodChoice, SvmQFlags};
use crate::terminal;

/// `trainer learn`.
#[derive(Debug, Clone, clap::Args)]
pub struct LearnArgs {
    /// Where to write the model (atomically: an existing file is replaced
    /// only by a complete new one).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Write one CSV row per trial here.
    #[arg(long, value_name = "FILE")]
    pub curve: Option<PathBuf>,
    /// Write the collected transitions here (SPEC §5 CSV; mode `svm-q`
    /// adds the columns `trial,part`, which `fit` replays by).
    #[arg(long, value_name = "FILE")]
    pub transitions: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Write the model quantized (`i16`), and print its fidelity against the
    /// f32 model.
    #[arg(long, value_name = "FORMAT")]
    pub quantize: Option<QuantizeFormat>,
    /// The world to learn in [default: navigation, or the config's
    /// `world`]; its parameter defaults apply under the config and flags.
    #[arg(long, value_parser = choice::<WorldKind>(), conflicts_with = "env_cmd")]
    pub world: Option<WorldKind>,
    /// Learn in a simulator run as this command (split into words like a
    /// shell, without expansions), over the line protocol of
    /// docs/env-protocol.md, by the paper's method; the model records the
    /// world and names it declares. Its trial cap, if declared, replaces
    /// the default.
    #[arg(long, value_name = "\"CMD ARGS\"")]
    pub env_cmd: Option<String>,
    /// Seconds the simulator may take for its declaration and for each
    /// reply before the run ends with an error.
    #[arg(long, value_name = "SECS", default_value_t = external::DEFAULT_TIMEOUT.as_secs_f64(),
          value_parser = parse_timeout, requires = "env_cmd", allow_negative_numbers = true)]
    pub env_timeout: f64,
    /// Copy the simulator's stderr to this file (by default only its last
    /// line is shown, in an error message).
    #[arg(long, value_name = "FILE", requires = "env_cmd")]
    pub env_log: Option<PathBuf>,
    /// TOML file with any of the parameters below (keys as the flag names
    /// with `_`, e.g. `sigma_value = 0.3`); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The learning mode.
    #[command(flatten)]
    pub mode: MethodChoice,
    /// The run's parameters.
    #[command(flatten)]
    pub run: RunFlags,
    /// The paper mode's parameters.
    #[command(flatten)]
    pub method: MethodFlags,
    /// The `svm-q` mode's parameters.
    #[command(flatten)]
    pub svm_q: SvmQFlags,
}

/// The summary of `trainer learn` (printed, or as JSON with `--json`).
#[derive(Debug, Clone, Serialize)]
struct LearnSummary {
    /// Trials run.
    trials: u32,
    /// Seed.
    seed: u64,
    /// First trial that reached the goal.
    first_success_trial: Option<u32>,
    /// Trials that reached the goal.
    successes: u32,
    /// Mean steps over the last 50 trials (or all, if fewer).
    last50_mean_steps: f64,
    /// Support vectors over all actions.
    support_vectors: usize,
    /// Support vectors per action.
    support_vectors_per_action: Vec<usize>,
    /// Transitions collected.
    transitions: usize,
    /// Model file size in bytes.
    model_bytes: usize,
    /// Where the model was written (a path that is not UTF-8 with
    /// replacement characters, so the JSON can always be written).
    model: String,
    /// Wall time of the whole run in seconds.
    wall_time_s: f64,
    /// With `--quantize`: the quantized model against the f32 one.
    fidelity: Option<Fidelity>,
    /// The world's action names (for the text summary).
    #[serde(skip)]
    action_names: Vec<String>,
    /// SVM fits that stopped at the iteration cap (0 when all converged).
    iteration_cap_hits: u64,
}

/// Runs `trainer learn`.
pub fn run(args: &LearnArgs) -> anyhow::Result<()> {
    Paths::new()
        .input("--config", args.config.as_deref())
        .output("--out", Some(&args.out))
        .output("--curve", args.curve.as_deref())
        .output("--transitions", args.transitions.as_deref())
        .output("--env-log", args.env_log.as_deref())
        .check()?;
    let apply = |p: &mut LearnParams| {
        args.mode.apply(p);
        args.run.apply(p);
        args.method.apply(p);
        args.svm_q.apply(p);
    };
    let mut params = resolve(args.config.as_deref(), args.world, apply)?;
    let mut sim = match &args.env_cmd {
        Some(cmd) => {
            let log = args
                .env_log
                .as_ref()
                .map(|p| {
                    external::process::open_log(p)
                        .with_context(|| format!("--env-log {}", p.display()))
                })
                .transpose()?;
            let w = ExternalWorld::spawn(cmd, Duration::from_secs_f64(args.env_timeout), log)?;
            // The simulator's parameters (and trial cap) under the config
            // file and the flags.
            params = simulator_params(
                args.config.as_deref(),
                w.declaration(),
                &[
                    ("step", args.run.step.is_some()),
                    ("start_heading", args.run.start_heading.is_some()),
                ],
                apply,
            )
            .with_context(|| format!("simulator `{cmd}`"))?;
            Some(w)
        }
        None => None,
    };
    let mode = match &sim {
        Some(w) => LearnMethod::resolve(params.method, &w.declaration().world)?,
        None => params.learn_method()?,
    };
    let records = u64::from(params.trials).saturating_mul(size_of::<TrialRecord>() as u64);
    svrl_trainer::budget::check(
        || format!("the records of --trials {}", params.trials),
        records,
        |left| {
            Some(format!(
                "at most {} trials fit",
                left / size_of::<TrialRecord>() as u64
            ))
        },
    )?;
    let t0 = Instant::now();
    let pb = terminal::trials(params.trials, args.quiet || args.json);
    let tick = |r: &TrialRecord| {
        pb.set_message(format!(
            "steps {:>4} {} data {:>5} SVs {:>5}",
            r.steps,
            if r.success { "goal" } else { "fail" },
            r.transitions,
            r.support_vectors
        ));
        pb.inc(1);
    };
    // The side outputs are written whatever happens to the model, and a
    // failed one does not keep the model from being written.
    let mut side_errors = Vec::new();
    let out = match sim.as_mut() {
        // A simulator's failure is kept in full by the world.
        Some(w) => learn::learn_in(mode, w, &params, tick)
            .map_err(|e| w.take_error().map_or_else(|| e.into(), anyhow::Error::new))?,
        None => learn::learn(mode, &params, tick)?,
    };
    if let Some(path) = &args.transitions {
        let names = &out.task.observation_names;
        if let Err(e) = write_atomic_with(path, |w| out.log.write_csv(w, names)) {
            side_errors.push(format!("--transitions: {e}"));
        }
    }
    pb.finish_and_clear();
    if let Some(w) = sim {
        w.close()?;
    }
    let wall = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.curve
        && let Err(e) = write_atomic_with(path, |w| write_curve(w, &out.records))
    {
        side_errors.push(format!("--curve: {e}"));
    }
    let Some(bytes) = out.model.as_deref() else {
        side_errors.insert(
            0,
            format!(
                "no trial reached the goal in {} trials: no model written ({} left as it was)",
                params.trials,
                args.out.display()
            ),
        );
        bail!("{}", side_errors.join("; "));
    };
    let samples: Vec<_> = out.transitions.iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(
        bytes,
        args.quantize,
        &samples,
        params.seed,
        crate::quantize::RefitArg::Lsq,
    )?;
    write_atomic(&args.out, &bytes)?;
    if !side_errors.is_empty() {
        bail!(
            "the model was written to {}, but {}",
            args.out.display(),
            side_errors.join("; ")
        );
    }
    let mut summary = summarize(
        &out.records,
        params.seed,
        out.support_vectors,
        out.transitions.len(),
        bytes.len(),
        &args.out,
        wall,
    );
    summary.fidelity = fidelity;
    summary.action_names = out.task.action_names;
    summary.iteration_cap_hits = terminal::iteration_cap_hits();
    if args.json {
        terminal::print_json(&summary)
    } else {
        outln!("{}", summary.render());
        Ok(())
    }
}

/// `--env-timeout`: positive seconds.
pub fn parse_timeout(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t > 0.0 && t <= 86_400.0 => Ok(t),
        _ => Err(format!("`{s}` is not a number of seconds in (0, 86400]")),
    }
}

fn summarize(
    records: &[TrialRecord],
    seed: u64,
    svs: Vec<usize>,
    transitions: usize,
    model_bytes: usize,
    model: &Path,
    wall: f64,
) -> LearnSummary {
    let tail = &records[records.len().saturating_sub(50)..];
    let mean = if tail.is_empty() {
        0.0
    } else {
        tail.iter().map(|r| f64::from(r.steps)).sum::<f64>() / tail.len() as f64
    };
    LearnSummary {
        trials: records.len() as u32,
        seed,
        first_success_trial: records.iter().find(|r| r.success).map(|r| r.trial),
        successes: records.iter().filter(|r| r.success).count() as u32,
        last50_mean_steps: mean,
        support_vectors: svs.iter().sum(),
        support_vectors_per_action: svs,
        transitions,
        model_bytes,
        model: model.to_string_lossy().into_owned(),
        wall_time_s: wall,
        fidelity: None,
        action_names: Vec::new(),
        iteration_cap_hits: 0,
    }
}

impl LearnSummary {
    /// The human-readable summary.
    fn render(&self) -> String {
        let first = self
            .first_success_trial
            .map_or("never".to_string(), |t| t.to_string());
        let fidelity = self
            .fidelity
            .map_or(String::new(), |f| format!("\n{}", f.render()));
        format!(
            "trials {} (seed {}), first success at trial {first}, {} successes\n\
             mean steps over {}: {:.1}\n\
             transitions: {}\n\
             support vectors: {} ({})\n\
             model: {} ({} bytes)\n\
             fits stopped at the iteration cap: {}\n\
             wall time: {:.1} s{fidelity}",
            self.trials,
            self.seed,
            self.successes,
            if self.trials > 50 {
                "the last 50 trials".to_string()
            } else {
                format!("all {} trials", self.trials)
            },
            self.last50_mean_steps,
            self.transitions,
            self.support_vectors,
            self.support_vectors_per_action
                .iter()
                .zip(&self.action_names)
                .map(|(n, a)| format!("{a} {n}"))
                .collect::<Vec<_>>()
                .join(", "),
            self.model,
            self.model_bytes,
            self.iteration_cap_hits,
            self.wall_time_s
        )
    }
}

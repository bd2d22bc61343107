//! `trainer learn`: the learning loop of SPEC §2 with the given parameters,
//! its model written atomically, a summary printed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::bail;
use serde::Serialize;
use svrl_core::world::NavAction;
use svrl_trainer::io::{write_atomic, write_atomic_with};
use svrl_trainer::method::{self, transition_csv};
use svrl_trainer::quantize::Fidelity;
use svrl_trainer::trial_record::{TrialRecord, write_curve};

use crate::flags::{MethodFlags, RunFlags, resolve};
use crate::quantize::{QuantizeFormat, finish_model};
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
    /// Write the collected transitions here (SPEC §5 CSV).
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
    /// TOML file with any of the parameters below (keys as the flag names
    /// with `_`, e.g. `sigma_value = 0.3`); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The run's parameters.
    #[command(flatten)]
    pub run: RunFlags,
    /// The method's parameters.
    #[command(flatten)]
    pub method: MethodFlags,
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
    /// Where the model was written.
    model: PathBuf,
    /// Wall time of the whole run in seconds.
    wall_time_s: f64,
    /// With `--quantize`: the quantized model against the f32 one.
    fidelity: Option<Fidelity>,
}

/// Runs `trainer learn`.
pub fn run(args: &LearnArgs) -> anyhow::Result<()> {
    let params = resolve(args.config.as_deref(), |p| {
        args.run.apply(p);
        args.method.apply(p);
    })?;
    let t0 = Instant::now();
    let pb = terminal::trials(params.trials, args.quiet || args.json);
    let out = method::run(&params, |r| {
        pb.set_message(format!(
            "steps {:>4} {} data {:>5} SVs {:>5}",
            r.steps,
            if r.success { "goal" } else { "fail" },
            r.transitions,
            r.support_vectors
        ));
        pb.inc(1);
    })?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.curve {
        write_atomic_with(path, |w| write_curve(w, &out.records))?;
    }
    if let Some(path) = &args.transitions {
        let ts = out.learner.data().transitions();
        write_atomic_with(path, |w| transition_csv::write_csv(w, ts))?;
    }
    let Some(bytes) = out.model_bytes() else {
        bail!(
            "no trial reached the goal in {} trials: no model written ({} left as it was)",
            params.trials,
            args.out.display()
        );
    };
    let samples: Vec<_> = out
        .learner
        .data()
        .transitions()
        .iter()
        .map(|t| t.s)
        .collect();
    let (bytes, fidelity) = finish_model(
        bytes,
        args.quantize,
        &samples,
        params.seed,
        crate::quantize::RefitArg::Lsq,
    )?;
    write_atomic(&args.out, &bytes)?;
    let mut summary = summarize(
        &out.records,
        params.seed,
        out.learner.support_vectors(),
        out.learner.data().len(),
        bytes.len(),
        &args.out,
        wall,
    );
    summary.fidelity = fidelity;
    if args.json {
        terminal::print_json(&summary)
    } else {
        println!("{}", summary.render());
        Ok(())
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
        model: model.to_path_buf(),
        wall_time_s: wall,
        fidelity: None,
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
             mean steps over the last 50 trials: {:.1}\n\
             transitions: {}\n\
             support vectors: {} ({})\n\
             model: {} ({} bytes)\n\
             wall time: {:.1} s{fidelity}",
            self.trials,
            self.seed,
            self.successes,
            self.last50_mean_steps,
            self.transitions,
            self.support_vectors,
            self.support_vectors_per_action
                .iter()
                .zip(NavAction::ALL)
                .map(|(n, a)| format!("{} {n}", a.name()))
                .collect::<Vec<_>>()
                .join(", "),
            self.model.display(),
            self.model_bytes,
            self.wall_time_s
        )
    }
}

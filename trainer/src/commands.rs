//! The `trainer learn`, `trainer fit` and `trainer inspect` commands.
//!
//! Raw flags ([`ParamArgs`]) are kept apart from the resolved parameters:
//! defaults (SPEC) ← `--config learn.toml` ← flags, then validated once into
//! [`ValidParams`] before any work starts.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use svrl_core::model::{HEADER_LEN, Model, ModelError, crc32};

use crate::data::{self, CsvError};
use crate::io::{WriteError, write_atomic, write_atomic_with};
use crate::learn::{self, LearnError};
use crate::params::{HeadingChoice, LearnParams, ParamError, ValidParams};
use crate::quantize::{self, Fidelity, QuantizeError};
use crate::record::{TrialRecord, write_curve};

/// An error of a trainer command.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CommandError {
    /// Bad parameters or config file.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// Learning failed.
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// An output could not be written (existing files are left as they were).
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A transition log could not be read.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A model file could not be read.
    #[error("cannot read model {path}: {source}")]
    ReadModel {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A model file failed a check.
    #[error("invalid model {path}: {source}")]
    BadModel {
        /// The file.
        path: PathBuf,
        /// The failed check.
        #[source]
        source: ModelError,
    },
    /// Nothing to build a model from.
    #[error("{0}")]
    NoModel(String),
    /// Quantizing or comparing a model failed.
    #[error(transparent)]
    Quantize(#[from] QuantizeError),
}

/// Encodings `--quantize` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum QuantizeFormat {
    /// int16 support vectors and coefficients, the float-free kernel.
    I16,
}

/// Fresh starts of the deployment comparison (SPEC §6).
const FIDELITY_EPISODES: u32 = 1000;

/// The model to write: `f32` as learned, or quantized (with its fidelity
/// against `f32` on fresh starts seeded `1_000_000 + seed`; `samples` for
/// the bias refit).
fn finish_model(
    f32_bytes: &[u8],
    quantize: Option<QuantizeFormat>,
    samples: &[[f32; 4]],
    seed: u64,
) -> Result<(Vec<u8>, Option<Fidelity>), CommandError> {
    let Some(QuantizeFormat::I16) = quantize else {
        return Ok((f32_bytes.to_vec(), None));
    };
    let model = Model::from_bytes(f32_bytes).map_err(QuantizeError::from)?;
    let q = quantize::quantize(&model, samples)?
        .to_bytes()
        .map_err(QuantizeError::from)?;
    let nav = svrl_core::NavConfig::default();
    let f = quantize::fidelity(f32_bytes, &q, nav, FIDELITY_EPISODES, 1_000_000 + seed)?;
    Ok((q, Some(f)))
}

/// Parameter flags shared by `learn` and `fit`; each overrides the config file.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ParamArgs {
    /// TOML file with any of the parameters below (keys as the flag names
    /// with `_`, e.g. `sigma_value = 0.3`); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Trials of learning [default: 200].
    #[arg(long, allow_negative_numbers = true)]
    pub trials: Option<u32>,
    /// Seed of the run [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Transitions collected back from the goal, L [default: 300].
    #[arg(long, allow_negative_numbers = true)]
    pub l: Option<usize>,
    /// Value-estimation stages m [default: 30].
    #[arg(long, allow_negative_numbers = true)]
    pub m: Option<usize>,
    /// Duplicate threshold d_th [default: 0.2].
    #[arg(long, allow_negative_numbers = true)]
    pub d_th: Option<f64>,
    /// Exploration probability ε [default: 0.3].
    #[arg(long, allow_negative_numbers = true)]
    pub epsilon: Option<f32>,
    /// Kernel width of value estimation σ_v [default: 0.3].
    #[arg(long, allow_negative_numbers = true)]
    pub sigma_value: Option<f64>,
    /// Kernel width of generalization σ_g [default: 0.5].
    #[arg(long, allow_negative_numbers = true)]
    pub sigma_gen: Option<f64>,
    /// SVM cost C [default: 10].
    #[arg(long, allow_negative_numbers = true)]
    pub c: Option<f64>,
    /// SMO stopping tolerance [default: 0.001].
    #[arg(long, allow_negative_numbers = true)]
    pub svm_eps: Option<f64>,
    /// Advance/retreat length [default: 0.1].
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f32>,
    /// Trial cap in steps [default: 3000].
    #[arg(long, allow_negative_numbers = true)]
    pub trial_cap: Option<u32>,
    /// Start heading [default: random].
    #[arg(long, value_enum)]
    pub start_heading: Option<HeadingChoice>,
}

impl ParamArgs {
    /// Defaults ← config file ← flags, validated.
    pub fn resolve(&self) -> Result<ValidParams, ParamError> {
        let mut p = match &self.config {
            Some(path) => LearnParams::from_toml_file(path)?,
            None => LearnParams::default(),
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = self.$f { p.$f = v; } )* };
        }
        set!(
            trials,
            seed,
            l,
            m,
            d_th,
            epsilon,
            sigma_value,
            sigma_gen,
            c,
            svm_eps,
            step,
            trial_cap,
            start_heading
        );
        p.validate()
    }
}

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
    /// Write the model quantized (`i16`), and print its fidelity.
    #[arg(long, value_name = "FORMAT")]
    pub quantize: Option<QuantizeFormat>,
    /// Learning parameters.
    #[command(flatten)]
    pub params: ParamArgs,
}

/// The summary of `trainer learn` (printed, or as JSON with `--json`).
#[derive(Debug, Clone, Serialize)]
pub struct LearnSummary {
    /// Trials run.
    pub trials: u32,
    /// Seed.
    pub seed: u64,
    /// First trial that reached the goal.
    pub first_success_trial: Option<u32>,
    /// Trials that reached the goal.
    pub successes: u32,
    /// Mean steps over the last 50 trials (or all, if fewer).
    pub last50_mean_steps: f64,
    /// Support vectors over all actions.
    pub support_vectors: usize,
    /// Support vectors per action.
    pub support_vectors_per_action: Vec<usize>,
    /// Transitions collected.
    pub transitions: usize,
    /// Model file size in bytes.
    pub model_bytes: usize,
    /// Where the model was written.
    pub model: PathBuf,
    /// Wall time of the whole run in seconds.
    pub wall_time_s: f64,
    /// With `--quantize`: the quantized model against the f32 one.
    pub fidelity: Option<Fidelity>,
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

fn progress_bar(trials: u32, hidden: bool) -> indicatif::ProgressBar {
    if hidden {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(u64::from(trials));
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] trial {pos}/{len} {msg}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// Runs `trainer learn`.
pub fn learn(args: &LearnArgs) -> Result<LearnSummary, CommandError> {
    let params = args.params.resolve()?;
    let t0 = Instant::now();
    let pb = progress_bar(params.trials, args.quiet || args.json);
    let out = learn::run(&params, |r| {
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
        write_atomic_with(path, |w| data::write_csv(w, ts))?;
    }
    let Some(bytes) = out.model_bytes() else {
        return Err(CommandError::NoModel(format!(
            "no trial reached the goal in {} trials: no model written ({} left as it was)",
            params.trials,
            args.out.display()
        )));
    };
    let samples: Vec<[f32; 4]> = out
        .learner
        .data()
        .transitions()
        .iter()
        .map(|t| t.s)
        .collect();
    let (bytes, fidelity) = finish_model(bytes, args.quantize, &samples, params.seed)?;
    write_atomic(&args.out, &bytes)?;
    let svs = out.learner.gens().iter().map(|g| g.coefs.len()).collect();
    let mut summary = summarize(
        &out.records,
        params.seed,
        svs,
        out.learner.data().len(),
        bytes.len(),
        &args.out,
        wall,
    );
    summary.fidelity = fidelity;
    Ok(summary)
}

impl LearnSummary {
    /// The human-readable summary.
    pub fn render(&self) -> String {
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
                .zip(["advance", "retreat", "left", "right"])
                .map(|(n, a)| format!("{a} {n}"))
                .collect::<Vec<_>>()
                .join(", "),
            self.model.display(),
            self.model_bytes,
            self.wall_time_s
        )
    }
}

/// `trainer fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// Transition log (SPEC §5 CSV), e.g. from `trainer learn --transitions`
    /// or a real robot.
    #[arg(long, value_name = "FILE")]
    pub transitions: PathBuf,
    /// Where to write the model (atomically).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write the model quantized (`i16`), and print its fidelity.
    #[arg(long, value_name = "FORMAT")]
    pub quantize: Option<QuantizeFormat>,
    /// Learning parameters (only those of the method matter here).
    #[command(flatten)]
    pub params: ParamArgs,
}

/// What `trainer fit` did.
#[derive(Debug, Clone, Serialize)]
pub struct FitSummary {
    /// Rows in the log.
    pub rows: usize,
    /// Transitions kept by the collection rule.
    pub transitions: usize,
    /// Retrainings replayed (one per trial of the log that collected a
    /// transition).
    pub retrainings: usize,
    /// Support vectors per action.
    pub support_vectors_per_action: Vec<usize>,
    /// Model file size.
    pub model_bytes: usize,
    /// Where the model was written.
    pub model: PathBuf,
    /// With `--quantize`: the quantized model against the f32 one.
    pub fidelity: Option<Fidelity>,
}

/// Runs `trainer fit`.
pub fn fit(args: &FitArgs) -> Result<FitSummary, CommandError> {
    let params = args.params.resolve()?;
    let rows = data::read_csv(&args.transitions, svrl_core::world::NavAction::ALL.len())?;
    let (learner, retrainings) = learn::fit(&params, &rows)?;
    let Some(bytes) = learner.model_bytes() else {
        return Err(CommandError::NoModel(format!(
            "{} holds no transition: no model written",
            args.transitions.display()
        )));
    };
    let samples: Vec<[f32; 4]> = learner.data().transitions().iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(bytes, args.quantize, &samples, params.seed)?;
    write_atomic(&args.out, &bytes)?;
    Ok(FitSummary {
        rows: rows.len(),
        transitions: learner.data().len(),
        retrainings,
        support_vectors_per_action: learner.gens().iter().map(|g| g.coefs.len()).collect(),
        model_bytes: bytes.len(),
        model: args.out.clone(),
        fidelity,
    })
}

/// `trainer inspect`.
#[derive(Debug, Clone, clap::Args)]
pub struct InspectArgs {
    /// The model file.
    pub model: PathBuf,
    /// Print as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// A flash budget to check the model (and the firmware's code) against,
    /// e.g. `64KiB`.
    #[arg(long, value_name = "SIZE", value_parser = quantize::parse_size)]
    pub flash: Option<u64>,
}

/// What `trainer inspect` reports.
#[derive(Debug, Clone, Serialize)]
pub struct InspectReport {
    /// File size.
    pub bytes: usize,
    /// Format version.
    pub format_version: u16,
    /// CRC-32 of the payload (verified).
    pub crc32: String,
    /// Observation dimension.
    pub dim: usize,
    /// Support vectors per action.
    pub support_vectors_per_action: Vec<usize>,
    /// Bias per action.
    pub bias_per_action: Vec<f32>,
    /// Kernel gamma per action.
    pub gamma_per_action: Vec<f32>,
    /// Bytes per support vector in the file format.
    pub bytes_per_support_vector: usize,
    /// `"f32"` or `"i16"`.
    pub encoding: &'static str,
    /// The world the model was trained on.
    pub world: String,
    /// Observation names (empty if the file has none).
    pub observation_names: Vec<String>,
    /// Action names (empty if the file has none).
    pub action_names: Vec<String>,
    /// How the model was made: method, its parameters, and seed, trials and
    /// transitions (`null` when unknown).
    pub params: serde_json::Value,
    /// What the model costs on the chip.
    pub footprint: quantize::Footprint,
}

/// An f32 as the shortest decimal that reads back to it (0.3, not 0.30000001192092896).
fn short(v: f32) -> serde_json::Value {
    v.to_string()
        .parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(serde_json::Value::Null, serde_json::Value::Number)
}

/// Runs `trainer inspect`: every check of the loader, then the contents.
pub fn inspect(args: &InspectArgs) -> Result<InspectReport, CommandError> {
    let bytes = std::fs::read(&args.model).map_err(|source| CommandError::ReadModel {
        path: args.model.clone(),
        source,
    })?;
    let model = Model::from_bytes(&bytes).map_err(|source| CommandError::BadModel {
        path: args.model.clone(),
        source,
    })?;
    let p = model.provenance();
    let mut params = serde_json::Map::new();
    params.insert("method".into(), p.method().into());
    for (name, value) in p.params() {
        params.insert(name.into(), short(value));
    }
    params.insert("seed".into(), p.seed().into());
    params.insert("trials".into(), p.trials().into());
    params.insert("transitions".into(), p.transitions().into());
    let names = |n: svrl_core::model::Names<'_>| n.iter().map(String::from).collect();
    Ok(InspectReport {
        bytes: bytes.len(),
        format_version: model.version(),
        crc32: format!("{:#010x} (ok)", crc32(&bytes[HEADER_LEN..])),
        dim: model.dim(),
        support_vectors_per_action: model.actions().iter().map(|a| a.n_sv()).collect(),
        bias_per_action: model.actions().iter().map(|a| a.bias()).collect(),
        gamma_per_action: model.actions().iter().map(|a| a.gamma()).collect(),
        bytes_per_support_vector: model.bytes_per_support_vector(),
        encoding: model.encoding().name(),
        world: model.world().to_string(),
        observation_names: names(model.observation_names()),
        action_names: names(model.action_names()),
        params: serde_json::Value::Object(params),
        footprint: quantize::footprint(
            model.encoding(),
            model.total_support_vectors(),
            bytes.len(),
            args.flash,
        ),
    })
}

/// `trainer quantize`.
#[derive(Debug, Clone, clap::Args)]
pub struct QuantizeArgs {
    /// The f32 model file.
    pub model: PathBuf,
    /// Where to write the quantized model (atomically).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print the fidelity as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `trainer quantize`: quantizes (the bias refit on the observations
/// of 100 greedy episodes of the f32 model, seeded `2_000_000 + seed`),
/// writes the model and measures its fidelity on 1000 other fresh starts
/// (seeded `1_000_000 + seed`, SPEC §6), `seed` the model's learning seed
/// (0 if unknown).
pub fn quantize_model(args: &QuantizeArgs) -> Result<Fidelity, CommandError> {
    let bytes = std::fs::read(&args.model).map_err(|source| CommandError::ReadModel {
        path: args.model.clone(),
        source,
    })?;
    let model = Model::from_bytes(&bytes).map_err(|source| CommandError::BadModel {
        path: args.model.clone(),
        source,
    })?;
    let seed = model.provenance().seed().unwrap_or(0);
    let nav = svrl_core::NavConfig::default();
    let samples = quantize::episode_observations(&model, nav, 100, 2_000_000 + seed)?;
    let (q, fidelity) = finish_model(&bytes, Some(QuantizeFormat::I16), &samples, seed)?;
    write_atomic(&args.out, &q)?;
    fidelity.ok_or_else(|| CommandError::NoModel("no fidelity measured".into()))
}

impl InspectReport {
    /// The human-readable report.
    pub fn render(&self) -> String {
        let list = |v: &[String]| {
            if v.is_empty() {
                "(none)".to_string()
            } else {
                v.join(", ")
            }
        };
        let mut s = format!(
            "svrl model, format version {}, {} encoding, {} bytes, CRC-32 {}\n\
             world {}, observation dimension {} ({}), {} actions, {} bytes per support vector\n\
             parameters: {}\n",
            self.format_version,
            self.encoding,
            self.bytes,
            self.crc32,
            self.world,
            self.dim,
            list(&self.observation_names),
            self.support_vectors_per_action.len(),
            self.bytes_per_support_vector,
            self.params
        );
        for (k, ((n, b), g)) in self
            .support_vectors_per_action
            .iter()
            .zip(&self.bias_per_action)
            .zip(&self.gamma_per_action)
            .enumerate()
        {
            let name = self.action_names.get(k).map_or("unnamed", String::as_str);
            s += &format!("  action {k} ({name}): {n} support vectors, bias {b}, gamma {g}\n");
        }
        s += &format!(
            "  total: {} support vectors\n{}",
            self.support_vectors_per_action.iter().sum::<usize>(),
            self.footprint.render()
        );
        s
    }
}

//! `trainer quantize`, and the `--quantize` flag of `learn` and `fit`: an
//! f32 model turned into its int16 encoding, with the fidelity of the
//! result against the f32 model measured on fresh starts.

use std::path::PathBuf;

use anyhow::{Context, bail};
use svrl_core::{Model, NavConfig};
use svrl_trainer::deploy::fidelity::{self, FIDELITY_EPISODES, FIDELITY_SEED_OFFSET, Fidelity};
use svrl_trainer::deploy::quantize::{self, SAMPLE_EPISODES, SAMPLE_SEED_OFFSET};
use svrl_trainer::io::write_atomic;
use svrl_trainer::task::Obs;

use crate::outputs::Paths;
use crate::terminal;

/// Encodings `--quantize` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum QuantizeFormat {
    /// int16 support vectors and coefficients, the float-free kernel.
    I16,
}

/// How `trainer quantize` refits the quantized model (see
/// [`quantize::Refit`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum RefitArg {
    /// No refit: the rounded f32 parameters.
    None,
    /// Each action's bias only.
    Bias,
    /// Coefficients and biases by least squares, then the biases.
    #[default]
    Lsq,
}

impl From<RefitArg> for quantize::Refit {
    fn from(r: RefitArg) -> Self {
        match r {
            RefitArg::None => Self::None,
            RefitArg::Bias => Self::Bias,
            RefitArg::Lsq => Self::LeastSquares,
        }
    }
}

/// The model to write: `f32_bytes` as learned, or quantized (with its
/// fidelity against the f32 model on fresh starts seeded `1_000_000 +
/// seed`; `samples` for the refit).
pub fn finish_model(
    f32_bytes: &[u8],
    format: Option<QuantizeFormat>,
    samples: &[Obs],
    seed: u64,
    refit: RefitArg,
) -> anyhow::Result<(Vec<u8>, Option<Fidelity>)> {
    let Some(QuantizeFormat::I16) = format else {
        return Ok((f32_bytes.to_vec(), None));
    };
    let model = Model::from_bytes(f32_bytes)?;
    let samples = samples
        .iter()
        .map(|s| <[f32; 4]>::try_from(s.as_slice()))
        .collect::<Result<Vec<_>, _>>()
        .ok()
        .filter(|_| model.world() == svrl_core::model::NAVIGATION)
        .context("quantization is implemented for the navigation task only")?;
    let q = quantize::quantize(&model, &samples, refit.into())?.to_bytes()?;
    let f = fidelity::fidelity(
        f32_bytes,
        &q,
        NavConfig::default(),
        FIDELITY_EPISODES,
        FIDELITY_SEED_OFFSET.wrapping_add(seed),
    )?;
    Ok((q, Some(f)))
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
    /// How to refit the quantized model to the f32 decision values.
    #[arg(long, value_enum, default_value_t = RefitArg::Lsq)]
    pub refit: RefitArg,
}

/// Runs `trainer quantize`: quantizes (the refit on the observations
/// of 300 greedy episodes of the f32 model, seeded `2_000_000 + seed`),
/// writes the model and measures its fidelity on 1000 other fresh starts
/// (seeded `1_000_000 + seed`, SPEC §6), `seed` the model's learning seed
/// (0 if unknown).
pub fn run(args: &QuantizeArgs) -> anyhow::Result<()> {
    let path = &args.model;
    Paths::new()
        .input("MODEL", Some(path))
        .output("--out", Some(&args.out))
        .check()?;
    let bytes = crate::outputs::read_model("MODEL", path)?;
    let model =
        Model::from_bytes(&bytes).with_context(|| format!("invalid model {}", path.display()))?;
    if model.world() != svrl_core::model::NAVIGATION {
        bail!(
            "{}: a model of the world `{}`: quantization is implemented for navigation models (their fidelity is measured in that world)",
            path.display(),
            model.world()
        );
    }
    let seed = model.provenance().seed().unwrap_or(0);
    let samples = quantize::episode_observations(
        &model,
        NavConfig::default(),
        SAMPLE_EPISODES,
        SAMPLE_SEED_OFFSET.wrapping_add(seed),
    )?;
    let samples: Vec<Obs> = samples.iter().map(|&s| s.into()).collect();
    let (q, fidelity) = finish_model(
        &bytes,
        Some(QuantizeFormat::I16),
        &samples,
        seed,
        args.refit,
    )?;
    let fidelity = fidelity.context("no fidelity measured")?;
    write_atomic(&args.out, &q)?;
    if args.json {
        terminal::print_json(&fidelity)
    } else {
        outln!("wrote {}\n{}", args.out.display(), fidelity.render());
        Ok(())
    }
}

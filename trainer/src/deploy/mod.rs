//! Deployment: model transforms for the chip. Each takes a model file as
//! `trainer learn` writes it and gives what the firmware runs or what is
//! known of it there; none runs an experiment.
//!
//! * [`quantize`]: an f32 model turned into the int16 encoding of
//!   svrl-core's float-free kernel ([`svrl_core::fixed`]), with the
//!   least-squares refit of its coefficients and biases.
//! * [`fidelity`]: how faithfully the int16 model reproduces the f32 one,
//!   on the f32 model's deployment episodes and on fresh starts.
//! * [`footprint`]: model bytes, instructions per decision on the
//!   Cortex-M4F and the Cortex-M0 (from the firmware's measured costs), and
//!   whether code and model fit a flash budget.
//! * [`export`]: a model as C source (byte array, or CMSIS-DSP SVMs).
//!
//! [`quantize_file`] is `trainer quantize`: the first two in one step.

pub mod export;
pub mod fidelity;
pub mod footprint;
pub mod quantize;

use svrl_core::Model;
use svrl_core::world::NavConfig;

use fidelity::{FIDELITY_EPISODES, FIDELITY_SEED_OFFSET, Fidelity};
use quantize::{QuantizeError, Refit, SAMPLE_EPISODES, SAMPLE_SEED_OFFSET, episode_observations};

/// What `trainer quantize` does to a model file: the int16 model of the
/// f32 navigation model `f32_bytes`, refitted (`refit`) on the
/// observations of [`SAMPLE_EPISODES`] greedy episodes of the f32 model
/// (seeded [`SAMPLE_SEED_OFFSET`] + its learning seed, 0 if unknown), as
/// bytes, and its fidelity ([`fidelity::fidelity`]) on
/// [`FIDELITY_EPISODES`] other fresh starts (seeded
/// [`FIDELITY_SEED_OFFSET`] + that seed).
///
/// # Errors
///
/// A model that does not load, is not of the navigation world, is
/// already quantized or cannot be quantized.
pub fn quantize_file(f32_bytes: &[u8], refit: Refit) -> Result<(Vec<u8>, Fidelity), QuantizeError> {
    let model = Model::from_bytes(f32_bytes)?;
    if model.world() != svrl_core::model::NAVIGATION {
        return Err(QuantizeError::NotNavigation(model.world().to_string()));
    }
    let seed = model.provenance().seed().unwrap_or(0);
    let nav = NavConfig::default();
    let samples = episode_observations(
        &model,
        nav,
        SAMPLE_EPISODES,
        SAMPLE_SEED_OFFSET.wrapping_add(seed),
    )?;
    let q = quantize::quantize(&model, &samples, refit)?.to_bytes()?;
    let f = fidelity::fidelity(
        f32_bytes,
        &q,
        nav,
        FIDELITY_EPISODES,
        FIDELITY_SEED_OFFSET.wrapping_add(seed),
    )?;
    Ok((q, f))
}

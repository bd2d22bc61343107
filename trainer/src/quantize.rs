//! Quantized models: an f32 model turned into the int16 encoding of
//! svrl-core's float-free kernel ([`svrl_core::fixed`]), how faithfully it
//! reproduces the f32 model, and what a model costs on the chips the
//! firmware measures.
//!
//! * [`quantize`] — support vectors into kernel units (`v = round((x −
//!   o_j)·s_j)`, per-dimension offsets `o_j` at the middle of the support
//!   vectors' range and per-dimension scales `s_j = √γ·2^(E_j/2)` with the
//!   largest `E_j` that keeps every support vector and the kernel's reach
//!   inside `i16`), coefficients to `c·2^F` with the largest `F` that fits
//!   `i16`, biases to `b·2^(F+16)`. The coefficients and biases are first
//!   refitted by least squares ([`refit_least_squares`], `nalgebra`) to the
//!   f32 decision values on sample observations, then rounded, then each
//!   action's bias is refitted once more (the mean residual) when that
//!   reduces the squared error ([`Refit`] chooses less).
//! * [`fidelity`] — the fraction of decisions whose action equals the f32
//!   model's, on the observations of the f32 model's deployment episodes,
//!   and both models' deployment results on the same fresh starts.
//! * [`footprint`] — model bytes, instructions per decision on the
//!   Cortex-M4F and the Cortex-M0 (from the firmware's measured costs), and
//!   whether code and model fit a flash budget.

use rand::SeedableRng;
use svrl_core::control::{NoClock, replay};
use svrl_core::fixed;
use svrl_core::model::{
    Encoding, Layout, ModelError, ModelSpec, QuantizedActionSpec, QuantizedSpec,
};
use svrl_core::world::{ConfigError, NavConfig, NavWorld};
use svrl_core::{ControlError, Model, Policy, SvrlRng};

use crate::evaluate::protocol::{EvalError, EvalReport, greedy_eval};

/// Why a model could not be quantized or compared.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum QuantizeError {
    /// The model is already quantized.
    #[error("the model is already quantized (encoding {0})")]
    NotF32(Encoding),
    /// The actions use different kernel widths; the int16 encoding has one.
    #[error("the actions use different kernel gammas ({0} and {1}); an i16 model has one")]
    MixedGamma(f32, f32),
    /// The support vectors span too wide a range for int16 kernel units.
    #[error(
        "the support vectors span {0:.1} kernel units from their centre; int16 kernel units reach {1:.1}"
    )]
    RangeTooWide(f64, f64),
    /// The quantized model could not be encoded.
    #[error("cannot encode the quantized model: {0}")]
    Model(#[from] ModelError),
    /// A deployment evaluation failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The model is not of the navigation world, where fidelity is measured.
    #[error(
        "a model of the world `{0}`: quantization is implemented for navigation models (their fidelity is measured in that world)"
    )]
    NotNavigation(String),
}

impl From<ControlError> for QuantizeError {
    fn from(e: ControlError) -> Self {
        Self::Eval(EvalError::Control(e))
    }
}

impl From<ConfigError> for QuantizeError {
    fn from(e: ConfigError) -> Self {
        Self::Eval(EvalError::World(e))
    }
}

/// How [`quantize`] refits the quantized model to the f32 model's decision
/// values on sample observations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[non_exhaustive]
pub enum Refit {
    /// No refit: the rounded f32 parameters.
    None,
    /// Each action's bias only (closed form: the mean residual).
    Bias,
    /// The coefficients and the bias of each action, least squares with
    /// `nalgebra` ([`refit_least_squares`]), then the bias again after the
    /// coefficients are rounded.
    #[default]
    LeastSquares,
}

/// Fresh starts of the deployment comparison of `trainer quantize` (SPEC §6).
pub const FIDELITY_EPISODES: u32 = 1000;
/// Offset of the fidelity comparison's seed from the model's seed (SPEC §6).
pub const FIDELITY_SEED_OFFSET: u64 = 1_000_000;
/// Greedy episodes whose observations refit the model in `trainer quantize`.
pub const SAMPLE_EPISODES: u32 = 300;
/// Offset of their seed from the model's seed (apart from the comparison's).
pub const SAMPLE_SEED_OFFSET: u64 = 2_000_000;

/// What `trainer quantize` does to a model file: the int16 model of the
/// f32 navigation model `f32_bytes`, refitted (`refit`) on the
/// observations of [`SAMPLE_EPISODES`] greedy episodes of the f32 model
/// (seeded [`SAMPLE_SEED_OFFSET`] + its learning seed, 0 if unknown), as
/// bytes, and its [`fidelity`] on [`FIDELITY_EPISODES`] other fresh starts
/// (seeded [`FIDELITY_SEED_OFFSET`] + that seed).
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
    let q = quantize(&model, &samples, refit)?.to_bytes()?;
    let f = fidelity(
        f32_bytes,
        &q,
        nav,
        FIDELITY_EPISODES,
        FIDELITY_SEED_OFFSET.wrapping_add(seed),
    )?;
    Ok((q, f))
}

/// Distinct sample observations at most used by the least-squares refit.
pub const REFIT_MAX_SAMPLES: usize = 12_000;
/// Ridge weight of the least-squares refit relative to the mean diagonal of
/// `AᵀA` (see [`refit_least_squares`]).
pub const REFIT_RIDGE: f64 = 1e-7;

/// The int16 model of f32 `model`, in owned form (write it with
/// [`ModelSpec::to_bytes`]). `samples` are observations for the refit
/// (e.g. the training data's states or the observations of deployment
/// episodes; none: no refit), `refit` how.
pub fn quantize(
    model: &Model<'_>,
    samples: &[[f32; 4]],
    refit: Refit,
) -> Result<ModelSpec, QuantizeError> {
    if model.encoding() != Encoding::F32 {
        return Err(QuantizeError::NotF32(model.encoding()));
    }
    let mut spec = model.to_spec();
    let dim = spec.dim;
    // One kernel width: that of the actions with support vectors.
    let mut gamma = None;
    for a in spec.actions.iter().filter(|a| !a.coefs.is_empty()) {
        match gamma {
            None => gamma = Some(a.gamma),
            Some(g) if g.to_bits() == a.gamma.to_bits() => {}
            Some(g) => return Err(QuantizeError::MixedGamma(g, a.gamma)),
        }
    }
    let gamma = gamma
        .or_else(|| spec.actions.first().map(|a| a.gamma))
        .unwrap_or(1.0);
    let root_gamma = f64::from(gamma).sqrt();
    // Offsets: the middle of each dimension's support-vector range.
    let mut lo = vec![f32::INFINITY; dim];
    let mut hi = vec![f32::NEG_INFINITY; dim];
    for a in &spec.actions {
        for row in a.support_vectors.chunks_exact(dim) {
            for ((l, h), &v) in lo.iter_mut().zip(hi.iter_mut()).zip(row) {
                *l = l.min(v);
                *h = h.max(v);
            }
        }
    }
    let offsets: Vec<f32> = lo
        .iter()
        .zip(&hi)
        .map(|(&l, &h)| if l <= h { 0.5 * l + 0.5 * h } else { 0.0 })
        .collect();
    // Per dimension, the reach in kernel units from the offset.
    let mut reach = vec![0.0f64; dim];
    for row in spec
        .actions
        .iter()
        .flat_map(|a| a.support_vectors.chunks_exact(dim))
    {
        for ((r, &v), &o) in reach.iter_mut().zip(row).zip(&offsets) {
            *r = r.max(f64::from(v - o).abs() * root_gamma);
        }
    }
    // The largest exponent E_j (half-bits) with (reach_j + √12)·2^(E_j/2)
    // + 1 ≤ 32767: every support vector fits, and an observation clamped at
    // ±32767 is at least √12 kernel units from all of them in that
    // dimension, where the kernel is 0 with or without the clamp.
    let margin = f64::from(fixed::Z_LIMIT).sqrt();
    let room = f64::from(fixed::COORD_LIMIT) - 1.0;
    let mut exponents: Vec<u8> = reach
        .iter()
        .map(|&r| {
            (2.0 * (room / (r + margin)).log2())
                .floor()
                .clamp(0.0, f64::from(fixed::MAX_EXPONENT)) as u8
        })
        .collect();
    let base = exponents
        .iter()
        .copied()
        .min()
        .unwrap_or(fixed::MAX_EXPONENT);
    if base < fixed::MIN_EXPONENT {
        let widest = reach.iter().copied().fold(0.0, f64::max);
        return Err(QuantizeError::RangeTooWide(
            widest,
            room / f64::from(fixed::MIN_EXPONENT / 2).exp2() - margin,
        ));
    }
    for e in &mut exponents {
        *e = (*e).min(base + fixed::MAX_DIM_SHIFT);
    }
    let scales: Vec<f32> = exponents
        .iter()
        .map(|&e| (root_gamma * (f64::from(e) / 2.0).exp2()) as f32)
        .collect();
    let support_vectors: Vec<Vec<i16>> = spec
        .actions
        .iter()
        .map(|a| {
            a.support_vectors
                .chunks_exact(dim)
                .flat_map(|row| {
                    row.iter()
                        .zip(&offsets)
                        .zip(&scales)
                        .map(|((&v, &o), &m)| fixed::quantize_coordinate(v, o, m) as i16)
                })
                .collect()
        })
        .collect();
    let mut quantized = QuantizedSpec {
        gamma,
        coef_frac: 0,
        offsets,
        scales,
        exponents,
        actions: Vec::new(),
    };
    // The parameters to round: the f32 model's, or the least-squares refit.
    let mut params: Vec<(f64, Vec<f64>)> = spec
        .actions
        .iter()
        .map(|a| {
            (
                f64::from(a.bias),
                a.coefs.iter().map(|&c| f64::from(c)).collect(),
            )
        })
        .collect();
    if refit == Refit::LeastSquares && dim == 4 && !samples.is_empty() {
        params = refit_least_squares(model, &quantized, &support_vectors, samples)?;
    }
    // Coefficients: the largest F with max|c|·2^F ≤ 32767.
    let max_coef = params
        .iter()
        .flat_map(|(_, c)| c.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    let coef_frac = if max_coef > 0.0 {
        (32767.0 / max_coef)
            .log2()
            .floor()
            .clamp(0.0, f64::from(fixed::MAX_COEF_FRAC)) as u8
    } else {
        fixed::MAX_COEF_FRAC
    };
    let coef_unit = f64::from(coef_frac).exp2();
    let bias_unit = (f64::from(coef_frac) + f64::from(fixed::K_FRAC)).exp2();
    quantized.coef_frac = coef_frac;
    quantized.actions = params
        .iter()
        .zip(support_vectors)
        .map(|((bias, coefs), sv)| QuantizedActionSpec {
            bias: (bias * bias_unit)
                .round()
                .clamp(-(fixed::MAX_BIAS as f64), fixed::MAX_BIAS as f64) as i64,
            support_vectors: sv,
            coefs: coefs
                .iter()
                .map(|&c| (c * coef_unit).round().clamp(-32767.0, 32767.0) as i16)
                .collect(),
        })
        .collect();
    spec.quantized = Some(quantized);
    if refit != Refit::None {
        refit_biases(model, &mut spec, samples)?;
    }
    // The written model's dequantized values, for `actions`.
    let bytes = spec.to_bytes()?;
    Ok(Model::from_bytes(&bytes)?.to_spec())
}

/// The least-squares refit of each action's coefficients and bias (real
/// units) to the f32 decision values at the distinct `samples` (the first
/// [`REFIT_MAX_SAMPLES`] in order): with `A` the quantized kernel values
/// `K_i(x)` (exactly as the fixed-point kernel computes them, so the fit
/// compensates the rounded positions and the kernel's tables) and a column
/// of ones, `w₀` the f32 model's coefficients and bias and `t` its decision
/// values, `w = w₀ + δ` with `δ` minimising `‖A(w₀ + δ) − t‖² + λ‖δ‖²`:
/// the normal equations `(AᵀA + λI)δ = Aᵀ(t − Aw₀)`, solved by Cholesky
/// (`λ = REFIT_RIDGE · trace(AᵀA)/(n + 1)` makes them positive definite and
/// keeps `δ` small where the samples do not determine it: kernel columns
/// of nearby support vectors are nearly collinear). Deterministic: a fixed
/// sample order and sequential sums.
pub fn refit_least_squares(
    f32_model: &Model<'_>,
    q: &QuantizedSpec,
    support_vectors: &[Vec<i16>],
    samples: &[[f32; 4]],
) -> Result<Vec<(f64, Vec<f64>)>, QuantizeError> {
    let dim = q.offsets.len();
    let base = q.exponents.iter().copied().min().unwrap_or(0);
    let shifts: Vec<u8> = q.exponents.iter().map(|&e| e - base).collect();
    // Distinct samples, in order of first appearance.
    let mut seen = std::collections::HashSet::new();
    let mut xs: Vec<[f32; 4]> = Vec::new();
    for x in samples {
        if xs.len() < REFIT_MAX_SAMPLES && seen.insert(x.map(f32::to_bits)) {
            xs.push(*x);
        }
    }
    let mut us: Vec<[i32; 4]> = Vec::with_capacity(xs.len());
    let mut targets: Vec<Vec<f64>> = Vec::with_capacity(xs.len());
    for x in &xs {
        let Ok(f) = f32_model.decisions(x) else {
            continue;
        };
        let u: [i32; 4] =
            std::array::from_fn(|j| fixed::quantize_coordinate(x[j], q.offsets[j], q.scales[j]));
        us.push(u);
        targets.push(f.as_slice().iter().map(|&v| f64::from(v)).collect());
    }
    let spec = f32_model.to_spec();
    let n_samples = us.len();
    let mut out = Vec::with_capacity(spec.actions.len());
    for (k, (a, sv)) in spec.actions.iter().zip(support_vectors).enumerate() {
        let n = a.coefs.len();
        let w0 = nalgebra::DVector::from_iterator(
            n + 1,
            a.coefs
                .iter()
                .map(|&c| f64::from(c))
                .chain([f64::from(a.bias)]),
        );
        if n_samples == 0 {
            out.push((w0[n], w0.as_slice()[..n].to_vec()));
            continue;
        }
        let mut m = nalgebra::DMatrix::<f64>::zeros(n_samples, n + 1);
        let t = nalgebra::DVector::from_iterator(
            n_samples,
            targets.iter().map(|v| v.get(k).copied().unwrap_or(0.0)),
        );
        for (r, u) in us.iter().enumerate() {
            for (i, v) in sv.chunks_exact(dim).enumerate() {
                m[(r, i)] = f64::from(fixed::kernel_q16(v, u, &shifts, base)) / 65536.0;
            }
            m[(r, n)] = 1.0;
        }
        let residual = &t - &m * &w0;
        let mut normal = m.tr_mul(&m);
        let rhs = m.tr_mul(&residual);
        let ridge = REFIT_RIDGE * normal.trace() / (n + 1) as f64;
        for i in 0..=n {
            normal[(i, i)] += ridge.max(f64::MIN_POSITIVE);
        }
        let w = match normal.cholesky() {
            Some(c) => &w0 + c.solve(&rhs),
            None => w0,
        };
        out.push((w[n], w.as_slice()[..n].to_vec()));
    }
    Ok(out)
}

/// Replaces each quantized bias by the least-squares one over `samples`:
/// `b − mean(f_q − f)`, where `f_q` and `f` are the quantized and the f32
/// decision values (a constant shift of an action's values has exactly one
/// least-squares solution, the mean residual). Kept only when it lowers the
/// sum of squared errors on the samples.
fn refit_biases(
    f32_model: &Model<'_>,
    spec: &mut ModelSpec,
    samples: &[[f32; 4]],
) -> Result<(), QuantizeError> {
    if samples.is_empty() || f32_model.dim() != 4 {
        return Ok(());
    }
    let bytes = spec.to_bytes()?;
    let q_model = Model::from_bytes(&bytes)?;
    let Some(q) = spec.quantized.as_mut() else {
        return Ok(());
    };
    let frac = f64::from(q.coef_frac) + f64::from(fixed::K_FRAC);
    let n_actions = q.actions.len();
    let mut sum = vec![0.0f64; n_actions];
    let mut sq = vec![0.0f64; n_actions];
    let mut count = 0usize;
    for x in samples {
        let (Ok(f), Ok(Some(u))) = (f32_model.decisions(x), q_model.quantize_observation(x)) else {
            continue;
        };
        let Some(fq) = q_model.decisions_fixed(&u) else {
            continue;
        };
        for (k, (&want, &got)) in f.as_slice().iter().zip(fq.iter()).enumerate() {
            let r = got as f64 / frac.exp2() - f64::from(want);
            sum[k] += r;
            sq[k] += r * r;
        }
        count += 1;
    }
    if count == 0 {
        return Ok(());
    }
    for (k, a) in q.actions.iter_mut().enumerate() {
        if a.coefs.is_empty() {
            continue;
        }
        let mean = sum[k] / count as f64;
        // Σ(r − mean)² = Σr² − n·mean²: lower unless the mean is 0.
        let shift = (mean * frac.exp2()).round() as i64;
        let before = sq[k];
        let after = sq[k] - count as f64 * mean * mean;
        if shift != 0 && after < before {
            a.bias = a
                .bias
                .saturating_sub(shift)
                .clamp(-fixed::MAX_BIAS, fixed::MAX_BIAS);
        }
    }
    Ok(())
}

/// The observations of `episodes` greedy episodes of `model` from fresh
/// starts drawn from `SvrlRng::seed_from_u64(seed)` (samples for the bias
/// refit when no training data is at hand).
pub fn episode_observations(
    model: &Model<'_>,
    nav: NavConfig,
    episodes: u32,
    seed: u64,
) -> Result<Vec<[f32; 4]>, QuantizeError> {
    let mut world = NavWorld::new(nav)?;
    let mut rng = SvrlRng::seed_from_u64(seed);
    let mut out = Vec::new();
    replay(
        &mut world,
        Some(model),
        Policy::Greedy,
        &mut rng,
        &mut NoClock,
        episodes,
        nav.trial_cap,
        |_, rec, _| out.push(rec.observation),
    )?;
    Ok(out)
}

/// How faithfully a quantized model reproduces its f32 model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fidelity {
    /// Observations compared (every step of the f32 model's episodes).
    pub observations: u64,
    /// Of those, where the quantized model's greedy action is the f32 model's.
    pub greedy_agreeing: u64,
    /// `greedy_agreeing / observations`.
    pub greedy_agreement: f64,
    /// Distinct observations among them (a greedy episode that loops
    /// repeats a few observations up to the trial cap).
    pub distinct_observations: u64,
    /// Distinct observations where the greedy actions agree.
    pub distinct_greedy_agreeing: u64,
    /// Where the set of actions with a positive value (what the paper's rule
    /// draws from) is the same.
    pub positive_set_agreeing: u64,
    /// `positive_set_agreeing / observations`.
    pub positive_set_agreement: f64,
    /// The f32 model deployed (greedy) on the fresh starts.
    pub f32_deployed: EvalReport,
    /// The quantized model deployed (greedy) on the same fresh starts.
    pub quantized_deployed: EvalReport,
}

/// Compares `quantized` with `f32_model` on `episodes` fresh starts drawn
/// from `SvrlRng::seed_from_u64(seed)` (SPEC §6: 1000 starts, seed
/// `1_000_000 + run seed`), both deployed with the greedy rule (no random
/// draws, so the two models' actions compare one for one).
pub fn fidelity(
    f32_bytes: &[u8],
    quantized_bytes: &[u8],
    nav: NavConfig,
    episodes: u32,
    seed: u64,
) -> Result<Fidelity, QuantizeError> {
    let f = Model::from_bytes(f32_bytes)?;
    let q = Model::from_bytes(quantized_bytes)?;
    let mut world = NavWorld::new(nav)?;
    let mut rng = SvrlRng::seed_from_u64(seed);
    let (mut n, mut greedy, mut positive) = (0u64, 0u64, 0u64);
    let mut seen = std::collections::HashMap::<[u32; 4], bool>::new();
    let mut success_steps = 0u64;
    let report = replay(
        &mut world,
        Some(&f),
        Policy::Greedy,
        &mut rng,
        &mut NoClock,
        episodes,
        nav.trial_cap,
        |_, rec, _| {
            if rec.outcome.goal {
                success_steps += u64::from(rec.step);
            }
            let Ok(dq) = q.decisions(&rec.observation) else {
                return;
            };
            n += 1;
            let (vf, vq) = (rec.decision.values.as_slice(), dq.as_slice());
            let same = svrl_core::policy::argmax(vq) == rec.decision.action;
            greedy += u64::from(same);
            seen.insert(rec.observation.map(f32::to_bits), same);
            positive += u64::from(vf.iter().zip(vq).all(|(a, b)| (*a > 0.0) == (*b > 0.0)));
        },
    )?;
    let ratio = |a: u64| if n == 0 { 0.0 } else { a as f64 / n as f64 };
    Ok(Fidelity {
        observations: n,
        greedy_agreeing: greedy,
        greedy_agreement: ratio(greedy),
        distinct_observations: seen.len() as u64,
        distinct_greedy_agreeing: seen.values().filter(|&&same| same).count() as u64,
        positive_set_agreeing: positive,
        positive_set_agreement: ratio(positive),
        // The navigation task's reward is −1 per step.
        f32_deployed: EvalReport::new(
            &report,
            success_steps,
            -(report.total_steps as f64) / f64::from(report.episodes.max(1)),
        ),
        quantized_deployed: greedy_eval(
            quantized_bytes,
            &crate::world::WorldSpec::Navigation(nav).into(),
            episodes,
            seed,
        )?,
    })
}

impl Fidelity {
    /// Two lines: action agreement, and both deployments.
    pub fn render(&self) -> String {
        let d = |r: &EvalReport| {
            format!(
                "{:.1} % success, {:.1} mean steps",
                100.0 * r.success_rate,
                r.mean_steps
            )
        };
        let distinct = if self.distinct_observations == 0 {
            0.0
        } else {
            self.distinct_greedy_agreeing as f64 / self.distinct_observations as f64
        };
        format!(
            "action agreement with the f32 model: {:.3} % greedy, {:.3} % positive sets ({} observations of {} f32 episodes); {:.3} % greedy over the {} distinct observations\n\
             deployed (greedy, {} fresh starts): f32 {}; i16 {}",
            100.0 * self.greedy_agreement,
            100.0 * self.positive_set_agreement,
            self.observations,
            self.f32_deployed.episodes,
            100.0 * distinct,
            self.distinct_observations,
            self.f32_deployed.episodes,
            d(&self.f32_deployed),
            d(&self.quantized_deployed)
        )
    }
}

/// The decision cost of one firmware path: `fixed + per_sv·n` instructions
/// for `n` support vectors in all, and the code it needs in flash.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PathCost {
    /// The path.
    pub name: &'static str,
    /// Instructions per decision besides the support vectors (worst seen).
    pub fixed: u64,
    /// Instructions per support vector (worst case: no term skipped).
    pub per_sv: f64,
    /// Code bytes (`.text` + `.rodata`) of the deployable image
    /// (`--no-default-features --features policy-only`, with `int16` for
    /// an i16 path).
    pub code_bytes: u64,
}

// Measured by `firmware/measure.sh` (QEMU 7.2, `-icount shift=0,sleep=off`,
// 20 episodes per policy), 2026-12-15, commit 4115534 (firmware/README.md):
// the worst decision, as `fixed + per_sv·n` fitted to the synthetic f32
// models of 1000 and 4000 SVs (Cortex-M4F f32) and to the trained 444- and
// 2325-SV models (int16; each bound is at or above both measurements); the
// f32 Cortex-M0 cost is the 444-SV model's worst decision per SV (1 episode).
// Code: `.text` + `.rodata` of the deployable image for that target and
// encoding (`policy-only`, `--no-default-features`, plus `int16` for i16),
// measured by `.ci/firmware.sh` at commit 570b59d, with the image's check
// of the model's world by name (the f32 Cortex-M0 image by hand, the same
// build for thumbv6m-none-eabi).
// The int16 costs per decision: the same script, 2026-12-15 on branch
// `quant` (per-dimension scales, Q16 argument), the default and the trained
// 200-trial models as quantized by `trainer quantize` (worst decisions
// 21 960 and 106 120 on the Cortex-M4F, 34 687 and 154 687 on the Cortex-M0).
/// Cortex-M4F, f32 model.
pub const M4F_F32: PathCost = PathCost {
    name: "Cortex-M4F f32",
    fixed: 947,
    per_sv: 37.2,
    code_bytes: 8_144,
};
/// Cortex-M0, f32 model (soft float).
pub const M0_F32: PathCost = PathCost {
    name: "Cortex-M0 f32 (soft float)",
    fixed: 0,
    per_sv: 4145.0,
    code_bytes: 10_088,
};
/// Cortex-M4F, i16 model.
pub const M4F_I16: PathCost = PathCost {
    name: "Cortex-M4F i16",
    fixed: 2100,
    per_sv: 44.8,
    code_bytes: 10_824,
};
/// Cortex-M0, i16 model.
pub const M0_I16: PathCost = PathCost {
    name: "Cortex-M0 i16",
    fixed: 6370,
    per_sv: 63.8,
    code_bytes: 13_056,
};

// Shared-basis models (4 actions; costs per distinct support vector):
// measured by `firmware/` under QEMU 7.2 (`-icount shift=0,sleep=off`)
// 2026-12-22 on the seed-6 default model (249 distinct SVs, 20 episodes per
// rule; the f32 Cortex-M0 run 1 episode per rule) and on a model of no
// support vectors (the fixed cost), `fixed + per_sv·n` through both; code:
// the `policy-only` image with `--no-default-features --features
// shared-basis` (plus `int16` for i16).
/// Cortex-M4F, f32 shared-basis model of 4 actions (per distinct support
/// vector).
pub const M4F_F32_SHARED: PathCost = PathCost {
    name: "Cortex-M4F f32, shared basis",
    fixed: 1_400,
    per_sv: 42.1,
    code_bytes: 10_652,
};
/// Cortex-M0, f32 shared-basis model of 4 actions (soft float).
pub const M0_F32_SHARED: PathCost = PathCost {
    name: "Cortex-M0 f32 (soft float), shared basis",
    fixed: 4_750,
    per_sv: 4_833.0,
    code_bytes: 12_592,
};
/// Cortex-M4F, i16 shared-basis model of 4 actions.
pub const M4F_I16_SHARED: PathCost = PathCost {
    name: "Cortex-M4F i16, shared basis",
    fixed: 2_280,
    per_sv: 60.6,
    code_bytes: 15_580,
};
/// Cortex-M0, i16 shared-basis model of 4 actions.
pub const M0_I16_SHARED: PathCost = PathCost {
    name: "Cortex-M0 i16, shared basis",
    fixed: 5_875,
    per_sv: 78.1,
    code_bytes: 17_584,
};

/// What a model costs on the chip.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Footprint {
    /// The model file's size.
    pub model_bytes: usize,
    /// Per firmware path that runs this encoding: the path, instructions per
    /// decision (worst case), code + model bytes in flash.
    pub paths: Vec<(PathCost, u64, u64)>,
    /// The flash budget asked for, and whether each path fits it.
    pub flash_budget: Option<u64>,
}

/// The footprint of a model of `svs` stored support vectors (per action
/// in all; a shared basis's distinct ones, for 4 actions) in `encoding` and
/// `layout`, `model_bytes` long, against an optional flash budget in bytes.
pub fn footprint(
    encoding: Encoding,
    layout: Layout,
    svs: usize,
    model_bytes: usize,
    flash_budget: Option<u64>,
) -> Footprint {
    let costs: &[PathCost] = match (encoding, layout) {
        (Encoding::F32, Layout::PerAction) => &[M4F_F32, M0_F32],
        (Encoding::I16, Layout::PerAction) => &[M4F_I16, M0_I16],
        (Encoding::F32, Layout::SharedBasis) => &[M4F_F32_SHARED, M0_F32_SHARED],
        (Encoding::I16, Layout::SharedBasis) => &[M4F_I16_SHARED, M0_I16_SHARED],
    };
    let total_svs = svs;
    Footprint {
        model_bytes,
        paths: costs
            .iter()
            .map(|c| {
                let instr = c.fixed + (c.per_sv * total_svs as f64).ceil() as u64;
                (*c, instr, c.code_bytes + model_bytes as u64)
            })
            .collect(),
        flash_budget,
    }
}

impl Footprint {
    /// One line per path.
    pub fn render(&self) -> String {
        let mut s = format!("footprint: model {} bytes", self.model_bytes);
        for (c, instr, flash) in &self.paths {
            s += &format!(
                "\n  {}: {} instructions per decision (worst case), {} bytes of flash with the code",
                c.name, instr, flash
            );
            if let Some(b) = self.flash_budget {
                s += if *flash <= b {
                    ", fits"
                } else {
                    ", does not fit"
                };
                s += &format!(" {b} bytes");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use svrl_core::model::ActionSpec;
    use svrl_core::rng::uniform_f32;

    fn f32_model(seed: u64, n: usize) -> Vec<u8> {
        let mut r = SvrlRng::seed_from_u64(seed);
        let actions = (0..4)
            .map(|k| ActionSpec {
                gamma: 2.0,
                bias: 0.1 * k as f32 - 0.15,
                support_vectors: (0..n)
                    .flat_map(|_| {
                        [
                            uniform_f32(&mut r, 0.0, 4.0),
                            uniform_f32(&mut r, -3.1, 3.1),
                            uniform_f32(&mut r, 0.0, 4.0),
                            uniform_f32(&mut r, -3.1, 3.1),
                        ]
                    })
                    .collect(),
                coefs: (0..n).map(|_| uniform_f32(&mut r, -10.0, 10.0)).collect(),
            })
            .collect();
        ModelSpec::new(4, actions).to_bytes().unwrap()
    }

    #[test]
    fn quantized_values_follow_the_f32_model() {
        let bytes = f32_model(3, 60);
        let m = Model::from_bytes(&bytes).unwrap();
        let q = quantize(&m, &[], Refit::None).unwrap();
        let qb = q.to_bytes().unwrap();
        let qm = Model::from_bytes(&qb).unwrap();
        assert_eq!(qm.encoding(), Encoding::I16);
        // ≤ 10 bytes per support vector in 4-D.
        assert_eq!(qm.bytes_per_support_vector(), 10);
        let mut r = SvrlRng::seed_from_u64(9);
        let mut worst = 0.0f32;
        for _ in 0..2000 {
            let x = [
                uniform_f32(&mut r, 0.0, 4.0),
                uniform_f32(&mut r, -3.1, 3.1),
                uniform_f32(&mut r, 0.0, 4.0),
                uniform_f32(&mut r, -3.1, 3.1),
            ];
            let (a, b) = (m.decisions(&x).unwrap(), qm.decisions(&x).unwrap());
            for (u, v) in a.as_slice().iter().zip(b.as_slice()) {
                worst = worst.max((u - v).abs());
            }
        }
        // Coefficients up to 10 over 60 support vectors per action.
        assert!(worst < 0.05, "worst difference {worst}");
        assert!(worst > 0.0);
    }

    #[test]
    fn the_bias_refit_lowers_the_error() {
        let bytes = f32_model(4, 40);
        let m = Model::from_bytes(&bytes).unwrap();
        let mut r = SvrlRng::seed_from_u64(10);
        let samples: Vec<[f32; 4]> = (0..500)
            .map(|_| {
                [
                    uniform_f32(&mut r, 0.0, 4.0),
                    uniform_f32(&mut r, -3.1, 3.1),
                    uniform_f32(&mut r, 0.0, 4.0),
                    uniform_f32(&mut r, -3.1, 3.1),
                ]
            })
            .collect();
        let err = |spec: &ModelSpec| squared_error(&m, spec, &samples);
        let plain = quantize(&m, &[], Refit::None).unwrap();
        let refit = quantize(&m, &samples, Refit::Bias).unwrap();
        // A refit that kept the rounded biases would leave the error as it
        // was: it must move them and lower it.
        let biases = |spec: &ModelSpec| -> Vec<i64> {
            let q = spec.quantized.as_ref().expect("an int16 model");
            q.actions.iter().map(|a| a.bias).collect()
        };
        assert_ne!(biases(&refit), biases(&plain), "no bias moved");
        assert!(
            err(&refit) < err(&plain),
            "{} >= {}",
            err(&refit),
            err(&plain)
        );
    }

    /// The sum over `xs` of the squared differences between the decision
    /// values of `m` and of the quantized `spec`.
    fn squared_error(m: &Model<'_>, spec: &ModelSpec, xs: &[[f32; 4]]) -> f64 {
        let b = spec.to_bytes().unwrap();
        let q = Model::from_bytes(&b).unwrap();
        xs.iter()
            .map(|x| {
                let (a, c) = (m.decisions(x).unwrap(), q.decisions(x).unwrap());
                a.as_slice()
                    .iter()
                    .zip(c.as_slice())
                    .map(|(u, v)| f64::from(u - v).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
    }

    #[test]
    fn the_least_squares_refit_lowers_the_error_and_is_deterministic() {
        let bytes = f32_model(6, 40);
        let m = Model::from_bytes(&bytes).unwrap();
        let draw = |seed: u64, n: usize| -> Vec<[f32; 4]> {
            let mut r = SvrlRng::seed_from_u64(seed);
            (0..n)
                .map(|_| {
                    [
                        uniform_f32(&mut r, 0.0, 4.0),
                        uniform_f32(&mut r, -3.1, 3.1),
                        uniform_f32(&mut r, 0.0, 4.0),
                        uniform_f32(&mut r, -3.1, 3.1),
                    ]
                })
                .collect()
        };
        let (fit_on, held_out) = (draw(11, 3000), draw(12, 3000));
        let err = |spec: &ModelSpec, xs: &[[f32; 4]]| squared_error(&m, spec, xs);
        let plain = quantize(&m, &[], Refit::None).unwrap();
        let bias = quantize(&m, &fit_on, Refit::Bias).unwrap();
        let lsq = quantize(&m, &fit_on, Refit::LeastSquares).unwrap();
        // Lower on the samples; on observations it did not see, not much
        // higher (these random models leave the fit little to gain there).
        let (e0, e1, e2) = (
            err(&plain, &fit_on),
            err(&bias, &fit_on),
            err(&lsq, &fit_on),
        );
        assert!(e2 < 0.95 * e1 && e1 < e0, "{e0} {e1} {e2}");
        let (e1, e2) = (err(&bias, &held_out), err(&lsq, &held_out));
        assert!(e2 < 1.1 * e1, "{e1} {e2}");
        // The coefficients moved; the support vectors did not.
        let (pq, lq) = (plain.quantized.unwrap(), lsq.quantized.clone().unwrap());
        assert_ne!(pq.actions[0].coefs, lq.actions[0].coefs);
        assert_eq!(pq.actions[0].support_vectors, lq.actions[0].support_vectors);
        let again = quantize(&m, &fit_on, Refit::LeastSquares).unwrap();
        assert_eq!(again.to_bytes().unwrap(), lsq.to_bytes().unwrap());
    }

    #[test]
    fn each_dimension_fills_its_range() {
        let bytes = f32_model(7, 30);
        let m = Model::from_bytes(&bytes).unwrap();
        let q = quantize(&m, &[], Refit::None).unwrap().quantized.unwrap();
        // γ = 2; half-ranges about 2 and 3.1: (reach·√2 + √12)·2^(E/2) ≤ 32766.
        for (j, &e) in q.exponents.iter().enumerate() {
            let reach = q
                .actions
                .iter()
                .flat_map(|a| a.support_vectors.iter().skip(j).step_by(4))
                .map(|&v| i32::from(v).abs())
                .max()
                .unwrap();
            let margin = (12f64.sqrt() * (f64::from(e) / 2.0).exp2()) as i32;
            assert!(reach + margin <= 32767, "dimension {j}: {reach} + {margin}");
            // One half-bit more would not fit.
            let wider = f64::from(reach + margin) * 2f64.sqrt();
            assert!(wider > 32_700.0, "dimension {j}: {reach} + {margin}");
            assert_eq!(
                q.scales[j],
                (2f64.sqrt() * (f64::from(e) / 2.0).exp2()) as f32
            );
        }
    }

    #[test]
    fn mixed_gammas_and_quantized_input_are_refused() {
        let bytes = f32_model(5, 3);
        let m = Model::from_bytes(&bytes).unwrap();
        let mut spec = m.to_spec();
        spec.actions[2].gamma = 3.0;
        let b = spec.to_bytes().unwrap();
        let e = quantize(&Model::from_bytes(&b).unwrap(), &[], Refit::None).unwrap_err();
        assert!(matches!(e, QuantizeError::MixedGamma(..)), "{e}");
        let q = quantize(&m, &[], Refit::None).unwrap().to_bytes().unwrap();
        let e = quantize(&Model::from_bytes(&q).unwrap(), &[], Refit::None).unwrap_err();
        assert!(matches!(e, QuantizeError::NotF32(Encoding::I16)), "{e}");
    }

    #[test]
    fn footprints_bound_the_measured_worst_decisions() {
        // (encoding, SVs, worst instructions measured, path index)
        for (enc, n, worst, path) in [
            (Encoding::F32, 444, 17_400, 0),
            (Encoding::F32, 2325, 87_000, 0),
            (Encoding::F32, 4000, 149_000, 0),
            (Encoding::F32, 444, 1_840_125, 1),
            (Encoding::I16, 444, 21_960, 0),
            (Encoding::I16, 2325, 106_120, 0),
            (Encoding::I16, 444, 34_687, 1),
            (Encoding::I16, 2325, 154_687, 1),
        ] {
            let f = footprint(enc, Layout::PerAction, n, 1000, Some(64 << 10));
            let (_, instr, flash) = f.paths[path];
            assert!(instr >= worst, "{enc} {n}: {instr} < {worst}");
            assert!(
                instr <= worst + worst / 50,
                "{enc} {n}: {instr} far above {worst}"
            );
            assert!(flash > 1000);
        }
        let f = footprint(
            Encoding::I16,
            Layout::PerAction,
            2325,
            23_436,
            Some(64 << 10),
        );
        assert!(f.render().contains("fits 65536"));
        let f = footprint(
            Encoding::F32,
            Layout::PerAction,
            4476,
            89_600,
            Some(64 << 10),
        );
        assert!(f.render().contains("does not fit"));
    }

    #[test]
    fn shared_basis_footprints_bound_the_measured_worst_decisions() {
        // (encoding, distinct SVs, worst instructions measured, path index)
        for (enc, n, worst, path) in [
            (Encoding::F32, 0, 1_400, 0),
            (Encoding::F32, 249, 11_880, 0),
            (Encoding::F32, 249, 1_207_937, 1),
            (Encoding::I16, 0, 2_280, 0),
            (Encoding::I16, 249, 17_360, 0),
            (Encoding::I16, 0, 5_875, 1),
            (Encoding::I16, 249, 25_312, 1),
        ] {
            let f = footprint(enc, Layout::SharedBasis, n, 8_416, None);
            let (_, instr, _) = f.paths[path];
            assert!(instr >= worst, "{enc} {n}: {instr} < {worst}");
            assert!(
                instr <= worst + worst / 50,
                "{enc} {n}: {instr} far above {worst}"
            );
        }
        // The shared file of the same model costs less than its per-action one.
        let shared = footprint(Encoding::F32, Layout::SharedBasis, 249, 8_416, None);
        let per = footprint(Encoding::F32, Layout::PerAction, 996, 20_384, None);
        assert!(shared.paths[0].1 * 3 < per.paths[0].1);
    }
}

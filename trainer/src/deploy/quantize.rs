//! Quantized models: an f32 model turned into the int16 encoding of
//! svrl-core's float-free kernel ([`svrl_core::fixed`]).
//!
//! [`quantize`] puts the support vectors into kernel units (`v = round((x −
//! o_j)·s_j)`, per-dimension offsets `o_j` at the middle of the support
//! vectors' range and per-dimension scales `s_j = √γ·2^(E_j/2)` with the
//! largest `E_j` that keeps every support vector and the kernel's reach
//! inside `i16`), the coefficients to `c·2^F` with the largest `F` that fits
//! `i16`, the biases to `b·2^(F+16)`. The coefficients and biases are first
//! refitted by least squares ([`refit_least_squares`], `nalgebra`) to the
//! f32 decision values on sample observations ([`episode_observations`],
//! or the training data's states), then rounded, then each action's bias
//! is refitted once more (the mean residual) when that reduces the squared
//! error ([`Refit`] chooses less).

use rand::SeedableRng;
use svrl_core::control::{NoClock, replay};
use svrl_core::fixed;
use svrl_core::model::{Encoding, ModelError, ModelSpec, QuantizedActionSpec, QuantizedSpec};
use svrl_core::world::{ConfigError, NavConfig, NavWorld};
use svrl_core::{ControlError, Model, Policy, SvrlRng};

use crate::evaluate::protocol::EvalError;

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

/// Greedy episodes whose observations refit the model in `trainer quantize`.
pub const SAMPLE_EPISODES: u32 = 300;
/// Offset of their seed from the model's seed (apart from the comparison's).
pub const SAMPLE_SEED_OFFSET: u64 = 2_000_000;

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
}

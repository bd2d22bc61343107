//! The RBF decision function over a model's borrowed bytes, and the one
//! exponential used for it on every target.
//!
//! `f(x) = Σ_i coef_i · exp(−γ‖x − sv_i‖²) + b`, with `coef_i = α_i y_i`.
//!
//! Support vectors and coefficients are little-endian f32 bytes borrowed from
//! the model file. The sum is taken in a fixed order — support vector `i`
//! goes to lane `i mod LANES`, each lane adds its terms in index order, the
//! lanes are combined by a fixed pairwise tree, then `b` is added — and a
//! term whose kernel value underflows to 0 is skipped, which is exact
//! (the proof is at `add_term`). So every evaluation gives the same bits:
//!
//! * [`decision`]: version-1 data (row-major support vectors, separate
//!   coefficients, any alignment) — the reference;
//! * [`decision_lane_major`]: format-2 data, rows `(sv, coef)` stored lane by
//!   lane; in dimension 4 a Thumb-2 routine on the Cortex-M4F, one lane at a
//!   time on the other Arm targets (a soft-float Cortex-M0 gains most from
//!   skipping), all eight lanes at once on the hosts (vectorised);
//! * [`decision_lane_major_bytes`]: the same data at any alignment;
//! * [`shared_decisions`] and [`shared_decisions_bytes`]: a shared-basis
//!   model's rows, every action in one pass over the support vectors, with
//!   the bits of the per-action paths.

use core::fmt;

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
mod cortex_m4f;
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
use cortex_m4f::svrl_decision_dim4;
mod shared;
#[cfg(target_arch = "x86_64")]
mod x86_64;

pub use shared::{
    LaneSums, decision_from_lanes, shared_decisions, shared_decisions_bytes, shared_lane_sums,
    shared_lane_sums_bytes, shared_lane_sums_portable,
};

/// Number of partial sums in the decision function (fixes the summation order).
pub const LANES: usize = 8;

/// Observations whose components exceed this magnitude are rejected: the
/// task's observations are distances of a few metres and angles within ±π, so
/// such a value is a sensor fault, not a state.
pub const OBSERVATION_LIMIT: f32 = 1.0e6;

/// An observation that cannot be fed to the model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ObservationError {
    /// The observation has the wrong number of components.
    WrongLength {
        /// Components given.
        found: usize,
        /// Components the model expects.
        expected: usize,
    },
    /// A component is NaN or ±∞.
    NotFinite {
        /// Index of the component.
        index: usize,
    },
    /// A component's magnitude exceeds [`OBSERVATION_LIMIT`].
    OutOfRange {
        /// Index of the component.
        index: usize,
        /// Its value.
        value: f32,
    },
}

impl fmt::Display for ObservationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::WrongLength { found, expected } => write!(
                f,
                "invalid observation: {found} components, the model expects {expected}"
            ),
            Self::NotFinite { index } => {
                write!(
                    f,
                    "invalid observation: component {index} is NaN or infinite"
                )
            }
            Self::OutOfRange { index, value } => write!(
                f,
                "invalid observation: component {index} is {value}, beyond ±{OBSERVATION_LIMIT}"
            ),
        }
    }
}

impl core::error::Error for ObservationError {}

/// Checks that `x` has `dim` finite components of sane magnitude.
pub fn validate_observation(x: &[f32], dim: usize) -> Result<(), ObservationError> {
    if x.len() != dim {
        return Err(ObservationError::WrongLength {
            found: x.len(),
            expected: dim,
        });
    }
    for (index, &value) in x.iter().enumerate() {
        if !value.is_finite() {
            return Err(ObservationError::NotFinite { index });
        }
        if !(-OBSERVATION_LIMIT..=OBSERVATION_LIMIT).contains(&value) {
            return Err(ObservationError::OutOfRange { index, value });
        }
    }
    Ok(())
}

/// `exp(x)` for `x ≤ 0`, in plain IEEE f32 arithmetic (no FMA, no table).
///
/// Cody–Waite reduction `x = k·ln2 + r`, `|r| ≤ ln2/2`, then Cephes' degree-6
/// polynomial for `e^r` and an exact scaling by `2^k` through the exponent
/// bits. Maximum relative error ≤ 3·10⁻⁷ over `[−87, 0]` (tested against f64
/// `exp`); below −87 the result is 0 (true value < 2·10⁻³⁸). Positive inputs
/// are clamped to 0 (result 1); the decision function never produces them.
/// Bit-identical on every target because every operation is a correctly
/// rounded IEEE operation in a fixed order.
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    let xc = if x > 0.0 { 0.0 } else { x };
    let xc = if xc < EXP_UNDERFLOW {
        EXP_UNDERFLOW
    } else {
        xc
    };
    let out = exp_neg_in_range(xc);
    if x < EXP_UNDERFLOW { 0.0 } else { out }
}

/// Below this argument [`exp_neg`] returns exactly 0.
pub const EXP_UNDERFLOW: f32 = -87.0;

const LOG2E: f32 = core::f32::consts::LOG2_E;
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
/// 1.5·2^23: adding and subtracting rounds to the nearest integer.
const ROUND: f32 = 12_582_912.0;
/// Cephes' polynomial for `e^r`: `1 + r + r²·P(r)`, `P`'s coefficients from
/// the highest degree down. Cephes writes 5.0000001e-1, which rounds to
/// exactly 0.5 in f32.
const EXP_POLY: [f32; 6] = [
    1.987_569_1e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    1.666_666_5e-1,
    0.5,
];

/// [`exp_neg`] for `x ∈ [−87, 0]` (either zero), without the clamps: the
/// same operations in the same order, so the same bits on that range.
#[inline(always)]
fn exp_neg_in_range(x: f32) -> f32 {
    let [c0, c1, c2, c3, c4, c5] = EXP_POLY;
    let t = x * LOG2E + ROUND;
    let k = t - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = c0;
    p = p * r + c1;
    p = p * r + c2;
    p = p * r + c3;
    p = p * r + c4;
    p = p * r + c5;
    let y = p * (r * r) + r + 1.0;
    // k ∈ [−126, 0]: 2^k is a normal float built from its exponent bits.
    // `t = ROUND + k` lies in [2^23, 2^24), where consecutive floats are 1
    // apart, so `t`'s bits are `ROUND`'s plus k: the biased exponent k + 127
    // comes from an integer subtraction. Same value as `(k as i32) + 127`,
    // but a float-to-int `as` (saturating, NaN → 0) is not vectorised on x86
    // and is a library call on soft-float targets.
    let scale = f32::from_bits(t.to_bits().wrapping_sub(ROUND.to_bits() - 127) << 23);
    y * scale
}

/// One support vector's term `coef · exp(−γ‖x − sv‖²)` added to `lane`,
/// or nothing when the kernel value is exactly 0.
///
/// **Why skipping is exact.** The argument `a = −(γ·d²)` is never NaN and
/// never positive: `d²` is a sum of squares of finite differences (≥ 0, at
/// worst +∞) and the loader guarantees `0 < γ < ∞`. So `exp_neg(a)` is 0
/// exactly when `a < −87` (for `a ≥ −87` it is at least `2^−126·e^−0.35`),
/// and then the term is `coef · 0 = ±0` (`coef` is finite). A lane starts at
/// +0 and is never −0: an IEEE sum is −0 only if both operands are −0 (a
/// cancellation `u + (−u)` gives +0 in round-to-nearest). Adding ±0 to any
/// value other than −0 returns it unchanged, bit for bit. So leaving the
/// term out gives the lane the same bits, and the lanes are combined as
/// before: the decision value's bits do not change.
#[inline(always)]
fn add_term(lane: &mut f32, coef: f32, gamma: f32, d2: f32) {
    let a = -(gamma * d2);
    if a < EXP_UNDERFLOW {
        return;
    }
    *lane += coef * exp_neg_in_range(a);
}

#[inline(always)]
fn f32_le(b: &[u8]) -> f32 {
    match <[u8; 4]>::try_from(b) {
        Ok(a) => f32::from_le_bytes(a),
        Err(_) => 0.0,
    }
}

#[inline(always)]
fn dist2_4(row: &[f32; 4], x: &[f32; 4]) -> f32 {
    let d0 = x[0] - row[0];
    let d1 = x[1] - row[1];
    let d2 = x[2] - row[2];
    let d3 = x[3] - row[3];
    ((d0 * d0 + d1 * d1) + d2 * d2) + d3 * d3
}

/// The fixed pairwise tree that combines the lanes, then the bias.
#[inline(always)]
fn combine(lanes: [f32; LANES], bias: f32) -> f32 {
    let [l0, l1, l2, l3, l4, l5, l6, l7] = lanes;
    (((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7))) + bias
}

/// The decision value `Σ coef_i · exp(−γ‖x − sv_i‖²) + bias`.
///
/// `sv` holds `n·dim` little-endian f32 (`n` support vectors, row-major) and
/// `coef` holds `n` little-endian f32; `x.len()` is the dimension. The model
/// loader guarantees the lengths agree; if they do not, only the common
/// prefix is used (never a panic or an out-of-bounds read).
///
/// This is the reference definition of the f32 decision value; the
/// [lane-major](decision_lane_major) layout gives the same bits faster.
pub fn decision(sv: &[u8], coef: &[u8], gamma: f32, bias: f32, x: &[f32]) -> f32 {
    let dim = x.len();
    if dim == 0 {
        return combine([0.0; LANES], bias);
    }
    let rows = sv.chunks_exact(dim * 4).zip(coef.chunks_exact(4));
    let mut lanes = [0.0f32; LANES];
    if let Ok(x4) = <&[f32; 4]>::try_from(x) {
        for (i, (row, c)) in rows.enumerate() {
            let mut v = [0.0f32; 4];
            for (vj, b) in v.iter_mut().zip(row.chunks_exact(4)) {
                *vj = f32_le(b);
            }
            if let Some(lane) = lanes.get_mut(i % LANES) {
                add_term(lane, f32_le(c), gamma, dist2_4(&v, x4));
            }
        }
    } else {
        for (i, (row, c)) in rows.enumerate() {
            let mut d2 = 0.0f32;
            for (xj, b) in x.iter().zip(row.chunks_exact(4)) {
                let d = xj - f32_le(b);
                d2 += d * d;
            }
            if let Some(lane) = lanes.get_mut(i % LANES) {
                add_term(lane, f32_le(c), gamma, d2);
            }
        }
    }
    combine(lanes, bias)
}

/// Rows of `row_len = dim + 1` values `(sv_0, …, sv_{dim−1}, coef)` that
/// support vector `i` of `n` occupies in the lane-major layout: lane `j`
/// holds support vectors `j, j + 8, j + 16, …` in that order, lane 0 first.
/// Lane `j` has `(n + 7 − j) / 8` rows.
pub fn lane_len(n: usize, lane: usize) -> usize {
    (n + (LANES - 1)).saturating_sub(lane) / LANES
}

/// The position in the lane-major layout of support vector `i` of `n`.
pub fn lane_major_position(n: usize, i: usize) -> usize {
    let lane = i % LANES;
    (0..lane).map(|j| lane_len(n, j)).sum::<usize>() + i / LANES
}

/// The same decision value as [`decision`], bit for bit, from the
/// lane-major interleaved layout of model format 2: `rows` holds `n` rows of
/// `x.len() + 1` f32 `(sv, coef)`, lane 0's rows first (see [`lane_len`]).
///
/// Each lane's partial sum sees its support vectors in the same order as in
/// [`decision`], and the lanes are combined by the same tree, so the result
/// has the same bits; only one partial sum is live at a time, which keeps
/// the loop in registers on a Cortex-M4F.
pub fn decision_lane_major(rows: &[f32], n: usize, gamma: f32, bias: f32, x: &[f32]) -> f32 {
    if let Ok(x4) = <&[f32; 4]>::try_from(x) {
        return decision_lane_major_dim4(rows, n, gamma, bias, x4);
    }
    let mut lanes = [0.0f32; LANES];
    let (q, r) = (n / LANES, n % LANES);
    {
        let row_len = x.len() + 1;
        let mut rest = rows;
        for (j, lane) in lanes.iter_mut().enumerate() {
            let len = (q + usize::from(j < r)) * row_len;
            let (mine, after) = rest.split_at(len.min(rest.len()));
            rest = after;
            let mut acc = 0.0f32;
            for row in mine.chunks_exact(row_len) {
                let Some((c, sv)) = row.split_last() else {
                    continue;
                };
                let mut d2 = 0.0f32;
                for (xj, s) in x.iter().zip(sv) {
                    let d = xj - s;
                    d2 += d * d;
                }
                add_term(&mut acc, *c, gamma, d2);
            }
            *lane = acc;
        }
    }
    combine(lanes, bias)
}

/// [`decision_lane_major`] in dimension 4 (the navigation task): the
/// Thumb-2 routine on a Cortex-M4F, the vectorised loop on the hosts.
#[inline(always)]
pub fn decision_lane_major_dim4(
    rows: &[f32],
    n: usize,
    gamma: f32,
    bias: f32,
    x: &[f32; 4],
) -> f32 {
    let (all, _) = rows.as_chunks::<5>();
    decision_4(all.get(..n).unwrap_or(all), gamma, bias, x)
}

/// One lane of the dimension-4 lane-major path (the navigation task).
#[inline(always)]
fn lane_sum_4(rows: &[[f32; 5]], gamma: f32, x: &[f32; 4]) -> f32 {
    let mut acc = 0.0f32;
    for &[s0, s1, s2, s3, c] in rows {
        add_term(&mut acc, c, gamma, dist2_4(&[s0, s1, s2, s3], x));
    }
    acc
}

/// The dimension-4 lane-major decision value on a Cortex-M4F: the Thumb-2
/// routine `svrl_decision_dim4` (below), which performs exactly the IEEE
/// operations of [`lane_sum_4`] and [`combine`] in the same order (the
/// non-fused `vmla`/`vmls` round the product, then the sum, like the
/// separate Rust operations; the lanes are combined by the same tree), so it
/// gives the same bits. The host runs the portable code, and the firmware
/// compares the two on the chip ([`decision_lane_major_portable`]).
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[inline(always)]
fn decision_4(rows: &[[f32; 5]], gamma: f32, bias: f32, x: &[f32; 4]) -> f32 {
    // Safety: the routine reads `rows.len()` rows of five f32 from
    // `rows.as_ptr()` (aligned, in bounds) and four f32 from `x`, writes no
    // memory but its own stack frame, and follows the AAPCS (it saves and
    // restores r4–r6 and s16–s31).
    unsafe { svrl_decision_dim4(rows.as_ptr(), rows.len(), x, gamma, bias) }
}

/// The dimension-4 lane-major decision value on other 32-bit Arm cores (the
/// Cortex-M0: soft float, where skipping an underflowing term saves a whole
/// software `exp`): one lane at a time.
#[cfg(all(target_arch = "arm", not(target_abi = "eabihf")))]
#[inline(always)]
fn decision_4(rows: &[[f32; 5]], gamma: f32, bias: f32, x: &[f32; 4]) -> f32 {
    decision_4_portable(rows, gamma, bias, x)
}

/// The dimension-4 lane-major decision value on other targets (the hosts):
/// all eight lanes at once, block by block (block `b` is row `b` of every
/// lane), with the branch-free [`exp_neg`], so that the compiler can keep the
/// lanes in vector registers. Each lane sees its terms in the same order,
/// and a term whose kernel value underflows adds `coef · 0 = ±0`, which
/// leaves the lane's bits unchanged (see [`add_term`]): the same bits as the
/// skipping evaluation.
#[cfg(not(target_arch = "arm"))]
#[inline(always)]
fn decision_4(rows: &[[f32; 5]], gamma: f32, bias: f32, x: &[f32; 4]) -> f32 {
    const ZERO_ROW: [f32; 5] = [0.0; 5];
    let (q, r) = (rows.len() / LANES, rows.len() % LANES);
    let mut starts = [0usize; LANES];
    let mut at = 0;
    for (j, s) in starts.iter_mut().enumerate() {
        *s = at;
        at += q + usize::from(j < r);
    }
    let row = |i: usize| rows.get(i).unwrap_or(&ZERO_ROW);
    let mut lanes = [0.0f32; LANES];
    for b in 0..q {
        let mut d2 = [0.0f32; LANES];
        let mut c = [0.0f32; LANES];
        for ((d, cc), &s) in d2.iter_mut().zip(c.iter_mut()).zip(&starts) {
            let &[s0, s1, s2, s3, coef] = row(s + b);
            *d = dist2_4(&[s0, s1, s2, s3], x);
            *cc = coef;
        }
        for ((lane, d), cc) in lanes.iter_mut().zip(d2).zip(c) {
            *lane += cc * exp_neg(-(gamma * d));
        }
    }
    for (lane, &s) in lanes.iter_mut().zip(&starts).take(r) {
        let &[s0, s1, s2, s3, coef] = row(s + q);
        add_term(lane, coef, gamma, dist2_4(&[s0, s1, s2, s3], x));
    }
    combine(lanes, bias)
}

#[inline(always)]
fn decision_4_portable(rows: &[[f32; 5]], gamma: f32, bias: f32, x: &[f32; 4]) -> f32 {
    let (q, r) = (rows.len() / LANES, rows.len() % LANES);
    let mut lanes = [0.0f32; LANES];
    let mut rest = rows;
    for (j, lane) in lanes.iter_mut().enumerate() {
        let len = q + usize::from(j < r);
        let (mine, after) = rest.split_at(len.min(rest.len()));
        rest = after;
        *lane = lane_sum_4(mine, gamma, x);
    }
    combine(lanes, bias)
}

/// [`decision_lane_major`] in dimension 4 with the portable code only (no
/// target-specific routine): the reference the firmware checks its
/// Cortex-M4F routine against, on the chip.
pub fn decision_lane_major_portable(rows: &[f32], gamma: f32, bias: f32, x: &[f32; 4]) -> f32 {
    let (rows, _) = rows.as_chunks::<5>();
    decision_4_portable(rows, gamma, bias, x)
}

/// [`decision_lane_major`] over little-endian bytes at any alignment (a
/// model file that does not sit at a 4-byte boundary in memory).
pub fn decision_lane_major_bytes(rows: &[u8], n: usize, gamma: f32, bias: f32, x: &[f32]) -> f32 {
    let mut lanes = [0.0f32; LANES];
    let row_bytes = (x.len() + 1) * 4;
    let mut rest = rows;
    for (j, lane) in lanes.iter_mut().enumerate() {
        let (mine, after) = rest.split_at(lane_len(n, j).saturating_mul(row_bytes).min(rest.len()));
        rest = after;
        let mut acc = 0.0f32;
        for row in mine.chunks_exact(row_bytes) {
            let Some((sv, c)) = row.split_last_chunk::<4>() else {
                continue;
            };
            let mut d2 = 0.0f32;
            for (xj, s) in x.iter().zip(sv.chunks_exact(4)) {
                let d = xj - f32_le(s);
                d2 += d * d;
            }
            add_term(&mut acc, f32::from_le_bytes(*c), gamma, d2);
        }
        *lane = acc;
    }
    combine(lanes, bias)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_error_is_bounded() {
        let mut worst = 0.0f64;
        let n = 2_000_000;
        for i in 0..=n {
            let x = -87.0f32 * (i as f32 / n as f32);
            let got = f64::from(exp_neg(x));
            let want = f64::from(x).exp();
            let rel = ((got - want) / want).abs();
            worst = worst.max(rel);
        }
        assert!(worst <= 3.0e-7, "worst relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-100.0), 0.0);
        assert_eq!(exp_neg(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp_neg(5.0), 1.0);
    }

    /// `exp_neg` as first written, with the exponent from a float-to-int
    /// cast; the shipped version takes it from `t`'s bits (faster, same bits).
    fn exp_neg_with_cast(x: f32) -> f32 {
        const LOG2E: f32 = core::f32::consts::LOG2_E;
        const ROUND: f32 = 12_582_912.0;
        let xc = if x > 0.0 { 0.0 } else { x };
        let xc = if xc < -87.0 { -87.0 } else { xc };
        let k = (xc * LOG2E + ROUND) - ROUND;
        let r = (xc - k * 0.693_359_4) - k * -2.121_944_4e-4;
        let mut p = 1.987_569_1e-4_f32;
        p = p * r + 1.398_199_9e-3;
        p = p * r + 8.333_452e-3;
        p = p * r + 4.166_579_6e-2;
        p = p * r + 1.666_666_5e-1;
        p = p * r + 0.5;
        let y = p * (r * r) + r + 1.0;
        let scale = f32::from_bits((((k as i32) + 127) as u32) << 23);
        let out = y * scale;
        if x < -87.0 { 0.0 } else { out }
    }

    #[test]
    fn exp_neg_equals_the_cast_version_bit_for_bit() {
        // Every 61st bit pattern (all signs, NaNs and infinities included;
        // 18 million of them in the decision function's range [−87, 0]); a
        // one-off run over all 2^32 inputs found no difference either
        // (docs/benchmarks.md).
        for bits in (0..=u32::MAX).step_by(61) {
            let x = f32::from_bits(bits);
            assert_eq!(
                exp_neg(x).to_bits(),
                exp_neg_with_cast(x).to_bits(),
                "x = {x:e} ({bits:#x})"
            );
        }
    }

    /// The decision function exactly as it was written before the exact
    /// skip and the lane-major layout (blocks of eight, every term added):
    /// the reference every faster path must reproduce bit for bit.
    fn decision_every_term(sv: &[u8], coef: &[u8], gamma: f32, bias: f32, x: &[f32]) -> f32 {
        let dim = x.len();
        let mut lanes = [0.0f32; LANES];
        for (i, (row, c)) in sv
            .chunks_exact(dim * 4)
            .zip(coef.chunks_exact(4))
            .enumerate()
        {
            let mut d2 = 0.0f32;
            for (xj, b) in x.iter().zip(row.chunks_exact(4)) {
                let d = xj - f32_le(b);
                d2 += d * d;
            }
            lanes[i % LANES] += f32_le(c) * exp_neg(-(gamma * d2));
        }
        combine(lanes, bias)
    }

    /// A random model of `n` support vectors in dimension `dim`, the SVs
    /// spread over `spread` (so many kernel values underflow when it is large).
    fn random_rows(seed: u64, n: usize, dim: usize, spread: f32) -> (Vec<f32>, Vec<f32>) {
        use crate::rng::uniform_f32;
        use rand::SeedableRng;
        let mut r = crate::SvrlRng::seed_from_u64(seed);
        let sv = (0..n * dim)
            .map(|_| uniform_f32(&mut r, -spread, spread))
            .collect();
        let coef = (0..n).map(|_| uniform_f32(&mut r, -10.0, 10.0)).collect();
        (sv, coef)
    }

    fn le(v: &[f32]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    fn lane_major(sv: &[f32], coef: &[f32], dim: usize) -> Vec<f32> {
        let n = coef.len();
        let mut out = vec![0.0f32; n * (dim + 1)];
        for i in 0..n {
            let p = lane_major_position(n, i) * (dim + 1);
            out[p..p + dim].copy_from_slice(&sv[i * dim..(i + 1) * dim]);
            out[p + dim] = coef[i];
        }
        out
    }

    #[test]
    fn every_path_gives_the_reference_bits() {
        let mut checked = 0;
        let mut skipped_some = false;
        for (case, (n, dim, spread)) in [
            (0, 4, 1.0),
            (1, 4, 1.0),
            (7, 4, 2.0),
            (21, 4, 3.0),
            (64, 4, 8.0),
            (333, 4, 6.0),
            (19, 3, 5.0),
            (40, 1, 9.0),
            (17, 16, 2.0),
        ]
        .into_iter()
        .enumerate()
        {
            let (sv, coef) = random_rows(case as u64, n, dim, spread);
            let (svb, coefb) = (le(&sv), le(&coef));
            let lm = lane_major(&sv, &coef, dim);
            let lmb = le(&lm);
            // The same bytes one byte off a 4-byte boundary.
            let mut shifted = vec![0u8; lmb.len() + 1];
            shifted[1..].copy_from_slice(&lmb);
            let (sx, _) = random_rows(1000 + case as u64, 64, dim, spread);
            for (o, x) in sx.chunks_exact(dim).enumerate() {
                let gamma = [0.5f32, 2.0, 5.5][o % 3];
                let bias = 0.25 * o as f32 - 3.0;
                let want = decision_every_term(&svb, &coefb, gamma, bias, x).to_bits();
                assert_eq!(decision(&svb, &coefb, gamma, bias, x).to_bits(), want);
                assert_eq!(decision_lane_major(&lm, n, gamma, bias, x).to_bits(), want);
                if let Ok(x4) = <&[f32; 4]>::try_from(x) {
                    // The lane-at-a-time code of the Arm targets, too.
                    assert_eq!(
                        decision_lane_major_portable(&lm, gamma, bias, x4).to_bits(),
                        want
                    );
                }
                assert_eq!(
                    decision_lane_major_bytes(&shifted[1..], n, gamma, bias, x).to_bits(),
                    want
                );
                skipped_some |= sv.chunks_exact(dim).any(|s| {
                    -(gamma * s.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f32>())
                        < EXP_UNDERFLOW
                });
                checked += 1;
            }
        }
        assert_eq!(checked, 9 * 64);
        assert!(skipped_some, "no case reaches the exact skip");
    }

    #[test]
    fn skipping_keeps_the_bits_at_the_edges() {
        // Kernel arguments around the underflow limit, terms that cancel to
        // +0, and a lane whose only terms are skipped.
        let x = [0.0f32; 4];
        for gamma in [1.0f32, 87.0, 87.000_01, 86.999_99] {
            let sv: Vec<f32> = vec![1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0];
            let coef = vec![3.5f32, -3.5, 1.0e-30];
            let (svb, coefb) = (le(&sv), le(&coef));
            let lm = lane_major(&sv, &coef, 4);
            for bias in [0.0f32, -0.0, 1.0] {
                let want = decision_every_term(&svb, &coefb, gamma, bias, &x).to_bits();
                assert_eq!(decision(&svb, &coefb, gamma, bias, &x).to_bits(), want);
                assert_eq!(decision_lane_major(&lm, 3, gamma, bias, &x).to_bits(), want);
            }
        }
    }

    #[test]
    fn lane_layout_is_a_permutation() {
        for n in 0..40 {
            let total: usize = (0..LANES).map(|j| lane_len(n, j)).sum();
            assert_eq!(total, n);
            let mut seen = vec![false; n];
            for i in 0..n {
                let p = lane_major_position(n, i);
                assert!(!seen[p]);
                seen[p] = true;
            }
        }
    }

    #[test]
    fn observation_validation() {
        assert!(validate_observation(&[0.0; 4], 4).is_ok());
        assert_eq!(
            validate_observation(&[0.0; 3], 4),
            Err(ObservationError::WrongLength {
                found: 3,
                expected: 4
            })
        );
        assert_eq!(
            validate_observation(&[0.0, f32::NAN, 0.0, 0.0], 4),
            Err(ObservationError::NotFinite { index: 1 })
        );
        assert_eq!(
            validate_observation(&[0.0, 0.0, f32::INFINITY, 0.0], 4),
            Err(ObservationError::NotFinite { index: 2 })
        );
        assert!(matches!(
            validate_observation(&[0.0, 0.0, 0.0, -2.0e6], 4),
            Err(ObservationError::OutOfRange { index: 3, .. })
        ));
    }
}

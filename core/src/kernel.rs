//! The RBF decision function over a model's borrowed bytes, and the one
//! exponential used for it on every target.
//!
//! `f(x) = Σ_i coef_i · exp(−γ‖x − sv_i‖²) + b`, with `coef_i = α_i y_i`.
//!
//! Support vectors and coefficients are little-endian f32 bytes borrowed from
//! the model file (no alignment needed). The sum is taken in a fixed order —
//! support vector `i` goes to lane `i mod LANES`, the lanes are combined by a
//! fixed pairwise tree, then `b` is added — so the result is the same bits on
//! a Cortex-M0 and on a laptop whose compiler vectorises the lanes.

use core::fmt;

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
/// Branch-free, so the compiler can vectorise it, and bit-identical on every
/// target because every operation is a correctly rounded IEEE operation in a
/// fixed order.
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    const LOG2E: f32 = core::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5·2^23: adding and subtracting rounds to the nearest integer.
    const ROUND: f32 = 12_582_912.0;
    let xc = if x > 0.0 { 0.0 } else { x };
    let xc = if xc < -87.0 { -87.0 } else { xc };
    let t = xc * LOG2E + ROUND;
    let k = t - ROUND;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.987_569_1e-4_f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_5e-1;
    // Cephes writes 5.0000001e-1, which rounds to exactly 0.5 in f32.
    p = p * r + 0.5;
    let y = p * (r * r) + r + 1.0;
    // k ∈ [−126, 0]: 2^k is a normal float built from its exponent bits.
    // `t = ROUND + k` lies in [2^23, 2^24), where consecutive floats are 1
    // apart, so `t`'s bits are `ROUND`'s plus k: the biased exponent k + 127
    // comes from an integer subtraction. Same value as `(k as i32) + 127`,
    // but a float-to-int `as` (saturating, NaN → 0) is not vectorised on x86
    // (one scalar convert-and-fix-up per lane, ~40 % of the loop) and is a
    // library call on soft-float targets. For a NaN `x` the result is NaN
    // either way.
    let scale = f32::from_bits(t.to_bits().wrapping_sub(ROUND.to_bits() - 127) << 23);
    let out = y * scale;
    if x < -87.0 { 0.0 } else { out }
}

#[inline(always)]
fn f32_at(b: &[u8; 4]) -> f32 {
    f32::from_le_bytes(*b)
}

/// The decision value `Σ coef_i · exp(−γ‖x − sv_i‖²) + bias`.
///
/// `sv` holds `n·dim` little-endian f32 (`n` support vectors, row-major) and
/// `coef` holds `n` little-endian f32; `x.len()` is the dimension. The model
/// loader guarantees the lengths agree; if they do not, only the common
/// prefix is used (never a panic or an out-of-bounds read).
pub fn decision(sv: &[u8], coef: &[u8], gamma: f32, bias: f32, x: &[f32]) -> f32 {
    let mut lanes = [0.0f32; LANES];
    if let Ok(x4) = <&[f32; 4]>::try_from(x) {
        accumulate_dim4(sv, coef, gamma, x4, &mut lanes);
    } else {
        accumulate_generic(sv, coef, gamma, x, &mut lanes);
    }
    let [l0, l1, l2, l3, l4, l5, l6, l7] = lanes;
    (((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7))) + bias
}

/// The dimension-4 path (the navigation task): blocks of `LANES` support
/// vectors, one per lane, laid out so the compiler can vectorise across lanes.
#[inline]
fn accumulate_dim4(sv: &[u8], coef: &[u8], gamma: f32, x: &[f32; 4], lanes: &mut [f32; LANES]) {
    const ROW: usize = 16;
    let mut sv_blocks = sv.chunks_exact(ROW * LANES);
    let mut coef_blocks = coef.chunks_exact(4 * LANES);
    for (sb, cb) in (&mut sv_blocks).zip(&mut coef_blocks) {
        let mut d2 = [0.0f32; LANES];
        let mut c = [0.0f32; LANES];
        for ((d, cc), (row, cbytes)) in d2
            .iter_mut()
            .zip(c.iter_mut())
            .zip(sb.chunks_exact(ROW).zip(cb.chunks_exact(4)))
        {
            *d = dist2_4(row, x);
            *cc = coef_of(cbytes);
        }
        for ((lane, d), cc) in lanes.iter_mut().zip(d2).zip(c) {
            *lane += cc * exp_neg(-(gamma * d));
        }
    }
    // The tail (fewer than LANES support vectors) continues the lane pattern.
    let tail = sv_blocks
        .remainder()
        .chunks_exact(ROW)
        .zip(coef_blocks.remainder().chunks_exact(4));
    for (lane, (row, cbytes)) in lanes.iter_mut().zip(tail) {
        *lane += coef_of(cbytes) * exp_neg(-(gamma * dist2_4(row, x)));
    }
}

#[inline(always)]
fn coef_of(bytes: &[u8]) -> f32 {
    match <&[u8; 4]>::try_from(bytes) {
        Ok(b) => f32_at(b),
        Err(_) => 0.0,
    }
}

#[inline(always)]
fn dist2_4(row: &[u8], x: &[f32; 4]) -> f32 {
    let Ok(row) = <&[u8; 16]>::try_from(row) else {
        return 0.0;
    };
    let [
        a0,
        a1,
        a2,
        a3,
        b0,
        b1,
        b2,
        b3,
        c0,
        c1,
        c2,
        c3,
        e0,
        e1,
        e2,
        e3,
    ] = *row;
    let d0 = x[0] - f32::from_le_bytes([a0, a1, a2, a3]);
    let d1 = x[1] - f32::from_le_bytes([b0, b1, b2, b3]);
    let d2 = x[2] - f32::from_le_bytes([c0, c1, c2, c3]);
    let d3 = x[3] - f32::from_le_bytes([e0, e1, e2, e3]);
    ((d0 * d0 + d1 * d1) + d2 * d2) + d3 * d3
}

/// Any dimension: same lane assignment and summation order as the dim-4 path.
fn accumulate_generic(sv: &[u8], coef: &[u8], gamma: f32, x: &[f32], lanes: &mut [f32; LANES]) {
    let row_bytes = x.len() * 4;
    if row_bytes == 0 {
        return;
    }
    for (i, (row, cbytes)) in sv
        .chunks_exact(row_bytes)
        .zip(coef.chunks_exact(4))
        .enumerate()
    {
        let mut d2 = 0.0f32;
        for (xj, b) in x.iter().zip(row.chunks_exact(4)) {
            let d = xj - coef_of(b);
            d2 += d * d;
        }
        if let Some(lane) = lanes.get_mut(i % LANES) {
            *lane += coef_of(cbytes) * exp_neg(-(gamma * d2));
        }
    }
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

    #[test]
    fn dim4_and_generic_paths_agree_bit_for_bit() {
        // 21 SVs: two full blocks and a tail of 5.
        let mut sv = [0u8; 21 * 16];
        let mut coef = [0u8; 21 * 4];
        for i in 0..21 {
            for j in 0..4 {
                let v = ((i * 7 + j * 3) % 11) as f32 * 0.1 - 0.5;
                sv[(i * 4 + j) * 4..][..4].copy_from_slice(&v.to_le_bytes());
            }
            let c = (i as f32 - 10.0) * 0.37;
            coef[i * 4..][..4].copy_from_slice(&c.to_le_bytes());
        }
        let x = [0.1f32, -0.2, 0.3, 0.05];
        let mut a = [0.0f32; LANES];
        let mut b = [0.0f32; LANES];
        accumulate_dim4(&sv, &coef, 2.0, &x, &mut a);
        accumulate_generic(&sv, &coef, 2.0, &x, &mut b);
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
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

//! The fixed-point kernel of quantized (int16) models: integer arithmetic
//! only, so a Cortex-M0 evaluates it without a soft-float library and every
//! target computes the same bits.
//!
//! # Units
//!
//! A quantized model stores, per support vector, `dim` coordinates and one
//! coefficient as `i16`. Each dimension `j` has its own offset `o_j` and
//! scale `s_j = √γ·2^(E_j/2)` (an exponent `E_j` in half-bits, so the
//! scales step by √2 and each dimension's range fills as much of `i16` as
//! it can): a real coordinate `x_j` is `u_j = round((x_j − o_j)·s_j)`, and
//! with `E = min_j E_j` (the *base exponent*) and `h_j = E_j − E` the RBF
//! argument is `γ‖x − s‖² = Σ_j (u_j − v_j)²·2^−h_j · 2^−E`: integer
//! squares, one shift per dimension (the weighting of the distance), sums.
//!
//! * `z = Σ_j (u_j − v_j)² >> h_j` as `u32` (each square of a difference of
//!   two `i16` is below 2^32; the shift drops bits below the argument's
//!   resolution `2^−E`). If the sum overflows, or `z ≥ 12·2^E`, the kernel
//!   value is **defined** to be 0 and the support vector is skipped: a true
//!   argument ≥ 12 gives `e^−12·2^16 < 0.5`, below the output's
//!   resolution. `E ≤ 28` makes an overflowing sum mean an argument ≥ 16.
//! * Otherwise `q = (z + 2^(t−1)) >> t`, `t = E − 16`, is the argument in
//!   Q16 rounded to nearest (`E ≥ 16`), and `K = exp_q16(q)` is
//!   `e^(−q/65536)` in Q16 from two small tables and a second-order Taylor
//!   step, at most 1.75·2^−16 from the true value (tested).
//! * Coefficients are `c_i·2^−F` (`|c_i| ≤ 32767`, model-wide `F`), the bias
//!   is `b·2^−(F+16)`, and the decision value is `Σ c_i·K_i + b` as `i64` in
//!   units of `2^−(F+16)`: exact, in any summation order, and far from
//!   overflow (the loader bounds `|b| ≤ 2^62`; each term is below 2^31 in
//!   magnitude).
//!
//! The only float step of the quantized path is [`quantize_coordinate`],
//! which turns an f32 observation into kernel units with three IEEE
//! operations and a rounding (the same bits everywhere); an integer sensor
//! can feed [`Model::decisions_quantized`](crate::Model::decisions_quantized)
//! directly.

use crate::MAX_ACTIONS;

/// Fraction bits of the kernel argument `q` (Q16).
pub const Z_FRAC: u32 = 16;
/// Arguments (in real units) from which the kernel value is 0.
pub const Z_LIMIT: u32 = 12;
/// Fraction bits of a kernel value (Q16: 1.0 is 65536).
pub const K_FRAC: u32 = 16;
/// Smallest base exponent `E` (half-bits) a quantized model may use.
pub const MIN_EXPONENT: u8 = 16;
/// Largest base exponent `E` (half-bits) a quantized model may use.
pub const MAX_EXPONENT: u8 = 28;
/// Largest per-dimension shift `h_j = E_j − E` of a quantized model.
pub const MAX_DIM_SHIFT: u8 = 31;
/// Largest coefficient fraction-bit count `F` a quantized model may use.
pub const MAX_COEF_FRAC: u8 = 30;
/// Largest bias magnitude (in units of `2^−(F+16)`) a quantized model may use.
pub const MAX_BIAS: i64 = 1 << 62;
/// Quantized coordinates are clamped to `±COORD_LIMIT`.
pub const COORD_LIMIT: i32 = 32767;

/// `round(2^16·e^−a)` for `a = 0..11`.
#[rustfmt::skip]
const EXP_INT: [u32; 12] = [
    65536, 24109, 8869, 3263, 1200, 442, 162, 60, 22, 8, 3, 1,
];

/// `2^16 − round(2^16·e^(−b/64))` for `b = 0..63`.
#[rustfmt::skip]
const EXP_MID: [u16; 64] = [
    0, 1016, 2016, 3001, 3971, 4925, 5865, 6790,
    7701, 8597, 9480, 10349, 11205, 12047, 12876, 13693,
    14497, 15288, 16067, 16834, 17589, 18332, 19064, 19784,
    20494, 21192, 21880, 22556, 23223, 23879, 24525, 25160,
    25786, 26403, 27009, 27607, 28195, 28774, 29344, 29905,
    30457, 31001, 31536, 32063, 32582, 33093, 33596, 34091,
    34579, 35059, 35531, 35997, 36455, 36905, 37349, 37786,
    38217, 38640, 39057, 39468, 39872, 40270, 40661, 41047,
];

/// `e^(−q/65536)` in Q16 for a Q16 argument `q < 12·65536` (0 beyond), at
/// most 1.75·2^−16 from the true value (tested): `t = e^−a·e^(−b/64)` for
/// `q = 65536a + 1024b + r` from two small tables (`e^−a·(1 − d_b)`, so
/// every product stays below 2^32), rounded to Q16, then times
/// `e^(−ε) ≈ 1 − ε + ε²/2` for `ε = r/65536 < 2^−6` (error below
/// `ε³/6 < 2^−20`), each product rounded to Q16.
#[inline(always)]
pub fn exp_q16(q: u32) -> u32 {
    const HALF: u32 = 1 << 15;
    if q >= Z_LIMIT << Z_FRAC {
        return 0;
    }
    // q < 12·2^16 keeps the first index below 12 and the mask the second
    // below 64, so the lookups cannot fail.
    let a = EXP_INT.get((q >> 16) as usize).copied().unwrap_or(0);
    let d = EXP_MID
        .get(((q >> 10) & 63) as usize)
        .map_or(0, |&d| u32::from(d));
    // a ≤ 2^16 and d < 41 013: the product is below 2^32.
    let t = a - ((a * d + HALF) >> 16);
    let r = q & 1023;
    // t·r < 2^26; (t·r >> 16)·r < 2^20.
    let tr = t * r;
    let trr = ((tr >> 16) * r) >> 1;
    t - ((tr + HALF) >> 16) + ((trr + HALF) >> 16)
}

/// One support vector's `(u_j − v_j)² >> h_j` summed over the dimensions,
/// `None` when the sum leaves `u32` or reaches `limit` (the kernel value is
/// then 0).
#[inline(always)]
fn argument<I: Iterator<Item = i32>>(u: &[i32], h: &[u8], v: I, limit: u32) -> Option<u32> {
    let mut z = 0u32;
    for ((uj, &hj), vj) in u.iter().zip(h).zip(v) {
        let d = uj.wrapping_sub(vj);
        // |d| ≤ 65534, so d² < 2^32 is exact as u32.
        z = z.checked_add((d.wrapping_mul(d) as u32) >> (hj & 31))?;
    }
    (z < limit).then_some(z)
}

/// For base exponent `e`: the argument limit `12·2^e`, the shift to Q16
/// and half its unit (the argument is rounded to nearest; `z + half` stays
/// below 2^32 as `z < 12·2^28`).
#[inline(always)]
fn limits(e: u8) -> (u32, u32, u32) {
    let e = u32::from(e).clamp(u32::from(MIN_EXPONENT), u32::from(MAX_EXPONENT));
    let shift = e - Z_FRAC;
    (Z_LIMIT << e, shift, (1u32 << shift) >> 1)
}

/// The decision value `Σ c_i·K_i + bias` (units `2^−(F+16)`) of `rows`:
/// `dim + 1` values `(v_0, …, v_{dim−1}, c)` per support vector, `u` the
/// observation in kernel units (`u.len() = dim`), `h` the per-dimension
/// shifts `h_j` (`h.len() = dim`, each ≤ 31) and `e` the base exponent.
pub fn decision_i16(rows: &[i16], u: &[i32], h: &[u8], e: u8, bias: i64) -> i64 {
    let (limit, shift, half) = limits(e);
    if let (Ok(u4), Ok(h4)) = (<&[i32; 4]>::try_from(u), <&[u8; 4]>::try_from(h)) {
        let (rows, _) = rows.as_chunks::<5>();
        let h4 = h4.map(|x| u32::from(x & 31));
        return bias + sum_4(rows, u4, &h4, limit, shift, half);
    }
    let mut acc = bias;
    for row in rows.chunks_exact(u.len() + 1) {
        let Some((&c, v)) = row.split_last() else {
            continue;
        };
        let Some(z) = argument(u, h, v.iter().map(|&x| i32::from(x)), limit) else {
            continue;
        };
        acc += i64::from(i32::from(c) * exp_q16((z + half) >> shift) as i32);
    }
    acc
}

/// `Σ c_i·K_i` over dimension-4 rows (the navigation task), written out so
/// that the observation stays in registers.
#[inline(never)]
fn sum_4(rows: &[[i16; 5]], u: &[i32; 4], h: &[u32; 4], limit: u32, shift: u32, half: u32) -> i64 {
    let [u0, u1, u2, u3] = *u;
    let [h0, h1, h2, h3] = *h;
    let mut acc = 0i64;
    for &[v0, v1, v2, v3, c] in rows {
        let sq = |a: i32, v: i16, h: u32| {
            let d = a.wrapping_sub(i32::from(v));
            (d.wrapping_mul(d) as u32) >> h
        };
        // Each term is below 2^32; an overflowing sum means K = 0.
        let Some(z) = sq(u0, v0, h0)
            .checked_add(sq(u1, v1, h1))
            .and_then(|z| z.checked_add(sq(u2, v2, h2)))
            .and_then(|z| z.checked_add(sq(u3, v3, h3)))
        else {
            continue;
        };
        if z >= limit {
            continue;
        }
        acc += i64::from(i32::from(c) * exp_q16((z + half) >> shift) as i32);
    }
    acc
}

/// One support vector's kernel value `K` (Q16) at `u`, as
/// [`decision_i16`] weighs its coefficient (0 where it skips the vector):
/// `v` its `dim` coordinates, `h` and `e` as there.
pub fn kernel_q16(v: &[i16], u: &[i32], h: &[u8], e: u8) -> u32 {
    let (limit, shift, half) = limits(e);
    argument(u, h, v.iter().map(|&x| i32::from(x)), limit)
        .map_or(0, |z| exp_q16((z + half) >> shift))
}

/// [`decision_i16`] over little-endian bytes at any alignment.
pub fn decision_i16_bytes(rows: &[u8], u: &[i32], h: &[u8], e: u8, bias: i64) -> i64 {
    let (limit, shift, half) = limits(e);
    let mut acc = bias;
    for row in rows.chunks_exact((u.len() + 1) * 2) {
        let Some((v, c)) = row.split_last_chunk::<2>() else {
            continue;
        };
        let v = v.chunks_exact(2).map(|b| match <[u8; 2]>::try_from(b) {
            Ok(b) => i32::from(i16::from_le_bytes(b)),
            Err(_) => 0,
        });
        let Some(z) = argument(u, h, v, limit) else {
            continue;
        };
        acc += i64::from(i32::from(i16::from_le_bytes(*c)) * exp_q16((z + half) >> shift) as i32);
    }
    acc
}

/// The decision values `Σ_i c_{i,k}·K_i + b_k` (units `2^−(F+16)`) of the
/// `biases.len()` actions (at most [`MAX_ACTIONS`]; the rest of the result
/// is 0) of a shared-basis model: `rows` holds per support vector `dim + A`
/// values `(v_0, …, v_{dim−1}, c_0, …, c_{A−1})`, `u`, `h` and `e` as in
/// [`decision_i16`]. Each row's kernel value is computed once and weighs
/// every action's coefficient; the sums are exact, so every action's value
/// equals [`decision_i16`] of its own rows bit for bit.
pub fn decisions_i16_shared(
    rows: &[i16],
    u: &[i32],
    h: &[u8],
    e: u8,
    biases: &[i64],
) -> [i64; MAX_ACTIONS] {
    let (limit, shift, half) = limits(e);
    let mut acc = [0i64; MAX_ACTIONS];
    for (a, &b) in acc.iter_mut().zip(biases) {
        *a = b;
    }
    let n_actions = biases.len().min(MAX_ACTIONS);
    if let (Ok(u4), Ok(h4), 4) = (<&[i32; 4]>::try_from(u), <&[u8; 4]>::try_from(h), n_actions) {
        let (rows, _) = rows.as_chunks::<8>();
        let h4 = h4.map(|x| u32::from(x & 31));
        let sums = shared_sum_4x4(rows, u4, &h4, limit, shift, half);
        for (a, s) in acc.iter_mut().zip(sums) {
            *a += s;
        }
        return acc;
    }
    let dim = u.len();
    for row in rows.chunks_exact((dim + n_actions).max(1)) {
        let (v, c) = row.split_at(dim.min(row.len()));
        let Some(z) = argument(u, h, v.iter().map(|&x| i32::from(x)), limit) else {
            continue;
        };
        let k = exp_q16((z + half) >> shift) as i32;
        for (a, &ck) in acc.iter_mut().zip(c) {
            *a += i64::from(i32::from(ck) * k);
        }
    }
    acc
}

/// `Σ_i c_{i,k}·K_i` of 4 actions over dimension-4 shared rows (the
/// navigation task), written out so that the observation stays in registers
/// and each row's kernel value is computed once.
#[inline(never)]
fn shared_sum_4x4(
    rows: &[[i16; 8]],
    u: &[i32; 4],
    h: &[u32; 4],
    limit: u32,
    shift: u32,
    half: u32,
) -> [i64; 4] {
    let [u0, u1, u2, u3] = *u;
    let [h0, h1, h2, h3] = *h;
    let mut acc = [0i64; 4];
    for &[v0, v1, v2, v3, c0, c1, c2, c3] in rows {
        let sq = |a: i32, v: i16, h: u32| {
            let d = a.wrapping_sub(i32::from(v));
            (d.wrapping_mul(d) as u32) >> h
        };
        // Each term is below 2^32; an overflowing sum means K = 0.
        let Some(z) = sq(u0, v0, h0)
            .checked_add(sq(u1, v1, h1))
            .and_then(|z| z.checked_add(sq(u2, v2, h2)))
            .and_then(|z| z.checked_add(sq(u3, v3, h3)))
        else {
            continue;
        };
        if z >= limit {
            continue;
        }
        let k = exp_q16((z + half) >> shift) as i32;
        let [a0, a1, a2, a3] = &mut acc;
        *a0 += i64::from(i32::from(c0) * k);
        *a1 += i64::from(i32::from(c1) * k);
        *a2 += i64::from(i32::from(c2) * k);
        *a3 += i64::from(i32::from(c3) * k);
    }
    acc
}

/// [`decisions_i16_shared`] over little-endian bytes at any alignment.
pub fn decisions_i16_shared_bytes(
    rows: &[u8],
    u: &[i32],
    h: &[u8],
    e: u8,
    biases: &[i64],
) -> [i64; MAX_ACTIONS] {
    let (limit, shift, half) = limits(e);
    let mut acc = [0i64; MAX_ACTIONS];
    for (a, &b) in acc.iter_mut().zip(biases) {
        *a = b;
    }
    let dim = u.len();
    let n_actions = biases.len().min(MAX_ACTIONS);
    let i16_le = |b: &[u8]| match <[u8; 2]>::try_from(b) {
        Ok(b) => i16::from_le_bytes(b),
        Err(_) => 0,
    };
    for row in rows.chunks_exact((dim + n_actions).max(1) * 2) {
        let (v, c) = row.split_at((2 * dim).min(row.len()));
        let v = v.chunks_exact(2).map(|b| i32::from(i16_le(b)));
        let Some(z) = argument(u, h, v, limit) else {
            continue;
        };
        let k = exp_q16((z + half) >> shift) as i32;
        for (a, ck) in acc.iter_mut().zip(c.chunks_exact(2)) {
            *a += i64::from(i32::from(i16_le(ck)) * k);
        }
    }
    acc
}

/// `raw · 2^−frac` as the nearest f32 (ties to even), with integer
/// operations only (no soft-float call on a Cortex-M0). Exact for
/// `|raw| < 2^24`; `frac ≤ 100` keeps the result a normal float.
pub fn fixed_to_f32(raw: i64, frac: u32) -> f32 {
    if raw == 0 {
        return 0.0;
    }
    let sign = if raw < 0 { 1u32 << 31 } else { 0 };
    let m = raw.unsigned_abs();
    let top = 63 - m.leading_zeros(); // position of the leading 1
    // 24 significant bits, rounded to nearest even.
    let mut mant = if top > 23 {
        let drop = top - 23;
        let kept = m >> drop;
        let rest = m & ((1u64 << drop) - 1);
        let half = 1u64 << (drop - 1);
        if rest > half || (rest == half && kept & 1 == 1) {
            kept + 1
        } else {
            kept
        }
    } else {
        m << (23 - top)
    };
    let mut exp = top as i32 - frac.min(100) as i32;
    if mant >> 24 != 0 {
        mant >>= 1;
        exp += 1;
    }
    let biased = (exp + 127).clamp(1, 254) as u32;
    f32::from_bits(sign | (biased << 23) | (mant as u32 & 0x007f_ffff))
}

/// An f32 coordinate in kernel units: `round((x − offset)·scale)` (ties to
/// even), clamped to `±COORD_LIMIT`. Plain IEEE operations in a fixed order,
/// so the same bits on every target; `x`, `offset` and `scale` finite.
pub fn quantize_coordinate(x: f32, offset: f32, scale: f32) -> i32 {
    // 1.5·2^23: adding and subtracting rounds to the nearest integer.
    const ROUND: f32 = 12_582_912.0;
    const LIMIT: f32 = COORD_LIMIT as f32;
    let t = (x - offset) * scale;
    let t = if t > LIMIT { LIMIT } else { t };
    let t = if t < -LIMIT { -LIMIT } else { t };
    // t + ROUND lies in [2^23, 2^24), where floats are the integers: its
    // bits minus ROUND's are the rounded value (NaN cannot occur: the inputs
    // are finite and validated, and the clamps would map it to itself).
    (t + ROUND).to_bits() as i32 - ROUND.to_bits() as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_are_the_rounded_exponentials() {
        for (a, &t) in EXP_INT.iter().enumerate() {
            let want = (65536.0 * (-(a as f64)).exp()).round() as u32;
            assert_eq!(t, want, "EXP_INT[{a}]");
        }
        for (b, &t) in EXP_MID.iter().enumerate() {
            let want = 65536 - (65536.0 * (-(b as f64) / 64.0).exp()).round() as u32;
            assert_eq!(u32::from(t), want, "EXP_MID[{b}]");
        }
    }

    #[test]
    fn exp_q16_is_within_its_error_bound() {
        let mut worst = 0.0f64;
        for q in 0..(Z_LIMIT << Z_FRAC) + 100 {
            let want = (-(f64::from(q)) / 65536.0).exp() * 65536.0;
            let got = f64::from(exp_q16(q));
            let want = if q >= Z_LIMIT << Z_FRAC { 0.0 } else { want };
            worst = worst.max((got - want).abs());
        }
        assert!(worst <= 1.75, "worst error {worst} (units of 2^-16)");
        assert!(worst > 0.5, "the bound is not vacuous: {worst}");
        assert_eq!(exp_q16(0), 65536);
        // The Taylor step moves the value between table points.
        assert!(exp_q16(600) < exp_q16(300) && exp_q16(300) < exp_q16(0));
    }

    #[test]
    fn fixed_to_f32_rounds_like_the_float_conversion() {
        let mut r = 0x1234_5678_9abc_def0u64;
        for i in 0..200_000u64 {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            let raw = (r as i64) >> (i % 63);
            let frac = (i % 60) as u32;
            let want = (raw as f32) * (2.0f32).powi(-(frac as i32));
            assert_eq!(
                fixed_to_f32(raw, frac).to_bits(),
                want.to_bits(),
                "{raw} {frac}"
            );
        }
        assert_eq!(fixed_to_f32(0, 5), 0.0);
        assert_eq!(fixed_to_f32(-1, 0), -1.0);
        assert_eq!(fixed_to_f32(3, 1), 1.5);
        assert_eq!(fixed_to_f32(i64::MIN, 0), -9.223_372e18);
    }

    #[test]
    fn quantize_rounds_ties_to_even_and_clamps() {
        assert_eq!(quantize_coordinate(0.5, 0.0, 1.0), 0);
        assert_eq!(quantize_coordinate(1.5, 0.0, 1.0), 2);
        assert_eq!(quantize_coordinate(-2.5, 0.0, 1.0), -2);
        assert_eq!(quantize_coordinate(1.0, 0.25, 4.0), 3);
        assert_eq!(quantize_coordinate(1.0e6, 0.0, 4096.0), COORD_LIMIT);
        assert_eq!(quantize_coordinate(-1.0e6, 0.0, 4096.0), -COORD_LIMIT);
    }

    #[test]
    fn every_layout_gives_the_same_value_and_skips_are_exact() {
        // 9 support vectors in 4-D and 3-D, some far away (skipped).
        for dim in [4usize, 3] {
            let mut rows = Vec::new();
            for i in 0..9i32 {
                for j in 0..dim as i32 {
                    rows.push(((i * 977 + j * 3571) % 20000 - 10000) as i16);
                }
                rows.push(((i * 7919) % 30000 - 15000) as i16);
            }
            let bytes: Vec<u8> = rows.iter().flat_map(|v| v.to_le_bytes()).collect();
            let u: Vec<i32> = (0..dim as i32).map(|j| 1000 * j - 1500).collect();
            for e in [MIN_EXPONENT, 21, 24, MAX_EXPONENT] {
                for h in [[0u8, 0, 0, 0], [0, 1, 3, 2], [2, 0, 5, 31]] {
                    let h = &h[..dim];
                    let a = decision_i16(&rows, &u, h, e, -77);
                    assert_eq!(a, decision_i16_bytes(&bytes, &u, h, e, -77));
                    // The same sum term by term in u64, without any skip
                    // shortcut: the kernel is 0 from an argument of 12 on.
                    let mut want = -77i64;
                    for row in rows.chunks_exact(dim + 1) {
                        let z: u64 = u
                            .iter()
                            .zip(row)
                            .zip(h)
                            .map(|((&x, &v), &hj)| {
                                (((x - i32::from(v)) as i64).pow(2) as u64) >> hj
                            })
                            .sum();
                        let real = z as f64 / f64::from(1u32 << e);
                        let t = u32::from(e) - 16;
                        let k = if real >= 12.0 {
                            0
                        } else {
                            exp_q16(((z + ((1 << t) >> 1)) >> t) as u32)
                        };
                        assert_eq!(kernel_q16(&row[..dim], &u, h, e), k);
                        want += i64::from(row[dim]) * i64::from(k);
                    }
                    assert_eq!(a, want, "dim {dim} e {e} h {h:?}");
                }
            }
        }
    }
}

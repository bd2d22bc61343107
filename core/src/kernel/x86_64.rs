//! The shared-basis decision loop of x86-64 hosts for dimension 4 and
//! 4 actions (the navigation task), written with SSE2 (part of every
//! x86-64 CPU, so no run-time detection).
//!
//! It performs exactly the IEEE operations of the portable loop, in the
//! same order for every lane and action: the squared distance
//! `((d0² + d1²) + d2²) + d3²`, the argument `−(γ·d²)`, [`super::exp_neg`]
//! (clamps, polynomial and exponent bits), then `lane += coef · e`. SSE
//! arithmetic is correctly rounded single precision without fused
//! multiply-adds, so the bits are those of the scalar code.
//!
//! What makes it faster than the compiler's vectorisation of the generic
//! loop: a block of eight rows (row `b` of every lane) is loaded once as
//! sixteen vectors. Their support-vector halves are transposed so that one
//! vector holds one component of four lanes, and the kernel values of the
//! eight lanes come out of two vector `exp`s. Each row's coefficient half
//! is already the vector of its four actions, so a lane's update is one
//! multiply and one add with the row's kernel value broadcast, with no
//! gather across rows. The accumulators are transposed into the per-action
//! lane sums once, at the end.

use core::arch::x86_64::{
    __m128, _mm_add_ps, _mm_and_ps, _mm_andnot_ps, _mm_castps_si128, _mm_castsi128_ps,
    _mm_cmpgt_ps, _mm_cmplt_ps, _mm_loadu_ps, _mm_movehl_ps, _mm_movelh_ps, _mm_mul_ps, _mm_or_ps,
    _mm_set1_epi32, _mm_set1_ps, _mm_setzero_ps, _mm_shuffle_ps, _mm_slli_epi32, _mm_storeu_ps,
    _mm_sub_epi32, _mm_sub_ps, _mm_unpackhi_ps, _mm_unpacklo_ps, _mm_xor_ps,
};

use super::shared::LaneSums;
use super::{EXP_POLY, EXP_UNDERFLOW, LANES, LN2_HI, LN2_LO, LOG2E, ROUND, dist2_4, lane_len};
use crate::MAX_ACTIONS;

/// One row of a 4-D, 4-action shared-basis model: `sv_0..3, coef_0..3`.
type Row = [f32; 8];

/// The four f32 of `v`.
#[inline(always)]
fn store(v: __m128) -> [f32; 4] {
    let mut out = [0.0f32; 4];
    // Safety: `out` is four writable f32; `_mm_storeu_ps` has no alignment
    // requirement.
    unsafe { _mm_storeu_ps(out.as_mut_ptr(), v) };
    out
}

/// The two halves of `row`: its support vector and its coefficients.
#[inline(always)]
fn load(row: &Row) -> (__m128, __m128) {
    let (sv, coef) = row.split_at(4);
    // Safety: each half is four readable f32; `_mm_loadu_ps` has no
    // alignment requirement.
    unsafe { (_mm_loadu_ps(sv.as_ptr()), _mm_loadu_ps(coef.as_ptr())) }
}

/// The 4 × 4 transpose: vector `c` of the result holds component `c` of
/// each of `r0..r3`.
#[inline]
#[target_feature(enable = "sse2")]
fn transpose(r0: __m128, r1: __m128, r2: __m128, r3: __m128) -> [__m128; 4] {
    let t0 = _mm_unpacklo_ps(r0, r1);
    let t1 = _mm_unpacklo_ps(r2, r3);
    let t2 = _mm_unpackhi_ps(r0, r1);
    let t3 = _mm_unpackhi_ps(r2, r3);
    [
        _mm_movelh_ps(t0, t1),
        _mm_movehl_ps(t1, t0),
        _mm_movelh_ps(t2, t3),
        _mm_movehl_ps(t3, t2),
    ]
}

/// [`super::exp_neg`] of four arguments: the same clamps as selections and
/// the same operations in the same order.
#[inline]
#[target_feature(enable = "sse2")]
fn exp_neg4(a: __m128) -> __m128 {
    let zero = _mm_setzero_ps();
    let floor = _mm_set1_ps(EXP_UNDERFLOW);
    // xc = if a > 0 { 0 } else { a }
    let xc = _mm_andnot_ps(_mm_cmpgt_ps(a, zero), a);
    // xc = if xc < −87 { −87 } else { xc }
    let low = _mm_cmplt_ps(xc, floor);
    let xc = _mm_or_ps(_mm_and_ps(low, floor), _mm_andnot_ps(low, xc));
    let [c0, c1, c2, c3, c4, c5] = EXP_POLY;
    let round = _mm_set1_ps(ROUND);
    let t = _mm_add_ps(_mm_mul_ps(xc, _mm_set1_ps(LOG2E)), round);
    let k = _mm_sub_ps(t, round);
    let r = _mm_sub_ps(
        _mm_sub_ps(xc, _mm_mul_ps(k, _mm_set1_ps(LN2_HI))),
        _mm_mul_ps(k, _mm_set1_ps(LN2_LO)),
    );
    let mut p = _mm_set1_ps(c0);
    for c in [c1, c2, c3, c4, c5] {
        p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(c));
    }
    let y = _mm_add_ps(
        _mm_add_ps(_mm_mul_ps(p, _mm_mul_ps(r, r)), r),
        _mm_set1_ps(1.0),
    );
    let bias = _mm_set1_epi32((ROUND.to_bits() - 127) as i32);
    let scale = _mm_castsi128_ps(_mm_slli_epi32::<23>(_mm_sub_epi32(
        _mm_castps_si128(t),
        bias,
    )));
    let out = _mm_mul_ps(y, scale);
    // if a < −87 { 0 } else { out }
    _mm_andnot_ps(_mm_cmplt_ps(a, floor), out)
}

/// The kernel values of four rows' support-vector halves at `x`.
#[inline]
#[target_feature(enable = "sse2")]
fn kernel4(sv: [__m128; 4], x: &[__m128; 4], gamma: __m128) -> __m128 {
    let [s0, s1, s2, s3] = transpose(sv[0], sv[1], sv[2], sv[3]);
    let d0 = _mm_sub_ps(x[0], s0);
    let d1 = _mm_sub_ps(x[1], s1);
    let d2 = _mm_sub_ps(x[2], s2);
    let d3 = _mm_sub_ps(x[3], s3);
    let dd = _mm_add_ps(
        _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(d0, d0), _mm_mul_ps(d1, d1)),
            _mm_mul_ps(d2, d2),
        ),
        _mm_mul_ps(d3, d3),
    );
    // −(γ·d²): a sign flip, exact.
    let arg = _mm_xor_ps(_mm_mul_ps(gamma, dd), _mm_set1_ps(-0.0));
    exp_neg4(arg)
}

/// `e` with lane `I` in every lane.
#[inline]
#[target_feature(enable = "sse2")]
fn broadcast<const I: i32>(e: __m128) -> __m128 {
    _mm_shuffle_ps::<I>(e, e)
}

/// The lane sums of a 4-D, 4-action shared-basis model (`rows`, lane-major)
/// at `x`: the bits of [`super::shared::shared_lane_sums_portable`].
///
/// SSE2 is part of the x86-64 baseline, so every x86-64 CPU runs it.
#[target_feature(enable = "sse2")]
pub(super) fn shared_lane_sums_dim4_a4(rows: &[Row], gamma: f32, x: &[f32; 4]) -> LaneSums {
    let n = rows.len();
    let q = n / LANES;
    // Lane j's rows; its first q rows form the blocks.
    let mut lane: [&[Row]; LANES] = [&[]; LANES];
    let mut rest = rows;
    for (j, l) in lane.iter_mut().enumerate() {
        let (mine, after) = rest.split_at(lane_len(n, j).min(rest.len()));
        *l = mine;
        rest = after;
    }
    let [x0, x1, x2, x3] = *x;
    let xv = [
        _mm_set1_ps(x0),
        _mm_set1_ps(x1),
        _mm_set1_ps(x2),
        _mm_set1_ps(x3),
    ];
    let g = _mm_set1_ps(gamma);
    let zero_row: Row = [0.0; 8];
    // acc[j]: lane j of the four actions.
    let mut acc = [_mm_setzero_ps(); LANES];
    for b in 0..q {
        let halves = lane.map(|l| load(l.get(b).unwrap_or(&zero_row)));
        let [h0, h1, h2, h3, h4, h5, h6, h7] = halves;
        let e_lo = kernel4([h0.0, h1.0, h2.0, h3.0], &xv, g);
        let e_hi = kernel4([h4.0, h5.0, h6.0, h7.0], &xv, g);
        let e = [
            broadcast::<0x00>(e_lo),
            broadcast::<0x55>(e_lo),
            broadcast::<0xAA>(e_lo),
            broadcast::<0xFF>(e_lo),
            broadcast::<0x00>(e_hi),
            broadcast::<0x55>(e_hi),
            broadcast::<0xAA>(e_hi),
            broadcast::<0xFF>(e_hi),
        ];
        for ((a, (_, coef)), ej) in acc.iter_mut().zip(halves).zip(e) {
            *a = _mm_add_ps(*a, _mm_mul_ps(coef, ej));
        }
    }
    let mut sums = [[0.0f32; LANES]; MAX_ACTIONS];
    for (j, (a, l)) in acc.iter().zip(&lane).enumerate() {
        let mut v = store(*a);
        // The lane's last row when it has q + 1.
        if let Some(row) = l.get(q) {
            let (sv, coef) = row.split_at(4);
            let sv = sv.first_chunk::<4>().copied().unwrap_or([0.0; 4]);
            let d2 = dist2_4(&sv, x);
            for (slot, &c) in v.iter_mut().zip(coef) {
                super::add_term(slot, c, gamma, d2);
            }
        }
        for (lanes, value) in sums.iter_mut().zip(v) {
            if let Some(s) = lanes.get_mut(j) {
                *s = value;
            }
        }
    }
    sums
}

//! The f32 decision functions of a shared-basis model, all actions in one
//! pass: `f_k(x) = Σ_i coef_{i,k} · exp(−γ‖x − sv_i‖²) + b_k`, where the
//! support vectors `sv_i` and γ are common to the actions.
//!
//! The rows are `(sv_0, …, sv_{dim−1}, coef_0, …, coef_{A−1})`, `dim + A`
//! f32 each, in the lane-major order of [`super::lane_len`]. Each row's
//! kernel value is computed once and multiplied into every action's lane
//! sum; the sums are taken in exactly the order of the per-action layout
//! (support vector `i` in lane `i mod 8`, each lane in index order, the same
//! combining tree, then the bias) and a row whose kernel value underflows
//! is skipped for every action (exact, see `add_term`). So action `k`'s value
//! has the bits of the per-action decision function with the same support
//! vectors, coefficients `coef_{·,k}`, γ and `b_k`: a shared-basis file and
//! the per-action file of the same model decide the same actions, on every
//! target.
//!
//! Paths: the portable lane-at-a-time loop (any dimension and action
//! count; the Cortex-M0), the vectorised eight-lane loop of the hosts in
//! dimension 4 (for 4 actions on x86-64 the SSE2 routine of
//! [`super::x86_64`]), the Thumb-2 routine of the Cortex-M4F in dimension 4 with
//! 4 actions (the navigation task), and the byte-wise loop for data at any
//! alignment.

use super::{EXP_UNDERFLOW, LANES, combine, dist2_4, exp_neg_in_range, f32_le, lane_len};
use crate::MAX_ACTIONS;

/// Every action's lane sums: `sums[k][j]` is lane `j` of action `k`.
pub type LaneSums = [[f32; LANES]; MAX_ACTIONS];

/// Action `k`'s decision value from its lane sums: the fixed combining tree
/// of the per-action layout, then `bias`.
#[inline(always)]
pub fn decision_from_lanes(lanes: &[f32; LANES], bias: f32) -> f32 {
    combine(*lanes, bias)
}

/// The decision values of the `biases.len()` actions (at most
/// [`MAX_ACTIONS`]; the rest of the result is 0) of shared-basis rows `rows`
/// (`n` rows of `x.len() + biases.len()` f32, lane-major) at `x`.
///
/// The loader guarantees the lengths agree; if they do not, only the rows
/// present are used (never a panic or an out-of-bounds read).
pub fn shared_decisions(
    rows: &[f32],
    n: usize,
    gamma: f32,
    biases: &[f32],
    x: &[f32],
) -> [f32; MAX_ACTIONS] {
    let sums = shared_lane_sums(rows, n, biases.len(), gamma, x);
    from_sums(&sums, biases)
}

/// [`shared_decisions`] over little-endian bytes at any alignment.
pub fn shared_decisions_bytes(
    rows: &[u8],
    n: usize,
    gamma: f32,
    biases: &[f32],
    x: &[f32],
) -> [f32; MAX_ACTIONS] {
    let sums = shared_lane_sums_bytes(rows, n, biases.len(), gamma, x);
    from_sums(&sums, biases)
}

fn from_sums(sums: &LaneSums, biases: &[f32]) -> [f32; MAX_ACTIONS] {
    let mut out = [0.0f32; MAX_ACTIONS];
    for ((o, lanes), &b) in out.iter_mut().zip(sums).zip(biases) {
        *o = combine(*lanes, b);
    }
    out
}

/// The lane sums of `n_actions` actions (clamped to [`MAX_ACTIONS`]) of
/// aligned shared-basis rows at `x`: in dimension 4 the target's fast path
/// (vectorised on the hosts, the Thumb-2 routine on a Cortex-M4F for 4
/// actions), else the portable loop. Every path gives the same bits (the
/// model's decisions take [`shared_lane_sums_bytes`] for other dimensions:
/// one general loop keeps the chip's image small).
#[inline(always)]
pub fn shared_lane_sums(
    rows: &[f32],
    n: usize,
    n_actions: usize,
    gamma: f32,
    x: &[f32],
) -> LaneSums {
    let a = n_actions.min(MAX_ACTIONS);
    match <&[f32; 4]>::try_from(x) {
        Ok(x4) => lane_sums_4(rows, n, a, gamma, x4),
        Err(_) => shared_lane_sums_portable(rows, n, a, gamma, x),
    }
}

/// The lane sums with the portable loop only, one lane at a time (no
/// target-specific routine): the reference the firmware checks the
/// Cortex-M4F routine against, on the chip.
pub fn shared_lane_sums_portable(
    rows: &[f32],
    n: usize,
    n_actions: usize,
    gamma: f32,
    x: &[f32],
) -> LaneSums {
    let a = n_actions.min(MAX_ACTIONS);
    let dim = x.len();
    let row_len = dim + a;
    let mut sums = [[0.0f32; LANES]; MAX_ACTIONS];
    let mut rest = rows;
    for j in 0..LANES {
        let len = lane_len(n, j).saturating_mul(row_len).min(rest.len());
        let (mine, after) = rest.split_at(len);
        rest = after;
        let mut acc = [0.0f32; MAX_ACTIONS];
        for row in mine.chunks_exact(row_len.max(1)) {
            let (sv, coefs) = row.split_at(dim.min(row.len()));
            let mut d2 = 0.0f32;
            for (xj, s) in x.iter().zip(sv) {
                let d = xj - s;
                d2 += d * d;
            }
            accumulate(&mut acc, coefs, gamma, d2);
        }
        set_lane(&mut sums, j, &acc);
    }
    sums
}

/// [`shared_lane_sums`] over little-endian bytes at any alignment.
pub fn shared_lane_sums_bytes(
    rows: &[u8],
    n: usize,
    n_actions: usize,
    gamma: f32,
    x: &[f32],
) -> LaneSums {
    let a = n_actions.min(MAX_ACTIONS);
    let dim = x.len();
    let row_bytes = (dim + a) * 4;
    let mut sums = [[0.0f32; LANES]; MAX_ACTIONS];
    let mut rest = rows;
    for j in 0..LANES {
        let len = lane_len(n, j).saturating_mul(row_bytes).min(rest.len());
        let (mine, after) = rest.split_at(len);
        rest = after;
        let mut acc = [0.0f32; MAX_ACTIONS];
        for row in mine.chunks_exact(row_bytes.max(4)) {
            let (sv, coefs) = row.split_at((4 * dim).min(row.len()));
            let mut d2 = 0.0f32;
            for (xj, s) in x.iter().zip(sv.chunks_exact(4)) {
                let d = xj - f32_le(s);
                d2 += d * d;
            }
            let arg = -(gamma * d2);
            if arg < EXP_UNDERFLOW {
                continue;
            }
            let e = exp_neg_in_range(arg);
            for (acc_k, c) in acc.iter_mut().zip(coefs.chunks_exact(4)) {
                *acc_k += f32_le(c) * e;
            }
        }
        set_lane(&mut sums, j, &acc);
    }
    sums
}

/// One row's term `coef_k · exp(−γ·d2)` added to every action's lane sum,
/// or nothing for all of them when the kernel value is exactly 0: each
/// action's operations are those of `add_term`.
#[inline(always)]
fn accumulate(acc: &mut [f32; MAX_ACTIONS], coefs: &[f32], gamma: f32, d2: f32) {
    let arg = -(gamma * d2);
    if arg < EXP_UNDERFLOW {
        return;
    }
    let e = exp_neg_in_range(arg);
    for (acc_k, &c) in acc.iter_mut().zip(coefs) {
        *acc_k += c * e;
    }
}

#[inline(always)]
fn set_lane(sums: &mut LaneSums, j: usize, acc: &[f32; MAX_ACTIONS]) {
    for (lanes, &v) in sums.iter_mut().zip(acc) {
        if let Some(l) = lanes.get_mut(j) {
            *l = v;
        }
    }
}

/// The portable loop in dimension 4 (the soft-float Cortex-M0, and the
/// Cortex-M4F for action counts other than 4).
#[cfg_attr(not(target_arch = "arm"), allow(dead_code))]
#[inline(always)]
fn lane_sums_4_portable(rows: &[f32], n: usize, a: usize, gamma: f32, x: &[f32; 4]) -> LaneSums {
    let row_len = 4 + a;
    let mut sums = [[0.0f32; LANES]; MAX_ACTIONS];
    let mut rest = rows;
    for j in 0..LANES {
        let len = lane_len(n, j).saturating_mul(row_len).min(rest.len());
        let (mine, after) = rest.split_at(len);
        rest = after;
        let mut acc = [0.0f32; MAX_ACTIONS];
        for row in mine.chunks_exact(row_len) {
            let Some((sv, coefs)) = row.split_first_chunk::<4>() else {
                continue;
            };
            accumulate(&mut acc, coefs, gamma, dist2_4(sv, x));
        }
        set_lane(&mut sums, j, &acc);
    }
    sums
}

/// Dimension 4 on a Cortex-M4F: the Thumb-2 routine for 4 actions (one
/// call per lane), the portable loop for other action counts.
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[inline(always)]
fn lane_sums_4(rows: &[f32], n: usize, a: usize, gamma: f32, x: &[f32; 4]) -> LaneSums {
    if a != 4 {
        return lane_sums_4_portable(rows, n, a, gamma, x);
    }
    let (all, _) = rows.as_chunks::<8>();
    let mut sums = [[0.0f32; LANES]; MAX_ACTIONS];
    let mut rest = all.get(..n).unwrap_or(all);
    for j in 0..LANES {
        let (mine, after) = rest.split_at(lane_len(n, j).min(rest.len()));
        rest = after;
        let mut acc = [0.0f32; 4];
        // Safety: the routine reads `mine.len()` rows of eight f32 from
        // `mine.as_ptr()` (aligned, in bounds) and four f32 from `x`, writes
        // the four f32 of `acc` and its own stack frame only, and follows
        // the AAPCS (it saves and restores s16–s31).
        unsafe {
            super::cortex_m4f::svrl_shared_lane_dim4_a4(
                mine.as_ptr(),
                mine.len(),
                x,
                &mut acc,
                gamma,
            );
        }
        for (lanes, &v) in sums.iter_mut().zip(&acc) {
            if let Some(l) = lanes.get_mut(j) {
                *l = v;
            }
        }
    }
    sums
}

/// Dimension 4 on other 32-bit Arm cores (the soft-float Cortex-M0, where
/// skipping an underflowing row saves a whole software `exp`).
#[cfg(all(target_arch = "arm", not(target_abi = "eabihf")))]
#[inline(always)]
fn lane_sums_4(rows: &[f32], n: usize, a: usize, gamma: f32, x: &[f32; 4]) -> LaneSums {
    lane_sums_4_portable(rows, n, a, gamma, x)
}

/// Dimension 4 on the hosts: all eight lanes at once, block by block (block
/// `b` is row `b` of every lane), with the branch-free [`super::exp_neg`]
/// computed once per row, so that the compiler can keep the lanes in vector
/// registers. A row whose kernel value underflows adds `coef · 0 = ±0` to
/// every action's lane, which leaves its bits unchanged (see `add_term`).
#[cfg(not(target_arch = "arm"))]
#[inline(always)]
fn lane_sums_4(rows: &[f32], n: usize, a: usize, gamma: f32, x: &[f32; 4]) -> LaneSums {
    match a {
        1 => lane_sums_4_host::<1, 5>(rows, n, gamma, x),
        2 => lane_sums_4_host::<2, 6>(rows, n, gamma, x),
        3 => lane_sums_4_host::<3, 7>(rows, n, gamma, x),
        #[cfg(target_arch = "x86_64")]
        4 => {
            let (all, _) = rows.as_chunks::<8>();
            // Safety: the routine needs SSE2 only, which every x86-64 CPU
            // has (it is part of the target's baseline).
            unsafe {
                super::x86_64::shared_lane_sums_dim4_a4(all.get(..n).unwrap_or(all), gamma, x)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        4 => lane_sums_4_host::<4, 8>(rows, n, gamma, x),
        5 => lane_sums_4_host::<5, 9>(rows, n, gamma, x),
        6 => lane_sums_4_host::<6, 10>(rows, n, gamma, x),
        7 => lane_sums_4_host::<7, 11>(rows, n, gamma, x),
        _ => lane_sums_4_host::<8, 12>(rows, n, gamma, x),
    }
}

/// [`lane_sums_4`] on the hosts for `A` actions, rows of `R = 4 + A` f32.
#[cfg(not(target_arch = "arm"))]
#[inline(always)]
fn lane_sums_4_host<const A: usize, const R: usize>(
    rows: &[f32],
    n: usize,
    gamma: f32,
    x: &[f32; 4],
) -> LaneSums {
    let (all, _) = rows.as_chunks::<R>();
    let all = all.get(..n).unwrap_or(all);
    let (q, r) = (all.len() / LANES, all.len() % LANES);
    // Each lane's rows (lane j has q rows, one more for j < r).
    let mut lane: [&[[f32; R]]; LANES] = [&[]; LANES];
    let mut rest = all;
    for (j, l) in lane.iter_mut().enumerate() {
        let (mine, after) = rest.split_at((q + usize::from(j < r)).min(rest.len()));
        *l = mine;
        rest = after;
    }
    let sv = |row: &[f32; R]| -> [f32; 4] { row.first_chunk::<4>().copied().unwrap_or([0.0; 4]) };
    let mut sums = [[0.0f32; LANES]; MAX_ACTIONS];
    for b in 0..q {
        // Row b of every lane.
        let block: [[f32; R]; LANES] = core::array::from_fn(|j| {
            lane.get(j)
                .and_then(|l| l.get(b))
                .copied()
                .unwrap_or([0.0; R])
        });
        let mut e = [0.0f32; LANES];
        for (ej, row) in e.iter_mut().zip(&block) {
            *ej = dist2_4(&sv(row), x);
        }
        for ej in e.iter_mut() {
            *ej = super::exp_neg(-(gamma * *ej));
        }
        for (k, lanes) in sums.iter_mut().enumerate().take(A) {
            for ((l, row), &ej) in lanes.iter_mut().zip(&block).zip(&e) {
                *l += row.get(4 + k).copied().unwrap_or(0.0) * ej;
            }
        }
    }
    for (j, l) in lane.iter().enumerate().take(r) {
        let Some(row) = l.get(q) else {
            continue;
        };
        let d2 = dist2_4(&sv(row), x);
        for (k, lanes) in sums.iter_mut().enumerate().take(A) {
            if let Some(slot) = lanes.get_mut(j) {
                super::add_term(slot, row.get(4 + k).copied().unwrap_or(0.0), gamma, d2);
            }
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::uniform_f32;
    use rand::SeedableRng;

    /// The Arm targets' 4-D loop (the Cortex-M0's, and the Cortex-M4F's for
    /// action counts other than 4) against the general one, on the host.
    #[test]
    fn the_arm_loop_gives_the_general_loops_bits() {
        let mut r = crate::SvrlRng::seed_from_u64(5);
        for a in 1..=MAX_ACTIONS {
            for n in [0usize, 1, 7, 8, 9, 61] {
                let rows: Vec<f32> = (0..n * (4 + a))
                    .map(|_| uniform_f32(&mut r, -3.0, 3.0))
                    .collect();
                for _ in 0..20 {
                    let x = [0; 4].map(|_| uniform_f32(&mut r, -3.0, 3.0));
                    let gamma = uniform_f32(&mut r, 0.5, 8.0);
                    let arm = lane_sums_4_portable(&rows, n, a, gamma, &x);
                    let general = shared_lane_sums_portable(&rows, n, a, gamma, &x);
                    let bits = |s: &LaneSums| -> Vec<u32> {
                        s.iter().flatten().map(|v| v.to_bits()).collect()
                    };
                    assert_eq!(bits(&arm), bits(&general), "{a} actions, {n} rows");
                }
            }
        }
    }
}

//! The SMO solver for the C-SVC dual, after LIBSVM's `Solver::Solve`.
//!
//! Problem: minimise `½ αᵀQα − eᵀα` subject to `yᵀα = 0`, `0 ≤ α_i ≤ C`,
//! with `Q_ij = y_i y_j K_ij`.
//!
//! The algorithm is LIBSVM's: second-order working-set selection (Fan, Chen
//! & Lin 2005, "WSS 2"; a non-positive curvature is replaced by `TAU =
//! 1e-12`), the same two-variable update with its careful clipping, the
//! same stopping rule (`G_max + G_max2 < eps`, the maximal KKT violation),
//! the same `rho` (mean of `y_i G_i` over free SVs, else the midpoint of the
//! bounds), the same objective and the same default iteration cap.
//!
//! One change of variables makes a precomputed `K` reusable for any labels:
//! the solver keeps `F_i = y_i G_i` instead of the gradient `G = Qα − e`.
//! Then `F = K(y∘α) − y`, an update of `α_i, α_j` is
//! `F += (y_i Δα_i) K_i + (y_j Δα_j) K_j` (no label inside the loop), the
//! selection quantities are `−F_t` (over `I_up`) and `F_t` (over `I_low`),
//! and the curvature is `K_ii + K_jj − 2K_ij` for either label pair. So the
//! solver reads plain rows of `K`; `Q` never exists.
//!
//! Shrinking is not implemented. LIBSVM's shrinking permutes the kernel's
//! rows in place, which a shared precomputed matrix cannot allow; doing it
//! through an index list turns every inner loop into a gather. Without it,
//! the two O(n) passes per iteration are plain vectorised loops (the
//! gradient update, and the two selections as vector max-reductions
//! followed by a scan for the last index holding the maximum — exactly a
//! sequential scan with LIBSVM's `>=`). Measured with the `smo` bench on the
//! 2-core development machine under a load average of 5.7–7.3 from other
//! builds (best of 7 interleaved runs, task-like 4-D data, C = 10,
//! gamma = 5.56), file to model against `svm-train` *with* shrinking:
//! 3.2× faster at n = 500, 2.3× at n = 2000, 1.3× at n = 5000; 30 label sets
//! on one n = 2000 point set, 3.3× (cold) and 4.0× (warm-started). So
//! shrinking did not pay at these sizes; it might for much larger n.

use super::kernel::KernelRows;
use super::params::StopReason;

/// LIBSVM's replacement for a non-positive curvature.
const TAU: f64 = 1e-12;

/// Membership of index `t` in `I_up` (it may move "up": `y_t α_t` can grow).
const UP: u8 = 1;
/// Membership in `I_low`.
const LOW: u8 = 2;

/// The raw result of one solve, in the original index order.
#[derive(Debug, Clone)]
pub(crate) struct RawSolution {
    pub alpha: Vec<f64>,
    pub rho: f64,
    pub objective: f64,
    pub iterations: usize,
    pub stop: StopReason,
}

/// Set membership from the bound status of `alpha` for label `y`.
#[inline]
fn flags(alpha: f64, c: f64, y: f64) -> u8 {
    if alpha >= c {
        if y > 0.0 { LOW } else { UP }
    } else if alpha <= 0.0 {
        if y > 0.0 { UP } else { LOW }
    } else {
        UP | LOW
    }
}

/// `0` for a member of a set, `−∞` otherwise: adding it to a candidate
/// value excludes non-members from a maximum without a branch.
#[inline]
fn penalty(member: bool) -> f64 {
    if member { 0.0 } else { f64::NEG_INFINITY }
}

/// Width of the lane arrays in the max reductions: independent
/// accumulators that the compiler turns into vector max instructions (a
/// `if m > acc { m } else { acc }` select is exactly `maxpd`). The maximum
/// does not depend on it, and the index is then found by a scan for the
/// last position holding that maximum, so the choice is exactly a
/// sequential scan with LIBSVM's `>=`.
const LANES: usize = 8;

/// `max_t (a_t + b_t)` over equal-length slices, vectorised.
#[inline(always)]
fn max_sum(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [f64::NEG_INFINITY; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ta, tb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            let m = x[l] + y[l];
            acc[l] = if m > acc[l] { m } else { acc[l] };
        }
    }
    let mut best = f64::NEG_INFINITY;
    for m in acc.into_iter().chain(ta.iter().zip(tb).map(|(x, y)| x + y)) {
        best = if m > best { m } else { best };
    }
    best
}

/// `i = argmax_t (up_pen_t + neg_f_t)` (`neg_f = −F`), ties to the last
/// index, with its value; `usize::MAX` if every value is `−∞` (`I_up`
/// empty).
#[inline(always)]
fn select_i(up_pen: &[f64], neg_f: &[f64]) -> (f64, usize) {
    let gmax = max_sum(up_pen, neg_f);
    if gmax == f64::NEG_INFINITY {
        return (gmax, usize::MAX);
    }
    let i = (0..neg_f.len())
        .rev()
        .find(|&t| up_pen[t] + neg_f[t] == gmax)
        .unwrap_or(usize::MAX);
    (gmax, i)
}

/// `F += si·a + sj·b` (LIBSVM's `G[k] += Q_i[k]Δα_i + Q_j[k]Δα_j`), keeping
/// `neg_f = −F` alongside, then [`select_i`].
#[inline(always)]
fn update_and_select_i(
    f: &mut [f64],
    neg_f: &mut [f64],
    up_pen: &[f64],
    a: &[f64],
    b: &[f64],
    si: f64,
    sj: f64,
) -> (f64, usize) {
    for (((fk, nk), &x), &z) in f.iter_mut().zip(neg_f.iter_mut()).zip(a).zip(b) {
        *fk += si * x + sj * z;
        *nk = -*fk;
    }
    select_i(up_pen, neg_f)
}

/// WSS 2's choice of `j` given `i`, exactly as LIBSVM: over `t ∈ I_low`
/// with `grad_diff = G_max + F_t > 0`, minimise `−grad_diff² / quad_t`
/// (ties: the last index), `quad_t = K_ii + K_tt − 2K_it`, or `TAU` if that
/// is not positive. Returns `(G_max2, j)` with `G_max2 = max_{t ∈ I_low}
/// F_t`; `j = usize::MAX` if there is no candidate. `gain` is scratch; it
/// receives `grad_diff² / quad_t` for candidates and `−1` otherwise.
#[inline(always)]
fn select_j(
    f: &[f64],
    low_pen: &[f64],
    ki: &[f64],
    diag: &[f64],
    di: f64,
    gmax: f64,
    gain: &mut [f64],
) -> (f64, usize) {
    let gmax2 = max_sum(f, low_pen);
    for ((((g, &ft), &lp), &k), &dt) in gain.iter_mut().zip(f).zip(low_pen).zip(ki).zip(diag) {
        let gd = gmax + (ft + lp);
        let q = di + dt - 2.0 * k;
        let q = if q > 0.0 { q } else { TAU };
        *g = if gd > 0.0 { (gd * gd) / q } else { -1.0 };
    }
    let best = max_sum_one(gain);
    if best < 0.0 {
        return (gmax2, usize::MAX);
    }
    let j = (0..gain.len())
        .rev()
        .find(|&t| gain[t] == best)
        .unwrap_or(usize::MAX);
    (gmax2, j)
}

/// `max_t a_t`, vectorised.
#[inline(always)]
fn max_sum_one(a: &[f64]) -> f64 {
    let mut acc = [f64::NEG_INFINITY; LANES];
    let ca = a.chunks_exact(LANES);
    let ta = ca.remainder();
    for x in ca {
        for l in 0..LANES {
            acc[l] = if x[l] > acc[l] { x[l] } else { acc[l] };
        }
    }
    let mut best = f64::NEG_INFINITY;
    for &m in acc.iter().chain(ta) {
        best = if m > best { m } else { best };
    }
    best
}

/// Run SMO on `rows` with labels `y` (±1.0), box `c`, tolerance `eps`, at
/// most `max_iter` iterations, from the feasible start `alpha` (all zeros
/// for a cold start; `0 ≤ α ≤ c`, `Σ y α = 0`).
///
/// The loops are compiled for the widest vector unit the CPU has; there is
/// no FMA and every reduction has a fixed order, so each copy computes the
/// same bits.
pub(crate) fn solve<R: KernelRows>(
    rows: &mut R,
    y: &[f64],
    c: f64,
    eps: f64,
    max_iter: usize,
    alpha: Vec<f64>,
) -> RawSolution {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // Safety: the CPU supports AVX-512F, checked just above.
            return unsafe { solve_avx512(rows, y, c, eps, max_iter, alpha) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // Safety: the CPU supports AVX2, checked just above.
            return unsafe { solve_avx2(rows, y, c, eps, max_iter, alpha) };
        }
    }
    solve_body(rows, y, c, eps, max_iter, alpha)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn solve_avx512<R: KernelRows>(
    rows: &mut R,
    y: &[f64],
    c: f64,
    eps: f64,
    max_iter: usize,
    alpha: Vec<f64>,
) -> RawSolution {
    solve_body(rows, y, c, eps, max_iter, alpha)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn solve_avx2<R: KernelRows>(
    rows: &mut R,
    y: &[f64],
    c: f64,
    eps: f64,
    max_iter: usize,
    alpha: Vec<f64>,
) -> RawSolution {
    solve_body(rows, y, c, eps, max_iter, alpha)
}

#[inline(always)]
fn solve_body<R: KernelRows>(
    rows: &mut R,
    y: &[f64],
    c: f64,
    eps: f64,
    max_iter: usize,
    mut alpha: Vec<f64>,
) -> RawSolution {
    let n = y.len();
    debug_assert_eq!(rows.n(), n);
    debug_assert_eq!(alpha.len(), n);
    let diag: Vec<f64> = (0..n).map(|i| rows.diag(i)).collect();

    // F = K (y∘α) − y.
    let mut f: Vec<f64> = y.iter().map(|&yi| -yi).collect();
    for i in 0..n {
        if alpha[i] > 0.0 {
            let s = y[i] * alpha[i];
            for (fk, &k) in f.iter_mut().zip(rows.row(i)) {
                *fk += s * k;
            }
        }
    }
    let status = |a: f64, yi: f64| flags(a, c, yi);
    let mut up_pen: Vec<f64> = alpha
        .iter()
        .zip(y)
        .map(|(&a, &yi)| penalty(status(a, yi) & UP != 0))
        .collect();
    let mut low_pen: Vec<f64> = alpha
        .iter()
        .zip(y)
        .map(|(&a, &yi)| penalty(status(a, yi) & LOW != 0))
        .collect();

    // i = argmax { −F_t : t ∈ I_up } (ties: the last, as LIBSVM's `>=`).
    // After the first iteration it is found inside the gradient update.
    // Scratch holds −F for `select_i`, then the WSS 2 gains in `select_j`;
    // each pass rewrites it whole before reading it.
    let mut scratch: Vec<f64> = f.iter().map(|&v| -v).collect();
    let (mut gmax, mut i) = select_i(&up_pen, &scratch);
    let mut iterations = 0usize;
    let stop = loop {
        if i == usize::MAX {
            break StopReason::Converged;
        }
        let (gmax2, j) = select_j(
            &f,
            &low_pen,
            rows.row(i),
            &diag,
            diag[i],
            gmax,
            &mut scratch,
        );
        if gmax + gmax2 < eps || j == usize::MAX {
            break StopReason::Converged;
        }
        if iterations >= max_iter {
            break StopReason::MaxIterations;
        }
        iterations += 1;

        let (ki, kj) = rows.two_rows(i, j);
        let (yi, yj) = (y[i], y[j]);
        let (gi, gj) = (yi * f[i], yj * f[j]);
        let quad = diag[i] + diag[j] - 2.0 * ki[j];
        let quad = if quad > 0.0 { quad } else { TAU };
        let (old_ai, old_aj) = (alpha[i], alpha[j]);
        let (ai, aj) = update_pair(old_ai, old_aj, yi != yj, gi, gj, quad, c);
        alpha[i] = ai;
        alpha[j] = aj;
        for (t, a, yt) in [(i, ai, yi), (j, aj, yj)] {
            let st = status(a, yt);
            up_pen[t] = penalty(st & UP != 0);
            low_pen[t] = penalty(st & LOW != 0);
        }
        // F += (y_i Δα_i) K_i + (y_j Δα_j) K_j, and the next i on the way.
        (gmax, i) = update_and_select_i(
            &mut f,
            &mut scratch,
            &up_pen,
            ki,
            kj,
            yi * (ai - old_ai),
            yj * (aj - old_aj),
        );
    };

    // rho, as LIBSVM's calculate_rho, in terms of F = y∘G.
    let (mut ub, mut lb) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut n_free, mut sum_free) = (0usize, 0.0);
    for ((&a, &yi), &fi) in alpha.iter().zip(y).zip(&f) {
        if a >= c {
            if yi < 0.0 {
                ub = ub.min(fi);
            } else {
                lb = lb.max(fi);
            }
        } else if a <= 0.0 {
            if yi > 0.0 {
                ub = ub.min(fi);
            } else {
                lb = lb.max(fi);
            }
        } else {
            n_free += 1;
            sum_free += fi;
        }
    }
    let rho = if n_free > 0 {
        sum_free / n_free as f64
    } else {
        (ub + lb) / 2.0
    };
    // ½ αᵀQα − eᵀα = ½ Σ α_i (G_i − 1), G_i = y_i F_i.
    let objective = 0.5
        * alpha
            .iter()
            .zip(y)
            .zip(&f)
            .map(|((&a, &yi), &fi)| a * (yi * fi - 1.0))
            .sum::<f64>();
    RawSolution {
        alpha,
        rho,
        objective,
        iterations,
        stop,
    }
}

/// LIBSVM's two-variable update with equal bounds `C_i = C_j = c`:
/// the unconstrained step along the feasible direction, then clipping to the
/// box. `opposite` is `y_i != y_j`; `gi`, `gj` are the gradients `G_i`,
/// `G_j`; `quad` the (positive) curvature.
#[inline]
fn update_pair(
    ai: f64,
    aj: f64,
    opposite: bool,
    gi: f64,
    gj: f64,
    quad: f64,
    c: f64,
) -> (f64, f64) {
    let (mut ai, mut aj) = (ai, aj);
    if opposite {
        let delta = (-gi - gj) / quad;
        let diff = ai - aj;
        ai += delta;
        aj += delta;
        if diff > 0.0 {
            if aj < 0.0 {
                aj = 0.0;
                ai = diff;
            }
        } else if ai < 0.0 {
            ai = 0.0;
            aj = -diff;
        }
        if diff > 0.0 {
            if ai > c {
                ai = c;
                aj = c - diff;
            }
        } else if aj > c {
            aj = c;
            ai = c + diff;
        }
    } else {
        let delta = (gi - gj) / quad;
        let sum = ai + aj;
        ai -= delta;
        aj += delta;
        if sum > c {
            if ai > c {
                ai = c;
                aj = sum - c;
            }
        } else if aj < 0.0 {
            aj = 0.0;
            ai = sum;
        }
        if sum > c {
            if aj > c {
                aj = c;
                ai = sum - c;
            }
        } else if ai < 0.0 {
            ai = 0.0;
            aj = sum;
        }
    }
    (ai, aj)
}

/// Turn an arbitrary initial `alpha` into a feasible one for labels `y`
/// and box `c`, deterministically: non-finite entries become 0, every entry
/// is clipped to `[0, c]`; then, if the two classes' sums differ by more
/// than rounding (`1e-12` of the total), the heavier class's alphas are
/// reduced in index order — each by as much as it has, until the sums are
/// equal. Alphas that are not touched keep their bound status, which a
/// proportional rescale would destroy (`C·(1 − 1e-16)` is no longer at the
/// bound).
pub(crate) fn repair_warm_start(alpha: &[f64], y: &[f64], c: f64) -> Vec<f64> {
    let mut a: Vec<f64> = alpha
        .iter()
        .map(|&v| if v.is_finite() { v.clamp(0.0, c) } else { 0.0 })
        .collect();
    let (mut pos, mut neg) = (0.0, 0.0);
    for (&ai, &yi) in a.iter().zip(y) {
        if yi > 0.0 {
            pos += ai;
        } else {
            neg += ai;
        }
    }
    let excess = pos - neg;
    if excess.abs() <= 1e-12 * (pos + neg) {
        return a;
    }
    let heavy = excess.signum();
    let mut left = excess.abs();
    for (ai, &yi) in a.iter_mut().zip(y) {
        if left <= 0.0 {
            break;
        }
        if yi == heavy && *ai > 0.0 {
            let d = ai.min(left);
            *ai -= d;
            left -= d;
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repair_makes_any_start_feasible() {
        let y = [1.0, 1.0, -1.0, -1.0, 1.0];
        let a = repair_warm_start(&[3.0, f64::NAN, 20.0, -1.0, 1.0], &y, 10.0);
        // Clipped: [3, 0, 10, 0, 1]; pos = 4, neg = 10 -> take 6 off index 2.
        assert_eq!(a, vec![3.0, 0.0, 4.0, 0.0, 1.0]);
        let s: f64 = a.iter().zip(&y).map(|(a, y)| a * y).sum();
        assert_eq!(s, 0.0);
        let a = repair_warm_start(&[3.0, 2.0, 1.0, 0.5], &[1.0, 1.0, -1.0, -1.0], 10.0);
        assert_eq!(a, vec![0.0, 1.5, 1.0, 0.5]);
        // A rounding-level imbalance is left alone (bounds stay exact).
        let a = repair_warm_start(&[10.0, 10.0 - 1e-15], &[1.0, -1.0], 10.0);
        assert_eq!(a, vec![10.0, 10.0 - 1e-15]);
        // One side empty: everything goes to zero.
        assert_eq!(
            repair_warm_start(&[1.0, 2.0, 0.0], &[1.0, 1.0, -1.0], 10.0),
            vec![0.0, 0.0, 0.0]
        );
    }

    #[test]
    fn flags_follow_libsvm_sets() {
        // y = +1: at 0 it may only go up; at C only down.
        assert_eq!(flags(0.0, 1.0, 1.0), UP);
        assert_eq!(flags(1.0, 1.0, 1.0), LOW);
        assert_eq!(flags(0.0, 1.0, -1.0), LOW);
        assert_eq!(flags(1.0, 1.0, -1.0), UP);
        assert_eq!(flags(0.5, 1.0, -1.0), UP | LOW);
    }
}

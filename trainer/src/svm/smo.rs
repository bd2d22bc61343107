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
//! through an index list turns every inner loop into a gather. At the sizes
//! this project trains (n ≈ 200–2000, 4-D) the solver is already faster than
//! LIBSVM with shrinking on (see the `smo` bench), so the complexity did not
//! pay.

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

/// Run SMO on `rows` with labels `y` (±1.0), box `c`, tolerance `eps`, at
/// most `max_iter` iterations, from the feasible start `alpha` (all zeros
/// for a cold start; `0 ≤ α ≤ c`, `Σ y α = 0`).
pub(crate) fn solve<R: KernelRows>(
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
    let mut status: Vec<u8> = alpha
        .iter()
        .zip(y)
        .map(|(&a, &yi)| flags(a, c, yi))
        .collect();

    let mut iterations = 0usize;
    let stop = loop {
        // i = argmax { −F_t : t ∈ I_up } (ties: the last, as LIBSVM's `>=`).
        let mut gmax = f64::NEG_INFINITY;
        let mut i = usize::MAX;
        for (t, (&ft, &st)) in f.iter().zip(&status).enumerate() {
            if st & UP != 0 && -ft >= gmax {
                gmax = -ft;
                i = t;
            }
        }
        if i == usize::MAX {
            break StopReason::Converged;
        }
        // j: the I_low index with −F_j < −F_i that decreases the objective
        // most under a second-order model.
        let ki = rows.row(i);
        let di = diag[i];
        let mut gmax2 = f64::NEG_INFINITY;
        let mut j = usize::MAX;
        let mut best = f64::INFINITY;
        for (t, ((&ft, &st), (&kit, &dt))) in
            f.iter().zip(&status).zip(ki.iter().zip(&diag)).enumerate()
        {
            if st & LOW != 0 {
                if ft >= gmax2 {
                    gmax2 = ft;
                }
                let grad_diff = gmax + ft;
                if grad_diff > 0.0 {
                    let quad = di + dt - 2.0 * kit;
                    let quad = if quad > 0.0 { quad } else { TAU };
                    let obj_diff = -(grad_diff * grad_diff) / quad;
                    if obj_diff <= best {
                        best = obj_diff;
                        j = t;
                    }
                }
            }
        }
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
        let (mut ai, mut aj) = (old_ai, old_aj);
        if yi != yj {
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
        alpha[i] = ai;
        alpha[j] = aj;
        let si = yi * (ai - old_ai);
        let sj = yj * (aj - old_aj);
        for ((fk, &a), &b) in f.iter_mut().zip(ki).zip(kj) {
            *fk += si * a + sj * b;
        }
        status[i] = flags(ai, c, yi);
        status[j] = flags(aj, c, yj);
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

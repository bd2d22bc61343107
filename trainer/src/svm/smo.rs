//! The SMO solver for the C-SVC dual, after LIBSVM's `Solver::Solve`.
//!
//! Problem: minimise `½ αᵀQα − eᵀα` subject to `yᵀα = 0`, `0 ≤ α_i ≤ C`,
//! with `Q_ij = y_i y_j K_ij`.
//!
//! The algorithm is LIBSVM's: second-order working-set selection
//! ([`super::working_set`]; a non-positive curvature is replaced by `TAU =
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
//! solver reads plain rows of `K` through [`KernelRows`]; `Q` never exists.
//!
//! Shrinking is not implemented. LIBSVM's shrinking permutes the kernel's
//! rows in place, which a shared precomputed matrix cannot allow; doing it
//! through an index list turns every inner loop into a gather. On this
//! task's value-stage problems there is little to shrink (the measurements
//! are in `docs/benchmarks.md`, "Shrinking").

use super::kernel_matrix::KernelRows;
use super::working_set::{TAU, Views, flags, padded_len, select_i, select_j, update_and_select_i};
use crate::simd::multiversion;

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The maximal KKT violation fell below `eps`.
    Converged,
    /// The iteration cap was reached first; the solution is feasible but not
    /// optimal to `eps`.
    MaxIterations,
    /// Only one class was present: the model is the constant ±1 and no
    /// optimisation was run.
    SingleClass,
}

impl StopReason {
    /// A short lowercase name (`converged`, `max_iterations`, `single_class`).
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::MaxIterations => "max_iterations",
            StopReason::SingleClass => "single_class",
        }
    }
}

/// The raw result of one solve, in the original index order.
#[derive(Debug, Clone)]
pub(crate) struct RawSolution {
    pub alpha: Vec<f64>,
    /// `F = y∘G` at the solution, as the solver kept it.
    pub f: Vec<f64>,
    pub rho: f64,
    pub objective: f64,
    pub iterations: usize,
    pub stop: StopReason,
}

/// An earlier solve on the first `y.len()` points of the same kernel,
/// whose gradient a warm start continues instead of recomputing it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Earlier<'a> {
    /// Its labels (±1.0).
    pub y: &'a [f64],
    /// Its alphas.
    pub alpha: &'a [f64],
    /// Its `F = y∘G`.
    pub f: &'a [f64],
}

impl Earlier<'_> {
    /// No earlier solve (on no points): the gradient is summed in full.
    const NONE: Earlier<'static> = Earlier {
        y: &[],
        alpha: &[],
        f: &[],
    };
}

multiversion! {
    /// Run SMO on `rows` with labels `y` (±1.0), box `c`, tolerance `eps`,
    /// at most `max_iter` iterations, from the feasible start `alpha` (all
    /// zeros for a cold start; `0 ≤ α ≤ c`, `Σ y α = 0`). With `earlier`,
    /// the start's gradient is continued from that solve's (see
    /// [`continued_gradient`]), else computed as `K(y∘α) − y`.
    ///
    /// The loops are compiled for the widest vector unit `isa` names (the
    /// caller passes [`best_isa`](crate::simd::best_isa)); there is no FMA and every reduction has
    /// a fixed order, so each copy computes the same bits.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve_with<R: KernelRows>(
        isa: Isa,
        rows: &mut R,
        y: &[f64],
        c: f64,
        eps: f64,
        max_iter: usize,
        alpha: Vec<f64>,
        earlier: Option<Earlier<'_>>,
    ) -> RawSolution => solve_body;
}

/// `F = K(y∘α) − y` from an earlier solve's `F'` on the first `n'` points
/// (labels `y'`, alphas `α'`), in `O(changed · n' + n_SV · (n − n'))`
/// instead of `O(n_SV · n)`: on the first `n'` points `F = F' + (y' − y) +
/// Σ_s (y_s α_s − y'_s α'_s) K_s` over the points whose `y α` changed, on
/// the new ones the full sum. Equal to the direct sum up to rounding, and a
/// function of its inputs (fixed order), so a chain of warm starts gives
/// the same bits wherever it is replayed. With no earlier solve
/// ([`Earlier::NONE`], `n' = 0`) it is the direct sum `−y + Σ_s y_s α_s K_s`
/// over the support vectors in index order.
#[inline(always)]
fn continued_gradient<R: KernelRows>(
    rows: &mut R,
    y: &[f64],
    alpha: &[f64],
    e: Earlier<'_>,
) -> Vec<f64> {
    let (n, np) = (y.len(), e.y.len());
    let mut f: Vec<f64> = (0..n)
        .map(|t| match (e.f.get(t), e.y.get(t)) {
            (Some(&ft), Some(&yt)) if yt == y[t] => ft,
            (Some(&ft), Some(&yt)) => ft + (yt - y[t]),
            _ => -y[t],
        })
        .collect();
    for s in 0..n {
        let now = y[s] * alpha[s];
        let before = if s < np { e.y[s] * e.alpha[s] } else { 0.0 };
        let (d_old, d_new) = (now - before, now);
        if d_old == 0.0 && (d_new == 0.0 || np == n) {
            continue;
        }
        let row = rows.row(s);
        let (f_old, f_new) = f.split_at_mut(np);
        if d_old != 0.0 {
            for (ft, &k) in f_old.iter_mut().zip(&row[..np]) {
                *ft += d_old * k;
            }
        }
        if d_new != 0.0 {
            for (ft, &k) in f_new.iter_mut().zip(&row[np..]) {
                *ft += d_new * k;
            }
        }
    }
    f
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solve_body<R: KernelRows>(
    rows: &mut R,
    y: &[f64],
    c: f64,
    eps: f64,
    max_iter: usize,
    mut alpha: Vec<f64>,
    earlier: Option<Earlier<'_>>,
) -> RawSolution {
    let n = y.len();
    debug_assert_eq!(rows.n(), n);
    debug_assert_eq!(alpha.len(), n);
    // The solver's own vectors are padded to whole chunks (see
    // `padded_len`); only the kernel rows have `n` entries.
    let n_pad = padded_len(n);
    let pad = |v: &mut Vec<f64>, x: f64| v.resize(n_pad, x);
    let mut diag: Vec<f64> = (0..n).map(|i| rows.diag(i)).collect();
    // The RBF's diagonal is all ones: `select_j` need not read it.
    let uniform = diag.iter().all(|&d| d == diag[0]);
    pad(&mut diag, 1.0);

    // F = K (y∘α) − y.
    let f = continued_gradient(rows, y, &alpha, earlier.unwrap_or(Earlier::NONE));
    let status = |a: f64, yi: f64| flags(a, c, yi);
    let mut views = Views::new(&f, |t| status(alpha[t], y[t]), n_pad);
    drop(f);

    // i = argmax { −F_t : t ∈ I_up } (ties: the last, as LIBSVM's `>=`).
    // After the first iteration it is found inside the gradient update.
    let (mut gmax, mut i) = select_i(&views, n);
    // The approximate WSS 2 gains of `select_j`.
    let mut scratch = vec![0.0; n_pad];
    let mut iterations = 0usize;
    let stop = loop {
        if i == usize::MAX {
            break StopReason::Converged;
        }
        let (gmax2, j) = select_j(
            &views.fl,
            rows.row(i),
            &diag,
            uniform,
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
        let (fi, fj) = (views.f(i), views.f(j));
        let (gi, gj) = (yi * fi, yj * fj);
        let quad = diag[i] + diag[j] - 2.0 * ki[j];
        let quad = if quad > 0.0 { quad } else { TAU };
        let (old_ai, old_aj) = (alpha[i], alpha[j]);
        let (ai, aj) = update_pair(old_ai, old_aj, yi != yj, gi, gj, quad, c);
        alpha[i] = ai;
        alpha[j] = aj;
        views.set(i, fi, status(ai, yi));
        views.set(j, fj, status(aj, yj));
        // F += (y_i Δα_i) K_i + (y_j Δα_j) K_j, and the next i on the way.
        (gmax, i) = update_and_select_i(
            &mut views.fu,
            &mut views.fl,
            ki,
            kj,
            yi * (ai - old_ai),
            yj * (aj - old_aj),
        );
    };
    let f: Vec<f64> = (0..n).map(|t| views.f(t)).collect();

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
        f,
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
    use crate::simd::Isa;
    use crate::test_support::splitmix64 as stream;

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
    fn every_instruction_set_solves_to_the_same_bits() {
        use crate::svm::{KernelMatrix, Points};
        let mut next = stream(21);
        for n in [7usize, 64, 301] {
            let data: Vec<f64> = (0..4 * n)
                .map(|_| (next() % 2000) as f64 / 1000.0)
                .collect();
            let pts = Points::new(4, data).expect("points");
            let k = KernelMatrix::rbf(&pts, 2.0).expect("kernel");
            let y: Vec<f64> = (0..n)
                .map(|_| if next().is_multiple_of(3) { 1.0 } else { -1.0 })
                .collect();
            let cold = vec![0.0; n];
            let first = solve_body(&mut &k, &y, 10.0, 1e-3, 100_000, cold.clone(), None);
            assert!(first.iterations > 0);
            // A cold solve, and one continued from it with every third
            // label flipped (the continued gradient).
            let y2: Vec<f64> = y
                .iter()
                .enumerate()
                .map(|(t, &l)| if t % 3 == 0 { -l } else { l })
                .collect();
            let earlier = Earlier {
                y: &y,
                alpha: &first.alpha,
                f: &first.f,
            };
            let start = repair_warm_start(&first.alpha, &y2, 10.0);
            let cases = [(&y, cold.clone(), None), (&y2, start, Some(earlier))];
            for (labels, alpha, from) in cases {
                let run = |isa: Isa| {
                    solve_with(
                        isa,
                        &mut &k,
                        labels,
                        10.0,
                        1e-3,
                        100_000,
                        alpha.clone(),
                        from,
                    )
                };
                let base = solve_body(&mut &k, labels, 10.0, 1e-3, 100_000, alpha.clone(), from);
                let same = |r: &RawSolution| {
                    r.iterations == base.iterations
                        && r.alpha == base.alpha
                        && r.f == base.f
                        && r.rho.to_bits() == base.rho.to_bits()
                        && r.objective.to_bits() == base.objective.to_bits()
                };
                #[cfg(target_arch = "x86_64")]
                for (isa, name, has) in [
                    (
                        Isa::Avx2,
                        "AVX2",
                        std::arch::is_x86_feature_detected!("avx2"),
                    ),
                    (
                        Isa::Avx512,
                        "AVX-512",
                        std::arch::is_x86_feature_detected!("avx512f"),
                    ),
                ] {
                    if has {
                        assert!(same(&run(isa)), "{name}, n = {n}");
                    }
                }
                assert!(same(&run(Isa::Baseline)), "baseline, n = {n}");
            }
        }
    }
}

//! Working-set selection for the SMO solver: LIBSVM's second-order rule
//! ("WSS 2", Fan, Chen & Lin 2005), over the gradient as the solver keeps it.
//!
//! The solver ([`super::smo`]) keeps `F = y∘G` as two vectors ([`Views`]):
//! `−F` on `I_up` and `F` on `I_low`, `−∞` outside each set, so the
//! selections read one vector each and no set masks. Each iteration is two
//! vectorised O(n) passes over whole chunks of `LANES` values (the solver's
//! own vectors are padded; the kernel rows' last partial chunk is copied
//! into a padded one):
//!
//! 1. [`select_j`]: `G_max2` and every WSS 2 gain, with the division done as
//!    an f32 reciprocal (a third of the cost of an f64 division), then the
//!    exact f64 gain only for the few indices within the approximation's
//!    error of the maximum. The chosen `j` is provably LIBSVM's (see
//!    [`select_j`]). An RBF kernel's diagonal is all ones, and is then not
//!    read.
//! 2. [`update_and_select_i`]: the gradient update of both views and the
//!    next `i`'s maximum in one pass, then a backward search for its last
//!    index.
//!
//! Every selection is exactly LIBSVM's sequential scan with its `>=`/`<=`
//! tie rule (tested against plain scans, ties and near-ties included), so
//! the iterations, and the results, are the same bits as a plain
//! implementation of the same arithmetic.

/// LIBSVM's replacement for a non-positive curvature.
pub(super) const TAU: f64 = 1e-12;

/// Membership of index `t` in `I_up` (it may move "up": `y_t α_t` can grow).
pub(super) const UP: u8 = 1;
/// Membership in `I_low`.
pub(super) const LOW: u8 = 2;

/// Set membership from the bound status of `alpha` for label `y`.
#[inline]
pub(super) fn flags(alpha: f64, c: f64, y: f64) -> u8 {
    if alpha >= c {
        if y > 0.0 { LOW } else { UP }
    } else if alpha <= 0.0 {
        if y > 0.0 { UP } else { LOW }
    } else {
        UP | LOW
    }
}

/// Width of the lane arrays in the reductions: independent accumulators
/// that the compiler turns into vector instructions (a `>=` select is a
/// vector compare and blend).
const LANES: usize = 32;

/// The length of the solver's own vectors for `n` points: whole chunks,
/// the pad holding values that are never chosen and never change (`F = 0`,
/// `−∞` penalties, `K_tt = 1`).
#[inline]
pub(super) fn padded_len(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// Splits `n` into the whole chunks and the length of the partial tail.
#[inline(always)]
fn split(n: usize) -> (usize, usize) {
    let full = n - n % LANES;
    (full, n - full)
}

/// The tail `x[full..]` copied into a chunk, padded with `pad`.
#[inline(always)]
fn padded(x: &[f64], full: usize, pad: f64) -> [f64; LANES] {
    let mut c = [pad; LANES];
    let t = &x[full..];
    c[..t.len()].copy_from_slice(t);
    c
}

/// One chunk of [`update_and_select_i`]: `Δ = si·a + sj·b`, `fu −= Δ`,
/// `fl += Δ`, then the lane maxima of `fu` (the next `i`'s candidates)
/// into `mx`.
#[inline(always)]
fn update_chunk(
    fu: &mut [f64; LANES],
    fl: &mut [f64; LANES],
    ac: &[f64; LANES],
    bc: &[f64; LANES],
    si: f64,
    sj: f64,
    mx: &mut [f64; LANES],
) {
    for l in 0..LANES {
        let d = si * ac[l] + sj * bc[l];
        let u = fu[l] - d;
        fu[l] = u;
        fl[l] += d;
        mx[l] = if u > mx[l] { u } else { mx[l] };
    }
}

/// The gradient update `F += si·a + sj·b` (LIBSVM's `G[k] += Q_i[k]Δα_i +
/// Q_j[k]Δα_j`) over the `n = a.len()` points, on the solver's two views of
/// `F` (see [`Views`]; padded to whole chunks, see [`padded_len`]), and the
/// next `i = argmax_t { −F_t : t ∈ I_up }` (ties: the last index, as
/// LIBSVM's `>=`) with its value `G_max`; `i = usize::MAX` if `I_up` is
/// empty (every candidate is `−∞`). The maximum is taken in the update pass
/// (lane maxima: vector max instructions); the index by a backward search
/// for the last entry of `fu` equal to it, which usually stops after a few
/// chunks.
#[inline(always)]
pub(super) fn update_and_select_i(
    fu: &mut [f64],
    fl: &mut [f64],
    a: &[f64],
    b: &[f64],
    si: f64,
    sj: f64,
) -> (f64, usize) {
    let n = a.len();
    let (full, rest) = split(n);
    let mut mx = [f64::NEG_INFINITY; LANES];
    for (((uc, lc), ac), bc) in fu[..full]
        .chunks_exact_mut(LANES)
        .zip(fl[..full].chunks_exact_mut(LANES))
        .zip(a.chunks_exact(LANES))
        .zip(b.chunks_exact(LANES))
    {
        let (uc, lc, ac, bc) = (lanes_mut(uc), lanes_mut(lc), lanes(ac), lanes(bc));
        update_chunk(uc, lc, ac, bc, si, sj, &mut mx);
    }
    if rest > 0 {
        // The solver's own vectors are padded (`−∞`); the kernel rows'
        // tails are, here: a = b = 0 leaves the pad alone.
        let r = full..full + LANES;
        let (uc, lc) = (lanes_mut(&mut fu[r.clone()]), lanes_mut(&mut fl[r]));
        let (ac, bc) = (padded(a, full, 0.0), padded(b, full, 0.0));
        update_chunk(uc, lc, &ac, &bc, si, sj, &mut mx);
    }
    let mut gmax = f64::NEG_INFINITY;
    for m in mx {
        gmax = if m > gmax { m } else { gmax };
    }
    if gmax == f64::NEG_INFINITY {
        return (gmax, usize::MAX);
    }
    if let Some(t) = (full..n).rev().find(|&t| fu[t] == gmax) {
        return (gmax, t);
    }
    for (c, uc) in fu[..full].chunks_exact(LANES).enumerate().rev() {
        let uc = lanes(uc);
        let mut any = false;
        for &u in uc {
            any |= u == gmax;
        }
        if any {
            let l = (0..LANES).rev().find(|&l| uc[l] == gmax).unwrap_or(0);
            return (gmax, c * LANES + l);
        }
    }
    (gmax, usize::MAX)
}

/// A chunk of exactly `LANES` values as an array (the chunks come from
/// `chunks_exact(LANES)`, so the conversion cannot fail).
#[inline(always)]
fn lanes<T>(c: &[T]) -> &[T; LANES] {
    c.try_into()
        .expect("chunks_exact(LANES) yields LANES values")
}

/// [`lanes`] for a mutable chunk.
#[inline(always)]
fn lanes_mut(c: &mut [f64]) -> &mut [f64; LANES] {
    c.try_into()
        .expect("chunks_exact_mut(LANES) yields LANES values")
}

/// The first `i` of a solve: `argmax_t { −F_t : t ∈ I_up }`, as in
/// [`update_and_select_i`] without an update.
#[inline(always)]
pub(super) fn select_i(views: &Views, n: usize) -> (f64, usize) {
    let zeros = vec![0.0; n];
    let (mut fu, mut fl) = (views.fu.clone(), views.fl.clone());
    update_and_select_i(&mut fu, &mut fl, &zeros, &zeros, 0.0, 0.0)
}

/// One chunk of [`select_j`]'s first pass: `G_max2` candidates into
/// `low`, the approximate gains into `out` and their lane maxima into
/// `best`. `dt(l)` is lane `l`'s `K_tt`: a read of the diagonal, or, for a
/// kernel whose diagonal is one value (the RBF's 1), that constant, so the
/// diagonal is not read (same bits).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn select_j_chunk(
    lc: &[f64; LANES],
    kc: &[f64; LANES],
    dt: impl Fn(usize) -> f64,
    di: f64,
    gmax: f64,
    low: &mut [f64; LANES],
    best: &mut [f64; LANES],
    out: &mut [f64; LANES],
) {
    for l in 0..LANES {
        let fl = lc[l];
        low[l] = if fl > low[l] { fl } else { low[l] };
        let a = approx_gain(gmax + fl, wss2_recip(di, dt(l), kc[l]));
        best[l] = if a > best[l] { a } else { best[l] };
        out[l] = a;
    }
}

/// Relative error bound of [`approx_gain`] against [`wss2_gain`]
/// (the true bound is `2⁻²³ + 2⁻⁵²` ≈ 1.2e-7; this leaves room).
const APPROX_GAIN_REL: f64 = 1e-6;

/// The f32 reciprocal of WSS 2's curvature `q = K_ii + K_tt − 2K_it` (or
/// `TAU` if that is not positive): `q` rounded to f32, then `1/q` in f32,
/// so within `2⁻²³` of `1/q`. An f32 division of eight lanes costs about a
/// third of an f64 division of eight lanes, and the exact division is then
/// needed only for the few indices close to the maximum.
#[inline(always)]
fn wss2_recip(di: f64, dt: f64, kit: f64) -> f32 {
    let q = di + dt - 2.0 * kit;
    let q = if q > 0.0 { q } else { TAU };
    1.0f32 / (q as f32)
}

/// [`wss2_gain`] with the division replaced by the reciprocal `r` of
/// [`wss2_recip`]: the same `grad_diff²` (f64) times `r`, so within
/// `APPROX_GAIN_REL` of the exact gain, and `−1` exactly where the exact
/// gain is `−1`.
#[inline(always)]
fn approx_gain(gd: f64, r: f32) -> f64 {
    if gd > 0.0 {
        (gd * gd) * f64::from(r)
    } else {
        -1.0
    }
}

/// WSS 2's choice of `j` given `i`, exactly as LIBSVM: over `t ∈ I_low`
/// with `grad_diff = G_max + F_t > 0`, minimise `−grad_diff² / quad_t`
/// (ties: the last index), `quad_t = K_ii + K_tt − 2K_it`, or `TAU` if that
/// is not positive. Returns `(G_max2, j)` with `G_max2 = max_{t ∈ I_low}
/// F_t`; `j = usize::MAX` if there is no candidate. `fl` is `F` on `I_low`
/// and `−∞` elsewhere (see [`Views`]), `ki` row `i` (`n = ki.len()`); `fl`,
/// `diag` and `scratch` are padded to whole chunks (see [`padded_len`]).
///
/// Two passes, and the same `j` as one exact pass: the first computes
/// every gain approximately ([`approx_gain`], relative error below
/// `APPROX_GAIN_REL`) into `scratch` and their maximum `M`. The exact
/// maximiser's approximate gain is at least `M·(1−δ)/(1+δ)`, so the second
/// pass computes the exact gain ([`wss2_gain`], bit for bit LIBSVM's
/// expression) only where the approximate one reaches `M·(1 − 4δ)` and
/// takes the last index of the largest exact gain among those.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn select_j(
    fl: &[f64],
    ki: &[f64],
    diag: &[f64],
    uniform: bool,
    di: f64,
    gmax: f64,
    scratch: &mut [f64],
) -> (f64, usize) {
    let n = ki.len();
    let (full, rest) = split(n);
    let mut low = [f64::NEG_INFINITY; LANES];
    let mut best = [f64::NEG_INFINITY; LANES];
    if uniform {
        for ((lc, kc), oc) in fl[..full]
            .chunks_exact(LANES)
            .zip(ki.chunks_exact(LANES))
            .zip(scratch[..full].chunks_exact_mut(LANES))
        {
            let (lc, kc, oc) = (lanes(lc), lanes(kc), lanes_mut(oc));
            select_j_chunk(lc, kc, |_| di, di, gmax, &mut low, &mut best, oc);
        }
    } else {
        for (((lc, kc), dc), oc) in fl[..full]
            .chunks_exact(LANES)
            .zip(ki.chunks_exact(LANES))
            .zip(diag.chunks_exact(LANES))
            .zip(scratch[..full].chunks_exact_mut(LANES))
        {
            let (lc, kc, dc, oc) = (lanes(lc), lanes(kc), lanes(dc), lanes_mut(oc));
            select_j_chunk(lc, kc, |l| dc[l], di, gmax, &mut low, &mut best, oc);
        }
    }
    if rest > 0 {
        // Padded vectors: `−∞` in `fl` makes the pad no candidate (gain
        // −1) and leaves `G_max2` alone; the row's tail is padded here.
        let r = full..full + LANES;
        let (lc, dc) = (lanes(&fl[r.clone()]), lanes(&diag[r.clone()]));
        let kc = padded(ki, full, 0.0);
        let oc = lanes_mut(&mut scratch[r]);
        select_j_chunk(lc, &kc, |l| dc[l], di, gmax, &mut low, &mut best, oc);
    }
    let mut gmax2 = f64::NEG_INFINITY;
    for m in low {
        gmax2 = if m > gmax2 { m } else { gmax2 };
    }
    let mut m = f64::NEG_INFINITY;
    for b in best {
        m = if b > m { b } else { m };
    }
    if m < 0.0 {
        return (gmax2, usize::MAX);
    }
    let threshold = m * (1.0 - 4.0 * APPROX_GAIN_REL);
    let (mut top, mut j) = (f64::NEG_INFINITY, usize::MAX);
    for (c, sc) in scratch.chunks_exact(LANES).enumerate() {
        let sc = lanes(sc);
        let mut any = false;
        for &a in sc {
            any |= a >= threshold;
        }
        if !any {
            continue;
        }
        for (l, &a) in sc.iter().enumerate() {
            if a >= threshold {
                let t = c * LANES + l;
                let g = wss2_gain(gmax, fl[t], di, diag[t], ki[t]);
                if g >= top {
                    top = g;
                    j = t;
                }
            }
        }
    }
    (gmax2, j)
}

/// WSS 2's gain of candidate `t`: `grad_diff² / quad_t` with `grad_diff =
/// G_max + F_t` (`fl` is `F_t`, or `−∞` outside `I_low`), or `−1` when `t`
/// is not a candidate (`grad_diff ≤ 0`, which includes `t ∉ I_low`).
#[inline(always)]
fn wss2_gain(gmax: f64, fl: f64, di: f64, dt: f64, kit: f64) -> f64 {
    let gd = gmax + fl;
    let q = di + dt - 2.0 * kit;
    let q = if q > 0.0 { q } else { TAU };
    if gd > 0.0 { (gd * gd) / q } else { -1.0 }
}

/// The solver's gradient, `F = y∘G`, kept as the two vectors the
/// selections read: `fu_t = −F_t` for `t ∈ I_up`, `fl_t = F_t` for `t ∈
/// I_low`, `−∞` outside the set (and in the pad). A step adds `Δ` to `fl`
/// and subtracts it from `fu` (`(−F) − Δ` is `−(F + Δ)` exactly), so the
/// selections need no set masks; every point is in `I_up` or `I_low`, so
/// `F_t` is always one of the two.
pub(super) struct Views {
    pub(super) fu: Vec<f64>,
    pub(super) fl: Vec<f64>,
}

impl Views {
    /// The views of `f` (`n` values) for the sets of `status`, padded.
    pub(super) fn new(f: &[f64], status: impl Fn(usize) -> u8, n_pad: usize) -> Views {
        let mut v = Views {
            fu: vec![f64::NEG_INFINITY; n_pad],
            fl: vec![f64::NEG_INFINITY; n_pad],
        };
        for (t, &ft) in f.iter().enumerate() {
            v.set(t, ft, status(t));
        }
        v
    }

    /// `F_t`.
    #[inline]
    pub(super) fn f(&self, t: usize) -> f64 {
        if self.fl[t] != f64::NEG_INFINITY {
            self.fl[t]
        } else {
            -self.fu[t]
        }
    }

    /// Puts `F_t = ft` into the views for set membership `flags`.
    #[inline]
    pub(super) fn set(&mut self, t: usize, ft: f64, flags: u8) {
        self.fu[t] = if flags & UP != 0 {
            -ft
        } else {
            f64::NEG_INFINITY
        };
        self.fl[t] = if flags & LOW != 0 {
            ft
        } else {
            f64::NEG_INFINITY
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::splitmix64 as stream;
    /// A view of `f` as the solver keeps it (see `Views`): `sign·f_t` where
    /// the set's penalty is 0, `−∞` elsewhere and in the pad.
    fn view(f: &[f64], pen: &[f64], sign: f64) -> Vec<f64> {
        let mut v: Vec<f64> = f
            .iter()
            .zip(pen)
            .map(|(&x, &p)| {
                if p == 0.0 {
                    sign * x
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        v.resize(padded_len(f.len()), f64::NEG_INFINITY);
        v
    }

    /// `select_j` on the padded diagonal, with `K_ii = 1`.
    fn select_j_padded(fl: &[f64], ki: &[f64], diag: &[f64], gmax: f64) -> (f64, usize) {
        let n = ki.len();
        let mut dp = diag.to_vec();
        dp.resize(padded_len(n), 1.0);
        let mut scratch = vec![0.0; padded_len(n)];
        let uniform = diag.iter().all(|&d| d == 1.0);
        let a = select_j(fl, ki, &dp, false, 1.0, gmax, &mut scratch);
        if uniform {
            let b = select_j(fl, ki, &dp, true, 1.0, gmax, &mut scratch);
            assert!(
                a.0.to_bits() == b.0.to_bits() && a.1 == b.1,
                "uniform diagonal"
            );
        }
        a
    }

    /// LIBSVM's sequential scans, written plainly: `i` maximises `−G` over
    /// `I_up` with `>=`; `j` minimises `−grad_diff²/quad` with `<=` over
    /// `I_low` where `grad_diff > 0`.
    fn reference_i(f: &[f64], up_pen: &[f64]) -> (f64, usize) {
        let (mut gmax, mut i) = (f64::NEG_INFINITY, usize::MAX);
        for t in 0..f.len() {
            if up_pen[t] == 0.0 && -f[t] >= gmax {
                gmax = -f[t];
                i = t;
            }
        }
        (gmax, i)
    }

    fn reference_j(
        f: &[f64],
        low_pen: &[f64],
        ki: &[f64],
        diag: &[f64],
        di: f64,
        gmax: f64,
    ) -> (f64, usize) {
        let (mut gmax2, mut j, mut obj_min) = (f64::NEG_INFINITY, usize::MAX, f64::INFINITY);
        for t in 0..f.len() {
            if low_pen[t] != 0.0 {
                continue;
            }
            gmax2 = gmax2.max(f[t]);
            let gd = gmax + f[t];
            if gd > 0.0 {
                let q = di + diag[t] - 2.0 * ki[t];
                let q = if q > 0.0 { q } else { TAU };
                let obj = -(gd * gd) / q;
                if obj <= obj_min {
                    obj_min = obj;
                    j = t;
                }
            }
        }
        (gmax2, j)
    }

    /// Vectors with many exact ties (values from small sets), every length
    /// from 0 to 3 chunks and beyond (so every tail), kernel entries of 1
    /// (curvature 0, replaced by `TAU`), near-ties within the
    /// approximation's error, and empty sets.
    #[test]
    fn selections_equal_libsvm_scans_exactly() {
        let mut next = stream(11);
        let mut checked = 0;
        for case in 0..3000 {
            let n = (case % (3 * LANES + 5)) + usize::from(case.is_multiple_of(7)) * 200;
            let levels = 1 + (case % 5) as u64 * 3;
            let mut val = |scale: f64| ((next() % levels) as f64 - (levels / 2) as f64) * scale;
            let f: Vec<f64> = (0..n).map(|_| val(0.25)).collect();
            let near = case.is_multiple_of(3);
            let f: Vec<f64> = f
                .iter()
                .map(|&x| {
                    if near {
                        x * (1.0 + 1e-9 * (next() % 3) as f64)
                    } else {
                        x
                    }
                })
                .collect();
            let pen = |next: &mut dyn FnMut() -> u64, p: u64| {
                if next() % 100 < p {
                    f64::NEG_INFINITY
                } else {
                    0.0
                }
            };
            let p_out = [0, 30, 90, 100][case % 4];
            let up: Vec<f64> = (0..n).map(|_| pen(&mut next, p_out)).collect();
            let low: Vec<f64> = (0..n).map(|_| pen(&mut next, p_out)).collect();
            let ki: Vec<f64> = (0..n)
                .map(|_| [1.0, 0.5, 0.25, 0.9999999999999, 0.0][(next() % 5) as usize])
                .collect();
            let diag = vec![1.0; n];
            let (gmax, i) = reference_i(&f, &up);
            let (mut fu, mut fl) = (view(&f, &up, -1.0), view(&f, &low, 1.0));
            let zeros = vec![0.0; n];
            let (fu0, fl0) = (fu.clone(), fl.clone());
            let got = update_and_select_i(&mut fu, &mut fl, &zeros, &zeros, 0.0, 0.0);
            assert!(fu == fu0 && fl == fl0, "no change with zero steps");
            assert_eq!(got.1, i, "i, case {case}");
            if i != usize::MAX {
                assert_eq!(got.0, gmax, "G_max, case {case}");
            }
            if i == usize::MAX {
                continue;
            }
            let want = reference_j(&f, &low, &ki, &diag, 1.0, gmax);
            let got = select_j_padded(&fl, &ki, &diag, gmax);
            assert_eq!(got.1, want.1, "j, case {case}");
            assert!(
                got.0 == want.0,
                "G_max2, case {case}: {} vs {}",
                got.0,
                want.0
            );
            checked += 1;
        }
        assert!(checked > 1000, "enough cases with an i: {checked}");
    }

    /// Gains equal to within 1e-8, far below the f32 reciprocal's error, on
    /// curvatures that all differ: the approximate ranking is then a coin
    /// toss, and only the exact second pass gives LIBSVM's `j`.
    #[test]
    fn near_equal_gains_are_resolved_exactly() {
        let mut next = stream(3);
        let mut unit = move || (next() >> 11) as f64 / (1u64 << 53) as f64;
        for case in 0..500 {
            let n = 40 + case % 70;
            let gmax = 0.5;
            let ki: Vec<f64> = (0..n).map(|_| 0.9 * unit()).collect();
            let diag = vec![1.0; n];
            let big = 3.0;
            let f: Vec<f64> = ki
                .iter()
                .map(|&k| {
                    let q = 1.0 + 1.0 - 2.0 * k;
                    -gmax + (big * q).sqrt() * (1.0 + 1e-8 * (unit() - 0.5))
                })
                .collect();
            let low = vec![0.0; n];
            let want = reference_j(&f, &low, &ki, &diag, 1.0, gmax);
            let got = select_j_padded(&view(&f, &low, 1.0), &ki, &diag, gmax);
            assert_eq!(got, want, "case {case}");
        }
    }

    #[test]
    fn the_update_pass_adds_both_rows() {
        let mut next = stream(5);
        for n in [0, 1, 31, 32, 33, 100] {
            let r = |next: &mut dyn FnMut() -> u64| (next() % 1000) as f64 / 999.0;
            let f: Vec<f64> = (0..n).map(|_| r(&mut next) - 0.5).collect();
            let a: Vec<f64> = (0..n).map(|_| r(&mut next)).collect();
            let b: Vec<f64> = (0..n).map(|_| r(&mut next)).collect();
            let all = vec![0.0; n];
            let (mut fu, mut fl) = (view(&f, &all, -1.0), view(&f, &all, 1.0));
            update_and_select_i(&mut fu, &mut fl, &a, &b, 0.3, -1.7);
            assert!(
                fu[n..]
                    .iter()
                    .chain(&fl[n..])
                    .all(|&x| x == f64::NEG_INFINITY),
                "the pad stays -inf"
            );
            for t in 0..n {
                let x = f[t] + (0.3 * a[t] + -1.7 * b[t]);
                assert_eq!(fl[t].to_bits(), x.to_bits());
                assert_eq!(fu[t], -x);
            }
        }
    }

    /// The compiled copies (baseline SSE2, AVX2, AVX-512 where the CPU has
    /// them) give the same bits: same iterations, alphas, rho, objective.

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

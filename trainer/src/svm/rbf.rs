//! The RBF kernel `K(x, y) = exp(−gamma ‖x − y‖²)`: its portable `exp`,
//! one value ([`rbf`]) and whole rows ([`rbf_row_into`]), compiled for the
//! widest vector unit the CPU has.
//!
//! Every kernel value is computed as `exp(-gamma · Σ_d (x_d − y_d)²)` with
//! the sum in coordinate order, so `K_ij` and `K_ji` are bitwise equal, a
//! row equals the values one by one, and a grown matrix is bitwise equal to
//! one built from scratch.

use crate::simd::{best_isa, multiversion};

/// Squared Euclidean distance, summed in coordinate order.
#[inline]
pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// `exp(x)` for `x ≤ 0`, branch-free so that loops over it vectorise.
///
/// Range reduction `x = k ln2 + r`, `|r| ≤ ln2/2` (Cody–Waite, fdlibm's
/// split of ln 2), the degree-13 Taylor polynomial of `exp(r)` (truncation
/// error below 1e-17) evaluated by Estrin's scheme (a short dependency
/// chain), and `2^k` assembled in the exponent bits. Relative error below
/// 1e-15 (tested against `f64::exp`). Results below
/// `exp(-708)` ≈ 3e-308 are flushed to 0. Only IEEE multiplies and adds in a
/// fixed order, no FMA: the same bits whatever vector width the loop is
/// compiled for.
#[inline(always)]
pub(crate) fn exp_neg(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    const LN2_HI: f64 = 0.693_147_180_369_123_8; // 0x3fe62e42fee00000, low 32 bits zero
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10; // 0x3dea39ef35793c76
    const C: [f64; 14] = {
        let mut c = [1.0; 14];
        let mut k = 1;
        while k < 14 {
            c[k] = c[k - 1] / k as f64;
            k += 1;
        }
        c
    };
    let xc = if x < -708.0 { -708.0 } else { x };
    let t = xc * std::f64::consts::LOG2_E + SHIFT;
    let kf = t - SHIFT;
    let r = (xc - kf * LN2_HI) - kf * LN2_LO;
    let (r2, r4) = (r * r, r * r * (r * r));
    let r8 = r4 * r4;
    let q0 = (C[0] + C[1] * r) + r2 * (C[2] + C[3] * r);
    let q1 = (C[4] + C[5] * r) + r2 * (C[6] + C[7] * r);
    let q2 = (C[8] + C[9] * r) + r2 * (C[10] + C[11] * r);
    let q3 = C[12] + C[13] * r;
    let p = (q0 + r4 * q1) + r8 * (q2 + r4 * q3);
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let scale = f64::from_bits((k.wrapping_add(1023) as u64) << 52);
    if x < -708.0 { 0.0 } else { p * scale }
}

/// `exp(-gamma ‖a − b‖²)`.
#[inline]
pub fn rbf(a: &[f64], b: &[f64], gamma: f64) -> f64 {
    exp_neg(-gamma * dist2(a, b))
}

/// The body of [`rbf_row_into`]; inlined into one copy per instruction set.
#[inline(always)]
fn rbf_row_body(x: &[f64], points: &[f64], dim: usize, gamma: f64, out: &mut [f64]) {
    if let &[x0, x1, x2, x3] = x {
        for (o, p) in out.iter_mut().zip(points.chunks_exact(4)) {
            let (d0, d1, d2, d3) = (x0 - p[0], x1 - p[1], x2 - p[2], x3 - p[3]);
            // Same order as `dist2`'s sum: ((0 + d0²) + d1²) + ...
            *o = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3;
        }
    } else {
        for (o, p) in out.iter_mut().zip(points.chunks_exact(dim)) {
            *o = dist2(x, p);
        }
    }
    for o in out.iter_mut() {
        *o = exp_neg(-gamma * *o);
    }
}

multiversion! {
    /// [`rbf_row_into`] with an explicit instruction set (one the CPU lacks
    /// falls back to the baseline copy).
    pub(crate) fn rbf_row_with(
        isa: Isa,
        x: &[f64],
        points: &[f64],
        dim: usize,
        gamma: f64,
        out: &mut [f64],
    ) => rbf_row_body;
}

/// Fill `out[j] = K(x, points[j])` for every point: the squared distances
/// first (a fixed-width loop for the task's 4-D points), then one
/// vectorised pass of [`exp_neg`], compiled for the widest vector unit the
/// CPU has (AVX-512, AVX2 or the baseline; no FMA, so every copy gives the
/// same bits). Bitwise the same as [`rbf`] per entry.
#[inline]
pub(crate) fn rbf_row_into(x: &[f64], points: &[f64], dim: usize, gamma: f64, out: &mut [f64]) {
    rbf_row_with(best_isa(), x, points, dim, gamma, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Isa;
    use crate::test_support::random_points;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg32;

    #[test]
    fn exp_neg_is_accurate() {
        let mut rng = Pcg32::seed_from_u64(7);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let x: f64 = match k % 3 {
                0 => rng.random_range(-1.0..0.0),
                1 => rng.random_range(-50.0..0.0),
                _ => rng.random_range(-708.0..0.0),
            };
            let (a, b) = (exp_neg(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "max relative error {worst}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-0.0), 1.0);
        assert_eq!(exp_neg(-709.0), 0.0);
        assert_eq!(exp_neg(f64::NEG_INFINITY), 0.0);
        assert!((exp_neg(-1.0) - std::f64::consts::E.recip()).abs() < 1e-16);
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let pts = random_points(1003, 4, 8);
        let p5 = random_points(301, 5, 9);
        let mut isas = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        isas.extend([Isa::Avx2, Isa::Avx512]);
        for (p, gamma) in [(&pts, 5.5), (&p5, 0.01), (&pts, 1e6)] {
            let mut want = vec![0.0; p.len()];
            for (j, o) in want.iter_mut().enumerate() {
                *o = rbf(p.row(7), p.row(j), gamma);
            }
            for &isa in &isas {
                let mut got = vec![0.0; p.len()];
                rbf_row_with(isa, p.row(7), p.as_flat(), p.dim(), gamma, &mut got);
                assert_eq!(got, want, "{isa:?}");
            }
        }
    }
}

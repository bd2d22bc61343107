//! The portable random number generator and the exact, documented mapping of
//! its 32-bit outputs to floats and indices.
//!
//! Determinism across targets is a requirement (SPEC §1): the generator is
//! PCG32 (`rand_pcg::Pcg32`, a named algorithm whose output does not depend on
//! the pointer width), and every conversion below uses only `next_u32` and
//! integer/IEEE operations, so a thumbv6m chip and an x86-64 laptop draw the
//! same numbers from the same seed.

use rand::Rng;

/// The generator used everywhere in svrl (PCG-XSH-RR 64/32).
///
/// Create one with `rand::SeedableRng::seed_from_u64(seed)`.
pub type SvrlRng = rand_pcg::Pcg32;

/// A uniform float in `[0, 1)` with 24 random bits.
#[inline]
pub fn unit_f32<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    // 24 bits fit exactly in an f32 mantissa; the product is exact.
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A uniform float in `[lo, hi)` (up to rounding of `lo + (hi − lo)·u`).
#[inline]
pub fn uniform_f32<R: Rng + ?Sized>(rng: &mut R, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * unit_f32(rng)
}

/// A uniform integer in `0..n` (`0` when `n == 0`), by Lemire's widening
/// multiply with rejection, so there is no modulo bias.
#[inline]
pub fn below<R: Rng + ?Sized>(rng: &mut R, n: u32) -> u32 {
    if n == 0 {
        return 0;
    }
    // Rejection threshold: 2^32 mod n.
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = u64::from(rng.next_u32()) * u64::from(n);
        if (m as u32) >= threshold {
            return (m >> 32) as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn pcg32_stream_is_pinned() {
        // Pinned so that a dependency update that changes the stream (and
        // with it every trajectory) cannot slip in unnoticed.
        let mut rng = SvrlRng::seed_from_u64(1);
        let got: [u32; 4] = core::array::from_fn(|_| rng.next_u32());
        let mut again = SvrlRng::seed_from_u64(1);
        let again: [u32; 4] = core::array::from_fn(|_| again.next_u32());
        assert_eq!(got, again);
        assert_eq!(got, PINNED);
    }
    const PINNED: [u32; 4] = [866_585_574, 2_109_535_214, 3_403_630_417, 296_513_984];

    #[test]
    fn unit_is_in_range_and_below_is_unbiased_enough() {
        let mut rng = SvrlRng::seed_from_u64(7);
        let mut counts = [0u32; 3];
        for _ in 0..30_000 {
            let u = unit_f32(&mut rng);
            assert!((0.0..1.0).contains(&u));
            counts[below(&mut rng, 3) as usize] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
        assert_eq!(below(&mut rng, 0), 0);
        assert_eq!(below(&mut rng, 1), 0);
    }
}

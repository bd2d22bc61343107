//! Seeded test data shared by the unit tests.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

use crate::svm::Points;

/// SplitMix64 from `seed`: a fixed stream of test values.
pub(crate) fn splitmix64(seed: u64) -> impl FnMut() -> u64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// `n` points of dimension `dim`, uniform in `[−2, 2)` per coordinate.
pub(crate) fn random_points(n: usize, dim: usize, seed: u64) -> Points {
    let mut rng = Pcg32::seed_from_u64(seed);
    let data = (0..n * dim).map(|_| rng.random_range(-2.0..2.0)).collect();
    Points::new(dim, data).expect("finite coordinates")
}

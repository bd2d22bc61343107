//! Helpers shared by the test modules: fixtures, parameters, seeded data.

use std::path::{Path, PathBuf};

use svrl_trainer::learn::{LearnParams, ValidParams};

/// A file or directory under `trainer/fixtures/`.
pub fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(rel)
}

/// The SPEC's parameters, validated.
pub fn params() -> ValidParams {
    LearnParams::default()
        .validate()
        .expect("defaults are valid")
}

/// SplitMix64 from `seed`: a fixed stream of test values.
pub fn splitmix64(seed: u64) -> impl FnMut() -> u64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

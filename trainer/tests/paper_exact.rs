//! The paper-exact mode pinned (see `fixtures/paper-exact/README.md`): 30
//! seeded trials of learning give exactly the committed model bytes, the
//! same steps per trial and the same decision functions, so no change can
//! alter the method's results unnoticed.

use svrl_trainer::learn::LearnParams;
use svrl_trainer::paper;
use svrl_trainer::svm::SvmModel;

use crate::util::fixture;

/// Steps of each of the 30 trials of the pinned run.
const STEPS: [u32; 30] = [
    3000, 3000, 3000, 3000, 3000, 3000, 2093, 3000, 3000, 3000, 1660, 3000, 3000, 1637, 47, 106,
    1035, 67, 1094, 169, 301, 728, 682, 73, 1433, 67, 175, 156, 31, 63,
];

/// FNV-1a 64 over each `g_k` in action order: its support vector count
/// (u64), every support vector coordinate, every coefficient and the
/// bias (f64 bits, little-endian).
fn digest(gens: &[SvmModel]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |bytes: [u8; 8]| {
        for b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for g in gens {
        eat((g.n_sv() as u64).to_le_bytes());
        for x in g.support_vectors.iter().chain(&g.coef) {
            eat(x.to_bits().to_le_bytes());
        }
        eat(g.bias.to_bits().to_le_bytes());
    }
    h
}

#[test]
fn thirty_seeded_trials_give_the_pinned_model() {
    let params = LearnParams {
        trials: 30,
        seed: 1,
        ..LearnParams::default()
    }
    .validate()
    .expect("valid");
    let out = paper::run(&params, |_| ()).expect("learning runs");
    let steps: Vec<u32> = out.records.iter().map(|r| r.steps).collect();
    assert_eq!(steps, STEPS, "steps per trial");
    assert_eq!(
        digest(out.learner.gens()),
        0xe408_f333_0373_37ff,
        "the decision functions g_k"
    );
    let want = std::fs::read(fixture("paper-exact/learn-seed1-trials30.bin")).expect("fixture");
    let got = out.model_bytes().expect("a model");
    if let Some(i) = got.iter().zip(&want).position(|(a, b)| a != b) {
        panic!("model bytes differ from the pinned file at byte {i}");
    }
    assert_eq!(got.len(), want.len(), "model length");
}

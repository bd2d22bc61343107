//! A retraining is a function of the data alone: growing the kernel caches
//! trial by trial (with their spare capacity), and rearranging the
//! evaluation columns by the last retraining's value indices, give exactly
//! the values and the model of one retraining from scratch (`trainer fit`).

use std::path::Path;

use svrl_trainer::data::{Dataset, Transition, read_csv};
use svrl_trainer::kernels::KernelCache;
use svrl_trainer::learn::{Learner, fit};
use svrl_trainer::params::{LearnParams, ValidParams};
use svrl_trainer::svm::SvmParams;
use svrl_trainer::value::estimate;

fn fixture() -> Vec<Transition> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/update/transitions.csv");
    read_csv(&path, 4).expect("the update fixture reads")
}

fn params() -> ValidParams {
    LearnParams::default()
        .validate()
        .expect("defaults are valid")
}

#[test]
fn grown_and_rearranged_caches_give_the_model_from_scratch() {
    let ts = &fixture()[..1500];
    let p = params();
    let scratch = fit(&p, ts).expect("fit");
    // Growth in uneven steps, each followed by a retraining (which
    // rearranges the columns by its value indices).
    let mut grown = Learner::new(p.clone()).expect("learner");
    for cut in [40, 41, 300, 302, 900, 1200, 1500] {
        let done = grown.data().len();
        grown.collect(ts[done.min(cut)..cut].iter().copied());
        grown.retrain(p.seed, 0).expect("retrain");
    }
    assert_eq!(grown.data().len(), scratch.data().len());
    assert_eq!(grown.gens(), scratch.gens());
    assert_eq!(grown.model_bytes(), scratch.model_bytes());
}

#[test]
fn the_column_layout_does_not_change_the_values() {
    let ts = &fixture()[..1200];
    let p = params();
    let mut data = Dataset::new(4);
    for t in ts {
        data.offer(*t, p.d_th);
    }
    let mut cache = KernelCache::new(
        4,
        ValidParams::gamma(p.sigma_value),
        ValidParams::gamma(p.sigma_gen),
    )
    .expect("cache");
    cache.update(&data).expect("kernels");
    let svm = SvmParams {
        gamma: ValidParams::gamma(p.sigma_value),
        c: p.c,
        eps: p.svm_eps,
        ..SvmParams::default()
    };
    let first = estimate(&data, &cache, p.m, &svm, None).expect("estimate");
    let n = cache.n_points();
    // The value indices themselves, their reverse, and random keys.
    // SplitMix64: a fixed stream of test keys.
    let mut state = 7u64;
    let mut next = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let reversed: Vec<Option<u32>> = first.v_points.iter().map(|v| v.map(|j| 100 - j)).collect();
    let random: Vec<Option<u32>> = (0..n)
        .map(|_| {
            let r = next();
            (!r.is_multiple_of(5)).then_some((r >> 32) as u32 % 30)
        })
        .collect();
    let distinct: Vec<Option<u32>> = (0..n).map(|_| Some(next() as u32)).collect();
    for key in [
        first.v_points.clone(),
        reversed,
        random,
        distinct,
        Vec::new(),
    ] {
        cache.reorder(&key);
        let mut order = cache.order().to_vec();
        order.sort_unstable();
        assert_eq!(order, (0..n).collect::<Vec<_>>(), "a permutation");
        let again = estimate(&data, &cache, p.m, &svm, None).expect("estimate");
        assert_eq!(again, first);
    }
}

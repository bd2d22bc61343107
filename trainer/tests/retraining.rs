//! A retraining is a function of the data and its warm start alone:
//! growing the kernel caches trial by trial (with their spare capacity),
//! and rearranging the evaluation columns by the last retraining's value
//! indices, give exactly the values and the model of one retraining from
//! scratch; and `trainer fit` replays the warm-start chain of a learning
//! run from its log, dropped goal transitions included.

use svrl_trainer::learn::transition_csv::read_csv;
use svrl_trainer::learn::{Dataset, ValidParams};
use svrl_trainer::paper::value::estimate;
use svrl_trainer::paper::warm_start::WarmStart;
use svrl_trainer::paper::{Chain, KernelCache, Learner, fit};
use svrl_trainer::task::TaskInfo;
use svrl_trainer::task::Transition;
const N_ACTIONS: usize = 4;

use crate::util::{params, splitmix64};

fn fixture() -> Vec<Transition> {
    let path = crate::util::fixture("update/transitions.csv");
    read_csv(&path, N_ACTIONS).expect("the update fixture reads")
}

#[test]
fn grown_and_rearranged_caches_give_the_model_from_scratch() {
    let ts = &fixture()[..1500];
    let p = params();
    let mut scratch = Learner::new(p.clone(), TaskInfo::navigation()).expect("learner");
    scratch.collect(ts.iter().copied());
    scratch.retrain(p.seed, 0, Chain::Leave).expect("retrain");
    // Growth in uneven steps, each followed by a retraining (which
    // rearranges the columns by its value indices) that leaves no warm
    // start, so every one is cold.
    let mut grown = Learner::new(p.clone(), TaskInfo::navigation()).expect("learner");
    for cut in [40, 41, 300, 302, 900, 1200, 1500] {
        let done = grown.data().len();
        grown.collect(ts[done.min(cut)..cut].iter().copied());
        grown.retrain(p.seed, 0, Chain::Leave).expect("retrain");
    }
    assert_eq!(grown.data().len(), scratch.data().len());
    assert_eq!(grown.gens(), scratch.gens());
    assert_eq!(grown.model_bytes(), scratch.model_bytes());
}

#[test]
fn the_column_layout_does_not_change_the_values() {
    let ts = &fixture()[..1200];
    let p = params();
    let mut data = Dataset::new(N_ACTIONS);
    for t in ts {
        data.offer(*t, p.d_th);
    }
    let mut cache = KernelCache::new(
        4,
        N_ACTIONS,
        ValidParams::gamma(p.sigma_value),
        ValidParams::gamma(p.sigma_gen),
    )
    .expect("cache");
    cache.update(&data).expect("kernels");
    let svm = p.svm_params(p.sigma_value);
    let first = estimate(&data, &cache, p.m, &svm, &WarmStart::default(), None).expect("estimate");
    let n = cache.n_points();
    // The value indices themselves, their reverse, and random keys.
    let mut next = splitmix64(7);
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
        let again =
            estimate(&data, &cache, p.m, &svm, &WarmStart::default(), None).expect("estimate");
        assert_eq!(again, first);
    }
}

/// The fixture's trials (each ends with its goal row), with the goal
/// transition of every third trial from the fourth on replaced by a copy
/// of an earlier kept goal transition, which the collection rule drops: a
/// successful trial whose goal transition is a duplicate.
fn trials_with_dropped_goals(ts: &[Transition]) -> Vec<Vec<Transition>> {
    let mut trials: Vec<Vec<Transition>> = Vec::new();
    let mut cur = Vec::new();
    for t in ts {
        cur.push(*t);
        if t.goal {
            trials.push(std::mem::take(&mut cur));
        }
    }
    for i in (3..trials.len()).step_by(3) {
        let earlier = *trials[i - 1].last().expect("a trial ends with its goal");
        *trials[i].last_mut().expect("non-empty") = earlier;
    }
    trials
}

#[test]
fn fit_replays_the_warm_start_chain_of_learning() {
    let ts = &fixture()[..1200];
    let p = params();
    let mut learner = Learner::new(p.clone(), TaskInfo::navigation()).expect("learner");
    let (mut retrainings, mut left) = (0, 0);
    for trial in trials_with_dropped_goals(ts) {
        let before = learner.warm_start().clone();
        if learner
            .learn_from_success(p.seed, 0, trial)
            .expect("retrain")
            .is_some()
        {
            retrainings += 1;
            // A retraining after a dropped goal leaves the chain as it was;
            // any other one extends it.
            let kept_goal = learner.data().transitions().last().unwrap().goal;
            assert_eq!(learner.warm_start() == &before, !kept_goal);
            left += usize::from(!kept_goal);
        }
    }
    assert!(left >= 3, "dropped goal transitions exercised: {left}");
    let (refit, replayed) =
        fit(&p, TaskInfo::navigation(), learner.data().transitions()).expect("fit");
    assert_eq!(refit.data().len(), learner.data().len());
    assert_eq!(
        refit.model_bytes(),
        learner.model_bytes(),
        "same model bits"
    );
    // The retrainings after a dropped goal are not in the log, except a
    // last one.
    assert!(replayed < retrainings, "{replayed} vs {retrainings}");
    // The chain does change bits: one cold retraining on the same data
    // gives another model (equal within the solver's tolerance).
    let mut cold = Learner::new(p.clone(), TaskInfo::navigation()).expect("learner");
    cold.collect(learner.data().transitions().iter().copied());
    cold.retrain(p.seed, 0, Chain::Leave).expect("retrain");
    assert_ne!(cold.model_bytes(), learner.model_bytes());
}

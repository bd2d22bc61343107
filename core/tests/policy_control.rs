//! Action selection and the control loop (SPEC §2 "Action selection", the
//! replay protocol):
//!
//! * greedy is the argmax with ties to the lowest index and draws nothing;
//!   ε-greedy is greedy except for an ε share of random actions, and draws
//!   once per decision when it does not explore;
//! * the paper's rule with ε = 0 picks uniformly among the positive actions,
//!   uniformly among all when none is positive; ε = 1 is always random; in
//!   between the random share is ε;
//! * the guarded rule is greedy on an empty memory, skips the actions taken
//!   at a remembered observation (within its radius), falls back to greedy
//!   when every action was taken there, forgets the oldest of its
//!   `MEMORY` observations, draws nothing; every other rule through
//!   `decide` is `select` exactly;
//! * invalid observations (NaN, ±∞, wrong length, |x| > 1e6) give an
//!   `ObservationError`, no action and no random draw;
//! * `ControlLoop` stops at the goal or the cap and its counters match its
//!   records; `replay` is deterministic for a seed, differs for another, and
//!   its report matches the steps it ran; a model that does not fit the world
//!   is `ControlError::ModelMismatch`.

mod common;

use std::f32::consts::FRAC_PI_2;

use common::*;
use rand::Rng;
use svrl_core::control::{
    self, ActionHash, Clock, ControlError, ControlLoop, NoClock, check_model, run_episode,
};
use svrl_core::policy::{self, Decision, MEMORY, Memory, Policy, argmax};
use svrl_core::world::{StartHeading, StepOutcome, WorldError};
use svrl_core::{Model, NavConfig, NavWorld, ObservationError, SvrlRng, World};

fn load(bytes: &[u8]) -> Model<'_> {
    Model::from_bytes(bytes).unwrap()
}

const X: [f32; 4] = [0.5, 0.1, -0.2, 1.0];

/// Counts of each chosen action over `n` selections, and how many were random.
fn tally(policy: Policy, model: Option<&Model<'_>>, n: usize, seed: u64) -> ([usize; 4], usize) {
    let mut r = rng(seed);
    let mut counts = [0usize; 4];
    let mut random = 0;
    for _ in 0..n {
        let d = policy::select(policy, model, 4, &X, &mut r).unwrap();
        counts[d.action] += 1;
        random += usize::from(d.random);
    }
    (counts, random)
}

/// `count` is within 6 standard deviations of `n·p` (seeded, so a fixed
/// outcome; the bound documents what a correct rule must satisfy).
fn near(count: usize, n: usize, p: f64) -> bool {
    let mean = n as f64 * p;
    let sd = (n as f64 * p * (1.0 - p)).sqrt();
    (count as f64 - mean).abs() <= 6.0 * sd
}

fn same_rng(a: &SvrlRng, b: &SvrlRng) -> bool {
    let (mut a, mut b) = (a.clone(), b.clone());
    (0..4).all(|_| a.next_u32() == b.next_u32())
}

#[test]
fn greedy_is_argmax_with_ties_to_the_lowest_index() {
    for (biases, want) in [
        ([1.0f32, 3.0, 3.0, -1.0], 1usize),
        ([-1.0, -1.0, -1.0, -1.0], 0),
        ([0.0, 0.0, 5.0, 5.0], 2),
        ([-2.0, -1.0, -3.0, -1.0], 1),
        ([-5.0, -4.0, -3.0, 2.0], 3),
    ] {
        let bytes = constant_spec(4, &biases).to_bytes().unwrap();
        let m = load(&bytes);
        let mut r = rng(40);
        let before = r.clone();
        let d = policy::select(Policy::Greedy, Some(&m), 4, &X, &mut r).unwrap();
        assert_eq!(d.action, want, "{biases:?}");
        assert!(!d.random);
        assert_eq!(d.values.as_slice(), biases);
        assert!(same_rng(&r, &before), "greedy draws nothing");
        assert_eq!(argmax(&biases), want);
    }
    // On kernel models, greedy agrees with the argmax of the decision values.
    let mut r = rng(41);
    for seed in 0..30 {
        let bytes = nav_spec(seed, 50).to_bytes().unwrap();
        let m = load(&bytes);
        for _ in 0..50 {
            let x = random_obs(&mut r, 4);
            let v = m.decisions(&x).unwrap();
            let v = v.as_slice();
            let best = (0..4).fold(0, |b, k| if v[k] > v[b] { k } else { b });
            let d = policy::select(Policy::Greedy, Some(&m), 4, &x, &mut r).unwrap();
            assert_eq!(d.action, best);
        }
    }
}

#[test]
fn paper_rule_with_epsilon_zero_picks_uniformly_among_positive_actions() {
    let n = 20_000;
    let p0 = Policy::paper(0.0).unwrap();
    // Two positive actions.
    let bytes = constant_spec(4, &[1.0, -1.0, 0.5, -1.0])
        .to_bytes()
        .unwrap();
    let (c, random) = tally(p0, Some(&load(&bytes)), n, 42);
    assert_eq!(random, 0);
    assert_eq!(c[1] + c[3], 0, "{c:?}");
    assert!(near(c[0], n, 0.5) && near(c[2], n, 0.5), "{c:?}");
    // Three positive actions.
    let bytes = constant_spec(4, &[1.0, 2.0, 0.1, -1.0]).to_bytes().unwrap();
    let (c, random) = tally(p0, Some(&load(&bytes)), n, 43);
    assert_eq!((random, c[3]), (0, 0));
    for k in 0..3 {
        assert!(near(c[k], n, 1.0 / 3.0), "{c:?}");
    }
    // One positive action: always it.
    let bytes = constant_spec(4, &[-1.0, -2.0, -0.1, 1.0e-30])
        .to_bytes()
        .unwrap();
    let (c, random) = tally(p0, Some(&load(&bytes)), 1_000, 44);
    assert_eq!((c, random), ([0, 0, 0, 1_000], 0));
    // None positive (0 is not positive): uniformly random.
    let bytes = constant_spec(4, &[-1.0, 0.0, -0.5, -2.0])
        .to_bytes()
        .unwrap();
    let (c, random) = tally(p0, Some(&load(&bytes)), n, 45);
    assert_eq!(random, n);
    for k in 0..4 {
        assert!(near(c[k], n, 0.25), "{c:?}");
    }
}

#[test]
fn paper_rule_with_epsilon_one_is_always_random() {
    let n = 20_000;
    let bytes = constant_spec(4, &[1.0, -1.0, -1.0, -1.0])
        .to_bytes()
        .unwrap();
    let (c, random) = tally(Policy::paper(1.0).unwrap(), Some(&load(&bytes)), n, 46);
    assert_eq!(random, n);
    for k in 0..4 {
        assert!(near(c[k], n, 0.25), "{c:?}");
    }
}

#[test]
fn paper_rule_explores_with_probability_epsilon() {
    let n = 20_000;
    let bytes = constant_spec(4, &[1.0, -1.0, -1.0, -1.0])
        .to_bytes()
        .unwrap();
    let (c, random) = tally(Policy::paper(0.3).unwrap(), Some(&load(&bytes)), n, 47);
    assert!(near(random, n, 0.3), "{random}");
    assert!(near(c[0], n, 0.7 + 0.3 / 4.0), "{c:?}");
    for k in 1..4 {
        assert!(near(c[k], n, 0.3 / 4.0), "{c:?}");
    }
}

#[test]
fn epsilon_greedy_is_greedy_except_for_an_epsilon_share_of_random_actions() {
    let n = 20_000;
    // All decision values negative (as the svm-q mode's −advantages are):
    // the largest still wins; the paper's rule would find no positive one.
    let bytes = constant_spec(4, &[-0.5, -0.2, -1.0, -2.0])
        .to_bytes()
        .unwrap();
    let m = load(&bytes);
    let (c, random) = tally(Policy::epsilon_greedy(0.2).unwrap(), Some(&m), n, 48);
    assert!(near(random, n, 0.2), "{random}");
    assert!(near(c[1], n, 0.8 + 0.2 / 4.0), "{c:?}");
    for k in [0, 2, 3] {
        assert!(near(c[k], n, 0.2 / 4.0), "{c:?}");
    }
    // ε = 0: the greedy choice, and exactly one draw (the ε draw) per step.
    let mut r = rng(49);
    let mut expect = rng(49);
    for _ in 0..100 {
        let d = policy::select(
            Policy::epsilon_greedy(0.0).unwrap(),
            Some(&m),
            4,
            &X,
            &mut r,
        )
        .unwrap();
        let g = policy::select(Policy::Greedy, Some(&m), 4, &X, &mut rng(0)).unwrap();
        assert_eq!((d.action, d.random), (g.action, false));
        let _ = expect.next_u32();
        assert!(same_rng(&r, &expect));
    }
    let (_, all) = tally(Policy::epsilon_greedy(1.0).unwrap(), Some(&m), 1000, 50);
    assert_eq!(all, 1000);
}

#[test]
fn without_a_model_every_action_is_random() {
    let n = 20_000;
    for policy in [Policy::Greedy, Policy::paper(0.0).unwrap()] {
        let (c, random) = tally(policy, None, n, 48);
        assert_eq!(random, n);
        for k in 0..4 {
            assert!(near(c[k], n, 0.25), "{c:?}");
        }
    }
    let mut r = rng(49);
    let d = policy::select(Policy::Greedy, None, 3, &[0.0; 2], &mut r).unwrap();
    assert!(d.action < 3 && d.values.as_slice().is_empty());
}

#[test]
fn same_seed_same_choices() {
    let bytes = nav_spec(50, 40).to_bytes().unwrap();
    let m = load(&bytes);
    let run = |seed| -> Vec<Decision> {
        let mut r = rng(seed);
        let mut xr = rng(1);
        (0..500)
            .map(|_| {
                let x = random_obs(&mut xr, 4);
                policy::select(Policy::Paper { epsilon: 0.3 }, Some(&m), 4, &x, &mut r).unwrap()
            })
            .collect()
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8));
}

#[test]
fn invalid_observations_yield_an_error_and_no_action() {
    let bytes = nav_spec(51, 10).to_bytes().unwrap();
    let m = load(&bytes);
    let cases: Vec<(Vec<f32>, ObservationError)> = vec![
        (
            vec![f32::NAN, 0.0, 0.0, 0.0],
            ObservationError::NotFinite { index: 0 },
        ),
        (
            vec![0.0, 0.0, 0.0, f32::INFINITY],
            ObservationError::NotFinite { index: 3 },
        ),
        (
            vec![0.0, f32::NEG_INFINITY, 0.0, 0.0],
            ObservationError::NotFinite { index: 1 },
        ),
        (
            vec![0.0, 0.0, 1.5e6, 0.0],
            ObservationError::OutOfRange {
                index: 2,
                value: 1.5e6,
            },
        ),
        (
            vec![0.0, -1.000_001e6, 0.0, 0.0],
            ObservationError::OutOfRange {
                index: 1,
                value: -1.000_001e6,
            },
        ),
        (
            vec![0.0; 3],
            ObservationError::WrongLength {
                found: 3,
                expected: 4,
            },
        ),
        (
            vec![0.0; 5],
            ObservationError::WrongLength {
                found: 5,
                expected: 4,
            },
        ),
        (
            vec![],
            ObservationError::WrongLength {
                found: 0,
                expected: 4,
            },
        ),
    ];
    let policies = [
        Policy::Greedy,
        Policy::paper(0.0).unwrap(),
        Policy::paper(0.3).unwrap(),
        Policy::paper(1.0).unwrap(),
    ];
    for (x, want) in &cases {
        assert_eq!(m.decisions(x), Err(*want));
        assert_eq!(m.decision(0, x), Err(*want));
        assert!(!want.to_string().is_empty());
        for p in policies {
            let mut r = rng(52);
            let before = r.clone();
            assert_eq!(policy::select(p, Some(&m), 4, x, &mut r), Err(*want));
            assert!(same_rng(&r, &before), "no draw on a rejected observation");
            // Without a model, the components are still checked.
            if !matches!(want, ObservationError::WrongLength { .. }) {
                assert_eq!(policy::select(p, None, 4, x, &mut r), Err(*want));
                assert!(same_rng(&r, &before));
            }
        }
    }
    // The limit itself is valid.
    for p in policies {
        let mut r = rng(53);
        assert!(policy::select(p, Some(&m), 4, &[1.0e6, -1.0e6, 0.0, 0.0], &mut r).is_ok());
    }
}

/// A clock that advances 5 ticks per reading.
struct Ticker(u64);

impl Clock for Ticker {
    fn now(&mut self) -> u64 {
        self.0 += 5;
        self.0
    }
}

/// A world whose start lies just below the goal, facing it.
fn near_goal_world(start_y: f32) -> NavWorld {
    NavWorld::new(NavConfig {
        start_x_min: 0.0,
        start_x_max: 0.0,
        start_y,
        start_heading: StartHeading::Fixed(FRAC_PI_2),
        ..NavConfig::default()
    })
    .unwrap()
}

#[test]
fn control_loop_stops_at_the_goal() {
    // Greedy with "advance" best: 0.45 → 0.55 → 0.65 → 0.75 (goal at step 3).
    let bytes = constant_spec(4, &[1.0, -1.0, -1.0, -1.0])
        .to_bytes()
        .unwrap();
    let m = load(&bytes);
    let mut w = near_goal_world(0.45);
    let mut r = rng(54);
    let mut clock = Ticker(0);
    let mut lp = ControlLoop::start(&mut w, &mut r, 100).unwrap();
    let mut prev = *lp.observation();
    let mut steps = 0;
    while let Some(rec) = lp
        .tick(Some(&m), Policy::Greedy, &mut r, &mut clock)
        .unwrap()
    {
        steps += 1;
        assert_eq!(rec.step, steps);
        assert_eq!(rec.observation, prev);
        assert_eq!(rec.decision.action, 0);
        assert_eq!(rec.decision_ticks, 5);
        assert_eq!(rec.outcome.goal, steps == 3);
        prev = rec.outcome.observation;
        assert_eq!(*lp.observation(), prev);
    }
    assert_eq!(steps, 3);
    assert!(lp.is_done());
    let s = lp.summary();
    assert_eq!(
        (s.steps, s.success, s.resets, s.collisions),
        (3, true, 0, 0)
    );
    assert!(lp.world().observe()[0] <= 0.1);
    // Once done, ticks do nothing.
    assert_eq!(
        lp.tick(Some(&m), Policy::Greedy, &mut r, &mut clock),
        Ok(None)
    );
    assert_eq!(lp.summary(), s);
}

#[test]
fn control_loop_stops_at_the_cap() {
    let mut w = NavWorld::new(NavConfig::default()).unwrap();
    let mut r = rng(55);
    for cap in [1u32, 5, 77] {
        let s = run_episode(
            &mut w,
            None,
            Policy::Greedy,
            &mut r,
            &mut NoClock,
            cap,
            |_, _| {},
        )
        .unwrap();
        assert_eq!(s.steps, cap);
        assert!(!s.success);
    }
    // Cap 0: over before it starts.
    let mut lp = ControlLoop::start(&mut w, &mut r, 0).unwrap();
    assert!(lp.is_done());
    assert_eq!(
        lp.tick(None, Policy::Greedy, &mut r, &mut NoClock),
        Ok(None)
    );
    assert_eq!(lp.summary().steps, 0);
}

#[test]
fn control_loop_counts_collisions_and_resets() {
    let advance = constant_spec(4, &[1.0, -1.0, -1.0, -1.0])
        .to_bytes()
        .unwrap();
    let m = load(&advance);
    // Facing the obstacle from just outside it: every step collides.
    let mut w = near_goal_world(-0.45);
    let mut r = rng(56);
    let s = run_episode(
        &mut w,
        Some(&m),
        Policy::Greedy,
        &mut r,
        &mut NoClock,
        50,
        |rec, _| assert!(rec.outcome.collided),
    )
    .unwrap();
    assert_eq!(
        (s.steps, s.collisions, s.resets, s.success),
        (50, 50, 0, false)
    );
    // Past the obstacle and the goal, into the north wall, again and again.
    let mut w = NavWorld::new(NavConfig {
        start_x_min: 0.45,
        start_x_max: 0.45,
        start_heading: StartHeading::Fixed(FRAC_PI_2),
        ..NavConfig::default()
    })
    .unwrap();
    let (mut resets, mut collisions, mut records) = (0, 0, 0);
    let s = run_episode(
        &mut w,
        Some(&m),
        Policy::Greedy,
        &mut r,
        &mut NoClock,
        200,
        |rec, _| {
            records += 1;
            resets += u32::from(rec.outcome.reset);
            collisions += u32::from(rec.outcome.collided);
        },
    )
    .unwrap();
    assert_eq!(
        (s.resets, s.collisions, s.steps),
        (resets, collisions, records)
    );
    // 27 or 28 moves per crossing from y = −0.7 past y = 2.
    assert!((7..=8).contains(&s.resets), "{s:?}");
    assert_eq!(s.collisions, 0);
}

fn nav_replay(
    model: Option<&Model<'_>>,
    policy: Policy,
    seed: u64,
) -> (control::ReplayReport, Vec<(u32, usize, bool)>) {
    let mut w = NavWorld::new(NavConfig::default()).unwrap();
    let mut r = rng(seed);
    let mut steps = Vec::new();
    let report = control::replay(
        &mut w,
        model,
        policy,
        &mut r,
        &mut NoClock,
        6,
        300,
        |episode, rec, _| steps.push((episode, rec.decision.action, rec.outcome.goal)),
    )
    .unwrap();
    (report, steps)
}

#[test]
fn replay_is_deterministic_and_its_report_matches_its_steps() {
    let bytes = nav_spec(57, 60).to_bytes().unwrap();
    let m = load(&bytes);
    for (model, policy) in [
        (Some(&m), Policy::Paper { epsilon: 0.3 }),
        (Some(&m), Policy::Greedy),
        (None, Policy::Greedy),
    ] {
        let (a, steps) = nav_replay(model, policy, 9);
        let (b, steps_b) = nav_replay(model, policy, 9);
        assert_eq!(a, b);
        assert_eq!(steps, steps_b);
        let (c, _) = nav_replay(model, policy, 10);
        assert_ne!(a, c);
        assert_ne!(a.action_hash, c.action_hash);
        // The report is the totals of what ran.
        assert_eq!(a.episodes, 6);
        assert_eq!(a.total_steps, steps.len() as u64);
        let mut hash = ActionHash::new();
        for &(_, action, _) in &steps {
            hash.push(action);
        }
        assert_eq!(a.action_hash, hash.value());
        let per_episode: Vec<usize> = (0..6)
            .map(|e| steps.iter().filter(|s| s.0 == e).count())
            .collect();
        assert_eq!(a.max_steps as usize, *per_episode.iter().max().unwrap());
        assert!(per_episode.iter().all(|&n| (1..=300).contains(&n)));
        let goals = steps.iter().filter(|s| s.2).count() as u32;
        assert_eq!(a.successes, goals);
    }
    // An episode that reaches the goal counts as a success.
    let advance = constant_spec(4, &[1.0, -1.0, -1.0, -1.0])
        .to_bytes()
        .unwrap();
    let m = load(&advance);
    let mut w = near_goal_world(0.45);
    let report = control::replay(
        &mut w,
        Some(&m),
        Policy::Greedy,
        &mut rng(1),
        &mut NoClock,
        4,
        300,
        |_, _, _| {},
    )
    .unwrap();
    assert_eq!(
        (
            report.episodes,
            report.successes,
            report.total_steps,
            report.max_steps
        ),
        (4, 4, 12, 3)
    );
    // Zero episodes: the hash of nothing.
    let mut w = NavWorld::new(NavConfig::default()).unwrap();
    let report = control::replay(
        &mut w,
        None,
        Policy::Greedy,
        &mut rng(1),
        &mut NoClock,
        0,
        300,
        |_, _, _| {},
    )
    .unwrap();
    assert_eq!(report.total_steps, 0);
    assert_eq!(report.action_hash, ActionHash::new().value());
}

#[test]
fn model_that_does_not_fit_the_world_is_a_mismatch() {
    let mut r = rng(58);
    let dim3 = random_spec(&mut r, 3, 4, |_, _| 5).to_bytes().unwrap();
    let three_actions = random_spec(&mut r, 4, 3, |_, _| 5).to_bytes().unwrap();
    for (bytes, model_dim, model_actions) in [(&dim3, 3usize, 4usize), (&three_actions, 4, 3)] {
        let m = load(bytes);
        let want = ControlError::ModelMismatch {
            model_dim,
            world_dim: 4,
            model_actions,
            world_actions: 4,
        };
        assert!(!want.to_string().is_empty());
        assert_eq!(
            check_model(&NavWorld::new(NavConfig::default()).unwrap(), &m),
            Err(want)
        );
        let mut w = NavWorld::new(NavConfig::default()).unwrap();
        let mut lp = ControlLoop::start(&mut w, &mut r, 10).unwrap();
        let before = *lp.observation();
        assert_eq!(
            lp.tick(Some(&m), Policy::Greedy, &mut r, &mut NoClock),
            Err(want)
        );
        assert_eq!(lp.summary().steps, 0);
        assert_eq!(*lp.observation(), before);
        assert_eq!(
            run_episode(
                &mut w,
                Some(&m),
                Policy::Greedy,
                &mut r,
                &mut NoClock,
                10,
                |_, _| panic!("no step")
            ),
            Err(want)
        );
        assert_eq!(
            control::replay(
                &mut w,
                Some(&m),
                Policy::Greedy,
                &mut r,
                &mut NoClock,
                3,
                10,
                |_, _, _| panic!("no step")
            ),
            Err(want)
        );
    }
    let ok = nav_spec(59, 3).to_bytes().unwrap();
    assert_eq!(
        check_model(&NavWorld::new(NavConfig::default()).unwrap(), &load(&ok)),
        Ok(())
    );
}

/// A world with a broken sensor: its observations are NaN after `good` steps.
struct BrokenSensor {
    good: u32,
    steps: u32,
}

impl World for BrokenSensor {
    type Obs = [f32; 4];

    fn name(&self) -> &str {
        svrl_core::model::NAVIGATION
    }
    fn obs_dim(&self) -> usize {
        4
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn observation_name(&self, _i: usize) -> Option<&str> {
        None
    }
    fn action_name(&self, _k: usize) -> Option<&str> {
        None
    }
    fn observation_bounds(&self, _i: usize) -> Option<svrl_core::Bounds> {
        None
    }
    fn trial_cap(&self) -> u32 {
        100
    }

    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<[f32; 4], WorldError> {
        self.steps = 0;
        Ok(self.observe())
    }

    fn observe(&self) -> [f32; 4] {
        if self.steps < self.good {
            [1.0, 0.0, 1.0, 0.0]
        } else {
            [1.0, f32::NAN, 1.0, 0.0]
        }
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        _rng: &mut R,
    ) -> Result<StepOutcome<[f32; 4]>, WorldError> {
        if action >= 4 {
            return Err(WorldError::InvalidAction {
                action,
                n_actions: 4,
            });
        }
        self.steps += 1;
        Ok(StepOutcome {
            observation: self.observe(),
            reward: -1.0,
            terminated: false,
            truncated: false,
            goal: false,
            collided: false,
            reset: false,
        })
    }

    fn is_goal(&self, obs: &[f32; 4]) -> bool {
        obs[0] <= 0.1
    }
}

#[test]
fn a_broken_sensor_stops_the_loop_with_an_observation_error() {
    let bytes = nav_spec(60, 10).to_bytes().unwrap();
    let m = load(&bytes);
    for model in [Some(&m), None] {
        let mut w = BrokenSensor { good: 3, steps: 0 };
        let mut r = rng(61);
        let mut seen = 0;
        let got = run_episode(
            &mut w,
            model,
            Policy::Greedy,
            &mut r,
            &mut NoClock,
            100,
            |_, _| seen += 1,
        );
        assert_eq!(
            got,
            Err(ControlError::Observation(ObservationError::NotFinite {
                index: 1
            }))
        );
        assert_eq!(seen, 3, "three good steps, then the error");
    }
    let e: ControlError = WorldError::InvalidAction {
        action: 9,
        n_actions: 4,
    }
    .into();
    assert!(matches!(e, ControlError::World(_)));
    assert!(!e.to_string().is_empty());
}

#[test]
fn the_guarded_rule_skips_what_it_did_at_a_remembered_observation() {
    let biases = [-2.0f32, -1.0, -3.0, -0.5];
    let bytes = constant_spec(4, &biases).to_bytes().unwrap();
    let m = load(&bytes);
    let g = Policy::guarded(0.0).unwrap();
    let mut r = rng(50);
    let before = r.clone();
    let mut mem = Memory::new();
    let mut at = |x: &[f32], mem: &mut Memory| {
        policy::decide(g, Some(&m), 4, x, &mut r, mem)
            .unwrap()
            .action
    };
    // Empty memory: greedy. Then, at the same observation, the next best
    // action each time, and greedy again once all four were taken there.
    let order: Vec<usize> = (0..5).map(|_| at(&X, &mut mem)).collect();
    assert_eq!(order, [3, 1, 0, 2, 3]);
    assert_eq!(mem.len(), 5);
    // A different observation is not affected (radius 0).
    let y = [X[0] + 1e-3, X[1], X[2], X[3]];
    assert_eq!(at(&y, &mut mem), 3);
    // Within a radius it counts as the same one.
    let mut near = Memory::new();
    near.remember(&X, 3);
    let wide = Policy::guarded(0.01).unwrap();
    let d = policy::decide(wide, Some(&m), 4, &y, &mut r, &mut near).unwrap();
    assert_eq!(d.action, 1);
    assert!(!d.random);
    let d = policy::decide(g, Some(&m), 4, &y, &mut r, &mut Memory::new()).unwrap();
    assert_eq!(d.action, 3);
    assert!(same_rng(&r, &before), "the guarded rule draws nothing");
    // The oldest of MEMORY observations is forgotten.
    let mut full = Memory::new();
    full.remember(&X, 3);
    for i in 0..MEMORY - 1 {
        full.remember(&[i as f32, 0.0, 0.0, 0.0], 0);
    }
    assert_eq!(full.taken_near(&X, 0.0), 1 << 3);
    full.remember(&[-1.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(full.len(), MEMORY);
    assert_eq!(full.taken_near(&X, 0.0), 0);
    // Bad radii are refused; `select` (one decision, no memory) is greedy.
    for bad in [-1.0, f32::NAN, f32::INFINITY] {
        assert!(Policy::guarded(bad).is_err(), "{bad}");
    }
    let d = policy::select(g, Some(&m), 4, &X, &mut r).unwrap();
    assert_eq!(d.action, argmax(&biases));
    assert_eq!(g.name(), "guarded");
}

#[test]
fn decide_is_select_for_the_other_rules_and_leaves_the_memory_alone() {
    let bytes = nav_spec(3, 40).to_bytes().unwrap();
    let m = load(&bytes);
    for p in [
        Policy::Greedy,
        Policy::RECOMMENDED,
        Policy::paper(0.3).unwrap(),
    ] {
        let (mut a, mut b) = (rng(60), rng(60));
        let mut mem = Memory::new();
        let mut obs = rng(61);
        for _ in 0..200 {
            let x = random_obs(&mut obs, 4);
            let want = policy::select(p, Some(&m), 4, &x, &mut a).unwrap();
            let got = policy::decide(p, Some(&m), 4, &x, &mut b, &mut mem).unwrap();
            assert_eq!(got, want, "{p:?}");
        }
        assert!(mem.is_empty(), "{p:?}");
        assert!(same_rng(&a, &b));
    }
}

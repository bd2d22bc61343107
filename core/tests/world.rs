//! The navigation world against hand-computed geometry (SPEC §1):
//! observations `(d1, θ1, d2, θ2)` at known poses and against an f64
//! reference; advance/retreat move exactly `step` along/against the heading;
//! turns rotate by ±0.2π and wrap into (−π, π]; a move whose segment meets the
//! obstacle disk is not performed (also when only the segment, not the end
//! point, crosses it); leaving the arena puts the robot at a fresh start with
//! `reset = true`; the goal is `d1 ≤ 0.1`; invalid actions and invalid
//! configurations are rejected; `wrap_angle` is exact and in range.

mod common;

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

use common::rng;
use proptest::prelude::*;
use svrl_core::world::{ConfigError, NavAction, Pose, StartHeading, World, WorldError, wrap_angle};
use svrl_core::{NavConfig, NavWorld};

const ADVANCE: usize = NavAction::Advance as usize;
const RETREAT: usize = NavAction::Retreat as usize;
const LEFT: usize = NavAction::Left as usize;
const RIGHT: usize = NavAction::Right as usize;

fn world() -> NavWorld {
    NavWorld::new(NavConfig::default()).unwrap()
}

fn world_with(f: impl FnOnce(&mut NavConfig)) -> NavWorld {
    let mut c = NavConfig::default();
    f(&mut c);
    NavWorld::new(c).unwrap()
}

fn at(w: &mut NavWorld, x: f32, y: f32, heading: f32) {
    w.set_pose(Pose { x, y, heading });
}

/// Difference of two angles, taken modulo 2π (so π and −π are 0 apart).
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

fn assert_obs(got: [f32; 4], want: [f64; 4]) {
    assert!(
        (f64::from(got[0]) - want[0]).abs() < 1e-6,
        "{got:?} vs {want:?}"
    );
    assert!(
        angle_diff(f64::from(got[1]), want[1]) < 1e-6,
        "{got:?} vs {want:?}"
    );
    assert!(
        (f64::from(got[2]) - want[2]).abs() < 1e-6,
        "{got:?} vs {want:?}"
    );
    assert!(
        angle_diff(f64::from(got[3]), want[3]) < 1e-6,
        "{got:?} vs {want:?}"
    );
    for t in [got[1], got[3]] {
        assert!(t > -PI && t <= PI, "{got:?}");
    }
}

/// The observation at a pose, in f64 from the SPEC's definition.
fn reference_obs(x: f32, y: f32, heading: f32) -> [f64; 4] {
    let (x, y, h) = (f64::from(x), f64::from(y), f64::from(heading));
    let polar = |cx: f64, cy: f64| {
        let (dx, dy) = (cx - x, cy - y);
        (dx.hypot(dy), dy.atan2(dx) - h)
    };
    let (d1, t1) = polar(0.0, f64::from(0.8f32));
    let (d2, t2) = polar(0.0, 0.0);
    [d1, t1, d2, t2]
}

#[test]
fn hand_computed_observations() {
    let mut w = world();
    // (0, −0.7) heading north: goal 1.5 straight ahead, obstacle 0.7 ahead.
    at(&mut w, 0.0, -0.7, FRAC_PI_2);
    assert_obs(w.observe(), [1.5, 0.0, 0.7, 0.0]);
    let o = w.observe();
    assert_eq!((o[1], o[3]), (0.0, 0.0));
    // Heading east: both to the left, +π/2.
    at(&mut w, 0.0, -0.7, 0.0);
    assert_obs(w.observe(), [1.5, FRAC_PI_2.into(), 0.7, FRAC_PI_2.into()]);
    // Heading west: both to the right, −π/2.
    at(&mut w, 0.0, -0.7, PI);
    assert_obs(
        w.observe(),
        [1.5, (-FRAC_PI_2).into(), 0.7, (-FRAC_PI_2).into()],
    );
    // Heading south: both behind, +π (the wrapped range includes π, not −π).
    at(&mut w, 0.0, -0.7, -FRAC_PI_2);
    let o = w.observe();
    assert_obs(o, [1.5, PI.into(), 0.7, PI.into()]);
    assert_eq!((o[1], o[3]), (PI, PI));
    // (1, 0.8) heading north: goal 1 to the left; obstacle behind-left.
    at(&mut w, 1.0, 0.8, FRAC_PI_2);
    let t2 = (-0.8f64).atan2(-1.0) - std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU;
    assert_obs(w.observe(), [1.0, FRAC_PI_2.into(), 1.64f64.sqrt(), t2]);
    // (−0.3, 0.4) heading north-east: goal at (0.3, 0.4) from the robot.
    at(&mut w, -0.3, 0.4, FRAC_PI_4);
    let t1 = 0.4f64.atan2(0.3) - std::f64::consts::FRAC_PI_4;
    let t2 = (-0.4f64).atan2(0.3) - std::f64::consts::FRAC_PI_4;
    assert_obs(w.observe(), [0.5, t1, 0.5, t2]);
    // observe_pose agrees with observe.
    let p = w.pose();
    assert_eq!(w.observe_pose(p), w.observe());
}

#[test]
fn observations_match_f64_reference_at_random_poses() {
    let mut r = rng(30);
    let mut w = world();
    for _ in 0..20_000 {
        use svrl_core::rng::uniform_f32;
        let x = uniform_f32(&mut r, -2.0, 2.0);
        let y = uniform_f32(&mut r, -2.0, 2.0);
        let h = uniform_f32(&mut r, -PI, PI);
        at(&mut w, x, y, h);
        let got = w.observe();
        let want = reference_obs(x, y, h);
        assert!(
            (f64::from(got[0]) - want[0]).abs() < 2e-6,
            "{got:?} {want:?}"
        );
        assert!(
            (f64::from(got[2]) - want[2]).abs() < 2e-6,
            "{got:?} {want:?}"
        );
        // atan2f is accurate to a few ulp; near the robot the bearing is
        // sensitive, so allow a little more there.
        assert!(
            angle_diff(got[1].into(), want[1]) < 1e-5,
            "{got:?} {want:?}"
        );
        assert!(
            angle_diff(got[3].into(), want[3]) < 1e-5,
            "{got:?} {want:?}"
        );
        assert!(got[1] > -PI && got[1] <= PI && got[3] > -PI && got[3] <= PI);
    }
}

#[test]
fn advance_and_retreat_move_exactly_step_along_the_heading() {
    let mut r = rng(31);
    for step in [0.1f32, 0.05, 0.3] {
        let mut w = world_with(|c| c.step = step);
        for _ in 0..2_000 {
            use svrl_core::rng::uniform_f32;
            // Away from the obstacle and the walls.
            let x = uniform_f32(&mut r, 0.7, 1.5);
            let y = uniform_f32(&mut r, -1.5, 1.5);
            let h = uniform_f32(&mut r, -PI, PI);
            for (action, sign) in [(ADVANCE, 1.0f64), (RETREAT, -1.0)] {
                at(&mut w, x, y, h);
                let out = w.step(action, &mut r).unwrap();
                assert!(!out.collided && !out.reset && !out.goal);
                let p = w.pose();
                assert_eq!(p.heading, h, "a move keeps the heading");
                let (dx, dy) = (f64::from(p.x) - f64::from(x), f64::from(p.y) - f64::from(y));
                let s = f64::from(step);
                let (c, sn) = (f64::from(h).cos(), f64::from(h).sin());
                assert!((dx - sign * s * c).abs() < 1e-6 && (dy - sign * s * sn).abs() < 1e-6);
                assert!((dx.hypot(dy) - s).abs() < 1e-6);
                assert_eq!(out.observation, w.observe());
            }
        }
    }
}

#[test]
fn turns_rotate_by_a_fifth_of_pi_and_wrap() {
    let mut r = rng(32);
    let mut w = world();
    // Plain turns from north.
    at(&mut w, 1.0, 1.0, FRAC_PI_2);
    w.step(LEFT, &mut r).unwrap();
    assert!((w.pose().heading - 0.7 * PI).abs() < 1e-6);
    w.step(RIGHT, &mut r).unwrap();
    w.step(RIGHT, &mut r).unwrap();
    assert!((w.pose().heading - 0.3 * PI).abs() < 1e-6);
    // Wrap at the ±π seam, both ways.
    at(&mut w, 1.0, 1.0, 0.9 * PI);
    w.step(LEFT, &mut r).unwrap();
    assert!((w.pose().heading + 0.9 * PI).abs() < 1e-5, "{:?}", w.pose());
    w.step(RIGHT, &mut r).unwrap();
    assert!((w.pose().heading - 0.9 * PI).abs() < 1e-5, "{:?}", w.pose());
    // Ten turns are a full circle.
    for action in [LEFT, RIGHT] {
        at(&mut w, 1.0, 1.0, 0.123);
        for _ in 0..10 {
            let out = w.step(action, &mut r).unwrap();
            assert!(!out.collided && !out.reset);
            let h = w.pose().heading;
            assert!(h > -PI && h <= PI);
            assert_eq!((w.pose().x, w.pose().y), (1.0, 1.0), "a turn does not move");
        }
        assert!((w.pose().heading - 0.123).abs() < 1e-5);
    }
    // Turns are always performed, even touching the obstacle or a wall.
    at(&mut w, 0.0, -0.41, FRAC_PI_2);
    let out = w.step(LEFT, &mut r).unwrap();
    assert!(!out.collided);
    assert!((w.pose().heading - 0.7 * PI).abs() < 1e-6);
    at(&mut w, 2.0, 2.0, 0.0);
    let out = w.step(RIGHT, &mut r).unwrap();
    assert!(!out.reset);
    assert!((w.pose().heading + 0.2 * PI).abs() < 1e-6);
}

#[test]
fn moves_into_the_obstacle_are_not_performed() {
    let mut r = rng(33);
    let mut w = world();
    // End point inside the disk.
    for (x, y, h, action) in [
        (0.0, -0.45, FRAC_PI_2, ADVANCE),
        (0.0, 0.45, FRAC_PI_2, RETREAT),
        (0.45, 0.0, PI, ADVANCE),
        (-0.3, -0.3, FRAC_PI_4, ADVANCE),
    ] {
        at(&mut w, x, y, h);
        let before = w.observe();
        let out = w.step(action, &mut r).unwrap();
        assert!(out.collided && !out.reset && !out.goal, "{x} {y}");
        assert_eq!(w.pose(), Pose { x, y, heading: h });
        assert_eq!(out.observation, before);
    }
    // End point outside the disk, segment through it (a long step).
    let mut w = world_with(|c| c.step = 1.5);
    at(&mut w, 0.0, -0.7, FRAC_PI_2);
    let out = w.step(ADVANCE, &mut r).unwrap();
    assert!(out.collided);
    assert_eq!((w.pose().x, w.pose().y), (0.0, -0.7));
    let mut w = world_with(|c| c.step = 1.7);
    at(&mut w, -0.6, -0.6, FRAC_PI_4);
    assert!(w.step(ADVANCE, &mut r).unwrap().collided);
    at(&mut w, 0.6, 0.6, FRAC_PI_4);
    assert!(w.step(RETREAT, &mut r).unwrap().collided);
    // Touching the rim counts as meeting the disk.
    let mut w = world_with(|c| c.step = 1.5);
    at(&mut w, 0.4, -0.7, FRAC_PI_2);
    assert!(w.step(ADVANCE, &mut r).unwrap().collided);
    // Passing just outside it does not.
    at(&mut w, 0.41, -0.7, FRAC_PI_2);
    let out = w.step(ADVANCE, &mut r).unwrap();
    assert!(!out.collided && !out.reset);
    assert!((w.pose().x - 0.41).abs() < 1e-6 && (w.pose().y - 0.8).abs() < 1e-6);
    // A move through the obstacle and out of the arena collides, no reset.
    let mut w = world_with(|c| c.step = 5.0);
    at(&mut w, 0.0, -0.7, FRAC_PI_2);
    let out = w.step(ADVANCE, &mut r).unwrap();
    assert!(out.collided && !out.reset);
    assert_eq!((w.pose().x, w.pose().y), (0.0, -0.7));
}

#[test]
fn leaving_the_arena_resets_to_a_start() {
    let mut r = rng(34);
    let mut w = world();
    for (x, y, h, action) in [
        (0.0, 1.95, FRAC_PI_2, ADVANCE),
        (1.95, 0.0, 0.0, ADVANCE),
        (-1.95, 0.5, PI, ADVANCE),
        (0.5, -1.95, -FRAC_PI_2, ADVANCE),
        (0.0, 1.95, -FRAC_PI_2, RETREAT),
        (1.97, 1.97, FRAC_PI_4, ADVANCE),
    ] {
        for _ in 0..20 {
            at(&mut w, x, y, h);
            let out = w.step(action, &mut r).unwrap();
            assert!(out.reset && !out.collided && !out.goal, "{x} {y}");
            let p = w.pose();
            assert_eq!(p.y, -0.7);
            assert!((-0.5..=0.5).contains(&p.x), "{p:?}");
            assert!(p.heading > -PI && p.heading <= PI, "{p:?}");
            assert_eq!(out.observation, w.observe());
        }
    }
    // The arena bounds are inclusive: ending exactly on the wall stays.
    let mut w = world_with(|c| c.step = 0.25);
    at(&mut w, 0.0, 1.75, FRAC_PI_2);
    let out = w.step(ADVANCE, &mut r).unwrap();
    assert!(!out.reset);
    assert_eq!(w.pose().y, 2.0);
    // The fixed-heading option is honoured at a reset.
    let mut w = world_with(|c| c.start_heading = StartHeading::Fixed(FRAC_PI_2));
    at(&mut w, 0.0, 1.95, FRAC_PI_2);
    assert!(w.step(ADVANCE, &mut r).unwrap().reset);
    assert_eq!(w.pose().heading, FRAC_PI_2);
}

#[test]
fn goal_is_reached_within_a_tenth_of_the_centre() {
    let mut r = rng(35);
    let mut w = world();
    at(&mut w, 0.0, 0.65, FRAC_PI_2);
    let out = w.step(ADVANCE, &mut r).unwrap();
    assert!(out.goal);
    assert!((out.observation[0] - 0.05).abs() < 1e-6);
    at(&mut w, 0.0, 0.55, FRAC_PI_2);
    assert!(!w.step(ADVANCE, &mut r).unwrap().goal);
    // Backing into the goal, and turning inside it.
    at(&mut w, 0.0, 0.95, FRAC_PI_2);
    assert!(w.step(RETREAT, &mut r).unwrap().goal);
    assert!(w.step(LEFT, &mut r).unwrap().goal);
    // From the side.
    at(&mut w, -0.17, 0.8, 0.0);
    assert!(w.step(ADVANCE, &mut r).unwrap().goal);
    // The test is `d1 ≤ goal_radius` on the observation alone.
    let w = world();
    assert!(w.is_goal(&[0.1, 0.0, 1.0, 0.0]));
    assert!(w.is_goal(&[0.0, 3.0, 0.0, -3.0]));
    assert!(!w.is_goal(&[f32::from_bits(0.1f32.to_bits() + 1), 0.0, 1.0, 0.0]));
    assert!(!w.is_goal(&[1.5, 0.0, 0.7, 0.0]));
    let w = world_with(|c| c.goal_radius = 0.3);
    assert!(w.is_goal(&[0.25, 0.0, 1.0, 0.0]));
}

#[test]
fn invalid_action_is_rejected_without_effect() {
    let mut r = rng(36);
    let mut w = world();
    at(&mut w, 0.3, -0.7, 1.0);
    for action in [4usize, 5, 255, usize::MAX] {
        assert_eq!(
            w.step(action, &mut r),
            Err(WorldError::InvalidAction {
                action,
                n_actions: 4
            })
        );
        assert_eq!(
            w.pose(),
            Pose {
                x: 0.3,
                y: -0.7,
                heading: 1.0
            }
        );
    }
    assert!(
        !WorldError::InvalidAction {
            action: 4,
            n_actions: 4
        }
        .to_string()
        .is_empty()
    );
    assert_eq!(NavAction::from_index(4), None);
    for (i, a) in NavAction::ALL.iter().enumerate() {
        assert_eq!(NavAction::from_index(i), Some(*a));
        assert_eq!(*a as usize, i);
    }
    let names: Vec<&str> = NavAction::ALL.iter().map(|a| a.name()).collect();
    assert_eq!(names, ["advance", "retreat", "left", "right"]);
}

#[test]
fn config_validation_rejects_each_bad_field() {
    assert_eq!(NavConfig::default().validate(), Ok(()));
    type Set = fn(&mut NavConfig, f32);
    let fields: [(&str, Set); 14] = [
        ("arena_min", |c, v| c.arena_min = v),
        ("arena_max", |c, v| c.arena_max = v),
        ("goal.x", |c, v| c.goal[0] = v),
        ("goal.y", |c, v| c.goal[1] = v),
        ("goal_radius", |c, v| c.goal_radius = v),
        ("obstacle.x", |c, v| c.obstacle[0] = v),
        ("obstacle.y", |c, v| c.obstacle[1] = v),
        ("obstacle_radius", |c, v| c.obstacle_radius = v),
        ("start_x_min", |c, v| c.start_x_min = v),
        ("start_x_max", |c, v| c.start_x_max = v),
        ("start_y", |c, v| c.start_y = v),
        ("start_heading", |c, v| {
            c.start_heading = StartHeading::Fixed(v)
        }),
        ("step", |c, v| c.step = v),
        ("turn", |c, v| c.turn = v),
    ];
    let check = |c: NavConfig, want: ConfigError| {
        assert_eq!(c.validate(), Err(want));
        assert_eq!(NavWorld::new(c).err(), Some(want));
        assert!(!want.to_string().is_empty());
    };
    for (field, set) in fields {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut c = NavConfig::default();
            set(&mut c, bad);
            check(c, ConfigError::NotFinite { field });
        }
    }
    let positive: [(&str, Set); 3] = [
        ("goal_radius", |c, v| c.goal_radius = v),
        ("step", |c, v| c.step = v),
        ("obstacle_radius", |c, v| c.obstacle_radius = v),
    ];
    for (field, set) in positive {
        for bad in [0.0f32, -0.0, -0.1] {
            let mut c = NavConfig::default();
            set(&mut c, bad);
            check(c, ConfigError::NotPositive { field });
        }
    }
    let c = NavConfig {
        trial_cap: 0,
        ..NavConfig::default()
    };
    check(c, ConfigError::NotPositive { field: "trial_cap" });
    let geometry: [fn(&mut NavConfig); 6] = [
        |c| c.arena_min = c.arena_max,
        |c| c.arena_max = -3.0,
        |c| (c.start_x_min, c.start_x_max) = (0.2, 0.1),
        |c| c.start_x_min = -2.5,
        |c| c.start_x_max = 2.5,
        |c| c.start_y = 2.1,
    ];
    for f in geometry {
        let mut c = NavConfig::default();
        f(&mut c);
        assert!(
            matches!(c.validate(), Err(ConfigError::Geometry { .. })),
            "{c:?}"
        );
        assert!(NavWorld::new(c).is_err());
    }
    // Edge cases that are valid.
    let mut c = NavConfig::default();
    (c.start_x_min, c.start_x_max) = (0.25, 0.25);
    c.turn = 0.0;
    c.start_y = 2.0;
    assert_eq!(c.validate(), Ok(()));
}

#[test]
fn starts_are_drawn_from_the_start_line() {
    let mut r = rng(37);
    let mut w = world();
    let n = 20_000;
    let (mut sum_x, mut sum_abs_h, mut min_x, mut max_x) = (0.0f64, 0.0f64, 1.0f32, -1.0f32);
    for _ in 0..n {
        let obs = w.reset(&mut r).unwrap();
        let p = w.pose();
        assert_eq!(p.y, -0.7);
        assert!((-0.5..0.5).contains(&p.x), "{p:?}");
        assert!(p.heading > -PI && p.heading <= PI, "{p:?}");
        assert_eq!(obs, w.observe());
        assert!(!w.is_goal(&obs));
        sum_x += f64::from(p.x);
        sum_abs_h += f64::from(p.heading.abs());
        min_x = min_x.min(p.x);
        max_x = max_x.max(p.x);
    }
    // Uniform: mean x ≈ 0 (sd of the mean 0.002), mean |heading| ≈ π/2.
    assert!((sum_x / f64::from(n)).abs() < 0.01);
    assert!((sum_abs_h / f64::from(n) - std::f64::consts::FRAC_PI_2).abs() < 0.03);
    assert!(min_x < -0.49 && max_x > 0.49);
    // Fixed heading.
    let mut w = world_with(|c| c.start_heading = StartHeading::Fixed(1.25));
    for _ in 0..100 {
        w.reset(&mut r).unwrap();
        assert_eq!(w.pose().heading, 1.25);
    }
    // Same seed, same starts.
    let (mut a, mut b) = (world(), world());
    let (mut ra, mut rb) = (rng(5), rng(5));
    for _ in 0..100 {
        assert_eq!(a.reset(&mut ra), b.reset(&mut rb));
    }
}

#[test]
fn headings_far_outside_one_turn_are_wrapped_correctly() {
    // A fixed start heading or a pose given in any finite angle ends up
    // congruent to it, not clamped to π.
    for h in [10.0f32, -10.0, 100.0, 7.0 * PI, -12.5, 1.0e4] {
        let w = world_with(|c| c.start_heading = StartHeading::Fixed(h));
        let got = f64::from(w.pose().heading);
        assert!(angle_diff(got, f64::from(h)) < 1e-3, "{h}: {got}");
        let mut w = world();
        at(&mut w, 0.0, -0.7, h);
        let got = f64::from(w.pose().heading);
        assert!(angle_diff(got, f64::from(h)) < 1e-3, "{h}: {got}");
        assert!(got > -std::f64::consts::PI && got <= std::f64::consts::PI);
    }
}

/// `w − a` is an exact multiple of the f32 value of 2π.
fn congruent(w: f32, a: f32) -> bool {
    let k = ((f64::from(w) - f64::from(a)) / f64::from(TAU)).round();
    f64::from(w) - f64::from(a) == k * f64::from(TAU)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    #[test]
    fn wrap_angle_is_exact_within_one_turn(a in -3.0f32 * PI..3.0 * PI) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI, "{a} -> {w}");
        prop_assert!(congruent(w, a), "{a} -> {w}");
        // Idempotent.
        prop_assert_eq!(wrap_angle(w), w);
    }

    #[test]
    fn wrap_angle_is_identity_inside_the_range(a in -PI..=PI) {
        let want = if a == -PI { PI } else { a };
        prop_assert_eq!(wrap_angle(a), want);
    }

    #[test]
    fn wrap_angle_reduces_any_finite_angle(a in -1.0e6f32..1.0e6) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI, "{a} -> {w}");
        prop_assert!(congruent(w, a), "{a} -> {w}");
    }

    #[test]
    fn wrap_angle_stays_in_range_for_every_finite_f32(a in any::<f32>()) {
        prop_assume!(a.is_finite());
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI, "{a} -> {w}");
    }
}

#[test]
fn wrap_angle_edges() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert_eq!(wrap_angle(0.0), 0.0);
    assert_eq!(wrap_angle(TAU), 0.0);
    assert_eq!(wrap_angle(-TAU), 0.0);
    // 3π rounded to f32 is a hair below 3π: it wraps to a hair below π.
    assert_eq!(wrap_angle(3.0 * PI), 3.0 * PI - TAU);
    assert_eq!(wrap_angle(-3.0 * PI), -3.0 * PI + TAU);
    for a in [5.0 * PI, -5.0 * PI, 1.0e30, -1.0e30, f32::MAX, f32::MIN] {
        let w = wrap_angle(a);
        assert!(w > -PI && w <= PI && congruent(w, a), "{a} -> {w}");
    }
    assert_eq!(
        wrap_angle(f32::from_bits(PI.to_bits() + 1)),
        f32::from_bits(PI.to_bits() + 1) - TAU
    );
}

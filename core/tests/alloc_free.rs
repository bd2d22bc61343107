//! The chip has no heap: loading a model and running it must not allocate.
//!
//! A counting `#[global_allocator]` counts every allocation, reallocation
//! and deallocation made on the test thread while armed. With the model
//! bytes built beforehand, loading them (`Model::from_bytes`), 10 000
//! decisions (`Model::decisions`, `policy::select` with both policies, with
//! and without a model), control loop ticks and `control::replay` episodes
//! on `NavWorld` allocate nothing.
//! A control case proves that the counter does see allocations.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use common::{constant_spec, nav_spec, random_spec, rng};
use svrl_core::control::{self, ControlLoop, NoClock};
use svrl_core::policy::{self, Policy};
use svrl_core::rng::uniform_f32;
use svrl_core::{Model, NavConfig, NavWorld, World};

struct Counting;

thread_local! {
    // Per thread (tests run in parallel); const-initialised, no destructor:
    // safe to touch inside the allocator.
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if ARMED.with(Cell::get) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: forwards every call to `System` unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with the counter armed on this thread; returns the allocations
/// it made and its result.
fn count_allocations<T>(f: impl FnOnce() -> T) -> (usize, T) {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    let out = f();
    ARMED.with(|a| a.set(false));
    (COUNT.with(Cell::get), out)
}

#[test]
fn the_counter_sees_allocations() {
    let (n, v) = count_allocations(|| black_box(vec![1u8; 100]));
    drop(v);
    assert!(n >= 1, "{n}");
    let (n, _) = count_allocations(|| black_box(nav_spec(1, 5).to_bytes().unwrap()));
    assert!(n > 0, "the writer allocates, so it must be seen: {n}");
}

/// Loads `bytes` and does everything the chip does with it; returns a
/// checksum of the results so nothing is optimised away. Allocation-free
/// code only: no assertion here (a failing one would allocate its message).
fn run_everything(bytes: &[u8], decisions: usize) -> (u64, bool) {
    let mut ok = true;
    let mut sum = 0u64;
    let Ok(model) = Model::from_bytes(black_box(bytes)) else {
        return (0, false);
    };
    let dim = model.dim();
    let mut r = rng(2);
    let mut x = [0.0f32; 16];
    let p = Policy::Paper { epsilon: 0.3 };
    for i in 0..decisions {
        for v in x.iter_mut().take(dim) {
            *v = uniform_f32(&mut r, -3.0, 3.0);
        }
        let obs = &x[..dim];
        match model.decisions(black_box(obs)) {
            Ok(d) => sum = sum.wrapping_add(u64::from(d.as_slice()[0].to_bits())),
            Err(_) => ok = false,
        }
        let policy = if i % 2 == 0 { Policy::Greedy } else { p };
        match policy::select(policy, Some(&model), model.n_actions(), obs, &mut r) {
            Ok(d) => sum = sum.wrapping_add(d.action as u64),
            Err(_) => ok = false,
        }
        if i % 100 == 0 {
            // Without a model, and a rejected observation.
            ok &= policy::select(p, None, 4, obs, &mut r).is_ok();
            x[0] = f32::NAN;
            ok &= model.decisions(&x[..dim]).is_err();
            ok &= model.decision(0, &x[..dim + 1]).is_err();
        }
    }
    if dim == 4 && model.n_actions() == 4 {
        let mut world = NavWorld::new(NavConfig::default()).unwrap_or_else(|_| unreachable!());
        let mut lp = ControlLoop::start(&mut world, &mut r, 200).unwrap_or_else(|_| unreachable!());
        for _ in 0..50 {
            match lp.tick(Some(&model), p, &mut r, &mut NoClock) {
                Ok(Some(rec)) => sum = sum.wrapping_add(rec.decision.action as u64),
                Ok(None) => {}
                Err(_) => ok = false,
            }
        }
        for policy in [Policy::Greedy, p] {
            match control::replay(
                &mut world,
                Some(&model),
                policy,
                &mut r,
                &mut NoClock,
                5,
                300,
                |_, rec, w| {
                    sum = sum.wrapping_add(u64::from(rec.step));
                    black_box(w.observe());
                },
            ) {
                Ok(report) => sum = sum.wrapping_add(report.action_hash),
                Err(_) => ok = false,
            }
        }
        match control::replay(
            &mut world,
            None,
            p,
            &mut r,
            &mut NoClock,
            2,
            100,
            |_, _, _| {},
        ) {
            Ok(report) => sum = sum.wrapping_add(report.total_steps),
            Err(_) => ok = false,
        }
    }
    (sum, ok)
}

#[test]
fn loading_and_evaluating_a_model_allocates_nothing() {
    // Bytes built first (the writer allocates).
    let mut r = rng(3);
    let models = [
        nav_spec(4, 300).to_bytes().unwrap(),
        constant_spec(4, &[1.0, -1.0, 0.5, -0.5])
            .to_bytes()
            .unwrap(),
        // The generic (non-4-D) kernel path.
        random_spec(&mut r, 7, 8, |_, _| 40).to_bytes().unwrap(),
    ];
    for (i, bytes) in models.iter().enumerate() {
        let (allocations, (sum, ok)) = count_allocations(|| run_everything(bytes, 10_000));
        assert!(ok, "every call succeeded");
        black_box(sum);
        assert_eq!(
            allocations, 0,
            "model {i}: allocations while loading and evaluating"
        );
    }
}

#[test]
fn rejecting_a_corrupt_model_allocates_nothing() {
    let good = nav_spec(5, 20).to_bytes().unwrap();
    let mut bad = good.clone();
    bad[40] ^= 0xff;
    let truncated = &good[..good.len() - 1];
    let (allocations, results) = count_allocations(|| {
        [
            Model::from_bytes(black_box(&bad)).is_err(),
            Model::from_bytes(black_box(truncated)).is_err(),
            Model::from_bytes(black_box(&good[..3])).is_err(),
        ]
    });
    assert_eq!(results, [true; 3]);
    assert_eq!(allocations, 0);
}

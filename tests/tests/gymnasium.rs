//! Gymnasium's classic-control tasks learned by the default mode through
//! the adapter (`examples/gymnasium_adapter.py`) with `trainer learn`
//! defaults and the task's name only, then scored by `trainer evaluate`
//! with the environment's registered time limit (the adapter's default).
//! CI installs gymnasium and sets `SVRL_REQUIRE_GYMNASIUM`, so these tests
//! cannot skip there.
//!
//! MountainCar-v0 must reach Gymnasium's `reward_threshold` (−110)
//! greedily. CartPole-v1 and Acrobot-v1 must learn (well above the random
//! policy, which balances for 22 steps and scores about −500); the
//! figures against the thresholds are in docs/results/gymnasium/.

use svrl_tests::{gymnasium, run, stdout_ok, workspace_root};

use crate::json;

/// Learns `task` with seed 1 and the defaults; scores it over 100 episodes
/// with `policy`: the learning summary, the environment steps of learning,
/// and the evaluation.
fn learn_and_score(task: &str, policy: &str) -> (serde_json::Value, u64, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let (model, curve) = (dir.path().join("m.bin"), dir.path().join("curve.csv"));
    let (m, c) = (model.to_str().unwrap(), curve.to_str().unwrap());
    let adapter = workspace_root().join("examples/gymnasium_adapter.py");
    let cmd = format!("python3 {} {task}", adapter.display());
    let learned = json(&stdout_ok(&run(
        "trainer",
        &[
            "learn",
            "--env-cmd",
            &cmd,
            "--seed",
            "1",
            "--out",
            m,
            "--curve",
            c,
            "--quiet",
            "--json",
        ],
    )));
    let text = std::fs::read_to_string(&curve).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (steps_at, return_at) = (
        header.iter().position(|&h| h == "steps").unwrap(),
        header.iter().position(|&h| h == "return").unwrap(),
    );
    let mut env_steps = 0u64;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        env_steps += f[steps_at].parse::<u64>().unwrap();
        // The return column is the episode's return: −1 per step for the
        // goal tasks, +1 per step for CartPole.
        let r: f32 = f[return_at].parse().unwrap();
        assert!(r.is_finite());
    }
    let score = json(&stdout_ok(&run(
        "trainer",
        &[
            "evaluate",
            "--model",
            m,
            "--env-cmd",
            &cmd,
            "--episodes",
            "100",
            "--policy",
            policy,
            "--json",
        ],
    )));
    assert_eq!(score["episodes"], 100);
    (learned, env_steps, score)
}

fn mean_return(score: &serde_json::Value) -> f64 {
    score["total_reward"]["mean"].as_f64().unwrap()
}

#[test]
fn cartpole_learns_to_balance_within_its_budget() {
    if !gymnasium() {
        return;
    }
    let (_, steps, score) = learn_and_score("CartPole-v1", "greedy");
    // The adapter's declared budget.
    assert!(steps <= 12_500, "{steps} environment steps");
    // The registered time limit caps the episodes at 500.
    assert_eq!(score["trial_cap"], 500);
    // The random policy balances for 22 steps; three seeds of five reach
    // 500 (docs/results/gymnasium/), this one 308.
    let r = mean_return(&score);
    assert!(r >= 250.0, "CartPole-v1 mean return {r}: {score}");
}

#[test]
fn mountain_car_v0_reaches_gymnasiums_threshold_within_its_budget() {
    if !gymnasium() {
        return;
    }
    let (_, steps, score) = learn_and_score("MountainCar-v0", "greedy");
    assert!(steps <= 30_000, "{steps} environment steps");
    assert_eq!(score["trial_cap"], 200);
    let r = mean_return(&score);
    assert!(
        r >= -110.0,
        "MountainCar-v0 mean return {r} (threshold −110): {score}"
    );
    assert_eq!(score["success_rate"].as_f64(), Some(1.0), "{score}");
}

#[test]
fn acrobot_learns_within_its_budget() {
    if !gymnasium() {
        return;
    }
    let (_, steps, score) = learn_and_score("Acrobot-v1", "greedy");
    assert!(steps <= 25_000, "{steps} environment steps");
    assert_eq!(score["trial_cap"], 500);
    let r = mean_return(&score);
    assert!(r >= -250.0, "Acrobot-v1 mean return {r}: {score}");
}

//! The default learning mode, `svm-q`, through the real binaries:
//! `trainer learn` (no mode flag) → `model.bin` → `firmware-sim replay`
//! with its default rule reaching the goal; `trainer fit` on the mode's
//! transition log giving the same model bytes; `--method paper` still
//! giving the paper's model (the pinned paper-exact bytes); the mode's bad parameters rejected with one
//! clear line naming the key; the guarded deploy rule reaching the goal
//! where greedy loops.

use svrl_core::Model;
use svrl_tests::{assert_clean_failure, run, stdout_ok};

use crate::{json, learn};

#[test]
fn the_default_mode_learns_a_policy_that_replays_to_the_goal() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let s = learn(dir.path(), &["--transitions", log.to_str().unwrap()]);
    let model = dir.path().join("model.bin");
    let bytes = std::fs::read(&model).unwrap();
    let m = Model::from_bytes(&bytes).expect("the written model loads");
    assert_eq!(m.provenance().method(), "svm-q");
    assert_eq!(
        s["support_vectors"].as_u64(),
        Some(m.total_support_vectors() as u64)
    );
    assert!(m.total_support_vectors() <= 1500);
    // firmware-sim's default rule (svrl-core's recommended one, ε-greedy
    // with ε = 0.1), as the firmware runs it.
    let r = json(&stdout_ok(&run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            model.to_str().unwrap(),
            "--episodes",
            "50",
            "--seed",
            "7",
            "--json",
        ],
    )));
    assert_eq!(r["policy"], "epsilon-greedy");
    assert_eq!(r["epsilon"], 0.1);
    let rate = r["success_rate"].as_f64().unwrap();
    assert!(
        rate >= 0.9,
        "replay reached the goal in only {rate} of the episodes"
    );

    // fit on the mode's log (with its trial and part columns) replays the
    // learning run to the same bytes.
    let header = std::fs::read_to_string(&log).unwrap();
    assert!(
        header.lines().next().unwrap().ends_with(",goal,trial,part"),
        "{}",
        header.lines().next().unwrap()
    );
    let refit = dir.path().join("refit.bin");
    let f = json(&stdout_ok(&run(
        "trainer",
        &[
            "fit",
            "--transitions",
            log.to_str().unwrap(),
            "--out",
            refit.to_str().unwrap(),
            "--json",
        ],
    )));
    assert!(f["retrainings"].as_u64().unwrap() > 0, "{f}");
    assert_eq!(
        std::fs::read(&refit).unwrap(),
        bytes,
        "fit differs from learn"
    );
}

#[test]
fn the_paper_mode_stays_selectable_and_bad_mode_parameters_name_their_key() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("paper.bin");
    let o = model.to_str().unwrap();
    // The command of trainer/fixtures/paper-exact/README.md: the binary's
    // `--method paper` gives the pinned paper-exact model byte for byte
    // (trainer/tests/paper_exact.rs pins the library's run to it).
    stdout_ok(&run(
        "trainer",
        &[
            "learn", "--method", "paper", "--quiet", "--trials", "30", "--seed", "1", "--out", o,
        ],
    ));
    let paper = std::fs::read(&model).unwrap();
    let pinned = std::fs::read(
        svrl_tests::workspace_root().join("trainer/fixtures/paper-exact/learn-seed1-trials30.bin"),
    )
    .unwrap();
    assert!(
        paper == pinned,
        "learn --method paper differs from the pinned paper-exact model ({} vs {} bytes)",
        paper.len(),
        pinned.len()
    );
    let m = Model::from_bytes(&paper).unwrap();
    assert_eq!(m.provenance().method(), "paper");
    let cfg = dir.path().join("q.toml");
    for (args, needle) in [
        (&["--q-discount", "1"][..], "`svm_q.discount`"),
        (&["--q-neighbors", "0"][..], "`svm_q.neighbors`"),
        (&["--q-epsilon", "2"][..], "`svm_q.epsilon`"),
    ] {
        let mut a = vec!["learn", "--out", o];
        a.extend_from_slice(args);
        assert_clean_failure(&run("trainer", &a), needle);
    }
    std::fs::write(&cfg, "[svm_q]\nnet_radius = -1\n").unwrap();
    assert_clean_failure(
        &run(
            "trainer",
            &["learn", "--out", o, "--config", cfg.to_str().unwrap()],
        ),
        "`svm_q.net_radius`",
    );
}

/// `--policy guarded`: greedy with a memory of the episode's last 16
/// observations, so it never repeats an action at an observation it has
/// just seen. On a default model whose greedy policy loops to the cap from
/// some of 1000 fresh starts (seed 6), it reaches the goal from every one,
/// in fewer steps on average than the recommended ε-greedy rule, with no
/// random draw: a second run gives the same actions. Its flags are checked.
#[test]
fn the_guarded_rule_reaches_the_goal_where_greedy_loops() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.bin");
    stdout_ok(&run(
        "trainer",
        &["learn", "--seed", "6", "--out", model.to_str().unwrap()],
    ));
    let replay = |extra: &[&str]| {
        let mut args = vec![
            "replay",
            "--model",
            model.to_str().unwrap(),
            "--episodes",
            "1000",
            "--seed",
            "1000006",
            "--json",
        ];
        args.extend_from_slice(extra);
        json(&stdout_ok(&run("firmware-sim", &args)))
    };
    let greedy = replay(&["--policy", "greedy"]);
    let guarded = replay(&["--policy", "guarded"]);
    let recommended = replay(&[]);
    let rate = |r: &serde_json::Value| r["success_rate"].as_f64().unwrap();
    let mean = |r: &serde_json::Value| r["mean_steps"].as_f64().unwrap();
    assert!(rate(&greedy) < 0.99, "greedy does not loop here: {greedy}");
    assert_eq!(rate(&guarded), 1.0, "{guarded}");
    assert_eq!(rate(&recommended), 1.0, "{recommended}");
    assert!(
        mean(&guarded) < mean(&recommended),
        "guarded {} steps, ε-greedy {}",
        mean(&guarded),
        mean(&recommended)
    );
    assert_eq!(guarded["policy"], "guarded");
    assert_eq!(
        replay(&["--policy", "guarded", "--radius", "0"])["action_hash"],
        guarded["action_hash"]
    );
    for (args, needle) in [
        (
            &["--policy", "greedy", "--radius", "0.1"][..],
            "--radius only applies",
        ),
        (&["--policy", "guarded", "--radius", "-1"][..], "radius"),
        (&["--policy", "guarded", "--radius", "NaN"][..], "radius"),
        (
            &["--policy", "guarded", "--epsilon", "0.1"][..],
            "--epsilon only applies",
        ),
    ] {
        let mut all = vec!["replay", "--model", model.to_str().unwrap()];
        all.extend_from_slice(args);
        assert_clean_failure(&run("firmware-sim", &all), needle);
    }
}

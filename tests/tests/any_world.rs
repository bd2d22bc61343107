//! Worlds other than navigation: Mountain Car through `learn` and
//! `firmware-sim replay` (and a model refused on another world), and a
//! 6-dimensional, 5-action robot log through `fit` and the open-loop replay.

use std::fmt::Write as _;

use rand::{RngExt, SeedableRng};
use svrl_core::{Model, SvrlRng};
use svrl_tests::{run, stdout_ok};

use crate::json;

#[test]
fn mountain_car_learns_replays_in_its_world_and_is_refused_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("mc.bin");
    let m = model.to_str().unwrap();
    let s = json(&stdout_ok(&run(
        "trainer",
        &[
            "learn",
            "--world",
            "mountain-car",
            "--trials",
            "5",
            "--out",
            m,
            "--json",
        ],
    )));
    assert_eq!(s["trials"], 5);
    let bytes = std::fs::read(&model).unwrap();
    let mc = Model::from_bytes(&bytes).unwrap();
    assert_eq!(
        (mc.world(), mc.dim(), mc.n_actions()),
        ("mountain-car", 2, 3)
    );
    assert_eq!(
        mc.observation_names().iter().collect::<Vec<_>>(),
        ["position", "velocity"]
    );
    // Without --method, every world learns by svm-q, and the model says so.
    assert_eq!(mc.provenance().method(), "svm-q");
    // The replay runs in the world the model records.
    let r = json(&stdout_ok(&run(
        "firmware-sim",
        &["replay", "--model", m, "--episodes", "2", "--json"],
    )));
    assert_eq!(
        (r["world"].as_str(), r["trial_cap"].as_u64()),
        (Some("mountain-car"), Some(10_000))
    );
    assert_eq!(r["episodes"], 2);
    // And refuses another world by name.
    let out = run(
        "firmware-sim",
        &["replay", "--model", m, "--world", "navigation"],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("trained on world `mountain-car`, not `navigation`"),
        "{err}"
    );
    // A navigation model is refused on Mountain Car too.
    let nav = svrl_tests::workspace_root().join("firmware/models/default.bin");
    let out = run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            nav.to_str().unwrap(),
            "--world",
            "mountain-car",
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not `mountain-car`"));
}

/// `svm-q` learns Mountain Car (its metric from the world's bounds, an
/// input scale in the model), `fit` on its log replays the run to the same
/// bytes, and `trainer evaluate` scores it in Gymnasium's terms.
#[test]
fn svm_q_learns_mountain_car_and_fit_replays_it() {
    let dir = tempfile::tempdir().unwrap();
    let (model, log, refit) = (
        dir.path().join("mc.bin"),
        dir.path().join("mc.csv"),
        dir.path().join("refit.bin"),
    );
    let (m, l, r) = (
        model.to_str().unwrap(),
        log.to_str().unwrap(),
        refit.to_str().unwrap(),
    );
    stdout_ok(&run(
        "trainer",
        &[
            "learn",
            "--world",
            "mountain-car",
            "--trials",
            "25",
            "--out",
            m,
            "--transitions",
            l,
            "--quiet",
        ],
    ));
    let bytes = std::fs::read(&model).unwrap();
    let mc = Model::from_bytes(&bytes).unwrap();
    assert_eq!(mc.provenance().method(), "svm-q");
    assert!(mc.has_input_scale());
    // Position spans 1.7, velocity 0.14: units of their ranges.
    assert!((mc.input_scale(0) - 1.0 / 1.7).abs() < 1e-6);
    assert!((mc.input_scale(1) - 1.0 / 0.14).abs() < 1e-4);
    stdout_ok(&run("trainer", &["fit", "--transitions", l, "--out", r]));
    assert_eq!(std::fs::read(&refit).unwrap(), bytes, "fit replays learn");
    let e = json(&stdout_ok(&run(
        "trainer",
        &[
            "evaluate",
            "--model",
            m,
            "--episodes",
            "20",
            "--trial-cap",
            "200",
            "--policy",
            "greedy",
            "--json",
        ],
    )));
    assert_eq!(e["episodes"], 20);
    let (ret, len) = (
        e["total_reward"]["mean"].as_f64().unwrap(),
        e["length"]["mean"].as_f64().unwrap(),
    );
    // −1 per step: the return is minus the length.
    assert_eq!(ret, -len);
    assert!(len < 200.0, "mean length {len}");
    assert!(e["success_rate"].as_f64().unwrap() >= 0.9, "{e}");
    // Quantization is for navigation models: refused in one line, before
    // any work.
    let q = dir.path().join("mc-i16.bin");
    let out = run("trainer", &["quantize", m, "--out", q.to_str().unwrap()]);
    svrl_tests::assert_clean_failure(&out, "quantization is implemented for navigation models");
    assert!(!q.exists());
    // Navigation's plain log (split at its goal rows) fits by svm-q too.
    let model = dir.path().join("nav.bin");
    let m = model.to_str().unwrap();
    let nav_log = dir.path().join("nav.csv");
    std::fs::write(
        &nav_log,
        "s_d1,s_th1,s_d2,s_th2,action,t_d1,t_th1,t_d2,t_th2,goal\n\
         1.5,0.1,2,0.2,0,1.4,0.1,1.9,0.2,0\n1.4,0.1,1.9,0.2,0,0.3,0.1,0.8,0.2,1\n",
    )
    .unwrap();
    stdout_ok(&run(
        "trainer",
        &[
            "fit",
            "--transitions",
            nav_log.to_str().unwrap(),
            "--out",
            m,
        ],
    ));
    let bytes = std::fs::read(&model).unwrap();
    let nav = Model::from_bytes(&bytes).unwrap();
    assert_eq!(
        (nav.world(), nav.provenance().method()),
        ("navigation", "svm-q")
    );
}

/// A log of a 6-D task with 5 actions: a point in [−1, 1]^6; action k < 5
/// moves component k by −0.1 · sign, and the goal is |x_0| < 0.1. The columns
/// are in a shuffled order with an extra one, as a robot's log might be.
fn six_d_log() -> String {
    let mut rng = SvrlRng::seed_from_u64(3);
    let names = ["px", "py", "pz", "roll", "pitch", "yaw"];
    let mut text = String::from("stamp");
    for n in names.iter().rev() {
        let _ = write!(text, ",t_{n}");
    }
    text.push_str(",goal,action");
    for n in names {
        let _ = write!(text, ",s_{n}");
    }
    text.push('\n');
    let mut row = 0;
    for _ in 0..6 {
        let mut x: Vec<f32> = (0..6).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        x[0] = rng.random_range(0.5f32..1.0);
        for _ in 0..200 {
            let a = if rng.random_range(0..3) == 0 {
                0
            } else {
                rng.random_range(0..5)
            };
            let mut y = x.clone();
            y[a] -= 0.1 * y[a].signum();
            let goal = y[0].abs() < 0.1;
            row += 1;
            let _ = write!(text, "{row}");
            for v in y.iter().rev() {
                let _ = write!(text, ",{v}");
            }
            let _ = write!(text, ",{},{a}", u8::from(goal));
            for v in &x {
                let _ = write!(text, ",{v}");
            }
            text.push('\n');
            x = y;
            if goal {
                break;
            }
        }
    }
    text
}

#[test]
fn a_six_dimensional_five_action_log_fits_and_replays_open_loop() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("robot.csv");
    let text = six_d_log();
    std::fs::write(&log, &text).unwrap();
    let model = dir.path().join("robot.bin");
    let s = json(&stdout_ok(&run(
        "trainer",
        &[
            "fit",
            "--transitions",
            log.to_str().unwrap(),
            "--out",
            model.to_str().unwrap(),
            "--sigma-value",
            "0.4",
            "--sigma-gen",
            "0.6",
            "--json",
        ],
    )));
    let rows = text.lines().count() - 1;
    assert_eq!(s["rows"].as_u64(), Some(rows as u64));
    assert!(s["retrainings"].as_u64().unwrap() >= 1, "{s}");
    let bytes = std::fs::read(&model).unwrap();
    let m = Model::from_bytes(&bytes).unwrap();
    assert_eq!((m.world(), m.dim(), m.n_actions()), ("custom", 6, 5));
    assert_eq!(
        m.observation_names().iter().collect::<Vec<_>>(),
        ["px", "py", "pz", "roll", "pitch", "yaw"]
    );
    assert!(m.total_support_vectors() > 0);
    // The log itself is an observation file (its `s_` columns, by name).
    let out = stdout_ok(&run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            model.to_str().unwrap(),
            "--observations",
            log.to_str().unwrap(),
        ],
    ));
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("row,g0,g1,g2,g3,g4,action"));
    assert_eq!(lines.count(), rows);
    // Closed loop needs a world firmware-sim has.
    let out = run(
        "firmware-sim",
        &["replay", "--model", model.to_str().unwrap()],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--observations"));
}

#[test]
fn a_log_with_an_action_past_the_limit_is_refused_with_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bad.csv");
    std::fs::write(&log, "s_a,action,t_a,goal\n0.5,1,0.4,0\n0.4,8,0.3,1\n").unwrap();
    let model = dir.path().join("x.bin");
    let out = run(
        "trainer",
        &[
            "fit",
            "--transitions",
            log.to_str().unwrap(),
            "--out",
            model.to_str().unwrap(),
        ],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv:3: column 2 `action`: action 8 is not in 0..8"),
        "{err}"
    );
    assert!(!model.exists());
}

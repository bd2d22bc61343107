//! `trainer learn --env-cmd`: the Python example simulator learns, its
//! 6-D 5-action log fits and replays open loop; each way a simulator can
//! fail ends the run with one line naming the step and leaves the model as
//! it was; Gymnasium's MountainCar-v0 through the adapter reaches the goal
//! like the built-in Mountain Car.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use svrl_core::Model;
use svrl_tests::{assert_clean_failure, output_within, run, stdout_ok, workspace_root};

use crate::json;

fn example(path: &str) -> PathBuf {
    workspace_root().join(path)
}

/// `python3 'SCRIPT' ARGS` as an `--env-cmd` value.
fn py(script: &Path, args: &str) -> String {
    format!("python3 '{}' {args}", script.display())
}

/// How long a run that should end in seconds may take before it counts as
/// hanging (a hang guard, far above the time on a loaded machine).
const HANG_GUARD: Duration = Duration::from_secs(300);

fn trainer(args: &[&str]) -> Output {
    run("trainer", args)
}

#[test]
fn the_python_example_learns_and_its_six_d_five_action_log_fits_and_replays_open_loop() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    let (model, log, curve) = (p("point.bin"), p("log.csv"), p("curve.csv"));
    let cmd = py(
        &example("examples/env/point_world.py"),
        "--dim 6 --actions 5",
    );
    // The paper's method (the default mode, svm-q, has tests of its own).
    let s = json(&stdout_ok(&trainer(&[
        "learn",
        "--env-cmd",
        &cmd,
        "--method",
        "paper",
        "--trials",
        "20",
        "--out",
        &model,
        "--transitions",
        &log,
        "--curve",
        &curve,
        "--json",
    ])));
    assert_eq!(s["trials"], 20);
    assert_eq!(s["first_success_trial"], 1, "{s}");
    assert!(s["successes"].as_u64().unwrap() >= 15, "{s}");
    // Learning shortens the trials: the last ten against the first, random one.
    let steps: Vec<f64> = std::fs::read_to_string(&curve)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let last10 = steps[10..].iter().sum::<f64>() / 10.0;
    assert!(
        last10 < steps[0],
        "trial 1: {}, last 10: {last10}",
        steps[0]
    );

    let bytes = std::fs::read(&model).unwrap();
    let m = Model::from_bytes(&bytes).unwrap();
    assert_eq!((m.world(), m.dim(), m.n_actions()), ("point-world", 6, 5));
    assert_eq!(
        m.observation_names().iter().collect::<Vec<_>>(),
        ["x0", "x1", "x2", "x3", "x4", "x5"]
    );
    assert_eq!(
        m.action_names().iter().collect::<Vec<_>>(),
        ["a0:x0-", "a1:x0+", "a2:x1+", "a3:x2-", "a4:x3+"]
    );
    assert_eq!(m.provenance().method(), "paper");

    // No built-in world of that name: closed-loop replay is refused.
    let out = run("firmware-sim", &["replay", "--model", &model]);
    let err = assert_clean_failure(&out, "--observations");
    assert!(err.contains("`point-world`"), "{err}");

    // The log fits to the same decision functions, and both models replay
    // it open loop with the same decisions.
    let header = std::fs::read_to_string(&log).unwrap();
    let rows = header.lines().count() - 1;
    assert!(header.starts_with("s_x0,s_x1,s_x2,s_x3,s_x4,s_x5,action,t_x0,"));
    let fitted = p("fit.bin");
    let f = json(&stdout_ok(&trainer(&[
        "fit",
        "--method",
        "paper",
        "--transitions",
        &log,
        "--out",
        &fitted,
        "--world",
        "point-world",
        "--actions",
        "5",
        "--json",
    ])));
    assert_eq!(f["rows"].as_u64(), Some(rows as u64));
    let fb = std::fs::read(&fitted).unwrap();
    let fm = Model::from_bytes(&fb).unwrap();
    assert_eq!(
        (fm.world(), fm.dim(), fm.n_actions()),
        ("point-world", 6, 5)
    );
    let replay = |model: &str| {
        stdout_ok(&run(
            "firmware-sim",
            &["replay", "--model", model, "--observations", &log],
        ))
    };
    let learned = replay(&model);
    assert_eq!(learned.lines().next(), Some("row,g0,g1,g2,g3,g4,action"));
    assert_eq!(learned.lines().count(), rows + 1);
    assert_eq!(learned, replay(&fitted));
}

#[test]
fn the_declared_trial_cap_applies_unless_the_flag_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let curve = dir.path().join("curve.csv");
    let model = dir.path().join("m.bin");
    // The goal is at least 4 steps away: with a cap of 3 (declared) or 2
    // (the flag over the declaration) no trial reaches it.
    for (flag, cap) in [(None, "3"), (Some("2"), "2")] {
        let cmd = py(&example("examples/env/point_world.py"), "--trial-cap 3");
        let mut args = vec![
            "learn",
            "--env-cmd",
            &cmd,
            "--trials",
            "4",
            "--out",
            model.to_str().unwrap(),
            "--curve",
            curve.to_str().unwrap(),
            // The paper's method learns from goal rows only: no goal, no model.
            "--method",
            "paper",
        ];
        if let Some(f) = flag {
            args.extend(["--trial-cap", f]);
        }
        let out = trainer(&args);
        assert_clean_failure(&out, "no trial reached the goal in 4 trials");
        let text = std::fs::read_to_string(&curve).unwrap();
        let steps: Vec<&str> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap())
            .collect();
        assert_eq!(steps, [cap; 4], "{flag:?}");
        assert!(!model.exists());
    }
}

/// The faulty simulator in `mode`, misbehaving at trial 2, step 3.
fn faulty(mode: &str, trial: u32, step: u32) -> String {
    py(
        &example("tests/sims/faulty_env.py"),
        &format!("{mode} {trial} {step}"),
    )
}

#[test]
fn every_simulator_failure_names_the_step_and_leaves_the_model_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("model.bin");
    let transitions = dir.path().join("log.csv");
    let old = b"an existing model, not to be touched".to_vec();
    let step = "at trial 2, step 3 (action ";
    let decl = "at the declaration (its first line)";
    let cases: &[(&str, u32, &[&str])] = &[
        (
            "crash",
            2,
            &[
                step,
                "exited with status 1",
                "stderr ended with: RuntimeError: simulated crash",
            ],
        ),
        ("hang", 2, &[step, "no reply within 10 s (--env-timeout)"]),
        (
            "malformed",
            2,
            &[step, "malformed line: `this is not json`"],
        ),
        (
            "wrong-dim",
            2,
            &[
                step,
                "the observation has 3 components, the declared dimension is 2",
            ],
        ),
        ("nan", 2, &[step, "holds NaN or Infinity"]),
        (
            "close",
            2,
            &[
                step,
                "output ended before the reply (it exited with status 0)",
            ],
        ),
        ("long", 2, &[step, "longer than 65536 bytes"]),
        ("error", 2, &[step, "reported an error: motor driver fault"]),
        ("wrong-protocol", 0, &[decl, "protocol 7"]),
        (
            "builtin-name",
            0,
            &[decl, "`navigation` is that of a built-in world"],
        ),
        (
            "malformed",
            0,
            &[decl, "malformed line: `{\"protocol\": 1,`"],
        ),
    ];
    for &(mode, trial, needles) in cases {
        std::fs::write(&out_path, &old).unwrap();
        // A run that waited for the hanging simulator (an hour) instead of
        // --env-timeout would be killed here and fail the test.
        let out = output_within(
            Command::new(svrl_tests::bin("trainer")).args([
                "learn",
                "--env-cmd",
                &faulty(mode, trial, 3),
                // Long enough for Python to start on a loaded machine (a
                // shorter one timed out at the declaration there); only
                // the hanging case waits for it.
                "--env-timeout",
                "10",
                "--trials",
                "5",
                "--out",
                out_path.to_str().unwrap(),
                "--transitions",
                transitions.to_str().unwrap(),
            ]),
            HANG_GUARD,
        );
        let err = assert_clean_failure(&out, needles[0]);
        for n in needles {
            assert!(err.contains(n), "{mode}: `{n}` not in: {err}");
        }
        assert!(err.starts_with("error: simulator `python3 "), "{err}");
        assert_eq!(std::fs::read(&out_path).unwrap(), old, "{mode}");
        assert!(!transitions.exists(), "{mode}");
    }
    // --env-log keeps all of its stderr.
    let log = dir.path().join("sim.log");
    let out = trainer(&[
        "learn",
        "--env-cmd",
        &faulty("crash", 2, 3),
        "--env-log",
        log.to_str().unwrap(),
        "--out",
        out_path.to_str().unwrap(),
    ]);
    assert_clean_failure(&out, "RuntimeError: simulated crash");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(
        text.starts_with("Traceback (most recent call last):")
            && text.trim_end().ends_with("RuntimeError: simulated crash"),
        "{text}"
    );
    // The same simulator without a fault runs to the end.
    let s = json(&stdout_ok(&trainer(&[
        "learn",
        "--env-cmd",
        &faulty("none", 0, 0),
        "--trials",
        "5",
        "--out",
        out_path.to_str().unwrap(),
        "--json",
    ])));
    assert_eq!(s["trials"], 5, "{s}");
    // A command that cannot start, or cannot be split.
    let out = trainer(&[
        "learn",
        "--env-cmd",
        "no-such-simulator-xyz --x",
        "--out",
        "m.bin",
    ]);
    assert_clean_failure(
        &out,
        "simulator `no-such-simulator-xyz --x` at start: cannot start it",
    );
    let out = trainer(&["learn", "--env-cmd", "python3 'sim.py", "--out", "m.bin"]);
    assert_clean_failure(&out, "a single quote is not closed");
    // Flags that do not go with it.
    let out = trainer(&[
        "learn",
        "--env-cmd",
        "x",
        "--world",
        "navigation",
        "--out",
        "m.bin",
    ]);
    assert!(!out.status.success());
    let out = trainer(&[
        "learn",
        "--env-cmd",
        "x",
        "--env-timeout",
        "0",
        "--out",
        "m.bin",
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a number of seconds"));
}

#[cfg(target_os = "linux")]
#[test]
fn a_hanging_simulator_is_killed() {
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pid");
    let out = output_within(
        Command::new(svrl_tests::bin("trainer"))
            .args([
                "learn",
                "--env-cmd",
                &faulty("hang", 1, 2),
                "--env-timeout",
                "10",
                "--out",
                dir.path().join("m.bin").to_str().unwrap(),
            ])
            .env("FAULTY_ENV_PID_FILE", &pid_file),
        HANG_GUARD,
    );
    assert_clean_failure(&out, "at trial 1, step 2 (action ");
    let pid = std::fs::read_to_string(&pid_file).unwrap();
    let proc = PathBuf::from(format!("/proc/{}", pid.trim()));
    // Gone, or a zombie of a parent that has exited, about to be reaped.
    // The kill is delivered asynchronously, so wait for it; a simulator
    // that was not killed sleeps for an hour and outlives the guard.
    let t0 = Instant::now();
    while proc.exists()
        && !std::fs::read_to_string(proc.join("stat"))
            .unwrap_or_default()
            .contains(") Z ")
    {
        assert!(t0.elapsed() < HANG_GUARD, "pid {pid} still runs");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn gymnasium_mountain_car_through_the_adapter_reaches_the_goal_like_the_built_in_one() {
    if !svrl_tests::gymnasium() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    // The built-in world's trial cap in place of Gymnasium's time limit.
    let cmd = py(
        &example("examples/gymnasium_adapter.py"),
        "MountainCar-v0 --max-episode-steps 10000",
    );
    let learn = |extra: &[&str], model: &str, log: &str, curve: &str| {
        // The paper's method in both: the same random first trial.
        let mut args = vec![
            "learn",
            "--method",
            "paper",
            "--trials",
            "3",
            "--out",
            model,
            "--transitions",
            log,
            "--curve",
            curve,
            "--json",
        ];
        args.extend_from_slice(extra);
        json(&stdout_ok(&trainer(&args)))
    };
    let g = learn(
        &[
            "--env-cmd",
            &cmd,
            "--sigma-value",
            "0.03",
            "--sigma-gen",
            "0.05",
            "--d-th",
            "0.02",
        ],
        &p("gym.bin"),
        &p("gym.csv"),
        &p("gym-curve.csv"),
    );
    assert_eq!(g["first_success_trial"], 1, "{g}");
    let bytes = std::fs::read(p("gym.bin")).unwrap();
    let m = Model::from_bytes(&bytes).unwrap();
    assert_eq!(
        (m.world(), m.dim(), m.n_actions()),
        ("gym-MountainCar-v0", 2, 3)
    );
    assert_eq!(
        m.observation_names().iter().collect::<Vec<_>>(),
        ["position", "velocity"]
    );
    // The goal rows are exactly the built-in world's goal states
    // (position ≥ 0.5 moving right), the other rows none.
    let log = std::fs::read_to_string(p("gym.csv")).unwrap();
    let mut lines = log.lines();
    assert_eq!(
        lines.next(),
        Some("s_position,s_velocity,action,t_position,t_velocity,goal")
    );
    let mut goals = 0;
    for l in lines {
        let v: Vec<f32> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let built_in_goal = v[3] >= 0.5 && v[4] >= 0.0;
        assert_eq!(built_in_goal, v[5] == 1.0, "{l}");
        assert!((-1.2..=0.6).contains(&v[3]) && v[4].abs() <= 0.07, "{l}");
        goals += usize::from(built_in_goal);
    }
    assert!(goals >= 1);
    // Same seed, same random first trial in the built-in Mountain Car: the
    // trajectories differ only by f64 against f32 rounding, so the goal
    // comes at the same step.
    let b = learn(
        &["--world", "mountain-car"],
        &p("mc.bin"),
        &p("mc.csv"),
        &p("mc-curve.csv"),
    );
    assert_eq!(b["first_success_trial"], 1, "{b}");
    let first = |curve: &str| {
        std::fs::read_to_string(p(curve))
            .unwrap()
            .lines()
            .nth(1)
            .unwrap()
            .to_string()
    };
    let (gf, bf) = (first("gym-curve.csv"), first("mc-curve.csv"));
    assert_eq!(gf.split(',').nth(1), bf.split(',').nth(1), "{gf} / {bf}");
}

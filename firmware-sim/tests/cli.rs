//! End-to-end tests of the `firmware-sim` binary on models written in the
//! test with `ModelSpec::to_bytes`.

use std::f32::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use svrl_core::NavConfig;
use svrl_core::model::{ActionSpec, ModelSpec};
use svrl_core::world::NavWorld;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_firmware-sim"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run firmware-sim")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("utf-8 stdout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("utf-8 stderr")
}

/// Asserts a clean failure: non-zero exit, one `error: …` line on stderr, no
/// panic, nothing on stdout; returns the line.
fn fails_with_one_line(o: &Output) -> String {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.lines().count(), 1, "not one line: {err:?}");
    assert!(err.starts_with("error: "), "{err:?}");
    assert!(o.stdout.is_empty(), "stdout: {}", stdout(o));
    err.trim_end().to_string()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "failed: {}", stderr(o));
    stdout(o)
}

/// A small 4-action model whose decision values vary over the arena.
fn small_model() -> Vec<u8> {
    let mut actions = Vec::new();
    for k in 0..4 {
        let mut sv = Vec::new();
        let mut coefs = Vec::new();
        for i in 0..6 {
            let t = (k * 6 + i) as f32;
            sv.extend_from_slice(&[
                0.3 + 0.25 * i as f32,
                -PI + 0.9 * ((t * 1.7) % 7.0),
                0.4 + 0.2 * ((t * 0.7) % 5.0),
                -PI + 0.8 * ((t * 2.3) % 7.5),
            ]);
            coefs.push(if (i + k) % 2 == 0 { 0.8 } else { -0.6 } + 0.05 * t);
        }
        actions.push(ActionSpec {
            gamma: 2.0,
            bias: -0.1 * k as f32,
            support_vectors: sv,
            coefs,
        });
    }
    spec_bytes(4, actions)
}

fn spec_bytes(dim: usize, actions: Vec<ActionSpec>) -> Vec<u8> {
    ModelSpec::new(dim, actions)
        .to_bytes()
        .expect("valid model")
}

/// A hand-written controller: near the obstacle, turn until it is beside the
/// robot and go round it while the goal is on its side; elsewhere face the
/// goal and advance. Every "advance" window is wider than one turn (0.2π),
/// so an approximation of it cannot turn past the window forever.
fn teacher(obs: &[f32; 4]) -> usize {
    let [_d1, t1, d2, t2] = *obs;
    let near = d2 < 0.7;
    let go_round = near && t2.abs() <= 0.65 * PI && (t1 > 0.0) == (t2 > 0.0);
    if near && t2.abs() < 0.35 * PI {
        if t2 > 0.0 { 3 } else { 2 }
    } else if go_round || t1.abs() < 0.15 * PI {
        0
    } else if t1 > 0.0 {
        2
    } else {
        3
    }
}

/// An RBF model imitating [`teacher`]: 3000 observations visited by the
/// teacher with 30 % random actions, each a support vector (coefficient 1)
/// of the teacher's action there, so the largest decision value is a
/// kernel-weighted vote of nearby visited states (γ = 30).
fn teacher_model() -> Vec<u8> {
    use rand::SeedableRng;
    use svrl_core::World;
    use svrl_core::rng::below;
    let mut world = NavWorld::new(NavConfig::default()).unwrap();
    let mut rng = svrl_core::SvrlRng::seed_from_u64(99);
    let mut actions: Vec<ActionSpec> = (0..4)
        .map(|_| ActionSpec {
            gamma: 30.0,
            bias: 0.0,
            support_vectors: Vec::new(),
            coefs: Vec::new(),
        })
        .collect();
    let mut obs = world.reset(&mut rng).unwrap();
    let mut steps = 0;
    for _ in 0..3000 {
        let best = teacher(&obs);
        let a = &mut actions[best];
        a.support_vectors.extend_from_slice(&obs);
        a.coefs.push(1.0);
        let act = if below(&mut rng, 100) < 30 {
            below(&mut rng, 4) as usize
        } else {
            best
        };
        let out = world.step(act, &mut rng).unwrap();
        obs = out.observation;
        steps += 1;
        if out.goal || steps > 200 {
            obs = world.reset(&mut rng).unwrap();
            steps = 0;
        }
    }
    spec_bytes(4, actions)
}

struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Self {
        Self {
            dir: tempfile::tempdir().unwrap(),
        }
    }

    fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    let out = ok(o);
    assert_eq!(out.lines().count(), 1, "{out}");
    serde_json::from_str(&out).expect("JSON")
}

#[test]
fn json_report_has_the_keys() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let v = json(&run(&[
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "5",
        "--trial-cap",
        "200",
        "--json",
    ]));
    svrl_tests::assert_keys(&v, svrl_tests::keys::REPLAY_REPORT, "replay --json");
    assert_eq!(v["episodes"], 5);
    assert_eq!(v["policy"], "epsilon-greedy");
    assert_eq!(v["epsilon"], 0.1);
    assert_eq!(v["seed"], 1);
    assert_eq!(v["hz"], 50.0);
    assert_eq!(v["support_vectors"], 24);
    assert_eq!(v["trial_cap"], 200);
    assert_eq!(v["firmware_world"], false);
    let hash = v["action_hash"].as_str().unwrap();
    assert_eq!(hash.len(), 16);
    assert!(
        hash.chars()
            .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
    );
    let steps = v["total_steps"].as_u64().unwrap();
    assert!((5..=5 * 200).contains(&steps));
    assert_eq!(v["decisions"].as_u64(), Some(steps));
    assert!(v["max_steps"].as_u64().unwrap() <= 200);
    let mean = v["mean_steps"].as_f64().unwrap();
    assert!((mean - steps as f64 / 5.0).abs() < 1e-9);
    assert!(v["decision_us_max"].as_f64().unwrap() >= v["decision_us_mean"].as_f64().unwrap());
}

#[test]
fn text_report_ends_with_the_firmware_line() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let args = [
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "3",
        "--trial-cap",
        "100",
    ];
    let text = ok(&run(&args));
    for label in [
        "episodes",
        "successes",
        "steps",
        "decision time",
        "deadline misses",
        "support vectors",
        "action_hash",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(label)),
            "no {label}: {text}"
        );
    }
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = json(&run(&json_args));
    // The last line is svrl-core's report line of the same totals.
    let n = |k: &str| v[k].as_u64().unwrap();
    let totals = svrl_core::ReplayReport {
        episodes: n("episodes") as u32,
        successes: n("successes") as u32,
        total_steps: n("total_steps"),
        max_steps: n("max_steps") as u32,
        action_hash: u64::from_str_radix(v["action_hash"].as_str().unwrap(), 16).unwrap(),
    };
    let last = text.lines().last().unwrap();
    assert_eq!(
        last,
        totals.line(svrl_core::Policy::RECOMMENDED).to_string()
    );
    assert!(
        last.starts_with("policy=epsilon-greedy episodes=3 "),
        "{last}"
    );
}

#[test]
fn the_default_policy_is_the_recommended_rule() {
    // svrl-core's recommended deploy rule, ε-greedy with ε = 0.1: no
    // `--policy` decides exactly as `--policy epsilon-greedy --epsilon 0.1`,
    // and not as greedy, in closed and in open loop.
    use std::fmt::Write as _;
    assert_eq!(
        svrl_core::Policy::RECOMMENDED,
        svrl_core::Policy::EpsilonGreedy { epsilon: 0.1 }
    );
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let cap = ["--trial-cap", "300"];
    let with = |extra: &[&str]| {
        let mut a = cap.to_vec();
        a.extend_from_slice(extra);
        hash_of(&m, &a)
    };
    let default = with(&[]);
    assert_eq!(
        default,
        with(&["--policy", "epsilon-greedy", "--epsilon", "0.1"])
    );
    assert_eq!(default, with(&["--policy", "epsilon-greedy"]));
    assert_ne!(default, with(&["--policy", "greedy"]));
    assert_ne!(
        default,
        with(&["--policy", "epsilon-greedy", "--epsilon", "0.3"])
    );

    // Open loop: 200 observations from the task's ranges, one generator.
    let mut csv = String::from("d1,th1,d2,th2\n");
    for i in 0..200u32 {
        let t = i as f32;
        let _ = writeln!(
            csv,
            "{},{},{},{}",
            (t * 0.37) % 4.0,
            ((t * 0.91) % 6.2) - 3.1,
            (t * 0.53) % 4.0,
            ((t * 1.27) % 6.2) - 3.1
        );
    }
    let obs = f.file("obs.csv", csv.as_bytes());
    let open = |extra: &[&str]| {
        let mut a = vec![
            "replay",
            "--model",
            s(&m),
            "--observations",
            s(&obs),
            "--json",
        ];
        a.extend_from_slice(extra);
        json(&run(&a))
    };
    let v = open(&[]);
    assert_eq!(v["policy"], "epsilon-greedy");
    assert_eq!(v["epsilon"], 0.1);
    let explicit = open(&["--policy", "epsilon-greedy", "--epsilon", "0.1"]);
    assert_eq!(v["action_hash"], explicit["action_hash"]);
    assert_ne!(
        v["action_hash"],
        open(&["--policy", "greedy"])["action_hash"]
    );
}

fn hash_of(model: &Path, extra: &[&str]) -> String {
    let mut args = vec!["replay", "--model", s(model), "--episodes", "4", "--json"];
    args.extend_from_slice(extra);
    json(&run(&args))["action_hash"]
        .as_str()
        .unwrap()
        .to_string()
}

#[test]
fn same_seed_same_hash_different_seed_different() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    for policy in [
        &["--policy", "greedy"][..],
        &["--policy", "paper"],
        &["--policy", "epsilon-greedy"],
        &[],
    ] {
        let cap = ["--trial-cap", "300"];
        let with = |seed: &str| {
            let mut a = policy.to_vec();
            a.extend_from_slice(&cap);
            a.extend_from_slice(&["--seed", seed]);
            hash_of(&m, &a)
        };
        assert_eq!(with("7"), with("7"), "{policy:?}");
        assert_ne!(with("7"), with("8"), "{policy:?}");
    }
    // ε changes the paper rule's choices.
    let a = hash_of(
        &m,
        &[
            "--policy",
            "paper",
            "--epsilon",
            "0.3",
            "--trial-cap",
            "300",
        ],
    );
    let b = hash_of(
        &m,
        &[
            "--policy",
            "paper",
            "--epsilon",
            "0.9",
            "--trial-cap",
            "300",
        ],
    );
    assert_ne!(a, b);
    // The default ε of paper is 0.3.
    assert_eq!(a, hash_of(&m, &["--policy", "paper", "--trial-cap", "300"]));
}

#[test]
fn hash_matches_core_replay_in_process() {
    // The binary's hash is `control::replay`'s with the firmware's protocol.
    use rand::SeedableRng;
    use svrl_core::control::{self, NoClock};
    use svrl_core::{Model, Policy, SvrlRng};
    let f = Fixture::new();
    let bytes = small_model();
    let m = f.file("m.bin", &bytes);
    let model = Model::from_bytes(&bytes).unwrap();
    for (name, policy) in [
        ("greedy", Policy::Greedy),
        ("paper", Policy::Paper { epsilon: 0.3 }),
        ("epsilon-greedy", Policy::RECOMMENDED),
    ] {
        let nav = NavConfig::default();
        let mut world = NavWorld::new(nav).unwrap();
        let mut rng = SvrlRng::seed_from_u64(5);
        let r = control::replay(
            &mut world,
            Some(&model),
            policy,
            &mut rng,
            &mut NoClock,
            3,
            nav.trial_cap,
            |_, _, _| {},
        )
        .unwrap();
        let v = json(&run(&[
            "replay",
            "--model",
            s(&m),
            "--episodes",
            "3",
            "--seed",
            "5",
            "--policy",
            name,
            "--json",
        ]));
        assert_eq!(v["action_hash"], format!("{:016x}", r.action_hash));
        assert_eq!(v["total_steps"], r.total_steps);
        assert_eq!(v["successes"], r.successes);
        assert_eq!(v["firmware_world"], true);
    }
}

#[test]
fn world_flags_change_the_run() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let base = hash_of(&m, &["--trial-cap", "300"]);
    assert_ne!(
        base,
        hash_of(&m, &["--trial-cap", "300", "--heading", "north"])
    );
    assert_ne!(base, hash_of(&m, &["--trial-cap", "300", "--step", "0.05"]));
    let v = json(&run(&[
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "2",
        "--trial-cap",
        "50",
        "--heading",
        "north",
        "--json",
    ]));
    assert_eq!(v["heading"], "north");
    assert_eq!(v["firmware_world"], false);
}

#[test]
fn trace_has_header_and_one_row_per_step() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let trace = f.path("out/trace.csv");
    std::fs::create_dir(trace.parent().unwrap()).unwrap();
    let v = json(&run(&[
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "3",
        "--trial-cap",
        "150",
        "--policy",
        "paper",
        "--trace",
        s(&trace),
        "--json",
    ]));
    let text = std::fs::read_to_string(&trace).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "episode,step,d1,th1,d2,th2,g0,g1,g2,g3,action,random,x,y,heading,goal,collided,reset"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, v["total_steps"].as_u64().unwrap());
    let mut prev: Option<(u32, u32)> = None;
    let mut goals = 0;
    for r in &rows {
        assert_eq!(r.len(), 18);
        let ep: u32 = r[0].parse().unwrap();
        let step: u32 = r[1].parse().unwrap();
        match prev {
            Some((pe, ps)) if pe == ep => assert_eq!(step, ps + 1),
            Some((pe, _)) => {
                assert_eq!(ep, pe + 1);
                assert_eq!(step, 1);
            }
            None => assert_eq!((ep, step), (0, 1)),
        }
        prev = Some((ep, step));
        for x in &r[2..10] {
            assert!(x.parse::<f32>().unwrap().is_finite());
        }
        assert!(r[10].parse::<usize>().unwrap() < 4);
        for flag in [11, 15, 16, 17] {
            assert!(r[flag] == "0" || r[flag] == "1");
        }
        goals += usize::from(r[15] == "1");
    }
    assert_eq!(prev.unwrap().0, 2);
    assert_eq!(goals as u64, v["successes"].as_u64().unwrap());
    // Only the trace is in its directory: the temp file was renamed.
    assert_eq!(
        std::fs::read_dir(trace.parent().unwrap()).unwrap().count(),
        1
    );
}

#[test]
fn failed_trace_destination_is_one_line_error() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let trace = f.path("no/such/dir/trace.csv");
    let e = fails_with_one_line(&run(&[
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "1",
        "--trace",
        s(&trace),
    ]));
    assert!(e.contains("trace.csv"), "{e}");
}

#[test]
fn open_loop_prints_decisions_per_row() {
    let f = Fixture::new();
    let bytes = small_model();
    let m = f.file("m.bin", &bytes);
    let obs = f.file(
        "obs.csv",
        b"d1,th1,d2,th2,comment\n1.5,0.3,0.7,-1.0,a\n0.9,-2.0,1.2,2.5,b\n\n2.0,3.1,0.5,0.0,c\n",
    );
    let out = ok(&run(&[
        "replay",
        "--model",
        s(&m),
        "--observations",
        s(&obs),
        "--policy",
        "greedy",
    ]));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "row,g0,g1,g2,g3,action");
    assert_eq!(lines.len(), 4);
    let model = svrl_core::Model::from_bytes(&bytes).unwrap();
    let inputs = [
        [1.5f32, 0.3, 0.7, -1.0],
        [0.9, -2.0, 1.2, 2.5],
        [2.0, 3.1, 0.5, 0.0],
    ];
    for (i, (line, x)) in lines[1..].iter().zip(inputs).enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 6);
        assert_eq!(fields[0], (i + 1).to_string());
        let want = model.decisions(&x).unwrap();
        let got: Vec<f32> = fields[1..5].iter().map(|v| v.parse().unwrap()).collect();
        // Printed in shortest round-trip form: bit-identical.
        assert_eq!(got, want.as_slice());
        assert_eq!(
            fields[5].parse::<usize>().unwrap(),
            svrl_core::policy::argmax(want.as_slice())
        );
    }
    // JSON form.
    let v = json(&run(&[
        "replay",
        "--model",
        s(&m),
        "--observations",
        s(&obs),
        "--policy",
        "greedy",
        "--json",
    ]));
    assert_eq!(v["policy"], "greedy");
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[2]["row"], 3);
    assert_eq!(rows[2]["line"], 5);
    assert_eq!(rows[0]["values"].as_array().unwrap().len(), 4);
    let mut hash = svrl_core::control::ActionHash::new();
    for r in rows {
        hash.push(r["action"].as_u64().unwrap() as usize);
    }
    assert_eq!(v["action_hash"], format!("{:016x}", hash.value()));
    // Paper: reproducible for a seed.
    let paper = |seed: &str| {
        ok(&run(&[
            "replay",
            "--model",
            s(&m),
            "--observations",
            s(&obs),
            "--policy",
            "paper",
            "--epsilon",
            "1",
            "--seed",
            seed,
        ]))
    };
    assert_eq!(paper("3"), paper("3"));
}

#[test]
fn trace_fed_back_open_loop_gives_the_same_decisions() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let trace = f.path("trace.csv");
    ok(&run(&[
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "2",
        "--trial-cap",
        "100",
        "--policy",
        "greedy",
        "--trace",
        s(&trace),
    ]));
    // Greedy: the recorded actions depend on the observations alone.
    let out = ok(&run(&[
        "replay",
        "--model",
        s(&m),
        "--observations",
        s(&trace),
        "--policy",
        "greedy",
    ]));
    let text = std::fs::read_to_string(&trace).unwrap();
    let trace_rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let open_rows: Vec<Vec<&str>> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(trace_rows.len(), open_rows.len());
    for (t, o) in trace_rows.iter().zip(&open_rows) {
        assert_eq!(&t[6..11], &o[1..6]);
    }
}

#[test]
fn teacher_model_reaches_the_goal() {
    let f = Fixture::new();
    let m = f.file("teacher.bin", &teacher_model());
    let v = json(&run(&[
        "replay",
        "--model",
        s(&m),
        "--episodes",
        "20",
        "--trial-cap",
        "500",
        "--json",
    ]));
    let rate = v["success_rate"].as_f64().unwrap();
    assert!(rate >= 0.9, "{v}");
    assert_eq!(v["support_vectors"], 3000);
    assert!(v["mean_steps"].as_f64().unwrap() < 100.0, "{v}");
}

// ---- failures: one line, non-zero, no panic ----

fn model_error(bytes: &[u8]) -> String {
    let f = Fixture::new();
    let m = f.file("bad.bin", bytes);
    let o = run(&["replay", "--model", s(&m)]);
    let e = fails_with_one_line(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(e.contains("bad.bin"), "{e}");
    e
}

#[test]
fn corrupt_model_reports_crc() {
    let mut b = small_model();
    let last = b.len() - 3;
    b[last] ^= 0x40;
    let e = model_error(&b);
    assert!(e.contains("CRC"), "{e}");
}

#[test]
fn truncated_model() {
    let b = small_model();
    let e = model_error(&b[..b.len() - 5]);
    assert!(e.contains("truncated"), "{e}");
    let e = model_error(&b[..10]);
    assert!(e.contains("too short"), "{e}");
    let e = model_error(&[]);
    assert!(e.contains("too short"), "{e}");
}

#[test]
fn wrong_magic() {
    let mut b = small_model();
    b[0] = b'X';
    let e = model_error(&b);
    assert!(e.contains("SVRL"), "{e}");
}

#[test]
fn wrong_version() {
    let mut b = small_model();
    b[4..6].copy_from_slice(&3u16.to_le_bytes());
    let e = model_error(&b);
    assert!(e.contains("version 3"), "{e}");
}

#[test]
fn model_for_another_task() {
    let actions = (0..4)
        .map(|_| ActionSpec {
            gamma: 1.0,
            bias: 0.5,
            support_vectors: vec![0.0, 1.0, 2.0],
            coefs: vec![1.0],
        })
        .collect();
    let e = model_error(&spec_bytes(3, actions));
    assert!(e.contains("does not fit"), "{e}");
}

#[test]
fn missing_model_file() {
    let f = Fixture::new();
    let p = f.path("nope.bin");
    let e = fails_with_one_line(&run(&["replay", "--model", s(&p)]));
    assert!(e.contains("nope.bin") && e.contains("cannot read"), "{e}");
}

fn obs_error(csv: &str) -> String {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let obs = f.file("obs.csv", csv.as_bytes());
    let e = fails_with_one_line(&run(&[
        "replay",
        "--model",
        s(&m),
        "--observations",
        s(&obs),
    ]));
    assert!(e.contains("obs.csv"), "{e}");
    e
}

#[test]
fn invalid_observation_rows() {
    let e = obs_error("d1,th1,d2,th2\n1,0,1,0\n1,NaN,1,0\n");
    assert!(
        e.contains("line 3") && e.contains("th1") && e.contains("NaN"),
        "{e}"
    );
    let e = obs_error("d1,th1,d2,th2\n1,0,1,0\n1,0,inf,0\n");
    assert!(
        e.contains("line 3") && e.contains("d2") && e.contains("infinite"),
        "{e}"
    );
    let e = obs_error("d1,th1,d2,th2\n2.0e7,0,1,0\n");
    assert!(
        e.contains("line 2") && e.contains("d1") && e.contains("beyond"),
        "{e}"
    );
}

#[test]
fn malformed_observation_files() {
    let e = obs_error("d1,th1,d2,th2\n1,0,1,0\n1,zero,1,0\n");
    assert!(
        e.contains("line 3") && e.contains("th1") && e.contains("zero"),
        "{e}"
    );
    let e = obs_error("d1,th1,d2,th2\n1,0,1\n");
    assert!(e.contains("line 2") && e.contains("3 fields"), "{e}");
    let e = obs_error("d1,theta,d2,th2\n1,0,1,0\n");
    assert!(e.contains("th1"), "{e}");
    let e = obs_error("");
    assert!(e.contains("empty"), "{e}");
    let e = obs_error("d1,th1,d2,th2\n");
    assert!(e.contains("no observation rows"), "{e}");
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let e = fails_with_one_line(&run(&[
        "replay",
        "--model",
        s(&m),
        "--observations",
        s(&f.path("missing.csv")),
    ]));
    assert!(e.contains("missing.csv"), "{e}");
}

#[test]
fn bad_flags() {
    let f = Fixture::new();
    let m = f.file("m.bin", &small_model());
    let cases: &[(&[&str], &str)] = &[
        (&["--episodes", "0"], "--episodes"),
        (&["--episodes", "-1"], "--episodes"),
        (&["--hz", "0"], "--hz"),
        (&["--hz", "-50"], "--hz"),
        (&["--hz", "inf"], "--hz"),
        (&["--hz", "NaN"], "--hz"),
        (&["--hz", "fast"], "--hz"),
        (&["--policy", "paper", "--epsilon", "1.5"], "epsilon"),
        (&["--policy", "paper", "--epsilon", "-0.1"], "epsilon"),
        (&["--policy", "paper", "--epsilon", "NaN"], "epsilon"),
        (&["--epsilon", "1.5"], "epsilon"),
        (&["--policy", "greedy", "--epsilon", "0.3"], "--epsilon"),
        (&["--policy", "best"], "--policy"),
        (&["--heading", "south"], "--heading"),
        (&["--step", "0"], "--step"),
        (&["--trial-cap", "0"], "--trial-cap"),
        (
            &["--observations", "o.csv", "--episodes", "3"],
            "--episodes",
        ),
        (&["--bogus"], "--bogus"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["replay", "--model", s(&m)];
        args.extend_from_slice(extra);
        let o = run(&args);
        let e = fails_with_one_line(&o);
        assert!(e.contains(needle), "{extra:?}: {e}");
        assert_eq!(o.status.code(), Some(2), "{extra:?}: usage errors exit 2");
    }
    let e = fails_with_one_line(&run(&["replay"]));
    assert!(e.contains("--model"), "{e}");
}

#[test]
fn help_works() {
    let out = ok(&run(&["replay", "--help"]));
    assert!(out.contains("--observations") && out.contains("--trace"));
    assert!(
        out.contains("[default: epsilon-greedy]") && out.contains("[default: 0.1]"),
        "{out}"
    );
}

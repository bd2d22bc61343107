//! `trainer experiment` through the binary: the table of headline figures,
//! the files it names, and `--replot`.

use svrl_tests::{assert_clean_failure, run, stdout_ok};

#[test]
fn a_small_experiment_prints_its_table_and_files_and_replots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("exp");
    let o = out.to_str().unwrap();
    let args = [
        "experiment",
        "--runs",
        "2",
        "--trials",
        "4",
        "--method",
        "tile-sarsa",
        "--method",
        "random",
        "--greedy-episodes",
        "3",
        "--out-dir",
        o,
        "--quiet",
    ];
    let text = stdout_ok(&run("trainer", &args));
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("method") && lines[0].contains("plateau"),
        "{text}"
    );
    assert!(lines[1].starts_with("tile-sarsa"), "{text}");
    assert!(lines[2].starts_with("random"), "{text}");
    let wrote: Vec<&str> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("wrote "))
        .collect();
    assert_eq!(wrote.len(), 6, "{text}");
    for f in [
        "curve.csv",
        "runs.csv",
        "deployed.csv",
        "summary.json",
        "curve.svg",
        "curve.png",
    ] {
        assert!(wrote.iter().any(|w| w.ends_with(f)), "{f} in {text}");
        assert!(out.join(f).exists(), "{f}");
    }
    let again = stdout_ok(&run("trainer", &["experiment", "--out-dir", o, "--replot"]));
    assert_eq!(
        again.lines().filter(|l| l.starts_with("wrote ")).count(),
        2,
        "{again}"
    );
    assert_clean_failure(
        &run("trainer", &["experiment", "--out-dir", o, "--runs", "0"]),
        "at least 1 run",
    );
}

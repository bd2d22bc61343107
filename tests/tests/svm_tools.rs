//! `trainer svm-train` / `svm-predict` against LIBSVM 3.24's results on the
//! committed fixtures (`trainer/fixtures/libsvm/`, see its README): the
//! objective and SV count it prints, and the decision values it writes
//! (SPEC §3); and file errors that name the file, line and field.

use std::path::PathBuf;

use svrl_tests::{assert_clean_failure, run, stdout_ok, workspace_root};

fn fixtures() -> PathBuf {
    workspace_root().join("trainer/fixtures/libsvm")
}

/// One line of `cases.txt`: name, data set, gamma, C, eps, LIBSVM's
/// objective and SV count, and the sign of LIBSVM's decision for label +1.
struct Case {
    name: String,
    data: String,
    args: [String; 3],
    obj: f64,
    nsv: f64,
    sign: f64,
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(fixtures().join("cases.txt")).expect("cases.txt");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let first_label: f64 = f[8].split(',').next().unwrap().parse().unwrap();
            Case {
                name: f[0].into(),
                data: f[1].into(),
                args: [f[2].into(), f[3].into(), f[4].into()],
                obj: f[5].parse().unwrap(),
                nsv: f[6].parse().unwrap(),
                sign: first_label,
            }
        })
        .collect()
}

/// The number after `key` in svm-train's output.
fn printed(out: &str, key: &str) -> f64 {
    out.split(key)
        .nth(1)
        .and_then(|s| s.split([',', '\n']).next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no `{key}` in {out}"))
}

#[test]
fn svm_train_and_predict_agree_with_libsvm() {
    let dir = tempfile::tempdir().unwrap();
    for case in cases() {
        let model = dir.path().join(format!("{}.model", case.name));
        let out = dir.path().join(format!("{}.out", case.name));
        let data = fixtures().join(format!("{}.train", case.data));
        let [gamma, c, eps] = &case.args;
        let trained = stdout_ok(&run(
            "trainer",
            &[
                "svm-train",
                "-g",
                gamma,
                "-c",
                c,
                "-e",
                eps,
                data.to_str().unwrap(),
                model.to_str().unwrap(),
            ],
        ));
        let obj = printed(&trained, "obj = ");
        let nsv = printed(&trained, "nSV = ");
        assert!(
            (obj - case.obj).abs() <= 1e-3 * case.obj.abs(),
            "{}: obj {obj}",
            case.name
        );
        assert!(
            (nsv - case.nsv).abs() <= 0.01 * case.nsv,
            "{}: nSV {nsv}",
            case.name
        );
        let test = fixtures().join(format!("{}.test", case.data));
        stdout_ok(&run(
            "trainer",
            &[
                "svm-predict",
                test.to_str().unwrap(),
                model.to_str().unwrap(),
                out.to_str().unwrap(),
            ],
        ));
        let theirs: Vec<f64> =
            std::fs::read_to_string(fixtures().join(format!("{}.test.dec", case.name)))
                .unwrap()
                .lines()
                .filter(|l| !l.starts_with('#'))
                .map(|l| case.sign * l.split_once(' ').unwrap().1.parse::<f64>().unwrap())
                .collect();
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let text = std::fs::read_to_string(&out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), theirs.len());
        for (line, t) in lines.iter().zip(&theirs) {
            let (label, dec) = line.split_once(' ').unwrap();
            let dec: f64 = dec.parse().unwrap();
            assert_eq!(label, if dec > 0.0 { "1" } else { "-1" });
            assert!(
                (dec - t).abs() <= 1e-3 * scale,
                "{}: {dec} vs {t}",
                case.name
            );
        }
    }
}

#[test]
fn svm_train_errors_name_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("bad.libsvm");
    let model = dir.path().join("m");
    let train = |data: &PathBuf| {
        run(
            "trainer",
            &[
                "svm-train",
                "-g",
                "1",
                data.to_str().unwrap(),
                model.to_str().unwrap(),
            ],
        )
    };
    std::fs::write(&data, "1 1:0.5 2:0.1\n-1 1:0.2 2:x\n").unwrap();
    let err = assert_clean_failure(&train(&data), "bad.libsvm:2:");
    assert!(err.contains("feature 2"), "{err}");
    assert!(!model.exists());
    std::fs::write(&data, "1 1:0.5\n0 1:0.2\n").unwrap();
    assert_clean_failure(&train(&data), ":2: label: 0 is not +1 or -1");
    assert!(!model.exists());
}

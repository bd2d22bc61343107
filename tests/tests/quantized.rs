//! int16 models through the real binaries: `trainer quantize` on a learned
//! f32 model, `learn --quantize i16` and `fit --quantize i16` (which, on
//! the log of that run and its seed, gives the same int16 decision
//! functions and the same fidelity), each written as an int16 model that
//! `firmware-sim replay` runs, with its fidelity reported.
//!
//! The fidelity figures of the committed models (docs/commands.md, `trainer
//! quantize`) are checked by the trainer's `quantized_fidelity` tests.

use svrl_core::Model;
use svrl_core::model::Encoding;
use svrl_tests::{run, stdout_ok};

use crate::{json, learn};

/// `trainer quantize`'s fidelity object: agreement in [0, 1], counts
/// consistent, both deployments over the same 1000 fresh starts.
fn check_fidelity(f: &serde_json::Value, what: &str) -> f64 {
    let n = f["observations"].as_u64().expect("observations");
    let agreeing = f["greedy_agreeing"].as_u64().expect("greedy_agreeing");
    let agreement = f["greedy_agreement"].as_f64().expect("greedy_agreement");
    assert!(n > 0 && agreeing <= n, "{what}: {f}");
    assert_eq!(agreement, agreeing as f64 / n as f64, "{what}: {f}");
    assert!(
        f["distinct_observations"].as_u64().unwrap() <= n,
        "{what}: {f}"
    );
    assert_eq!(f["f32_deployed"]["episodes"], 1000, "{what}: {f}");
    assert_eq!(f["quantized_deployed"]["episodes"], 1000, "{what}: {f}");
    agreement
}

fn replay(model: &str) -> serde_json::Value {
    json(&stdout_ok(&run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            model,
            "--episodes",
            "20",
            "--seed",
            "5",
            "--json",
        ],
    )))
}

#[test]
fn learn_fit_and_quantize_write_int16_models_with_their_fidelity() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    let (f32_model, q, lq, fq, log) = (
        p("model.bin"),
        p("q.bin"),
        p("learn-q.bin"),
        p("fit-q.bin"),
        p("log.csv"),
    );

    // The f32 model and its log (svm-q, 20 trials, seed 1).
    learn(dir.path(), &["--transitions", &log]);
    let f32_bytes = std::fs::read(&f32_model).unwrap();
    assert_eq!(
        Model::from_bytes(&f32_bytes).unwrap().encoding(),
        Encoding::F32
    );

    // trainer quantize: an int16 model of the same shape, its fidelity.
    let f = json(&stdout_ok(&run(
        "trainer",
        &["quantize", &f32_model, "--out", &q, "--json"],
    )));
    let agreement = check_fidelity(&f, "trainer quantize");
    assert!(agreement >= 0.999, "trainer quantize: {f}");
    let qb = std::fs::read(&q).unwrap();
    let qm = Model::from_bytes(&qb).unwrap();
    let fm = Model::from_bytes(&f32_bytes).unwrap();
    assert_eq!(qm.encoding(), Encoding::I16);
    // A shared basis: 4 components and 4 coefficients, int16, per distinct
    // support vector.
    assert_eq!(qm.bytes_per_support_vector(), 16);
    assert_eq!(
        (qm.dim(), qm.n_actions(), qm.total_support_vectors()),
        (fm.dim(), fm.n_actions(), fm.total_support_vectors())
    );
    assert_eq!(replay(&q)["episodes"], 20);

    // learn --quantize i16: the same run, written quantized (refitted on
    // its transitions), with the fidelity in its summary.
    let s = json(&stdout_ok(&run(
        "trainer",
        &[
            "learn",
            "--out",
            &lq,
            "--trials",
            "20",
            "--seed",
            "1",
            "--json",
            "--quantize",
            "i16",
        ],
    )));
    let learned_fidelity = s["fidelity"].clone();
    assert!(
        check_fidelity(&learned_fidelity, "learn --quantize") >= 0.999,
        "{s}"
    );
    let lb = std::fs::read(&lq).unwrap();
    let lm = Model::from_bytes(&lb).unwrap();
    assert_eq!(lm.encoding(), Encoding::I16);
    assert_eq!(lm.total_support_vectors(), fm.total_support_vectors());
    assert_eq!(s["model_bytes"].as_u64(), Some(lb.len() as u64));
    assert_eq!(replay(&lq)["episodes"], 20);

    // fit --quantize i16 on that run's log, with its seed: the same int16
    // decision functions and the same fidelity (the files differ only in
    // the provenance a log cannot give).
    let fs = json(&stdout_ok(&run(
        "trainer",
        &[
            "fit",
            "--transitions",
            &log,
            "--out",
            &fq,
            "--seed",
            "1",
            "--json",
            "--quantize",
            "i16",
        ],
    )));
    assert_eq!(fs["fidelity"], learned_fidelity, "fit --quantize: {fs}");
    let fb = std::fs::read(&fq).unwrap();
    let fit_model = Model::from_bytes(&fb).unwrap();
    assert_eq!(fit_model.encoding(), Encoding::I16);
    let (a, b) = (lm.to_spec(), fit_model.to_spec());
    assert_eq!(a.actions, b.actions, "the int16 actions");
    assert_eq!(a.quantized, b.quantized, "the quantization");
}

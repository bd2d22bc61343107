//! The fidelity figures of `trainer quantize` in docs/commands.md, on the
//! committed models: each is quantized as `trainer quantize` does it
//! (defaults: the least-squares refit on the observations of 300 greedy
//! episodes seeded `2_000_000 +` the model's seed) and compared with
//! `deploy::fidelity::fidelity` on the 1000 fresh starts seeded
//! `1_000_000 +` its seed. The rows of docs/commands.md for these models
//! are checked to the digits it prints, and the ranges it states for each
//! kind of model as thresholds.

use svrl_core::{Model, NavConfig};
use svrl_trainer::deploy::fidelity::{self, Fidelity};
use svrl_trainer::deploy::quantize::{self, Refit};

fn committed(rel: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `trainer quantize M --out Q` with its defaults, and the fidelity it
/// prints.
fn quantize_as_the_command_does(f32_bytes: &[u8]) -> Fidelity {
    let model = Model::from_bytes(f32_bytes).expect("the committed model loads");
    let seed = model.provenance().seed().unwrap_or(0);
    let nav = NavConfig::default();
    let samples =
        quantize::episode_observations(&model, nav, 300, 2_000_000 + seed).expect("samples");
    let q = quantize::quantize(&model, &samples, Refit::LeastSquares)
        .expect("quantize")
        .to_bytes()
        .expect("the int16 model writes");
    assert_eq!(
        Model::from_bytes(&q)
            .expect("it loads")
            .bytes_per_support_vector(),
        10
    );
    fidelity::fidelity(f32_bytes, &q, nav, 1000, 1_000_000 + seed).expect("fidelity")
}

/// Percentages as docs/commands.md prints them: greedy agreement over all
/// decisions and over the distinct observations (3 decimals), each
/// deployment's success (1 decimal) and mean steps (1 decimal).
fn row(f: &Fidelity) -> (String, String, String, String) {
    let distinct = f.distinct_greedy_agreeing as f64 / f.distinct_observations as f64;
    let deployed = |r: &svrl_trainer::evaluate::protocol::EvalReport| {
        format!("{:.1} % / {:.1}", 100.0 * r.success_rate, r.mean_steps)
    };
    (
        format!("{:.3}", 100.0 * f.greedy_agreement),
        format!("{:.3}", 100.0 * distinct),
        deployed(&f.f32_deployed),
        deployed(&f.quantized_deployed),
    )
}

#[test]
fn the_committed_svm_q_model_keeps_its_actions_when_quantized() {
    let f = quantize_as_the_command_does(&committed("docs/results/svm-q-seed1.bin"));
    // docs/commands.md, the svm-q table's row for run seed 1.
    assert_eq!(
        row(&f),
        (
            "99.998".into(),
            "99.997".into(),
            "99.2 % / 56.1".into(),
            "99.2 % / 56.1".into()
        ),
        "{f:?}"
    );
    // The range docs/commands.md states for the ten svm-q models: 99.986 % at
    // least over all decisions, 99.979 % over the distinct observations,
    // and the same deployed success.
    let distinct = f.distinct_greedy_agreeing as f64 / f.distinct_observations as f64;
    assert!(f.greedy_agreement >= 0.99986, "{f:?}");
    assert!(distinct >= 0.99979, "{f:?}");
    assert_eq!(f.f32_deployed.successes, f.quantized_deployed.successes);
}

#[test]
fn the_firmware_default_model_keeps_its_actions_when_quantized() {
    let f = quantize_as_the_command_does(&committed("firmware/models/default.bin"));
    // docs/commands.md, the paper-method table's row "firmware default".
    assert_eq!(
        row(&f),
        (
            "100.000".into(),
            "99.970".into(),
            "23.7 % / 2295.2".into(),
            "23.7 % / 2295.2".into()
        ),
        "{f:?}"
    );
    // "Every model reaches 99.9 % over its distinct observations."
    let distinct = f.distinct_greedy_agreeing as f64 / f.distinct_observations as f64;
    assert!(distinct >= 0.999, "{f:?}");
}

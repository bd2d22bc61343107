//! End to end, through the real binaries: `trainer learn` → `model.bin` →
//! `firmware-sim replay`, the `fit` reproduction of a learning run,
//! determinism across runs and thread counts, the bad-input and
//! no-data-loss behaviour, external simulators (`learn --env-cmd`), the
//! experiment and the LIBSVM tools. One test binary; a module per area.

mod any_world;
mod bad_input;
mod experiment;
mod external_env;
mod gymnasium;
mod learn_fit_replay;
mod outputs_and_limits;
mod quantized;
mod simulator_boundary;
mod svm_q;
mod svm_tools;

use std::path::Path;

use svrl_tests::{run, stdout_ok};

/// `out` as one JSON value.
fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

/// `trainer learn --trials 20 --seed 1 --json` (the default mode, `svm-q`)
/// into `dir/model.bin`, with `extra` flags (`--method paper` for the
/// paper's); its summary.
fn learn(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let model = dir.join("model.bin");
    let mut args = vec![
        "learn",
        "--out",
        model.to_str().unwrap(),
        "--trials",
        "20",
        "--seed",
        "1",
        "--json",
    ];
    args.extend_from_slice(extra);
    json(&stdout_ok(&run("trainer", &args)))
}

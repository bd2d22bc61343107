//! The `trainer svm-train` and `trainer svm-predict` commands: LIBSVM's
//! `svm-train -s 0 -t 2` and `svm-predict` on the same file formats (see
//! [`super::libsvm_format`]).

use std::fmt::Write as _;
use std::path::PathBuf;

use super::libsvm_format::{
    fmt_f64, read_data, read_model, read_training_data, write_atomic, write_model,
};
use super::params::{DEFAULT_CACHE_MB, DEFAULT_GAMMA};
use super::{StopReason, SvmError, SvmParams, train};

/// Arguments of `trainer svm-train`.
#[derive(Debug, Clone, clap::Args)]
pub struct SvmTrainArgs {
    /// Box constraint C.
    #[arg(short = 'c', long = "c", default_value_t = 10.0)]
    pub c: f64,
    /// RBF kernel width: K(x, y) = exp(-gamma |x - y|^2). Default 1/(2*0.3^2).
    #[arg(short = 'g', long, default_value_t = DEFAULT_GAMMA)]
    pub gamma: f64,
    /// Stopping tolerance on the maximal KKT violation.
    #[arg(short = 'e', long, default_value_t = 1e-3)]
    pub eps: f64,
    /// Iteration cap (default: LIBSVM's max(10^7, 100 n)).
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// Kernel cache size in MB (only used for sets too big for a full matrix).
    #[arg(short = 'm', long, default_value_t = DEFAULT_CACHE_MB)]
    pub cache_mb: f64,
    /// Training data in LIBSVM's sparse text format, labels +1 / -1.
    pub data: PathBuf,
    /// Where to write the model (LIBSVM's model format, written atomically).
    pub model: PathBuf,
}

/// Arguments of `trainer svm-predict`.
#[derive(Debug, Clone, clap::Args)]
pub struct SvmPredictArgs {
    /// Points in LIBSVM's sparse text format (labels are only used for the
    /// accuracy line).
    pub data: PathBuf,
    /// A model file written by `svm-train` (ours or LIBSVM's).
    pub model: PathBuf,
    /// Output: one line per point, `label decision_value`.
    pub out: PathBuf,
}

/// Train a model from a LIBSVM data file and write it. Prints LIBSVM-style
/// `#iter`, `obj`, `rho` and `nSV` lines to stdout.
pub fn svm_train(args: &SvmTrainArgs) -> Result<(), SvmError> {
    let params = SvmParams {
        c: args.c,
        gamma: args.gamma,
        eps: args.eps,
        max_iter: args.max_iter,
        cache_mb: args.cache_mb,
    };
    params.validate()?;
    let (points, labels) = read_training_data(&args.data)?;
    let model = train(&points, &labels, &params)?;
    write_model(&args.model, &model)?;
    match model.stop {
        StopReason::SingleClass => println!(
            "training data in only one class: constant model {}",
            model.bias
        ),
        StopReason::MaxIterations => {
            println!("WARNING: reached the iteration cap before converging")
        }
        StopReason::Converged => {}
    }
    println!("optimization finished, #iter = {}", model.iterations);
    println!(
        "obj = {}, rho = {}",
        fmt_f64(model.objective),
        fmt_f64(-model.bias)
    );
    println!("nSV = {}", model.n_sv());
    Ok(())
}

/// Evaluate a model on a LIBSVM data file: writes `label decision` per line
/// (label `1` if the decision value is > 0, else `-1`) and prints the
/// accuracy when the file's labels are all ±1.
pub fn svm_predict(args: &SvmPredictArgs) -> Result<(), SvmError> {
    let model = read_model(&args.model)?;
    let (points, labels) = read_data(&args.data, model.dim)?;
    let dec = model.decision_batch(&points);
    let mut out = String::with_capacity(dec.len() * 24);
    let mut correct = 0usize;
    for (&d, &l) in dec.iter().zip(&labels) {
        let pred: i8 = if d > 0.0 { 1 } else { -1 };
        if f64::from(pred) == l {
            correct += 1;
        }
        let _ = writeln!(out, "{pred} {}", fmt_f64(d));
    }
    write_atomic(&args.out, out.as_bytes())?;
    if labels.iter().all(|&l| l == 1.0 || l == -1.0) && !labels.is_empty() {
        println!(
            "Accuracy = {}% ({correct}/{})",
            100.0 * correct as f64 / labels.len() as f64,
            labels.len()
        );
    }
    Ok(())
}

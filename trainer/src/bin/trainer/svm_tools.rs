//! `trainer svm-train` and `trainer svm-predict`: LIBSVM's `svm-train -s 0
//! -t 2` and `svm-predict` on the same file formats
//! ([`svrl_trainer::svm::libsvm_format`]), for comparing with LIBSVM.

use std::path::PathBuf;

use svrl_trainer::svm::libsvm_format::{
    fmt_f64, read_data, read_model, read_training_data, write_model, write_predictions,
};
use svrl_trainer::svm::{StopReason, SvmParams, train};

use crate::outputs::{Paths, check_input_size};

/// The solver's defaults, the one source of the flags' defaults.
fn defaults() -> SvmParams {
    SvmParams::default()
}

/// Arguments of `trainer svm-train`.
#[derive(Debug, Clone, clap::Args)]
pub struct SvmTrainArgs {
    /// Box constraint C.
    #[arg(short = 'c', long = "c", default_value_t = defaults().c)]
    pub c: f64,
    /// RBF kernel width: K(x, y) = exp(-gamma |x - y|^2). Default 1/(2*0.3^2).
    #[arg(short = 'g', long, default_value_t = defaults().gamma)]
    pub gamma: f64,
    /// Stopping tolerance on the maximal KKT violation.
    #[arg(short = 'e', long, default_value_t = defaults().eps)]
    pub eps: f64,
    /// Iteration cap (default: LIBSVM's max(10^7, 100 n)).
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// Kernel cache size in MB (only used for sets too big for a full matrix).
    #[arg(short = 'm', long, default_value_t = defaults().cache_mb)]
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

/// Trains a model from a LIBSVM data file and writes it. Prints
/// LIBSVM-style `#iter`, `obj`, `rho` and `nSV` lines.
pub fn train_cmd(args: &SvmTrainArgs) -> anyhow::Result<()> {
    let params = SvmParams {
        c: args.c,
        gamma: args.gamma,
        eps: args.eps,
        max_iter: args.max_iter,
        cache_mb: args.cache_mb,
    };
    params.validate()?;
    Paths::new()
        .input("DATA", Some(&args.data))
        .output("MODEL", Some(&args.model))
        .check()?;
    check_input_size("DATA", &args.data, 8)?;
    svrl_trainer::budget::check(
        || format!("the kernel cache of --cache-mb {}", args.cache_mb),
        (args.cache_mb * 1024.0 * 1024.0) as u64,
        |left| Some(format!("at most {} MB fit", left >> 20)),
    )?;
    let (points, labels) = read_training_data(&args.data)?;
    let trained = train(&points, &labels, &params)?;
    let (model, sol) = (&trained.model, &trained.solution);
    write_model(&args.model, model)?;
    match sol.stop {
        StopReason::SingleClass => outln!(
            "training data in only one class: constant model {}",
            model.bias
        ),
        StopReason::MaxIterations => svrl_io::stdio::err(&format!(
            "warning: reached the iteration cap ({} iterations) before converging",
            sol.iterations
        )),
        StopReason::Converged => {}
    }
    outln!("optimization finished, #iter = {}", sol.iterations);
    outln!(
        "obj = {}, rho = {}",
        fmt_f64(sol.objective),
        fmt_f64(-model.bias)
    );
    outln!("nSV = {}", model.n_sv());
    Ok(())
}

/// Evaluates a model on a LIBSVM data file: writes `label decision` per
/// line (label `1` if the decision value is > 0, else `-1`) and prints the
/// accuracy when the file's labels are all ±1.
pub fn predict(args: &SvmPredictArgs) -> anyhow::Result<()> {
    Paths::new()
        .input("DATA", Some(&args.data))
        .input("MODEL", Some(&args.model))
        .output("OUT", Some(&args.out))
        .check()?;
    check_input_size("MODEL", &args.model, 8)?;
    check_input_size("DATA", &args.data, 8)?;
    let model = read_model(&args.model)?;
    let (points, labels) = read_data(&args.data, model.dim)?;
    // |decision| ≤ Σ|coef| + |bias| (an RBF kernel value is at most 1):
    // a model whose sum overflows f64 could answer ±inf or NaN.
    let bound = model.coef.iter().map(|c| c.abs()).sum::<f64>() + model.bias.abs();
    if !bound.is_finite() {
        anyhow::bail!(
            "MODEL {}: its coefficients sum to more than f64 can hold, so its decision values could overflow",
            args.model.display()
        );
    }
    let decisions = model.decision_batch(&points);
    write_predictions(&args.out, &decisions)?;
    if labels.iter().all(|&l| l == 1.0 || l == -1.0) && !labels.is_empty() {
        let correct = decisions
            .iter()
            .zip(&labels)
            .filter(|&(&d, &l)| (if d > 0.0 { 1.0 } else { -1.0 }) == l)
            .count();
        outln!(
            "Accuracy = {}% ({correct}/{})",
            100.0 * correct as f64 / labels.len() as f64,
            labels.len()
        );
    }
    Ok(())
}

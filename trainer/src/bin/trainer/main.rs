//! `trainer`: the command line of svrl-trainer: learn a policy, fit one from
//! a log, inspect a model, run the paper's experiments, and LIBSVM-compatible
//! SVM tools.
//!
//! Each subcommand has its own module: its flags (clap, the raw
//! command line), their resolution into the library's validated
//! configuration (defaults ← `--config` file ← flags, checked once before
//! any work starts), the call into the library, and what it prints.
//! Nothing here is part of the library.

/// `println!` that returns its error (a closed pipe, a full device) from
/// the enclosing function instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        svrl_io::stdio::outln(&format!($($arg)*))?
    };
}

/// `print!` that returns its error from the enclosing function instead of
/// panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        svrl_io::stdio::out(&format!($($arg)*))?
    };
}

mod evaluate;
mod experiment;
mod export;
mod fit;
mod flags;
mod inspect;
mod learn;
mod outputs;
mod plot_policy;
mod quantize;
mod svm_q_flags;
mod svm_tools;
mod terminal;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// svrl trainer: learn a robot policy with SVM state generalization.
#[derive(Debug, Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Memory budget for everything that grows with the input (kernel
    /// caches, records, files read), e.g. `8GiB`; a larger input is refused
    /// before it is allocated [default: half of this machine's memory, at
    /// most what is available at start]
    #[arg(long, global = true, value_name = "SIZE", value_parser = svrl_trainer::budget::parse_size)]
    memory: Option<u64>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Learn a policy in a world (built in, or a simulator with --env-cmd)
    /// and write the model.
    Learn(learn::LearnArgs),
    /// Fit a model from a transition log (SPEC §5 CSV), replaying the
    /// learning loop's retrainings (one per trial of the log).
    Fit(fit::FitArgs),
    /// Score a model closed loop in a world (built in, or a simulator with
    /// --env-cmd): mean ± std of return and episode length over seeded
    /// episodes, as Stable-Baselines3's evaluate_policy.
    Evaluate(evaluate::EvaluateArgs),
    /// Check a model file and show what is in it.
    Inspect(inspect::InspectArgs),
    /// Write a model as C source: the file as a byte array, or CMSIS-DSP SVMs.
    Export(export::ExportArgs),
    /// Quantize an f32 model to int16 and measure its fidelity.
    Quantize(quantize::QuantizeArgs),
    /// Reproduce the paper's learning-curve experiment (Fig. 5), with baselines.
    Experiment(experiment::ExperimentArgs),
    /// Draw where each action's g_k > 0 over the arena (the paper's Fig. 7).
    PlotPolicy(plot_policy::PlotPolicyArgs),
    /// Train a C-SVC (RBF) on a LIBSVM data file, like LIBSVM's svm-train.
    SvmTrain(svm_tools::SvmTrainArgs),
    /// Predict with a model from svm-train, like LIBSVM's svm-predict.
    SvmPredict(svm_tools::SvmPredictArgs),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    if let Some(bytes) = cli.memory {
        svrl_trainer::budget::set(bytes);
    }
    // The global pool (kernel caches of `learn` and `fit`), started here so
    // that a bad RAYON_NUM_THREADS or a pool that cannot start is an error,
    // not a panic or thousands of threads.
    let threads = svrl_trainer::experiment::env_threads()?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build_global()
        .map_err(|e| anyhow::anyhow!("cannot start the worker threads: {e}"))?;
    match cli.command {
        Command::Learn(args) => learn::run(&args),
        Command::Fit(args) => fit::run(&args),
        Command::Evaluate(args) => evaluate::run(&args),
        Command::Inspect(args) => inspect::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Quantize(args) => quantize::run(&args),
        Command::Experiment(args) => experiment::run(&args),
        Command::PlotPolicy(args) => plot_policy::run(&args),
        Command::SvmTrain(args) => svm_tools::train_cmd(&args),
        Command::SvmPredict(args) => svm_tools::predict(&args),
    }
}

fn main() -> ExitCode {
    use svrl_io::stdio;
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout: a failed write of them is a
            // failure (a closed pipe ends by SIGPIPE). A usage error keeps
            // its status 2 whether or not stderr took the message.
            let code = u8::try_from(e.exit_code()).unwrap_or(2);
            return match e.print() {
                Err(err) if code == 0 && err.kind() == std::io::ErrorKind::BrokenPipe => {
                    stdio::die_of_broken_pipe()
                }
                Err(_) if code == 0 => ExitCode::FAILURE,
                _ => ExitCode::from(code),
            };
        }
    };
    if let Err(e) = svrl_io::cleanup::install() {
        stdio::err(&format!("error: cannot install the signal handlers: {e}"));
        return ExitCode::FAILURE;
    }
    match run(cli) {
        // A warning that could not be written to stderr is a failure too.
        Ok(()) if stdio::stderr_failed() => ExitCode::FAILURE,
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if stdio::is_broken_pipe(e.as_ref()) => stdio::die_of_broken_pipe(),
        Err(e) => {
            stdio::err(&format!("error: {}", svrl_io::error_line(e.as_ref())));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
    }
}

//! `trainer`: the command line of svrl-trainer: learn a policy, fit one from
//! a log, inspect a model, run the paper's experiments, and LIBSVM-compatible
//! SVM tools.
//!
//! Each subcommand has its own module: its flags (clap, the raw
//! command line), their resolution into the library's validated
//! configuration (defaults ← `--config` file ← flags, checked once before
//! any work starts), the call into the library, and what it prints.
//! Nothing here is part of the library.

mod experiment;
mod export;
mod fit;
mod flags;
mod inspect;
mod learn;
mod plot_policy;
mod quantize;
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
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Learn a policy in a world (built in, or a simulator with --env-cmd)
    /// and write the model.
    Learn(learn::LearnArgs),
    /// Fit a model from a transition log (SPEC §5 CSV), replaying the
    /// learning loop's retrainings (one per trial of the log).
    Fit(fit::FitArgs),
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
    match cli.command {
        Command::Learn(args) => learn::run(&args),
        Command::Fit(args) => fit::run(&args),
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
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` joins the context chain on one line.
            eprintln!("error: {e:#}");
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

//! Why a learning run, or its parameters, were refused: [`LearnError`]
//! for both modes' runs and replays, [`ParamError`] for a parameter out of
//! range or a config file that cannot be used, and [`flag_of`], the flag
//! such an error names.

use svrl_core::model::ModelError;

use crate::svm::SvmError;

/// Why learning stopped with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// An SVM training failed.
    #[error("SVM training failed: {0}")]
    Svm(#[from] SvmError),
    /// A least-squares SVM regression (mode `svm-q`) failed.
    #[error("LS-SVM regression failed: {0}")]
    LsSvm(#[from] crate::svm_q::lssvm::LsSvmError),
    /// The trained model could not be encoded.
    #[error("model encoding failed: {0}")]
    Model(#[from] ModelError),
    /// The world's parameters are invalid.
    #[error("invalid world parameters: {0}")]
    World(#[from] svrl_core::world::ConfigError),
    /// The exploration probability is invalid.
    #[error("invalid policy: {0}")]
    Policy(#[from] svrl_core::PolicyError),
    /// The control loop failed.
    #[error("control loop failed: {0}")]
    Control(#[from] svrl_core::ControlError),
    /// The learning mode does not learn the parameters' world.
    #[error(transparent)]
    Method(#[from] ParamError),
    /// The collected data would outgrow the memory budget (`--memory`).
    #[error(transparent)]
    Budget(#[from] crate::budget::BudgetError),
    /// A transition log of another mode was given to a mode's replay.
    #[error("mode `{method}` replays its own kind of transition log, not this one")]
    WrongLog {
        /// The mode.
        method: &'static str,
    },
    /// The learning mode cannot serve the world's task.
    #[error("mode `{method}` cannot learn this task: {why}")]
    Unsupported {
        /// The mode.
        method: &'static str,
        /// Why not, in one line.
        why: String,
    },
}

/// A parameter that is out of range, or a config file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A parameter is out of range.
    #[error("parameter `{name}` ({}) = {value} is invalid: {rule}", flag_of(name))]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The config file could not be read.
    #[error("cannot read config {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The config file is not valid TOML for these parameters.
    #[error("config {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// TOML's message (names line, column and key).
        message: String,
    },
}

/// The command-line flag of a parameter's config key: `sigma_gen` is
/// `--sigma-gen`, `svm_q.sigma_gen` is `--q-sigma-gen`.
pub fn flag_of(key: &str) -> String {
    match key.strip_prefix("svm_q.") {
        Some(rest) => format!("--q-{}", rest.replace('_', "-")),
        None => format!("--{}", key.replace('_', "-")),
    }
}

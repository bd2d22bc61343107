//! What the commands show besides their text: progress bars on stderr
//! (indicatif, hidden when asked) and JSON summaries on stdout.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Prints `v` as one line of JSON.
pub fn print_json<T: serde::Serialize>(v: &T) -> anyhow::Result<()> {
    outln!("{}", serde_json::to_string(v)?);
    Ok(())
}

/// The fits of this process that stopped at the solver's iteration cap,
/// with a warning on stderr when there are any.
pub fn iteration_cap_hits() -> u64 {
    let n = svrl_trainer::svm::iteration_cap_hits();
    if n > 0 {
        svrl_io::stdio::err(&format!(
            "warning: {n} SVM fits stopped at the iteration cap before converging (their solutions are not optimal; a larger --svm-eps converges sooner)"
        ));
    }
    n
}

/// A bar over `trials` trials of one learning run.
pub fn trials(trials: u32, hidden: bool) -> ProgressBar {
    if hidden {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(u64::from(trials));
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] trial {pos}/{len} {msg}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// A bar over the `total` trials of an experiment, its message the method
/// that runs.
pub fn experiment(total: u64, hidden: bool) -> ProgressBar {
    let pb = if hidden {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{elapsed_precise}] {wide_bar} {pos}/{len} trials (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb
}

//! Per-trial records of a learning run (SPEC §4) and the curve CSV.
//!
//! Every method — the SVM method and the baselines — reports one
//! [`TrialRecord`] per trial, so the experiment harness, the curve files and
//! the plots treat them alike.

use std::io::Write;

/// What happened in one trial.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TrialRecord {
    /// Trial number, from 1.
    pub trial: u32,
    /// Steps taken (the cap for a failed trial).
    pub steps: u32,
    /// The goal was reached.
    pub success: bool,
    /// Transitions in the training data after this trial.
    pub transitions: usize,
    /// Support vectors over the deployed `g_k` after this trial (0 for baselines).
    pub support_vectors: usize,
    /// Value-estimation stages actually trained at the retraining (0 if none).
    pub stages: usize,
    /// Wall time of the retraining after this trial, in milliseconds.
    pub retrain_ms: f64,
    /// The trial's return: the sum of its step rewards (minus its steps in
    /// a goal-reaching task).
    pub total_reward: f32,
}

/// The header of the per-trial curve CSV (`trainer learn --curve`).
pub const CURVE_HEADER: &str =
    "trial,steps,success,transitions,support_vectors,stages,retrain_ms,return";

/// Writes `records` as the per-trial curve CSV.
pub fn write_curve(w: &mut dyn Write, records: &[TrialRecord]) -> std::io::Result<()> {
    writeln!(w, "{CURVE_HEADER}")?;
    for r in records {
        writeln!(
            w,
            "{},{},{},{},{},{},{:.3},{}",
            r.trial,
            r.steps,
            u8::from(r.success),
            r.transitions,
            r.support_vectors,
            r.stages,
            r.retrain_ms,
            r.total_reward
        )?;
    }
    Ok(())
}

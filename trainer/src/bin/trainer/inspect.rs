//! `trainer inspect`: every check of the model loader, then what is in the
//! file.

use std::path::PathBuf;

use crate::terminal;
use anyhow::Context;
use serde::Serialize;
use svrl_core::model::{FORMAT_VERSION, HEADER_LEN, Model, crc32};
use svrl_core::world::NavAction;

/// `trainer inspect`.
#[derive(Debug, Clone, clap::Args)]
pub struct InspectArgs {
    /// The model file.
    pub model: PathBuf,
    /// Print as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// What `trainer inspect` reports.
#[derive(Debug, Clone, Serialize)]
struct InspectReport {
    /// File size.
    bytes: usize,
    /// Format version.
    format_version: u16,
    /// CRC-32 of the payload (verified).
    crc32: String,
    /// Observation dimension.
    dim: usize,
    /// Support vectors per action.
    support_vectors_per_action: Vec<usize>,
    /// Bias per action.
    bias_per_action: Vec<f32>,
    /// Kernel gamma per action.
    gamma_per_action: Vec<f32>,
    /// Bytes per support vector in the file format.
    bytes_per_support_vector: usize,
    /// Training parameters recorded in the file.
    params: serde_json::Value,
}

/// An f32 as the shortest decimal that reads back to it (0.3, not 0.30000001192092896).
fn short(v: f32) -> serde_json::Value {
    v.to_string()
        .parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(serde_json::Value::Null, serde_json::Value::Number)
}

/// Runs `trainer inspect`.
pub fn run(args: &InspectArgs) -> anyhow::Result<()> {
    let path = &args.model;
    let bytes =
        std::fs::read(path).with_context(|| format!("cannot read model {}", path.display()))?;
    let model =
        Model::from_bytes(&bytes).with_context(|| format!("invalid model {}", path.display()))?;
    let p = model.params();
    let report = InspectReport {
        bytes: bytes.len(),
        format_version: FORMAT_VERSION,
        crc32: format!("{:#010x} (ok)", crc32(&bytes[HEADER_LEN..])),
        dim: model.dim(),
        support_vectors_per_action: model.actions().iter().map(|a| a.n_sv()).collect(),
        bias_per_action: model.actions().iter().map(|a| a.bias()).collect(),
        gamma_per_action: model.actions().iter().map(|a| a.gamma()).collect(),
        bytes_per_support_vector: size_of::<f32>() * (model.dim() + 1),
        params: serde_json::json!({
            "sigma_value": short(p.sigma_value), "sigma_gen": short(p.sigma_gen),
            "c": short(p.c), "epsilon": short(p.epsilon), "d_th": short(p.d_th),
            "l": p.l, "m": p.m,
            "seed": p.seed, "trials": p.trials, "transitions": p.transitions,
        }),
    };
    if args.json {
        terminal::print_json(&report)
    } else {
        println!("{}", report.render());
        Ok(())
    }
}

impl InspectReport {
    /// The human-readable report.
    fn render(&self) -> String {
        let mut s = format!(
            "svrl model, format version {}, {} bytes, CRC-32 {}\n\
             observation dimension {}, {} actions, {} bytes per support vector\n\
             parameters: {}\n",
            self.format_version,
            self.bytes,
            self.crc32,
            self.dim,
            self.support_vectors_per_action.len(),
            self.bytes_per_support_vector,
            self.params
        );
        for (k, ((n, b), g)) in self
            .support_vectors_per_action
            .iter()
            .zip(&self.bias_per_action)
            .zip(&self.gamma_per_action)
            .enumerate()
        {
            let name = NavAction::from_index(k).map_or("action", NavAction::name);
            s += &format!("  action {k} ({name}): {n} support vectors, bias {b}, gamma {g}\n");
        }
        s += &format!(
            "  total: {} support vectors",
            self.support_vectors_per_action.iter().sum::<usize>()
        );
        s
    }
}

//! `trainer inspect`: every check of the model loader, then what is in the
//! file.

use std::path::PathBuf;

use crate::terminal;
use anyhow::Context;
use serde::Serialize;
use svrl_core::model::{HEADER_LEN, Model, Names, crc32};
use svrl_trainer::deploy::footprint::{self, Footprint};

/// `trainer inspect`.
#[derive(Debug, Clone, clap::Args)]
pub struct InspectArgs {
    /// The model file.
    pub model: PathBuf,
    /// Print as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// A flash budget to check the model (and the firmware's code) against,
    /// e.g. `64KiB`.
    #[arg(long, value_name = "SIZE", value_parser = svrl_trainer::budget::parse_size)]
    pub flash: Option<u64>,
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
    /// Bytes per stored support vector in the file format (with its
    /// coefficients: one per action with a shared basis).
    bytes_per_support_vector: usize,
    /// `"per-action"` or `"shared-basis"`.
    layout: &'static str,
    /// Support vectors stored and evaluated (a shared basis counts each
    /// once for all actions).
    distinct_support_vectors: usize,
    /// `"f32"` or `"i16"`.
    encoding: &'static str,
    /// The world the model was trained on.
    world: String,
    /// Observation names (empty if the file has none).
    observation_names: Vec<String>,
    /// Action names (empty if the file has none).
    action_names: Vec<String>,
    /// How the model was made: method, its parameters, and seed, trials and
    /// transitions (`null` when unknown).
    params: serde_json::Value,
    /// An i16 model's quantization (`null` for f32).
    quantization: Option<QuantizationReport>,
    /// What the model costs on the chip.
    footprint: Footprint,
}

/// An i16 model's quantization parameters (see `svrl_core::fixed`).
#[derive(Debug, Clone, Serialize)]
struct QuantizationReport {
    /// Fraction bits `F` of the coefficients.
    coef_frac: u8,
    /// The base exponent `E` (half-bits; the kernel argument's unit is `2^−E`).
    base_exponent: u8,
    /// Per dimension: offset `o_j`, scale `s_j` (kernel units per
    /// observation unit), exponent `E_j` (half-bits) and the distance's
    /// shift `h_j = E_j − E`.
    dims: Vec<(f32, f32, u8, u8)>,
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
    let bytes = crate::outputs::read_model("MODEL", path)?;
    let model =
        Model::from_bytes(&bytes).with_context(|| format!("invalid model {}", path.display()))?;
    let p = model.provenance();
    let mut params = serde_json::Map::new();
    params.insert("method".into(), p.method().into());
    for (name, value) in p.params() {
        params.insert(name.into(), short(value));
    }
    params.insert("seed".into(), p.seed().into());
    params.insert("trials".into(), p.trials().into());
    params.insert("transitions".into(), p.transitions().into());
    let names = |n: Names<'_>| n.iter().map(String::from).collect();
    let report = InspectReport {
        bytes: bytes.len(),
        format_version: model.version(),
        crc32: format!("{:#010x} (ok)", crc32(&bytes[HEADER_LEN..])),
        dim: model.dim(),
        support_vectors_per_action: model.actions().iter().map(|a| a.n_sv()).collect(),
        bias_per_action: model.actions().iter().map(|a| a.bias()).collect(),
        gamma_per_action: model.actions().iter().map(|a| a.gamma()).collect(),
        bytes_per_support_vector: model.bytes_per_support_vector(),
        layout: model.layout().name(),
        distinct_support_vectors: model.distinct_support_vectors(),
        encoding: model.encoding().name(),
        world: model.world().to_string(),
        observation_names: names(model.observation_names()),
        action_names: names(model.action_names()),
        params: serde_json::Value::Object(params),
        quantization: model.quantization().map(|q| QuantizationReport {
            coef_frac: q.coef_frac(),
            base_exponent: q.base_exponent(),
            dims: (0..model.dim())
                .map(|j| {
                    let h = q.dim_shifts().get(j).copied().unwrap_or(0);
                    (q.offset(j), q.scale(j), q.exponent(j), h)
                })
                .collect(),
        }),
        footprint: footprint::footprint(
            model.encoding(),
            model.layout(),
            model.distinct_support_vectors(),
            bytes.len(),
            args.flash,
        ),
    };
    if args.json {
        terminal::print_json(&report)
    } else {
        outln!("{}", report.render());
        Ok(())
    }
}

impl InspectReport {
    /// The human-readable report.
    fn render(&self) -> String {
        let list = |v: &[String]| {
            if v.is_empty() {
                "(none)".to_string()
            } else {
                v.join(", ")
            }
        };
        let mut s = format!(
            "svrl model, format version {}, {} encoding, {} layout, {} bytes, CRC-32 {}\n\
             world {}, observation dimension {} ({}), {} actions, {} bytes per support vector\n\
             parameters: {}\n",
            self.format_version,
            self.encoding,
            self.layout,
            self.bytes,
            self.crc32,
            self.world,
            self.dim,
            list(&self.observation_names),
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
            let name = self.action_names.get(k).map_or("unnamed", String::as_str);
            s += &format!("  action {k} ({name}): {n} support vectors, bias {b}, gamma {g}\n");
        }
        s += &format!(
            "  total: {} support vectors, {} distinct (stored and evaluated)\n",
            self.support_vectors_per_action.iter().sum::<usize>(),
            self.distinct_support_vectors
        );
        if let Some(q) = &self.quantization {
            s += &format!(
                "quantization: coefficients in units of 2^-{}, kernel argument in units of 2^-{}\n",
                q.coef_frac, q.base_exponent
            );
            for (j, (o, m, e, h)) in q.dims.iter().enumerate() {
                let name = self
                    .observation_names
                    .get(j)
                    .map_or("unnamed", String::as_str);
                s += &format!(
                    "  dimension {j} ({name}): offset {o}, scale {m} per unit (√γ·2^({e}/2)), distance shift {h}\n"
                );
            }
        }
        s += &self.footprint.render();
        s
    }
}

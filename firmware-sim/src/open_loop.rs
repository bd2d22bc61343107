//! Open loop: the decision values and the action the chip would compute for
//! each recorded observation (`replay --observations obs.csv`).
//!
//! Each row goes through [`svrl_core::policy::decide`], the same call the
//! control loop makes: with `greedy` the action is the argmax of the
//! decision values; with `epsilon-greedy` (the default) and `paper` the
//! random choices are drawn from one `SvrlRng::seed_from_u64(seed)`, row
//! after row in file order.
//!
//! The whole file is parsed and evaluated before anything is printed, so the
//! output is all or nothing. A row the model cannot take (NaN, ±∞, or a
//! component beyond ±[`svrl_core::kernel::OBSERVATION_LIMIT`]) is an error
//! naming the file, the line, the field and the
//! [`svrl_core::ObservationError`]; the program exits non-zero.
//!
//! Text output (CSV): a header `row,g0,…,g{n-1},action`, then one line per
//! observation row, `row` counting data rows from 1 (row 1 is the first line
//! after the header when there are no blank lines). Decision values are
//! printed in Rust's shortest round-trip form, so they compare bit for bit.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use rand::SeedableRng;
use serde::Serialize;
use svrl_core::control::ActionHash;
use svrl_core::kernel::ObservationError;
use svrl_core::policy;
use svrl_core::{Model, Policy, SvrlRng};

use crate::WorldName;
use crate::observations::{self, COLUMNS};

/// Open-loop settings.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// How actions are chosen.
    pub policy: Policy,
    /// Seed of the generator (used by `paper` only).
    pub seed: u64,
    /// The world the model runs in, if built in (its observation names
    /// name the columns when the model records none).
    pub world: Option<WorldName>,
}

/// The decision for one observation row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RowDecision {
    /// Data row number, from 1.
    pub row: usize,
    /// Line in the file, from 1.
    pub line: usize,
    /// The observation, in the model's component order.
    pub observation: Vec<f32>,
    /// Decision values `g_k`, in action order.
    pub values: Vec<f32>,
    /// The chosen action.
    pub action: usize,
    /// The action was drawn at random (`paper` only).
    pub random: bool,
}

/// Evaluates every row of the observation file at `path`.
pub fn run(model: &Model<'_>, path: &Path, opts: &Options) -> anyhow::Result<Vec<RowDecision>> {
    let name = path.display();
    // Each row holds a few numbers of text and takes about 100 bytes
    // decided: the file may be a tenth of the memory budget.
    let limit = svrl_io::memory::default_budget() / 10;
    let what = format!(
        "an observation file may have (a tenth of the memory budget of {})",
        svrl_io::memory::human(limit * 10)
    );
    let bytes = svrl_io::read::read_limited(path, limit, &what).context("--observations")?;
    let text = String::from_utf8(bytes)
        .map_err(|_| anyhow::anyhow!("{name}: the observation file is not UTF-8 text"))?;
    let columns = columns(model, opts.world);
    let rows = observations::parse(&text, &columns).with_context(|| format!("{name}"))?;
    decide_rows(model, &rows, opts).with_context(|| format!("{name}"))
}

/// The observation columns of `model`: the names it records, or, for a
/// model without names, the world's.
pub fn columns(model: &Model<'_>, world: Option<WorldName>) -> Vec<String> {
    let names = model.observation_names();
    if !names.is_empty() {
        return names.iter().map(String::from).collect();
    }
    match world {
        Some(WorldName::Navigation) => COLUMNS.map(String::from).to_vec(),
        Some(WorldName::MountainCar) => svrl_core::MountainCar::OBSERVATION_NAMES
            .map(String::from)
            .to_vec(),
        None => (0..model.dim()).map(|i| format!("x{i}")).collect(),
    }
}

/// Runs the policy on parsed rows.
pub fn decide_rows(
    model: &Model<'_>,
    rows: &[observations::ObservationRow],
    opts: &Options,
) -> anyhow::Result<Vec<RowDecision>> {
    let mut rng = SvrlRng::seed_from_u64(opts.seed);
    let columns = columns(model, opts.world);
    let mut out = Vec::with_capacity(rows.len());
    // The rows are one stream of observations: `--policy guarded`
    // remembers them as one episode.
    let mut memory = policy::Memory::new();
    for (i, r) in rows.iter().enumerate() {
        let row = i + 1;
        let d = policy::decide(
            opts.policy,
            Some(model),
            model.n_actions(),
            &r.values,
            &mut rng,
            &mut memory,
        )
        .map_err(|e| {
            let field = match e {
                ObservationError::NotFinite { index }
                | ObservationError::OutOfRange { index, .. } => columns
                    .get(index)
                    .zip(r.values.get(index))
                    .map(|(c, v)| format!(", field `{c}` = {v}"))
                    .unwrap_or_default(),
                _ => String::new(),
            };
            anyhow::anyhow!("line {} (row {row}){field}: {e}", r.line)
        })?;
        out.push(RowDecision {
            row,
            line: r.line,
            observation: r.values.clone(),
            values: d.values.as_slice().to_vec(),
            action: d.action,
            random: d.random,
        });
    }
    Ok(out)
}

/// Writes the CSV form (header, then one line per row).
pub fn write_csv<W: Write>(w: &mut W, rows: &[RowDecision]) -> anyhow::Result<()> {
    let n = rows.first().map_or(0, |r| r.values.len());
    let mut header = String::from("row");
    for k in 0..n {
        header.push_str(&format!(",g{k}"));
    }
    header.push_str(",action");
    writeln!(w, "{header}")?;
    for r in rows {
        let mut line = r.row.to_string();
        for v in &r.values {
            line.push_str(&format!(",{v}"));
        }
        line.push_str(&format!(",{}", r.action));
        writeln!(w, "{line}")?;
    }
    w.flush()?;
    Ok(())
}

#[derive(Serialize)]
struct JsonOut<'a> {
    model: String,
    policy: &'static str,
    epsilon: Option<f32>,
    seed: u64,
    action_hash: String,
    rows: &'a [RowDecision],
}

/// FNV-1a 64 over the rows' actions in file order ([`ActionHash`], 16 hex
/// digits): what a chip deciding on the same observations prints.
pub fn action_hash(rows: &[RowDecision]) -> String {
    let mut h = ActionHash::new();
    for r in rows {
        h.push(r.action);
    }
    format!("{:016x}", h.value())
}

/// Writes the JSON form: one object with `model`, `policy`, `epsilon`,
/// `seed`, `action_hash` (see [`action_hash`]) and `rows` (each with `row`,
/// `line`, `observation`, `values`, `action`, `random`).
pub fn write_json<W: Write>(
    w: &mut W,
    model_path: &Path,
    opts: &Options,
    rows: &[RowDecision],
) -> anyhow::Result<()> {
    let out = JsonOut {
        model: model_path.display().to_string(),
        policy: opts.policy.name(),
        epsilon: match opts.policy {
            Policy::Paper { epsilon } | Policy::EpsilonGreedy { epsilon } => Some(epsilon),
            Policy::Greedy | Policy::Guarded { .. } => None,
        },
        seed: opts.seed,
        action_hash: action_hash(rows),
        rows,
    };
    serde_json::to_writer(&mut *w, &out)?;
    writeln!(w)?;
    w.flush()?;
    Ok(())
}

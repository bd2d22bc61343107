//! `learn` and `evaluate` in a Gymnasium environment ([`EnvWorld`]), the
//! in-process twins of `trainer learn --env-cmd` and `trainer evaluate
//! --env-cmd` over the adapter: the parameters resolve through the same
//! function (the trainer's defaults for a simulator ← the declaration's
//! defaults and trial cap ← an optional config file ← the keyword
//! arguments), the same learning loop runs (`svrl_trainer::learn::learn_in`,
//! the dispatch `trainer learn` uses), and `evaluate` is the trainer's
//! `score`. The Python wrappers in `svrl/__init__.py` check the
//! environment and build the simulator and the declaration.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};
use svrl_core::{Model, Policy};
use svrl_trainer::evaluate::{Score, Stats, score};
use svrl_trainer::external::Declaration;
use svrl_trainer::external::params::{declared_table, resolve_over};
use svrl_trainer::learn::learn_in;
use svrl_trainer::learn::{LearnMethod, LearnParams};
use svrl_trainer::trial_record::TrialRecord;

use crate::errors::{Kind, error, line};
use crate::model::PyModel;
use crate::world::{EnvWorld, Pending};

/// Keys a simulator's world has no use for (the CLI refuses them with
/// `--env-cmd` too).
const NOT_FOR_A_SIMULATOR: [&str; 3] = ["world", "step", "start_heading"];

/// A Python value as a TOML value (the keyword arguments as the layer of
/// a config file).
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    let bad = |what: &str| error(Kind::Parameter, format!("parameter `{key}`: {what}"));
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| bad("the integer is beyond 64 bits"));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(toml_table(d, Some(key))?));
    }
    if v.is_none() {
        return Err(bad(
            "None is not a value (leave the parameter out for its default)",
        ));
    }
    // NumPy scalars and other numbers.
    if let Ok(i) = v.call_method0("__index__").and_then(|i| i.extract::<i64>()) {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(bad(&format!(
        "{} is not a bool, a number, a string or a dict",
        v.get_type().name()?
    )))
}

/// A dict of parameters as a TOML table.
fn toml_table(d: &Bound<'_, PyDict>, prefix: Option<&str>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| error(Kind::Parameter, "parameter names are strings"))?;
        let full = match prefix {
            Some(p) => format!("{p}.{k}"),
            None => k.clone(),
        };
        t.insert(k, toml_value(&full, &v)?);
    }
    Ok(t)
}

/// Whether the TOML file `config` sets `key` (an unreadable file is
/// reported where the parameters are resolved).
fn config_sets(config: Option<&Path>, key: &str) -> bool {
    config
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key(key))
}

fn declaration(json: &str, label: &str) -> PyResult<Declaration> {
    Declaration::parse(json).map_err(|f| error(Kind::Env, format!("environment `{label}`: {f}")))
}

/// One trial's record as a dict (the progress callback's argument).
fn record_dict<'py>(py: Python<'py>, r: &TrialRecord, trials: u32) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("trial", r.trial)?;
    d.set_item("trials", trials)?;
    d.set_item("steps", r.steps)?;
    d.set_item("success", r.success)?;
    d.set_item("total_reward", r.total_reward)?;
    d.set_item("transitions", r.transitions)?;
    d.set_item("support_vectors", r.support_vectors)?;
    d.set_item("retrain_ms", r.retrain_ms)?;
    Ok(d)
}

/// The exception a run ended with: the pending Python one, else `other`.
fn take_pending(pending: &Pending) -> Option<PyErr> {
    pending.lock().ok().and_then(|mut p| p.take())
}

/// Learns in the environment driven by `simulator` (an
/// `svrl.gym.Simulator`) whose declaration is `declaration` (JSON), with
/// `method` and the parameters `params` (a dict of the config file's
/// structure) over `config` (a TOML file) and the declaration's defaults;
/// `progress(record)` after each trial. Returns the model and the
/// per-trial records.
#[pyfunction]
#[pyo3(signature = (simulator, declaration_json, label, method, params, config = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn learn<'py>(
    py: Python<'py>,
    simulator: Py<PyAny>,
    declaration_json: &str,
    label: &str,
    method: &str,
    params: &Bound<'py, PyDict>,
    config: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(PyModel, Bound<'py, PyList>)> {
    let decl = declaration(declaration_json, label)?;
    let over = toml_table(params, None)?;
    for key in NOT_FOR_A_SIMULATOR {
        if over.contains_key(key) {
            return Err(error(
                Kind::Parameter,
                format!(
                    "`{key}` does not apply to a Gymnasium environment's world (the environment is the world); remove it"
                ),
            ));
        }
        if config_sets(config.as_deref(), key) {
            return Err(error(
                Kind::Parameter,
                format!(
                    "the config's `{key}` does not apply to a Gymnasium environment's world (the environment is the world); remove it"
                ),
            ));
        }
    }
    let chosen = LearnMethod::ALL
        .into_iter()
        .find(|m| m.name() == method)
        .ok_or_else(|| {
            error(
                Kind::Parameter,
                format!("method {method:?} is not one of \"svm-q\", \"paper\""),
            )
        })?;
    let params = resolve_over(
        config.as_deref(),
        LearnParams::for_simulator(),
        &declared_table(&decl),
        &over,
        |p| p.method = Some(chosen),
    )
    .map_err(|e| error(Kind::Parameter, line(&e)))?;
    let mode = LearnMethod::resolve(params.method, &decl.world)
        .map_err(|e| error(Kind::Parameter, e.to_string()))?;
    let records = u64::from(params.trials).saturating_mul(size_of::<TrialRecord>() as u64);
    svrl_trainer::budget::check(
        || format!("the records of trials = {}", params.trials),
        records,
        |left| {
            Some(format!(
                "at most {} trials fit",
                left / size_of::<TrialRecord>() as u64
            ))
        },
    )
    .map_err(|e| error(Kind::Parameter, e.to_string()))?;
    let pending: Pending = Arc::new(Mutex::new(None));
    let mut world = EnvWorld::new(simulator, label.to_string(), decl, Arc::clone(&pending));
    let trials = params.trials;
    let tick = {
        let pending = Arc::clone(&pending);
        move |r: &TrialRecord| {
            let Some(cb) = &progress else { return };
            Python::attach(|py| {
                let called = record_dict(py, r, trials).and_then(|d| cb.call1(py, (d,)));
                if let Err(e) = called
                    && let Ok(mut slot) = pending.lock()
                    && slot.is_none()
                {
                    *slot = Some(e);
                }
            });
        }
    };
    let out = py.detach(|| learn_in(mode, &mut world, &params, tick));
    if let Some(e) = take_pending(&pending) {
        return Err(e);
    }
    let learned = out.map_err(|e| error(Kind::Learn, e.to_string()))?;
    let records = learned.records;
    let Some(bytes) = learned.model else {
        return Err(error(
            Kind::Learn,
            format!(
                "no trial reached the goal in {} trials: no model was learned",
                records.len()
            ),
        ));
    };
    let model = PyModel::new(&bytes, None).map_err(|e| error(Kind::Model, e.to_string()))?;
    let list = PyList::empty(py);
    for r in &records {
        list.append(record_dict(py, r, trials)?)?;
    }
    Ok((model, list))
}

fn stats_dict<'py>(py: Python<'py>, s: &Stats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mean", s.mean)?;
    d.set_item("std", s.std)?;
    d.set_item("min", s.min)?;
    d.set_item("max", s.max)?;
    Ok(d)
}

fn score_dict<'py>(
    py: Python<'py>,
    s: &Score,
    cap: u32,
    policy: Policy,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("episodes", s.episodes)?;
    d.set_item("total_reward", stats_dict(py, &s.total_reward)?)?;
    d.set_item("length", stats_dict(py, &s.length)?)?;
    d.set_item("success_rate", s.success_rate)?;
    d.set_item("terminated", s.terminated)?;
    d.set_item("truncated", s.truncated)?;
    d.set_item("capped", s.capped)?;
    d.set_item("action_hash", format!("{:016x}", s.action_hash))?;
    d.set_item("trial_cap", cap)?;
    d.set_item("policy", policy.name())?;
    let returns: Vec<f32> = s.per_episode.iter().map(|e| e.total_reward).collect();
    let lengths: Vec<u32> = s.per_episode.iter().map(|e| e.length).collect();
    d.set_item("returns", returns)?;
    d.set_item("lengths", lengths)?;
    Ok(d)
}

/// Scores `model` in the environment of `simulator` (declaration
/// `declaration`) as `trainer evaluate` does: `episodes` episodes from
/// one generator seeded `seed`, greedy (`deterministic`) or ε-greedy, each
/// at most `trial_cap` steps (default: the declared time limit).
#[pyfunction]
#[pyo3(signature = (model, simulator, declaration_json, label, episodes, seed, deterministic, epsilon = None, trial_cap = None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    simulator: Py<PyAny>,
    declaration_json: &str,
    label: &str,
    episodes: u32,
    seed: u64,
    deterministic: bool,
    epsilon: Option<f32>,
    trial_cap: Option<u32>,
) -> PyResult<Bound<'py, PyDict>> {
    let decl = declaration(declaration_json, label)?;
    let m: &Model<'static> = model.get().model();
    if decl.world != m.world() {
        return Err(error(
            Kind::Env,
            format!(
                "the model is of the world `{}`, the environment declares `{}`",
                m.world(),
                decl.world
            ),
        ));
    }
    if episodes == 0 {
        return Err(error(Kind::Parameter, "n_episodes must be at least 1"));
    }
    if trial_cap == Some(0) {
        return Err(error(Kind::Parameter, "trial_cap must be at least 1"));
    }
    let policy = match (deterministic, epsilon) {
        (true, None) => Policy::Greedy,
        (true, Some(_)) => {
            return Err(error(
                Kind::Parameter,
                "epsilon only applies to deterministic=False",
            ));
        }
        (false, e) => Policy::epsilon_greedy(e.unwrap_or(Policy::RECOMMENDED_EPSILON))
            .map_err(|e| error(Kind::Parameter, format!("epsilon: {e}")))?,
    };
    let cap = trial_cap
        .or(decl.trial_cap)
        .unwrap_or(LearnParams::default().trial_cap);
    let pending: Pending = Arc::new(Mutex::new(None));
    let mut world = EnvWorld::new(simulator, label.to_string(), decl, Arc::clone(&pending));
    let s = py.detach(|| score(&mut world, m, policy, episodes, seed, cap));
    if let Some(e) = take_pending(&pending) {
        return Err(e);
    }
    let s = s.map_err(|e| error(Kind::Env, e.to_string()))?;
    score_dict(py, &s, cap, policy)
}

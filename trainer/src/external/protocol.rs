//! The messages of the protocol: the simulator's declaration and its
//! replies, parsed and checked field by field for the message they answer
//! (a reset reply carries no step fields, a protocol-2 reply echoes the
//! message's sequence number), and the trainer's messages.

use serde_json::{Map, Value};
use svrl_core::kernel::OBSERVATION_LIMIT;
use svrl_core::world::{Bounds, Observation, STEP_REWARD};
use svrl_core::{MAX_ACTIONS, MAX_DIM};

use super::{Failure, PROTOCOL};
use crate::names::{NameKind, name_problem};
use crate::task::WorldKind;

/// A checked declaration: what the simulator's world is.
#[derive(Debug, Clone, PartialEq)]
pub struct Declaration {
    /// The protocol version the simulator speaks (1 or 2).
    pub protocol: u32,
    /// The world's name (recorded in the model).
    pub world: String,
    /// Observation component names (`x0…` if not declared).
    pub observation_names: Vec<String>,
    /// Action names (`a0…` if not declared).
    pub action_names: Vec<String>,
    /// Declared range of each component (periodic ones marked).
    pub bounds: Vec<Option<Bounds>>,
    /// Declared trial cap (`trial_cap`, or protocol 2's `max_episode_steps`),
    /// if any.
    pub trial_cap: Option<u32>,
    /// The return at which the task counts as solved (Gymnasium's
    /// `reward_threshold`), for reports; protocol 2 only.
    pub reward_threshold: Option<f64>,
    /// Parameter defaults the simulator brings: a table of the structure of
    /// the trainer's `--config` file (e.g. `{"svm_q": {"sigma_gen": 0.4}}`),
    /// under the config file and the flags; protocol 2 only. Checked here
    /// to be a JSON object expressible in TOML; its keys are checked where
    /// the parameters are resolved.
    pub defaults: Option<toml::Table>,
}

/// A JSON object's fields, taken one by one for the message they belong
/// to; a field left over at the end is unknown.
struct Fields<'a> {
    line: &'a str,
    map: Map<String, Value>,
}

impl<'a> Fields<'a> {
    /// Parses `line` as one JSON object.
    fn parse(line: &'a str) -> Result<Self, Failure> {
        let value: Value = serde_json::from_str(line).map_err(|e| malformed(line, &e))?;
        match value {
            Value::Object(map) => Ok(Self { line, map }),
            _ => Err(Failure::Malformed(format!(
                "{} is not a JSON object",
                quote(line)
            ))),
        }
    }

    fn bad(&self, why: impl std::fmt::Display) -> Failure {
        Failure::Malformed(format!("{}: {why}", quote(self.line)))
    }

    fn take(&mut self, key: &str) -> Option<Value> {
        self.map.remove(key)
    }

    fn bool(&mut self, key: &str) -> Result<Option<bool>, Failure> {
        match self.take(key) {
            None => Ok(None),
            Some(Value::Bool(b)) => Ok(Some(b)),
            Some(v) => Err(self.bad(format_args!("`{key}` is {v}, not true or false"))),
        }
    }

    fn uint(&mut self, key: &str) -> Result<Option<u64>, Failure> {
        match self.take(key) {
            None => Ok(None),
            Some(v) => match v.as_u64() {
                Some(n) => Ok(Some(n)),
                None => Err(self.bad(format_args!("`{key}` is {v}, not a whole number ≥ 0"))),
            },
        }
    }

    fn string(&mut self, key: &str) -> Result<Option<String>, Failure> {
        match self.take(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.bad(format_args!("`{key}` is {v}, not a string"))),
        }
    }

    fn number(&mut self, key: &str) -> Result<Option<f64>, Failure> {
        match self.take(key) {
            None => Ok(None),
            Some(v) => match v.as_f64() {
                Some(x) => Ok(Some(x)),
                None => Err(self.bad(format_args!("`{key}` is {v}, not a number"))),
            },
        }
    }

    fn required<T>(&self, key: &str, v: Option<T>) -> Result<T, Failure> {
        v.ok_or_else(|| Failure::Malformed(format!("{} has no `{key}`", quote(self.line))))
    }

    /// An `error` message in place of the reply, if it is one.
    fn error(&mut self) -> Result<(), Failure> {
        match self.take("error") {
            None => Ok(()),
            Some(Value::String(msg)) => Err(Failure::Simulator(msg)),
            Some(v) => Err(Failure::Simulator(v.to_string())),
        }
    }

    /// Refuses what is left: `what` is the kind of message, `later` the
    /// fields that a later protocol version would accept here.
    fn finish(self, what: &str, protocol: u32, later: &[&str]) -> Result<(), Failure> {
        let Some(key) = self.map.keys().next() else {
            return Ok(());
        };
        if later.contains(&key.as_str()) {
            return Err(self.bad(format_args!(
                "`{key}` needs protocol {PROTOCOL} (the declaration says {protocol})"
            )));
        }
        Err(self.bad(format_args!("unknown field `{key}` in {what}")))
    }
}

fn names(
    given: Option<Value>,
    n: usize,
    kind: NameKind,
    prefix: &str,
) -> Result<Vec<String>, String> {
    let what = if kind == NameKind::Action {
        "action"
    } else {
        "observation"
    };
    let Some(value) = given else {
        return Ok((0..n).map(|i| format!("{prefix}{i}")).collect());
    };
    let Value::Array(items) = value else {
        return Err(format!("{what}_names is {value}, not a list of strings"));
    };
    if items.len() != n {
        return Err(format!("{} {what} names for {n}", items.len()));
    }
    let mut list = Vec::with_capacity(n);
    for (i, item) in items.into_iter().enumerate() {
        let Value::String(name) = item else {
            return Err(format!("{what} name {i} is {item}, not a string"));
        };
        if let Some(why) = name_problem(&name, kind) {
            return Err(format!("{what} name {i} {name:?} {why}"));
        }
        if list.contains(&name) {
            return Err(format!("{what} name `{name}` appears twice"));
        }
        list.push(name);
    }
    Ok(list)
}

/// One entry of `bounds`: `null`, `[low, high]`, or (protocol 2) `[low,
/// high, "periodic"]` or `{"low": …, "high": …, "periodic": true}`.
fn bound(i: usize, entry: Value, protocol: u32) -> Result<Option<Bounds>, String> {
    let shape = || {
        format!(
            "bounds {i} is {entry}, not null, [low, high], [low, high, \"periodic\"] \
             or {{\"low\": …, \"high\": …, \"periodic\": true}}"
        )
    };
    let (low, high, periodic) = match &entry {
        Value::Null => return Ok(None),
        Value::Array(a) => match a.as_slice() {
            [l, h] => (l.as_f64(), h.as_f64(), false),
            [l, h, Value::String(p)] if p == "periodic" => (l.as_f64(), h.as_f64(), true),
            _ => return Err(shape()),
        },
        Value::Object(o) => {
            if let Some(k) = o
                .keys()
                .find(|k| !matches!(k.as_str(), "low" | "high" | "periodic"))
            {
                return Err(format!("bounds {i}: unknown field `{k}`"));
            }
            let periodic = match o.get("periodic") {
                None => false,
                Some(Value::Bool(b)) => *b,
                Some(_) => return Err(shape()),
            };
            let get = |k| o.get(k).and_then(Value::as_f64);
            (get("low"), get("high"), periodic)
        }
        _ => return Err(shape()),
    };
    let (Some(low), Some(high)) = (low, high) else {
        return Err(shape());
    };
    if protocol < 2 && (periodic || entry.is_object()) {
        return Err(format!(
            "bounds {i}: periodic and object bounds need protocol {PROTOCOL} (the declaration says {protocol})"
        ));
    }
    let (l, h) = (low as f32, high as f32);
    if l.is_finite() && h.is_finite() && l < h {
        Ok(Some(Bounds {
            low: l,
            high: h,
            periodic,
        }))
    } else {
        Err(format!(
            "bounds {i} [{low}, {high}] are not finite f32s with low < high"
        ))
    }
}

/// Fields of a protocol-2 declaration that protocol 1 does not have.
const DECLARATION_V2: &[&str] = &["max_episode_steps", "reward_threshold", "defaults"];
/// Fields of a protocol-2 step reply that protocol 1 does not have.
const STEP_V2: &[&str] = &["seq", "reward", "terminated", "truncated"];

impl Declaration {
    /// Observation dimension.
    pub fn obs_dim(&self) -> usize {
        self.observation_names.len()
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.action_names.len()
    }

    /// Name of observation component `i`.
    pub fn observation_name(&self, i: usize) -> Option<&str> {
        self.observation_names.get(i).map(String::as_str)
    }

    /// Name of action `k`.
    pub fn action_name(&self, k: usize) -> Option<&str> {
        self.action_names.get(k).map(String::as_str)
    }

    /// Declared range of component `i`.
    pub fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        self.bounds.get(i).copied().flatten()
    }

    /// The trial cap of the declared world: the declared one, else the
    /// navigation task's default.
    pub fn cap(&self) -> u32 {
        self.trial_cap
            .unwrap_or(svrl_core::NavConfig::default().trial_cap)
    }

    /// Checks a declaration line (the simulator's first; also what the
    /// Python package's in-process environments declare).
    pub fn parse(line: &str) -> Result<Self, Failure> {
        let mut f = Fields::parse(line)?;
        f.error()?;
        let bad = Failure::Declaration;
        let protocol = f.uint("protocol")?;
        let protocol = f.required("protocol", protocol)?;
        if !(1..=u64::from(PROTOCOL)).contains(&protocol) {
            return Err(bad(format!(
                "protocol {protocol} (this trainer speaks 1 to {PROTOCOL})"
            )));
        }
        let protocol = protocol as u32;
        let world = f.string("world")?;
        let world = f.required("world", world)?;
        if let Some(why) = name_problem(&world, NameKind::World) {
            return Err(bad(format!("world name {world:?} {why}")));
        }
        if WorldKind::from_name(&world).is_some() {
            return Err(bad(format!(
                "world name `{world}` is that of a built-in world; name the simulator's world otherwise"
            )));
        }
        let obs_dim = f.uint("obs_dim")?;
        let obs_dim = f.required("obs_dim", obs_dim)?;
        if !(1..=MAX_DIM as u64).contains(&obs_dim) {
            return Err(bad(format!("obs_dim {obs_dim} is not in 1..={MAX_DIM}")));
        }
        let n_actions = f.uint("n_actions")?;
        let n_actions = f.required("n_actions", n_actions)?;
        if !(1..=MAX_ACTIONS as u64).contains(&n_actions) {
            return Err(bad(format!(
                "n_actions {n_actions} is not in 1..={MAX_ACTIONS}"
            )));
        }
        let (obs_dim, n_actions) = (obs_dim as usize, n_actions as usize);
        let observation_names = names(
            f.take("observation_names"),
            obs_dim,
            NameKind::Observation,
            "x",
        )
        .map_err(bad)?;
        let action_names =
            names(f.take("action_names"), n_actions, NameKind::Action, "a").map_err(bad)?;
        let bounds = match f.take("bounds") {
            None => vec![None; obs_dim],
            Some(Value::Array(b)) if b.len() == obs_dim => b
                .into_iter()
                .enumerate()
                .map(|(i, e)| bound(i, e, protocol))
                .collect::<Result<_, _>>()
                .map_err(bad)?,
            Some(Value::Array(b)) => {
                return Err(bad(format!("{} bounds for dimension {obs_dim}", b.len())));
            }
            Some(v) => return Err(bad(format!("bounds is {v}, not a list"))),
        };
        let cap_field = |f: &mut Fields, key: &str| -> Result<Option<u32>, Failure> {
            match f.uint(key)? {
                None => Ok(None),
                Some(n) if (1..=u64::from(u32::MAX)).contains(&n) => Ok(Some(n as u32)),
                Some(n) => Err(bad(format!("{key} {n} is not in 1..={}", u32::MAX))),
            }
        };
        let mut trial_cap = cap_field(&mut f, "trial_cap")?;
        let mut reward_threshold = None;
        let mut defaults = None;
        if protocol >= 2 {
            if let Some(cap) = cap_field(&mut f, "max_episode_steps")? {
                if trial_cap.is_some_and(|t| t != cap) {
                    return Err(bad(format!(
                        "trial_cap {} and max_episode_steps {cap} differ; declare one",
                        trial_cap.unwrap_or_default()
                    )));
                }
                trial_cap = Some(cap);
            }
            reward_threshold = f.number("reward_threshold")?;
            if let Some(t) = reward_threshold
                && !t.is_finite()
            {
                return Err(bad(format!("reward_threshold {t} is not finite")));
            }
            defaults = match f.take("defaults") {
                None => None,
                Some(v @ Value::Object(_)) => Some(toml::Table::try_from(v).map_err(|e| {
                    bad(format!(
                        "defaults cannot be a parameter table: {e} (null is not allowed)"
                    ))
                })?),
                Some(v) => {
                    return Err(bad(format!(
                        "defaults is {v}, not an object of parameters like the --config file"
                    )));
                }
            };
        }
        f.finish("the declaration", protocol, DECLARATION_V2)?;
        Ok(Self {
            protocol,
            world,
            observation_names,
            action_names,
            bounds,
            trial_cap,
            reward_threshold,
            defaults,
        })
    }
}

/// A line quoted for an error message (long ones cut).
pub(crate) fn quote(line: &str) -> String {
    const SHOW: usize = 80;
    match line.char_indices().nth(SHOW) {
        Some((i, _)) => format!("`{}…`", &line[..i]),
        None => format!("`{line}`"),
    }
}

/// Whether `line` has a bare `NaN` or `Infinity` outside strings (what
/// Python's `json.dumps` writes for non-finite floats).
fn has_non_finite_literal(line: &str) -> bool {
    let mut in_string = false;
    let mut escaped = false;
    let b = line.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
        } else if c == b'"' {
            in_string = true;
        } else if b[i..].starts_with(b"NaN") || b[i..].starts_with(b"Infinity") {
            return true;
        }
    }
    false
}

fn malformed(line: &str, e: &serde_json::Error) -> Failure {
    if has_non_finite_literal(line) {
        return Failure::Malformed(format!(
            "{} holds NaN or Infinity, which is not JSON: numbers must be finite",
            quote(line)
        ));
    }
    if e.to_string().starts_with("number out of range") {
        return Failure::Malformed(format!(
            "{} holds a number beyond the range of a 64-bit float ({e})",
            quote(line)
        ));
    }
    Failure::Malformed(format!("{}: {e}", quote(line)))
}

/// The message a reply answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Asked {
    /// `reset`: the reply is an observation only.
    Reset,
    /// `step`: an observation and the step's fields.
    Step,
}

/// A checked reply: the observation and (to a step) what the step gave.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reply {
    /// The observation after the message.
    pub(crate) observation: Observation,
    /// The step's reward (−1 in protocol 1 and when not given).
    pub(crate) reward: f32,
    /// The state reached is terminal (the goal or a failure).
    pub(crate) terminated: bool,
    /// The simulator cut the episode without a terminal state.
    pub(crate) truncated: bool,
    /// The state reached is a goal state.
    pub(crate) goal: bool,
    /// The simulator put the agent back at a fresh start.
    pub(crate) reset: bool,
    /// The move was blocked.
    pub(crate) collided: bool,
}

impl Reply {
    /// Checks a reply line to message `asked` (protocol `protocol`, whose
    /// messages carry sequence number `seq`) for a world of dimension `dim`.
    pub(crate) fn parse(
        line: &str,
        dim: usize,
        protocol: u32,
        asked: Asked,
        seq: u64,
    ) -> Result<Self, Failure> {
        let mut f = Fields::parse(line)?;
        f.error()?;
        if protocol >= 2 {
            let got = f.uint("seq")?;
            if got != Some(seq) {
                return Err(Failure::Sequence { got, want: seq });
            }
        }
        let values = f.take("observation");
        let values = f.required("observation", values)?;
        let Value::Array(values) = values else {
            return Err(f.bad(format_args!(
                "`observation` is {values}, not a list of numbers"
            )));
        };
        if values.len() != dim {
            return Err(Failure::WrongDimension {
                got: values.len(),
                want: dim,
            });
        }
        let mut v = [0f64; MAX_DIM];
        for (i, (slot, x)) in v.iter_mut().zip(&values).enumerate() {
            let Some(x) = x.as_f64() else {
                return Err(f.bad(format_args!(
                    "observation component {i} is {x}, not a number"
                )));
            };
            *slot = x;
        }
        let observation = checked_observation(&v[..dim])?;
        let mut r = Self {
            observation,
            reward: STEP_REWARD,
            terminated: false,
            truncated: false,
            goal: false,
            reset: false,
            collided: false,
        };
        if asked == Asked::Reset {
            f.finish("a reset reply (it carries only `observation`)", 2, &[])?;
            return Ok(r);
        }
        let goal = f.bool("goal")?;
        r.reset = f.bool("reset")?.unwrap_or(false);
        r.collided = f.bool("collided")?.unwrap_or(false);
        if protocol < 2 {
            r.goal = f.required("goal", goal)?;
            r.terminated = r.goal;
            f.finish("a step reply", protocol, STEP_V2)?;
            return Ok(r);
        }
        r.goal = goal.unwrap_or(false);
        if let Some(x) = f.number("reward")? {
            r.reward = checked_reward(x)?;
        }
        let terminated = f.bool("terminated")?;
        r.truncated = f.bool("truncated")?.unwrap_or(false);
        f.finish("a step reply", protocol, &[])?;
        if r.goal && terminated == Some(false) {
            return Err(Failure::Contradiction("`goal` with `terminated: false`"));
        }
        if r.goal && r.truncated {
            return Err(Failure::Contradiction(
                "`goal` with `truncated` (a goal is a terminal state, a time limit is not)",
            ));
        }
        r.terminated = r.goal || terminated.unwrap_or(false);
        if r.reset && (r.terminated || r.truncated) {
            return Err(Failure::Contradiction(
                "`reset` with `terminated` or `truncated` (an episode that ends is not continued from a fresh start)",
            ));
        }
        // Gymnasium's rule when both are set: the terminal state wins.
        r.truncated &= !r.terminated;
        Ok(r)
    }
}

/// An observation's components as the simulator gave them, rounded to f32
/// and checked as every reply's are: each finite in f32 and within
/// ±[`OBSERVATION_LIMIT`] (at most [`MAX_DIM`] components; the caller
/// checks the dimension).
pub fn checked_observation(values: &[f64]) -> Result<Observation, Failure> {
    let mut v = [0f32; MAX_DIM];
    if values.len() > MAX_DIM {
        return Err(Failure::WrongDimension {
            got: values.len(),
            want: MAX_DIM,
        });
    }
    for (i, (slot, &x)) in v.iter_mut().zip(values).enumerate() {
        *slot = x as f32;
        if !slot.is_finite() {
            return Err(Failure::NotFinite { index: i });
        }
        if slot.abs() > OBSERVATION_LIMIT {
            return Err(Failure::Malformed(format!(
                "observation component {i} is {x}, beyond ±{OBSERVATION_LIMIT:e}, the largest a model takes"
            )));
        }
    }
    Observation::from_slice(&v[..values.len()])
        .ok_or_else(|| Failure::Malformed("observation too long".into()))
}

/// A step's reward as the simulator gave it, rounded to f32 and checked
/// to be finite there.
pub fn checked_reward(x: f64) -> Result<f32, Failure> {
    let r = x as f32;
    if r.is_finite() {
        Ok(r)
    } else {
        Err(Failure::BadReward(x))
    }
}

/// The trainer's `reset` message.
pub(crate) fn reset_message(protocol: u32, seed: u32, seq: u64) -> String {
    if protocol >= 2 {
        format!(r#"{{"op":"reset","seed":{seed},"seq":{seq}}}"#)
    } else {
        format!(r#"{{"op":"reset","seed":{seed}}}"#)
    }
}

/// The trainer's `step` message.
pub(crate) fn step_message(protocol: u32, action: usize, seq: u64) -> String {
    if protocol >= 2 {
        format!(r#"{{"op":"step","action":{action},"seq":{seq}}}"#)
    } else {
        format!(r#"{{"op":"step","action":{action}}}"#)
    }
}

/// The trainer's `close` message.
pub(crate) fn close_message(protocol: u32, seq: u64) -> String {
    if protocol >= 2 {
        format!(r#"{{"op":"close","seq":{seq}}}"#)
    } else {
        r#"{"op":"close"}"#.to_string()
    }
}

#[cfg(test)]
mod tests;

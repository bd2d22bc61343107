//! The messages of the protocol: the simulator's declaration and its
//! replies, parsed and checked.

use serde::Deserialize;
use svrl_core::model::NAME_MAX;
use svrl_core::world::{Bounds, Observation};
use svrl_core::{MAX_ACTIONS, MAX_DIM};

use super::{Failure, PROTOCOL};
use crate::task::WorldKind;

/// The simulator's declaration, as sent.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDeclaration {
    protocol: u32,
    world: String,
    obs_dim: usize,
    n_actions: usize,
    #[serde(default)]
    observation_names: Option<Vec<String>>,
    #[serde(default)]
    action_names: Option<Vec<String>>,
    #[serde(default)]
    bounds: Option<Vec<Option<[f64; 2]>>>,
    #[serde(default)]
    trial_cap: Option<u32>,
}

/// A reply to `reset` or `step`, as sent.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReply {
    #[serde(default)]
    observation: Option<Vec<f64>>,
    #[serde(default)]
    goal: Option<bool>,
    #[serde(default)]
    reset: Option<bool>,
    #[serde(default)]
    collided: Option<bool>,
    #[serde(default)]
    error: Option<String>,
}

/// A checked declaration: what the simulator's world is.
#[derive(Debug, Clone, PartialEq)]
pub struct Declaration {
    /// The world's name (recorded in the model).
    pub world: String,
    /// Observation component names (`x0…` if not declared).
    pub observation_names: Vec<String>,
    /// Action names (`a0…` if not declared).
    pub action_names: Vec<String>,
    /// Declared range of each component.
    pub bounds: Vec<Option<Bounds>>,
    /// Declared trial cap, if any.
    pub trial_cap: Option<u32>,
}

/// Why `name` cannot be a model-file name, if it cannot (the rules of
/// svrl-core's model format).
fn name_problem(name: &str) -> Option<&'static str> {
    if name.is_empty() || name.len() > NAME_MAX {
        Some("must be 1 to 32 bytes")
    } else if name
        .bytes()
        .any(|c| c < 0x20 || c == 0x7f || c == b',' || c == b'"')
    {
        Some("must not contain control characters, commas or double quotes")
    } else {
        None
    }
}

fn names(
    given: Option<Vec<String>>,
    n: usize,
    what: &str,
    prefix: &str,
) -> Result<Vec<String>, String> {
    let Some(list) = given else {
        return Ok((0..n).map(|i| format!("{prefix}{i}")).collect());
    };
    if list.len() != n {
        return Err(format!("{} {what} names for {n}", list.len()));
    }
    for (i, name) in list.iter().enumerate() {
        if let Some(why) = name_problem(name) {
            return Err(format!("{what} name {i} `{name}` {why}"));
        }
        if list[..i].contains(name) {
            return Err(format!("{what} name `{name}` appears twice"));
        }
    }
    Ok(list)
}

impl Declaration {
    /// Checks a declaration line.
    pub(crate) fn parse(line: &str) -> Result<Self, Failure> {
        let raw: RawDeclaration = serde_json::from_str(line).map_err(|e| malformed(line, &e))?;
        let bad = Failure::Declaration;
        if raw.protocol != PROTOCOL {
            return Err(bad(format!(
                "protocol {} (this trainer speaks {PROTOCOL})",
                raw.protocol
            )));
        }
        if let Some(why) = name_problem(&raw.world) {
            return Err(bad(format!("world name `{}` {why}", raw.world)));
        }
        if WorldKind::from_name(&raw.world).is_some() {
            return Err(bad(format!(
                "world name `{}` is that of a built-in world; name the simulator's world otherwise",
                raw.world
            )));
        }
        if !(1..=MAX_DIM).contains(&raw.obs_dim) {
            return Err(bad(format!(
                "obs_dim {} is not in 1..={MAX_DIM}",
                raw.obs_dim
            )));
        }
        if !(1..=MAX_ACTIONS).contains(&raw.n_actions) {
            return Err(bad(format!(
                "n_actions {} is not in 1..={MAX_ACTIONS}",
                raw.n_actions
            )));
        }
        let observation_names =
            names(raw.observation_names, raw.obs_dim, "observation", "x").map_err(bad)?;
        let action_names = names(raw.action_names, raw.n_actions, "action", "a").map_err(bad)?;
        let bounds = match raw.bounds {
            None => vec![None; raw.obs_dim],
            Some(b) if b.len() != raw.obs_dim => {
                return Err(bad(format!(
                    "{} bounds for dimension {}",
                    b.len(),
                    raw.obs_dim
                )));
            }
            Some(b) => b
                .into_iter()
                .enumerate()
                .map(|(i, r)| match r {
                    None => Ok(None),
                    Some([low, high]) => {
                        let (l, h) = (low as f32, high as f32);
                        if l.is_finite() && h.is_finite() && l < h {
                            Ok(Some(Bounds {
                                low: l,
                                high: h,
                                periodic: false,
                            }))
                        } else {
                            Err(bad(format!(
                                "bounds {i} [{low}, {high}] are not finite with low < high"
                            )))
                        }
                    }
                })
                .collect::<Result<_, _>>()?,
        };
        if raw.trial_cap == Some(0) {
            return Err(bad("trial_cap must be at least 1".into()));
        }
        Ok(Self {
            world: raw.world,
            observation_names,
            action_names,
            bounds,
            trial_cap: raw.trial_cap,
        })
    }
}

/// A line quoted for an error message (long ones cut).
fn quote(line: &str) -> String {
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
            "{} holds NaN or Infinity, which is not JSON: observations must be finite",
            quote(line)
        ));
    }
    Failure::Malformed(format!("{}: {e}", quote(line)))
}

/// A checked reply: the observation and the step's flags.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reply {
    pub(crate) observation: Observation,
    pub(crate) goal: bool,
    pub(crate) reset: bool,
    pub(crate) collided: bool,
}

impl Reply {
    /// Checks a reply line; `step` says whether `goal` is required.
    pub(crate) fn parse(line: &str, dim: usize, step: bool) -> Result<Self, Failure> {
        let raw: RawReply = serde_json::from_str(line).map_err(|e| malformed(line, &e))?;
        if let Some(msg) = raw.error {
            return Err(Failure::Simulator(msg));
        }
        let Some(values) = raw.observation else {
            return Err(Failure::Malformed(format!(
                "{} has no `observation`",
                quote(line)
            )));
        };
        if values.len() != dim {
            return Err(Failure::WrongDimension {
                got: values.len(),
                want: dim,
            });
        }
        let mut v = [0f32; MAX_DIM];
        for (i, (slot, x)) in v.iter_mut().zip(&values).enumerate() {
            *slot = *x as f32;
            if !slot.is_finite() {
                return Err(Failure::NotFinite { index: i });
            }
        }
        let observation = Observation::from_slice(&v[..dim])
            .ok_or_else(|| Failure::Malformed("observation too long".into()))?;
        let goal = match (raw.goal, step) {
            (Some(g), _) => g,
            (None, false) => false,
            (None, true) => {
                return Err(Failure::Malformed(format!("{} has no `goal`", quote(line))));
            }
        };
        Ok(Self {
            observation,
            goal,
            reset: raw.reset.unwrap_or(false),
            collided: raw.collided.unwrap_or(false),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_are_checked() {
        let d = Declaration::parse(
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":3,"bounds":[[-1,1],null],"trial_cap":9}"#,
        )
        .unwrap();
        assert_eq!(d.observation_names, ["x0", "x1"]);
        assert_eq!(d.action_names, ["a0", "a1", "a2"]);
        assert_eq!(d.trial_cap, Some(9));
        assert_eq!(d.bounds[1], None);
        for (line, needle) in [
            (
                r#"{"protocol":2,"world":"w","obs_dim":2,"n_actions":3}"#,
                "protocol 2",
            ),
            (
                r#"{"protocol":1,"world":"navigation","obs_dim":2,"n_actions":3}"#,
                "built-in",
            ),
            (
                r#"{"protocol":1,"world":"a,b","obs_dim":2,"n_actions":3}"#,
                "commas",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":17,"n_actions":3}"#,
                "obs_dim 17",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":9}"#,
                "n_actions 9",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"action_names":["l","l"]}"#,
                "twice",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"observation_names":["a"]}"#,
                "1 observation names for 2",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"bounds":[[1,0]]}"#,
                "low < high",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"trial_cap":0}"#,
                "trial_cap",
            ),
            (
                r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"colour":1}"#,
                "unknown field `colour`",
            ),
        ] {
            let e = Declaration::parse(line).unwrap_err().to_string();
            assert!(e.contains(needle), "{line}: {e}");
        }
    }

    #[test]
    fn replies_are_checked() {
        let r = Reply::parse(r#"{"observation":[1,2.5],"goal":true}"#, 2, true).unwrap();
        assert_eq!(r.observation.as_slice(), [1.0, 2.5]);
        assert!(r.goal && !r.reset && !r.collided);
        for (line, needle) in [
            (r#"{"observation":[1]}"#, "1 components"),
            (r#"{"observation":[1,NaN],"goal":false}"#, "NaN or Infinity"),
            (
                r#"{"observation":[1,-Infinity],"goal":false}"#,
                "NaN or Infinity",
            ),
            (r#"{"observation":[1,1e39],"goal":false}"#, "component 1"),
            (r#"{"observation":[1,2]}"#, "no `goal`"),
            (r#"{"goal":true}"#, "no `observation`"),
            (r#"{"error":"motor fault"}"#, "motor fault"),
            (r#"{"error":"two\nlines"}"#, "two\nlines"),
            ("hello", "malformed"),
            (r#"{"observation":"NaN","goal":false}"#, "invalid type"),
        ] {
            let e = Reply::parse(line, 2, true).unwrap_err().to_string();
            assert!(e.contains(needle), "{line}: {e}");
        }
    }
}

//! The firmware's host tool `gen-model`: a generator of synthetic models
//! of any size (for the cost measurements) and its flag parsing.
//!
//! The host reference of the firmware's replay is `firmware-sim replay`
//! (workspace crate `firmware-sim`): it runs the same
//! `svrl_core::control::replay` and prints the same report line
//! (`svrl_core::ReportLine`).

use rand::SeedableRng;
use svrl_core::model::{ActionSpec, Layout, ModelSpec, ProvenanceSpec};
use svrl_core::rng::{below, uniform_f32};
use svrl_core::world::World;
use svrl_core::{Model, NavConfig, NavWorld, SvrlRng};

/// The hand-written "teacher" the synthetic models imitate: near the
/// obstacle, turn until it is beside the robot and go round it while the goal
/// is on the obstacle's side; elsewhere face the goal and advance. Never
/// retreats.
pub fn teacher(obs: &[f32; 4]) -> usize {
    use core::f32::consts::PI;
    let [_d1, t1, d2, t2] = *obs;
    let near = d2 < 0.7;
    if near && t2.abs() < 0.4 * PI {
        if t2 > 0.0 { 3 } else { 2 }
    } else if (near && t2.abs() <= 0.6 * PI && (t1 > 0.0) == (t2 > 0.0)) || t1.abs() < 0.1 * PI {
        0
    } else if t1 > 0.0 {
        2
    } else {
        3
    }
}

/// A synthetic but plausible policy model with `total_svs` support vectors
/// spread over the 4 actions (remainder to the first actions).
///
/// Support vectors are observations visited by the teacher with 40 % random
/// actions in the navigation world (so d ∈ [0, 4], angles in (−π, π]); each location is a
/// support vector of every action (support vector `i` goes to action
/// `i mod 4`), with the coefficient `+m` for the action [`teacher`] prefers
/// there and `−m` for the others, `m` uniform in [0.2, 1.0); kernel σ = 0.5
/// (γ = 2), bias −0.05.
pub fn synthetic_model(total_svs: usize, seed: u64) -> Result<Vec<u8>, String> {
    const N_ACTIONS: usize = 4;
    let config = NavConfig::default();
    let mut world = NavWorld::new(config).map_err(|e| e.to_string())?;
    let mut rng = SvrlRng::seed_from_u64(seed);
    let mut obs = world.reset(&mut rng).map_err(|e| e.to_string())?;
    let sigma = 0.5f32;
    let gamma = 1.0 / (2.0 * sigma * sigma);
    let mut actions: Vec<ActionSpec> = (0..N_ACTIONS)
        .map(|_| ActionSpec {
            gamma,
            bias: -0.05,
            support_vectors: Vec::new(),
            coefs: Vec::new(),
        })
        .collect();
    for i in 0..total_svs {
        let k = i % N_ACTIONS;
        if k == 0 {
            // A new location: a few steps of the teacher with 40 % random
            // actions; restart at the goal and now and then.
            for _ in 0..3 {
                let a = if below(&mut rng, 10) < 4 {
                    below(&mut rng, N_ACTIONS as u32) as usize
                } else {
                    teacher(&obs)
                };
                let out = world.step(a, &mut rng).map_err(|e| e.to_string())?;
                obs = out.observation;
                if out.goal || below(&mut rng, 100) == 0 {
                    obs = world.reset(&mut rng).map_err(|e| e.to_string())?;
                }
            }
        }
        let m = uniform_f32(&mut rng, 0.2, 1.0);
        let coef = if teacher(&obs) == k { m } else { -m };
        let spec = &mut actions[k];
        spec.support_vectors.extend_from_slice(&obs);
        spec.coefs.push(coef);
    }
    let spec = ModelSpec::new(4, actions).with_provenance(ProvenanceSpec {
        method: "synthetic".into(),
        params: vec![("sigma_gen".into(), sigma)],
        seed: Some(seed),
        trials: None,
        transitions: None,
    });
    spec.to_bytes().map_err(|e| e.to_string())
}

/// Parses `--name value` pairs from the command line into `(name, value)`.
pub fn parse_flags(
    args: impl Iterator<Item = String>,
    known: &[&str],
) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        let Some(name) = a.strip_prefix("--") else {
            return Err(format!("unexpected argument {a:?}"));
        };
        if !known.contains(&name) {
            return Err(format!(
                "unknown flag --{name} (known: {})",
                known.join(", ")
            ));
        }
        let v = args
            .next()
            .ok_or_else(|| format!("flag --{name} needs a value"))?;
        out.push((name.to_string(), v));
    }
    Ok(out)
}

/// The value of flag `name`, parsed, or `default`.
pub fn flag<T: std::str::FromStr>(
    flags: &[(String, String)],
    name: &str,
    default: T,
) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    match flags.iter().rev().find(|(n, _)| n == name) {
        None => Ok(default),
        Some((_, v)) => v.parse().map_err(|e| format!("--{name} {v:?}: {e}")),
    }
}

/// The model file `bytes` rewritten by the current writer: the same world,
/// names, provenance and values (so the same decisions, bit for bit), in
/// its own layout or in `layout` (a shared basis needs every action to have
/// the same support vectors and gamma).
pub fn rewrite(bytes: &[u8], layout: Option<Layout>) -> Result<Vec<u8>, String> {
    let model = Model::from_bytes(bytes).map_err(|e| e.to_string())?;
    let spec = model.to_spec();
    let layout = layout.unwrap_or(spec.layout);
    spec.with_layout(layout)
        .to_bytes()
        .map_err(|e| e.to_string())
}

//! `trainer fit`: value estimation and generalization from a transition
//! log, replaying the learning loop's retrainings (one per trial of the
//! log), the model written atomically.

use std::path::PathBuf;

use anyhow::{Context, bail};
use serde::Serialize;
use svrl_trainer::io::write_atomic;
use svrl_trainer::method::{self, transition_csv};
use svrl_trainer::quantize::Fidelity;
use svrl_trainer::task::{TaskInfo, WorldKind};
use svrl_trainer::world::WorldSpec;

use crate::flags::{MethodFlags, defaults, help, resolve};
use crate::quantize::{QuantizeFormat, finish_model};
use crate::terminal;

/// `trainer fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// Transition log: CSV with columns `s_<name>…`, `action`,
    /// `t_<name>…`, `goal` by name in any order (extra columns ignored),
    /// e.g. from `trainer learn --transitions` or a real robot.
    #[arg(long, value_name = "FILE")]
    pub transitions: PathBuf,
    /// The world name recorded in the model [default: the built-in world
    /// whose observation names the log has (navigation: d1,th1,d2,th2;
    /// mountain-car: position,velocity), else `custom`].
    #[arg(long, value_name = "NAME")]
    pub world: Option<String>,
    /// Number of actions of the model [default: the built-in world's, else
    /// one more than the largest action index in the log].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=svrl_core::MAX_ACTIONS as i64))]
    pub actions: Option<u32>,
    /// Where to write the model (atomically).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write the model quantized (`i16`), and print its fidelity against the
    /// f32 model.
    #[arg(long, value_name = "FORMAT")]
    pub quantize: Option<QuantizeFormat>,
    /// TOML file with any of the parameters below (keys as the flag names
    /// with `_`, e.g. `sigma_value = 0.3`; the keys of a learning run's
    /// other parameters are accepted and not used); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[arg(long, allow_negative_numbers = true,
          help = help("Seed recorded in the model (that of the run that logged the transitions)", defaults().seed))]
    pub seed: Option<u64>,
    /// The method's parameters.
    #[command(flatten)]
    pub method: MethodFlags,
}

/// What `trainer fit` did.
#[derive(Debug, Clone, Serialize)]
struct FitSummary {
    /// Rows in the log.
    rows: usize,
    /// Transitions kept by the collection rule.
    transitions: usize,
    /// Retrainings replayed (one per trial of the log that collected a
    /// transition).
    retrainings: usize,
    /// Support vectors per action.
    support_vectors_per_action: Vec<usize>,
    /// Model file size.
    model_bytes: usize,
    /// Where the model was written.
    model: PathBuf,
    /// With `--quantize`: the quantized model against the f32 one.
    fidelity: Option<Fidelity>,
}

/// The task of a log: a built-in world's when its observation names are
/// the log's (or `world` names it), else a `custom` (or `world`) task with
/// the log's names and `actions` (or the actions seen) actions `a0…`.
fn log_task(
    log: &transition_csv::TransitionLog,
    world: Option<&str>,
    actions: Option<usize>,
) -> anyhow::Result<TaskInfo> {
    let builtin = WorldKind::ALL.into_iter().find_map(|k| {
        let spec = match k {
            WorldKind::Navigation => WorldSpec::Navigation(svrl_core::NavConfig::default()),
            WorldKind::MountainCar => WorldSpec::MountainCar {
                trial_cap: svrl_core::MountainCar::DEFAULT_TRIAL_CAP,
            },
        };
        let task = spec.task().ok()?;
        let named = world.is_none_or(|w| w == k.name());
        (named && task.observation_names == log.observation_names).then_some(task)
    });
    if let Some(mut task) = builtin {
        if let Some(n) = actions
            && n != task.n_actions()
        {
            bail!(
                "the world `{}` has {} actions, not {n}",
                task.world,
                task.n_actions()
            );
        }
        task.bounds.clear();
        return Ok(task);
    }
    if let Some(k) = world.and_then(WorldKind::from_name) {
        bail!(
            "the log's observation columns ({}) are not those of the world `{}`",
            log.observation_names.join(","),
            k.name()
        );
    }
    let n = actions.unwrap_or_else(|| log.actions_seen().max(1));
    Ok(TaskInfo {
        world: world.unwrap_or("custom").to_string(),
        observation_names: log.observation_names.clone(),
        action_names: (0..n).map(|k| format!("a{k}")).collect(),
        bounds: Vec::new(),
    })
}

/// Runs `trainer fit`.
pub fn run(args: &FitArgs) -> anyhow::Result<()> {
    let params = resolve(args.config.as_deref(), None, |p| {
        if let Some(seed) = args.seed {
            p.seed = seed;
        }
        args.method.apply(p);
    })?;
    let log = transition_csv::read_log(&args.transitions, svrl_core::MAX_ACTIONS)?;
    let task = log_task(
        &log,
        args.world.as_deref(),
        args.actions.map(|n| n as usize),
    )
    .with_context(|| format!("{}", args.transitions.display()))?;
    if log.transitions.iter().any(|t| t.action >= task.n_actions()) {
        // Read again with the model's action count: the error names the
        // file, line and column of the first row past it.
        transition_csv::read_log(&args.transitions, task.n_actions())?;
        bail!(
            "{}: an action index is not one of the {} actions of the model",
            args.transitions.display(),
            task.n_actions()
        );
    }
    let rows = log.transitions;
    let (learner, retrainings) = method::fit(&params, task, &rows)?;
    let Some(bytes) = learner.model_bytes() else {
        bail!(
            "{} holds no transition: no model written",
            args.transitions.display()
        );
    };
    let samples: Vec<_> = learner.data().transitions().iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(bytes, args.quantize, &samples, params.seed)?;
    write_atomic(&args.out, &bytes)?;
    let s = FitSummary {
        rows: rows.len(),
        transitions: learner.data().len(),
        retrainings,
        support_vectors_per_action: learner.support_vectors(),
        model_bytes: bytes.len(),
        model: args.out.clone(),
        fidelity,
    };
    if args.json {
        return terminal::print_json(&s);
    }
    println!(
        "{} rows, {} transitions kept, {} retrainings, support vectors {:?}, model {} ({} bytes)",
        s.rows,
        s.transitions,
        s.retrainings,
        s.support_vectors_per_action,
        s.model.display(),
        s.model_bytes
    );
    if let Some(f) = s.fidelity {
        println!("{}", f.render());
    }
    Ok(())
}

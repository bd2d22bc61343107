//! `trainer fit`: a model from a transition log, replaying the selected
//! mode's learning loop on it (the paper mode: one retraining per trial of
//! the log; `svm-q`: one step per trial and part), the model written
//! atomically.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Serialize;
use svrl_trainer::deploy::fidelity::Fidelity;
use svrl_trainer::io::write_atomic;
use svrl_trainer::learn;
use svrl_trainer::learn::{LearnMethod, transition_csv};
use svrl_trainer::paper::kernel_cache;
use svrl_trainer::svm_q;
use svrl_trainer::task::{TaskInfo, WorldKind};
use svrl_trainer::world::WorldSpec;

use crate::flags::{MethodFlags, defaults, help, resolve};
use crate::outputs::Paths;
use crate::quantize::{QuantizeFormat, finish_model};
use crate::svm_q_flags::{MethodChoice, SvmQFlags};
use crate::terminal;

/// `trainer fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// Transition log: CSV with columns `s_<name>…`, `action`,
    /// `t_<name>…`, `goal` by name in any order (extra columns ignored),
    /// e.g. from `trainer learn --transitions` or a real robot (mode
    /// `svm-q` also reads its `trial,part` columns; a log without them is
    /// split into trials at its goal rows).
    #[arg(long, value_name = "FILE")]
    pub transitions: PathBuf,
    /// The world name recorded in the model [default: the built-in world
    /// whose observation names the log has (navigation: d1,th1,d2,th2;
    /// mountain-car: position,velocity), else `custom`].
    #[arg(long, value_name = "NAME", value_parser = world_name)]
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
          help = help("Seed of the fidelity check of --quantize (a fitted model records its seed and trials as unknown)", defaults().seed))]
    pub seed: Option<u64>,
    /// The learning mode.
    #[command(flatten)]
    pub mode: MethodChoice,
    /// The paper mode's parameters.
    #[command(flatten)]
    pub method: MethodFlags,
    /// The `svm-q` mode's parameters.
    #[command(flatten)]
    pub svm_q: SvmQFlags,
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
    /// Where the model was written (a path that is not UTF-8 with
    /// replacement characters, so the JSON can always be written).
    model: String,
    /// With `--quantize`: the quantized model against the f32 one.
    fidelity: Option<Fidelity>,
    /// SVM fits that stopped at the iteration cap (0 when all converged).
    iteration_cap_hits: u64,
}

/// The longest header line a log may have (1 MiB).
const MAX_HEADER: u64 = 1 << 20;

/// A log opened once (so that a FIFO works too): its header line, read
/// first to choose the mode and the world, and the rest of the file.
struct OpenLog {
    path: PathBuf,
    header: Vec<u8>,
    rest: std::io::BufReader<std::fs::File>,
}

impl OpenLog {
    /// Opens `path` and reads its header line (at most [`MAX_HEADER`]
    /// bytes, so that `/dev/zero` ends at once).
    fn open(path: &Path) -> anyhow::Result<Self> {
        use std::io::{BufRead, Read};
        let f = std::fs::File::open(path)
            .with_context(|| format!("--transitions: cannot read {}", path.display()))?;
        let mut rest = std::io::BufReader::new(f);
        let mut header = Vec::new();
        (&mut rest)
            .take(MAX_HEADER)
            .read_until(b'\n', &mut header)
            .with_context(|| format!("--transitions: cannot read {}", path.display()))?;
        if header.len() as u64 >= MAX_HEADER && header.last() != Some(&b'\n') {
            bail!(
                "--transitions {}: the header line is more than {MAX_HEADER} bytes, the most a log may have in its header",
                path.display()
            );
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rest,
        })
    }

    /// The observation names of the header.
    fn observation_names(&self) -> anyhow::Result<Vec<String>> {
        Ok(transition_csv::parse_header(
            &self.header,
            &self.path.display().to_string(),
        )?)
    }

    /// The whole log through a limit of 1 KiB (ten SPEC §5 rows) per row
    /// of the largest log that fits in the memory budget, `rows`, so that
    /// `/dev/zero` or an endless FIFO ends at once.
    fn limited(self, rows: u64) -> impl std::io::Read {
        use std::io::Read;
        let limit = rows.saturating_mul(1024).max(1 << 20);
        let what = format!("a log may have in the memory budget (about {rows} rows fit, --memory)");
        let whole = std::io::Cursor::new(self.header).chain(self.rest);
        std::io::BufReader::new(svrl_io::read::Limited::new(whole, limit, what))
    }
}

/// The paper mode's log, its action indices below `max_actions` (the
/// caches grow with the square of its rows: see
/// [`kernel_cache::max_log_rows`]).
fn read_log(log: OpenLog, max_actions: usize) -> anyhow::Result<transition_csv::TransitionLog> {
    let name = log.path.display().to_string();
    let reader = log.limited(kernel_cache::max_log_rows());
    Ok(transition_csv::parse_log(reader, &name, max_actions)?)
}

/// The `svm-q` mode's log of a task of `n_actions` actions, checked
/// against the budget: its observation names and rows.
fn read_svm_q_log(
    log: OpenLog,
    p: &svrl_trainer::svm_q::QParams,
    n_actions: usize,
) -> anyhow::Result<(Vec<String>, Vec<svm_q::log::LogRow>)> {
    let per_row = p.bytes_per_transition(n_actions);
    let sv = p.regression_bytes();
    let left = svrl_trainer::budget::get()
        .saturating_sub(svrl_trainer::budget::in_use())
        .saturating_sub(sv);
    let name = log.path.display().to_string();
    let reader = log.limited(left / per_row);
    let (names, rows) = svm_q::log::parse_csv(reader, &name, n_actions)?;
    let n = rows.len() as u64;
    svrl_trainer::budget::check(
        || format!("the svm-q values of a log of {n} rows"),
        n.saturating_mul(per_row).saturating_add(sv),
        |left| {
            Some(format!(
                "a log of at most about {} rows fits (raise --memory, or use a shorter log)",
                left.saturating_sub(sv) / per_row
            ))
        },
    )?;
    Ok((names, rows))
}

/// The built-in world's task whose observation names are the log's
/// `names` (and that `world` names, if given), with the action count
/// checked against `actions`; `None` for a log of another task (refused
/// when `world` names a built-in world).
fn builtin_task(
    names: &[String],
    world: Option<&str>,
    actions: Option<usize>,
) -> anyhow::Result<Option<TaskInfo>> {
    let builtin = WorldKind::ALL.into_iter().find_map(|k| {
        let task = WorldSpec::default_of(k).task().ok()?;
        let named = world.is_none_or(|w| w == k.name());
        (named && task.observation_names == names).then_some(task)
    });
    if let Some(task) = builtin {
        if let Some(n) = actions
            && n != task.n_actions()
        {
            bail!(
                "the world `{}` has {} actions, not {n}",
                task.world,
                task.n_actions()
            );
        }
        return Ok(Some(task));
    }
    if let Some(k) = world.and_then(WorldKind::from_name) {
        bail!(
            "the log's observation columns ({}) are not those of the world `{}`",
            names.join(","),
            k.name()
        );
    }
    Ok(None)
}

/// The task of a log of no built-in world: `world` (or `custom`) with the
/// log's observation names and `actions` (or the actions seen) actions
/// `a0…`.
fn custom_task(
    log: &transition_csv::TransitionLog,
    world: Option<&str>,
    actions: Option<usize>,
) -> TaskInfo {
    let n = actions.unwrap_or_else(|| log.actions_seen().max(1));
    TaskInfo {
        world: world.unwrap_or("custom").to_string(),
        observation_names: log.observation_names.clone(),
        action_names: (0..n).map(|k| format!("a{k}")).collect(),
        bounds: Vec::new(),
    }
}

/// `--world`: a name by the rule of [`svrl_trainer::names`].
fn world_name(s: &str) -> Result<String, String> {
    use svrl_trainer::names::{NameKind, name_problem};
    match name_problem(s, NameKind::World) {
        None => Ok(s.to_string()),
        Some(why) => Err(format!("{s:?} {why}")),
    }
}

/// Runs `trainer fit`.
pub fn run(args: &FitArgs) -> anyhow::Result<()> {
    Paths::new()
        .input("--transitions", Some(&args.transitions))
        .input("--config", args.config.as_deref())
        .output("--out", Some(&args.out))
        .check()?;
    // The header names the log's task, and so the defaults and the mode
    // (refused if it cannot learn that task) before any row is read.
    let log = OpenLog::open(&args.transitions)?;
    let names = log.observation_names()?;
    let actions = args.actions.map(|n| n as usize);
    let builtin = builtin_task(&names, args.world.as_deref(), actions)
        .with_context(|| format!("{}", args.transitions.display()))?;
    let kind = builtin
        .as_ref()
        .and_then(|t| WorldKind::from_name(&t.world));
    let params = resolve(args.config.as_deref(), kind, |p| {
        if let Some(seed) = args.seed {
            p.seed = seed;
        }
        args.mode.apply(p);
        args.method.apply(p);
        args.svm_q.apply(p);
    })?;
    let world = builtin.as_ref().map_or_else(
        || args.world.clone().unwrap_or_else(|| "custom".into()),
        |t| t.world.clone(),
    );
    let mode = LearnMethod::resolve(params.method, &world)?;
    // The mode's own kind of log, and the task it is of.
    let (rows, task, log) = match mode {
        LearnMethod::Paper => {
            let max_actions = builtin
                .as_ref()
                .map(TaskInfo::n_actions)
                .or(actions)
                .unwrap_or(svrl_core::MAX_ACTIONS);
            let log = read_log(log, max_actions)?;
            let task = builtin.unwrap_or_else(|| custom_task(&log, args.world.as_deref(), actions));
            let rows = log.transitions;
            if !rows.iter().any(|t| t.goal) {
                bail!(
                    "--transitions {}: no row reaches the goal (goal = 1), so the collection rule keeps nothing: no model written",
                    args.transitions.display()
                );
            }
            kernel_cache::check_log(&rows, task.n_actions())?;
            (rows.len(), task, learn::TransitionLog::Paper(rows))
        }
        LearnMethod::SvmQ => {
            let n_actions = builtin
                .as_ref()
                .map(TaskInfo::n_actions)
                .or(actions)
                .unwrap_or(svrl_core::MAX_ACTIONS);
            let (names, rows) = read_svm_q_log(log, &params.svm_q, n_actions)?;
            let task = builtin.unwrap_or_else(|| {
                let seen = rows.iter().map(|r| r.transition.action + 1).max();
                let n = actions.unwrap_or_else(|| seen.unwrap_or(1));
                TaskInfo {
                    world: world.clone(),
                    observation_names: names,
                    action_names: (0..n).map(|k| format!("a{k}")).collect(),
                    bounds: Vec::new(),
                }
            });
            (rows.len(), task, learn::TransitionLog::SvmQ(rows))
        }
    };
    let learn::Fitted {
        model,
        transitions,
        support_vectors,
        retrainings,
    } = learn::fit(mode, &params, task, &log)?;
    let Some(bytes) = model else {
        let what = match mode {
            LearnMethod::Paper => "transition",
            LearnMethod::SvmQ => "goal transition",
        };
        bail!(
            "{} holds no {what}: no model written",
            args.transitions.display()
        );
    };
    let samples: Vec<_> = transitions.iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(
        &bytes,
        args.quantize,
        &samples,
        params.seed,
        crate::quantize::RefitArg::Lsq,
    )?;
    write_atomic(&args.out, &bytes)?;
    let s = FitSummary {
        rows,
        transitions: transitions.len(),
        retrainings,
        support_vectors_per_action: support_vectors,
        model_bytes: bytes.len(),
        model: args.out.to_string_lossy().into_owned(),
        fidelity,
        iteration_cap_hits: terminal::iteration_cap_hits(),
    };
    if args.json {
        return terminal::print_json(&s);
    }
    outln!(
        "{} rows, {} transitions kept, {} retrainings, support vectors {:?}, model {} ({} bytes), {} fits stopped at the iteration cap",
        s.rows,
        s.transitions,
        s.retrainings,
        s.support_vectors_per_action,
        s.model,
        s.model_bytes,
        s.iteration_cap_hits
    );
    if let Some(f) = s.fidelity {
        outln!("{}", f.render());
    }
    Ok(())
}

//! The learning core: the learning modes behind one interface, what
//! `trainer learn`, the experiment and the Python package call to learn in
//! any world, and what both modes share.
//!
//! A mode is a [`Mode`]: its name, whether it can serve a task
//! ([`Mode::supports`], one line saying why not, before any work) and its
//! learning run in any [`World`] ([`Mode::learn`]), which yields the same
//! [`Learned`] whatever the mode: the per-trial records, the deployable
//! model, the collected transitions and their log; and the replay of such
//! a log ([`Mode::fit`], `trainer fit`), which gives the same model. [`LearnMethod`] names
//! the modes; [`learn_in`] and [`fit`] are the places a mode is chosen,
//! so a new mode is a folder implementing [`Mode`] and one arm in each.
//!
//! | mode | folder | what |
//! |---|---|---|
//! | [`Paper`] | `paper/` | the paper's method exactly (SPEC §2) |
//! | [`SvmQ`] | `svm_q/` | value iteration on the data, one shared-basis LS-SVM regression (the default) |
//!
//! The modes are siblings: each depends on the files below, neither on the
//! other.
//!
//! | file | what |
//! |---|---|
//! | `params.rs` | [`LearnParams`]: the run's and both modes' parameters, their defaults (the SPEC), TOML loading and validation into [`ValidParams`]; [`LearnMethod`] |
//! | `error.rs` | [`LearnError`] (a run or replay of either mode) and [`ParamError`] (a parameter or config file refused) |
//! | `dataset.rs` | [`Dataset`]: the collected data `D_k` and the collection rule |
//! | `transition_csv.rs` | the transition log of SPEC §5 (`learn --transitions`, `fit`) |
//! | `deployable.rs` | [`deployable_spec`]: the model file's contents for either mode's decision functions |
//! | `mod.rs` | [`Mode`], its two modes, [`learn_in`] and [`fit`] |

pub mod dataset;
pub mod deployable;
pub mod error;
pub mod params;
pub mod transition_csv;

pub use dataset::Dataset;
pub use deployable::deployable_spec;
pub use error::{LearnError, ParamError, flag_of};
pub use params::{HeadingChoice, LearnMethod, LearnParams, ValidParams};

use std::io::Write;

use svrl_core::world::World;

use crate::paper;
use crate::svm_q::{self, log::LogRow};
use crate::task::{TaskInfo, Transition};
use crate::trial_record::TrialRecord;

/// The collected transitions of a run, in the form its mode logs them
/// (`trainer learn --transitions`, what `trainer fit` replays).
#[derive(Debug, Clone)]
pub enum TransitionLog {
    /// The paper's method: the SPEC §5 CSV.
    Paper(Vec<Transition>),
    /// `svm-q`: with trial and part numbers (and rewards where the task
    /// has its own).
    SvmQ(Vec<LogRow>),
}

impl TransitionLog {
    /// Writes the log as CSV with the task's observation names.
    pub fn write_csv(&self, w: &mut dyn Write, names: &[String]) -> std::io::Result<()> {
        match self {
            Self::Paper(ts) => transition_csv::write_csv(w, names, ts),
            Self::SvmQ(rows) => svm_q::log::write_csv(w, names, rows),
        }
    }
}

/// What a learning run of any mode yields.
#[derive(Debug, Clone)]
pub struct Learned {
    /// The mode that learned.
    pub method: LearnMethod,
    /// The task learned (dimension, actions, names, bounds).
    pub task: TaskInfo,
    /// One record per trial.
    pub records: Vec<TrialRecord>,
    /// The final model file (`None` if the run never had anything to learn
    /// from, e.g. the paper's method without a trial that reached the goal).
    pub model: Option<Vec<u8>>,
    /// The collected transitions, in collection order.
    pub transitions: Vec<Transition>,
    /// Support vectors per action of the final model.
    pub support_vectors: Vec<usize>,
    /// The collected transitions as the mode logs them.
    pub log: TransitionLog,
}

/// What replaying a transition log (`trainer fit`) yields.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The model file (`None` if the log held nothing to learn from).
    pub model: Option<Vec<u8>>,
    /// The transitions the collection rule kept.
    pub transitions: Vec<Transition>,
    /// Support vectors per action.
    pub support_vectors: Vec<usize>,
    /// Retrainings replayed.
    pub retrainings: usize,
}

/// A learning mode.
pub trait Mode {
    /// Which mode this is.
    const METHOD: LearnMethod;

    /// Whether the mode can learn `task`; `Err` says why not, in one line.
    fn supports(task: &TaskInfo) -> Result<(), String>;

    /// A learning run of `params.trials` trials in `world` with
    /// `params.seed`, calling `on_trial` after each.
    fn learn<W: World>(
        world: &mut W,
        params: &ValidParams,
        on_trial: impl FnMut(&TrialRecord),
    ) -> Result<Learned, LearnError>;

    /// Replays the learning loop on `log` (the mode's own kind of log) for
    /// `task`: the same model bytes as the run that wrote the log.
    ///
    /// # Errors
    ///
    /// The mode's, and [`LearnError::WrongLog`] for another mode's log.
    fn fit(params: &ValidParams, task: TaskInfo, log: &TransitionLog)
    -> Result<Fitted, LearnError>;
}

/// The paper's method (SPEC §2, [`crate::paper`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Paper;

impl Mode for Paper {
    const METHOD: LearnMethod = LearnMethod::Paper;

    /// Any task: the method needs nothing of a world but its observations
    /// (it learns from goal transitions; a task without a goal leaves it
    /// without a model, which the run reports).
    fn supports(_task: &TaskInfo) -> Result<(), String> {
        Ok(())
    }

    fn learn<W: World>(
        world: &mut W,
        params: &ValidParams,
        on_trial: impl FnMut(&TrialRecord),
    ) -> Result<Learned, LearnError> {
        let out = paper::learning_loop::run_in(world, params, on_trial)?;
        let transitions = out.learner.data().transitions().to_vec();
        Ok(Learned {
            method: Self::METHOD,
            task: out.learner.task().clone(),
            model: out.model_bytes().map(<[u8]>::to_vec),
            support_vectors: out.learner.support_vectors(),
            log: TransitionLog::Paper(transitions.clone()),
            transitions,
            records: out.records,
        })
    }

    fn fit(
        params: &ValidParams,
        task: TaskInfo,
        log: &TransitionLog,
    ) -> Result<Fitted, LearnError> {
        let TransitionLog::Paper(rows) = log else {
            return Err(LearnError::WrongLog {
                method: Self::METHOD.name(),
            });
        };
        let (learner, retrainings) = paper::fit(params, task, rows)?;
        Ok(Fitted {
            model: learner.model_bytes().map(<[u8]>::to_vec),
            transitions: learner.data().transitions().to_vec(),
            support_vectors: learner.support_vectors(),
            retrainings,
        })
    }
}

/// The `svm-q` mode ([`crate::svm_q`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct SvmQ;

impl Mode for SvmQ {
    const METHOD: LearnMethod = LearnMethod::SvmQ;

    /// Any task: its metric comes from the world's declared bounds (a
    /// component without them is measured in raw units).
    fn supports(_task: &TaskInfo) -> Result<(), String> {
        Ok(())
    }

    fn learn<W: World>(
        world: &mut W,
        params: &ValidParams,
        on_trial: impl FnMut(&TrialRecord),
    ) -> Result<Learned, LearnError> {
        let out = svm_q::learning_loop::run_in(world, params, on_trial)?;
        Ok(Learned {
            method: Self::METHOD,
            task: out.learner.task().clone(),
            model: out.model_bytes().map(<[u8]>::to_vec),
            transitions: out.learner.data().transitions().to_vec(),
            support_vectors: out.learner.support_vectors(),
            log: TransitionLog::SvmQ(out.learner.log_rows()),
            records: out.records,
        })
    }

    fn fit(
        params: &ValidParams,
        task: TaskInfo,
        log: &TransitionLog,
    ) -> Result<Fitted, LearnError> {
        let TransitionLog::SvmQ(rows) = log else {
            return Err(LearnError::WrongLog {
                method: Self::METHOD.name(),
            });
        };
        let (learner, retrainings) = svm_q::fit(params, task, rows)?;
        Ok(Fitted {
            model: learner.model_bytes().map(<[u8]>::to_vec),
            transitions: learner.data().transitions().to_vec(),
            support_vectors: learner.support_vectors(),
            retrainings,
        })
    }
}

/// Whether `method` can learn `task` (one line saying why not).
pub fn supports(method: LearnMethod, task: &TaskInfo) -> Result<(), String> {
    match method {
        LearnMethod::Paper => Paper::supports(task),
        LearnMethod::SvmQ => SvmQ::supports(task),
    }
}

/// A learning run of mode `method` in `world` (a built-in world or a
/// simulator): the one place a mode is chosen.
///
/// # Errors
///
/// [`LearnError::Unsupported`] if the mode cannot serve the world's task
/// (before any trial), else the mode's own.
pub fn learn_in<W: World>(
    method: LearnMethod,
    world: &mut W,
    params: &ValidParams,
    on_trial: impl FnMut(&TrialRecord),
) -> Result<Learned, LearnError> {
    supports(method, &TaskInfo::of(&*world)).map_err(|why| LearnError::Unsupported {
        method: method.name(),
        why,
    })?;
    match method {
        LearnMethod::Paper => Paper::learn(world, params, on_trial),
        LearnMethod::SvmQ => SvmQ::learn(world, params, on_trial),
    }
}

/// `trainer fit`: mode `method` replays `log` for `task`.
///
/// # Errors
///
/// [`LearnError::Unsupported`] if the mode cannot serve the task,
/// [`LearnError::WrongLog`] for another mode's log, else the mode's own.
pub fn fit(
    method: LearnMethod,
    params: &ValidParams,
    task: TaskInfo,
    log: &TransitionLog,
) -> Result<Fitted, LearnError> {
    supports(method, &task).map_err(|why| LearnError::Unsupported {
        method: method.name(),
        why,
    })?;
    match method {
        LearnMethod::Paper => Paper::fit(params, task, log),
        LearnMethod::SvmQ => SvmQ::fit(params, task, log),
    }
}

/// [`learn_in`] in the built-in world of `params` ([`ValidParams::world_spec`]).
///
/// # Errors
///
/// As [`learn_in`], and an invalid world configuration.
pub fn learn(
    method: LearnMethod,
    params: &ValidParams,
    on_trial: impl FnMut(&TrialRecord),
) -> Result<Learned, LearnError> {
    let mut world = params.world_spec().build()?;
    learn_in(method, &mut world, params, on_trial)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record without its timing.
    fn untimed(records: &[TrialRecord]) -> Vec<TrialRecord> {
        records
            .iter()
            .map(|r| TrialRecord {
                retrain_ms: 0.0,
                ..*r
            })
            .collect()
    }

    /// The dispatch gives each mode's own run: the same model bytes and
    /// records as calling the mode's loop directly.
    #[test]
    fn each_mode_learns_through_the_one_dispatch() {
        let p = LearnParams {
            trials: 6,
            seed: 3,
            ..LearnParams::default()
        }
        .validate()
        .unwrap();
        let q = learn(LearnMethod::SvmQ, &p, |_| ()).unwrap();
        let direct = svm_q::run(&p, |_| ()).unwrap();
        assert_eq!(q.model.as_deref(), direct.model_bytes());
        assert_eq!(untimed(&q.records), untimed(&direct.records));
        assert!(matches!(q.log, TransitionLog::SvmQ(_)));
        let paper = learn(LearnMethod::Paper, &p, |_| ()).unwrap();
        let direct = paper::run(&p, |_| ()).unwrap();
        assert_eq!(paper.model.as_deref(), direct.model_bytes());
        assert_eq!(untimed(&paper.records), untimed(&direct.records));
        assert_eq!(paper.method, LearnMethod::Paper);
        let mut csv = Vec::new();
        paper
            .log
            .write_csv(&mut csv, &paper.task.observation_names)
            .unwrap();
        assert_eq!(
            String::from_utf8(csv).unwrap().lines().count(),
            paper.transitions.len() + 1
        );
        // Each mode's log replays to its model (the same decisions; a
        // fitted model records its seed and trials as unknown); another
        // mode's is refused.
        for run in [&q, &paper] {
            let f = fit(run.method, &p, run.task.clone(), &run.log).unwrap();
            assert_eq!(f.support_vectors, run.support_vectors);
            let (a, b) = (f.model.unwrap(), run.model.clone().unwrap());
            let (a, b) = (
                svrl_core::Model::from_bytes(&a).unwrap(),
                svrl_core::Model::from_bytes(&b).unwrap(),
            );
            for t in &run.transitions {
                let (x, y) = (a.decisions(&t.s).unwrap(), b.decisions(&t.s).unwrap());
                assert_eq!(x.as_slice(), y.as_slice(), "{}", run.method);
            }
        }
        let e = fit(LearnMethod::SvmQ, &p, paper.task.clone(), &paper.log).unwrap_err();
        assert!(matches!(e, LearnError::WrongLog { .. }), "{e}");
    }
}

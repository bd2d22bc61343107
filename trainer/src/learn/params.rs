//! The parameters of a learning run (SPEC §1–§3), for both modes: defaults,
//! TOML loading and validation into a checked type before any work starts.
//!
//! Raw values (from defaults, a `--config learn.toml` file and flags) live in
//! [`LearnParams`]: the run's and the task's, the paper mode's (the config
//! file's top-level keys) and mode `svm-q`'s ([`QParams`], defined by that
//! mode, the table `[svm_q]`). [`LearnParams::validate`] turns them into
//! [`ValidParams`], the only form either learning loop accepts.

use std::path::Path;

use serde::Deserialize;
use svrl_core::Policy;
use svrl_core::model::TrainParams;
use svrl_core::world::{NavConfig, StartHeading};

use super::error::ParamError;
use crate::svm::SvmParams;
use crate::svm_q::params::QParams;
use crate::task::WorldKind;
use crate::world::WorldSpec;

/// Mountain Car's default duplicate threshold d_th (position and velocity
/// units).
pub const MC_D_TH: f64 = 0.02;
/// Mountain Car's default σ_v.
pub const MC_SIGMA_VALUE: f64 = 0.03;
/// Mountain Car's default σ_g.
pub const MC_SIGMA_GEN: f64 = 0.05;

/// How the start heading is drawn (SPEC §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HeadingChoice {
    /// Uniform in (−π, π] (SPEC choice).
    Random,
    /// Always north (π/2).
    North,
}

impl HeadingChoice {
    /// Every choice, in the order the help lists them.
    pub const ALL: [HeadingChoice; 2] = [Self::Random, Self::North];

    /// The name in flags and config files (`random`, `north`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::North => "north",
        }
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            Self::Random => "Uniform in (−π, π] (SPEC choice)",
            Self::North => "Always north (π/2)",
        }
    }
}

impl std::fmt::Display for HeadingChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which learning mode `trainer learn` and `trainer fit` run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LearnMethod {
    /// The extension ([`crate::svm_q`]): value iteration on every
    /// collected transition, per-action least-squares SVM regressions,
    /// deployed with svrl-core's recommended rule (ε-greedy, ε = 0.1).
    /// The default for the navigation task: the mode a user should deploy
    /// there.
    #[default]
    SvmQ,
    /// The paper's method exactly (SPEC §2, [`crate::paper`]).
    Paper,
}

impl LearnMethod {
    /// Every mode, in the order the help lists them.
    pub const ALL: [LearnMethod; 2] = [Self::SvmQ, Self::Paper];

    /// The name in flags and config files (`svm-q`, `paper`).
    pub fn name(self) -> &'static str {
        match self {
            Self::SvmQ => "svm-q",
            Self::Paper => "paper",
        }
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            Self::SvmQ => {
                "The extension: value iteration on every collected transition, per-action \
                 LS-SVM regressions, deployed ε-greedy with ε = 0.1 (docs/extension.md)"
            }
            Self::Paper => "The paper's method exactly (SPEC §2)",
        }
    }
}

impl LearnMethod {
    /// The mode for a task of world `world`: `chosen` if given, else
    /// `svm-q`, which learns any world.
    ///
    /// # Errors
    ///
    /// None today: every mode learns every world (the signature keeps the
    /// place where a mode that cannot serve a world says why).
    pub fn resolve(chosen: Option<LearnMethod>, _world: &str) -> Result<LearnMethod, ParamError> {
        Ok(chosen.unwrap_or_default())
    }
}

impl std::fmt::Display for LearnMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Every parameter of a learning run, of both modes, and the task.
/// [`Default`] is the SPEC.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnParams {
    /// The world learned in (navigation).
    pub world: WorldKind,
    /// Trials of learning (200).
    pub trials: u32,
    /// Environment steps of learning at most, over all trials (0: no
    /// limit), Stable-Baselines3's `total_timesteps`: mode `svm-q` ends at
    /// the step that reaches it (the trial so far is learned from), the
    /// paper's method after the trial that reaches it.
    pub max_steps: u64,
    /// Seed of the run (1).
    pub seed: u64,
    /// Transitions collected back from the goal, L (300, paper).
    pub l: usize,
    /// Value stages m (30, paper).
    pub m: usize,
    /// Duplicate threshold d_th (0.2, paper).
    pub d_th: f64,
    /// Exploration probability ε (0.3, paper).
    pub epsilon: f32,
    /// Kernel width of value estimation σ_v (0.3, paper).
    pub sigma_value: f64,
    /// Kernel width of generalization σ_g (0.5, paper).
    pub sigma_gen: f64,
    /// SVM cost C (10, SPEC choice).
    pub c: f64,
    /// SMO stopping tolerance (1e-3, SPEC choice).
    pub svm_eps: f64,
    /// Advance/retreat length (0.1, SPEC choice).
    pub step: f32,
    /// Trial cap in steps (3000, SPEC choice).
    pub trial_cap: u32,
    /// Start heading (random, SPEC choice).
    pub start_heading: HeadingChoice,
    /// The learning mode of `trainer learn` and `trainer fit`; unset, the
    /// task's default ([`LearnMethod::resolve`]: `svm-q` for navigation,
    /// `paper` for SPEC §2 exactly and for every other world; the
    /// experiment names its methods itself).
    #[serde(skip_serializing)]
    pub method: Option<LearnMethod>,
    /// The parameters of mode `svm-q` (TOML table `[svm_q]`); the keys
    /// above are the paper mode's, and the run's (`trials`, `seed`, `step`,
    /// `trial_cap`, `start_heading`) both modes'.
    #[serde(skip_serializing)]
    pub svm_q: QParams,
}

impl Default for LearnParams {
    fn default() -> Self {
        Self {
            world: WorldKind::Navigation,
            trials: 200,
            max_steps: 0,
            seed: 1,
            l: 300,
            m: 30,
            d_th: 0.2,
            epsilon: Policy::PAPER_EPSILON,
            sigma_value: 0.3,
            sigma_gen: 0.5,
            c: 10.0,
            svm_eps: 1e-3,
            step: 0.1,
            trial_cap: 3000,
            start_heading: HeadingChoice::Random,
            method: None,
            svm_q: QParams::default(),
        }
    }
}

/// Parameters that passed [`LearnParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidParams(LearnParams);

impl std::ops::Deref for ValidParams {
    type Target = LearnParams;
    fn deref(&self) -> &LearnParams {
        &self.0
    }
}

fn bad(name: &'static str, value: impl ToString, rule: &'static str) -> ParamError {
    ParamError::OutOfRange {
        name,
        value: value.to_string(),
        rule,
    }
}

impl LearnParams {
    /// The defaults for `world`: the SPEC's for navigation; for Mountain
    /// Car the paper method's parameters in that task's units and the
    /// `svm-q` mode's widths for it (docs/parameters.md says why).
    pub fn for_world(world: WorldKind) -> Self {
        match world {
            WorldKind::Navigation => Self::default(),
            WorldKind::MountainCar => Self {
                world,
                trials: 100,
                l: 300,
                d_th: MC_D_TH,
                sigma_value: MC_SIGMA_VALUE,
                sigma_gen: MC_SIGMA_GEN,
                trial_cap: svrl_core::MountainCar::DEFAULT_TRIAL_CAP,
                svm_q: QParams::mountain_car(),
                ..Self::default()
            },
        }
    }

    /// The defaults for a world simulated by another program: the run's
    /// as for navigation, the `svm-q` mode's for every world but navigation
    /// ([`QParams::generic`]); the simulator's declaration
    /// may bring its own over them.
    pub fn for_simulator() -> Self {
        Self {
            svm_q: QParams::generic(),
            ..Self::default()
        }
    }

    /// Parameters from TOML text over `base`: keys in the text replace
    /// those of `base`, the rest keep `base`'s values.
    pub fn from_toml_str_over(text: &str, base: &LearnParams) -> Result<Self, ParamError> {
        // Parsed once alone for the errors (they name line and column).
        Self::from_toml_str(text)?;
        let parse = |e: &dyn std::fmt::Display| ParamError::Parse {
            path: "<string>".into(),
            message: e.to_string(),
        };
        let over: toml::Table = toml::from_str(text).map_err(|e| parse(&e))?;
        let mut merged = toml::Table::try_from(base).map_err(|e| parse(&e))?;
        merged.extend(over);
        merged.try_into().map_err(|e: toml::de::Error| parse(&e))
    }

    /// Reads parameters from a TOML file; keys not in the file keep their defaults.
    pub fn from_toml_file(path: &Path) -> Result<Self, ParamError> {
        Self::from_toml_file_for(path, None)
    }

    /// Reads parameters from a TOML file over the defaults of `world`
    /// ([`LearnParams::for_world`]); without `world`, over the defaults of
    /// the file's own `world` key (navigation if it has none). Keys not in
    /// the file keep those defaults; `world` overrides the file's key.
    pub fn from_toml_file_for(path: &Path, world: Option<WorldKind>) -> Result<Self, ParamError> {
        // A parameter file is a few lines; 1 MiB is far more than any.
        let text = svrl_io::read::read_to_string_limited(path, 1 << 20, "a config file may have")
            .map_err(|source| ParamError::Read {
            path: path.display().to_string(),
            source,
        })?;
        let parsed = Self::from_toml_str(&text).and_then(|p| {
            let world = world.unwrap_or(p.world);
            let mut p = Self::from_toml_str_over(&text, &Self::for_world(world))?;
            p.world = world;
            Ok(p)
        });
        parsed.map_err(|e| match e {
            ParamError::Parse { message, .. } => ParamError::Parse {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    /// Parses parameters from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ParamError> {
        toml::from_str(text).map_err(|e| {
            // One line: "line L, column C: message" (TOML's own Display
            // draws a multi-line excerpt).
            let at = e.span().map(|span| {
                let before = text.get(..span.start).unwrap_or(text);
                let line = before.matches('\n').count() + 1;
                let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                format!("line {line}, column {col}: ")
            });
            ParamError::Parse {
                path: "<string>".into(),
                message: format!("{}{}", at.unwrap_or_default(), e.message().trim_end()),
            }
        })
    }

    /// Checks every rule; the learning loop only takes [`ValidParams`].
    pub fn validate(self) -> Result<ValidParams, ParamError> {
        let pos_f64 = [
            ("sigma_value", self.sigma_value),
            ("sigma_gen", self.sigma_gen),
            ("c", self.c),
            ("svm_eps", self.svm_eps),
        ];
        for (name, v) in pos_f64 {
            if !v.is_finite() || v <= 0.0 {
                return Err(bad(name, format!("{v:?}"), "must be a finite number > 0"));
            }
        }
        if !self.d_th.is_finite() || self.d_th < 0.0 {
            return Err(bad("d_th", self.d_th, "must be a finite number ≥ 0"));
        }
        self.check_representable()?;
        if !(0.0..=1.0).contains(&self.epsilon) {
            return Err(bad("epsilon", self.epsilon, "must be within [0, 1]"));
        }
        if !self.step.is_finite() || self.step <= 0.0 {
            return Err(bad("step", self.step, "must be a finite number > 0"));
        }
        if self.l == 0 {
            return Err(bad("l", self.l, "must be ≥ 1"));
        }
        if self.m == 0 {
            return Err(bad("m", self.m, "must be ≥ 1"));
        }
        if self.trial_cap == 0 {
            return Err(bad("trial_cap", self.trial_cap, "must be ≥ 1"));
        }
        if self.trials == 0 {
            return Err(bad("trials", self.trials, "must be ≥ 1"));
        }
        self.svm_q.validate()?;
        Ok(ValidParams(self))
    }
}

/// The largest C: the model stores coefficients `α_i y_i` (|·| ≤ C) in
/// f32, and a decision value sums up to 2^24 of them without overflowing
/// (f32::MAX / 2^24 ≈ 2·10^31).
pub const C_MAX: f64 = f32::MAX as f64 / 16_777_216.0;
/// The smallest SMO tolerance (10^-12): the KKT violation is computed from
/// f64 gradients of magnitude about 1 to C, whose rounding is about
/// 10^-16 · C; a smaller tolerance is never reached and every fit runs
/// to the iteration cap.
pub const SVM_EPS_MIN: f64 = 1e-12;

impl LearnParams {
    /// The ranges that the f32 model and the f64 solver can represent (the
    /// model records σ_v, σ_g, C and d_th as f32 and each g_k's
    /// γ = 1/(2σ_g²) as f32; the solver uses γ_v = 1/(2σ_v²) in f64).
    fn check_representable(&self) -> Result<(), ParamError> {
        if self.svm_eps < SVM_EPS_MIN {
            return Err(bad(
                "svm_eps",
                format!("{:?}", self.svm_eps),
                "must be at least 1e-12 (below it f64 rounding keeps the solver from ever stopping)",
            ));
        }
        let f32_ok = |v: f64| (v as f32).is_finite() && (v == 0.0 || (v as f32).is_normal());
        for (name, v) in [
            ("sigma_value", self.sigma_value),
            ("sigma_gen", self.sigma_gen),
            ("c", self.c),
            ("svm_eps", self.svm_eps),
            ("d_th", self.d_th),
        ] {
            if !f32_ok(v) {
                return Err(bad(
                    name,
                    format!("{v:?}"),
                    "is outside what the model's f32 can hold (about 1.2e-38 to 3.4e38)",
                ));
            }
        }
        let gamma_gen = ValidParams::gamma(self.sigma_gen) as f32;
        if !(gamma_gen.is_finite() && gamma_gen.is_normal()) {
            return Err(bad(
                "sigma_gen",
                format!("{:?}", self.sigma_gen),
                "gives a kernel γ = 1/(2σ²) outside the model's f32 (σ_g must be within about 3.9e-20 to 6.5e18)",
            ));
        }
        let gamma_value = ValidParams::gamma(self.sigma_value);
        if !(gamma_value.is_finite() && gamma_value.is_normal()) {
            return Err(bad(
                "sigma_value",
                format!("{:?}", self.sigma_value),
                "gives a kernel γ = 1/(2σ²) outside f64",
            ));
        }
        if self.c > C_MAX {
            return Err(bad(
                "c",
                format!("{:?}", self.c),
                "must be at most 2e31 (the model's f32 coefficients of up to 2^24 support vectors must sum without overflow)",
            ));
        }
        Ok(())
    }
}

impl ValidParams {
    /// The learning mode of `trainer learn` in these parameters' world
    /// ([`LearnMethod::resolve`]).
    ///
    /// # Errors
    ///
    /// None today (see [`LearnMethod::resolve`]).
    pub fn learn_method(&self) -> Result<LearnMethod, ParamError> {
        LearnMethod::resolve(self.method, self.world.name())
    }

    /// The world these parameters describe.
    pub fn world_spec(&self) -> WorldSpec {
        match self.world {
            WorldKind::Navigation => WorldSpec::Navigation(self.nav_config()),
            WorldKind::MountainCar => WorldSpec::MountainCar {
                trial_cap: self.trial_cap,
            },
        }
    }

    /// The navigation world these parameters describe.
    pub fn nav_config(&self) -> NavConfig {
        NavConfig {
            step: self.step,
            trial_cap: self.trial_cap,
            start_heading: match self.start_heading {
                HeadingChoice::Random => StartHeading::Random,
                HeadingChoice::North => StartHeading::Fixed(core::f32::consts::FRAC_PI_2),
            },
            ..NavConfig::default()
        }
    }

    /// LIBSVM's gamma for a kernel width σ: 1/(2σ²).
    pub fn gamma(sigma: f64) -> f64 {
        1.0 / (2.0 * sigma * sigma)
    }

    /// The SVM parameters of a fit with kernel width `sigma`: C, the SMO
    /// tolerance and the gamma of `sigma`.
    pub fn svm_params(&self, sigma: f64) -> SvmParams {
        SvmParams {
            c: self.c,
            gamma: Self::gamma(sigma),
            eps: self.svm_eps,
            ..SvmParams::default()
        }
    }

    /// The same parameters with another seed (any seed is valid).
    pub fn with_seed(&self, seed: u64) -> ValidParams {
        ValidParams(LearnParams {
            seed,
            ..self.0.clone()
        })
    }

    /// The training parameters a model file records: these, with `seed`,
    /// the trial count `trials` and the number of transitions trained on.
    pub fn train_params(&self, seed: u64, trials: u32, transitions: usize) -> TrainParams {
        TrainParams {
            sigma_value: self.sigma_value as f32,
            sigma_gen: self.sigma_gen as f32,
            c: self.c as f32,
            epsilon: self.epsilon,
            d_th: self.d_th as f32,
            l: u32::try_from(self.l).unwrap_or(u32::MAX),
            m: u32::try_from(self.m).unwrap_or(u32::MAX),
            seed,
            trials,
            transitions: u32::try_from(transitions).unwrap_or(u32::MAX),
        }
    }

    /// The parameters, unchecked (e.g. to change one and validate again).
    pub fn into_inner(self) -> LearnParams {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rejects(f: impl FnOnce(&mut LearnParams), name: &str) {
        let mut p = LearnParams::default();
        f(&mut p);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("`{name}`")), "{e}");
    }

    #[test]
    fn defaults_are_valid_and_every_rule_is_checked() {
        assert!(LearnParams::default().validate().is_ok());
        rejects(|p| p.sigma_value = 0.0, "sigma_value");
        rejects(|p| p.sigma_value = f64::NAN, "sigma_value");
        rejects(|p| p.sigma_gen = -1.0, "sigma_gen");
        rejects(|p| p.c = 0.0, "c");
        rejects(|p| p.c = f64::INFINITY, "c");
        rejects(|p| p.svm_eps = 0.0, "svm_eps");
        rejects(|p| p.d_th = -0.1, "d_th");
        rejects(|p| p.epsilon = 1.5, "epsilon");
        rejects(|p| p.epsilon = -0.01, "epsilon");
        rejects(|p| p.epsilon = f32::NAN, "epsilon");
        rejects(|p| p.step = 0.0, "step");
        rejects(|p| p.l = 0, "l");
        rejects(|p| p.m = 0, "m");
        rejects(|p| p.trial_cap = 0, "trial_cap");
        rejects(|p| p.trials = 0, "trials");
    }

    #[test]
    fn toml_keeps_defaults_and_rejects_unknown_keys() {
        let p = LearnParams::from_toml_str("m = 5\nepsilon = 0.1\n").unwrap();
        assert_eq!(p.m, 5);
        assert_eq!(p.epsilon, 0.1);
        assert_eq!(p.l, 300);
        let e = LearnParams::from_toml_str("sigma = 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sigma"), "{e}");
        let e = LearnParams::from_toml_str("m = \"x\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn the_svm_q_table_and_the_method_key_are_read() {
        let p = LearnParams::from_toml_str("method = \"paper\"\n[svm_q]\nneighbors = 5\n").unwrap();
        assert_eq!(p.method, Some(LearnMethod::Paper));
        assert_eq!(p.svm_q.neighbors, 5);
        assert_eq!(LearnParams::default().method, None);
        assert_eq!(
            LearnMethod::resolve(None, "navigation").unwrap(),
            LearnMethod::SvmQ
        );
        assert_eq!(
            LearnMethod::resolve(None, "mountain-car").unwrap(),
            LearnMethod::SvmQ
        );
        assert_eq!(
            LearnMethod::resolve(Some(LearnMethod::Paper), "custom").unwrap(),
            LearnMethod::Paper
        );
        let e = LearnParams::from_toml_str("[svm_q]\nsigma = 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sigma"), "{e}");
        rejects(|p| p.svm_q.neighbors = 0, "svm_q.neighbors");
    }
}

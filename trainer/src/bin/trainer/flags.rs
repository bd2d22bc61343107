//! The learning-parameter flags shared by `learn`, `fit` and `experiment`,
//! and their resolution: the defaults of [`LearnParams::default`] (the
//! SPEC), then the `--config` TOML file, then the flags, validated once
//! into [`ValidParams`].
//!
//! Every flag is optional (`None` leaves the value of the config file or
//! the default), so the defaults have one source, [`LearnParams`]; the
//! help text shows them from there ([`help`]).

use std::fmt::Display;
use std::path::Path;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use svrl_trainer::experiment::Method;
use svrl_trainer::learn::{HeadingChoice, LearnParams, ParamError, ValidParams};
use svrl_trainer::task::WorldKind;

/// The parameters' defaults (the SPEC), the one source of every default
/// shown in the help.
pub fn defaults() -> LearnParams {
    LearnParams::default()
}

/// A help line `text [default: value]`.
pub fn help(text: &str, default: impl Display) -> String {
    format!("{text} [default: {default}]")
}

/// Defaults of the world (`world`, else the config's `world` key, else
/// navigation) ← the TOML file `config` (if any) ← `apply` (the flags),
/// validated.
pub fn resolve(
    config: Option<&Path>,
    world: Option<WorldKind>,
    apply: impl FnOnce(&mut LearnParams),
) -> Result<ValidParams, ParamError> {
    let mut p = match config {
        Some(path) => LearnParams::from_toml_file_for(path, world)?,
        None => LearnParams::for_world(world.unwrap_or_default()),
    };
    apply(&mut p);
    p.validate()
}

/// [`resolve`] for a world simulated by another program (the library's,
/// shared with the Python package).
pub use svrl_trainer::external::params::resolve_with;

/// The parameters of a run in the simulator that declared `decl`: its
/// defaults (and trial cap) under the TOML file `config` under `apply`
/// (the flags), by [`resolve_with`]. `flags` are the built-in-world flags
/// the command line gave (`(key, given)`): a simulator is the world, so
/// such a flag, or such a key in the config, is refused in one line.
pub fn simulator_params(
    config: Option<&Path>,
    decl: &svrl_trainer::external::Declaration,
    flags: &[(&str, bool)],
    apply: impl FnOnce(&mut LearnParams),
) -> anyhow::Result<ValidParams> {
    for &(key, given) in [("world", false)].iter().chain(flags) {
        let flag = svrl_trainer::learn::flag_of(key);
        if given {
            anyhow::bail!("--env-cmd: {flag} does not apply to a simulator's world; remove it");
        }
        if config_sets(config, key) {
            anyhow::bail!(
                "--env-cmd: the config's `{key}` does not apply to a simulator's world (the simulator is the world); remove it"
            );
        }
    }
    let sim = svrl_trainer::external::params::declared_table(decl);
    resolve_with(config, LearnParams::for_simulator(), &sim, apply)
}

/// Whether the TOML file `config` sets `key` (an unreadable file was
/// already reported by [`resolve`]).
pub fn config_sets(config: Option<&Path>, key: &str) -> bool {
    config
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key(key))
}

/// Sets each field of `$params` whose flag in `$flags` was given.
macro_rules! set_given {
    ($flags:expr, $params:expr, $($field:ident),* $(,)?) => {
        $( if let Some(v) = $flags.$field { $params.$field = v; } )*
    };
}

/// The parameters of the paper's method: what `learn` and `fit` both use.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Parameters of the method")]
pub struct MethodFlags {
    #[arg(long, allow_negative_numbers = true, value_name = "L",
          help = help("Transitions collected back from the goal, L", defaults().l))]
    pub l: Option<usize>,
    #[arg(long, allow_negative_numbers = true, value_name = "M",
          help = help("Value-estimation stages m", defaults().m))]
    pub m: Option<usize>,
    #[arg(long, allow_negative_numbers = true, value_name = "D_TH",
          help = help("Duplicate threshold d_th", defaults().d_th))]
    pub d_th: Option<f64>,
    #[arg(long, allow_negative_numbers = true, value_name = "SIGMA",
          help = help("Kernel width of value estimation σ_v", defaults().sigma_value))]
    pub sigma_value: Option<f64>,
    #[arg(long, allow_negative_numbers = true, value_name = "SIGMA",
          help = help("Kernel width of generalization σ_g", defaults().sigma_gen))]
    pub sigma_gen: Option<f64>,
    #[arg(long, allow_negative_numbers = true, value_name = "C",
          help = help("SVM cost C", defaults().c))]
    pub c: Option<f64>,
    #[arg(long, allow_negative_numbers = true, value_name = "EPS",
          help = help("SMO stopping tolerance", defaults().svm_eps))]
    pub svm_eps: Option<f64>,
}

impl MethodFlags {
    /// Sets the given flags in `p`.
    pub fn apply(&self, p: &mut LearnParams) {
        set_given!(self, p, l, m, d_th, sigma_value, sigma_gen, c, svm_eps);
    }
}

/// The parameters of a learning run in the world: what `learn` uses
/// besides the method's.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Parameters of the run")]
pub struct RunFlags {
    #[arg(long, allow_negative_numbers = true,
          help = help("Trials of learning", defaults().trials))]
    pub trials: Option<u32>,
    #[arg(long, allow_negative_numbers = true, value_name = "STEPS",
          help = help("Environment steps of learning at most, over all trials (0: no limit)", defaults().max_steps))]
    pub max_steps: Option<u64>,
    #[arg(long, allow_negative_numbers = true,
          help = help("Seed of the run", defaults().seed))]
    pub seed: Option<u64>,
    #[arg(long, allow_negative_numbers = true,
          help = help("Exploration probability ε", defaults().epsilon))]
    pub epsilon: Option<f32>,
    #[arg(long, allow_negative_numbers = true,
          help = help("Advance/retreat length", defaults().step))]
    pub step: Option<f32>,
    #[arg(long, allow_negative_numbers = true,
          help = help("Trial cap in steps", defaults().trial_cap))]
    pub trial_cap: Option<u32>,
    #[arg(long, value_parser = choice::<HeadingChoice>(),
          help = help("Start heading", defaults().start_heading))]
    pub start_heading: Option<HeadingChoice>,
}

impl RunFlags {
    /// Sets the given flags in `p`.
    pub fn apply(&self, p: &mut LearnParams) {
        set_given!(
            self,
            p,
            trials,
            max_steps,
            seed,
            epsilon,
            step,
            trial_cap,
            start_heading
        );
    }
}

/// A library enum offered as a flag value: its names and their help come
/// from the library.
pub trait Choice: Copy + Send + Sync + 'static {
    /// Every value, in the order the help lists them.
    fn all() -> &'static [Self];
    /// The name on the command line.
    fn name(self) -> &'static str;
    /// Its line in the help.
    fn description(self) -> &'static str;
}

impl Choice for HeadingChoice {
    fn all() -> &'static [Self] {
        &HeadingChoice::ALL
    }
    fn name(self) -> &'static str {
        HeadingChoice::name(self)
    }
    fn description(self) -> &'static str {
        HeadingChoice::description(self)
    }
}

impl Choice for WorldKind {
    fn all() -> &'static [Self] {
        &WorldKind::ALL
    }
    fn name(self) -> &'static str {
        WorldKind::name(self)
    }
    fn description(self) -> &'static str {
        WorldKind::description(self)
    }
}

impl Choice for Method {
    fn all() -> &'static [Self] {
        &Method::ALL
    }
    fn name(self) -> &'static str {
        Method::name(self)
    }
    fn description(self) -> &'static str {
        Method::description(self)
    }
}

/// The value parser of a [`Choice`]: one of its names, listed in the help.
pub fn choice<T: Choice>() -> impl TypedValueParser<Value = T> {
    let names = T::all()
        .iter()
        .map(|&c| PossibleValue::new(c.name()).help(c.description()));
    PossibleValuesParser::new(names).try_map(|name: String| {
        T::all()
            .iter()
            .copied()
            .find(|c| c.name() == name)
            .ok_or("not one of the possible values")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use proptest::prelude::*;

    /// The flags as `learn` takes them.
    #[derive(Debug, clap::Parser)]
    struct Flags {
        #[command(flatten)]
        method: MethodFlags,
        #[command(flatten)]
        run: RunFlags,
    }

    /// A value of a flag as text: a number as Rust writes it (shortest
    /// round trip), or any other short text.
    fn text_of(number: impl Strategy<Value = String>) -> impl Strategy<Value = String> {
        prop_oneof![4 => number, 1 => "[-+0-9.eEinfaNx ]{0,8}"]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        /// Any value given to the numeric flags: refused by the parser, or
        /// read to exactly the number written and then either accepted as
        /// that value or refused with an error naming its key.
        #[test]
        fn flag_values_are_read_exactly_or_refused_naming_the_key(
            m in text_of(any::<i64>().prop_map(|v| v.to_string())),
            d_th in text_of(any::<f64>().prop_map(|v| v.to_string())),
            c in text_of((-1e40f64..1e40).prop_map(|v| v.to_string())),
            epsilon in text_of(any::<f32>().prop_map(|v| v.to_string())),
            trials in text_of((0u64..1_000_000).prop_map(|v| v.to_string())),
        ) {
            let args = [
                "learn", "--m", &m, "--d-th", &d_th, "--c", &c, "--epsilon", &epsilon,
                "--trials", &trials,
            ];
            let Ok(f) = Flags::try_parse_from(args) else {
                // Then some value is not a number of its flag's type.
                let numbers = m.parse::<usize>().is_ok()
                    && d_th.parse::<f64>().is_ok()
                    && c.parse::<f64>().is_ok()
                    && epsilon.parse::<f32>().is_ok()
                    && trials.parse::<u32>().is_ok();
                prop_assert!(!numbers, "{:?} refused", args);
                return Ok(());
            };
            prop_assert_eq!(f.method.m, m.parse().ok());
            prop_assert_eq!(f.method.d_th.map(f64::to_bits), d_th.parse::<f64>().ok().map(f64::to_bits));
            prop_assert_eq!(f.method.c.map(f64::to_bits), c.parse::<f64>().ok().map(f64::to_bits));
            prop_assert_eq!(f.run.epsilon.map(f32::to_bits), epsilon.parse::<f32>().ok().map(f32::to_bits));
            prop_assert_eq!(f.run.trials, trials.parse().ok());
            match resolve(None, None, |p| {
                f.method.apply(p);
                f.run.apply(p);
            }) {
                Ok(p) => {
                    prop_assert_eq!(Some(p.m), f.method.m);
                    prop_assert_eq!(Some(p.d_th.to_bits()), f.method.d_th.map(f64::to_bits));
                    prop_assert_eq!(Some(p.c.to_bits()), f.method.c.map(f64::to_bits));
                    prop_assert_eq!(Some(p.epsilon.to_bits()), f.run.epsilon.map(f32::to_bits));
                    prop_assert_eq!(Some(p.trials), f.run.trials);
                }
                Err(e) => {
                    let e = e.to_string();
                    prop_assert!(
                        ["`m`", "`d_th`", "`c`", "`epsilon`", "`trials`"]
                            .iter()
                            .any(|k| e.contains(k)),
                        "{}",
                        e
                    );
                    prop_assert_eq!(e.lines().count(), 1);
                }
            }
        }
    }

    #[test]
    fn a_world_brings_its_defaults_under_the_config_and_the_flags() {
        let mc = LearnParams::for_world(WorldKind::MountainCar);
        let p = resolve(None, Some(WorldKind::MountainCar), |_| ()).unwrap();
        assert_eq!(*p, mc);
        let dir = tempfile::tempdir().unwrap();
        let config = dir.path().join("learn.toml");
        std::fs::write(&config, "world = \"mountain-car\"\nm = 5\n").unwrap();
        let p = resolve(Some(&config), None, |p| p.l = 9).unwrap();
        assert_eq!((p.world, p.m, p.l), (WorldKind::MountainCar, 5, 9));
        assert_eq!((p.sigma_value, p.trial_cap), (mc.sigma_value, mc.trial_cap));
        let p = resolve(Some(&config), Some(WorldKind::Navigation), |_| ()).unwrap();
        assert_eq!((p.world, p.sigma_value), (WorldKind::Navigation, 0.3));
    }

    #[test]
    fn flags_override_the_config_and_the_config_the_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let config = dir.path().join("learn.toml");
        std::fs::write(&config, "m = 5\nepsilon = 0.1\n").unwrap();
        let flags = MethodFlags {
            m: Some(7),
            ..MethodFlags::default()
        };
        let p = resolve(Some(&config), None, |p| flags.apply(p)).unwrap();
        assert_eq!((p.m, p.epsilon, p.l), (7, 0.1, defaults().l));
        let e = resolve(None, None, |p| p.m = 0).unwrap_err().to_string();
        assert!(e.contains("`m`"), "{e}");
    }
}

//! The flags of the `svm-q` mode (`--q-<key>`, one per key of the
//! `[svm_q]` config table) and the mode selection (`--method`) of `learn`
//! and `fit`.

use svrl_trainer::learn::{LearnMethod, LearnParams};
use svrl_trainer::svm_q::Targets;

use crate::flags::{Choice, choice, defaults, help};

impl Choice for LearnMethod {
    fn all() -> &'static [Self] {
        &LearnMethod::ALL
    }
    fn name(self) -> &'static str {
        LearnMethod::name(self)
    }
    fn description(self) -> &'static str {
        LearnMethod::description(self)
    }
}

impl Choice for Targets {
    fn all() -> &'static [Self] {
        &Targets::ALL
    }
    fn name(self) -> &'static str {
        Targets::name(self)
    }
    fn description(self) -> &'static str {
        Targets::description(self)
    }
}

/// `--method`: which learning mode `learn` and `fit` run.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct MethodChoice {
    #[arg(long, value_parser = choice::<LearnMethod>(),
          help = help("Learning mode (config key `method`)", "svm-q"))]
    pub method: Option<LearnMethod>,
}

impl MethodChoice {
    /// Sets the mode if the flag was given.
    pub fn apply(&self, p: &mut LearnParams) {
        if let Some(m) = self.method {
            p.method = Some(m);
        }
    }
}

/// Defines [`SvmQFlags`]: one optional flag per key of [`svrl_trainer::svm_q::QParams`]
/// (help and default from there), and [`SvmQFlags::apply`].
macro_rules! svm_q_flags {
    ($($field:ident : $ty:ty => $key:ident, $doc:literal;)*) => {
        /// The parameters of mode `svm-q`; each overrides the key of the
        /// `[svm_q]` config table with the same name.
        #[derive(Debug, Clone, Default, clap::Args)]
        #[command(next_help_heading = "Parameters of mode svm-q")]
        pub struct SvmQFlags {
            $(
                #[arg(long, allow_negative_numbers = true,
                      help = help($doc, defaults().svm_q.$key))]
                pub $field: Option<$ty>,
            )*
            #[arg(long, value_parser = choice::<Targets>(),
                  help = help("Regression targets", defaults().svm_q.targets))]
            pub q_targets: Option<Targets>,
        }

        impl SvmQFlags {
            /// Sets the given flags in `p.svm_q`.
            pub fn apply(&self, p: &mut LearnParams) {
                $( if let Some(v) = self.$field { p.svm_q.$key = v; } )*
                if let Some(v) = self.q_targets { p.svm_q.targets = v; }
            }
        }
    };
}

svm_q_flags! {
    q_normalize: bool => normalize, "Measure distances in units of each component's declared range (navigation's default shown; every other world: true)";
    q_optimism: f64 => optimism, "Weight of the optimistic virtual sample that drives exploration (navigation's default shown; every other world: 0.1)";
    q_d_th: f64 => d_th, "Duplicate threshold of the collection rule";
    q_collect_failures: bool => collect_failures, "Collect the trials that missed the goal too";
    q_neighbors: usize => neighbors, "Samples per action a state's value averages over";
    q_shift_neighbors: usize => shift_neighbors, "Nodes a shifted successor's value is interpolated from (0: the samples' own successors; navigation's default shown; every other world: 4)";
    q_sigma_value: f64 => sigma_value, "Kernel width of the value averages";
    q_angle_scale: f64 => angle_scale, "Weight of periodic components (angles) in the neighbour metric";
    q_wrap_angles: bool => wrap_angles, "Compare periodic components on the circle";
    q_discount: f64 => discount, "Discount of the cost-to-go, in (0, 1)";
    q_noop_penalty: f64 => noop_penalty, "Extra cost of a blocked move, steps";
    q_proximity_cost: f64 => proximity_cost, "Extra cost per step near blocked moves";
    q_blocked_sigma: f64 => blocked_sigma, "Kernel width of the proximity to blocked moves";
    q_blocked_angle_scale: f64 => blocked_angle_scale, "Weight of angles in the proximity metric";
    q_value_tol: f64 => value_tol, "Value iteration tolerance";
    q_max_sweeps: usize => max_sweeps, "Value iteration sweeps at most";
    q_advantage_cap: f64 => advantage_cap, "Largest advantage fitted, steps";
    q_sigma_gen: f64 => sigma_gen, "Kernel width of the deployed regressions";
    q_net_radius: f64 => net_radius, "Radius of the support net";
    q_max_support_vectors: usize => max_support_vectors, "Support vectors at most (rows of the shared basis, each with a coefficient per action)";
    q_ridge: f64 => ridge, "Ridge of the least-squares fit";
    q_epsilon: f32 => epsilon, "Random-action probability while learning";
    q_retrain_steps: u32 => retrain_steps, "Learn within a trial every this many steps (0: after trials)";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flags::resolve;

    #[test]
    fn flags_override_the_given_keys_only_and_bad_values_name_the_key() {
        let f = SvmQFlags {
            q_neighbors: Some(7),
            q_targets: Some(Targets::Q),
            q_collect_failures: Some(false),
            ..SvmQFlags::default()
        };
        let p = resolve(None, None, |p| f.apply(p)).unwrap();
        assert_eq!(p.svm_q.neighbors, 7);
        assert_eq!(p.svm_q.targets, Targets::Q);
        assert!(!p.svm_q.collect_failures);
        assert_eq!(p.svm_q.d_th, defaults().svm_q.d_th);
        let bad = SvmQFlags {
            q_discount: Some(1.0),
            ..SvmQFlags::default()
        };
        let e = resolve(None, None, |p| bad.apply(p))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`svm_q.discount`"), "{e}");
    }
}

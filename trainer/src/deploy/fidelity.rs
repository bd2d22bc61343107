//! How faithfully a quantized model reproduces its f32 model: the
//! fraction of decisions whose action equals the f32 model's, on the
//! observations of the f32 model's deployment episodes, and both models'
//! deployment results on the same fresh starts ([`fidelity`]).

use rand::SeedableRng;
use svrl_core::control::{NoClock, replay};
use svrl_core::world::{NavConfig, NavWorld};
use svrl_core::{Model, Policy, SvrlRng};

use super::quantize::QuantizeError;
use crate::evaluate::protocol::{EvalReport, greedy_eval};

/// Fresh starts of the deployment comparison of `trainer quantize` (SPEC §6).
pub const FIDELITY_EPISODES: u32 = 1000;
/// Offset of the fidelity comparison's seed from the model's seed (SPEC §6).
pub const FIDELITY_SEED_OFFSET: u64 = 1_000_000;

/// How faithfully a quantized model reproduces its f32 model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fidelity {
    /// Observations compared (every step of the f32 model's episodes).
    pub observations: u64,
    /// Of those, where the quantized model's greedy action is the f32 model's.
    pub greedy_agreeing: u64,
    /// `greedy_agreeing / observations`.
    pub greedy_agreement: f64,
    /// Distinct observations among them (a greedy episode that loops
    /// repeats a few observations up to the trial cap).
    pub distinct_observations: u64,
    /// Distinct observations where the greedy actions agree.
    pub distinct_greedy_agreeing: u64,
    /// Where the set of actions with a positive value (what the paper's rule
    /// draws from) is the same.
    pub positive_set_agreeing: u64,
    /// `positive_set_agreeing / observations`.
    pub positive_set_agreement: f64,
    /// The f32 model deployed (greedy) on the fresh starts.
    pub f32_deployed: EvalReport,
    /// The quantized model deployed (greedy) on the same fresh starts.
    pub quantized_deployed: EvalReport,
}

/// Compares `quantized` with `f32_model` on `episodes` fresh starts drawn
/// from `SvrlRng::seed_from_u64(seed)` (SPEC §6: 1000 starts, seed
/// `1_000_000 + run seed`), both deployed with the greedy rule (no random
/// draws, so the two models' actions compare one for one).
pub fn fidelity(
    f32_bytes: &[u8],
    quantized_bytes: &[u8],
    nav: NavConfig,
    episodes: u32,
    seed: u64,
) -> Result<Fidelity, QuantizeError> {
    let f = Model::from_bytes(f32_bytes)?;
    let q = Model::from_bytes(quantized_bytes)?;
    let mut world = NavWorld::new(nav)?;
    let mut rng = SvrlRng::seed_from_u64(seed);
    let (mut n, mut greedy, mut positive) = (0u64, 0u64, 0u64);
    let mut seen = std::collections::HashMap::<[u32; 4], bool>::new();
    let mut success_steps = 0u64;
    let report = replay(
        &mut world,
        Some(&f),
        Policy::Greedy,
        &mut rng,
        &mut NoClock,
        episodes,
        nav.trial_cap,
        |_, rec, _| {
            if rec.outcome.goal {
                success_steps += u64::from(rec.step);
            }
            let Ok(dq) = q.decisions(&rec.observation) else {
                return;
            };
            n += 1;
            let (vf, vq) = (rec.decision.values.as_slice(), dq.as_slice());
            let same = svrl_core::policy::argmax(vq) == rec.decision.action;
            greedy += u64::from(same);
            seen.insert(rec.observation.map(f32::to_bits), same);
            positive += u64::from(vf.iter().zip(vq).all(|(a, b)| (*a > 0.0) == (*b > 0.0)));
        },
    )?;
    let ratio = |a: u64| if n == 0 { 0.0 } else { a as f64 / n as f64 };
    Ok(Fidelity {
        observations: n,
        greedy_agreeing: greedy,
        greedy_agreement: ratio(greedy),
        distinct_observations: seen.len() as u64,
        distinct_greedy_agreeing: seen.values().filter(|&&same| same).count() as u64,
        positive_set_agreeing: positive,
        positive_set_agreement: ratio(positive),
        // The navigation task's reward is −1 per step.
        f32_deployed: EvalReport::new(
            &report,
            success_steps,
            -(report.total_steps as f64) / f64::from(report.episodes.max(1)),
        ),
        quantized_deployed: greedy_eval(
            quantized_bytes,
            &crate::world::WorldSpec::Navigation(nav).into(),
            episodes,
            seed,
        )?,
    })
}

impl Fidelity {
    /// Two lines: action agreement, and both deployments.
    pub fn render(&self) -> String {
        let d = |r: &EvalReport| {
            format!(
                "{:.1} % success, {:.1} mean steps",
                100.0 * r.success_rate,
                r.mean_steps
            )
        };
        let distinct = if self.distinct_observations == 0 {
            0.0
        } else {
            self.distinct_greedy_agreeing as f64 / self.distinct_observations as f64
        };
        format!(
            "action agreement with the f32 model: {:.3} % greedy, {:.3} % positive sets ({} observations of {} f32 episodes); {:.3} % greedy over the {} distinct observations\n\
             deployed (greedy, {} fresh starts): f32 {}; i16 {}",
            100.0 * self.greedy_agreement,
            100.0 * self.positive_set_agreement,
            self.observations,
            self.f32_deployed.episodes,
            100.0 * distinct,
            self.distinct_observations,
            self.f32_deployed.episodes,
            d(&self.f32_deployed),
            d(&self.quantized_deployed)
        )
    }
}

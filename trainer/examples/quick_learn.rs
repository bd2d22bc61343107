//! Developer tool: one learning run with timing and a greedy evaluation.
//! `cargo run --release -p svrl-trainer --example quick_learn -- TRIALS SEED`
use rand::SeedableRng;

fn main() {
    let mut p = svrl_trainer::params::LearnParams::default();
    p.trials = std::env::args().nth(1).map_or(200, |s| s.parse().unwrap());
    p.seed = std::env::args().nth(2).map_or(1, |s| s.parse().unwrap());
    let p = p.validate().unwrap();
    let t0 = std::time::Instant::now();
    let out = svrl_trainer::learn::run(&p, |_| {}).unwrap();
    let last: Vec<u32> = out.records.iter().rev().take(50).map(|r| r.steps).collect();
    eprintln!(
        "wall {:.1}s last50 mean {:.1} data {} svs {:?}",
        t0.elapsed().as_secs_f64(),
        last.iter().sum::<u32>() as f64 / last.len() as f64,
        out.learner.data().len(),
        out.learner
            .gens()
            .iter()
            .map(|g| g.coefs.len())
            .collect::<Vec<_>>()
    );
    let Some(bytes) = out.model_bytes() else {
        return;
    };
    let model = svrl_core::Model::from_bytes(bytes).unwrap();
    for policy in [
        svrl_core::Policy::Greedy,
        svrl_core::Policy::Paper { epsilon: 0.3 },
    ] {
        let mut world = svrl_core::NavWorld::new(p.nav_config()).unwrap();
        let mut rng = svrl_core::SvrlRng::seed_from_u64(99);
        let r = svrl_core::control::replay(
            &mut world,
            Some(&model),
            policy,
            &mut rng,
            &mut svrl_core::control::NoClock,
            100,
            3000,
            |_, _, _| {},
        )
        .unwrap();
        eprintln!("{policy:?}: {r:?} mean {:.1}", r.total_steps as f64 / 100.0);
    }
}

//! Scratch timing run of the learning loop (developer tool).
fn main() {
    let mut p = svrl_trainer::params::LearnParams::default();
    p.trials = std::env::args().nth(1).map_or(200, |s| s.parse().unwrap());
    p.seed = std::env::args().nth(2).map_or(1, |s| s.parse().unwrap());
    let p = p.validate().unwrap();
    let t0 = std::time::Instant::now();
    let out = svrl_trainer::learn::run(&p, |r| {
        if r.trial % 10 == 0 || r.trial < 10 {
            eprintln!("{r:?}");
        }
    })
    .unwrap();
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
}

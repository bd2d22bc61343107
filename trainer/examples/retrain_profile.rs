//! Developer tool: times one retraining, by phase, on a transition log.
fn main() {
    let path = std::env::args().nth(1).expect("transitions.csv");
    let rows = svrl_trainer::data::read_csv(std::path::Path::new(&path), 4).unwrap();
    let p = svrl_trainer::params::LearnParams::default()
        .validate()
        .unwrap();
    let mut l = svrl_trainer::learn::Learner::new(p).unwrap();
    l.collect(rows);
    for _ in 0..2 {
        let r = l.retrain(0, 0).unwrap();
        println!("{r:?}");
    }
}

//! The `svm-q` mode as a user of the crate drives it: its LS-SVM
//! regression against scikit-learn's `Ridge` on a committed fixture
//! (`trainer/fixtures/lssvm/`, see the README there); the same seed giving
//! the same model bytes on 1 and 2 threads; `fit` on the mode's transition
//! log (written and read back) giving the learning run's model bytes; the
//! model recording the mode and its parameters.

use std::path::PathBuf;

use svrl_core::Model;
use svrl_core::world::NavWorld;
use svrl_trainer::learn::{LearnParams, ValidParams};
use svrl_trainer::svm_q::lssvm::LsSvm;
use svrl_trainer::svm_q::{self, QParams, log};

fn lssvm_fixture(name: &str) -> PathBuf {
    crate::util::fixture("lssvm").join(name)
}

fn table(name: &str) -> Vec<Vec<f64>> {
    std::fs::read_to_string(lssvm_fixture(name))
        .expect("fixture")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn points(name: &str) -> Vec<[f64; svrl_core::MAX_DIM]> {
    table(name)
        .into_iter()
        .map(|r| {
            let mut p = [0.0; svrl_core::MAX_DIM];
            p[..4].copy_from_slice(&r[..4]);
            p
        })
        .collect()
}

fn scale(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Coefficients and held-out predictions agree with scikit-learn's to 1e-6
/// of their scale; points and support vectors are added in two steps each,
/// as the learning loop grows them.
#[test]
fn lssvm_agrees_with_scikit_learn_ridge() {
    let p = table("params.txt");
    let (gamma, lambda) = (p[0][0], p[0][1]);
    let (x, c, test) = (
        points("points.txt"),
        points("centers.txt"),
        points("test.txt"),
    );
    let z = table("targets.txt");
    let coefs = table("coefs.txt");
    let preds = table("predictions.txt");
    let targets: Vec<Vec<f64>> = (0..z[0].len())
        .map(|k| z.iter().map(|r| r[k]).collect())
        .collect();
    let mut ls = LsSvm::new(4, gamma, lambda);
    ls.add_points(&x[..250]);
    ls.add_centers(&c[..20]);
    ls.add_points(&x[250..]);
    ls.add_centers(&c[20..]);
    let fits = ls.fit(&targets).expect("fit");
    for (k, f) in fits.iter().enumerate() {
        let want: Vec<f64> = coefs.iter().map(|r| r[k]).collect();
        let mut got = f.coefs.clone();
        got.push(f.bias);
        let s = scale(&want);
        let worst = got
            .iter()
            .zip(&want)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        println!("target {k}: coefficients max diff {worst:.1e} of scale {s:.2}");
        assert!(
            worst <= 1e-6 * s,
            "target {k}: coefficients off by {worst:e}"
        );
        let want: Vec<f64> = preds.iter().map(|r| r[k]).collect();
        let s = scale(&want);
        let worst = test.iter().zip(&want).fold(0.0f64, |m, (t, w)| {
            m.max((f.eval(ls.centers(), 4, gamma, t) - w).abs())
        });
        println!("target {k}: predictions max diff {worst:.1e} of scale {s:.2}");
        assert!(
            worst <= 1e-6 * s,
            "target {k}: predictions off by {worst:e}"
        );
    }
}

fn short_run(seed: u64) -> ValidParams {
    LearnParams {
        trials: 10,
        seed,
        ..LearnParams::default()
    }
    .validate()
    .expect("valid")
}

fn run_on(threads: usize, params: &ValidParams) -> svm_q::QRunOutput {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(|| svm_q::run(params, |_| ()))
        .expect("learning runs")
}

#[test]
fn same_seed_same_model_bytes_on_one_and_two_threads() {
    let p = short_run(3);
    let one = run_on(1, &p);
    let two = run_on(2, &p);
    let bytes = one.model_bytes().expect("a model after 10 trials");
    assert_eq!(Some(bytes), two.model_bytes());
    let steps = |o: &svm_q::QRunOutput| -> Vec<(u32, bool, usize, usize)> {
        o.records
            .iter()
            .map(|r| (r.steps, r.success, r.transitions, r.support_vectors))
            .collect()
    };
    assert_eq!(steps(&one), steps(&two));
    let other = run_on(2, &short_run(4));
    assert_ne!(
        other.model_bytes(),
        Some(bytes),
        "another seed, another model"
    );
}

#[test]
fn fit_on_the_written_log_gives_the_learning_runs_model_bytes() {
    let p = short_run(5);
    let out = run_on(2, &p);
    let mut csv = Vec::new();
    let task = out.learner.task().clone();
    log::write_csv(&mut csv, &task.observation_names, &out.learner.log_rows()).expect("write");
    let (_, rows) = log::parse_csv(&csv[..], "log.csv", NavWorld::N_ACTIONS).expect("read back");
    assert!(
        rows.iter().any(|r| r.part > 0),
        "the run learned within a trial"
    );
    let (refit, retrainings) = svm_q::fit(&p, task, &rows).expect("fit");
    assert!(retrainings > 0);
    assert_eq!(refit.model_bytes(), out.model_bytes());
}

#[test]
fn the_model_records_the_mode_and_its_parameters() {
    let p = short_run(3);
    let out = run_on(2, &p);
    let bytes = out.model_bytes().expect("model");
    let m = Model::from_bytes(bytes).expect("loads");
    let prov = m.provenance();
    assert_eq!(prov.method(), svm_q::METHOD_NAME);
    assert_eq!((prov.seed(), prov.trials()), (Some(3), Some(10)));
    let named: Vec<(String, f32)> = prov.params().map(|(n, v)| (n.to_string(), v)).collect();
    assert_eq!(named, QParams::default().named());
    // One shared support set: every action has the same support vectors,
    // within the budget.
    let svs = out.learner.support_vectors();
    assert!(svs.iter().all(|&n| n == svs[0] && n > 0), "{svs:?}");
    assert!(svs[0] <= QParams::default().max_support_vectors);
}

/// The budget counts rows of the shared basis, not rows × actions: a net
/// that would outgrow it stops at exactly the budget, for every action.
#[test]
fn the_support_vector_budget_counts_distinct_rows() {
    let mut p = LearnParams {
        trials: 10,
        seed: 3,
        ..LearnParams::default()
    };
    p.svm_q.max_support_vectors = 12;
    let out = run_on(2, &p.validate().expect("valid"));
    let m = Model::from_bytes(out.model_bytes().expect("model")).expect("loads");
    assert_eq!(m.n_actions(), 4);
    assert_eq!(m.distinct_support_vectors(), 12);
    assert_eq!(m.total_support_vectors(), 4 * 12);
}

//! `cargo bench -p svrl-trainer --bench update`: one learning update (a full
//! retraining: every value stage and the four `g_k`, SPEC §2) against the
//! same sequence of SVM trainings done one at a time from scratch by
//! LIBSVM's `svm-train`, measured side by side in one run.
//!
//! * **Ours, in learning**: the update as `trainer learn` performs it after
//!   the fixture's last trial. The learner holds the data of the trials
//!   before (the first `--previous` transitions, retrained once, not timed),
//!   whose solutions warm-start the update; the timed part is collecting
//!   the last trial's transitions and the retraining: growing the kernel
//!   caches by the new points, every value stage and the four `g_k`. The
//!   result is checked the same in every repetition.
//! * **Ours, from scratch**: `Learner::new` + `collect` + one cold
//!   retraining on the whole fixture `trainer/fixtures/update/transitions.csv`:
//!   also builds every kernel cache.
//! * Both in a rayon pool of 1 and of 2 threads (what
//!   `RAYON_NUM_THREADS=1`/`2` would give the global pool).
//! * **LIBSVM**: `retrain_logged` lists every fit our update in learning
//!   performs (action, stage, points of `D_k`, labels). Each becomes a LIBSVM data
//!   file (written before timing starts); the baseline is the sum of the wall
//!   times of `svm-train -s 0 -t 2 -c 10 -g <gamma> -e 0.001 -h 1` (and
//!   `-h 0`) over them, with gamma 1/(2·0.3²) for value fits and 1/(2·0.5²)
//!   for generalization fits, run by the benches' runner
//!   (`support::run_libsvm`). Single-class fits are
//!   left out of the LIBSVM sum (no SVM is trained; `svm-train` only warns),
//!   which can only favour LIBSVM.
//! * **Same model**: LIBSVM's four generalization models against our `g_k`
//!   (f64, and the deployed f32 model through `svrl_core::Model`): sign
//!   agreement on a grid of poses over the arena × 8 headings, SV counts.
//!
//! Repetitions are interleaved (ours 1 thread, ours 2 threads, `-h 1`,
//! `-h 0`, then again) and the best of each is reported: on a shared
//! machine the minimum is the least disturbed by other load.
//!
//! Arguments after `--`: `--reps N`, `--transitions FILE`, `--previous N`, `--libsvm BIN`,
//! `--grid N` (grid points per axis), `--threads 1,2`, `--keep DIR` (also
//! write the LIBSVM data files there).

mod support;

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;
use svrl_core::Model;
use svrl_core::world::{NavConfig, NavWorld, Pose};
use svrl_trainer::learn::transition_csv::read_csv;
use svrl_trainer::learn::{LearnParams, ValidParams};
use svrl_trainer::paper::fit_log::FitProblem;
use svrl_trainer::paper::{Chain, Learner, Retrain};
use svrl_trainer::svm::Points;
use svrl_trainer::svm::libsvm_format::{format_data, read_model};
use svrl_trainer::task::TaskInfo;
use svrl_trainer::task::Transition;
const N_ACTIONS: usize = 4;
const DIM: usize = 4;

use support::{best, loadavg, run_libsvm};

#[derive(Parser)]
struct Cli {
    /// Repetitions (best of).
    #[arg(long, default_value_t = 3)]
    reps: usize,
    /// The transition set (SPEC §5 CSV).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/update/transitions.csv"))]
    transitions: PathBuf,
    /// Transitions collected before the update's trial (the fixture: 3039
    /// after trial 74, 3052 after trial 75; see its README).
    #[arg(long, default_value_t = 3039)]
    previous: usize,
    /// The LIBSVM `svm-train` binary.
    #[arg(long, default_value = "svm-train")]
    libsvm: PathBuf,
    /// Grid points per axis over the arena for the model agreement.
    #[arg(long, default_value_t = 81)]
    grid: usize,
    /// Rayon thread counts to time our update with.
    #[arg(long, value_delimiter = ',', default_values_t = [1usize, 2])]
    threads: Vec<usize>,
    /// Also write the LIBSVM data files of the fits here (kept).
    #[arg(long)]
    keep: Option<PathBuf>,
    /// Ignored: cargo passes `--bench` to bench binaries.
    #[arg(long, hide = true)]
    bench: bool,
}

type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// The update from scratch: a fresh learner, collection, retraining.
fn update(params: &ValidParams, ts: &[Transition]) -> Result<(Learner, Retrain), BoxError> {
    let mut learner = Learner::new(params.clone(), TaskInfo::navigation())?;
    learner.collect(ts.iter().copied());
    let r = learner.retrain(params.seed, 75, Chain::Leave)?;
    Ok((learner, r))
}

/// The learner as it stands before the update's trial: `before` collected
/// and retrained, its solutions the warm start of the next retraining (not
/// timed).
fn prepared(params: &ValidParams, before: &[Transition]) -> Result<Learner, BoxError> {
    let mut learner = Learner::new(params.clone(), TaskInfo::navigation())?;
    learner.collect(before.iter().copied());
    learner.retrain(params.seed, 74, Chain::Extend)?;
    Ok(learner)
}

/// The update in learning: the last trial's transitions into a copy of the
/// prepared learner, then the retraining.
fn update_in_learning(
    params: &ValidParams,
    mut learner: Learner,
    last: &[Transition],
) -> Result<(Learner, Retrain), BoxError> {
    let r = learner
        .learn_from_success(params.seed, 75, last.iter().copied())?
        .ok_or("the last trial collects nothing")?;
    Ok((learner, r))
}

/// How our side of the update is timed.
#[derive(Clone, Copy, PartialEq)]
enum Mode {
    InLearning,
    FromScratch,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::InLearning => "in learning",
            Mode::FromScratch => "from scratch",
        }
    }
}

/// CPU seconds of this process: the sum over its threads of
/// `/proc/self/task/*/schedstat` (nanoseconds on the CPU; Linux).
fn cpu_self() -> f64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    let ns: u64 = dir
        .filter_map(|e| std::fs::read_to_string(e.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum();
    ns as f64 * 1e-9
}

/// CPU seconds of this process's waited-for children (`cutime + cstime` of
/// `/proc/self/stat`, in clock ticks of 1/100 s).
fn cpu_children() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the `(comm)`: state is field 3, cutime 16, cstime 17.
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|v| v.parse().ok())
        .collect();
    match (f.get(12), f.get(13)) {
        (Some(u), Some(c)) => (u + c) / 100.0,
        _ => f64::NAN,
    }
}

/// One fit as a LIBSVM job.
struct Job {
    file: PathBuf,
    gamma: f64,
    /// Generalization fit of this action (its model file is kept).
    gen_action: Option<usize>,
    n: usize,
}

/// Sum over the jobs of `svm-train`'s wall time; summed nSV (value fits)
/// and objective.
fn run_all(
    bin: &Path,
    jobs: &[Job],
    dir: &Path,
    shrinking: bool,
) -> Result<(f64, usize, f64), String> {
    let (mut t, mut nsv, mut obj) = (0.0, 0, 0.0);
    let scratch = dir.join("scratch.model");
    for j in jobs {
        let model = match j.gen_action {
            Some(k) => dir.join(format!("gen{k}-h{}.model", u8::from(shrinking))),
            None => scratch.clone(),
        };
        let r = run_libsvm(bin, &j.file, &model, shrinking, j.gamma)?;
        t += r.secs;
        obj += r.objective;
        if j.gen_action.is_none() {
            nsv += r.n_sv;
        }
    }
    Ok((t, nsv, obj))
}

fn main() -> Result<(), BoxError> {
    let cli = Cli::parse();
    let reps = cli.reps.max(1);
    let params = LearnParams::default().validate()?;
    let ts = read_csv(&cli.transitions, N_ACTIONS)?;
    println!("load average at start: {}", loadavg());
    println!(
        "transitions: {} ({}); best of {reps} interleaved repetitions",
        ts.len(),
        cli.transitions.display()
    );

    // The fits of one update, as LIBSVM files (not timed).
    let (gv, gg) = (
        ValidParams::gamma(params.sigma_value),
        ValidParams::gamma(params.sigma_gen),
    );
    let previous = cli.previous.min(ts.len());
    let (before, last) = ts.split_at(previous);
    let mut learner = prepared(&params, before)?;
    let added = learner.collect(last.iter().copied());
    if added + previous != ts.len() || learner.data().len() != ts.len() {
        println!(
            "note: the collection rule kept {} of {} transitions",
            learner.data().len(),
            ts.len()
        );
    }
    let mut log: Vec<FitProblem> = Vec::new();
    let retrain = learner.retrain_logged(params.seed, 75, Chain::Extend, Some(&mut log))?;
    let (scratch, _) = update(&params, &ts)?;
    let dir = tempfile::tempdir()?;
    let data = learner.data();
    let mut jobs = Vec::new();
    let mut single_class = 0;
    for (i, p) in log.iter().enumerate() {
        if p.labels.iter().all(|&y| y == p.labels[0]) {
            single_class += 1;
            continue;
        }
        let ids = data.of_action(p.action);
        let flat: Vec<f64> = p
            .points
            .iter()
            .flat_map(|&c| {
                data.transitions()[ids[c]]
                    .s
                    .iter()
                    .map(|&v| f64::from(v))
                    .collect::<Vec<_>>()
            })
            .collect();
        let pts = Points::new(DIM, flat)?;
        let labels: Vec<f64> = p.labels.iter().map(|&y| f64::from(y)).collect();
        let file = dir.path().join(format!(
            "fit{i:03}-a{}-{}.libsvm",
            p.action,
            p.stage.map_or("gen".to_owned(), |j| format!("s{j}"))
        ));
        let text = format_data(&pts, &labels);
        if let Some(keep) = &cli.keep {
            std::fs::create_dir_all(keep)?;
            std::fs::write(keep.join(file.file_name().ok_or("file name")?), &text)?;
        }
        std::fs::write(&file, text)?;
        jobs.push(Job {
            file,
            gamma: if p.stage.is_some() { gv } else { gg },
            gen_action: p.stage.is_none().then_some(p.action),
            n: p.points.len(),
        });
    }
    let n_value = jobs.iter().filter(|j| j.gen_action.is_none()).count();
    println!(
        "ours in learning: {} SMO iterations in value estimation (warm-started from the previous trial's retraining), support vectors of g_k {:?}",
        retrain.value_iterations, retrain.support_vectors
    );
    println!(
        "one update = {} value stages, {} fits: {} value + {} generalization SVM trainings ({} training points in all), {single_class} single-class fits (no SVM; not run by LIBSVM)",
        retrain.stages,
        log.len(),
        n_value,
        jobs.len() - n_value,
        jobs.iter().map(|j| j.n).sum::<usize>(),
    );

    // Timing, interleaved.
    println!(
        "in learning: {previous} transitions held before the update, {} added by its trial",
        last.len()
    );
    let pools = cli
        .threads
        .iter()
        .map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build())
        .collect::<Result<Vec<_>, _>>()?;
    let modes = [Mode::InLearning, Mode::FromScratch];
    let cases: Vec<(Mode, usize)> = modes
        .iter()
        .flat_map(|&m| (0..pools.len()).map(move |i| (m, i)))
        .collect();
    let mut ours: Vec<Vec<f64>> = vec![Vec::new(); cases.len()];
    let mut ours_cpu: Vec<Vec<f64>> = vec![Vec::new(); cases.len()];
    let (mut h1_cpu, mut h0_cpu) = (Vec::new(), Vec::new());
    let mut breakdown: Vec<Option<Retrain>> = vec![None; cases.len()];
    let (mut h1, mut h0) = (Vec::new(), Vec::new());
    let (mut lib_nsv, mut lib_obj) = (0, 0.0);
    let mut libsvm_ok = true;
    for rep in 0..reps {
        for (c, &(mode, i)) in cases.iter().enumerate() {
            let pool = &pools[i];
            // A fresh learner each time (not a clone, which would lose the
            // spare capacity that growth in learning relies on).
            let start = match mode {
                Mode::InLearning => Some(pool.install(|| prepared(&params, before))?),
                Mode::FromScratch => None,
            };
            let (t, cpu) = (Instant::now(), cpu_self());
            let (l, r) = pool.install(|| match start {
                Some(start) => update_in_learning(&params, start, last),
                None => update(&params, &ts),
            })?;
            let s = t.elapsed().as_secs_f64();
            ours_cpu[c].push(cpu_self() - cpu);
            let reference = match mode {
                Mode::InLearning => &learner,
                Mode::FromScratch => &scratch,
            };
            assert_eq!(
                l.gens(),
                reference.gens(),
                "the update is a function of the data and its warm start"
            );
            if ours[c].iter().all(|&b| s < b) {
                breakdown[c] = Some(r);
            }
            ours[c].push(s);
        }
        if libsvm_ok {
            for (shrinking, acc, acc_cpu) in
                [(true, &mut h1, &mut h1_cpu), (false, &mut h0, &mut h0_cpu)]
            {
                let c = cpu_children();
                match run_all(&cli.libsvm, &jobs, dir.path(), shrinking) {
                    Ok((t, n, o)) => {
                        acc.push(t);
                        acc_cpu.push(cpu_children() - c);
                        if shrinking {
                            (lib_nsv, lib_obj) = (n, o);
                        }
                    }
                    Err(e) => {
                        println!("skipping the LIBSVM side: {e}");
                        libsvm_ok = false;
                        break;
                    }
                }
            }
        }
        println!("rep {}: load average {}", rep + 1, loadavg());
    }

    println!();
    println!("## One learning update: ours vs LIBSVM (wall seconds, best of {reps})");
    println!();
    println!(
        "| ours | threads | ours (s) | of which kernels / value / gen (ms) | svm-train -h 1 (s) | speed-up vs -h 1 | svm-train -h 0 (s) | speed-up vs -h 0 |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let lib = |v: &[f64]| (!v.is_empty()).then(|| best(v));
    let cell = |l: Option<f64>, o: f64| match l {
        Some(l) => (format!("{l:.3}"), format!("{:.1}x", l / o)),
        None => ("n/a".to_owned(), "n/a".to_owned()),
    };
    for ((&(mode, i), o), r) in cases.iter().zip(&ours).zip(&breakdown) {
        let (m, t) = (mode.name(), cli.threads[i]);
        let o = best(o);
        let bd = r.as_ref().map_or("-".to_owned(), |r| {
            format!("{:.0} / {:.0} / {:.0}", r.kernel_ms, r.value_ms, r.gen_ms)
        });
        let (a, ar) = cell(lib(&h1), o);
        let (b, br) = cell(lib(&h0), o);
        println!("| {m} | {t} | {o:.3} | {bd} | {a} | {ar} | {b} | {br} |");
    }
    println!();
    println!(
        "CPU seconds (best of {reps}; ours: all threads of this process, LIBSVM: the svm-train children), less sensitive to other load than wall time:"
    );
    println!();
    println!(
        "| ours | threads | ours CPU (s) | svm-train -h 1 CPU (s) | ratio | svm-train -h 0 CPU (s) | ratio |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (&(mode, i), o) in cases.iter().zip(&ours_cpu) {
        let (m, t) = (mode.name(), cli.threads[i]);
        let o = best(o);
        let (a, ar) = cell(lib(&h1_cpu), o);
        let (b, br) = cell(lib(&h0_cpu), o);
        println!("| {m} | {t} | {o:.3} | {a} | {ar} | {b} | {br} |");
    }
    if libsvm_ok {
        println!();
        println!(
            "LIBSVM -h 1 over the value fits: nSV sum {lib_nsv}; objective sum over all fits {lib_obj:.4}"
        );
    }

    // Same model: LIBSVM's generalization models vs our g_k.
    if !libsvm_ok {
        return Ok(());
    }
    let world = NavWorld::new(NavConfig::default())?;
    let cfg = world.config();
    let bytes = learner.model_bytes().ok_or("no model")?;
    let model = Model::from_bytes(bytes)?;
    let g = cli.grid.max(2);
    let mut obs = Vec::new();
    for ix in 0..g {
        for iy in 0..g {
            let f = |i: usize| {
                cfg.arena_min + (cfg.arena_max - cfg.arena_min) * i as f32 / (g - 1) as f32
            };
            let (x, y) = (f(ix), f(iy));
            let [ox, oy] = cfg.obstacle;
            let free = (x - ox).hypot(y - oy) > cfg.obstacle_radius;
            for h in 0..8 {
                let heading = core::f32::consts::PI - h as f32 * core::f32::consts::FRAC_PI_4;
                obs.push((world.observe_pose(Pose { x, y, heading }), free));
            }
        }
    }
    let n_free = obs.iter().filter(|o| o.1).count();
    println!();
    println!(
        "## Same model: LIBSVM (-h 1 / -h 0) generalization fits vs our g_k, sign agreement on {g}×{g} poses × 8 headings = {} observations ({n_free} outside the obstacle)",
        obs.len()
    );
    println!();
    println!(
        "| action | nSV ours | nSV LIBSVM -h 1 | nSV LIBSVM -h 0 | agree f64 g_k vs -h 1 | agree f32 model vs -h 1 | same, outside obstacle | agree f64 vs -h 0 | max abs(g_k − LIBSVM) / max abs(LIBSVM) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let (mut tot, mut tot_agree, mut tot_agree32) = (0usize, 0usize, 0usize);
    let mut worst = 1.0f64;
    for (k, ours) in learner.gens().iter().enumerate() {
        let p1 = dir.path().join(format!("gen{k}-h1.model"));
        let p0 = dir.path().join(format!("gen{k}-h0.model"));
        if !p1.exists() {
            println!(
                "| {k} | {} | (single class or no data: constant {}) | | | | | | |",
                ours.n_sv(),
                ours.bias
            );
            continue;
        }
        let (l1, l0) = (read_model(&p1)?, read_model(&p0)?);
        let (mut a64, mut a32, mut a0, mut afree) = (0usize, 0usize, 0usize, 0usize);
        let (mut dmax, mut lmax) = (0.0f64, 0.0f64);
        for (x, free) in &obs {
            let xd = x.map(f64::from);
            let (o, lv, lv0) = (ours.decision(&xd), l1.decision(&xd), l0.decision(&xd));
            let o32 = model.decisions(x)?.as_slice()[k];
            a64 += usize::from((o > 0.0) == (lv > 0.0));
            a32 += usize::from((o32 > 0.0) == (lv > 0.0));
            a0 += usize::from((o > 0.0) == (lv0 > 0.0));
            afree += usize::from(*free && (o32 > 0.0) == (lv > 0.0));
            dmax = dmax.max((o - lv).abs());
            lmax = lmax.max(lv.abs());
        }
        let n = obs.len();
        let pct = |a: usize| 100.0 * a as f64 / n as f64;
        worst = worst.min(a32 as f64 / n as f64).min(a64 as f64 / n as f64);
        (tot, tot_agree, tot_agree32) = (tot + n, tot_agree + a64, tot_agree32 + a32);
        println!(
            "| {k} | {} | {} | {} | {:.2} % | {:.2} % | {:.2} % | {:.2} % | {:.1e} |",
            ours.n_sv(),
            l1.n_sv(),
            l0.n_sv(),
            pct(a64),
            pct(a32),
            100.0 * afree as f64 / n_free.max(1) as f64,
            pct(a0),
            dmax / lmax.max(f64::MIN_POSITIVE)
        );
    }
    if tot > 0 {
        println!(
            "| all | {} | | | {:.2} % | {:.2} % | | | |",
            learner.support_vectors().iter().sum::<usize>(),
            100.0 * tot_agree as f64 / tot as f64,
            100.0 * tot_agree32 as f64 / tot as f64
        );
        println!();
        println!(
            "worst action agreement {:.2} % (target ≥ 99.5 %): {}",
            100.0 * worst,
            if worst >= 0.995 { "met" } else { "NOT met" }
        );
    }
    println!("load average at end: {}", loadavg());
    Ok(())
}

//! `cargo bench -p svrl-trainer --bench smo`: the SMO solver against
//! LIBSVM's `svm-train` on the same files, in one run. Arguments after
//! `--`, e.g. `-- --sizes 500,2000 --reps 1` (see `-- --help`).
//!
//! Data: observations `(d1, θ1, d2, θ2)` of the navigation task
//! (`NavWorld::observe_pose` of a robot at a uniform position and heading in
//! the arena), labelled by nested "near the goal" regions like the
//! value-estimation stages. Two measurements:
//!
//! * **sizes**: one training per size. Ours is timed in memory and from file
//!   to model (parse, train, write: what `svm-train` does); LIBSVM is the
//!   wall time of the `svm-train` process, with shrinking (`-h 1`, its
//!   default) and without (`-h 0`). Best of `reps` interleaved runs (the
//!   least disturbed by other load on a shared machine), for both sides.
//!   "From file" writes the model with a plain write as `svm-train` does
//!   (`trainer svm-train`'s atomic write adds an fsync).
//! * **reuse**: the same points with `reuse_sets` nested label sets. Ours
//!   builds one `KernelMatrix` and solves every label set on it (cold, and
//!   warm-started from the previous set's alphas); LIBSVM runs `svm-train`
//!   once per label set.
//!
//! If `svm-train` cannot be run, the LIBSVM columns say so and the bench
//! still times our side.

mod support;

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;
use svrl_core::world::{NavConfig, NavWorld, Pose};
use svrl_trainer::svm::libsvm_format::{format_data, format_model, read_training_data};
use svrl_trainer::svm::{DEFAULT_GAMMA, KernelMatrix, Points, SvmParams, solve, train};

use support::{best, loadavg, run_libsvm};

/// The bench's arguments.
#[derive(Parser)]
struct Cli {
    /// Training-set sizes to time.
    #[arg(long, value_delimiter = ',', default_values_t = [500usize, 2000, 5000])]
    sizes: Vec<usize>,
    /// Repetitions per measurement (the best is reported).
    #[arg(long, default_value_t = 3)]
    reps: usize,
    /// Points in the reuse case (0 skips it).
    #[arg(long, default_value_t = 2000)]
    reuse_n: usize,
    /// Label sets in the reuse case.
    #[arg(long, default_value_t = 30)]
    reuse_sets: usize,
    /// The LIBSVM `svm-train` binary.
    #[arg(long, default_value = "svm-train")]
    libsvm: PathBuf,
    /// Seed of the data generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Ignored: cargo passes `--bench` to bench binaries.
    #[arg(long, hide = true)]
    bench: bool,
}

/// The observations of `n` random robot poses in the arena.
fn task_like_points(n: usize, seed: u64) -> Result<Points, Box<dyn std::error::Error>> {
    let world = NavWorld::new(NavConfig::default())?;
    let c = world.config();
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut data = Vec::with_capacity(4 * n);
    for _ in 0..n {
        let pose = Pose {
            x: rng.random_range(c.arena_min..c.arena_max),
            y: rng.random_range(c.arena_min..c.arena_max),
            heading: rng.random_range(-core::f32::consts::PI..core::f32::consts::PI),
        };
        data.extend(world.observe_pose(pose).map(f64::from));
    }
    Ok(Points::new(4, data)?)
}

/// Nested labels: stage `k` is positive iff `d1 · (1 + 0.3 |θ1| / π) <
/// 0.3 + 0.1 k`, so each stage's positives contain the previous stage's.
fn stage_labels(points: &Points, k: usize) -> Vec<i8> {
    let r = 0.3 + 0.1 * k as f64;
    points
        .rows()
        .map(|p| {
            if p[0] * (1.0 + 0.3 * p[1].abs() / std::f64::consts::PI) < r {
                1
            } else {
                -1
            }
        })
        .collect()
}

/// One row of the report.
#[derive(Debug, Clone)]
struct BenchRow {
    /// What was timed.
    case: String,
    /// Training-set size.
    n: usize,
    /// Ours, in memory (seconds).
    ours_mem: f64,
    /// Ours, file to model file (seconds).
    ours_file: f64,
    /// `svm-train -h 1` (seconds), if it ran.
    libsvm_h1: Option<f64>,
    /// `svm-train -h 0` (seconds), if it ran.
    libsvm_h0: Option<f64>,
    /// Our objective (sum over label sets in the reuse case).
    obj_ours: f64,
    /// LIBSVM's objective, same sum.
    obj_libsvm: Option<f64>,
    /// Our SV count (sum in the reuse case).
    nsv_ours: usize,
    /// LIBSVM's SV count.
    nsv_libsvm: Option<usize>,
}

/// The LIBSVM side: runs `svm-train` until it fails once, then reports it
/// unavailable (with a message) and is skipped from then on.
struct Libsvm<'a> {
    bin: &'a Path,
    available: bool,
}

impl Libsvm<'_> {
    /// One `svm-train` run per file: total seconds, summed obj and nSV.
    fn run(
        &mut self,
        files: &[PathBuf],
        model: &Path,
        shrinking: bool,
    ) -> Option<(f64, f64, usize)> {
        if !self.available {
            return None;
        }
        let (mut total, mut obj, mut nsv) = (0.0, 0.0, 0);
        for f in files {
            match run_libsvm(self.bin, f, model, shrinking, DEFAULT_GAMMA) {
                Ok(r) => {
                    total += r.secs;
                    obj += r.objective;
                    nsv += r.n_sv;
                }
                Err(e) => {
                    println!("skipping the LIBSVM side: {e}");
                    self.available = false;
                    return None;
                }
            }
        }
        Some((total, obj, nsv))
    }
}

/// Best-of-repetitions times of one row, plus the last run's obj and nSV.
#[derive(Default)]
struct Times {
    t: Vec<f64>,
    obj: f64,
    nsv: usize,
}

impl Times {
    fn push(&mut self, r: Option<(f64, f64, usize)>) {
        if let Some((t, o, n)) = r {
            self.t.push(t);
            (self.obj, self.nsv) = (o, n);
        }
    }
    fn best(&self) -> Option<f64> {
        (!self.t.is_empty()).then(|| best(&self.t))
    }
}

/// Runs the benchmark and prints the table. Repetitions are interleaved
/// (ours, `svm-train -h 1`, `svm-train -h 0`, ours, ...) so that both
/// sides see the same background load.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Cli::parse();
    let dir = tempfile::tempdir()?;
    let params = SvmParams::default();
    println!("load average at start: {}", loadavg());
    println!(
        "threads: {} (rayon); C = {}, gamma = {}, eps = {}; best of {} interleaved repetitions",
        rayon::current_num_threads(),
        params.c,
        params.gamma,
        params.eps,
        args.reps.max(1)
    );
    let reps = args.reps.max(1);
    let mut libsvm = Libsvm {
        bin: &args.libsvm,
        available: true,
    };
    let mut rows = Vec::new();
    let model_path = dir.path().join("model");

    for (s, &n) in args.sizes.iter().enumerate() {
        let pts = task_like_points(n, args.seed + s as u64)?;
        let labels = stage_labels(&pts, 8);
        let file = dir.path().join(format!("size{n}.libsvm"));
        let lab: Vec<f64> = labels.iter().map(|&l| f64::from(l)).collect();
        std::fs::write(&file, format_data(&pts, &lab))?;
        let files = std::slice::from_ref(&file);
        let (mut mem, mut fil) = (Vec::new(), Vec::new());
        let (mut build, mut solve_t) = (Vec::new(), Vec::new());
        let (mut h1, mut h0) = (Times::default(), Times::default());
        let mut model = None;
        let mut iterations = 0;
        for _ in 0..reps {
            let t = Instant::now();
            let m = train(&pts, &labels, &params)?;
            mem.push(t.elapsed().as_secs_f64());
            // What svm-train does: parse, train, write the model (a plain
            // write, no fsync, as LIBSVM; the CLI's atomic write also syncs).
            let t = Instant::now();
            let (p, l) = read_training_data(&file)?;
            let m2 = train(&p, &l, &params)?;
            std::fs::write(&model_path, format_model(&m2.model))?;
            fil.push(t.elapsed().as_secs_f64());
            model = Some(m);
            // Breakdown on the precomputed path.
            let t = Instant::now();
            let k = KernelMatrix::rbf(&pts, params.gamma)?;
            build.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            iterations = solve(&k, &labels, &params, None)?.iterations;
            solve_t.push(t.elapsed().as_secs_f64());
            drop(k);
            h1.push(libsvm.run(files, &model_path, true));
            h0.push(libsvm.run(files, &model_path, false));
        }
        let Some(model) = model else {
            return Err("no repetition ran".into());
        };
        let sv = best(&solve_t);
        println!(
            "n = {n}: precomputed path: kernel matrix {:.1} ms + solve {:.1} ms ({iterations} iterations, {:.2} us/iteration); train() uses the {} path",
            best(&build) * 1e3,
            sv * 1e3,
            sv * 1e6 / iterations.max(1) as f64,
            if n <= 2048 || n * n * 8 <= (params.cache_mb * 1048576.0) as usize {
                "precomputed"
            } else {
                "cached on-the-fly"
            }
        );
        rows.push(BenchRow {
            case: "single".into(),
            n,
            ours_mem: best(&mem),
            ours_file: best(&fil),
            libsvm_h1: h1.best(),
            libsvm_h0: h0.best(),
            obj_ours: model.solution.objective,
            obj_libsvm: h1.best().map(|_| h1.obj),
            nsv_ours: model.model.n_sv(),
            nsv_libsvm: h1.best().map(|_| h1.nsv),
        });
    }

    if args.reuse_n > 0 && args.reuse_sets > 0 {
        let n = args.reuse_n;
        let pts = task_like_points(n, args.seed + 1000)?;
        let sets: Vec<Vec<i8>> = (0..args.reuse_sets)
            .map(|k| stage_labels(&pts, k))
            .collect();
        let mut files = Vec::new();
        for (k, l) in sets.iter().enumerate() {
            let f = dir.path().join(format!("reuse{k}.libsvm"));
            let lab: Vec<f64> = l.iter().map(|&v| f64::from(v)).collect();
            std::fs::write(&f, format_data(&pts, &lab))?;
            files.push(f);
        }
        let mut ours = [Times::default(), Times::default()];
        let (mut h1, mut h0) = (Times::default(), Times::default());
        for _ in 0..reps {
            for (warm, acc) in ours.iter_mut().enumerate() {
                let t = Instant::now();
                let k = KernelMatrix::rbf(&pts, params.gamma)?;
                let (mut o, mut s) = (0.0, 0);
                let mut prev: Option<Vec<f64>> = None;
                for l in &sets {
                    let seed = if warm == 1 { prev.as_deref() } else { None };
                    let sol = solve(&k, l, &params, seed)?;
                    o += sol.objective;
                    s += sol.n_sv;
                    prev = Some(sol.alpha);
                }
                acc.push(Some((t.elapsed().as_secs_f64(), o, s)));
            }
            h1.push(libsvm.run(&files, &model_path, true));
            h0.push(libsvm.run(&files, &model_path, false));
        }
        for (warm, acc) in ours.iter().enumerate() {
            rows.push(BenchRow {
                case: format!(
                    "reuse x{}{}",
                    args.reuse_sets,
                    if warm == 1 { " warm" } else { "" }
                ),
                n,
                ours_mem: acc.best().unwrap_or(f64::NAN),
                ours_file: f64::NAN,
                libsvm_h1: h1.best(),
                libsvm_h0: h0.best(),
                obj_ours: acc.obj,
                obj_libsvm: h1.best().map(|_| h1.obj),
                nsv_ours: acc.nsv,
                nsv_libsvm: h1.best().map(|_| h1.nsv),
            });
        }
    }
    print_table(&rows);
    println!("load average at end: {}", loadavg());
    Ok(())
}

fn print_table(rows: &[BenchRow]) {
    let ms = |v: f64| {
        if v.is_nan() {
            "-".to_owned()
        } else {
            format!("{:.1}", v * 1e3)
        }
    };
    let opt = |v: Option<f64>| v.map_or("n/a".to_owned(), ms);
    let ratio = |l: Option<f64>, ours: f64| match l {
        Some(l) => format!("{:.2}x", l / ours),
        None => "n/a".to_owned(),
    };
    println!(
        "| case | n | ours mem (ms) | ours file (ms) | svm-train -h1 (ms) | speed-up vs -h1 | svm-train -h0 (ms) | speed-up vs -h0 | obj ours | obj LIBSVM | nSV ours | nSV LIBSVM |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        // File-to-file when we have it, else in memory (the reuse case).
        let ours = if r.ours_file.is_nan() {
            r.ours_mem
        } else {
            r.ours_file
        };
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.4} | {} | {} | {} |",
            r.case,
            r.n,
            ms(r.ours_mem),
            ms(r.ours_file),
            opt(r.libsvm_h1),
            ratio(r.libsvm_h1, ours),
            opt(r.libsvm_h0),
            ratio(r.libsvm_h0, ours),
            r.obj_ours,
            r.obj_libsvm.map_or("n/a".to_owned(), |v| format!("{v:.4}")),
            r.nsv_ours,
            r.nsv_libsvm.map_or("n/a".to_owned(), |v| v.to_string()),
        );
    }
}

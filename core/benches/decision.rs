//! `cargo bench -p svrl-core --bench decision`: support-vector evaluations
//! per second of the f32 decision kernel (`Model::decisions`, i.e.
//! `kernel::decision`) on the host, against a plain f64 reference loop
//! (`Σ coef·exp(−γ‖x − sv‖²) + b` with f64 `exp`) in the same run.
//!
//! Models: dimension 4, gamma 2, random support vectors with distances in
//! [0, 4] and angles in (−π, π], coefficients in [−10, 10]; 4 actions × 250
//! support vectors, and 1 action × 1000. Single-threaded (one core). Each
//! measurement is the best of `--reps` interleaved timings of `--ms`
//! milliseconds each (the least disturbed on a shared machine).
//!
//! Then the shared-basis layout against the per-action file of the same
//! model (4 actions sharing 250 support vectors), timed interleaved in the
//! same run: (support vector × action) evaluations per second and the ratio.
//!
//! Also prints the model file's bytes per support vector (from the sizes of
//! two files that differ only in their number of support vectors) and the
//! largest difference between the f32 kernel and the f64 reference.
//!
//! Arguments after `--`: `--reps N` (default 7), `--ms N` (default 300),
//! `--queries N` (default 1024).

use std::hint::black_box;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;
use svrl_core::Model;
use svrl_core::model::{ActionSpec, Layout, ModelSpec};

const DIM: usize = 4;
const GAMMA: f32 = 2.0;

fn arg(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn observation(rng: &mut Pcg32) -> [f32; DIM] {
    let pi = core::f32::consts::PI;
    // (−π, π]: π − u·2π with u in [0, 1).
    let mut angle = || pi - rng.random_range(0.0f32..1.0) * 2.0 * pi;
    let (t1, t2) = (angle(), angle());
    [
        rng.random_range(0.0f32..=4.0),
        t1,
        rng.random_range(0.0f32..=4.0),
        t2,
    ]
}

fn action(rng: &mut Pcg32, n_sv: usize) -> ActionSpec {
    let mut support_vectors = Vec::with_capacity(n_sv * DIM);
    let mut coefs = Vec::with_capacity(n_sv);
    for _ in 0..n_sv {
        support_vectors.extend_from_slice(&observation(rng));
        coefs.push(rng.random_range(-10.0f32..=10.0));
    }
    ActionSpec {
        gamma: GAMMA,
        bias: rng.random_range(-1.0f32..=1.0),
        support_vectors,
        coefs,
    }
}

fn model_bytes(rng: &mut Pcg32, actions: usize, per_action: usize) -> Vec<u8> {
    let spec = ModelSpec::new(DIM, (0..actions).map(|_| action(rng, per_action)).collect());
    spec.to_bytes().expect("a valid model")
}

/// One action in f64: support vectors, coefficients, gamma, bias.
type RefAction = (Vec<[f64; DIM]>, Vec<f64>, f64, f64);

/// The model in f64, for the reference loop.
struct Reference {
    actions: Vec<RefAction>,
}

impl Reference {
    fn new(model: &Model<'_>) -> Self {
        let actions = model
            .actions()
            .iter()
            .map(|a| {
                let v: Vec<f64> = a.sv_values().map(f64::from).collect();
                let svs = v
                    .chunks_exact(DIM)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect();
                let coefs = a.coefs().map(f64::from).collect();
                (svs, coefs, f64::from(a.gamma()), f64::from(a.bias()))
            })
            .collect();
        Reference { actions }
    }

    /// Plain f64 loop: Σ coef·exp(−γ‖x − sv‖²) + b per action.
    #[inline(never)]
    fn decisions(&self, x: &[f64; DIM], out: &mut [f64]) {
        for (o, (svs, coefs, gamma, bias)) in out.iter_mut().zip(&self.actions) {
            let mut s = 0.0;
            for (sv, c) in svs.iter().zip(coefs) {
                let d: f64 = sv.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
                s += c * (-gamma * d).exp();
            }
            *o = s + bias;
        }
    }
}

/// CPU time of this thread in seconds (Linux `/proc/thread-self/schedstat`,
/// nanoseconds on the CPU), or `None` where that is unavailable.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// Runs `f` over all queries repeatedly for about `ms` of CPU time (or wall
/// time where CPU time is unavailable); (wall, CPU) seconds per pass.
fn time_passes(ms: u64, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let budget = Duration::from_millis(ms).as_secs_f64();
    let (t, c0) = (Instant::now(), thread_cpu());
    let spent = || match (c0, thread_cpu()) {
        (Some(a), Some(b)) => b - a,
        _ => t.elapsed().as_secs_f64(),
    };
    let mut passes = 0u32;
    let mut sink = 0.0;
    while passes == 0 || spent() < budget {
        sink += f();
        passes += 1;
    }
    black_box(sink);
    let p = f64::from(passes);
    (t.elapsed().as_secs_f64() / p, spent() / p)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .trim()
        .to_owned()
}

/// The shared-basis file of a 4-action, 250-SV model against its
/// per-action file, timed interleaved: (SV × action) evaluations per second
/// of CPU time, and the ratio.
fn shared_basis(rng: &mut Pcg32, queries: &[[f32; DIM]], reps: u64, ms: u64) {
    let first = action(rng, 250);
    let actions: Vec<ActionSpec> = (0..4)
        .map(|_| ActionSpec {
            bias: rng.random_range(-1.0f32..=1.0),
            coefs: (0..250)
                .map(|_| rng.random_range(-10.0f32..=10.0))
                .collect(),
            ..first.clone()
        })
        .collect();
    let spec = ModelSpec::new(DIM, actions);
    let files = [
        ("per action", spec.to_bytes().expect("a valid model")),
        (
            "shared basis",
            spec.with_layout(Layout::SharedBasis)
                .to_bytes()
                .expect("a valid model"),
        ),
    ];
    let models: Vec<Model<'_>> = files
        .iter()
        .map(|(_, b)| Model::from_bytes(b).expect("loads"))
        .collect();
    for q in queries {
        let a = models[0].decisions(q).expect("valid observation");
        let b = models[1].decisions(q).expect("valid observation");
        assert_eq!(a, b, "the layouts decide differently at {q:?}");
    }
    let mut times = vec![Vec::new(); models.len()];
    for _ in 0..reps {
        for (m, t) in models.iter().zip(&mut times) {
            t.push(time_passes(ms, || {
                let mut s = 0.0f32;
                for q in queries {
                    let d = m.decisions(black_box(q)).expect("valid observation");
                    s += d.as_slice().iter().sum::<f32>();
                }
                f64::from(s)
            }));
        }
    }
    let best: Vec<f64> = times
        .iter()
        .map(|v| v.iter().map(|&(_, c)| c).fold(f64::INFINITY, f64::min))
        .collect();
    let evals = (queries.len() * 250 * 4) as f64;
    println!(
        "shared basis against per action: 4 actions sharing 250 support vectors, the same decisions bit for bit"
    );
    println!();
    println!(
        "| layout | file bytes | (SV x action) evals/s | ns per decision | throughput / per action |"
    );
    println!("|---|---|---|---|---|");
    for ((name, bytes), t) in files.iter().zip(&best) {
        println!(
            "| {name} | {} | {:.1} M | {:.0} | {:.2}x |",
            bytes.len(),
            evals / t / 1e6,
            t / queries.len() as f64 * 1e9,
            best[0] / t
        );
    }
}

fn main() {
    let reps = arg("--reps", 7).max(1);
    let ms = arg("--ms", 300);
    let n_q = arg("--queries", 1024).max(1) as usize;
    let mut rng = Pcg32::seed_from_u64(7);
    let cases = [
        ("4 actions x 250 SVs", model_bytes(&mut rng, 4, 250)),
        ("1 action x 1000 SVs", model_bytes(&mut rng, 1, 1000)),
    ];
    let queries: Vec<[f32; DIM]> = (0..n_q).map(|_| observation(&mut rng)).collect();
    let queries64: Vec<[f64; DIM]> = queries.iter().map(|q| q.map(f64::from)).collect();
    println!("load average at start: {}", loadavg());
    println!(
        "{n_q} queries, best of {reps} interleaved timings of {ms} ms; single thread; target {}",
        std::env::consts::ARCH
    );

    // Bytes per support vector: two files that differ only in n_sv.
    let small = model_bytes(&mut rng, 1, 500).len();
    let large = model_bytes(&mut rng, 1, 1000).len();
    println!(
        "model file: {} bytes for 1000 SVs (4 x 250), {} bytes for 1 x 1000; ({large} - {small}) / 500 = {} bytes per support vector",
        cases[0].1.len(),
        cases[1].1.len(),
        (large - small) as f64 / 500.0
    );

    println!();
    println!(
        "SV evaluations per second of CPU time of the benchmark thread (= per core); the wall-clock rate is lower by the share of the core other processes took"
    );
    println!();
    println!(
        "| model | kernel: SV evals/s | f64 reference: SV evals/s | kernel / reference | ns per SV (kernel) | ns per SV (reference) | wall-clock rate kernel / reference | max abs(f32 − f64) / max abs(f64) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, bytes) in &cases {
        let model = Model::from_bytes(bytes).expect("loads");
        let reference = Reference::new(&model);
        let n_sv = model.total_support_vectors();
        let n_act = model.n_actions();
        // Accuracy check (also warms up).
        let (mut dmax, mut vmax) = (0.0f64, 0.0f64);
        let mut r = vec![0.0; n_act];
        for (q, q64) in queries.iter().zip(&queries64) {
            let d = model.decisions(q).expect("valid observation");
            reference.decisions(q64, &mut r);
            for (a, b) in d.as_slice().iter().zip(&r) {
                dmax = dmax.max((f64::from(*a) - b).abs());
                vmax = vmax.max(b.abs());
            }
        }
        let (mut tk, mut tr) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            tk.push(time_passes(ms, || {
                let mut s = 0.0f32;
                for q in &queries {
                    let d = model.decisions(black_box(q)).expect("valid observation");
                    s += d.as_slice().iter().sum::<f32>();
                }
                f64::from(s)
            }));
            tr.push(time_passes(ms, || {
                let mut s = 0.0;
                let mut out = [0.0f64; 4];
                for q in &queries64 {
                    reference.decisions(black_box(q), &mut out[..n_act]);
                    s += out[..n_act].iter().sum::<f64>();
                }
                s
            }));
        }
        let best = |v: &[(f64, f64)], cpu: bool| {
            v.iter()
                .map(|&(w, c)| if cpu { c } else { w })
                .fold(f64::INFINITY, f64::min)
        };
        let evals = (n_q * n_sv) as f64;
        let (k, rf) = (evals / best(&tk, true), evals / best(&tr, true));
        let (kw, rw) = (evals / best(&tk, false), evals / best(&tr, false));
        println!(
            "| {name} | {:.1} M | {:.1} M | {:.2}x | {:.2} | {:.2} | {:.1} M / {:.1} M | {:.1e} |",
            k / 1e6,
            rf / 1e6,
            k / rf,
            1e9 / k,
            1e9 / rf,
            kw / 1e6,
            rw / 1e6,
            dmax / vmax
        );
    }
    println!();
    println!("target: >= 200 M SV evaluations per second per core");
    println!();
    shared_basis(&mut rng, &queries, reps, ms);
    println!("load average at end: {}", loadavg());
}

//! The model file format and the decision function it carries:
//!
//! * `ModelSpec::to_bytes` → `Model::from_bytes` is lossless (decision values
//!   bit-equal to evaluating the spec, `to_spec()` gives the spec back bit for
//!   bit) and the writer's bytes equal an independent hand encoding of the
//!   documented layout;
//! * golden bytes pin the exact wire format of a small hand-built model in
//!   version 2, and a version-1 file of pinned bytes still loads;
//! * a support vector costs exactly `4·(dim + 1)` bytes, and the file size
//!   follows the documented layout exactly;
//! * decision values follow the documented summation order bit for bit and
//!   agree with an f64 reference within 1e-5 of their scale;
//! * a constant (one-class) action gives exactly its bias;
//! * the writer refuses what the reader would refuse.

mod common;

use common::*;
use svrl_core::kernel::{self, LANES};
use svrl_core::model::{ActionSpec, Encoding, HEADER_LEN, ModelSpec, ProvenanceSpec};
use svrl_core::rng::{below, uniform_f32};
use svrl_core::{MAX_ACTIONS, MAX_DIM, Model, ModelError, TrainParams};

/// The decision value of one action of a spec, through the crate's kernel on
/// bytes made from the spec (not from the file).
fn spec_decision(a: &ActionSpec, x: &[f32]) -> f32 {
    kernel::decision(
        &le_bytes(&a.support_vectors),
        &le_bytes(&a.coefs),
        a.gamma,
        a.bias,
        x,
    )
}

/// A plain scalar implementation of the documented summation order:
/// squared distance accumulated left to right, SV `i` into lane `i mod 8`,
/// lanes combined `((l0+l1)+(l2+l3))+((l4+l5)+(l6+l7))`, then `+ b`.
fn documented_order(a: &ActionSpec, x: &[f32]) -> f32 {
    let dim = x.len();
    let mut lanes = [0.0f32; LANES];
    for (i, (row, &c)) in a
        .support_vectors
        .chunks_exact(dim)
        .zip(&a.coefs)
        .enumerate()
    {
        let mut d2 = 0.0f32;
        for (xj, sj) in x.iter().zip(row) {
            let d = xj - sj;
            d2 += d * d;
        }
        lanes[i % LANES] += c * kernel::exp_neg(-(a.gamma * d2));
    }
    let [l0, l1, l2, l3, l4, l5, l6, l7] = lanes;
    (((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7))) + a.bias
}

/// Σ coef·exp(−γ‖x − sv‖²) + b in f64 with `f64::exp`.
fn reference_f64(a: &ActionSpec, x: &[f32]) -> f64 {
    let dim = x.len();
    let mut sum = 0.0f64;
    for (row, &c) in a.support_vectors.chunks_exact(dim).zip(&a.coefs) {
        let d2: f64 = x
            .iter()
            .zip(row)
            .map(|(&xj, &sj)| {
                let d = f64::from(xj) - f64::from(sj);
                d * d
            })
            .sum();
        sum += f64::from(c) * (-f64::from(a.gamma) * d2).exp();
    }
    sum + f64::from(a.bias)
}

fn scale(a: &ActionSpec) -> f64 {
    a.coefs.iter().map(|c| f64::from(c.abs())).sum::<f64>() + f64::from(a.bias.abs())
}

fn assert_spec_bits_eq(a: &ModelSpec, b: &ModelSpec) {
    assert_eq!(a, b);
    let bits = |s: &ModelSpec| -> Vec<u32> {
        s.actions
            .iter()
            .flat_map(|a| {
                [a.gamma, a.bias]
                    .into_iter()
                    .chain(a.support_vectors.iter().copied())
                    .chain(a.coefs.iter().copied())
            })
            .map(f32::to_bits)
            .collect()
    };
    assert_eq!(bits(a), bits(b));
}

#[test]
fn round_trip_is_lossless_and_decisions_bit_equal() {
    let mut r = rng(11);
    for case in 0..60u64 {
        let dim = [4, 4, 1, 2, 3, 7, 16][case as usize % 7];
        let n_actions = 1 + below(&mut r, MAX_ACTIONS as u32) as usize;
        let spec = random_spec(&mut r, dim, n_actions, |r, _| below(r, 40) as usize);
        let bytes = spec.to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        assert_eq!(model.dim(), dim);
        assert_eq!(model.n_actions(), n_actions);
        assert_eq!(ProvenanceSpec::from(model.provenance()), spec.provenance);
        assert_eq!(model.version(), 2);
        assert_eq!(model.encoding(), Encoding::F32);
        assert_eq!(
            model.total_support_vectors(),
            spec.actions.iter().map(|a| a.coefs.len()).sum::<usize>()
        );
        assert_spec_bits_eq(&model.to_spec(), &spec);
        // Writing the read-back spec again gives the same bytes.
        assert_eq!(model.to_spec().to_bytes().unwrap(), bytes);
        for _ in 0..20 {
            let x = random_obs(&mut r, dim);
            let d = model.decisions(&x).unwrap();
            assert_eq!(d.as_slice().len(), n_actions);
            for (k, a) in spec.actions.iter().enumerate() {
                let want = spec_decision(a, &x);
                assert_eq!(d.as_slice()[k].to_bits(), want.to_bits(), "case {case}");
                assert_eq!(
                    want.to_bits(),
                    documented_order(a, &x).to_bits(),
                    "case {case}: summation order"
                );
                assert_eq!(model.decision(k, &x).unwrap(), Some(d.as_slice()[k]));
                let svm = model.action(k).unwrap();
                assert_eq!(svm.n_sv(), a.coefs.len());
                assert_eq!(svm.gamma().to_bits(), a.gamma.to_bits());
                assert_eq!(svm.bias().to_bits(), a.bias.to_bits());
                let bits =
                    |v: &mut dyn Iterator<Item = f32>| v.map(f32::to_bits).collect::<Vec<_>>();
                assert_eq!(
                    bits(&mut svm.sv_values()),
                    bits(&mut a.support_vectors.iter().copied())
                );
                assert_eq!(bits(&mut svm.coefs()), bits(&mut a.coefs.iter().copied()));
            }
            assert_eq!(model.decision(n_actions, &x).unwrap(), None);
        }
    }
}

#[test]
fn round_trip_keeps_signed_zero_and_extreme_finite_values() {
    let params = TrainParams {
        seed: u64::MAX,
        l: u32::MAX,
        ..TrainParams::default()
    };
    let spec = ModelSpec::new(
        2,
        vec![ActionSpec {
            gamma: f32::MIN_POSITIVE,
            bias: -0.0,
            support_vectors: vec![-0.0, f32::MAX, f32::MIN, 1.0e-45],
            coefs: vec![-0.0, 1.0e-45],
        }],
    )
    .with_provenance(ProvenanceSpec::paper(&params));
    let bytes = spec.to_bytes().unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    assert_spec_bits_eq(&model.to_spec(), &spec);
}

#[test]
fn writer_bytes_equal_independent_hand_encoding() {
    let mut r = rng(12);
    for _ in 0..50 {
        let dim = 1 + below(&mut r, MAX_DIM as u32) as usize;
        let n_actions = 1 + below(&mut r, MAX_ACTIONS as u32) as usize;
        // Up to 300 SVs, so that 1-, 2- and 3-byte varints all occur.
        let spec = random_spec(&mut r, dim, n_actions, |r, _| below(r, 300) as usize);
        assert_eq!(spec.to_bytes().unwrap(), wrap(&encode_spec(&spec)));
    }
}

/// The two actions of the golden models, in 2-D: action 0 with 2 SVs,
/// action 1 with 1 SV.
fn golden_actions() -> Vec<ActionSpec> {
    vec![
        ActionSpec {
            gamma: 0.5,
            bias: -0.25,
            support_vectors: vec![1.0, -1.0, 0.5, 2.0],
            coefs: vec![1.5, -2.0],
        },
        ActionSpec {
            gamma: 2.0,
            bias: 0.125,
            support_vectors: vec![0.0, 0.25],
            coefs: vec![0.75],
        },
    ]
}

/// The version-2 golden model: world, names, a one-parameter provenance
/// with an unknown trial count.
fn golden_spec() -> ModelSpec {
    let mut spec = ModelSpec::new(2, golden_actions()).with_provenance(ProvenanceSpec {
        method: "paper".into(),
        params: vec![("c".into(), 10.0)],
        seed: Some(42),
        trials: None,
        transitions: Some(1234),
    });
    spec.world = "grid".into();
    spec.observation_names = vec!["x".into(), "y".into()];
    spec.action_names = vec!["go".into(), "stay".into()];
    spec
}

/// The exact bytes of [`golden_spec`], derived by hand from the documented
/// layout (CRC-32 computed with zlib). Any format change breaks this test.
#[rustfmt::skip]
const GOLDEN: [u8; 112] = [
    // header: magic, version 2, flags 0, payload length 96, CRC-32
    b'S', b'V', b'R', b'L', 0x02, 0x00, 0x00, 0x00, 0x60, 0x00, 0x00, 0x00,
    0xc9, 0x06, 0x2b, 0x88,
    // dim 2, 2 actions, encoding 0 (f32)
    0x02, 0x02, 0x00,
    // world "grid"
    0x04, b'g', b'r', b'i', b'd',
    // 2 observation names "x", "y"; 2 action names "go", "stay"
    0x02, 0x01, b'x', 0x01, b'y',
    0x02, 0x02, b'g', b'o', 0x04, b's', b't', b'a', b'y',
    // method "paper", 1 parameter: "c" = 10.0
    0x05, b'p', b'a', b'p', b'e', b'r', 0x01, 0x01, b'c', 0x00, 0x00, 0x20, 0x41,
    // seed Some(42), trials None, transitions Some(1234)
    0x01, 0x2a, 0x00, 0x01, 0xd2, 0x09,
    // action 0: gamma 0.5, bias -0.25, n_sv 2
    0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x80, 0xbe, 0x02,
    // action 1: gamma 2.0, bias 0.125, n_sv 1
    0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0x3e, 0x01,
    // padding to file offset 76 (a multiple of 4)
    0x00,
    // action 0 rows (lane 0, lane 1): (1.0, -1.0; 1.5), (0.5, 2.0; -2.0)
    0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x80, 0xbf, 0x00, 0x00, 0xc0, 0x3f,
    0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0xc0,
    // action 1 row: (0.0, 0.25; 0.75)
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3e, 0x00, 0x00, 0x40, 0x3f,
];

/// A version-1 file of the same two actions, as version 1 wrote it
/// (pinned bytes: it must keep loading).
#[rustfmt::skip]
const GOLDEN_V1: [u8; 104] = [
    // header: magic, version 1, flags 0, payload length 88, CRC-32
    b'S', b'V', b'R', b'L', 0x01, 0x00, 0x00, 0x00, 0x58, 0x00, 0x00, 0x00,
    0xa2, 0xf2, 0xc2, 0x6e,
    // dim = 2
    0x02,
    // params: sigma_value 0.5, sigma_gen 1.0, c 10.0, epsilon 0.25, d_th 0.125
    0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x20, 0x41,
    0x00, 0x00, 0x80, 0x3e, 0x00, 0x00, 0x00, 0x3e,
    // l 300, m 30, seed 42, trials 200, transitions 1234 (varints)
    0xac, 0x02, 0x1e, 0x2a, 0xc8, 0x01, 0xd2, 0x09,
    // 2 actions
    0x02,
    // action 0: gamma 0.5, bias -0.25, n_sv 2
    0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x80, 0xbe, 0x02,
    // sv: 16 bytes: 1.0, -1.0, 0.5, 2.0
    0x10, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x80, 0xbf, 0x00, 0x00, 0x00, 0x3f,
    0x00, 0x00, 0x00, 0x40,
    // coef: 8 bytes: 1.5, -2.0
    0x08, 0x00, 0x00, 0xc0, 0x3f, 0x00, 0x00, 0x00, 0xc0,
    // action 1: gamma 2.0, bias 0.125, n_sv 1
    0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0x3e, 0x01,
    // sv: 8 bytes: 0.0, 0.25
    0x08, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3e,
    // coef: 4 bytes: 0.75
    0x04, 0x00, 0x00, 0x40, 0x3f,
];

/// The golden decision values at (0.5, -0.5), from the formula in f64.
fn check_golden_decisions(model: &Model<'_>) {
    let d = model.decisions(&[0.5f32, -0.5]).unwrap();
    let want0 = 1.5 * (-0.5f64 * 0.5).exp() - 2.0 * (-0.5f64 * 6.25).exp() - 0.25;
    let want1 = 0.75 * (-2.0f64 * 0.8125).exp() + 0.125;
    assert!((f64::from(d.as_slice()[0]) - want0).abs() < 1e-6, "{d:?}");
    assert!((f64::from(d.as_slice()[1]) - want1).abs() < 1e-6, "{d:?}");
}

#[test]
fn golden_bytes_are_pinned() {
    let spec = golden_spec();
    let bytes = spec.to_bytes().unwrap();
    assert_eq!(bytes, GOLDEN);
    let model = Model::from_bytes(&GOLDEN).unwrap();
    assert_eq!(model.to_spec(), spec);
    assert_eq!(model.world(), "grid");
    assert_eq!(
        model.observation_names().iter().collect::<Vec<_>>(),
        ["x", "y"]
    );
    assert_eq!(model.action_names().get(1), Some("stay"));
    assert_eq!(model.observation_names().position("y"), Some(1));
    let p = model.provenance();
    assert_eq!(p.method(), "paper");
    assert_eq!(p.params().collect::<Vec<_>>(), [("c", 10.0)]);
    assert_eq!(p.param("c"), Some(10.0));
    assert_eq!(
        (p.seed(), p.trials(), p.transitions()),
        (Some(42), None, Some(1234))
    );
    check_golden_decisions(&model);
}

#[test]
fn version_1_still_loads_as_a_navigation_f32_model() {
    let model = Model::from_bytes(&GOLDEN_V1).unwrap();
    assert_eq!(model.version(), 1);
    assert_eq!(model.encoding(), Encoding::F32);
    assert_eq!(model.world(), "navigation");
    assert!(model.observation_names().is_empty() && model.action_names().is_empty());
    let p = model.provenance();
    assert_eq!(p.method(), "paper");
    assert_eq!(
        p.params().collect::<Vec<_>>(),
        [
            ("sigma_value", 0.5),
            ("sigma_gen", 1.0),
            ("c", 10.0),
            ("epsilon", 0.25),
            ("d_th", 0.125),
            ("l", 300.0),
            ("m", 30.0)
        ]
    );
    assert_eq!(
        (p.seed(), p.trials(), p.transitions()),
        (Some(42), Some(200), Some(1234))
    );
    assert_eq!(model.to_spec().actions, golden_actions());
    check_golden_decisions(&model);
    // Rewritten in version 2: the same decisions, bit for bit.
    let v2 = model.to_spec().to_bytes().unwrap();
    let m2 = Model::from_bytes(&v2).unwrap();
    let mut r = rng(3);
    for _ in 0..200 {
        let x = random_obs(&mut r, 2);
        assert_eq!(model.decisions(&x), m2.decisions(&x));
    }
}

#[test]
fn the_committed_version_1_model_loads() {
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/v1-svm-seed1.bin"
    ))
    .unwrap();
    assert_eq!(
        &bytes[4..6],
        &[1, 0],
        "tests/data/v1-svm-seed1.bin is a version-1 file"
    );
    let model = Model::from_bytes(&bytes).unwrap();
    assert_eq!(
        (model.dim(), model.n_actions(), model.world()),
        (4, 4, "navigation")
    );
    assert!(model.total_support_vectors() > 0);
}

/// Size of a version-2 f32 model file by the documented layout.
fn layout_size(spec: &ModelSpec) -> usize {
    let s = |t: &str| varint_len(t.len() as u64) + t.len();
    let names = |v: &[String]| varint_len(v.len() as u64) + v.iter().map(|n| s(n)).sum::<usize>();
    let p = &spec.provenance;
    let opt = |v: Option<u64>| v.map_or(1, |v| 1 + varint_len(v));
    let mut head = 3
        + s(&spec.world)
        + names(&spec.observation_names)
        + names(&spec.action_names)
        + s(&p.method)
        + varint_len(p.params.len() as u64)
        + p.params.iter().map(|(n, _)| s(n) + 4).sum::<usize>()
        + opt(p.seed)
        + opt(p.trials.map(u64::from))
        + opt(p.transitions.map(u64::from));
    for a in &spec.actions {
        head += 8 + varint_len(a.coefs.len() as u64);
    }
    let head = (HEADER_LEN + head).div_ceil(4) * 4;
    head + spec
        .actions
        .iter()
        .map(|a| 4 * (spec.dim + 1) * a.coefs.len())
        .sum::<usize>()
}

fn model_with_svs(dim: usize, n: usize, seed: u64) -> ModelSpec {
    let mut r = rng(seed);
    ModelSpec::new(dim, vec![random_action(&mut r, dim, n)])
}

#[test]
fn a_support_vector_costs_four_times_dim_plus_one_bytes() {
    let mut compared = 0;
    for n in [0usize, 1, 2, 3, 10, 100, 1000, 2000] {
        for (dim, per_sv) in [(4usize, 20usize), (2, 12), (16, 68), (1, 8)] {
            // Only the width of n_sv's varint (and with it the padding
            // before the data) may differ between n and n + 1; compare where
            // it does not.
            let widths = |n: usize| [n].map(|v| varint_len(v as u64));
            if widths(n) != widths(n + 1) {
                continue;
            }
            let a = model_with_svs(dim, n, 1).to_bytes().unwrap().len();
            let b = model_with_svs(dim, n + 1, 2).to_bytes().unwrap().len();
            assert_eq!(b - a, per_sv, "dim {dim}, n {n}");
            compared += 1;
        }
    }
    assert!(compared >= 28, "{compared}");
    // The navigation task: 20 bytes per support vector.
    let a = model_with_svs(4, 2, 1).to_bytes().unwrap().len();
    let b = model_with_svs(4, 3, 1).to_bytes().unwrap().len();
    assert_eq!(b - a, 20);
}

#[test]
fn file_size_follows_the_documented_layout() {
    for n in (0..=1100)
        .step_by(7)
        .chain([127, 128, 1023, 1024, 1025, 4096])
    {
        let spec = model_with_svs(4, n, n as u64);
        let len = spec.to_bytes().unwrap().len();
        assert_eq!(len, layout_size(&spec), "n {n}");
    }
    let spec = nav_spec(5, 200);
    assert_eq!(spec.to_bytes().unwrap().len(), layout_size(&spec));
}

fn check_against_f64(spec: &ModelSpec, r: &mut svrl_core::SvrlRng, n_obs: usize) -> f64 {
    let bytes = spec.to_bytes().unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let mut worst = 0.0f64;
    for j in 0..n_obs {
        let mut x = random_obs(r, spec.dim);
        if j % 4 == 0 {
            // Right on (and next to) a support vector: the kernel near 1.
            let a = &spec.actions[0];
            let n = a.coefs.len();
            if n > 0 {
                let i = below(r, n as u32) as usize;
                for (xj, sj) in x.iter_mut().zip(&a.support_vectors[i * spec.dim..]) {
                    *xj = sj + uniform_f32(r, -0.05, 0.05);
                }
            }
        }
        let d = model.decisions(&x).unwrap();
        for (k, a) in spec.actions.iter().enumerate() {
            let got = f64::from(d.as_slice()[k]);
            let want = reference_f64(a, &x);
            let rel = (got - want).abs() / scale(a);
            assert!(
                rel <= 1e-5,
                "dim {}, n_sv {}, action {k}: got {got}, want {want}, rel {rel:e}",
                spec.dim,
                a.coefs.len()
            );
            worst = worst.max(rel);
        }
    }
    worst
}

#[test]
fn decisions_match_f64_reference_dim4() {
    let mut r = rng(13);
    let mut worst = 0.0f64;
    for _ in 0..25 {
        let spec = random_spec(&mut r, 4, 4, |r, _| 1 + below(r, 2000) as usize);
        worst = worst.max(check_against_f64(&spec, &mut r, 40));
    }
    // The bound is not vacuous: some error is seen, far below it.
    assert!(worst > 0.0 && worst < 1e-5, "{worst:e}");
}

#[test]
fn decisions_match_f64_reference_other_dims() {
    let mut r = rng(14);
    for dim in [1usize, 2, 3, 5, 8, 16] {
        for _ in 0..4 {
            let spec = random_spec(&mut r, dim, 2, |r, _| 1 + below(r, 500) as usize);
            check_against_f64(&spec, &mut r, 20);
        }
    }
}

#[test]
fn constant_action_gives_exactly_its_bias() {
    let biases = [1.0f32, -1.0, 0.375, -123.5, 1.0e-30, 7.0, -7.0, 0.5];
    for dim in [1usize, 4, 16] {
        let spec = constant_spec(dim, &biases);
        let bytes = spec.to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        assert_eq!(model.total_support_vectors(), 0);
        let mut r = rng(15);
        for _ in 0..200 {
            let x = random_obs(&mut r, dim);
            let d = model.decisions(&x).unwrap();
            let bits: Vec<u32> = d.as_slice().iter().map(|v| v.to_bits()).collect();
            let want: Vec<u32> = biases.iter().map(|v| v.to_bits()).collect();
            assert_eq!(bits, want);
        }
    }
    // Mixed: constant actions beside kernel actions.
    let mut spec = nav_spec(16, 30);
    spec.actions[1] = constant_spec(4, &[-1.0]).actions[0].clone();
    spec.actions[3] = constant_spec(4, &[1.0]).actions[0].clone();
    let bytes = spec.to_bytes().unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let d = model.decisions(&[0.1, 0.2, 0.3, 0.4]).unwrap();
    assert_eq!(d.as_slice()[1], -1.0);
    assert_eq!(d.as_slice()[3], 1.0);
}

#[test]
fn writer_refuses_what_the_reader_refuses() {
    let ok = nav_spec(17, 5);
    let with = |f: &dyn Fn(&mut ModelSpec)| {
        let mut s = ok.clone();
        f(&mut s);
        s.to_bytes()
    };
    assert_eq!(
        with(&|s| s.actions.clear()),
        Err(ModelError::BadActionCount { count: 0 })
    );
    assert_eq!(
        with(&|s| {
            let a = s.actions[0].clone();
            s.actions = vec![a; MAX_ACTIONS + 1];
        }),
        Err(ModelError::BadActionCount {
            count: MAX_ACTIONS + 1
        })
    );
    assert!(
        with(&|s| {
            let a = s.actions[0].clone();
            s.actions = vec![a; MAX_ACTIONS];
        })
        .is_ok()
    );
    for dim in [0usize, MAX_DIM + 1, 255, 256, 1000] {
        assert_eq!(
            with(&|s| s.dim = dim),
            Err(ModelError::BadDimension { dim }),
            "dim {dim}"
        );
    }
    let mut s = constant_spec(MAX_DIM, &[1.0]);
    assert!(s.to_bytes().is_ok());
    s.dim = 1;
    assert!(s.to_bytes().is_ok());

    let n0 = ok.actions[0].coefs.len();
    assert_eq!(
        with(&|s| {
            s.actions[0].support_vectors.push(0.0);
        }),
        Err(ModelError::SupportVectorLength {
            action: 0,
            bytes: 16 * n0 + 4,
            expected: 16 * n0
        })
    );
    assert_eq!(
        with(&|s| s.actions[2].gamma = 0.0),
        Err(ModelError::BadGamma { action: 2 })
    );
    assert_eq!(
        with(&|s| s.actions[2].gamma = -1.0),
        Err(ModelError::BadGamma { action: 2 })
    );
    assert_eq!(
        with(&|s| s.actions[1].bias = f32::NAN),
        Err(ModelError::NonFinite { action: Some(1) })
    );
    assert_eq!(
        with(&|s| s.actions[3].gamma = f32::INFINITY),
        Err(ModelError::NonFinite { action: Some(3) })
    );
    assert_eq!(
        with(&|s| s.provenance.params[2].1 = f32::NEG_INFINITY),
        Err(ModelError::NonFinite { action: None })
    );
}

#[test]
fn loads_zero_copy_at_any_alignment() {
    let bytes = nav_spec(18, 30).to_bytes().unwrap();
    let reference = Model::from_bytes(&bytes).unwrap();
    let x = [0.3f32, -0.4, 0.9, 1.1];
    let want = reference.decisions(&x).unwrap();
    for offset in 0..8 {
        let mut buf = vec![0xaau8; offset];
        buf.extend_from_slice(&bytes);
        let file = &buf[offset..];
        let m = Model::from_bytes(file).unwrap();
        assert_eq!(m.decisions(&x).unwrap(), want, "offset {offset}");
        // The support vectors are borrowed from the input, not copied.
        let a = m.actions().iter().find(|a| a.n_sv() > 0).unwrap();
        let sv = a.data_bytes().as_ptr_range();
        let input = file.as_ptr_range();
        assert!(input.start <= sv.start && sv.end <= input.end);
    }
}

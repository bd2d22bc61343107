//! The shared-basis layout (format version 3): the writer's bytes pinned,
//! the decisions bit for bit those of the per-action file of the same model
//! (f32 and int16, aligned and unaligned, every action count), the owned
//! form round trip, and the loader's checks on damaged files.

mod common;

use common::{mutate_payload, random_obs, rng, version_of, wrap_with};
use svrl_core::kernel::{self, LANES, lane_major_position};
use svrl_core::model::QuantizedObservation;
use svrl_core::model::{
    ActionSpec, HEADER_LEN, Layout, MAGIC, ModelSpec, PER_ACTION_VERSION, QuantizedActionSpec,
    QuantizedSpec, SHARED_BASIS_VERSION,
};
use svrl_core::rng::uniform_f32;
use svrl_core::{MAX_ACTIONS, Model, ModelError, SvrlRng};

/// A model whose `n_actions` actions share `n` random support vectors of
/// dimension `dim` and γ, each with its own coefficients and bias (some
/// coefficients exactly 0, as a regression may give).
fn shared_spec(seed: u64, dim: usize, n_actions: usize, n: usize, spread: f32) -> ModelSpec {
    let mut r = rng(seed);
    let gamma = uniform_f32(&mut r, 0.5, 5.0);
    let sv: Vec<f32> = (0..n * dim)
        .map(|_| uniform_f32(&mut r, -spread, spread))
        .collect();
    let actions = (0..n_actions)
        .map(|_| ActionSpec {
            gamma,
            bias: uniform_f32(&mut r, -1.0, 1.0),
            support_vectors: sv.clone(),
            coefs: (0..n)
                .map(|i| {
                    if i % 11 == 3 {
                        0.0
                    } else {
                        uniform_f32(&mut r, -10.0, 10.0)
                    }
                })
                .collect(),
        })
        .collect();
    ModelSpec::new(dim, actions)
}

/// A quantized model with a shared support set (integers chosen directly).
fn shared_quantized(seed: u64, dim: usize, n_actions: usize, n: usize) -> ModelSpec {
    let mut r = rng(seed);
    let mut spec = shared_spec(seed, dim, n_actions, n, 2.0);
    let int = |r: &mut SvrlRng, lim: f32| uniform_f32(r, -lim, lim) as i16;
    let sv: Vec<i16> = (0..n * dim).map(|_| int(&mut r, 20_000.0)).collect();
    spec.quantized = Some(QuantizedSpec {
        gamma: 1.5,
        coef_frac: 12,
        offsets: (0..dim).map(|j| j as f32 * 0.25).collect(),
        scales: (0..dim).map(|j| 4096.0 + 100.0 * j as f32).collect(),
        exponents: (0..dim).map(|j| 22 + (j % 3) as u8).collect(),
        actions: (0..n_actions)
            .map(|k| QuantizedActionSpec {
                bias: (k as i64 - 2) * 123_456_789,
                support_vectors: sv.clone(),
                coefs: (0..n).map(|_| int(&mut r, 32_000.0)).collect(),
            })
            .collect(),
    });
    spec
}

/// The file bytes at an odd address (so the loader's byte-wise paths run).
fn misaligned(file: &[u8]) -> Vec<u8> {
    let mut v = vec![0u8; file.len() + 1];
    v[1..].copy_from_slice(file);
    v
}

#[test]
fn shared_decisions_equal_the_per_action_file_bit_for_bit() {
    let mut checked = 0;
    for (case, &(dim, n_actions, n, spread)) in [
        (4usize, 4usize, 249usize, 3.0f32),
        (4, 4, 0, 1.0),
        (4, 4, 7, 2.0),
        (4, 4, 333, 6.0),
        (4, 1, 21, 3.0),
        (4, 3, 64, 8.0),
        (4, 8, 19, 2.0),
        (3, 4, 40, 5.0),
        (16, 2, 17, 2.0),
        (1, 5, 30, 9.0),
    ]
    .iter()
    .enumerate()
    {
        let spec = shared_spec(case as u64, dim, n_actions, n, spread);
        let per_action = spec.to_bytes().unwrap();
        let shared = spec
            .clone()
            .with_layout(Layout::SharedBasis)
            .to_bytes()
            .unwrap();
        assert_eq!(version_of(&per_action), PER_ACTION_VERSION);
        assert_eq!(version_of(&shared), SHARED_BASIS_VERSION);
        let a = Model::from_bytes(&per_action).unwrap();
        let b = Model::from_bytes(&shared).unwrap();
        let odd = misaligned(&shared);
        let c = Model::from_bytes(&odd[1..]).unwrap();
        assert_eq!(
            (a.layout(), b.layout()),
            (Layout::PerAction, Layout::SharedBasis)
        );
        assert_eq!(b.distinct_support_vectors(), n);
        assert_eq!(b.total_support_vectors(), n * n_actions);
        assert_eq!(b.bytes_per_support_vector(), 4 * (dim + n_actions));
        let mut r = rng(100 + case as u64);
        for _ in 0..64 {
            let x = random_obs(&mut r, dim);
            let want = a.decisions(&x).unwrap();
            let want: Vec<u32> = want.as_slice().iter().map(|v| v.to_bits()).collect();
            for m in [&b, &c] {
                let got = m.decisions(&x).unwrap();
                let got: Vec<u32> = got.as_slice().iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "case {case} at {x:?}");
                for (k, act) in m.actions().iter().enumerate() {
                    assert_eq!(act.decision_unchecked(&x).to_bits(), want[k]);
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 10 * 64);
}

/// Every path (the host's vectorised loops, among them the x86-64 SSE2
/// routine for 4 actions, and the byte-wise loop) against the portable
/// loop: every action count, row counts around the eight lanes, and
/// spreads wide enough that many kernel values underflow to 0.
#[test]
fn every_lane_sum_path_gives_the_portable_bits() {
    let mut underflows = 0;
    for n_actions in 1..=MAX_ACTIONS {
        for (case, &(n, spread)) in [
            (101usize, 4.0f32),
            (0, 1.0),
            (1, 1.0),
            (7, 2.0),
            (8, 2.0),
            (9, 3.0),
            (17, 12.0),
            (64, 30.0),
        ]
        .iter()
        .enumerate()
        {
            let seed = 40 + 10 * n_actions as u64 + case as u64;
            let spec = shared_spec(seed, 4, n_actions, n, spread);
            let file = spec.with_layout(Layout::SharedBasis).to_bytes().unwrap();
            let model = Model::from_bytes(&file).unwrap();
            let basis = model.shared_basis().unwrap();
            let rows = basis.lane_major_rows().unwrap();
            let mut r = rng(seed);
            for _ in 0..50 {
                let x = random_obs(&mut r, 4);
                let n = basis.n_sv();
                let g = basis.gamma();
                let fast = kernel::shared_lane_sums(rows, n, n_actions, g, &x);
                let portable = kernel::shared_lane_sums_portable(rows, n, n_actions, g, &x);
                let bytes = kernel::shared_lane_sums_bytes(basis.data_bytes(), n, n_actions, g, &x);
                let bits = |s: &kernel::LaneSums| -> Vec<u32> {
                    s.iter().flatten().map(|v| v.to_bits()).collect()
                };
                assert_eq!(
                    bits(&fast),
                    bits(&portable),
                    "{n_actions} actions, {n} rows"
                );
                assert_eq!(
                    bits(&bytes),
                    bits(&portable),
                    "{n_actions} actions, {n} rows"
                );
                underflows += rows
                    .chunks_exact(4 + n_actions)
                    .filter(|row| {
                        let d2: f32 = row.iter().zip(&x).map(|(s, xi)| (xi - s) * (xi - s)).sum();
                        -(g * d2) < kernel::EXP_UNDERFLOW
                    })
                    .count();
            }
        }
    }
    assert!(
        underflows > 1000,
        "the cases reach the underflow: {underflows}"
    );
}

#[test]
fn quantized_shared_decisions_equal_the_per_action_file() {
    for (case, &(dim, n_actions, n)) in [
        (4usize, 4usize, 200usize),
        (4, 3, 50),
        (3, 4, 30),
        (4, 4, 0),
    ]
    .iter()
    .enumerate()
    {
        let spec = shared_quantized(7 + case as u64, dim, n_actions, n);
        let per_action = spec.to_bytes().unwrap();
        let shared = spec
            .clone()
            .with_layout(Layout::SharedBasis)
            .to_bytes()
            .unwrap();
        let a = Model::from_bytes(&per_action).unwrap();
        let b = Model::from_bytes(&shared).unwrap();
        let odd = misaligned(&shared);
        let c = Model::from_bytes(&odd[1..]).unwrap();
        assert_eq!(b.bytes_per_support_vector(), 2 * (dim + n_actions));
        let mut r = rng(case as u64);
        for _ in 0..100 {
            // Kernel units near the support vectors, so that kernel values
            // are far from 0.
            let u: Vec<i32> = (0..dim)
                .map(|_| uniform_f32(&mut r, -20_000.0, 20_000.0) as i32)
                .collect();
            let u = QuantizedObservation::new(&u);
            let want = a.decisions_fixed(&u).unwrap();
            assert_eq!(b.decisions_fixed(&u).unwrap(), want);
            assert_eq!(c.decisions_fixed(&u).unwrap(), want);
            assert_eq!(b.decisions_quantized(&u), a.decisions_quantized(&u));
            let x = random_obs(&mut r, dim);
            assert_eq!(b.decisions(&x).unwrap(), a.decisions(&x).unwrap());
        }
        for (ka, kb) in a.actions().iter().zip(b.actions()) {
            assert_eq!(ka.bias_fixed(), kb.bias_fixed());
            assert_eq!(
                ka.coefs().collect::<Vec<_>>(),
                kb.coefs().collect::<Vec<_>>()
            );
            assert_eq!(
                ka.sv_values().collect::<Vec<_>>(),
                kb.sv_values().collect::<Vec<_>>()
            );
        }
    }
}

#[test]
fn the_owned_form_round_trips_and_keeps_the_layout() {
    for spec in [shared_spec(3, 4, 4, 37, 2.0), shared_quantized(4, 4, 4, 37)] {
        let file = spec.with_layout(Layout::SharedBasis).to_bytes().unwrap();
        let model = Model::from_bytes(&file).unwrap();
        let again = model.to_spec();
        assert_eq!(again.layout, Layout::SharedBasis);
        assert_eq!(again.to_bytes().unwrap(), file);
        // The per-action file of the same model from the owned form.
        let per = again.with_layout(Layout::PerAction).to_bytes().unwrap();
        assert_eq!(Model::from_bytes(&per).unwrap().layout(), Layout::PerAction);
    }
}

#[test]
fn a_shared_file_is_smaller_by_the_shared_rows() {
    let spec = shared_spec(5, 4, 4, 249, 3.0);
    let per = spec.to_bytes().unwrap().len();
    let shared = spec
        .with_layout(Layout::SharedBasis)
        .to_bytes()
        .unwrap()
        .len();
    // 4 × 20 bytes per support vector against 32, less three action headers.
    assert!(per - shared >= 249 * 48, "{per} vs {shared}");
    assert!(shared <= 36 * 249, "{shared} B for 249 support vectors");
}

#[test]
fn different_support_sets_cannot_share_a_basis() {
    let mut spec = shared_spec(6, 4, 4, 10, 2.0);
    assert!(spec.can_share_basis());
    spec.actions[2].support_vectors[5] += 0.5;
    assert!(!spec.can_share_basis());
    assert_eq!(
        spec.clone().with_layout(Layout::SharedBasis).to_bytes(),
        Err(ModelError::NotSharedBasis { action: 2 })
    );
    let mut spec = shared_spec(6, 4, 4, 10, 2.0);
    spec.actions[3].gamma *= 2.0;
    assert_eq!(
        spec.with_layout(Layout::SharedBasis).to_bytes(),
        Err(ModelError::NotSharedBasis { action: 3 })
    );
    let mut q = shared_quantized(6, 4, 4, 10);
    q.quantized.as_mut().unwrap().actions[1].support_vectors[0] ^= 1;
    assert_eq!(
        q.with_layout(Layout::SharedBasis).to_bytes(),
        Err(ModelError::NotSharedBasis { action: 1 })
    );
    // The per-action file still takes such models.
    assert!(shared_spec(6, 4, 4, 10, 2.0).to_bytes().is_ok());
}

/// A two-action, two-dimensional model of three support vectors, small
/// enough to pin byte for byte.
fn tiny() -> ModelSpec {
    let sv = vec![0.5f32, -1.0, 2.0, 0.25, -0.75, 1.5];
    let action = |bias: f32, coefs: Vec<f32>| ActionSpec {
        gamma: 2.0,
        bias,
        support_vectors: sv.clone(),
        coefs,
    };
    ModelSpec::new(
        2,
        vec![
            action(0.5, vec![1.0, -2.0, 3.0]),
            action(-0.25, vec![4.0, 0.0, -1.0]),
        ],
    )
    .with_layout(Layout::SharedBasis)
}

/// The version-3 body written out by hand from the format documentation.
fn tiny_payload_by_hand() -> Vec<u8> {
    let mut p = vec![2u8, 2, 0, 1];
    p.push(10);
    p.extend_from_slice(b"navigation");
    p.extend_from_slice(&[0, 0]); // no observation or action names
    p.push(7);
    p.extend_from_slice(b"unknown");
    p.extend_from_slice(&[0, 0, 0, 0]); // no parameters, seed, trials, transitions
    p.extend_from_slice(&2.0f32.to_le_bytes());
    p.push(3);
    for b in [0.5f32, -0.25] {
        p.extend_from_slice(&b.to_le_bytes());
    }
    while !(HEADER_LEN + p.len()).is_multiple_of(4) {
        p.push(0);
    }
    // Three rows in lane-major order (one per lane: index order).
    for row in [
        [0.5f32, -1.0, 1.0, 4.0],
        [2.0, 0.25, -2.0, 0.0],
        [-0.75, 1.5, 3.0, -1.0],
    ] {
        for v in row {
            p.extend_from_slice(&v.to_le_bytes());
        }
    }
    p
}

/// The file of [`tiny`], pinned so that a format change cannot slip in.
const GOLDEN_TINY: &str = concat!(
    "5356524c030000005c0000000fd77d9d",
    "020200010a6e617669676174696f6e000007756e6b6e6f776e000000",
    "0000000040030000003f000080be00000000003f000080bf0000803f",
    "00008040000000400000803e000000c000000000000040bf0000c03f",
    "00004040000080bf",
);

#[test]
fn golden_bytes_of_a_tiny_shared_model() {
    let file = tiny().to_bytes().unwrap();
    let want = wrap_with(MAGIC, SHARED_BASIS_VERSION, 0, &tiny_payload_by_hand());
    assert_eq!(file, want);
    let hex: String = file.iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(hex, GOLDEN_TINY);
    // The lane-major order of more rows than lanes, as in version 2.
    let n = 2 * LANES + 3;
    let spec = shared_spec(9, 1, 1, n, 1.0).with_layout(Layout::SharedBasis);
    let file = spec.to_bytes().unwrap();
    let rows = Model::from_bytes(&file).unwrap();
    let rows = rows
        .shared_basis()
        .unwrap()
        .lane_major_rows()
        .unwrap()
        .to_vec();
    for i in 0..n {
        let at = lane_major_position(n, i) * 2;
        assert_eq!(rows[at], spec.actions[0].support_vectors[i]);
        assert_eq!(rows[at + 1], spec.actions[0].coefs[i]);
    }
}

#[test]
fn golden_bytes_of_a_tiny_quantized_shared_model() {
    let mut spec = tiny();
    spec.quantized = Some(QuantizedSpec {
        gamma: 2.0,
        coef_frac: 10,
        offsets: vec![0.0, 0.5],
        scales: vec![256.0, 512.0],
        exponents: vec![17, 19],
        actions: vec![
            QuantizedActionSpec {
                bias: -5,
                support_vectors: vec![1, 2, 3, 4, 5, 6],
                coefs: vec![7, 8, 9],
            },
            QuantizedActionSpec {
                bias: 1 << 40,
                support_vectors: vec![1, 2, 3, 4, 5, 6],
                coefs: vec![-1, -2, -3],
            },
        ],
    });
    let file = spec.to_bytes().unwrap();
    let mut p = vec![2u8, 2, 1, 1, 10];
    p.extend_from_slice(b"navigation");
    p.extend_from_slice(&[0, 0, 7]);
    p.extend_from_slice(b"unknown");
    p.extend_from_slice(&[0, 0, 0, 0]);
    p.extend_from_slice(&2.0f32.to_le_bytes());
    p.push(10);
    for (o, s, e) in [(0.0f32, 256.0f32, 17u8), (0.5, 512.0, 19)] {
        p.extend_from_slice(&o.to_le_bytes());
        p.extend_from_slice(&s.to_le_bytes());
        p.push(e);
    }
    p.push(3);
    // The biases as zigzag varints: -5 → 9, 2^40 → 2^41.
    p.push(9);
    common::push_varint(&mut p, 1 << 41);
    while !(HEADER_LEN + p.len()).is_multiple_of(4) {
        p.push(0);
    }
    for row in [[1i16, 2, 7, -1], [3, 4, 8, -2], [5, 6, 9, -3]] {
        for v in row {
            p.extend_from_slice(&v.to_le_bytes());
        }
    }
    while !(HEADER_LEN + p.len()).is_multiple_of(4) {
        p.push(0);
    }
    assert_eq!(file, wrap_with(MAGIC, SHARED_BASIS_VERSION, 0, &p));
}

#[test]
fn damaged_shared_files_are_refused_with_the_responsible_error() {
    let file = tiny().to_bytes().unwrap();
    let body = tiny_payload_by_hand();
    let data_at = body.len() - 48;
    // A coefficient NaN: action 0's or action 1's.
    for (k, at) in [(0usize, data_at + 8), (1, data_at + 12 + 16)] {
        let f = mutate_payload(&file, |p| {
            p[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes())
        });
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::NonFinite { action: Some(0) }),
            "action {k}: the rows are checked once"
        );
    }
    // A bias NaN is its action's.
    let bias1 = data_at - 4 - (HEADER_LEN + data_at - 4) % 4;
    let f = mutate_payload(&file, |p| {
        let at = p
            .windows(4)
            .position(|w| w == (-0.25f32).to_le_bytes())
            .unwrap();
        assert!(at <= bias1);
        p[at..at + 4].copy_from_slice(&f32::INFINITY.to_le_bytes());
    });
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::NonFinite { action: Some(1) })
    );
    // γ ≤ 0.
    let f = mutate_payload(&file, |p| {
        let at = p
            .windows(4)
            .position(|w| w == 2.0f32.to_le_bytes())
            .unwrap();
        p[at..at + 4].copy_from_slice(&(-2.0f32).to_le_bytes());
    });
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::BadGamma { action: 0 })
    );
    // Huge coefficients of one action.
    let f = mutate_payload(&file, |p| {
        for at in [data_at + 12, data_at + 12 + 16, data_at + 12 + 32] {
            p[at..at + 4].copy_from_slice(&(f32::MAX / 2.0).to_le_bytes());
        }
    });
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::DecisionOverflow { action: 1 })
    );
    // One row short, one byte more, non-zero padding.
    let f = mutate_payload(&file, |p| p.truncate(p.len() - 16));
    assert_eq!(Model::from_bytes(&f), Err(ModelError::Malformed));
    let f = mutate_payload(&file, |p| p.push(0));
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::TrailingBytes { count: 1 })
    );
    let f = mutate_payload(&file, |p| p[data_at - 1] = 1);
    assert_eq!(Model::from_bytes(&f), Err(ModelError::NonZeroPadding));
    // A per-action payload labelled version 3 (and the reverse) is refused.
    let per = tiny().with_layout(Layout::PerAction).to_bytes().unwrap();
    let relabelled = wrap_with(MAGIC, SHARED_BASIS_VERSION, 0, &per[HEADER_LEN..]);
    assert!(Model::from_bytes(&relabelled).is_err());
    let relabelled = wrap_with(MAGIC, PER_ACTION_VERSION, 0, &file[HEADER_LEN..]);
    assert!(Model::from_bytes(&relabelled).is_err());
    // An unknown layout byte.
    let f = mutate_payload(&file, |p| p[3] = 2);
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::UnknownLayout { code: 2 })
    );
    // A quantized bias out of range (the writer reads its file back).
    let mut q = tiny();
    q.quantized = shared_quantized(1, 2, 2, 3).quantized;
    q.quantized.as_mut().unwrap().actions[1].bias = (1 << 62) + 1;
    assert_eq!(q.to_bytes(), Err(ModelError::BiasRange { action: 1 }));
}

#[test]
fn every_truncation_and_byte_flip_of_a_shared_file_is_an_error_never_a_panic() {
    for file in [
        shared_spec(11, 4, 4, 9, 2.0)
            .with_layout(Layout::SharedBasis)
            .to_bytes()
            .unwrap(),
        shared_quantized(12, 4, 4, 9)
            .with_layout(Layout::SharedBasis)
            .to_bytes()
            .unwrap(),
    ] {
        for len in 0..file.len() {
            assert!(Model::from_bytes(&file[..len]).is_err(), "length {len}");
        }
        // Behind a fixed-up CRC: any value of any payload byte loads or is
        // an error, and a model that loads decides without panicking.
        for at in 0..file.len() - HEADER_LEN {
            for v in [0u8, 1, 0x7f, 0x80, 0xff] {
                let f = mutate_payload(&file, |p| p[at] = v);
                if let Ok(m) = Model::from_bytes(&f) {
                    common::check_loaded_model(&m, &[0.5, -0.5, 1.0, 0.0], at as u64);
                }
            }
        }
    }
}

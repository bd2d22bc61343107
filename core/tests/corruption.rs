//! `Model::from_bytes` on damaged and hostile input: it never panics, it
//! rejects every truncation and every single-byte change of a valid file with
//! the check responsible (header field or CRC), and behind a fixed-up CRC it
//! reports each inconsistent content with its own `ModelError` variant. Any
//! file that does load evaluates every valid observation to finite decision
//! values and rejects every invalid one with an `ObservationError`.
//!
//! Exhaustive loops cover every length, every position and every byte value
//! of small models; proptest covers arbitrary bytes and random edits (with the
//! CRC fixed up, so the decoder behind it is exercised). The valid files are
//! written by the crate (format version 2); the hand-encoded inconsistent
//! bodies are version 1, which still loads with every check (version 2's own
//! fields are covered by `format_v2.rs`).

mod common;

use common::*;
use proptest::prelude::*;
use svrl_core::model::{
    ActionSpec, FLAG_INPUT_SCALE, FORMAT_VERSION, HEADER_LEN, MAGIC, ModelSpec, NameField,
    PER_ACTION_VERSION,
};
use svrl_core::{MAX_ACTIONS, MAX_DIM, Model, ModelError, TrainParams};

/// A few valid files of different shapes.
fn seeds() -> Vec<Vec<u8>> {
    let mut two_d = nav_spec(21, 3);
    two_d.dim = 2;
    for a in &mut two_d.actions {
        let n = a.coefs.len();
        a.support_vectors.truncate(2 * n);
    }
    vec![
        nav_spec(20, 3).to_bytes().unwrap(),
        two_d.to_bytes().unwrap(),
        constant_spec(4, &[1.0, -1.0, -1.0, 1.0])
            .to_bytes()
            .unwrap(),
        constant_spec(1, &[0.5]).to_bytes().unwrap(),
    ]
}

/// Observations used on every model that loads: valid ones and each kind of
/// invalid one.
fn probe_observations(dim: usize) -> Vec<Vec<f32>> {
    let mut out = vec![vec![0.0; dim], vec![1.0e6; dim], vec![-1.0e6; dim]];
    let mut r = rng(dim as u64);
    out.push(random_obs(&mut r, dim));
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1.5e6, -3.0e38] {
        let mut x = vec![0.25; dim];
        x[dim - 1] = bad;
        out.push(x);
    }
    out.push(vec![0.0; dim + 1]);
    out.push(vec![0.0; dim - 1]);
    out
}

fn check_any(bytes: &[u8]) -> Option<Model<'_>> {
    let model = Model::from_bytes(bytes).ok()?;
    for x in probe_observations(model.dim()) {
        check_loaded_model(&model, &x, 1);
    }
    Some(model)
}

#[test]
fn truncation_at_every_length_is_an_error() {
    for file in seeds() {
        for len in 0..file.len() {
            let got = Model::from_bytes(&file[..len]);
            if len < HEADER_LEN {
                assert_eq!(got, Err(ModelError::TooShort { len }));
            } else {
                assert!(
                    matches!(got, Err(ModelError::LengthMismatch { actual, .. }) if actual == len - HEADER_LEN),
                    "len {len}: {got:?}"
                );
            }
        }
        assert!(Model::from_bytes(&file).is_ok());
    }
}

#[test]
fn truncated_payload_behind_a_fixed_up_crc_is_malformed() {
    for file in seeds() {
        let p = payload(&file);
        for len in 0..p.len() {
            let f = wrap(&p[..len]);
            assert_eq!(
                Model::from_bytes(&f),
                Err(ModelError::Malformed),
                "len {len}"
            );
        }
    }
}

#[test]
fn every_single_byte_flip_is_detected_by_the_responsible_check() {
    for file in seeds() {
        for pos in 0..file.len() {
            for mask in [0x01u8, 0x80, 0xff] {
                let mut f = file.clone();
                f[pos] ^= mask;
                let got = Model::from_bytes(&f);
                let ok = match pos {
                    0..4 => got == Err(ModelError::BadMagic),
                    // A flip to another readable version (2 ↔ 3) is refused by
                    // that version's structure checks instead.
                    4..6 if (1..=FORMAT_VERSION).contains(&version_of(&f)) => {
                        matches!(
                            got,
                            Err(ModelError::UnknownLayout { .. } | ModelError::NameCharacter { .. })
                        )
                    }
                    4..6 => matches!(got, Err(ModelError::UnsupportedVersion { .. })),
                    // The input-scale flag set on a file without one: the
                    // payload's structure refuses it.
                    6..8 if u16::from_le_bytes([f[6], f[7]]) == FLAG_INPUT_SCALE => got.is_err(),
                    6..8 => matches!(got, Err(ModelError::UnknownFlags { .. })),
                    8..12 => matches!(got, Err(ModelError::LengthMismatch { .. })),
                    _ => matches!(got, Err(ModelError::CrcMismatch { .. })),
                };
                assert!(ok, "pos {pos}, mask {mask:#x}: {got:?}");
            }
        }
    }
}

#[test]
fn every_payload_byte_value_behind_a_fixed_up_crc_never_panics() {
    // Every position, every value: the decoder and the content checks see
    // all of them; whatever loads must evaluate safely.
    let mut loaded = 0usize;
    let mut rejected = 0usize;
    for file in seeds() {
        let p = payload(&file).to_vec();
        for pos in 0..p.len() {
            for value in 0..=255u8 {
                if value == p[pos] {
                    continue;
                }
                let mut q = p.clone();
                q[pos] = value;
                let f = wrap(&q);
                match check_any(&f) {
                    Some(_) => loaded += 1,
                    None => rejected += 1,
                }
            }
        }
    }
    // Both outcomes occur (e.g. a changed float loads, a changed length does not).
    assert!(
        loaded > 0 && rejected > 0,
        "{loaded} loaded, {rejected} rejected"
    );
}

#[test]
fn wrong_magic_is_bad_magic() {
    let file = seeds().remove(0);
    for magic in [*b"SVRM", *b"svrl", [0; 4], [0xff; 4], *b"LRVS"] {
        let f = wrap_with(magic, PER_ACTION_VERSION, 0, payload(&file));
        assert_eq!(Model::from_bytes(&f), Err(ModelError::BadMagic));
    }
    // Magic is checked before everything but the length of the header.
    assert_eq!(
        Model::from_bytes(b"XXXX\x02\x00\x01\x00"),
        Err(ModelError::TooShort { len: 8 })
    );
    assert_eq!(
        Model::from_bytes(&[0u8; HEADER_LEN]),
        Err(ModelError::BadMagic)
    );
}

#[test]
fn wrong_version_is_unsupported() {
    let file = seeds().remove(0);
    for version in [0u16, 4, 5, 0x0100, u16::MAX] {
        let f = wrap_with(MAGIC, version, 0, payload(&file));
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION
            })
        );
    }
}

#[test]
fn reserved_flags_length_and_crc_are_checked() {
    let file = seeds().remove(0);
    let p = payload(&file);
    for flags in [2u16, 0x8000, !FLAG_INPUT_SCALE] {
        let f = wrap_with(MAGIC, PER_ACTION_VERSION, flags, p);
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::UnknownFlags { flags })
        );
    }
    let mut padded = file.clone();
    padded.push(0);
    assert_eq!(
        Model::from_bytes(&padded),
        Err(ModelError::LengthMismatch {
            declared: p.len() as u32,
            actual: p.len() + 1
        })
    );
    let mut bad_crc = file.clone();
    bad_crc[12..16].copy_from_slice(&0u32.to_le_bytes());
    assert!(matches!(
        Model::from_bytes(&bad_crc),
        Err(ModelError::CrcMismatch { stored: 0, .. })
    ));
    // A header and an empty payload: the CRC matches, the body is missing.
    assert_eq!(Model::from_bytes(&wrap(&[])), Err(ModelError::Malformed));
}

/// A valid dim-4 action with `n` SVs whose values are easy to find.
fn raw_action(n: usize) -> RawAction {
    let mut r = rng(n as u64 + 100);
    RawAction::from_spec(&random_action(&mut r, 4, n))
}

fn load_body(dim: u8, params: &TrainParams, actions: &[RawAction]) -> Result<(), ModelError> {
    let f = wrap_v1(&encode_body(dim, params, actions));
    Model::from_bytes(&f).map(|_| ())
}

#[test]
fn hand_encoded_valid_body_loads() {
    // The baseline for the inconsistent cases below.
    let p = TrainParams::default();
    assert_eq!(load_body(4, &p, &[raw_action(2), raw_action(0)]), Ok(()));
}

#[test]
fn dimension_mismatch_is_support_vector_length() {
    let p = TrainParams::default();
    // SV bytes of a 3-D model in a 4-D file.
    let mut a = raw_action(2);
    a.sv.truncate(2 * 3 * 4);
    assert_eq!(
        load_body(4, &p, &[raw_action(1), a]),
        Err(ModelError::SupportVectorLength {
            action: 1,
            bytes: 24,
            expected: 32
        })
    );
    // The dimension byte of a valid version-1 file changed: 4 → 3 and 4 → 5.
    let file = wrap_v1(&encode_spec_v1(&nav_spec(22, 3), &p));
    let model = Model::from_bytes(&file).unwrap();
    let first = model
        .actions()
        .iter()
        .position(|a| a.n_sv() > 0)
        .expect("a kernel action");
    let n = model.actions()[first].n_sv();
    for (dim, expected) in [(3u8, 12 * n), (5, 20 * n), (1, 4 * n), (16, 64 * n)] {
        let f = mutate_payload(&file, |p| p[0] = dim);
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::SupportVectorLength {
                action: first,
                bytes: 16 * n,
                expected
            }),
            "dim {dim}"
        );
    }
    // n_sv disagreeing with the bytes.
    let mut a = raw_action(3);
    a.n_sv = 4;
    assert_eq!(
        load_body(4, &p, &[a]),
        Err(ModelError::SupportVectorLength {
            action: 0,
            bytes: 48,
            expected: 64
        })
    );
    let mut a = raw_action(0);
    a.n_sv = u32::MAX;
    let got = load_body(4, &p, &[a]);
    #[cfg(target_pointer_width = "64")]
    assert_eq!(
        got,
        Err(ModelError::SupportVectorLength {
            action: 0,
            bytes: 0,
            expected: u32::MAX as usize * 16
        })
    );
    assert!(got.is_err());
}

#[test]
fn coefficient_length_mismatch() {
    let p = TrainParams::default();
    let mut a = raw_action(3);
    a.coef.truncate(8);
    assert_eq!(
        load_body(4, &p, &[raw_action(1), raw_action(2), a]),
        Err(ModelError::CoefficientLength {
            action: 2,
            bytes: 8,
            expected: 12
        })
    );
    let mut a = raw_action(1);
    a.coef.extend_from_slice(&[0; 3]);
    assert_eq!(
        load_body(4, &p, &[a]),
        Err(ModelError::CoefficientLength {
            action: 0,
            bytes: 7,
            expected: 4
        })
    );
}

#[test]
fn non_finite_values_are_rejected() {
    let spec = ModelSpec::new(
        4,
        vec![
            ActionSpec {
                gamma: 1.25,
                bias: 0.5,
                support_vectors: vec![0.1, 0.2, 0.3, 0.4],
                coefs: vec![3.0],
            },
            ActionSpec {
                gamma: 2.5,
                bias: -0.75,
                support_vectors: vec![1.1, 1.2, 1.3, 1.4, 2.1, 2.2, 2.3, 2.4],
                coefs: vec![5.0, -6.0],
            },
        ],
    );
    let file = spec.to_bytes().unwrap();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -f32::NAN] {
        // A support vector component, a coefficient, a bias, a gamma.
        for (value, action) in [(2.3f32, 1), (0.1, 0), (-6.0, 1), (-0.75, 1), (1.25, 0)] {
            let f = replace_f32(&file, value, bad);
            assert_eq!(
                Model::from_bytes(&f),
                Err(ModelError::NonFinite {
                    action: Some(action)
                }),
                "{value} -> {bad}"
            );
        }
        // A training parameter.
        for field in 0..5 {
            let mut p = TrainParams::default();
            *[
                &mut p.sigma_value,
                &mut p.sigma_gen,
                &mut p.c,
                &mut p.epsilon,
                &mut p.d_th,
            ][field] = bad;
            assert_eq!(
                load_body(4, &p, &[raw_action(1)]),
                Err(ModelError::NonFinite { action: None })
            );
        }
    }
}

#[test]
fn non_positive_gamma_is_bad_gamma() {
    let p = TrainParams::default();
    for gamma in [0.0f32, -0.0, -1.0, -1.0e-45, f32::MIN] {
        let mut a = raw_action(2);
        a.gamma = gamma;
        assert_eq!(
            load_body(4, &p, &[raw_action(1), a]),
            Err(ModelError::BadGamma { action: 1 }),
            "gamma {gamma}"
        );
    }
    // The smallest positive gamma is valid.
    let mut a = raw_action(2);
    a.gamma = 1.0e-45;
    assert_eq!(load_body(4, &p, &[a]), Ok(()));
}

#[test]
fn trailing_bytes_are_rejected() {
    let file = seeds().remove(0);
    for extra in [&[0u8][..], &[1, 2, 3, 4, 5], &[0xff; 100]] {
        let f = mutate_payload(&file, |p| p.extend_from_slice(extra));
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::TrailingBytes { count: extra.len() })
        );
    }
}

#[test]
fn action_count_out_of_range_is_bad_action_count() {
    let p = TrainParams::default();
    assert_eq!(
        load_body(4, &p, &[]),
        Err(ModelError::BadActionCount { count: 0 })
    );
    let eight: Vec<RawAction> = (0..MAX_ACTIONS).map(|_| raw_action(1)).collect();
    assert_eq!(load_body(4, &p, &eight), Ok(()));
    for count in [MAX_ACTIONS + 1, 16, 200, 100_000] {
        let many: Vec<RawAction> = (0..count.min(300)).map(|_| raw_action(1)).collect();
        // The count says `count`; the actions that follow may be fewer.
        let mut body = encode_body(4, &p, &many);
        if count > many.len() {
            body = encode_body(4, &p, &[]);
            body.pop();
            push_varint(&mut body, count as u64);
        }
        assert_eq!(
            Model::from_bytes(&wrap_v1(&body)),
            Err(ModelError::BadActionCount { count }),
            "count {count}"
        );
    }
}

#[test]
fn dimension_out_of_range_is_bad_dimension() {
    let p = TrainParams::default();
    for dim in [0u8, MAX_DIM as u8 + 1, 100, 255] {
        assert_eq!(
            load_body(dim, &p, &[raw_action(0)]),
            Err(ModelError::BadDimension {
                dim: usize::from(dim)
            })
        );
    }
    for dim in [1u8, MAX_DIM as u8] {
        assert_eq!(load_body(dim, &p, &[raw_action(0)]), Ok(()));
    }
}

#[test]
fn malformed_encodings_are_malformed() {
    let p = TrainParams::default();
    let valid = encode_body(4, &p, &[raw_action(1)]);
    let mut cases: Vec<Vec<u8>> = vec![vec![4], valid[..valid.len() - 1].to_vec()];
    // An over-long varint (more than 5 bytes for a u32) for `l`.
    let mut over = vec![4u8];
    for f in [0.3f32, 0.5, 10.0, 0.3, 0.2] {
        over.extend_from_slice(&f.to_le_bytes());
    }
    over.extend_from_slice(&[0xff; 6]);
    over.push(0x01);
    cases.push(over);
    // A byte length prefix longer than the rest of the payload.
    let mut long = encode_body(4, &p, &[]);
    long.pop();
    push_varint(&mut long, 1);
    long.extend_from_slice(&1.0f32.to_le_bytes());
    long.extend_from_slice(&0.0f32.to_le_bytes());
    push_varint(&mut long, 1);
    push_varint(&mut long, 1 << 20);
    long.extend_from_slice(&[0; 16]);
    cases.push(long);
    for c in cases {
        assert_eq!(Model::from_bytes(&wrap_v1(&c)), Err(ModelError::Malformed));
    }
}

#[test]
fn huge_coefficients_cannot_overflow_a_decision_value() {
    // Two maximal coefficients at the observation: the sum would be +∞, and
    // opposite signs in different lanes would make ∞ − ∞ = NaN.
    for coefs in [
        vec![f32::MAX, f32::MAX],
        vec![f32::MAX, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::MAX],
        vec![3.0e38, -3.0e38, 3.0e38, -3.0e38],
        vec![2.0e38, 2.0e38],
    ] {
        let n = coefs.len();
        let a = RawAction {
            gamma: 1.0,
            bias: 0.0,
            n_sv: n as u32,
            sv: le_bytes(&vec![0.5; 4 * n]),
            coef: le_bytes(&coefs),
        };
        let f = wrap_v1(&encode_body(4, &TrainParams::default(), &[a]));
        match Model::from_bytes(&f) {
            Err(e) => assert_eq!(e, ModelError::DecisionOverflow { action: 0 }),
            Ok(m) => panic!("loaded: {:?}", m.decisions(&[0.5; 4])),
        }
    }
    // A large bias with a large coefficient, too.
    let a = RawAction {
        gamma: 1.0,
        bias: -f32::MAX,
        n_sv: 1,
        sv: le_bytes(&[0.5; 4]),
        coef: le_bytes(&[-f32::MAX]),
    };
    let f = wrap_v1(&encode_body(
        4,
        &TrainParams::default(),
        &[raw_action(0), a],
    ));
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::DecisionOverflow { action: 1 })
    );
    // Close to the limit but safe: loads, and the sum 3e38 stays finite.
    let a = RawAction {
        gamma: 1.0,
        bias: 0.0,
        n_sv: 2,
        sv: le_bytes(&[0.5; 8]),
        coef: le_bytes(&[1.5e38, 1.5e38]),
    };
    let f = wrap_v1(&encode_body(4, &TrainParams::default(), &[a]));
    let m = check_any(&f).expect("loads");
    assert_eq!(m.decisions(&[0.5; 4]).unwrap().as_slice(), [3.0e38]);
    // Large but safe values load and evaluate to finite values.
    let a = RawAction {
        gamma: 1.0,
        bias: 1.0e37,
        n_sv: 2,
        sv: le_bytes(&[0.5; 8]),
        coef: le_bytes(&[1.0e37, -1.0e37]),
    };
    let f = wrap_v1(&encode_body(4, &TrainParams::default(), &[a]));
    let m = check_any(&f).expect("loads");
    assert_eq!(m.decisions(&[0.5; 4]).unwrap().as_slice(), [1.0e37]);
}

#[test]
fn every_model_error_displays_distinctly() {
    let all = [
        ModelError::TooShort { len: 3 },
        ModelError::BadMagic,
        ModelError::UnsupportedVersion {
            found: 2,
            supported: 1,
        },
        ModelError::UnknownFlags { flags: 4 },
        ModelError::LengthMismatch {
            declared: 10,
            actual: 9,
        },
        ModelError::CrcMismatch {
            stored: 1,
            computed: 2,
        },
        ModelError::Malformed,
        ModelError::TrailingBytes { count: 5 },
        ModelError::BadDimension { dim: 0 },
        ModelError::BadActionCount { count: 9 },
        ModelError::SupportVectorLength {
            action: 1,
            bytes: 24,
            expected: 32,
        },
        ModelError::CoefficientLength {
            action: 1,
            bytes: 4,
            expected: 8,
        },
        ModelError::NonFinite { action: Some(2) },
        ModelError::NonFinite { action: None },
        ModelError::BadGamma { action: 3 },
        ModelError::DecisionOverflow { action: 3 },
        ModelError::TooLarge,
        ModelError::NotSharedBasis { action: 2 },
        ModelError::UnknownLayout { code: 5 },
        ModelError::UnknownEncoding { code: 7 },
        ModelError::NameNotUtf8 {
            field: NameField::World,
            index: 0,
        },
        ModelError::NameNotUtf8 {
            field: NameField::Observation,
            index: 2,
        },
        ModelError::NameLength {
            field: NameField::Action,
            index: 1,
            len: 40,
        },
        ModelError::NameCharacter {
            field: NameField::Method,
            index: 0,
        },
        ModelError::NameCharacter {
            field: NameField::Parameter,
            index: 3,
        },
        ModelError::NameCount {
            field: NameField::Observation,
            found: 3,
            expected: 4,
        },
        ModelError::NonZeroPadding,
        ModelError::BadQuantization,
        ModelError::BiasRange { action: 2 },
    ];
    let texts: Vec<String> = all.iter().map(|e| e.to_string()).collect();
    for (e, t) in all.iter().zip(&texts) {
        assert!(!t.trim().is_empty(), "{e:?}");
        // The error is a std error with this text.
        let dynerr: &dyn std::error::Error = e;
        assert_eq!(&dynerr.to_string(), t);
    }
    let mut unique = texts.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), texts.len(), "{texts:#?}");
    // Numbers in the variants appear in the text.
    assert!(texts[0].contains('3'));
    assert!(texts[10].contains("24") && texts[10].contains("32"));
    // Every ModelError is a small Copy value.
    fn is_copy<T: Copy>() {}
    is_copy::<ModelError>();
    assert!(std::mem::size_of::<ModelError>() <= 32);
}

/// Edits applied to a valid payload before the CRC is fixed up.
#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Xor(usize, u8),
    Insert(usize, u8),
    Remove(usize),
    Truncate(usize),
    Float(usize, f32),
}

fn special_float() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f32::MAX),
        Just(f32::MIN),
        Just(1.0e-45),
        Just(1.0e6),
        Just(1.0000001e6),
        -10.0f32..10.0,
        any::<f32>(),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), 1..=255u8).prop_map(|(i, b)| Edit::Xor(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Remove),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), special_float()).prop_map(|(i, f)| Edit::Float(i, f)),
    ]
}

fn apply(p: &mut Vec<u8>, e: &Edit) {
    let n = p.len();
    match *e {
        Edit::Set(i, b) if n > 0 => p[i % n] = b,
        Edit::Xor(i, b) if n > 0 => p[i % n] ^= b,
        Edit::Insert(i, b) => p.insert(i % (n + 1), b),
        Edit::Remove(i) if n > 0 => {
            p.remove(i % n);
        }
        Edit::Truncate(i) => p.truncate(i % (n + 1)),
        Edit::Float(i, f) if n >= 4 => {
            let at = i % (n - 3);
            p[at..at + 4].copy_from_slice(&f.to_le_bytes());
        }
        _ => {}
    }
}

fn observation() -> impl Strategy<Value = Vec<f32>> {
    prop_oneof![
        4 => proptest::collection::vec(special_float(), 0..=MAX_DIM + 1),
        4 => proptest::collection::vec(-5.0f32..5.0, 1..=4),
        1 => proptest::collection::vec(any::<f32>(), 4),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = check_any(&bytes);
        // The same bytes behind a valid header reach the decoder.
        let _ = check_any(&wrap(&bytes));
    }

    #[test]
    fn mutated_models_never_panic_and_evaluate_safely(
        seed in 0usize..4,
        edits in proptest::collection::vec(edit(), 1..6),
        xs in proptest::collection::vec(observation(), 1..6),
    ) {
        let file = seeds().swap_remove(seed);
        let mut p = payload(&file).to_vec();
        for e in &edits {
            apply(&mut p, e);
        }
        let f = wrap(&p);
        if let Some(model) = check_any(&f) {
            for x in &xs {
                check_loaded_model(&model, x, 7);
            }
        }
    }

    #[test]
    fn observations_on_a_valid_model(x in observation()) {
        let file = seeds().swap_remove(0);
        let model = Model::from_bytes(&file).unwrap();
        check_loaded_model(&model, &x, 3);
    }
}

//! Format version 2's own fields, on damaged input: each name (world,
//! observation, action, method, parameter) that is not UTF-8, empty, too
//! long or has a forbidden character, name counts that disagree with the
//! dimension or the action count, an unknown encoding, non-zero padding, an
//! invalid quantization or bias, a non-finite parameter, data cut short —
//! each gives its own `ModelError`. Also: quantized (i16) models round-trip
//! exactly, load at any alignment with the same decisions, and run in the
//! control loop.

mod common;

use common::*;
use svrl_core::control::{NoClock, replay};
use svrl_core::model::{
    Encoding, ModelSpec, NAME_MAX, NameField, ProvenanceSpec, QuantizedActionSpec, QuantizedSpec,
};
use svrl_core::{Model, ModelError, NavConfig, NavWorld, Policy};

const HEADER: usize = svrl_core::model::HEADER_LEN;

/// A valid f32 model with every kind of name.
fn named_spec() -> ModelSpec {
    let mut spec = nav_spec(31, 6).with_provenance(ProvenanceSpec {
        method: "paper".into(),
        params: vec![("c".into(), 10.0), ("sigma_gen".into(), 0.5)],
        seed: Some(7),
        trials: Some(200),
        transitions: None,
    });
    spec.observation_names = ["d1", "th1", "d2", "th2"].map(String::from).to_vec();
    spec.action_names = ["advance", "retreat", "left", "right"]
        .map(String::from)
        .to_vec();
    spec
}

/// The hand-encoded file of `spec`, with no check.
fn encoded(spec: &ModelSpec) -> Vec<u8> {
    wrap(&encode_spec(spec))
}

fn load(spec: &ModelSpec) -> Result<(), ModelError> {
    Model::from_bytes(&encoded(spec)).map(|_| ())
}

/// Replaces, in `spec`, the name of `field` at `index` by `name`.
fn with_name(field: NameField, index: usize, name: &str) -> ModelSpec {
    let mut s = named_spec();
    match field {
        NameField::World => s.world = name.into(),
        NameField::Observation => s.observation_names[index] = name.into(),
        NameField::Action => s.action_names[index] = name.into(),
        NameField::Method => s.provenance.method = name.into(),
        NameField::Parameter => s.provenance.params[index].0 = name.into(),
        _ => unreachable!(),
    }
    s
}

const FIELDS: [(NameField, usize); 5] = [
    (NameField::World, 0),
    (NameField::Observation, 2),
    (NameField::Action, 3),
    (NameField::Method, 0),
    (NameField::Parameter, 1),
];

#[test]
fn a_valid_named_model_loads_and_shows_its_names() {
    let spec = named_spec();
    let bytes = spec.to_bytes().unwrap();
    assert_eq!(bytes, encoded(&spec));
    let m = Model::from_bytes(&bytes).unwrap();
    assert_eq!(
        m.observation_names().iter().collect::<Vec<_>>(),
        ["d1", "th1", "d2", "th2"]
    );
    assert_eq!(m.action_names().position("left"), Some(2));
    assert_eq!(m.provenance().param("sigma_gen"), Some(0.5));
    assert_eq!(m.provenance().transitions(), None);
    assert_eq!(m.to_spec(), spec);
    // A name of exactly NAME_MAX bytes (multi-byte characters included).
    let long = "é".repeat(NAME_MAX / 2);
    assert_eq!(long.len(), NAME_MAX);
    for (field, index) in FIELDS {
        assert_eq!(load(&with_name(field, index, &long)), Ok(()), "{field}");
    }
}

#[test]
fn names_that_are_not_utf8_are_rejected() {
    for (field, index) in FIELDS {
        // The same length as a valid name, so the structure stays intact.
        let marker = "Qz9Qz9";
        let file = encoded(&with_name(field, index, marker));
        let f = mutate_payload(&file, |p| {
            let at = p
                .windows(marker.len())
                .position(|w| w == marker.as_bytes())
                .unwrap();
            p[at + 2] = 0xff;
        });
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::NameNotUtf8 { field, index }),
            "{field}"
        );
    }
}

#[test]
fn empty_and_too_long_names_are_rejected() {
    for (field, index) in FIELDS {
        for name in [
            String::new(),
            "x".repeat(NAME_MAX + 1),
            "ü".repeat(NAME_MAX),
        ] {
            let len = name.len();
            assert_eq!(
                load(&with_name(field, index, &name)),
                Err(ModelError::NameLength { field, index, len }),
                "{field} {len}"
            );
        }
    }
}

#[test]
fn names_with_control_characters_commas_or_quotes_are_rejected() {
    for (field, index) in FIELDS {
        for name in [
            "a,b",
            "say \"hi\"",
            "tab\there",
            "new\nline",
            "nul\0",
            "del\u{7f}",
        ] {
            assert_eq!(
                load(&with_name(field, index, name)),
                Err(ModelError::NameCharacter { field, index }),
                "{field} {name:?}"
            );
        }
    }
}

#[test]
fn name_counts_must_match_dimension_and_actions() {
    for n in [1usize, 3, 5, 16] {
        let mut s = named_spec();
        s.observation_names = (0..n).map(|i| format!("o{i}")).collect();
        assert_eq!(
            load(&s),
            Err(ModelError::NameCount {
                field: NameField::Observation,
                found: n,
                expected: 4
            })
        );
        let mut s = named_spec();
        s.action_names = (0..n).map(|i| format!("a{i}")).collect();
        assert_eq!(
            load(&s),
            Err(ModelError::NameCount {
                field: NameField::Action,
                found: n,
                expected: 4
            })
        );
    }
    // None at all is fine.
    let mut s = named_spec();
    s.observation_names.clear();
    s.action_names.clear();
    assert_eq!(load(&s), Ok(()));
    // The writer refuses what the reader refuses.
    let mut s = named_spec();
    s.action_names.pop();
    assert!(matches!(s.to_bytes(), Err(ModelError::NameCount { .. })));
}

#[test]
fn unknown_encodings_are_rejected() {
    let file = named_spec().to_bytes().unwrap();
    for code in [2u8, 3, 0x80, 0xff] {
        let f = mutate_payload(&file, |p| p[2] = code);
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::UnknownEncoding { code })
        );
    }
}

#[test]
fn padding_must_be_zero() {
    // Without support vectors the payload is the header part, then padding
    // to a multiple of 4; one of four world-name lengths needs no padding.
    let mut padded = 0;
    for len in 1..=4 {
        let mut s = constant_spec(4, &[1.0, -1.0]);
        s.world = "w".repeat(len);
        let file = s.to_bytes().unwrap();
        let p = payload(&file);
        assert_eq!(p, encode_spec(&s));
        // dim, count, encoding; world; two empty name lists; "unknown";
        // no parameters; three absent options; two (gamma, bias, n_sv = 0).
        let unpadded = 3 + (1 + len) + 2 + (1 + 7) + 1 + 3 + 2 * 9;
        assert_eq!(p.len(), (HEADER + unpadded).div_ceil(4) * 4 - HEADER);
        if (HEADER + unpadded).is_multiple_of(4) {
            continue;
        }
        padded += 1;
        let f = mutate_payload(&file, |p| *p.last_mut().unwrap() = 1);
        assert_eq!(
            Model::from_bytes(&f),
            Err(ModelError::NonZeroPadding),
            "len {len}"
        );
    }
    assert_eq!(padded, 3);
    // An i16 data block of 18 bytes (the bias and one 4-D row) is padded
    // with 2 zero bytes.
    let mut s = quantized_spec();
    s.quantized.as_mut().unwrap().actions.truncate(1);
    let q = &mut s.quantized.as_mut().unwrap().actions[0];
    q.support_vectors.truncate(4);
    q.coefs.truncate(1);
    let file = s.to_bytes().unwrap();
    assert_eq!(&file[file.len() - 2..], [0, 0]);
    let f = mutate_payload(&file, |p| *p.last_mut().unwrap() = 0x80);
    assert_eq!(Model::from_bytes(&f), Err(ModelError::NonZeroPadding));
}

#[test]
fn non_finite_parameters_are_rejected() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut s = named_spec();
        s.provenance.params[1].1 = bad;
        assert_eq!(load(&s), Err(ModelError::NonFinite { action: None }));
    }
}

#[test]
fn data_cut_short_or_extended_is_rejected() {
    let file = named_spec().to_bytes().unwrap();
    for cut in [1usize, 4, 20, 21] {
        let f = mutate_payload(&file, |p| p.truncate(p.len() - cut));
        assert!(
            matches!(
                Model::from_bytes(&f),
                Err(ModelError::Malformed | ModelError::NonZeroPadding)
            ),
            "cut {cut}"
        );
    }
    let f = mutate_payload(&file, |p| p.extend_from_slice(&[0; 20]));
    assert_eq!(
        Model::from_bytes(&f),
        Err(ModelError::TrailingBytes { count: 20 })
    );
}

/// A small quantized model: 2 actions in 4-D.
fn quantized_spec() -> ModelSpec {
    let actions = vec![
        QuantizedActionSpec {
            bias: -123_456_789,
            support_vectors: vec![100, -200, 300, -400, 4000, 4100, -4200, 0],
            coefs: vec![20_000, -32_768],
        },
        QuantizedActionSpec {
            bias: 42,
            support_vectors: vec![0, 0, 0, 0],
            coefs: vec![32_767],
        },
    ];
    let mut s = ModelSpec::new(4, Vec::new());
    s.quantized = Some(QuantizedSpec {
        gamma: 2.0,
        coef_frac: 11,
        offsets: vec![1.5, 0.0, 1.25, 0.0],
        // √2·2^(E_j/2) for E = (24, 25, 24, 26).
        scales: vec![5792.6187, 8192.0, 5792.6187, 11585.237],
        exponents: vec![24, 25, 24, 26],
        actions,
    });
    s
}

#[test]
fn quantized_models_round_trip_exactly() {
    let spec = quantized_spec();
    let bytes = spec.to_bytes().unwrap();
    assert_eq!(bytes, encoded(&spec));
    let m = Model::from_bytes(&bytes).unwrap();
    assert_eq!(m.encoding(), Encoding::I16);
    assert_eq!(m.bytes_per_support_vector(), 10);
    let back = m.to_spec();
    assert_eq!(back.quantized, spec.quantized);
    assert_eq!(back.to_bytes().unwrap(), bytes);
    // The dequantized values: o_j + v/s_j, c·2^-F, b·2^-(F+16).
    let a = &back.actions[0];
    assert_eq!(a.coefs[0], 20_000.0 / 2048.0);
    assert_eq!(a.bias, -123_456_789.0 / (2048.0 * 65536.0));
    assert!((a.support_vectors[0] - (1.5 + 100.0 / 5792.6187)).abs() < 1e-6);
    assert!((a.support_vectors[1] - (-200.0 / 8192.0)).abs() < 1e-6);
    let q = m.quantization().unwrap();
    assert_eq!(
        (q.base_exponent(), q.coef_frac(), q.decision_frac()),
        (24, 11, 27)
    );
    assert_eq!(q.dim_shifts(), [0, 1, 0, 2]);
    assert_eq!((q.offset(2), q.scale(1), q.exponent(3)), (1.25, 8192.0, 26));
}

#[test]
fn quantized_decisions_are_the_fixed_point_sums_at_any_alignment() {
    let bytes = quantized_spec().to_bytes().unwrap();
    let m = Model::from_bytes(&bytes).unwrap();
    let x = [1.52f32, 0.01, 1.2, -0.05];
    let u = m.quantize_observation(&x).unwrap().unwrap();
    let fixed = m.decisions_fixed(&u).unwrap();
    let d = m.decisions(&x).unwrap();
    for (&f, &v) in fixed.iter().zip(d.as_slice()) {
        let want = svrl_core::fixed::fixed_to_f32(f, 27);
        assert_eq!(v.to_bits(), want.to_bits());
    }
    assert_eq!(m.decisions_quantized(&u), Some(d));
    // An f32 model has no integer path.
    let f = nav_spec(1, 3).to_bytes().unwrap();
    let fm = Model::from_bytes(&f).unwrap();
    assert_eq!(fm.quantize_observation(&x), Ok(None));
    assert_eq!(fm.decisions_quantized(&u), None);
    for offset in 1..8 {
        let mut buf = vec![0u8; offset];
        buf.extend_from_slice(&bytes);
        let m2 = Model::from_bytes(&buf[offset..]).unwrap();
        assert_eq!(m2.decisions(&x).unwrap(), d, "offset {offset}");
    }
}

#[test]
fn invalid_quantizations_are_rejected() {
    type Case = (&'static str, fn(&mut QuantizedSpec), ModelError);
    let cases: [Case; 10] = [
        (
            "gamma 0",
            |q| q.gamma = 0.0,
            ModelError::BadGamma { action: 0 },
        ),
        (
            "gamma NaN",
            |q| q.gamma = f32::NAN,
            ModelError::NonFinite { action: None },
        ),
        (
            "scale 0",
            |q| q.scales[1] = 0.0,
            ModelError::BadQuantization,
        ),
        (
            "scale -1",
            |q| q.scales[3] = -1.0,
            ModelError::BadQuantization,
        ),
        (
            "scale NaN",
            |q| q.scales[0] = f32::NAN,
            ModelError::NonFinite { action: None },
        ),
        (
            "offset ∞",
            |q| q.offsets[1] = f32::INFINITY,
            ModelError::NonFinite { action: None },
        ),
        (
            "smallest exponent 15",
            |q| q.exponents[2] = 15,
            ModelError::BadQuantization,
        ),
        (
            "smallest exponent 29",
            |q| q.exponents = vec![29, 30, 31, 29],
            ModelError::BadQuantization,
        ),
        (
            "exponent 32 above the smallest",
            |q| q.exponents[1] = 24 + 32,
            ModelError::BadQuantization,
        ),
        (
            "coef_frac 31",
            |q| q.coef_frac = 31,
            ModelError::BadQuantization,
        ),
    ];
    for (what, edit, want) in cases {
        let mut s = quantized_spec();
        edit(s.quantized.as_mut().unwrap());
        assert_eq!(load(&s), Err(want), "{what}");
        assert_eq!(s.to_bytes(), Err(want), "{what}: the writer refuses it too");
    }
    for bias in [(1i64 << 62) + 1, i64::MIN, i64::MAX] {
        let mut s = quantized_spec();
        s.quantized.as_mut().unwrap().actions[1].bias = bias;
        assert_eq!(load(&s), Err(ModelError::BiasRange { action: 1 }));
    }
    let mut s = quantized_spec();
    s.quantized.as_mut().unwrap().actions[0].bias = 1 << 62;
    assert_eq!(load(&s), Ok(()));
    // The extremes of the exponents load.
    for exponents in [vec![16, 47, 16, 16], vec![28, 28, 28, 28]] {
        let mut s = quantized_spec();
        s.quantized.as_mut().unwrap().exponents = exponents;
        assert_eq!(load(&s), Ok(()));
    }
}

#[test]
fn a_quantized_model_runs_in_the_control_loop() {
    let bytes = quantized_spec().to_bytes().unwrap();
    // Four actions for the navigation world.
    let mut s = quantized_spec();
    let q = s.quantized.as_mut().unwrap();
    q.actions.push(q.actions[0].clone());
    q.actions.push(q.actions[1].clone());
    let bytes4 = s.to_bytes().unwrap();
    assert_ne!(bytes, bytes4);
    let m = Model::from_bytes(&bytes4).unwrap();
    let nav = NavConfig::default();
    for policy in [Policy::Greedy, Policy::Paper { epsilon: 0.3 }] {
        let run = || {
            let mut world = NavWorld::new(nav).unwrap();
            let mut r = rng(5);
            replay(
                &mut world,
                Some(&m),
                policy,
                &mut r,
                &mut NoClock,
                3,
                200,
                |_, _, _| {},
            )
            .unwrap()
        };
        let (a, b) = (run(), run());
        assert_eq!(a, b);
        assert_eq!(a.episodes, 3);
    }
}

//! The model file is postcard, provably: committed and generated model files
//! are decoded with postcard's own deserializer (`postcard::take_from_bytes`
//! into serde structs that mirror the layout of `svrl_core::model`'s docs),
//! and every field must agree with what the chip's hand-written reader
//! (`Model::from_bytes`) made of the same bytes. Postcard is the reference
//! the small cursor is checked against; the decoding must also consume the
//! payload exactly.

mod common;

use common::*;
use serde::Deserialize;
use svrl_core::kernel::lane_major_position;
use svrl_core::model::{
    Encoding, HEADER_LEN, ModelSpec, ProvenanceSpec, QuantizedActionSpec, QuantizedSpec,
};
use svrl_core::rng::{below, uniform_f32};
use svrl_core::{Model, TrainParams};

/// Version 2, up to the quantization and the action headers.
#[derive(Deserialize, Debug)]
struct Head<'a> {
    dim: u8,
    n_actions: u8,
    encoding: u8,
    world: &'a str,
    observation_names: Vec<&'a str>,
    action_names: Vec<&'a str>,
    method: &'a str,
    params: Vec<(&'a str, f32)>,
    seed: Option<u64>,
    trials: Option<u32>,
    transitions: Option<u32>,
}

/// An i16 model's common parameters (the `dim` records of offset, scale
/// and exponent follow).
#[derive(Deserialize, Debug)]
struct QuantHead {
    gamma: f32,
    coef_frac: u8,
}

/// An f32 action's header in version 2.
#[derive(Deserialize, Debug)]
struct F32ActionHead {
    gamma: f32,
    bias: f32,
    n_sv: u32,
}

/// Version 1: everything is postcard, the data as byte strings.
#[derive(Deserialize, Debug)]
struct V1<'a> {
    dim: u8,
    sigma_value: f32,
    sigma_gen: f32,
    c: f32,
    epsilon: f32,
    d_th: f32,
    l: u32,
    m: u32,
    seed: u64,
    trials: u32,
    transitions: u32,
    #[serde(borrow)]
    actions: Vec<V1Action<'a>>,
}

#[derive(Deserialize, Debug)]
struct V1Action<'a> {
    gamma: f32,
    bias: f32,
    n_sv: u32,
    sv: &'a [u8],
    coef: &'a [u8],
}

/// Decodes one `T` with postcard and advances `rest`.
fn take<'a, T: Deserialize<'a>>(rest: &mut &'a [u8], what: &str) -> T {
    let (v, tail) = postcard::take_from_bytes::<T>(rest)
        .unwrap_or_else(|e| panic!("postcard cannot decode the {what}: {e}"));
    *rest = tail;
    v
}

/// The zero padding up to the next multiple of 4 of the file offset, as
/// postcard `u8`s.
fn take_padding(payload: &[u8], rest: &mut &[u8]) {
    let at = HEADER_LEN + payload.len() - rest.len();
    for _ in 0..(4 - at % 4) % 4 {
        assert_eq!(take::<u8>(rest, "padding"), 0, "padding must be zero");
    }
}

/// Decodes `file` with postcard and checks every field against
/// `Model::from_bytes(file)`. Returns the number of values compared.
fn check_against_postcard(file: &[u8]) -> usize {
    let m = Model::from_bytes(file).expect("the file loads");
    let payload = &file[HEADER_LEN..];
    let mut rest = payload;
    let mut compared = 0;
    if m.version() == 1 {
        let v1: V1<'_> = take(&mut rest, "version-1 body");
        assert_eq!(usize::from(v1.dim), m.dim());
        let p = m.provenance();
        let named: Vec<(&str, f32)> = p.params().collect();
        let expected = [
            ("sigma_value", v1.sigma_value),
            ("sigma_gen", v1.sigma_gen),
            ("c", v1.c),
            ("epsilon", v1.epsilon),
            ("d_th", v1.d_th),
            ("l", v1.l as f32),
            ("m", v1.m as f32),
        ];
        assert_eq!(named, expected);
        assert_eq!(p.seed(), Some(v1.seed));
        assert_eq!(p.trials(), Some(v1.trials));
        assert_eq!(p.transitions(), Some(v1.transitions));
        assert_eq!(v1.actions.len(), m.n_actions());
        for (a, w) in m.actions().iter().zip(&v1.actions) {
            assert_eq!(a.gamma().to_bits(), w.gamma.to_bits());
            assert_eq!(a.bias().to_bits(), w.bias.to_bits());
            assert_eq!(a.n_sv(), w.n_sv as usize);
            let sv: Vec<f32> =
                w.sv.chunks_exact(4)
                    .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                    .collect();
            let coef: Vec<f32> = w
                .coef
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                .collect();
            assert_eq!(bits(a.sv_values()), bits(sv.iter().copied()));
            assert_eq!(bits(a.coefs()), bits(coef.iter().copied()));
            compared += sv.len() + coef.len();
        }
        assert!(
            rest.is_empty(),
            "{} bytes after the version-1 body",
            rest.len()
        );
        return compared;
    }

    let head: Head<'_> = take(&mut rest, "head");
    assert_eq!(usize::from(head.dim), m.dim());
    assert_eq!(usize::from(head.n_actions), m.n_actions());
    assert_eq!(head.encoding, m.encoding().code());
    assert_eq!(head.world, m.world());
    assert_eq!(
        head.observation_names,
        m.observation_names().iter().collect::<Vec<_>>()
    );
    assert_eq!(
        head.action_names,
        m.action_names().iter().collect::<Vec<_>>()
    );
    let p = m.provenance();
    assert_eq!(head.method, p.method());
    assert_eq!(head.params, p.params().collect::<Vec<_>>());
    assert_eq!(head.seed, p.seed());
    assert_eq!(head.trials, p.trials());
    assert_eq!(head.transitions, p.transitions());
    let dim = m.dim();

    match m.encoding() {
        Encoding::F32 => {
            assert!(m.quantization().is_none());
            let heads: Vec<F32ActionHead> = (0..m.n_actions())
                .map(|_| take(&mut rest, "f32 action header"))
                .collect();
            take_padding(payload, &mut rest);
            for (a, h) in m.actions().iter().zip(&heads) {
                assert_eq!(a.gamma().to_bits(), h.gamma.to_bits());
                assert_eq!(a.bias().to_bits(), h.bias.to_bits());
                assert_eq!(a.n_sv(), h.n_sv as usize);
                // The rows, lane-major, each (sv_0..sv_{dim-1}, coef) as postcard f32s.
                let rows: Vec<f32> = (0..a.n_sv() * (dim + 1))
                    .map(|_| take::<f32>(&mut rest, "f32 data"))
                    .collect();
                let sv: Vec<f32> = a.sv_values().collect();
                let coef: Vec<f32> = a.coefs().collect();
                for i in 0..a.n_sv() {
                    let row = &rows[lane_major_position(a.n_sv(), i) * (dim + 1)..][..dim + 1];
                    assert_eq!(
                        bits(row[..dim].iter().copied()),
                        bits(sv[i * dim..][..dim].iter().copied())
                    );
                    assert_eq!(row[dim].to_bits(), coef[i].to_bits());
                }
                if let Some(aligned) = a.lane_major_rows() {
                    assert_eq!(bits(aligned.iter().copied()), bits(rows.iter().copied()));
                }
                compared += rows.len();
                take_padding(payload, &mut rest);
            }
        }
        Encoding::I16 => {
            let q = m.quantization().expect("an i16 model has a quantization");
            let qh: QuantHead = take(&mut rest, "quantization");
            assert_eq!(qh.gamma.to_bits(), q.gamma().to_bits());
            assert_eq!(qh.coef_frac, q.coef_frac());
            for j in 0..dim {
                let (o, m, e): (f32, f32, u8) = take(&mut rest, "dimension record");
                assert_eq!(o.to_bits(), q.offset(j).to_bits());
                assert_eq!(m.to_bits(), q.scale(j).to_bits());
                assert_eq!(e, q.exponent(j));
            }
            let n_sv: Vec<u32> = (0..m.n_actions())
                .map(|_| take(&mut rest, "i16 action header"))
                .collect();
            take_padding(payload, &mut rest);
            for (a, &n) in m.actions().iter().zip(&n_sv) {
                assert_eq!(a.n_sv(), n as usize);
                let bias = i64::from_le_bytes(take::<[u8; 8]>(&mut rest, "i16 bias"));
                assert_eq!(bias, a.bias_fixed());
                let values: Vec<i16> = (0..a.n_sv() * (dim + 1))
                    .map(|_| i16::from_le_bytes(take::<[u8; 2]>(&mut rest, "i16 data")))
                    .collect();
                let sv: Vec<f32> = a.sv_values().collect();
                let coef: Vec<f32> = a.coefs().collect();
                for (i, row) in values.chunks_exact(dim + 1).enumerate() {
                    for j in 0..dim {
                        assert_eq!(f32::from(row[j]), sv[i * dim + j]);
                    }
                    assert_eq!(f32::from(row[dim]), coef[i]);
                }
                compared += values.len() + 1;
                take_padding(payload, &mut rest);
            }
        }
    }
    assert!(
        rest.is_empty(),
        "{} bytes after the last data block",
        rest.len()
    );
    compared
}

fn bits(v: impl Iterator<Item = f32>) -> Vec<u32> {
    v.map(f32::to_bits).collect()
}

const COMMITTED: [&str; 7] = [
    "examples/nav-model.bin",
    "../firmware/models/default.bin",
    "../firmware/models/default-i16.bin",
    "../trainer/fixtures/paper-exact/learn-seed1-trials30.bin",
    "../docs/results/svm-seed1.bin",
    "../docs/results/svm-q-seed1.bin",
    "tests/data/v1-svm-seed1.bin",
];

#[test]
fn committed_model_files_decode_with_postcard_as_the_reader_reads_them() {
    for path in COMMITTED {
        let full = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
        let file = std::fs::read(&full).unwrap_or_else(|e| panic!("{full}: {e}"));
        let n = check_against_postcard(&file);
        assert!(n > 0, "{path}: no data values compared");
    }
}

/// A random i16 model of `dim` dimensions.
fn random_quantized(r: &mut svrl_core::SvrlRng, dim: usize, n_actions: usize) -> ModelSpec {
    let actions = (0..n_actions)
        .map(|_| {
            let n = below(r, 40) as usize;
            QuantizedActionSpec {
                bias: i64::from(r_i32(r)) * 1024,
                support_vectors: (0..n * dim).map(|_| r_i16(r)).collect(),
                coefs: (0..n).map(|_| r_i16(r)).collect(),
            }
        })
        .collect();
    let mut s = ModelSpec::new(dim, Vec::new());
    s.quantized = Some(QuantizedSpec {
        gamma: uniform_f32(r, 0.5, 4.0),
        coef_frac: below(r, 31) as u8,
        offsets: (0..dim).map(|_| uniform_f32(r, -2.0, 2.0)).collect(),
        scales: (0..dim).map(|_| uniform_f32(r, 100.0, 6000.0)).collect(),
        exponents: (0..dim).map(|_| 16 + below(r, 13) as u8).collect(),
        actions,
    });
    s
}

fn r_i16(r: &mut svrl_core::SvrlRng) -> i16 {
    below(r, 65_536) as i32 as i16
}

fn r_i32(r: &mut svrl_core::SvrlRng) -> i32 {
    below(r, u32::MAX) as i32
}

#[test]
fn generated_model_files_decode_with_postcard_as_the_reader_reads_them() {
    let mut r = rng(2024);
    for case in 0..60 {
        let dim = 1 + below(&mut r, 6) as usize;
        let n_actions = 1 + below(&mut r, 8) as usize;
        let mut spec = if case % 2 == 0 {
            random_spec(&mut r, dim, n_actions, |r, _| below(r, 50) as usize)
        } else {
            random_quantized(&mut r, dim, n_actions)
        };
        if case % 3 == 0 {
            spec.world = format!("world-{case}");
            spec.observation_names = (0..dim).map(|j| format!("x{j}")).collect();
            spec.action_names = (0..n_actions).map(|k| format!("a{k} é")).collect();
        }
        if case % 5 == 0 {
            spec.provenance = ProvenanceSpec {
                method: "svm-q".into(),
                params: vec![("alpha".into(), 0.25)],
                seed: None,
                trials: Some(case),
                transitions: None,
            };
        } else if case % 5 == 1 {
            spec.provenance = ProvenanceSpec::paper(&TrainParams::default());
        }
        let file = spec.to_bytes().expect("a valid spec encodes");
        check_against_postcard(&file);
    }
}

#[test]
fn the_writer_is_postcard_and_the_documented_layout() {
    // The postcard-based writer and the independent hand-written encoder of
    // the layout (tests/common) give the same bytes.
    let mut r = rng(7);
    for _ in 0..20 {
        let spec = random_spec(&mut r, 4, 4, |r, _| below(r, 30) as usize);
        assert_eq!(spec.to_bytes().unwrap(), wrap(&encode_spec(&spec)));
    }
}

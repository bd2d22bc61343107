//! Helpers shared by the integration tests: random model specs, independent
//! hand-written encoders of the version-1 and version-2 payloads (the
//! encoding rules spelled out byte by byte), and a header builder that fixes
//! up length and CRC around any payload so that content checks behind the
//! CRC are reached.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use svrl_core::SvrlRng;
use svrl_core::kernel::lane_major_position;
use svrl_core::model::{
    ActionSpec, HEADER_LEN, MAGIC, ModelSpec, PER_ACTION_VERSION, ProvenanceSpec, crc32,
};
use svrl_core::rng::{below, uniform_f32};
use svrl_core::{Model, TrainParams};

/// A seeded generator.
pub fn rng(seed: u64) -> SvrlRng {
    SvrlRng::seed_from_u64(seed)
}

/// A random action with `n_sv` support vectors of dimension `dim`:
/// SVs in [−2, 2], coefficients in [−10, 10], γ in [0.5, 5], bias in [−1, 1].
pub fn random_action(r: &mut SvrlRng, dim: usize, n_sv: usize) -> ActionSpec {
    ActionSpec {
        gamma: uniform_f32(r, 0.5, 5.0),
        bias: uniform_f32(r, -1.0, 1.0),
        support_vectors: (0..n_sv * dim).map(|_| uniform_f32(r, -2.0, 2.0)).collect(),
        coefs: (0..n_sv).map(|_| uniform_f32(r, -10.0, 10.0)).collect(),
    }
}

/// A random model: `n_actions` actions, each with `n_sv(action)` SVs.
pub fn random_spec(
    r: &mut SvrlRng,
    dim: usize,
    n_actions: usize,
    mut n_sv: impl FnMut(&mut SvrlRng, usize) -> usize,
) -> ModelSpec {
    let actions = (0..n_actions)
        .map(|k| {
            let n = n_sv(r, k);
            random_action(r, dim, n)
        })
        .collect();
    let params = TrainParams {
        seed: r.next_u64(),
        trials: below(r, 1000),
        transitions: below(r, 100_000),
        ..TrainParams::default()
    };
    ModelSpec::new(dim, actions).with_provenance(ProvenanceSpec::paper(&params))
}

/// A navigation-sized model (dim 4, 4 actions, 0..max_sv SVs each).
pub fn nav_spec(seed: u64, max_sv: u32) -> ModelSpec {
    let mut r = rng(seed);
    random_spec(&mut r, 4, 4, |r, _| below(r, max_sv + 1) as usize)
}

/// A model whose actions have no support vectors: decision `k` is `biases[k]`.
pub fn constant_spec(dim: usize, biases: &[f32]) -> ModelSpec {
    let actions = biases
        .iter()
        .map(|&bias| ActionSpec {
            gamma: 1.0,
            bias,
            support_vectors: Vec::new(),
            coefs: Vec::new(),
        })
        .collect();
    ModelSpec::new(dim, actions)
}

/// A random observation with components in [−3, 3].
pub fn random_obs(r: &mut SvrlRng, dim: usize) -> Vec<f32> {
    (0..dim).map(|_| uniform_f32(r, -3.0, 3.0)).collect()
}

/// The 16-byte header of format version 2 + `payload`, with correct length
/// and CRC.
pub fn wrap(payload: &[u8]) -> Vec<u8> {
    wrap_with(MAGIC, PER_ACTION_VERSION, 0, payload)
}

/// The 16-byte header of format version 1 + `payload`, with correct length
/// and CRC.
pub fn wrap_v1(payload: &[u8]) -> Vec<u8> {
    wrap_with(MAGIC, 1, 0, payload)
}

/// The format version in `file`'s header.
pub fn version_of(file: &[u8]) -> u16 {
    u16::from_le_bytes([file[4], file[5]])
}

/// A file with the given header fields and correct length and CRC.
pub fn wrap_with(magic: [u8; 4], version: u16, flags: u16, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&magic);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&u32::try_from(payload.len()).unwrap().to_le_bytes());
    out.extend_from_slice(&crc32(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// The payload of a model file (everything after the header).
pub fn payload(file: &[u8]) -> &[u8] {
    &file[HEADER_LEN..]
}

/// Applies `f` to the payload of `file` and rebuilds header (same version)
/// and CRC around it.
pub fn mutate_payload(file: &[u8], f: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut p = payload(file).to_vec();
    f(&mut p);
    wrap_with(MAGIC, version_of(file), 0, &p)
}

/// Replaces the first occurrence of the 4 bytes of `from` in the payload of
/// `file` by those of `to` (panics if `from` does not occur), fixing the CRC.
pub fn replace_f32(file: &[u8], from: f32, to: f32) -> Vec<u8> {
    mutate_payload(file, |p| {
        let needle = from.to_le_bytes();
        let at = p
            .windows(4)
            .position(|w| w == needle)
            .unwrap_or_else(|| panic!("{from} not found in payload"));
        p[at..at + 4].copy_from_slice(&to.to_le_bytes());
    })
}

/// One action as raw wire fields, so that inconsistent content can be encoded.
#[derive(Debug, Clone)]
pub struct RawAction {
    pub gamma: f32,
    pub bias: f32,
    pub n_sv: u32,
    pub sv: Vec<u8>,
    pub coef: Vec<u8>,
}

impl RawAction {
    /// The wire fields of a well-formed action.
    pub fn from_spec(a: &ActionSpec) -> Self {
        Self {
            gamma: a.gamma,
            bias: a.bias,
            n_sv: u32::try_from(a.coefs.len()).unwrap(),
            sv: le_bytes(&a.support_vectors),
            coef: le_bytes(&a.coefs),
        }
    }
}

/// Little-endian bytes of a float slice.
pub fn le_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Postcard's unsigned varint (LEB128, 7 bits per byte, low group first).
pub fn push_varint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// Number of bytes of a varint.
pub fn varint_len(v: u64) -> usize {
    let mut out = Vec::new();
    push_varint(&mut out, v);
    out.len()
}

/// Postcard encoding of [`TrainParams`]: five f32 LE, then varints.
pub fn encode_params(out: &mut Vec<u8>, p: &TrainParams) {
    for f in [p.sigma_value, p.sigma_gen, p.c, p.epsilon, p.d_th] {
        out.extend_from_slice(&f.to_le_bytes());
    }
    push_varint(out, u64::from(p.l));
    push_varint(out, u64::from(p.m));
    push_varint(out, p.seed);
    push_varint(out, u64::from(p.trials));
    push_varint(out, u64::from(p.transitions));
}

/// Postcard encoding of a model body, written out by hand (independent of
/// the crate's serde structs): `dim: u8`, params, `varint(count)`, then per
/// action `gamma, bias: f32 LE, n_sv: varint, sv: varint len + bytes,
/// coef: varint len + bytes`.
pub fn encode_body(dim: u8, params: &TrainParams, actions: &[RawAction]) -> Vec<u8> {
    let mut out = vec![dim];
    encode_params(&mut out, params);
    push_varint(&mut out, actions.len() as u64);
    for a in actions {
        out.extend_from_slice(&a.gamma.to_le_bytes());
        out.extend_from_slice(&a.bias.to_le_bytes());
        push_varint(&mut out, u64::from(a.n_sv));
        push_varint(&mut out, a.sv.len() as u64);
        out.extend_from_slice(&a.sv);
        push_varint(&mut out, a.coef.len() as u64);
        out.extend_from_slice(&a.coef);
    }
    out
}

/// The hand-encoded version-1 payload of a spec's actions with `params`.
pub fn encode_spec_v1(spec: &ModelSpec, params: &TrainParams) -> Vec<u8> {
    let raw: Vec<RawAction> = spec.actions.iter().map(RawAction::from_spec).collect();
    encode_body(u8::try_from(spec.dim).unwrap(), params, &raw)
}

fn push_str(out: &mut Vec<u8>, s: &str) {
    push_varint(out, s.len() as u64);
    out.extend_from_slice(s.as_bytes());
}

fn push_opt(out: &mut Vec<u8>, v: Option<u64>) {
    match v {
        None => out.push(0),
        Some(v) => {
            out.push(1);
            push_varint(out, v);
        }
    }
}

fn pad4(out: &mut Vec<u8>) {
    while !out.len().is_multiple_of(4) {
        out.push(0);
    }
}

/// The hand-encoded version-2 payload of a spec (must equal the writer's):
/// the field order of the format documentation, byte by byte.
pub fn encode_spec(spec: &ModelSpec) -> Vec<u8> {
    let q = spec.quantized.as_ref();
    let n_actions = q.map_or(spec.actions.len(), |q| q.actions.len());
    let mut out = vec![spec.dim as u8, n_actions as u8, u8::from(q.is_some())];
    push_str(&mut out, &spec.world);
    for names in [&spec.observation_names, &spec.action_names] {
        push_varint(&mut out, names.len() as u64);
        for n in names {
            push_str(&mut out, n);
        }
    }
    let p = &spec.provenance;
    push_str(&mut out, &p.method);
    push_varint(&mut out, p.params.len() as u64);
    for (n, v) in &p.params {
        push_str(&mut out, n);
        out.extend_from_slice(&v.to_le_bytes());
    }
    push_opt(&mut out, p.seed);
    push_opt(&mut out, p.trials.map(u64::from));
    push_opt(&mut out, p.transitions.map(u64::from));
    let mut blocks: Vec<Vec<u8>> = Vec::new();
    match q {
        None => {
            for a in &spec.actions {
                out.extend_from_slice(&a.gamma.to_le_bytes());
                out.extend_from_slice(&a.bias.to_le_bytes());
                let n = a.coefs.len();
                push_varint(&mut out, n as u64);
                let d = spec.dim;
                let mut rows = vec![0f32; n * (d + 1)];
                for i in 0..n {
                    let at = lane_major_position(n, i) * (d + 1);
                    rows[at..at + d].copy_from_slice(&a.support_vectors[i * d..(i + 1) * d]);
                    rows[at + d] = a.coefs[i];
                }
                blocks.push(le_bytes(&rows));
            }
        }
        Some(q) => {
            out.extend_from_slice(&q.gamma.to_le_bytes());
            out.push(q.coef_frac);
            for ((o, m), e) in q.offsets.iter().zip(&q.scales).zip(&q.exponents) {
                out.extend_from_slice(&o.to_le_bytes());
                out.extend_from_slice(&m.to_le_bytes());
                out.push(*e);
            }
            for a in &q.actions {
                push_varint(&mut out, a.coefs.len() as u64);
                let mut b = a.bias.to_le_bytes().to_vec();
                for (row, c) in a.support_vectors.chunks_exact(spec.dim).zip(&a.coefs) {
                    for v in row.iter().chain([c]) {
                        b.extend_from_slice(&v.to_le_bytes());
                    }
                }
                blocks.push(b);
            }
        }
    }
    pad4(&mut out);
    for b in blocks {
        out.extend_from_slice(&b);
        pad4(&mut out);
    }
    out
}

/// Checks what a loaded model must guarantee for an arbitrary observation:
/// never a panic; an `ObservationError` exactly when the observation is
/// invalid; otherwise one finite value per action. Policies must pick a
/// valid action or report the same error.
pub fn check_loaded_model(model: &Model<'_>, x: &[f32], seed: u64) {
    use svrl_core::ObservationError;
    use svrl_core::kernel::OBSERVATION_LIMIT;
    use svrl_core::policy::{self, Policy};

    let expected_err = if x.len() != model.dim() {
        Some(ObservationError::WrongLength {
            found: x.len(),
            expected: model.dim(),
        })
    } else {
        x.iter().enumerate().find_map(|(index, &value)| {
            if !value.is_finite() {
                Some(ObservationError::NotFinite { index })
            } else if value.abs() > OBSERVATION_LIMIT {
                Some(ObservationError::OutOfRange { index, value })
            } else {
                None
            }
        })
    };
    let got = model.decisions(x);
    match (expected_err, got) {
        (Some(e), Err(g)) => assert_eq!(e, g, "x = {x:?}"),
        (None, Ok(v)) => {
            assert_eq!(v.as_slice().len(), model.n_actions());
            for (k, d) in v.as_slice().iter().enumerate() {
                assert!(d.is_finite(), "action {k}: decision {d} at {x:?}");
            }
        }
        (e, g) => panic!("x = {x:?}: expected {e:?}, got {g:?}"),
    }
    let mut r = rng(seed);
    for p in [Policy::Greedy, Policy::Paper { epsilon: 0.3 }] {
        match policy::select(p, Some(model), model.n_actions(), x, &mut r) {
            Ok(d) => {
                assert!(expected_err.is_none());
                assert!(d.action < model.n_actions());
            }
            Err(e) => assert_eq!(Some(e), expected_err),
        }
    }
}

//! The host-side writer: owned data in, model file bytes out (always
//! the newest format version).
use alloc::string::{String, ToString};
use alloc::vec::Vec;

use super::*;
use crate::{MAX_ACTIONS, MAX_DIM, fixed, kernel};

/// One action's f32 decision function in owned form, for writing.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSpec {
    /// Kernel γ.
    pub gamma: f32,
    /// Bias b.
    pub bias: f32,
    /// Support vectors, row-major, `n_sv · dim` values.
    pub support_vectors: Vec<f32>,
    /// Coefficients `α_i y_i`, `n_sv` values.
    pub coefs: Vec<f32>,
}

/// One quantized action in owned form (see [`crate::fixed`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct QuantizedActionSpec {
    /// Bias in units of `2^−(F+16)`.
    pub bias: i64,
    /// Support vectors in kernel units, row-major, `n_sv · dim` values.
    pub support_vectors: Vec<i16>,
    /// Coefficients in units of `2^−F`, `n_sv` values.
    pub coefs: Vec<i16>,
}

/// A quantized model's data in owned form.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantizedSpec {
    /// The kernel γ all actions share.
    pub gamma: f32,
    /// Fraction bits `F` of the coefficients (≤ 30).
    pub coef_frac: u8,
    /// Per-dimension offsets `o_j`, `dim` values.
    pub offsets: Vec<f32>,
    /// Per-dimension scales `s_j = √γ·2^(E_j/2)` (kernel units per
    /// observation unit), `dim` values.
    pub scales: Vec<f32>,
    /// Per-dimension exponents `E_j` in half-bits (the smallest
    /// 16..=28, the others at most 31 above it), `dim` values.
    pub exponents: Vec<u8>,
    /// Per-action data.
    pub actions: Vec<QuantizedActionSpec>,
}

/// How a model was made, in owned form.
#[derive(Debug, Clone, PartialEq)]
pub struct ProvenanceSpec {
    /// The learning method (`"paper"`, …).
    pub method: String,
    /// The method's parameters as `(name, value)` pairs.
    pub params: Vec<(String, f32)>,
    /// The learning run's seed, if known.
    pub seed: Option<u64>,
    /// Trials run, if known.
    pub trials: Option<u32>,
    /// Transitions in the training data, if known.
    pub transitions: Option<u32>,
}

impl ProvenanceSpec {
    /// Nothing known: method `"unknown"`, no parameters.
    pub fn unknown() -> Self {
        Self {
            method: "unknown".to_string(),
            params: Vec::new(),
            seed: None,
            trials: None,
            transitions: None,
        }
    }

    /// The paper mode with its parameters; seed, trials and transitions
    /// as `p` records them.
    pub fn paper(p: &TrainParams) -> Self {
        Self {
            method: PAPER_METHOD.to_string(),
            params: p.named().iter().map(|&(n, v)| (n.to_string(), v)).collect(),
            seed: Some(p.seed),
            trials: Some(p.trials),
            transitions: Some(p.transitions),
        }
    }
}

impl From<&Provenance<'_>> for ProvenanceSpec {
    fn from(p: &Provenance<'_>) -> Self {
        Self {
            method: p.method().to_string(),
            params: p.params().map(|(n, v)| (n.to_string(), v)).collect(),
            seed: p.seed(),
            trials: p.trials(),
            transitions: p.transitions(),
        }
    }
}

/// A whole model in owned form, for writing.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    /// Observation dimension.
    pub dim: usize,
    /// The world the model was trained on.
    pub world: String,
    /// One name per observation dimension, or none.
    pub observation_names: Vec<String>,
    /// One name per action, or none.
    pub action_names: Vec<String>,
    /// How the model was made.
    pub provenance: ProvenanceSpec,
    /// Per-action f32 decision functions (for a quantized model, the
    /// dequantized values, which [`ModelSpec::to_bytes`] does not write).
    pub actions: Vec<ActionSpec>,
    /// `Some`: the model is written as i16 from this data.
    pub quantized: Option<QuantizedSpec>,
    /// How [`ModelSpec::to_bytes`] lays out the support vectors (per
    /// action by default; [`ModelSpec::with_layout`]).
    pub layout: Layout,
    /// `Some`: the input scale `w_j` of each component (the support
    /// vectors, and the quantization, are in units of `w_j·x_j`).
    pub input_scale: Option<Vec<f32>>,
}

impl ModelSpec {
    /// An f32 model of the navigation world with unknown provenance and
    /// no names.
    pub fn new(dim: usize, actions: Vec<ActionSpec>) -> Self {
        Self {
            dim,
            world: NAVIGATION.to_string(),
            observation_names: Vec::new(),
            action_names: Vec::new(),
            provenance: ProvenanceSpec::unknown(),
            actions,
            quantized: None,
            layout: Layout::PerAction,
            input_scale: None,
        }
    }

    /// The same model with provenance `p`.
    pub fn with_provenance(mut self, p: ProvenanceSpec) -> Self {
        self.provenance = p;
        self
    }

    /// The encoding [`ModelSpec::to_bytes`] writes.
    pub fn encoding(&self) -> Encoding {
        if self.quantized.is_some() {
            Encoding::I16
        } else {
            Encoding::F32
        }
    }

    /// Encodes the model file: format version 2 for
    /// [`Layout::PerAction`], 3 for [`Layout::SharedBasis`] (every action
    /// must then have the same support vectors and γ as action 0, else
    /// [`ModelError::NotSharedBasis`]). The result passes every check of
    /// [`Model::from_bytes`], which is run on it before returning.
    pub fn to_bytes(&self) -> Result<Vec<u8>, ModelError> {
        let dim = u8::try_from(self.dim)
            .ok()
            .filter(|&d| d != 0 && usize::from(d) <= MAX_DIM)
            .ok_or(ModelError::BadDimension { dim: self.dim })?;
        let n_actions = match &self.quantized {
            Some(q) => q.actions.len(),
            None => self.actions.len(),
        };
        let count = u8::try_from(n_actions)
            .ok()
            .filter(|&c| usize::from(c) <= MAX_ACTIONS)
            .ok_or(ModelError::BadActionCount { count: n_actions })?;
        let pr = &self.provenance;
        let mut data: Vec<wire::Block> = Vec::new();
        let mut heads: Vec<wire::ActionHead> = Vec::new();
        let quantization = match &self.quantized {
            None => {
                for (k, a) in self.actions.iter().enumerate() {
                    heads.push(wire::ActionHead::F32 {
                        gamma: a.gamma,
                        bias: a.bias,
                        n_sv: sv_count(a.coefs.len())?,
                    });
                    data.push(wire::Block::F32(lane_major_values(k, a, self.dim)?));
                }
                None
            }
            Some(q) => {
                for len in [q.offsets.len(), q.scales.len(), q.exponents.len()] {
                    if len != self.dim {
                        return Err(ModelError::BadDimension { dim: len });
                    }
                }
                for (k, a) in q.actions.iter().enumerate() {
                    heads.push(wire::ActionHead::I16 {
                        n_sv: sv_count(a.coefs.len())?,
                    });
                    data.push(wire::Block::I16(i16_rows(k, a, self.dim)?));
                }
                let dims: Vec<(f32, f32, u8)> = q
                    .offsets
                    .iter()
                    .zip(&q.scales)
                    .zip(&q.exponents)
                    .map(|((&o, &m), &e)| (o, m, e))
                    .collect();
                Some(wire::Quantization {
                    gamma: q.gamma,
                    coef_frac: q.coef_frac,
                    dims,
                })
            }
        };
        let head = wire::Head {
            dim,
            n_actions: count,
            encoding: self.encoding().code(),
            layout: wire::Fixed(match self.layout {
                Layout::PerAction => &[],
                Layout::SharedBasis => &[SHARED_BASIS_CODE],
            }),
            world: &self.world,
            observation_names: self.observation_names.iter().map(String::as_str).collect(),
            action_names: self.action_names.iter().map(String::as_str).collect(),
            method: &pr.method,
            params: pr.params.iter().map(|(n, v)| (n.as_str(), *v)).collect(),
            seed: pr.seed,
            trials: pr.trials,
            transitions: pr.transitions,
        };
        // The payload: postcard's encoding of each part in turn, the
        // zero padding after the headers and after every data block as
        // fixed-size fields (a tuple of zero bytes).
        let mut p = wire::encode(&head)?;
        let mut flags = 0u16;
        if let Some(w) = &self.input_scale {
            if w.len() != self.dim {
                return Err(ModelError::BadDimension { dim: w.len() });
            }
            if !w.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(ModelError::BadInputScale);
            }
            flags |= FLAG_INPUT_SCALE;
            p.extend(wire::encode(&(head.dim, wire::Fixed(w)))?);
        }
        if let Some(q) = &quantization {
            p.extend(wire::encode(q)?);
        }
        if self.layout == Layout::SharedBasis {
            let (head, block) = self.shared_parts(count)?;
            heads.clear();
            data = vec![block];
            p.extend(head);
        }
        p.extend(wire::encode(&wire::Fixed(&heads))?);
        wire::pad4(&mut p)?;
        for block in &data {
            p.extend(wire::encode(block)?);
            wire::pad4(&mut p)?;
        }
        let len = u32::try_from(p.len()).map_err(|_| ModelError::TooLarge)?;
        let mut out = Vec::with_capacity(HEADER_LEN + p.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&self.layout.version().to_le_bytes());
        out.extend_from_slice(&flags.to_le_bytes());
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&crc32(&p).to_le_bytes());
        out.extend_from_slice(&p);
        Model::from_bytes(&out)?;
        Ok(out)
    }
}

impl ModelSpec {
    /// The same model written with layout `layout`.
    pub fn with_layout(mut self, layout: Layout) -> Self {
        self.layout = layout;
        self
    }

    /// Whether every action has the same support vectors (bit for bit) and
    /// γ as action 0, so that the model can be written with
    /// [`Layout::SharedBasis`] (for a quantized model: the same integer
    /// support vectors).
    pub fn can_share_basis(&self) -> bool {
        self.shared_mismatch().is_none()
    }

    /// The first action whose support set or γ differs from action 0's.
    fn shared_mismatch(&self) -> Option<usize> {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        match &self.quantized {
            Some(q) => {
                let first = q.actions.first()?;
                q.actions
                    .iter()
                    .position(|a| a.support_vectors != first.support_vectors)
            }
            None => {
                let first = self.actions.first()?;
                let sv = bits(&first.support_vectors);
                self.actions.iter().position(|a| {
                    a.gamma.to_bits() != first.gamma.to_bits() || bits(&a.support_vectors) != sv
                })
            }
        }
    }

    /// The version-3 headers after the quantization, and the one data block.
    fn shared_parts(&self, count: u8) -> Result<(Vec<u8>, wire::Block), ModelError> {
        if let Some(action) = self.shared_mismatch() {
            return Err(ModelError::NotSharedBasis { action });
        }
        let dim = self.dim;
        let a = usize::from(count);
        match &self.quantized {
            None => {
                let first = self.actions.first();
                let gamma = first.map_or(1.0, |f| f.gamma);
                let sv: &[f32] = first.map_or(&[], |f| &f.support_vectors);
                let n = first.map_or(0, |f| f.coefs.len());
                check_lengths(
                    self.actions
                        .iter()
                        .map(|x| (x.support_vectors.len(), x.coefs.len())),
                    n,
                    dim,
                    4,
                )?;
                let biases: Vec<f32> = self.actions.iter().map(|x| x.bias).collect();
                let head = wire::encode(&(gamma, sv_count(n)?, wire::Fixed(&biases)))?;
                let mut out = Vec::with_capacity(n * (dim + a));
                for lane in 0..kernel::LANES {
                    for i in (lane..n).step_by(kernel::LANES) {
                        out.extend(sv.iter().skip(i * dim).take(dim));
                        out.extend(
                            self.actions
                                .iter()
                                .map(|x| x.coefs.get(i).copied().unwrap_or(0.0)),
                        );
                    }
                }
                Ok((head, wire::Block::F32(out)))
            }
            Some(q) => {
                let first = q.actions.first();
                let sv: &[i16] = first.map_or(&[], |f| &f.support_vectors);
                let n = first.map_or(0, |f| f.coefs.len());
                check_lengths(
                    q.actions
                        .iter()
                        .map(|x| (x.support_vectors.len(), x.coefs.len())),
                    n,
                    dim,
                    2,
                )?;
                let biases: Vec<i64> = q.actions.iter().map(|x| x.bias).collect();
                let head = wire::encode(&(sv_count(n)?, wire::Fixed(&biases)))?;
                let mut rows = Vec::with_capacity(n * (dim + a));
                for i in 0..n {
                    rows.extend(sv.iter().skip(i * dim).take(dim).map(|v| v.to_le_bytes()));
                    rows.extend(
                        q.actions
                            .iter()
                            .map(|x| x.coefs.get(i).copied().unwrap_or(0).to_le_bytes()),
                    );
                }
                Ok((head, wire::Block::I16Shared(rows)))
            }
        }
    }
}

/// Every action's `(support-vector values, coefficients)` counts agree with
/// `n` support vectors in dimension `dim` (values of `size` bytes).
fn check_lengths(
    lens: impl Iterator<Item = (usize, usize)>,
    n: usize,
    dim: usize,
    size: usize,
) -> Result<(), ModelError> {
    for (action, (svs, coefs)) in lens.enumerate() {
        if svs != n * dim {
            return Err(ModelError::SupportVectorLength {
                action,
                bytes: size * svs,
                expected: size * n * dim,
            });
        }
        if coefs != n {
            return Err(ModelError::CoefficientLength {
                action,
                bytes: size * coefs,
                expected: size * n,
            });
        }
    }
    Ok(())
}

/// A support-vector count as the `u32` varint of the action headers.
fn sv_count(n: usize) -> Result<u32, ModelError> {
    u32::try_from(n).map_err(|_| ModelError::TooLarge)
}

/// An f32 action's rows `(sv, coef)` in the lane-major order of
/// [`kernel::lane_len`], as one list of values.
fn lane_major_values(k: usize, a: &ActionSpec, dim: usize) -> Result<Vec<f32>, ModelError> {
    let n = a.coefs.len();
    if a.support_vectors.len() != n * dim {
        return Err(ModelError::SupportVectorLength {
            action: k,
            bytes: 4 * a.support_vectors.len(),
            expected: 4 * n * dim,
        });
    }
    let rows: Vec<(&[f32], f32)> = a
        .support_vectors
        .chunks_exact(dim)
        .zip(a.coefs.iter().copied())
        .collect();
    let mut out = Vec::with_capacity(n * (dim + 1));
    for lane in 0..kernel::LANES {
        for (sv, c) in rows.iter().skip(lane).step_by(kernel::LANES) {
            out.extend(sv.iter().chain(core::iter::once(c)));
        }
    }
    Ok(out)
}

/// An i16 action's data block: the bias, then its rows `(v, c)` in
/// index order.
fn i16_rows(k: usize, a: &QuantizedActionSpec, dim: usize) -> Result<wire::I16Block, ModelError> {
    let n = a.coefs.len();
    if a.support_vectors.len() != n * dim {
        return Err(ModelError::SupportVectorLength {
            action: k,
            bytes: 2 * a.support_vectors.len(),
            expected: 2 * n * dim,
        });
    }
    let mut rows = Vec::with_capacity(n * (dim + 1));
    for (row, &c) in a.support_vectors.chunks_exact(dim.max(1)).zip(&a.coefs) {
        rows.extend(
            row.iter()
                .chain(core::iter::once(&c))
                .map(|v| v.to_le_bytes()),
        );
    }
    Ok(wire::I16Block {
        bias: a.bias.to_le_bytes(),
        rows,
    })
}

/// The payload's parts as serde types, encoded by `postcard`: the
/// layout of the module docs is exactly postcard's encoding of these, in
/// order (`Head`, the `Quantization` of an i16 model, the action
/// headers, then padding and the data blocks). What postcard has no
/// native form for is written as fixed-size fields, which postcard
/// encodes as their bytes with no length: the padding (a tuple of zero
/// bytes), the f32 data (a tuple of f32, 4 bytes LE each) and the i16
/// data (the bias and each value as LE byte arrays, since postcard's own
/// integers are varints and the chip reads the data in place).
pub(super) mod wire {
    use alloc::vec::Vec;
    use serde::ser::{Serialize, SerializeTuple, Serializer};

    use super::ModelError;

    /// Everything before the quantization and the action headers.
    #[derive(serde::Serialize)]
    pub struct Head<'a> {
        pub dim: u8,
        pub n_actions: u8,
        pub encoding: u8,
        /// Version 3's layout byte; nothing in version 2.
        pub layout: Fixed<'a, u8>,
        pub world: &'a str,
        pub observation_names: Vec<&'a str>,
        pub action_names: Vec<&'a str>,
        pub method: &'a str,
        pub params: Vec<(&'a str, f32)>,
        pub seed: Option<u64>,
        pub trials: Option<u32>,
        pub transitions: Option<u32>,
    }

    /// An i16 model's common parameters (`dim` records of offset,
    /// scale and exponent, no count).
    pub struct Quantization {
        pub gamma: f32,
        pub coef_frac: u8,
        pub dims: Vec<(f32, f32, u8)>,
    }

    impl Serialize for Quantization {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            (self.gamma, self.coef_frac, Fixed(&self.dims)).serialize(s)
        }
    }

    /// One action's header (the variant is the file's encoding, not a
    /// tag: it serialises as its fields only).
    pub enum ActionHead {
        F32 { gamma: f32, bias: f32, n_sv: u32 },
        I16 { n_sv: u32 },
    }

    impl Serialize for ActionHead {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            match *self {
                Self::F32 { gamma, bias, n_sv } => (gamma, bias, n_sv).serialize(s),
                Self::I16 { n_sv } => (n_sv,).serialize(s),
            }
        }
    }

    /// An i16 action's data block.
    #[derive(serde::Serialize)]
    pub struct I16Block {
        pub bias: [u8; 8],
        pub rows: Vec<[u8; 2]>,
    }

    /// One action's data block (or a shared-basis model's one block),
    /// serialised without a length or tag.
    pub enum Block {
        F32(Vec<f32>),
        I16(I16Block),
        I16Shared(Vec<[u8; 2]>),
    }

    impl Serialize for Block {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            match self {
                Self::F32(v) => Fixed(v).serialize(s),
                Self::I16(b) => {
                    let mut t = s.serialize_tuple(2)?;
                    t.serialize_element(&b.bias)?;
                    t.serialize_element(&Fixed(&b.rows))?;
                    t.end()
                }
                Self::I16Shared(rows) => Fixed(rows).serialize(s),
            }
        }
    }

    /// A run of values whose count the reader knows from earlier
    /// fields: a tuple, which postcard writes without a length.
    pub struct Fixed<'a, T>(pub &'a [T]);

    impl<T: Serialize> Serialize for Fixed<'_, T> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut t = s.serialize_tuple(self.0.len())?;
            for v in self.0 {
                t.serialize_element(v)?;
            }
            t.end()
        }
    }

    /// `value` in postcard's encoding.
    pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, ModelError> {
        postcard::to_allocvec(value).map_err(|_| ModelError::TooLarge)
    }

    /// Appends the zero padding up to the next multiple of 4 of the
    /// file offset (the 16-byte header keeps payload and file offsets
    /// congruent), as a tuple of zero bytes.
    pub fn pad4(out: &mut Vec<u8>) -> Result<(), ModelError> {
        let zeros = [0u8; 3];
        let pad = zeros.get(..(4 - out.len() % 4) % 4).unwrap_or(&[]);
        out.extend(encode(&Fixed(pad))?);
        Ok(())
    }
}

impl Model<'_> {
    /// The model in owned form (e.g. to edit and write again). For a
    /// quantized model, `actions` holds the dequantized values (support
    /// vectors `o_j + v/s_j`, coefficients `c·2^−F`, bias `b·2^−(F+16)`)
    /// and `quantized` the exact integers.
    pub fn to_spec(&self) -> ModelSpec {
        let names = |n: Names<'_>| n.iter().map(ToString::to_string).collect();
        let quantized = self.quantization.as_ref().map(|q| QuantizedSpec {
            gamma: q.gamma,
            coef_frac: q.coef_frac,
            offsets: (0..self.dim).map(|j| q.offset(j)).collect(),
            scales: (0..self.dim).map(|j| q.scale(j)).collect(),
            exponents: (0..self.dim).map(|j| q.exponent(j)).collect(),
            actions: self
                .actions
                .iter()
                .map(|a| QuantizedActionSpec {
                    bias: a.bias_fixed(),
                    support_vectors: a.sv_values().map(|v| v as i16).collect(),
                    coefs: a.coefs().map(|v| v as i16).collect(),
                })
                .collect(),
        });
        let actions = self
            .actions
            .iter()
            .map(|a| match &self.quantization {
                None => ActionSpec {
                    gamma: a.gamma,
                    bias: a.bias,
                    support_vectors: a.sv_values().collect(),
                    coefs: a.coefs().collect(),
                },
                Some(q) => {
                    let dim = self.dim;
                    let coef_scale = fixed::fixed_to_f32(1, u32::from(q.coef_frac));
                    ActionSpec {
                        gamma: q.gamma,
                        bias: a.bias,
                        support_vectors: a
                            .sv_values()
                            .enumerate()
                            .map(|(i, v)| q.offset(i % dim) + v / q.scale(i % dim))
                            .collect(),
                        coefs: a.coefs().map(|c| c * coef_scale).collect(),
                    }
                }
            })
            .collect();
        ModelSpec {
            dim: self.dim,
            world: self.world.to_string(),
            observation_names: names(self.observation_names),
            action_names: names(self.action_names),
            provenance: ProvenanceSpec::from(&self.provenance),
            actions,
            quantized,
            layout: self.layout(),
            input_scale: self
                .has_input_scale()
                .then(|| (0..self.dim).map(|j| self.input_scale(j)).collect()),
        }
    }
}

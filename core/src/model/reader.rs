//! The loader: [`Model::from_bytes`] checks a file once (header, CRC,
//! structure, names, values) and keeps typed views of its bytes; the
//! decisions of a loaded model cannot fail except on an invalid observation.

use super::action::{
    ActionSvm, Data, I16_BIAS_BYTES, SharedBasis, i16_block_bias, shared_f32, shared_fixed,
};
use super::cursor::{Cursor, Names, read_names};
use super::provenance::{ParamSource, Provenance};
use super::quantization::{quantize, read_quantization};
use super::*;
use crate::kernel::{self, ObservationError};
use crate::{MAX_ACTIONS, MAX_DIM, fixed};

/// A loaded model: per-action decision functions borrowed from the bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<'a> {
    pub(super) version: u16,
    pub(super) dim: usize,
    pub(super) encoding: Encoding,
    pub(super) world: &'a str,
    pub(super) observation_names: Names<'a>,
    pub(super) action_names: Names<'a>,
    pub(super) provenance: Provenance<'a>,
    pub(super) quantization: Option<Quantization<'a>>,
    /// `dim` f32 LE input scales, if the file has them.
    pub(super) input_scale: Option<&'a [u8]>,
    pub(super) actions: heapless::Vec<ActionSvm<'a>, MAX_ACTIONS>,
}

impl<'a> Model<'a> {
    /// Loads a model from its file bytes without copying or allocating.
    ///
    /// ```
    /// use svrl_core::{Model, ModelError};
    ///
    /// // In firmware, the file sits in flash: `include_bytes!` of a model
    /// // written by `trainer learn` (here the crate's example model).
    /// static MODEL: &[u8] =
    ///     include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/nav-model.bin"));
    /// let model = Model::from_bytes(MODEL)?;
    /// assert_eq!((model.dim(), model.n_actions()), (4, 4));
    /// let g = model.decisions(&[1.2, 0.3, 0.7, -1.1])?;
    /// assert_eq!(g.as_slice().len(), 4);
    ///
    /// // Every check happens here, once: a damaged file is an error, never a panic.
    /// assert_eq!(Model::from_bytes(b"SVRL"), Err(ModelError::TooShort { len: 4 }));
    /// let mut corrupt = MODEL.to_vec();
    /// corrupt[100] ^= 1;
    /// assert!(matches!(Model::from_bytes(&corrupt), Err(ModelError::CrcMismatch { .. })));
    /// # Ok::<(), Box<dyn core::error::Error>>(())
    /// ```
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, ModelError> {
        let (header, payload) = bytes
            .split_first_chunk::<HEADER_LEN>()
            .ok_or(ModelError::TooShort { len: bytes.len() })?;
        let [
            m0,
            m1,
            m2,
            m3,
            v0,
            v1,
            f0,
            f1,
            l0,
            l1,
            l2,
            l3,
            c0,
            c1,
            c2,
            c3,
        ] = *header;
        if [m0, m1, m2, m3] != MAGIC {
            return Err(ModelError::BadMagic);
        }
        let version = u16::from_le_bytes([v0, v1]);
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(ModelError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let flags = u16::from_le_bytes([f0, f1]);
        let known = if cfg!(feature = "input-scale") && version >= 2 {
            FLAG_INPUT_SCALE
        } else {
            0
        };
        if flags & !known != 0 {
            return Err(ModelError::UnknownFlags { flags });
        }
        let declared = u32::from_le_bytes([l0, l1, l2, l3]);
        if usize::try_from(declared).ok() != Some(payload.len()) {
            return Err(ModelError::LengthMismatch {
                declared,
                actual: payload.len(),
            });
        }
        let stored = u32::from_le_bytes([c0, c1, c2, c3]);
        let computed = crc32(payload);
        if stored != computed {
            return Err(ModelError::CrcMismatch { stored, computed });
        }
        let mut c = Cursor { rest: payload };
        let model = if version == 1 {
            Self::read_v1(&mut c)?
        } else {
            Self::read_v2(
                &mut c,
                payload.len(),
                version,
                cfg!(feature = "input-scale") && flags & FLAG_INPUT_SCALE != 0,
            )?
        };
        if !c.rest.is_empty() {
            return Err(ModelError::TrailingBytes {
                count: c.rest.len(),
            });
        }
        Ok(model)
    }

    pub(super) fn read_v1(c: &mut Cursor<'a>) -> Result<Self, ModelError> {
        let dim = check_dim(c.u8()?)?;
        let p = TrainParams {
            sigma_value: c.f32()?,
            sigma_gen: c.f32()?,
            c: c.f32()?,
            epsilon: c.f32()?,
            d_th: c.f32()?,
            l: c.u32()?,
            m: c.u32()?,
            seed: c.varint(64)?,
            trials: c.u32()?,
            transitions: c.u32()?,
        };
        let count = c.len()?;
        check_action_count(count)?;
        if !p.named().iter().all(|(_, v)| v.is_finite()) {
            return Err(ModelError::NonFinite { action: None });
        }
        let mut actions = heapless::Vec::new();
        for k in 0..count {
            let gamma = c.f32()?;
            let bias = c.f32()?;
            let n_sv = c.u32()?;
            let sv = c.bytes()?;
            let coef = c.bytes()?;
            let n = usize::try_from(n_sv).map_err(|_| ModelError::Malformed)?;
            let expected_sv = n.checked_mul(dim * 4).ok_or(ModelError::Malformed)?;
            if sv.len() != expected_sv {
                return Err(ModelError::SupportVectorLength {
                    action: k,
                    bytes: sv.len(),
                    expected: expected_sv,
                });
            }
            let expected_coef = n.checked_mul(4).ok_or(ModelError::Malformed)?;
            if coef.len() != expected_coef {
                return Err(ModelError::CoefficientLength {
                    action: k,
                    bytes: coef.len(),
                    expected: expected_coef,
                });
            }
            let svm = ActionSvm {
                gamma,
                bias,
                n_sv: n,
                dim: dim as u8,
                data: Data::F32Split { sv, coef },
            };
            check_f32_action(k, &svm, [sv, coef], coef, 0, 1)?;
            actions
                .push(svm)
                .map_err(|_| ModelError::BadActionCount { count })?;
        }
        Ok(Self {
            version: 1,
            dim,
            encoding: Encoding::F32,
            world: NAVIGATION,
            observation_names: Names::NONE,
            action_names: Names::NONE,
            provenance: Provenance {
                method: PAPER_METHOD,
                params: ParamSource::V1(p.named().map(|(_, v)| v)),
                seed: Some(p.seed),
                trials: Some(p.trials),
                transitions: Some(p.transitions),
            },
            quantization: None,
            input_scale: None,
            actions,
        })
    }

    pub(super) fn read_v2(
        c: &mut Cursor<'a>,
        payload_len: usize,
        version: u16,
        scaled: bool,
    ) -> Result<Self, ModelError> {
        let dim = check_dim(c.u8()?)?;
        let count = usize::from(c.u8()?);
        check_action_count(count)?;
        let encoding = match c.u8()? {
            0 => Encoding::F32,
            1 if cfg!(feature = "int16") => Encoding::I16,
            code => return Err(ModelError::UnknownEncoding { code }),
        };
        if cfg!(feature = "shared-basis") && version == SHARED_BASIS_VERSION {
            match c.u8()? {
                SHARED_BASIS_CODE => {}
                code => return Err(ModelError::UnknownLayout { code }),
            }
        }
        let world = c.name(NameField::World, 0)?;
        let observation_names = read_names(c, NameField::Observation, dim)?;
        let action_names = read_names(c, NameField::Action, count)?;
        let method = c.name(NameField::Method, 0)?;
        let n_params = c.len()?;
        let params_start = c.rest;
        for i in 0..n_params {
            c.name(NameField::Parameter, i)?;
            if !c.f32()?.is_finite() {
                return Err(ModelError::NonFinite { action: None });
            }
        }
        let used = params_start.len() - c.rest.len();
        let params = ParamSource::Encoded {
            bytes: params_start.get(..used).unwrap_or(&[]),
            count: n_params,
        };
        let seed = if c.option_tag()? {
            Some(c.varint(64)?)
        } else {
            None
        };
        let trials = if c.option_tag()? {
            Some(c.u32()?)
        } else {
            None
        };
        let transitions = if c.option_tag()? {
            Some(c.u32()?)
        } else {
            None
        };
        let input_scale = if scaled {
            // The record repeats the dimension, so that a flag bit flipped
            // in the header (which the CRC does not cover) is refused.
            if usize::from(c.u8()?) != dim {
                return Err(ModelError::BadInputScale);
            }
            let bytes = c.take(4 * dim)?;
            let ok = bytes.chunks_exact(4).all(|b| {
                <[u8; 4]>::try_from(b)
                    .map(f32::from_le_bytes)
                    .is_ok_and(|w| w.is_finite() && w > 0.0)
            });
            if !ok {
                return Err(ModelError::BadInputScale);
            }
            Some(bytes)
        } else {
            None
        };
        let quantization = match encoding {
            Encoding::F32 => None,
            Encoding::I16 => Some(read_quantization(c, dim)?),
        };
        // Filled in place (no copy of the views on the chip).
        let mut actions = heapless::Vec::new();
        let q = quantization.as_ref();
        if cfg!(feature = "shared-basis") && version == SHARED_BASIS_VERSION {
            super::shared::read(c, payload_len, dim, count, encoding, q, &mut actions)?;
        } else {
            read_per_action(c, payload_len, dim, count, encoding, q, &mut actions)?;
        }
        Ok(Self {
            version,
            dim,
            encoding,
            world,
            observation_names,
            action_names,
            provenance: Provenance {
                method,
                params,
                seed,
                trials,
                transitions,
            },
            quantization,
            input_scale,
            actions,
        })
    }

    /// The input scale `w_j` of component `j` (1 for a model without one,
    /// or past the dimension).
    pub fn input_scale(&self, j: usize) -> f32 {
        self.input_scale
            .and_then(|b| b.get(4 * j..4 * j + 4))
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map_or(1.0, f32::from_le_bytes)
    }

    /// Whether the model has an input scale.
    pub fn has_input_scale(&self) -> bool {
        self.input_scale.is_some()
    }

    /// `x` (validated) in the model's units, `w_j·x_j`, for a model with an
    /// input scale (validated again: the product may leave the range).
    fn scaled(&self, x: &[f32]) -> Result<crate::world::Observation, ObservationError> {
        let mut u =
            crate::world::Observation::from_slice(x).ok_or(ObservationError::WrongLength {
                found: x.len(),
                expected: self.dim,
            })?;
        for (j, v) in u.as_mut_slice().iter_mut().enumerate() {
            *v *= self.input_scale(j);
        }
        kernel::validate_observation(u.as_slice(), self.dim)?;
        Ok(u)
    }

    /// Whether observations go through [`Model::input_scale`] (never in a
    /// build without the feature `input-scale`, which refuses such files).
    fn is_scaled(&self) -> bool {
        cfg!(feature = "input-scale") && self.input_scale.is_some()
    }

    /// The file's format version (1, 2 or 3).
    pub fn version(&self) -> u16 {
        self.version
    }

    /// How the support vectors are laid out (shared basis for version 3).
    pub fn layout(&self) -> Layout {
        match self.shared_basis() {
            Some(_) => Layout::SharedBasis,
            None => Layout::PerAction,
        }
    }

    /// A shared-basis model's common support set (`None` per action): a
    /// view of the data every action's view borrows.
    pub fn shared_basis(&self) -> Option<SharedBasis<'a>> {
        let a = self.actions.first()?;
        let (data, n_actions) = match a.data {
            Data::SharedF32 {
                rows, n_actions, ..
            } => (rows, n_actions),
            Data::SharedI16 {
                block, n_actions, ..
            } => (block, n_actions),
            _ => return None,
        };
        Some(SharedBasis {
            gamma: a.gamma,
            n_sv: a.n_sv,
            dim: a.dim,
            n_actions,
            data,
            encoding: self.encoding,
        })
    }

    /// How the decision functions are stored.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// The world the model was trained on (`"navigation"` for version 1).
    pub fn world(&self) -> &'a str {
        self.world
    }

    /// The observation dimensions' names (empty if the file has none).
    pub fn observation_names(&self) -> Names<'a> {
        self.observation_names
    }

    /// The actions' names (empty if the file has none).
    pub fn action_names(&self) -> Names<'a> {
        self.action_names
    }

    /// How the model was made.
    pub fn provenance(&self) -> &Provenance<'a> {
        &self.provenance
    }

    /// A quantized model's common parameters (`None` for f32).
    pub fn quantization(&self) -> Option<&Quantization<'a>> {
        self.quantization.as_ref()
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// Action `k`'s decision function, if `k < n_actions()`.
    pub fn action(&self, k: usize) -> Option<&ActionSvm<'a>> {
        self.actions.get(k)
    }

    /// All actions' decision functions in order.
    pub fn actions(&self) -> &[ActionSvm<'a>] {
        &self.actions
    }

    /// Support vectors over all actions (a shared-basis model's support
    /// vectors count once per action, as in its per-action file).
    pub fn total_support_vectors(&self) -> usize {
        self.actions.iter().map(|a| a.n_sv).sum()
    }

    /// Support vectors stored and evaluated: the rows of a shared-basis
    /// model, [`Model::total_support_vectors`] per action.
    pub fn distinct_support_vectors(&self) -> usize {
        match self.shared_basis() {
            Some(b) => b.n_sv,
            None => self.total_support_vectors(),
        }
    }

    /// Bytes one stored support vector takes in the file (with its
    /// coefficients): per action `4·(dim + 1)` for f32 and `2·(dim + 1)` for
    /// i16; with a shared basis `4·(dim + n_actions)` and `2·(dim +
    /// n_actions)`.
    pub fn bytes_per_support_vector(&self) -> usize {
        let values = match self.layout() {
            Layout::SharedBasis => self.dim + self.actions.len(),
            Layout::PerAction => self.dim + 1,
        };
        match self.encoding {
            Encoding::F32 => 4 * values,
            Encoding::I16 => 2 * values,
        }
    }

    /// Validates `x` and evaluates every action's decision function. For a
    /// quantized model `x` is first put into kernel units
    /// ([`Model::quantize_observation`]).
    pub fn decisions(&self, x: &[f32]) -> Result<DecisionValues, ObservationError> {
        kernel::validate_observation(x, self.dim)?;
        let u;
        let x = if self.is_scaled() {
            u = self.scaled(x)?;
            u.as_slice()
        } else {
            x
        };
        if let (true, Some(q)) = (cfg!(feature = "int16"), &self.quantization) {
            return Ok(self.fixed_decisions(&quantize(q, x), q));
        }
        let mut out = DecisionValues::EMPTY;
        out.len = self.actions.len() as u8;
        if let (true, Some(b)) = (cfg!(feature = "shared-basis"), self.shared_basis()) {
            let mut biases = [0.0f32; MAX_ACTIONS];
            for (slot, a) in biases.iter_mut().zip(self.actions.iter()) {
                *slot = a.bias;
            }
            let biases = biases.get(..self.actions.len()).unwrap_or(&[]);
            out.values = shared_f32(b.data, b.n_sv, b.gamma, biases, x);
            return Ok(out);
        }
        for (slot, a) in out.values.iter_mut().zip(self.actions.iter()) {
            *slot = a.decision_unchecked(x);
        }
        Ok(out)
    }

    /// Validates `x` and puts it into a quantized model's kernel units
    /// (`None` for an f32 model).
    pub fn quantize_observation(
        &self,
        x: &[f32],
    ) -> Result<Option<QuantizedObservation>, ObservationError> {
        kernel::validate_observation(x, self.dim)?;
        let u;
        let x = if self.is_scaled() {
            u = self.scaled(x)?;
            u.as_slice()
        } else {
            x
        };
        Ok(self.quantization.as_ref().map(|q| quantize(q, x)))
    }

    /// A quantized model's decisions at an observation already in kernel
    /// units: integer arithmetic only. `None` for an f32 model or when `u`
    /// has the wrong dimension.
    pub fn decisions_quantized(&self, u: &QuantizedObservation) -> Option<DecisionValues> {
        let q = self.quantization.as_ref()?;
        (u.as_slice().len() == self.dim).then(|| self.fixed_decisions(u, q))
    }

    #[inline(never)]
    pub(super) fn fixed_decisions(
        &self,
        u: &QuantizedObservation,
        q: &Quantization<'_>,
    ) -> DecisionValues {
        let mut out = DecisionValues::EMPTY;
        let frac = q.decision_frac();
        let sums = self.fixed_sums(u, q);
        for (v, &s) in out.values.iter_mut().zip(&sums).take(self.actions.len()) {
            *v = fixed::fixed_to_f32(s, frac);
        }
        out.len = self.actions.len() as u8;
        out
    }

    /// Every action's fixed-point decision value at `u` (0 beyond the
    /// actions): the shared-basis kernel in one pass, or action by action.
    #[inline(always)]
    fn fixed_sums(&self, u: &QuantizedObservation, q: &Quantization<'_>) -> [i64; MAX_ACTIONS] {
        if let (true, Some(b)) = (cfg!(feature = "shared-basis"), self.shared_basis()) {
            return shared_fixed(b.data, b.n_sv, b.n_actions, u.as_slice(), q);
        }
        let mut out = [0i64; MAX_ACTIONS];
        for (v, a) in out.iter_mut().zip(self.actions.iter()) {
            *v = a.decision_fixed(u.as_slice(), q);
        }
        out
    }

    /// A quantized model's exact fixed-point decision values (units
    /// `2^−(F+16)`) at `u`; `None` for an f32 model or a wrong dimension.
    pub fn decisions_fixed(&self, u: &QuantizedObservation) -> Option<[i64; MAX_ACTIONS]> {
        let q = self.quantization.as_ref()?;
        if u.as_slice().len() != self.dim {
            return None;
        }
        Some(self.fixed_sums(u, q))
    }

    /// Validates `x` and evaluates action `k` (`None` if there is no such action).
    pub fn decision(&self, k: usize, x: &[f32]) -> Result<Option<f32>, ObservationError> {
        let d = self.decisions(x)?;
        Ok(d.as_slice().get(k).copied())
    }
}

pub(super) fn check_dim(dim: u8) -> Result<usize, ModelError> {
    let dim = usize::from(dim);
    if dim == 0 || dim > MAX_DIM {
        return Err(ModelError::BadDimension { dim });
    }
    Ok(dim)
}

pub(super) fn check_action_count(count: usize) -> Result<(), ModelError> {
    if count == 0 || count > MAX_ACTIONS {
        return Err(ModelError::BadActionCount { count });
    }
    Ok(())
}

/// Skips the zero padding from payload offset `at` to the next multiple of
/// 4 from the start of the file (the header is 16 bytes).
pub(super) fn skip_padding(c: &mut Cursor<'_>, at: usize) -> Result<(), ModelError> {
    let pad = (4 - (HEADER_LEN + at) % 4) % 4;
    let bytes = c.take(pad)?;
    if bytes.iter().any(|&b| b != 0) {
        return Err(ModelError::NonZeroPadding);
    }
    Ok(())
}

/// The content checks of an f32 action: every value of the `values` bytes
/// (LE f32) finite, `gamma > 0`, no decision value can overflow; the
/// coefficients are the `coefs` values `first, first + stride, …`.
pub(super) fn check_f32_action(
    k: usize,
    a: &ActionSvm<'_>,
    values: [&[u8]; 2],
    coefs: &[u8],
    first: usize,
    stride: usize,
) -> Result<(), ModelError> {
    let le = |b: &[u8]| <[u8; 4]>::try_from(b).map_or(0.0, f32::from_le_bytes);
    // Coefficient `i` is value `first + i·stride` (an index loop: smaller
    // on the chip than `skip().step_by()`).
    let stride = stride.max(1);
    let coefs = (0..a.n_sv).map_while(|i| {
        let at = i.checked_mul(stride)?.checked_add(first)?.checked_mul(4)?;
        coefs.get(at..at.checked_add(4)?)
    });
    let finite = a.bias.is_finite()
        && a.gamma.is_finite()
        && values
            .iter()
            .all(|v| v.chunks_exact(4).all(|b| le(b).is_finite()));
    if !finite {
        return Err(ModelError::NonFinite { action: Some(k) });
    }
    if a.gamma <= 0.0 {
        return Err(ModelError::BadGamma { action: k });
    }
    // Each kernel value is in [0, 1], so |f(x)| ≤ Σ|coef| + |b| exactly. Each
    // of the at most n + 8 rounded additions of an evaluation (and of the
    // magnitude sum here) can grow a partial sum by a factor (1 + 2^-24), in
    // all at most e^x with x = (n + 8)·2^-24, and e^x ≤ 1 + 2x for x ≤ 1.
    // Computed in f32 only: the M4F has no double-precision FPU.
    let magnitude =
        coefs.map(|c| libm::fabsf(le(c))).fold(0.0f32, |s, v| s + v) + libm::fabsf(a.bias);
    let x = (a.n_sv as f32 + 8.0) * (f32::EPSILON / 2.0);
    let growth = 1.0 + 2.0 * x;
    let bound = magnitude * growth * growth;
    if x > 1.0 || bound.is_nan() || bound > f32::MAX {
        return Err(ModelError::DecisionOverflow { action: k });
    }
    Ok(())
}

/// The per-action headers and data blocks of a version-2 file (inlined:
/// one function with its caller on the chip, as before the split).
#[inline(always)]
fn read_per_action<'a>(
    c: &mut Cursor<'a>,
    payload_len: usize,
    dim: usize,
    count: usize,
    encoding: Encoding,
    quantization: Option<&Quantization<'a>>,
    actions: &mut heapless::Vec<ActionSvm<'a>, MAX_ACTIONS>,
) -> Result<(), ModelError> {
    // Per-action headers.
    let mut heads: heapless::Vec<(f32, f32, usize), MAX_ACTIONS> = heapless::Vec::new();
    for _ in 0..count {
        let head = match quantization {
            Some(q) => (q.gamma, 0.0, c.len()?),
            None => {
                let gamma = c.f32()?;
                let bias = c.f32()?;
                (gamma, bias, c.len()?)
            }
        };
        heads
            .push(head)
            .map_err(|_| ModelError::BadActionCount { count })?;
    }
    let at = payload_len - c.rest.len();
    skip_padding(c, at)?;
    let value_bytes = match encoding {
        Encoding::F32 => 4,
        Encoding::I16 => 2,
    };
    for (k, &(gamma, bias, n)) in heads.iter().enumerate() {
        let prefix = match encoding {
            Encoding::F32 => 0,
            Encoding::I16 => I16_BIAS_BYTES,
        };
        let len = n
            .checked_mul(dim + 1)
            .and_then(|v| v.checked_mul(value_bytes))
            .and_then(|v| v.checked_add(prefix))
            .ok_or(ModelError::Malformed)?;
        let bytes = c.take(len)?;
        let mut bias = bias;
        if let (Encoding::I16, Some(q)) = (encoding, quantization) {
            let b = i16_block_bias(bytes);
            if !(-fixed::MAX_BIAS..=fixed::MAX_BIAS).contains(&b) {
                return Err(ModelError::BiasRange { action: k });
            }
            bias = fixed::fixed_to_f32(b, q.decision_frac());
        }
        let at = payload_len - c.rest.len();
        skip_padding(c, at)?;
        let data = match encoding {
            Encoding::F32 => Data::F32Rows(bytes),
            Encoding::I16 => Data::I16Rows(bytes),
        };
        let svm = ActionSvm {
            gamma,
            bias,
            n_sv: n,
            dim: dim as u8,
            data,
        };
        if encoding == Encoding::F32 {
            check_f32_action(k, &svm, [bytes, &[]], bytes, dim, dim + 1)?;
        }
        actions
            .push(svm)
            .map_err(|_| ModelError::BadActionCount { count })?;
    }
    Ok(())
}

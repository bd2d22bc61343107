//! The model file: a versioned, CRC-checked postcard payload that the chip
//! reads **zero-copy** from flash, and (feature `alloc`) the writer that the
//! trainer uses, kept in this one module so reader and writer cannot drift.
//!
//! # Layout (format version 1)
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `b"SVRL"` |
//! | 4..6 | format version, u16 little-endian (= [`FORMAT_VERSION`]) |
//! | 6..8 | flags, u16 LE, must be 0 (reserved) |
//! | 8..12 | payload length in bytes, u32 LE |
//! | 12..16 | CRC-32 (ISO-HDLC, as zlib) of the payload, u32 LE |
//! | 16.. | payload: postcard encoding of the body below |
//!
//! The body is `dim: u8`, [`TrainParams`], then a postcard sequence of
//! actions, each `gamma: f32, bias: f32, n_sv: u32 (varint), sv: bytes,
//! coef: bytes`. `sv` is `n_sv·dim` f32 and `coef` is `n_sv` f32, written as
//! raw little-endian bytes with a byte-length prefix, so
//! [`Model::from_bytes`] borrows them from the input without copying and
//! without any alignment requirement. A support vector costs
//! `4·(dim + 1)` bytes: 20 for the navigation task.
//!
//! Every check happens once, at load: magic, version, flags, length, CRC,
//! postcard structure, no trailing bytes, dimension and action count in
//! range, byte lengths consistent with `n_sv` and `dim`, every float finite,
//! `gamma > 0`, coefficients small enough that no decision value overflows. After a successful load, evaluating decisions cannot fail
//! except on an invalid observation.

use core::fmt;

use serde::{Deserialize, Serialize};

use crate::kernel::{self, ObservationError};
use crate::{MAX_ACTIONS, MAX_DIM};

/// The first four bytes of every model file.
pub const MAGIC: [u8; 4] = *b"SVRL";
/// The format version this crate reads and writes.
pub const FORMAT_VERSION: u16 = 1;
/// Size of the fixed header in bytes.
pub const HEADER_LEN: usize = 16;

const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The CRC-32 (ISO-HDLC, the zlib/PNG one) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

/// Why a model file was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModelError {
    /// Fewer bytes than the fixed header.
    TooShort {
        /// Bytes given.
        len: usize,
    },
    /// The file does not start with `b"SVRL"`.
    BadMagic,
    /// The file has a format version this build does not read.
    UnsupportedVersion {
        /// Version in the file.
        found: u16,
        /// Version this build reads.
        supported: u16,
    },
    /// Reserved header flags are set.
    UnknownFlags {
        /// The flags.
        flags: u16,
    },
    /// The header's payload length disagrees with the bytes present.
    LengthMismatch {
        /// Payload length in the header.
        declared: u32,
        /// Payload bytes actually present.
        actual: usize,
    },
    /// The payload's CRC-32 does not match the header: the file is corrupt.
    CrcMismatch {
        /// CRC in the header.
        stored: u32,
        /// CRC computed over the payload.
        computed: u32,
    },
    /// The payload is not a valid encoding of a model body.
    Malformed,
    /// Bytes follow the encoded body inside the payload.
    TrailingBytes {
        /// How many.
        count: usize,
    },
    /// The observation dimension is 0 or above [`MAX_DIM`].
    BadDimension {
        /// Dimension in the file.
        dim: usize,
    },
    /// The number of actions is 0 or above [`MAX_ACTIONS`].
    BadActionCount {
        /// Count in the file.
        count: usize,
    },
    /// An action's support-vector bytes do not hold `n_sv · dim` floats.
    SupportVectorLength {
        /// Action index.
        action: usize,
        /// Bytes present.
        bytes: usize,
        /// Bytes expected.
        expected: usize,
    },
    /// An action's coefficient bytes do not hold `n_sv` floats.
    CoefficientLength {
        /// Action index.
        action: usize,
        /// Bytes present.
        bytes: usize,
        /// Bytes expected.
        expected: usize,
    },
    /// A support vector, coefficient, bias or parameter is NaN or infinite.
    NonFinite {
        /// Action index (`None` for the training parameters).
        action: Option<usize>,
    },
    /// An action's kernel gamma is not positive.
    BadGamma {
        /// Action index.
        action: usize,
    },
    /// An action's coefficients and bias are so large (Σ|coef| + |b| near
    /// `f32::MAX`) that a decision value could overflow to ±∞ or NaN.
    DecisionOverflow {
        /// Action index.
        action: usize,
    },
    /// The model does not fit in the output (writer only).
    TooLarge,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::TooShort { len } => write!(
                f,
                "model file too short: {len} bytes, the header alone is {HEADER_LEN}"
            ),
            Self::BadMagic => {
                f.write_str("not an svrl model: the file does not start with \"SVRL\"")
            }
            Self::UnsupportedVersion { found, supported } => write!(
                f,
                "unsupported model format version {found} (this build reads version {supported})"
            ),
            Self::UnknownFlags { flags } => {
                write!(f, "model header has unknown flags {flags:#06x}")
            }
            Self::LengthMismatch { declared, actual } => write!(
                f,
                "model payload length mismatch: header says {declared} bytes, file has {actual} (truncated or padded)"
            ),
            Self::CrcMismatch { stored, computed } => write!(
                f,
                "model CRC mismatch: header {stored:#010x}, payload {computed:#010x} (the file is corrupt)"
            ),
            Self::Malformed => f.write_str("model payload is malformed (not a valid model body)"),
            Self::TrailingBytes { count } => {
                write!(f, "model payload has {count} trailing bytes after the body")
            }
            Self::BadDimension { dim } => write!(
                f,
                "model observation dimension {dim} is out of range 1..={MAX_DIM}"
            ),
            Self::BadActionCount { count } => write!(
                f,
                "model action count {count} is out of range 1..={MAX_ACTIONS}"
            ),
            Self::SupportVectorLength {
                action,
                bytes,
                expected,
            } => write!(
                f,
                "action {action}: support vectors take {bytes} bytes, expected {expected} (dimension mismatch)"
            ),
            Self::CoefficientLength {
                action,
                bytes,
                expected,
            } => write!(
                f,
                "action {action}: coefficients take {bytes} bytes, expected {expected}"
            ),
            Self::NonFinite { action: Some(a) } => {
                write!(f, "action {a}: a value is NaN or infinite")
            }
            Self::NonFinite { action: None } => {
                f.write_str("training parameters: a value is NaN or infinite")
            }
            Self::BadGamma { action } => write!(f, "action {action}: kernel gamma must be > 0"),
            Self::DecisionOverflow { action } => write!(
                f,
                "action {action}: coefficients and bias are so large that a decision value could overflow"
            ),
            Self::TooLarge => f.write_str("model too large for the format"),
        }
    }
}

impl core::error::Error for ModelError {}

/// The training parameters recorded in the model, for a reader to see how it
/// was made. They do not affect evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainParams {
    /// Kernel width of value estimation (σ_v).
    pub sigma_value: f32,
    /// Kernel width of the generalization SVMs (σ_g).
    pub sigma_gen: f32,
    /// SVM cost C.
    pub c: f32,
    /// Exploration probability ε used while learning.
    pub epsilon: f32,
    /// Duplicate-transition threshold d_th.
    pub d_th: f32,
    /// Transitions collected back from the goal, L.
    pub l: u32,
    /// Number of value stages m.
    pub m: u32,
    /// Seed of the learning run.
    pub seed: u64,
    /// Trials run.
    pub trials: u32,
    /// Transitions in the training data.
    pub transitions: u32,
}

impl Default for TrainParams {
    fn default() -> Self {
        Self {
            sigma_value: 0.3,
            sigma_gen: 0.5,
            c: 10.0,
            epsilon: 0.3,
            d_th: 0.2,
            l: 300,
            m: 30,
            seed: 0,
            trials: 0,
            transitions: 0,
        }
    }
}

impl TrainParams {
    fn all_finite(&self) -> bool {
        [
            self.sigma_value,
            self.sigma_gen,
            self.c,
            self.epsilon,
            self.d_th,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// A byte string serialized with postcard's byte encoding (length prefix +
/// raw bytes), borrowed on deserialization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct RawBytes<'a>(&'a [u8]);

impl Serialize for RawBytes<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(self.0)
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for RawBytes<'a> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <&'a [u8]>::deserialize(d).map(RawBytes)
    }
}

#[derive(Serialize, Deserialize)]
struct ActionBody<'a> {
    gamma: f32,
    bias: f32,
    n_sv: u32,
    #[serde(borrow)]
    sv: RawBytes<'a>,
    #[serde(borrow)]
    coef: RawBytes<'a>,
}

#[derive(Serialize, Deserialize)]
struct ModelBody<'a> {
    dim: u8,
    params: TrainParams,
    #[serde(borrow)]
    actions: heapless::Vec<ActionBody<'a>, MAX_ACTIONS>,
}

/// One action's decision function, borrowing its bytes from the model file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionSvm<'a> {
    gamma: f32,
    bias: f32,
    n_sv: usize,
    sv: &'a [u8],
    coef: &'a [u8],
}

impl<'a> ActionSvm<'a> {
    /// Kernel parameter γ = 1/(2σ²).
    pub fn gamma(&self) -> f32 {
        self.gamma
    }
    /// Bias b (for a one-class action the constant decision ±1).
    pub fn bias(&self) -> f32 {
        self.bias
    }
    /// Number of support vectors.
    pub fn n_sv(&self) -> usize {
        self.n_sv
    }
    /// The support vectors' raw little-endian f32 bytes (row-major).
    pub fn sv_bytes(&self) -> &'a [u8] {
        self.sv
    }
    /// The coefficients' raw little-endian f32 bytes.
    pub fn coef_bytes(&self) -> &'a [u8] {
        self.coef
    }
    /// The coefficients `α_i y_i`, decoded.
    pub fn coefs(&self) -> impl Iterator<Item = f32> + 'a {
        self.coef.chunks_exact(4).map(le_f32)
    }
    /// All support-vector components, row-major, decoded.
    pub fn sv_values(&self) -> impl Iterator<Item = f32> + 'a {
        self.sv.chunks_exact(4).map(le_f32)
    }
    /// The decision value at `x` (no validation; see [`Model::decisions`]).
    #[inline]
    pub fn decision_unchecked(&self, x: &[f32]) -> f32 {
        kernel::decision(self.sv, self.coef, self.gamma, self.bias, x)
    }
}

fn le_f32(b: &[u8]) -> f32 {
    match <[u8; 4]>::try_from(b) {
        Ok(a) => f32::from_le_bytes(a),
        Err(_) => 0.0,
    }
}

/// The decision values of all actions at one observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecisionValues {
    values: [f32; MAX_ACTIONS],
    len: u8,
}

impl DecisionValues {
    /// Decision values of no action (before a model exists).
    pub const EMPTY: Self = Self {
        values: [0.0; MAX_ACTIONS],
        len: 0,
    };

    /// Values in action order.
    pub fn as_slice(&self) -> &[f32] {
        self.values.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

/// A loaded model: per-action RBF decision functions borrowed from the bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<'a> {
    dim: usize,
    params: TrainParams,
    actions: heapless::Vec<ActionSvm<'a>, MAX_ACTIONS>,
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
        if version != FORMAT_VERSION {
            return Err(ModelError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let flags = u16::from_le_bytes([f0, f1]);
        if flags != 0 {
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
        let (body, rest) = postcard::take_from_bytes::<ModelBody<'a>>(payload)
            .map_err(|_| too_many_actions(payload).unwrap_or(ModelError::Malformed))?;
        if !rest.is_empty() {
            return Err(ModelError::TrailingBytes { count: rest.len() });
        }
        Self::from_body(body)
    }

    fn from_body(body: ModelBody<'a>) -> Result<Self, ModelError> {
        let dim = usize::from(body.dim);
        if dim == 0 || dim > MAX_DIM {
            return Err(ModelError::BadDimension { dim });
        }
        if body.actions.is_empty() {
            return Err(ModelError::BadActionCount { count: 0 });
        }
        if !body.params.all_finite() {
            return Err(ModelError::NonFinite { action: None });
        }
        let mut actions = heapless::Vec::new();
        for (k, a) in body.actions.iter().enumerate() {
            let svm = check_action(k, dim, a.gamma, a.bias, a.n_sv, a.sv.0, a.coef.0)?;
            actions
                .push(svm)
                .map_err(|_| ModelError::BadActionCount { count: k + 1 })?;
        }
        Ok(Self {
            dim,
            params: body.params,
            actions,
        })
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// The recorded training parameters.
    pub fn params(&self) -> &TrainParams {
        &self.params
    }

    /// Action `k`'s decision function, if `k < n_actions()`.
    pub fn action(&self, k: usize) -> Option<&ActionSvm<'a>> {
        self.actions.get(k)
    }

    /// All actions' decision functions in order.
    pub fn actions(&self) -> &[ActionSvm<'a>] {
        &self.actions
    }

    /// Support vectors over all actions.
    pub fn total_support_vectors(&self) -> usize {
        self.actions.iter().map(|a| a.n_sv).sum()
    }

    /// Validates `x` and evaluates every action's decision function.
    pub fn decisions(&self, x: &[f32]) -> Result<DecisionValues, ObservationError> {
        kernel::validate_observation(x, self.dim)?;
        let mut out = DecisionValues::EMPTY;
        for (slot, a) in out.values.iter_mut().zip(self.actions.iter()) {
            *slot = a.decision_unchecked(x);
        }
        out.len = self.actions.len() as u8;
        Ok(out)
    }

    /// Validates `x` and evaluates action `k` (`None` if there is no such action).
    pub fn decision(&self, k: usize, x: &[f32]) -> Result<Option<f32>, ObservationError> {
        kernel::validate_observation(x, self.dim)?;
        Ok(self.actions.get(k).map(|a| a.decision_unchecked(x)))
    }
}

/// When the body does not decode, tells whether that is because it declares
/// more actions than [`MAX_ACTIONS`] (the fixed-capacity vector refuses them).
fn too_many_actions(payload: &[u8]) -> Option<ModelError> {
    let (_, rest) = postcard::take_from_bytes::<(u8, TrainParams)>(payload).ok()?;
    // The sequence length is a varint, the same encoding as a u64's.
    let (count, _) = postcard::take_from_bytes::<u64>(rest).ok()?;
    let count = usize::try_from(count).unwrap_or(usize::MAX);
    (count > MAX_ACTIONS).then_some(ModelError::BadActionCount { count })
}

fn check_action<'a>(
    k: usize,
    dim: usize,
    gamma: f32,
    bias: f32,
    n_sv: u32,
    sv: &'a [u8],
    coef: &'a [u8],
) -> Result<ActionSvm<'a>, ModelError> {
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
    let finite = bias.is_finite()
        && gamma.is_finite()
        && sv.chunks_exact(4).map(le_f32).all(f32::is_finite)
        && coef.chunks_exact(4).map(le_f32).all(f32::is_finite);
    if !finite {
        return Err(ModelError::NonFinite { action: Some(k) });
    }
    if gamma <= 0.0 {
        return Err(ModelError::BadGamma { action: k });
    }
    // Each kernel value is in [0, 1], so |f(x)| ≤ Σ|coef| + |b| exactly. Each
    // of the at most n + 8 rounded additions of an evaluation (and of the
    // magnitude sum here) can grow a partial sum by a factor (1 + 2^-24), in
    // all at most e^x with x = (n + 8)·2^-24, and e^x ≤ 1 + 2x for x ≤ 1.
    // Computed in f32 only: the M4F has no double-precision FPU.
    let magnitude = coef
        .chunks_exact(4)
        .map(|c| libm::fabsf(le_f32(c)))
        .fold(0.0f32, |a, b| a + b)
        + libm::fabsf(bias);
    let x = (n as f32 + 8.0) * (f32::EPSILON / 2.0);
    let growth = 1.0 + 2.0 * x;
    let bound = magnitude * growth * growth;
    if x > 1.0 || bound.is_nan() || bound > f32::MAX {
        return Err(ModelError::DecisionOverflow { action: k });
    }
    Ok(ActionSvm {
        gamma,
        bias,
        n_sv: n,
        sv,
        coef,
    })
}

#[cfg(feature = "alloc")]
pub use writer::{ActionSpec, ModelSpec};

#[cfg(feature = "alloc")]
mod writer {
    //! The host-side writer: owned f32 data in, model file bytes out.
    use alloc::vec::Vec;

    use super::*;

    /// One action's decision function in owned form, for writing.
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

    /// A whole model in owned form, for writing.
    #[derive(Debug, Clone, PartialEq)]
    pub struct ModelSpec {
        /// Observation dimension.
        pub dim: usize,
        /// Training parameters to record.
        pub params: TrainParams,
        /// Per-action decision functions.
        pub actions: Vec<ActionSpec>,
    }

    fn le_bytes(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    impl ModelSpec {
        /// Encodes the model file. The result passes every check of
        /// [`Model::from_bytes`], which is run on it before returning.
        pub fn to_bytes(&self) -> Result<Vec<u8>, ModelError> {
            let dim =
                u8::try_from(self.dim).map_err(|_| ModelError::BadDimension { dim: self.dim })?;
            let buffers: Vec<(Vec<u8>, Vec<u8>)> = self
                .actions
                .iter()
                .map(|a| (le_bytes(&a.support_vectors), le_bytes(&a.coefs)))
                .collect();
            let mut actions = heapless::Vec::<ActionBody<'_>, MAX_ACTIONS>::new();
            for (a, (sv, coef)) in self.actions.iter().zip(&buffers) {
                let n_sv = u32::try_from(a.coefs.len()).map_err(|_| ModelError::TooLarge)?;
                actions
                    .push(ActionBody {
                        gamma: a.gamma,
                        bias: a.bias,
                        n_sv,
                        sv: RawBytes(sv),
                        coef: RawBytes(coef),
                    })
                    .map_err(|_| ModelError::BadActionCount {
                        count: self.actions.len(),
                    })?;
            }
            let body = ModelBody {
                dim,
                params: self.params,
                actions,
            };
            let payload = postcard::to_allocvec(&body).map_err(|_| ModelError::TooLarge)?;
            let len = u32::try_from(payload.len()).map_err(|_| ModelError::TooLarge)?;
            let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
            out.extend_from_slice(&MAGIC);
            out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
            out.extend_from_slice(&0u16.to_le_bytes());
            out.extend_from_slice(&len.to_le_bytes());
            out.extend_from_slice(&crc32(&payload).to_le_bytes());
            out.extend_from_slice(&payload);
            Model::from_bytes(&out)?;
            Ok(out)
        }
    }

    impl Model<'_> {
        /// The model in owned form (e.g. to edit and write again).
        pub fn to_spec(&self) -> ModelSpec {
            ModelSpec {
                dim: self.dim,
                params: self.params,
                actions: self
                    .actions
                    .iter()
                    .map(|a| ActionSpec {
                        gamma: a.gamma,
                        bias: a.bias,
                        support_vectors: a.sv_values().collect(),
                        coefs: a.coefs().collect(),
                    })
                    .collect(),
            }
        }
    }
}

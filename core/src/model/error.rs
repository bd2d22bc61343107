//! Why a model file was rejected: [`ModelError`], one flat `Copy` enum with
//! a static-string `Display`, and [`NameField`], which name an error is about.

use core::fmt;

use super::{HEADER_LEN, NAME_MAX, OLDEST_FORMAT_VERSION};
use crate::{MAX_ACTIONS, MAX_DIM};

/// Which name of a model file an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum NameField {
    /// The world's name.
    World,
    /// An observation dimension's name.
    Observation,
    /// An action's name.
    Action,
    /// The training method's name.
    Method,
    /// A training parameter's name.
    Parameter,
}

impl NameField {
    fn as_str(self) -> &'static str {
        match self {
            Self::World => "world name",
            Self::Observation => "observation name",
            Self::Action => "action name",
            Self::Method => "method name",
            Self::Parameter => "parameter name",
        }
    }
}

impl fmt::Display for NameField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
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
        /// Newest version this build reads (it reads
        /// [`OLDEST_FORMAT_VERSION`] up to this one).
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
    /// The payload is not a valid encoding of a model body (it ends early,
    /// or a varint, tag or length is out of range).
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
    /// The encoding byte names no known encoding.
    UnknownEncoding {
        /// The byte.
        code: u8,
    },
    /// A version-3 file's layout byte names no known layout.
    UnknownLayout {
        /// The byte.
        code: u8,
    },
    /// A name is not valid UTF-8.
    NameNotUtf8 {
        /// Which name.
        field: NameField,
        /// Its index (0 for the world and the method).
        index: usize,
    },
    /// A name is empty or longer than [`NAME_MAX`] bytes.
    NameLength {
        /// Which name.
        field: NameField,
        /// Its index (0 for the world and the method).
        index: usize,
        /// Its length in bytes.
        len: usize,
    },
    /// A name contains a control character, a comma or a double quote.
    NameCharacter {
        /// Which name.
        field: NameField,
        /// Its index (0 for the world and the method).
        index: usize,
    },
    /// The file has names for some but not all observation dimensions or
    /// actions.
    NameCount {
        /// Observation or action names.
        field: NameField,
        /// Names in the file.
        found: usize,
        /// Names expected (`dim` or the action count).
        expected: usize,
    },
    /// Padding bytes before or between the data blocks are not zero.
    NonZeroPadding,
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
        /// Action index (`None` for the training parameters or the
        /// quantization).
        action: Option<usize>,
    },
    /// An action's kernel gamma (or a quantized model's) is not positive.
    BadGamma {
        /// Action index (0 for a quantized model's common gamma).
        action: usize,
    },
    /// An action's coefficients and bias are so large (Σ|coef| + |b| near
    /// `f32::MAX`) that a decision value could overflow to ±∞ or NaN.
    DecisionOverflow {
        /// Action index.
        action: usize,
    },
    /// A quantized model's scale is not positive, or its kernel exponent or
    /// coefficient fraction bits are out of range.
    BadQuantization,
    /// An input scale is not a finite number > 0.
    BadInputScale,
    /// A quantized action's bias is beyond ±2^62.
    BiasRange {
        /// Action index.
        action: usize,
    },
    /// The model does not fit in the output (writer only).
    TooLarge,
    /// A shared-basis model was asked for, but this action's support
    /// vectors or γ differ from action 0's (writer only).
    NotSharedBasis {
        /// Action index.
        action: usize,
    },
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
                "unsupported model format version {found} (this build reads versions {OLDEST_FORMAT_VERSION} to {supported})"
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
            Self::UnknownEncoding { code } => write!(
                f,
                "model encoding {code} is unknown (this build reads {})",
                if cfg!(feature = "int16") {
                    "0 = f32 and 1 = i16"
                } else {
                    "0 = f32 only: i16 needs the feature `int16`"
                }
            ),
            Self::UnknownLayout { code } => write!(
                f,
                "model layout {code} is unknown (this build reads 1 = shared basis in format version 3)"
            ),
            Self::NameNotUtf8 { field, index } => {
                write!(f, "model {field} {index} is not valid UTF-8")
            }
            Self::NameLength { field, index, len } => write!(
                f,
                "model {field} {index} is {len} bytes long, expected 1..={NAME_MAX}"
            ),
            Self::NameCharacter { field, index } => write!(
                f,
                "model {field} {index} contains a control character, comma or double quote"
            ),
            Self::NameCount {
                field,
                found,
                expected,
            } => write!(
                f,
                "model has {found} {field}s, expected none or {expected}"
            ),
            Self::NonZeroPadding => f.write_str("model padding bytes are not zero"),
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
                f.write_str("training parameters or quantization: a value is NaN or infinite")
            }
            Self::BadGamma { action } => write!(f, "action {action}: kernel gamma must be > 0"),
            Self::DecisionOverflow { action } => write!(
                f,
                "action {action}: coefficients and bias are so large that a decision value could overflow"
            ),
            Self::BadInputScale => {
                f.write_str("model input scale is invalid (each must be a finite number > 0)")
            }
            Self::BadQuantization => f.write_str(
                "model quantization is invalid (scales must be > 0, the smallest exponent 16..=28 and the others at most 31 above it, coefficient fraction bits ≤ 30)",
            ),
            Self::BiasRange { action } => {
                write!(f, "action {action}: quantized bias is beyond ±2^62")
            }
            Self::TooLarge => f.write_str("model too large for the format"),
            Self::NotSharedBasis { action } => write!(
                f,
                "action {action}: its support vectors or kernel gamma differ from action 0's, so the model cannot be written with a shared basis"
            ),
        }
    }
}

impl core::error::Error for ModelError {}

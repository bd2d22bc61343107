//! The model file: a versioned, CRC-checked payload that the chip reads
//! **zero-copy** from flash, and (feature `alloc`) the writer that the
//! trainer uses, kept in this one module so reader and writer cannot drift.
//!
//! # Header (every version)
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `b"SVRL"` |
//! | 4..6 | format version, u16 little-endian: 1 or 2 ([`FORMAT_VERSION`]) |
//! | 6..8 | flags, u16 LE: bit 0 [`FLAG_INPUT_SCALE`] (version 2), the others must be 0 |
//! | 8..12 | payload length in bytes, u32 LE |
//! | 12..16 | CRC-32 (ISO-HDLC, as zlib) of the payload, u32 LE |
//! | 16.. | payload |
//!
//! The payload uses postcard's encoding of its fields: `u8` as one byte,
//! `f32` as 4 bytes LE, unsigned integers as varints (LEB128), signed ones
//! zigzag-encoded, a string or byte string as a varint length and the bytes,
//! an `Option` as a tag byte 0/1 and the value. The reader decodes it field
//! by field (a small cursor), so each field has its own error and no generic
//! deserializer is linked into the firmware.
//!
//! # Version 2 (written by this crate)
//!
//! `dim: u8`, `n_actions: u8`, `encoding: u8` (0 = f32, 1 = i16), then
//!
//! * `world: str` — the task the model was trained on (`"navigation"`);
//! * observation names: `varint count` (0, or `dim`) and that many `str`;
//! * action names: `varint count` (0, or `n_actions`) and that many `str`;
//! * provenance: `method: str` (`"paper"`, …), `varint count` and that many
//!   `(name: str, value: f32)` parameters, `seed: Option<u64>`,
//!   `trials: Option<u32>`, `transitions: Option<u32>` (absent = unknown);
//! * with flag [`FLAG_INPUT_SCALE`], the input scale: `dim` f32 `w_j`
//!   (finite, > 0). The model then works on `x'_j = w_j·x_j` (one f32
//!   multiply per component, before everything else, for both encodings):
//!   its support vectors, and an i16 model's quantization, are in those
//!   units, so one kernel width suits components of different ranges;
//! * for i16 only, the quantization: `gamma: f32`, `coef_frac: u8`, then
//!   per dimension `offset: f32`, `scale: f32`, `exponent: u8` (see
//!   [`crate::fixed`]);
//! * per action: f32 — `gamma: f32, bias: f32, n_sv: varint`; i16 —
//!   `n_sv: varint`;
//! * zero bytes up to the next multiple of 4 from the start of the file;
//! * the data, per action in order, each block padded with zeros to a
//!   multiple of 4 bytes: f32 — `n_sv` rows of `dim + 1` f32
//!   `(sv_0, …, sv_{dim−1}, coef)` in the lane-major order of
//!   [`kernel::lane_len`] (20 bytes per support vector in 4-D); i16 — the
//!   bias as i64 LE (units `2^−(F+16)`), then `n_sv` rows of `dim + 1` i16
//!   `(v_0, …, v_{dim−1}, c)` in index order (10 bytes per support vector in
//!   4-D).
//!
//! Names (world, observations, actions, method, parameters) are 1 to
//! [`NAME_MAX`] bytes of UTF-8 without ASCII control characters, commas or
//! double quotes (so that they can be CSV column names).
//!
//! # Version 1 (still read)
//!
//! `dim: u8`, the paper mode's [`TrainParams`] (five f32, then `l`, `m`,
//! `seed`, `trials`, `transitions` as varints), then a varint count of
//! actions, each `gamma: f32, bias: f32, n_sv: varint, sv: bytes, coef:
//! bytes` (`n_sv·dim` and `n_sv` raw f32). A version-1 file loads as an f32
//! model of the `"navigation"` world, trained by method `"paper"`, without
//! names.
//!
//! Every check happens once, at load: magic, version, flags, length, CRC,
//! structure, no trailing bytes, dimension and action count in range, names,
//! byte lengths consistent with `n_sv` and `dim`, every float finite,
//! `gamma > 0`, coefficients small enough that no decision value overflows.
//! After a successful load, evaluating decisions cannot fail except on an
//! invalid observation.

use core::fmt;

use crate::kernel::{self, ObservationError};
use crate::{MAX_ACTIONS, MAX_DIM, fixed};

/// The first four bytes of every model file.
pub const MAGIC: [u8; 4] = *b"SVRL";
/// The format version this crate writes (and the newest it reads).
pub const FORMAT_VERSION: u16 = 2;
/// The oldest format version this build reads: 1 with the feature
/// `format-v1` (default), else 2.
pub const OLDEST_FORMAT_VERSION: u16 = if cfg!(feature = "format-v1") { 1 } else { 2 };
/// Header flag: the payload holds an input scale (version 2).
pub const FLAG_INPUT_SCALE: u16 = 1;
/// Size of the fixed header in bytes.
pub const HEADER_LEN: usize = 16;
/// Longest name (world, observation, action, method, parameter) in bytes.
pub const NAME_MAX: usize = 32;
/// The world of every version-1 file.
pub const NAVIGATION: &str = "navigation";
/// The method name of the paper-exact learning mode (and of every version-1 file).
pub const PAPER_METHOD: &str = "paper";

/// The CRC-32 without a lookup table (`crc::NoTable`): bit by bit, 8 steps
/// per byte, so the loader carries no 1 KiB table into flash; a model is
/// checked once, at load.
const CRC32: crc::Crc<u32, crc::NoTable> =
    crc::Crc::<u32, crc::NoTable>::new(&crc::CRC_32_ISO_HDLC);

/// The CRC-32 (ISO-HDLC, the zlib/PNG one) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

/// How a model's decision functions are stored and evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// f32 support vectors and coefficients; the RBF kernel of [`kernel`].
    F32,
    /// int16 support vectors and coefficients in fixed point; the
    /// float-free kernel of [`fixed`].
    I16,
}

impl Encoding {
    /// The encoding's name: `"f32"` or `"i16"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::I16 => "i16",
        }
    }

    /// The encoding byte of a version-2 file.
    pub fn code(self) -> u8 {
        match self {
            Self::F32 => 0,
            Self::I16 => 1,
        }
    }
}

impl fmt::Display for Encoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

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
            Self::BadInputScale => f.write_str("model input scale is invalid (each must be a finite number > 0)"),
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
            Self::BadQuantization => f.write_str(
                "model quantization is invalid (scales must be > 0, the smallest exponent 16..=28 and the others at most 31 above it, coefficient fraction bits ≤ 30)",
            ),
            Self::BiasRange { action } => {
                write!(f, "action {action}: quantized bias is beyond ±2^62")
            }
            Self::TooLarge => f.write_str("model too large for the format"),
        }
    }
}

impl core::error::Error for ModelError {}

/// The paper mode's training parameters as version 1 stores them (and as
/// the trainer records them for [`PAPER_METHOD`]).
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// The names of [`TrainParams::named`], in order.
    pub const NAMES: [&'static str; 7] =
        ["sigma_value", "sigma_gen", "c", "epsilon", "d_th", "l", "m"];

    /// The method parameters as `(name, value)` pairs, in the order version
    /// 1 stores them (`seed`, `trials` and `transitions` are provenance
    /// fields of their own).
    pub fn named(&self) -> [(&'static str, f32); 7] {
        [
            ("sigma_value", self.sigma_value),
            ("sigma_gen", self.sigma_gen),
            ("c", self.c),
            ("epsilon", self.epsilon),
            ("d_th", self.d_th),
            ("l", self.l as f32),
            ("m", self.m as f32),
        ]
    }
}

/// The payload ended early or a varint, tag or length is out of range: the
/// cursor's one error, a unit so that passing it up costs no copies
/// (becomes [`ModelError::Malformed`]).
#[derive(Debug, Clone, Copy)]
struct Malformed;

impl From<Malformed> for ModelError {
    fn from(_: Malformed) -> Self {
        Self::Malformed
    }
}

/// Reads the payload field by field, in postcard's encoding.
#[derive(Debug, Clone, Copy)]
struct Cursor<'a> {
    rest: &'a [u8],
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Malformed> {
        if n > self.rest.len() {
            return Err(Malformed);
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }

    fn u8(&mut self) -> Result<u8, Malformed> {
        let (&b, tail) = self.rest.split_first().ok_or(Malformed)?;
        self.rest = tail;
        Ok(b)
    }

    fn f32(&mut self) -> Result<f32, Malformed> {
        let (b, tail) = self.rest.split_first_chunk::<4>().ok_or(Malformed)?;
        self.rest = tail;
        Ok(f32::from_le_bytes(*b))
    }

    /// An unsigned LEB128 varint of at most `max_bits` bits (postcard
    /// refuses values beyond the type, and so does this). The group that
    /// starts fewer than 7 bits below `max_bits` is the last one possible:
    /// it may neither continue nor carry bits beyond `max_bits`.
    fn varint(&mut self, max_bits: u32) -> Result<u64, Malformed> {
        let mut v = 0u64;
        let mut shift = 0u32;
        loop {
            let b = self.u8()?;
            let room = max_bits.saturating_sub(shift);
            if room < 7 && u32::from(b) >> room != 0 {
                return Err(Malformed);
            }
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
            shift += 7;
        }
    }

    fn u32(&mut self) -> Result<u32, Malformed> {
        u32::try_from(self.varint(32)?).map_err(|_| Malformed)
    }

    fn len(&mut self) -> Result<usize, Malformed> {
        usize::try_from(self.varint(32)?).map_err(|_| Malformed)
    }

    fn option_tag(&mut self) -> Result<bool, Malformed> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Malformed),
        }
    }

    fn bytes(&mut self) -> Result<&'a [u8], Malformed> {
        let n = self.len()?;
        self.take(n)
    }

    fn name(&mut self, field: NameField, index: usize) -> Result<&'a str, ModelError> {
        let b = self.bytes()?;
        check_name(b, field, index)
    }
}

/// A valid name of `field` from its bytes (see [`NAME_MAX`]).
fn check_name(b: &[u8], field: NameField, index: usize) -> Result<&str, ModelError> {
    if b.is_empty() || b.len() > NAME_MAX {
        return Err(ModelError::NameLength {
            field,
            index,
            len: b.len(),
        });
    }
    let s = utf8(b).ok_or(ModelError::NameNotUtf8 { field, index })?;
    // ASCII control characters, comma and double quote are single bytes
    // that occur in no other character's UTF-8 encoding.
    if b.iter()
        .any(|&c| c < 0x20 || c == 0x7f || c == b',' || c == b'"')
    {
        return Err(ModelError::NameCharacter { field, index });
    }
    Ok(s)
}

/// `b` as a `str` if it is valid UTF-8: the same answer as
/// `core::str::from_utf8` (the tests compare the two on every sequence of up
/// to three bytes and on every four-byte lead), in about a fifth of its code
/// on the chip and without its 256-byte table.
fn utf8(b: &[u8]) -> Option<&str> {
    let mut i = 0;
    while let Some(&lead) = b.get(i) {
        i += 1;
        if lead < 0x80 {
            continue;
        }
        // Decode one scalar value, then reject what is not one: a stray
        // continuation byte or a lead above 0xF4, an overlong form, a
        // surrogate, a value above U+10FFFF.
        let n = 1 + usize::from(lead >= 0xe0) + usize::from(lead >= 0xf0);
        let mut cp = u32::from(lead & (0x3f >> n));
        for _ in 0..n {
            let c = *b.get(i)?;
            if c & 0xc0 != 0x80 {
                return None;
            }
            cp = (cp << 6) | u32::from(c & 0x3f);
            i += 1;
        }
        let min = match n {
            1 => 0x80,
            2 => 0x800,
            _ => 0x1_0000,
        };
        if !(0xc0..=0xf4).contains(&lead)
            || cp < min
            || cp > 0x10_ffff
            || (0xd800..0xe000).contains(&cp)
        {
            return None;
        }
    }
    // SAFETY: the loop accepted only well-formed UTF-8 encodings of scalar
    // values (Unicode Table 3-7), so the whole slice is valid UTF-8.
    Some(unsafe { core::str::from_utf8_unchecked(b) })
}

/// A list of names borrowed from the file (checked at load).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Names<'a> {
    bytes: &'a [u8],
    count: usize,
}

impl<'a> Names<'a> {
    const NONE: Self = Self {
        bytes: &[],
        count: 0,
    };

    /// Number of names (0 when the file has none).
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether the file has no names here.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The names in order.
    pub fn iter(&self) -> impl Iterator<Item = &'a str> + 'a {
        let mut c = Cursor { rest: self.bytes };
        (0..self.count)
            .map_while(move |_| c.bytes().ok().and_then(|b| core::str::from_utf8(b).ok()))
    }

    /// Name `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<&'a str> {
        self.iter().nth(i)
    }

    /// The index of the name equal to `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.iter().position(|n| n == name)
    }
}

/// Reads `count` names of `field` and returns them as a borrowed list.
fn read_names<'a>(
    c: &mut Cursor<'a>,
    field: NameField,
    expected: usize,
) -> Result<Names<'a>, ModelError> {
    let count = c.len()?;
    if count != 0 && count != expected {
        return Err(ModelError::NameCount {
            field,
            found: count,
            expected,
        });
    }
    let start = c.rest;
    for i in 0..count {
        c.name(field, i)?;
    }
    let used = start.len() - c.rest.len();
    Ok(Names {
        bytes: start.get(..used).unwrap_or(&[]),
        count,
    })
}

/// The training method's parameters: `(name, value)` pairs.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ParamSource<'a> {
    /// Version 2: `count` encoded pairs, checked at load.
    Encoded { bytes: &'a [u8], count: usize },
    /// Version 1: the paper mode's fixed parameters, in the order of
    /// [`TrainParams::named`].
    V1([f32; 7]),
}

/// How a model was made, as far as is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Provenance<'a> {
    method: &'a str,
    params: ParamSource<'a>,
    seed: Option<u64>,
    trials: Option<u32>,
    transitions: Option<u32>,
}

impl<'a> Provenance<'a> {
    /// The learning method (`"paper"` for the paper-exact mode).
    pub fn method(&self) -> &'a str {
        self.method
    }

    /// The method's parameters as `(name, value)` pairs, in file order.
    pub fn params(&self) -> impl Iterator<Item = (&'a str, f32)> + 'a {
        let (mut c, count, v1) = match self.params {
            ParamSource::Encoded { bytes, count } => (Cursor { rest: bytes }, count, None),
            ParamSource::V1(v) => (Cursor { rest: &[] }, 0, Some(v)),
        };
        let encoded = (0..count).map_while(move |_| {
            let name = c.bytes().ok()?;
            let value = c.f32().ok()?;
            Some((core::str::from_utf8(name).ok()?, value))
        });
        let v1 = v1
            .into_iter()
            .flat_map(|v| TrainParams::NAMES.into_iter().zip(v));
        encoded.chain(v1)
    }

    /// Parameter `name`'s value, if recorded.
    pub fn param(&self, name: &str) -> Option<f32> {
        self.params().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    /// The learning run's seed, if known.
    pub fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// Trials run, if known.
    pub fn trials(&self) -> Option<u32> {
        self.trials
    }

    /// Transitions in the training data, if known.
    pub fn transitions(&self) -> Option<u32> {
        self.transitions
    }
}

/// A quantized model's common parameters (see [`crate::fixed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantization<'a> {
    gamma: f32,
    coef_frac: u8,
    /// The base exponent `E = min_j E_j`.
    base: u8,
    /// The per-dimension shifts `h_j = E_j − E`.
    shifts: [u8; MAX_DIM],
    /// Per dimension [`QUANT_DIM_BYTES`] bytes borrowed from the file:
    /// offset (f32 LE), scale (f32 LE), exponent `E_j`.
    dims: &'a [u8],
}

/// Bytes of one dimension's quantization record.
const QUANT_DIM_BYTES: usize = 9;

impl Quantization<'_> {
    /// The kernel γ the model was quantized for (all actions share it).
    pub fn gamma(&self) -> f32 {
        self.gamma
    }
    /// Kernel units per observation unit of dimension `j`, `s_j =
    /// √γ·2^(E_j/2)` (0 beyond the dimension).
    pub fn scale(&self, j: usize) -> f32 {
        self.dim_f32(j, 4)
    }
    /// The exponent `E_j` (half-bits) of dimension `j` (0 beyond it).
    pub fn exponent(&self, j: usize) -> u8 {
        self.dims.get(QUANT_DIM_BYTES * j + 8).copied().unwrap_or(0)
    }
    /// The base exponent `E = min_j E_j` (the argument is in units `2^−E`).
    pub fn base_exponent(&self) -> u8 {
        self.base
    }
    /// The per-dimension shifts `h_j = E_j − E`, `dim` values.
    pub fn dim_shifts(&self) -> &[u8] {
        let dim = self.dims.len() / QUANT_DIM_BYTES;
        self.shifts.get(..dim).unwrap_or(&[])
    }
    /// Fraction bits `F` of the coefficients (decisions have `F + 16`).
    pub fn coef_frac(&self) -> u8 {
        self.coef_frac
    }
    /// Fraction bits of the decision values (`F + 16`).
    pub fn decision_frac(&self) -> u32 {
        u32::from(self.coef_frac) + fixed::K_FRAC
    }
    /// Per-dimension offset `o_j` (0 beyond the dimension).
    pub fn offset(&self, j: usize) -> f32 {
        self.dim_f32(j, 0)
    }
    fn dim_f32(&self, j: usize, at: usize) -> f32 {
        let i = QUANT_DIM_BYTES * j + at;
        self.dims
            .get(i..i + 4)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map_or(0.0, f32::from_le_bytes)
    }
    /// Observation component `j` in kernel units.
    pub fn quantize(&self, j: usize, x: f32) -> i32 {
        fixed::quantize_coordinate(x, self.offset(j), self.scale(j))
    }
}

/// An observation in a quantized model's kernel units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QuantizedObservation {
    u: [i32; MAX_DIM],
    len: u8,
}

impl QuantizedObservation {
    /// An observation from kernel-unit coordinates (at most [`MAX_DIM`];
    /// each is clamped to `±32767`).
    pub fn new(coords: &[i32]) -> Self {
        let mut u = [0i32; MAX_DIM];
        let mut len = 0u8;
        for (slot, &c) in u.iter_mut().zip(coords) {
            *slot = c.clamp(-fixed::COORD_LIMIT, fixed::COORD_LIMIT);
            len += 1;
        }
        Self { u, len }
    }

    /// The coordinates.
    pub fn as_slice(&self) -> &[i32] {
        self.u.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

/// One action's stored data, borrowed from the file.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Data<'a> {
    /// Version 1: row-major support vectors and coefficients, unaligned.
    F32Split { sv: &'a [u8], coef: &'a [u8] },
    /// Version 2 f32: lane-major rows (read as `&[f32]` when they sit at a
    /// 4-byte boundary of a little-endian target).
    F32Rows(&'a [u8]),
    /// Version 2 i16: the bias (i64 LE), then the rows in index order
    /// (read as `&[i16]` when aligned).
    I16Rows(&'a [u8]),
}

/// The bytes as f32 if they start at a 4-byte boundary and the target is
/// little-endian (so a value's bytes are its file bytes).
fn aligned_f32(bytes: &[u8]) -> Option<&[f32]> {
    if cfg!(target_endian = "big") {
        return None;
    }
    // Safety: every bit pattern is a valid f32, and `align_to` only returns
    // the middle part at a correctly aligned address.
    let (head, mid, tail) = unsafe { bytes.align_to::<f32>() };
    (head.is_empty() && tail.is_empty()).then_some(mid)
}

/// The bytes as i16 if they start at a 2-byte boundary of a little-endian
/// target.
fn aligned_i16(bytes: &[u8]) -> Option<&[i16]> {
    if cfg!(target_endian = "big") {
        return None;
    }
    // Safety: every bit pattern is a valid i16, and `align_to` only returns
    // the middle part at a correctly aligned address.
    let (head, mid, tail) = unsafe { bytes.align_to::<i16>() };
    (head.is_empty() && tail.is_empty()).then_some(mid)
}

/// Bytes of the bias at the start of an i16 action's data block.
const I16_BIAS_BYTES: usize = 8;

/// The bias at the start of an i16 data block (checked at load).
fn i16_block_bias(block: &[u8]) -> i64 {
    block
        .first_chunk::<I16_BIAS_BYTES>()
        .map_or(0, |b| i64::from_le_bytes(*b))
}

/// One action's decision function, borrowing its bytes from the model file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionSvm<'a> {
    gamma: f32,
    bias: f32,
    n_sv: usize,
    dim: u8,
    data: Data<'a>,
}

impl<'a> ActionSvm<'a> {
    /// Kernel parameter γ = 1/(2σ²).
    pub fn gamma(&self) -> f32 {
        self.gamma
    }
    /// Bias b (for a one-class action the constant decision ±1); for a
    /// quantized model the fixed-point bias as f32.
    pub fn bias(&self) -> f32 {
        self.bias
    }
    /// A quantized action's bias in units of `2^−(F+16)` (0 for f32).
    pub fn bias_fixed(&self) -> i64 {
        match self.data {
            Data::I16Rows(bytes) => i16_block_bias(bytes),
            _ => 0,
        }
    }
    /// Number of support vectors.
    pub fn n_sv(&self) -> usize {
        self.n_sv
    }
    /// A version-2 f32 action's lane-major rows as f32 (see
    /// [`kernel::decision_lane_major`]), when they sit at a 4-byte boundary
    /// of a little-endian target.
    pub fn lane_major_rows(&self) -> Option<&'a [f32]> {
        match self.data {
            Data::F32Rows(bytes) => aligned_f32(bytes),
            _ => None,
        }
    }

    /// The stored data bytes of this action (layout depends on version and
    /// encoding; see the module docs).
    pub fn data_bytes(&self) -> &'a [u8] {
        match self.data {
            Data::F32Split { sv, .. } => sv,
            Data::F32Rows(bytes) | Data::I16Rows(bytes) => bytes,
        }
    }

    /// Support vector `i`'s row `(components, coefficient)` as stored: f32
    /// values, or for i16 the integers as f32 (kernel units, coefficient
    /// units) — see [`Model::to_spec`] for real values.
    fn raw_row(&self, i: usize, out: &mut [f32]) -> f32 {
        let dim = usize::from(self.dim);
        let f32_at = |b: &[u8], k: usize| {
            b.get(4 * k..4 * k + 4)
                .and_then(|s| <[u8; 4]>::try_from(s).ok())
                .map_or(0.0, f32::from_le_bytes)
        };
        match self.data {
            Data::F32Split { sv, coef } => {
                for (j, o) in out.iter_mut().enumerate().take(dim) {
                    *o = f32_at(sv, i * dim + j);
                }
                f32_at(coef, i)
            }
            Data::F32Rows(bytes) => {
                let p = kernel::lane_major_position(self.n_sv, i) * (dim + 1);
                for (j, o) in out.iter_mut().enumerate().take(dim) {
                    *o = f32_at(bytes, p + j);
                }
                f32_at(bytes, p + dim)
            }
            Data::I16Rows(bytes) => {
                let i16_at = |k: usize| {
                    bytes
                        .get(2 * k..2 * k + 2)
                        .and_then(|s| <[u8; 2]>::try_from(s).ok())
                        .map_or(0, i16::from_le_bytes)
                };
                let p = I16_BIAS_BYTES / 2 + i * (dim + 1);
                for (j, o) in out.iter_mut().enumerate().take(dim) {
                    *o = f32::from(i16_at(p + j));
                }
                f32::from(i16_at(p + dim))
            }
        }
    }

    /// The coefficients as stored, in support-vector order (f32 models:
    /// `α_i y_i`; i16 models: the integers `c_i`).
    pub fn coefs(&self) -> impl Iterator<Item = f32> + '_ {
        let mut row = [0.0f32; MAX_DIM];
        (0..self.n_sv).map(move |i| self.raw_row(i, &mut row))
    }

    /// All support-vector components as stored, row-major in support-vector
    /// order (f32 models: observation units; i16 models: kernel units).
    pub fn sv_values(&self) -> impl Iterator<Item = f32> + '_ {
        let dim = usize::from(self.dim);
        (0..self.n_sv).flat_map(move |i| {
            let mut row = [0.0f32; MAX_DIM];
            self.raw_row(i, &mut row);
            row.into_iter().take(dim)
        })
    }

    /// The f32 decision value at `x` (no validation; see [`Model::decisions`]).
    /// For an i16 action use [`Model::decisions`].
    #[inline(always)]
    pub fn decision_unchecked(&self, x: &[f32]) -> f32 {
        match self.data {
            Data::F32Split { sv, coef } if cfg!(feature = "format-v1") => {
                kernel::decision(sv, coef, self.gamma, self.bias, x)
            }
            Data::F32Split { .. } => self.bias,
            // Dimension 4 from aligned data: the fast kernel; anything else
            // (another dimension, or a file at an odd address) the byte-wise
            // lane-major loop, which gives the same bits. One general loop
            // instead of two keeps the chip's image small.
            Data::F32Rows(bytes) => match (aligned_f32(bytes), <&[f32; 4]>::try_from(x)) {
                (Some(rows), Ok(x4)) => {
                    kernel::decision_lane_major_dim4(rows, self.n_sv, self.gamma, self.bias, x4)
                }
                _ => kernel::decision_lane_major_bytes(bytes, self.n_sv, self.gamma, self.bias, x),
            },
            Data::I16Rows(_) => self.bias,
        }
    }

    /// The fixed-point decision value at `u` (kernel units; no validation).
    #[inline(always)]
    fn decision_fixed(&self, u: &[i32], q: &Quantization<'_>) -> i64 {
        match self.data {
            Data::I16Rows(block) => {
                let bias = i16_block_bias(block);
                let rows = block.get(I16_BIAS_BYTES..).unwrap_or(&[]);
                match aligned_i16(rows) {
                    Some(rows) => fixed::decision_i16(rows, u, q.dim_shifts(), q.base, bias),
                    None => fixed::decision_i16_bytes(rows, u, q.dim_shifts(), q.base, bias),
                }
            }
            _ => 0,
        }
    }
}

/// The decision values of all actions at one observation.
///
/// For a quantized model each value is the nearest f32 of the exact
/// fixed-point sum ([`fixed::fixed_to_f32`], integer operations only): same
/// sign, and the same comparisons except between sums closer than one part
/// in 2^24, which compare equal (both the policies and the chip use these
/// f32 values, so host and chip still agree bit for bit).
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

/// A loaded model: per-action decision functions borrowed from the bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<'a> {
    version: u16,
    dim: usize,
    encoding: Encoding,
    world: &'a str,
    observation_names: Names<'a>,
    action_names: Names<'a>,
    provenance: Provenance<'a>,
    quantization: Option<Quantization<'a>>,
    /// `dim` f32 LE input scales, if the file has them.
    input_scale: Option<&'a [u8]>,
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
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(ModelError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let flags = u16::from_le_bytes([f0, f1]);
        let known = if version >= 2 { FLAG_INPUT_SCALE } else { 0 };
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
            Self::read_v2(&mut c, payload.len(), flags & FLAG_INPUT_SCALE != 0)?
        };
        if !c.rest.is_empty() {
            return Err(ModelError::TrailingBytes {
                count: c.rest.len(),
            });
        }
        Ok(model)
    }

    fn read_v1(c: &mut Cursor<'a>) -> Result<Self, ModelError> {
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

    fn read_v2(c: &mut Cursor<'a>, payload_len: usize, scaled: bool) -> Result<Self, ModelError> {
        let dim = check_dim(c.u8()?)?;
        let count = usize::from(c.u8()?);
        check_action_count(count)?;
        let encoding = match c.u8()? {
            0 => Encoding::F32,
            1 if cfg!(feature = "int16") => Encoding::I16,
            code => return Err(ModelError::UnknownEncoding { code }),
        };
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
        // Per-action headers.
        let mut heads: heapless::Vec<(f32, f32, usize), MAX_ACTIONS> = heapless::Vec::new();
        for _ in 0..count {
            let head = match &quantization {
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
        let mut actions = heapless::Vec::new();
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
            if let (Encoding::I16, Some(q)) = (encoding, &quantization) {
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
        Ok(Self {
            version: 2,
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

    /// Validates `x` and puts it into the model's units: `w_j·x_j` with
    /// an input scale, `x` itself without.
    fn input(&self, x: &[f32]) -> Result<crate::world::Observation, ObservationError> {
        kernel::validate_observation(x, self.dim)?;
        let mut u =
            crate::world::Observation::from_slice(x).ok_or(ObservationError::WrongLength {
                found: x.len(),
                expected: self.dim,
            })?;
        if self.input_scale.is_some() {
            for (j, v) in u.as_mut_slice().iter_mut().enumerate() {
                *v *= self.input_scale(j);
            }
            kernel::validate_observation(u.as_slice(), self.dim)?;
        }
        Ok(u)
    }

    /// The file's format version (1 or 2).
    pub fn version(&self) -> u16 {
        self.version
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

    /// Support vectors over all actions.
    pub fn total_support_vectors(&self) -> usize {
        self.actions.iter().map(|a| a.n_sv).sum()
    }

    /// Bytes one support vector takes in the file: `4·(dim + 1)` for f32,
    /// `2·(dim + 1)` for i16.
    pub fn bytes_per_support_vector(&self) -> usize {
        match self.encoding {
            Encoding::F32 => 4 * (self.dim + 1),
            Encoding::I16 => 2 * (self.dim + 1),
        }
    }

    /// Validates `x` and evaluates every action's decision function. For a
    /// quantized model `x` is first put into kernel units
    /// ([`Model::quantize_observation`]).
    pub fn decisions(&self, x: &[f32]) -> Result<DecisionValues, ObservationError> {
        let u = self.input(x)?;
        let x = u.as_slice();
        if let (true, Some(q)) = (cfg!(feature = "int16"), &self.quantization) {
            return Ok(self.fixed_decisions(&quantize(q, x), q));
        }
        let mut out = DecisionValues::EMPTY;
        for (slot, a) in out.values.iter_mut().zip(self.actions.iter()) {
            *slot = a.decision_unchecked(x);
        }
        out.len = self.actions.len() as u8;
        Ok(out)
    }

    /// Validates `x` and puts it into a quantized model's kernel units
    /// (`None` for an f32 model).
    pub fn quantize_observation(
        &self,
        x: &[f32],
    ) -> Result<Option<QuantizedObservation>, ObservationError> {
        let u = self.input(x)?;
        Ok(self
            .quantization
            .as_ref()
            .map(|q| quantize(q, u.as_slice())))
    }

    /// A quantized model's decisions at an observation already in kernel
    /// units: integer arithmetic only. `None` for an f32 model or when `u`
    /// has the wrong dimension.
    pub fn decisions_quantized(&self, u: &QuantizedObservation) -> Option<DecisionValues> {
        let q = self.quantization.as_ref()?;
        (u.as_slice().len() == self.dim).then(|| self.fixed_decisions(u, q))
    }

    #[inline(never)]
    fn fixed_decisions(&self, u: &QuantizedObservation, q: &Quantization<'_>) -> DecisionValues {
        let mut out = DecisionValues::EMPTY;
        let frac = q.decision_frac();
        for (v, a) in out.values.iter_mut().zip(self.actions.iter()) {
            *v = fixed::fixed_to_f32(a.decision_fixed(u.as_slice(), q), frac);
        }
        out.len = self.actions.len() as u8;
        out
    }

    /// A quantized model's exact fixed-point decision values (units
    /// `2^−(F+16)`) at `u`; `None` for an f32 model or a wrong dimension.
    pub fn decisions_fixed(&self, u: &QuantizedObservation) -> Option<[i64; MAX_ACTIONS]> {
        let q = self.quantization.as_ref()?;
        if u.as_slice().len() != self.dim {
            return None;
        }
        let mut out = [0i64; MAX_ACTIONS];
        for (v, a) in out.iter_mut().zip(self.actions.iter()) {
            *v = a.decision_fixed(u.as_slice(), q);
        }
        Some(out)
    }

    /// Validates `x` and evaluates action `k` (`None` if there is no such action).
    pub fn decision(&self, k: usize, x: &[f32]) -> Result<Option<f32>, ObservationError> {
        let d = self.decisions(x)?;
        Ok(d.as_slice().get(k).copied())
    }
}

fn quantize(q: &Quantization<'_>, x: &[f32]) -> QuantizedObservation {
    let mut u = QuantizedObservation {
        u: [0; MAX_DIM],
        len: 0,
    };
    for (j, (slot, &xj)) in u.u.iter_mut().zip(x).enumerate() {
        *slot = q.quantize(j, xj);
        u.len += 1;
    }
    u
}

fn check_dim(dim: u8) -> Result<usize, ModelError> {
    let dim = usize::from(dim);
    if dim == 0 || dim > MAX_DIM {
        return Err(ModelError::BadDimension { dim });
    }
    Ok(dim)
}

fn check_action_count(count: usize) -> Result<(), ModelError> {
    if count == 0 || count > MAX_ACTIONS {
        return Err(ModelError::BadActionCount { count });
    }
    Ok(())
}

/// Skips the zero padding from payload offset `at` to the next multiple of
/// 4 from the start of the file (the header is 16 bytes).
fn skip_padding(c: &mut Cursor<'_>, at: usize) -> Result<(), ModelError> {
    let pad = (4 - (HEADER_LEN + at) % 4) % 4;
    let bytes = c.take(pad)?;
    if bytes.iter().any(|&b| b != 0) {
        return Err(ModelError::NonZeroPadding);
    }
    Ok(())
}

fn read_quantization<'a>(c: &mut Cursor<'a>, dim: usize) -> Result<Quantization<'a>, ModelError> {
    let gamma = c.f32()?;
    let coef_frac = c.u8()?;
    let dims = c.take(QUANT_DIM_BYTES * dim)?;
    let le = |b: &[u8], at: usize| {
        b.get(at..at + 4)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map_or(f32::NAN, f32::from_le_bytes)
    };
    let records = dims.chunks_exact(QUANT_DIM_BYTES);
    let finite = records
        .clone()
        .all(|r| le(r, 0).is_finite() && le(r, 4).is_finite());
    if !(gamma.is_finite() && finite) {
        return Err(ModelError::NonFinite { action: None });
    }
    if gamma <= 0.0 {
        return Err(ModelError::BadGamma { action: 0 });
    }
    let exponent = |r: &[u8]| r.get(8).copied().unwrap_or(0);
    let base = records.clone().map(exponent).min().unwrap_or(0);
    let mut shifts = [0u8; MAX_DIM];
    let mut valid = coef_frac <= fixed::MAX_COEF_FRAC
        && (fixed::MIN_EXPONENT..=fixed::MAX_EXPONENT).contains(&base);
    for (h, r) in shifts.iter_mut().zip(records) {
        *h = exponent(r).wrapping_sub(base);
        valid &= le(r, 4) > 0.0 && *h <= fixed::MAX_DIM_SHIFT;
    }
    if !valid {
        return Err(ModelError::BadQuantization);
    }
    Ok(Quantization {
        gamma,
        coef_frac,
        base,
        shifts,
        dims,
    })
}

/// The content checks of an f32 action: every value of the `values` bytes
/// (LE f32) finite, `gamma > 0`, no decision value can overflow; the
/// coefficients are the `coefs` values `first, first + stride, …`.
fn check_f32_action(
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

#[cfg(feature = "alloc")]
pub use writer::{ActionSpec, ModelSpec, ProvenanceSpec, QuantizedActionSpec, QuantizedSpec};

#[cfg(feature = "alloc")]
mod writer {
    //! The host-side writer: owned data in, model file bytes out (always
    //! the newest format version).
    use alloc::string::{String, ToString};
    use alloc::vec::Vec;

    use super::*;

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

        /// Encodes the model file (format version 2). The result passes
        /// every check of [`Model::from_bytes`], which is run on it before
        /// returning.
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
                p.extend(wire::encode(&wire::Fixed(w))?);
            }
            if let Some(q) = &quantization {
                p.extend(wire::encode(q)?);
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
            out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
            out.extend_from_slice(&flags.to_le_bytes());
            out.extend_from_slice(&len.to_le_bytes());
            out.extend_from_slice(&crc32(&p).to_le_bytes());
            out.extend_from_slice(&p);
            Model::from_bytes(&out)?;
            Ok(out)
        }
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
    fn i16_rows(
        k: usize,
        a: &QuantizedActionSpec,
        dim: usize,
    ) -> Result<wire::I16Block, ModelError> {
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

        /// One action's data block, serialised without a length or tag.
        pub enum Block {
            F32(Vec<f32>),
            I16(I16Block),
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
                input_scale: self
                    .has_input_scale()
                    .then(|| (0..self.dim).map(|j| self.input_scale(j)).collect()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::utf8;

    fn agree(b: &[u8]) {
        assert_eq!(
            utf8(b),
            core::str::from_utf8(b).ok(),
            "UTF-8 verdicts differ on {b:02x?}"
        );
    }

    #[test]
    fn utf8_agrees_with_core_on_every_short_sequence() {
        for a in 0..=255u8 {
            agree(&[a]);
            for b in 0..=255u8 {
                agree(&[a, b]);
                for c in 0..=255u8 {
                    agree(&[a, b, c]);
                }
            }
        }
    }

    #[test]
    fn utf8_agrees_with_core_on_four_byte_sequences() {
        // Every lead and second byte, with the third and fourth bytes at the
        // edges of and just outside the continuation range.
        let edges = [0x00, 0x7f, 0x80, 0x8f, 0x90, 0x9f, 0xa0, 0xbf, 0xc0, 0xff];
        for a in 0..=255u8 {
            for b in 0..=255u8 {
                for &c in &edges {
                    for &d in &edges {
                        agree(&[a, b, c, d]);
                        agree(&[b'x', a, b, c, d, b'y']);
                    }
                }
            }
        }
    }
}

//! The model file: a versioned, CRC-checked payload that the chip reads
//! **zero-copy** from flash, and (feature `alloc`) the writer that the
//! trainer uses, kept in this one module so reader and writer cannot drift:
//! [`error`](ModelError) (why a file is refused), the cursor and name checks,
//! [`provenance`](Provenance), [`quantization`](Quantization), the per-action
//! views ([`ActionSvm`]), the loader ([`Model::from_bytes`]) and the writer
//! (`ModelSpec::to_bytes`, feature `alloc`, which reads its output back
//! before returning).
//!
//! # Header (every version)
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `b"SVRL"` |
//! | 4..6 | format version, u16 little-endian: 1, 2 or 3 ([`FORMAT_VERSION`]) |
//! | 6..8 | flags, u16 LE: bit 0 [`FLAG_INPUT_SCALE`] (versions 2 and 3), the others must be 0 |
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
//! # Version 2: per action (written for [`Layout::PerAction`])
//!
//! `dim: u8`, `n_actions: u8`, `encoding: u8` (0 = f32, 1 = i16), then
//!
//! * `world: str` — the task the model was trained on (`"navigation"`);
//! * observation names: `varint count` (0, or `dim`) and that many `str`;
//! * action names: `varint count` (0, or `n_actions`) and that many `str`;
//! * provenance: `method: str` (`"paper"`, …), `varint count` and that many
//!   `(name: str, value: f32)` parameters, `seed: Option<u64>`,
//!   `trials: Option<u32>`, `transitions: Option<u32>` (absent = unknown);
//! * with flag [`FLAG_INPUT_SCALE`], the input scale: `dim: u8` again
//!   (so that a flag bit flipped in the header, which the CRC does not
//!   cover, is refused), then `dim` f32 `w_j` (finite, > 0). The model then works on `x'_j = w_j·x_j` (one f32
//!   multiply per component, before everything else, for both encodings
//!   and layouts): its support vectors, and an i16 model's quantization,
//!   are in those units, so one kernel width suits components of different
//!   ranges;
//! * for i16 only, the quantization: `gamma: f32`, `coef_frac: u8`, then
//!   per dimension `offset: f32`, `scale: f32`, `exponent: u8` (see
//!   [`crate::fixed`]);
//! * per action: f32 — `gamma: f32, bias: f32, n_sv: varint`; i16 —
//!   `n_sv: varint`;
//! * zero bytes up to the next multiple of 4 from the start of the file;
//! * the data, per action in order, each block padded with zeros to a
//!   multiple of 4 bytes: f32 — `n_sv` rows of `dim + 1` f32
//!   `(sv_0, …, sv_{dim−1}, coef)` in the lane-major order of
//!   [`crate::kernel::lane_len`] (20 bytes per support vector in 4-D); i16 — the
//!   bias as i64 LE (units `2^−(F+16)`), then `n_sv` rows of `dim + 1` i16
//!   `(v_0, …, v_{dim−1}, c)` in index order (10 bytes per support vector in
//!   4-D).
//!
//! Names (world, observations, actions, method, parameters) are 1 to
//! [`NAME_MAX`] bytes of UTF-8 without ASCII control characters, commas or
//! double quotes (so that they can be CSV column names).
//!
//! # Version 3: shared basis (written for [`Layout::SharedBasis`])
//!
//! One support set and γ for all actions, each support vector stored once
//! with one coefficient per action. As version 2, except for a `layout: u8`
//! = 1 ([`SHARED_BASIS_CODE`]) right after `encoding`; after the
//! quantization:
//!
//! * f32 — `gamma: f32`, `n_sv: varint`, then per action `bias: f32`;
//!   i16 — `n_sv: varint`, then per action `bias: i64` (zigzag varint,
//!   units `2^−(F+16)`);
//! * zero bytes up to the next multiple of 4 from the start of the file;
//! * the data, padded with zeros to a multiple of 4 bytes: f32 — `n_sv`
//!   rows of `dim + n_actions` f32 `(sv_0, …, sv_{dim−1}, coef_0, …,
//!   coef_{n_actions−1})` in the lane-major order of
//!   [`crate::kernel::lane_len`] (32 bytes per support vector in 4-D with 4
//!   actions, against 4 × 20 in version 2); i16 — `n_sv` rows of `dim +
//!   n_actions` i16 `(v_0, …, v_{dim−1}, c_0, …, c_{n_actions−1})` in index
//!   order (16 bytes per support vector in 4-D with 4 actions, against 4 ×
//!   10).
//!
//! Each action's decision value is bit for bit the value of the version-2
//! file of the same model ([`crate::kernel::shared_decisions`],
//! [`crate::fixed::decisions_i16_shared`]); a reader that knows only
//! versions 1 and 2 refuses the file as an unsupported version.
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

mod action;
mod cursor;
mod error;
mod provenance;
mod quantization;
mod reader;
mod shared;
#[cfg(feature = "alloc")]
mod writer;

pub use action::{ActionSvm, DecisionValues, SharedBasis};
pub use cursor::Names;
pub use error::{ModelError, NameField};
pub use provenance::{Provenance, TrainParams};
pub use quantization::{Quantization, QuantizedObservation};
pub use reader::Model;
#[cfg(feature = "alloc")]
pub use writer::{ActionSpec, ModelSpec, ProvenanceSpec, QuantizedActionSpec, QuantizedSpec};

/// The first four bytes of every model file.
pub const MAGIC: [u8; 4] = *b"SVRL";
/// The newest format version this build reads (and writes, for a
/// shared-basis model): [`SHARED_BASIS_VERSION`] with the feature
/// `shared-basis` (default), else [`PER_ACTION_VERSION`].
pub const FORMAT_VERSION: u16 = if cfg!(feature = "shared-basis") {
    SHARED_BASIS_VERSION
} else {
    PER_ACTION_VERSION
};
/// The version of a per-action file ([`Layout::PerAction`]), which the
/// writer still writes for models whose actions have their own support sets.
pub const PER_ACTION_VERSION: u16 = 2;
/// The version of a shared-basis file ([`Layout::SharedBasis`]).
pub const SHARED_BASIS_VERSION: u16 = 3;
/// The layout byte of a version-3 file (the only one defined). It sits
/// where a version-2 file has the world name's length, which is never 1
/// with a valid name there, so neither version's body reads as the other's.
pub const SHARED_BASIS_CODE: u8 = 1;
/// The oldest format version this build reads: 1 with the feature
/// `format-v1` (default), else 2.
pub const OLDEST_FORMAT_VERSION: u16 = if cfg!(feature = "format-v1") { 1 } else { 2 };
/// Header flag: the payload holds an input scale (versions 2 and 3).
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
    /// f32 support vectors and coefficients; the RBF kernel of [`crate::kernel`].
    F32,
    /// int16 support vectors and coefficients in fixed point; the
    /// float-free kernel of [`crate::fixed`].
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

/// How a model's support vectors are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Layout {
    /// Every action has its own support set and γ (format version 2; the
    /// paper's method, whose per-action SVMs have different support sets).
    #[default]
    PerAction,
    /// One support set and γ for every action, a coefficient per (support
    /// vector, action) and a bias per action (format version 3; `svm-q`,
    /// whose regressions share their support set): each support vector is
    /// stored and evaluated once for all actions.
    SharedBasis,
}

impl Layout {
    /// The layout's name: `"per-action"` or `"shared-basis"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::PerAction => "per-action",
            Self::SharedBasis => "shared-basis",
        }
    }

    /// The format version of a file with this layout.
    pub fn version(self) -> u16 {
        match self {
            Self::PerAction => PER_ACTION_VERSION,
            Self::SharedBasis => SHARED_BASIS_VERSION,
        }
    }
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Encoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

//! One action's decision function borrowed from the file ([`ActionSvm`]),
//! the typed views of its data, and the decision values of all actions at
//! one observation ([`DecisionValues`]); a shared-basis model's common
//! support set ([`SharedBasis`]), of which each action's view reads one
//! coefficient column.

use super::cursor::Cursor;
use super::{Encoding, Quantization};
use crate::{MAX_ACTIONS, MAX_DIM, fixed, kernel};

/// One action's stored data, borrowed from the file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Data<'a> {
    /// Version 1: row-major support vectors and coefficients, unaligned.
    F32Split { sv: &'a [u8], coef: &'a [u8] },
    /// Version 2 f32: lane-major rows (read as `&[f32]` when they sit at a
    /// 4-byte boundary of a little-endian target).
    F32Rows(&'a [u8]),
    /// Version 2 i16: the bias (i64 LE), then the rows in index order
    /// (read as `&[i16]` when aligned).
    I16Rows(&'a [u8]),
    /// Version 3 f32: column `action` of the shared lane-major rows.
    SharedF32 {
        rows: &'a [u8],
        action: u8,
        n_actions: u8,
    },
    /// Version 3 i16: column `action` of the shared block (from every
    /// action's bias, zigzag varints, through the padding to the rows in
    /// index order, which end it).
    SharedI16 {
        block: &'a [u8],
        action: u8,
        n_actions: u8,
    },
}

/// The bytes as f32 if they start at a 4-byte boundary and the target is
/// little-endian (so a value's bytes are its file bytes).
pub(super) fn aligned_f32(bytes: &[u8]) -> Option<&[f32]> {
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
pub(super) fn aligned_i16(bytes: &[u8]) -> Option<&[i16]> {
    if cfg!(target_endian = "big") {
        return None;
    }
    // Safety: every bit pattern is a valid i16, and `align_to` only returns
    // the middle part at a correctly aligned address.
    let (head, mid, tail) = unsafe { bytes.align_to::<i16>() };
    (head.is_empty() && tail.is_empty()).then_some(mid)
}

/// Bytes of the bias at the start of an i16 action's data block.
pub(super) const I16_BIAS_BYTES: usize = 8;

/// The bias at the start of an i16 data block (checked at load).
pub(super) fn i16_block_bias(block: &[u8]) -> i64 {
    block
        .first_chunk::<I16_BIAS_BYTES>()
        .map_or(0, |b| i64::from_le_bytes(*b))
}

/// One action's decision function, borrowing its bytes from the model file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionSvm<'a> {
    pub(super) gamma: f32,
    pub(super) bias: f32,
    pub(super) n_sv: usize,
    pub(super) dim: u8,
    pub(super) data: Data<'a>,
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
            Data::SharedI16 { block, action, .. } => shared_i16_bias(block, action),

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
            Data::SharedF32 { rows, .. } => rows,
            Data::SharedI16 {
                block, n_actions, ..
            } => shared_i16_rows(block, self.n_sv, self.dim, n_actions),
        }
    }

    /// Support vector `i`'s row `(components, coefficient)` as stored: f32
    /// values, or for i16 the integers as f32 (kernel units, coefficient
    /// units) — see [`Model::to_spec`](super::Model::to_spec) for real values.
    pub(super) fn raw_row(&self, i: usize, out: &mut [f32]) -> f32 {
        let dim = usize::from(self.dim);
        let f32_at = |b: &[u8], k: usize| {
            b.get(4 * k..4 * k + 4)
                .and_then(|s| <[u8; 4]>::try_from(s).ok())
                .map_or(0.0, f32::from_le_bytes)
        };
        let i16_le_at = |b: &[u8], k: usize| {
            b.get(2 * k..2 * k + 2)
                .and_then(|s| <[u8; 2]>::try_from(s).ok())
                .map_or(0, i16::from_le_bytes)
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
            Data::SharedF32 {
                rows,
                action,
                n_actions,
            } => {
                let row_len = dim + usize::from(n_actions);
                let p = kernel::lane_major_position(self.n_sv, i) * row_len;
                for (j, o) in out.iter_mut().enumerate().take(dim) {
                    *o = f32_at(rows, p + j);
                }
                f32_at(rows, p + dim + usize::from(action))
            }
            Data::SharedI16 {
                block,
                action,
                n_actions,
            } => {
                let rows = shared_i16_rows(block, self.n_sv, self.dim, n_actions);
                let p = i * (dim + usize::from(n_actions));
                for (j, o) in out.iter_mut().enumerate().take(dim) {
                    *o = f32::from(i16_le_at(rows, p + j));
                }
                f32::from(i16_le_at(rows, p + dim + usize::from(action)))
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

    /// The f32 decision value at `x` (no validation; see [`Model::decisions`](super::Model::decisions)).
    /// For an i16 action use [`Model::decisions`](super::Model::decisions).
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
            Data::SharedF32 {
                rows,
                action,
                n_actions,
            } if cfg!(feature = "shared-basis") => {
                // Every action's value with this action's bias: its own is
                // the same bits (a lane sum does not depend on the biases).
                let biases = [self.bias; MAX_ACTIONS];
                let biases = biases.get(..usize::from(n_actions)).unwrap_or(&[]);
                let values = shared_f32(rows, self.n_sv, self.gamma, biases, x);
                values
                    .get(usize::from(action))
                    .copied()
                    .unwrap_or(self.bias)
            }
            Data::SharedF32 { .. } => self.bias,
            Data::I16Rows(_) | Data::SharedI16 { .. } => self.bias,
        }
    }

    /// The fixed-point decision value at `u` (kernel units; no validation).
    #[inline(always)]
    pub(super) fn decision_fixed(&self, u: &[i32], q: &Quantization<'_>) -> i64 {
        match self.data {
            Data::I16Rows(block) => {
                let bias = i16_block_bias(block);
                let rows = block.get(I16_BIAS_BYTES..).unwrap_or(&[]);
                match aligned_i16(rows) {
                    Some(rows) => fixed::decision_i16(rows, u, q.dim_shifts(), q.base, bias),
                    None => fixed::decision_i16_bytes(rows, u, q.dim_shifts(), q.base, bias),
                }
            }
            Data::SharedI16 {
                block,
                action,
                n_actions,
            } if cfg!(feature = "shared-basis") => {
                let sums = shared_fixed(block, self.n_sv, n_actions, u, q);
                sums.get(usize::from(action)).copied().unwrap_or(0)
            }
            _ => 0,
        }
    }
}

/// A shared-basis f32 model's decision values (see
/// [`kernel::shared_decisions`]): the aligned 4-D fast path, or the
/// byte-wise loop, which gives the same bits. Not inlined: the model's
/// decisions and each action's view share one copy on the chip.
#[inline(never)]
pub(super) fn shared_f32(
    rows: &[u8],
    n: usize,
    gamma: f32,
    biases: &[f32],
    x: &[f32],
) -> [f32; MAX_ACTIONS] {
    match (aligned_f32(rows), x.len()) {
        (Some(r), 4) => kernel::shared_decisions(r, n, gamma, biases, x),
        _ => kernel::shared_decisions_bytes(rows, n, gamma, biases, x),
    }
}

/// An i16 shared block's bias of `action`: its zigzag varint (checked at
/// load).
pub(super) fn shared_i16_bias(block: &[u8], action: u8) -> i64 {
    let mut c = Cursor { rest: block };
    let mut v = 0;
    for _ in 0..=action {
        v = c.zigzag().unwrap_or(0);
    }
    v
}

/// An i16 shared block's rows: its last `n·(dim + n_actions)` i16.
pub(super) fn shared_i16_rows(block: &[u8], n: usize, dim: u8, n_actions: u8) -> &[u8] {
    let len = n
        .saturating_mul(usize::from(dim) + usize::from(n_actions))
        .saturating_mul(2);
    block.get(block.len().saturating_sub(len)..).unwrap_or(&[])
}

/// The fixed-point decision values (units `2^−(F+16)`, biases added) of
/// an i16 shared block at `u`: the aligned or the byte-wise kernel.
#[inline(never)]
pub(super) fn shared_fixed(
    block: &[u8],
    n: usize,
    n_actions: u8,
    u: &[i32],
    q: &Quantization<'_>,
) -> [i64; MAX_ACTIONS] {
    let mut b = [0i64; MAX_ACTIONS];
    let mut c = Cursor { rest: block };
    for slot in b.iter_mut().take(usize::from(n_actions)) {
        *slot = c.zigzag().unwrap_or(0);
    }
    let biases = b.get(..usize::from(n_actions)).unwrap_or(&[]);
    let rows = shared_i16_rows(block, n, u.len() as u8, n_actions);
    match aligned_i16(rows) {
        Some(r) => fixed::decisions_i16_shared(r, u, q.dim_shifts(), q.base, biases),
        None => fixed::decisions_i16_shared_bytes(rows, u, q.dim_shifts(), q.base, biases),
    }
}

/// A shared-basis model's common data (format version 3), borrowed from
/// the file: one support set and γ for every action, a coefficient per
/// (support vector, action) and a bias per action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedBasis<'a> {
    pub(super) gamma: f32,
    pub(super) n_sv: usize,
    pub(super) dim: u8,
    pub(super) n_actions: u8,
    /// f32: the lane-major rows; i16: every action's bias (zigzag
    /// varints), the padding and the rows in index order.
    pub(super) data: &'a [u8],
    pub(super) encoding: Encoding,
}

impl<'a> SharedBasis<'a> {
    /// Kernel γ of every action.
    pub fn gamma(&self) -> f32 {
        self.gamma
    }
    /// Distinct support vectors (rows).
    pub fn n_sv(&self) -> usize {
        self.n_sv
    }
    /// Values per row: `dim + n_actions` (the support vector, then one
    /// coefficient per action).
    pub fn row_len(&self) -> usize {
        usize::from(self.dim) + usize::from(self.n_actions)
    }
    /// Number of actions (coefficients per row).
    pub fn n_actions(&self) -> usize {
        usize::from(self.n_actions)
    }
    /// The rows' bytes as stored (f32: lane-major; i16: index order, after
    /// the biases). Each action's bias is its [`ActionSvm::bias`] (and
    /// [`ActionSvm::bias_fixed`]).
    pub fn data_bytes(&self) -> &'a [u8] {
        match self.encoding {
            Encoding::F32 => self.data,
            Encoding::I16 => shared_i16_rows(self.data, self.n_sv, self.dim, self.n_actions),
        }
    }
    /// An f32 model's lane-major rows as f32 (see
    /// [`kernel::shared_decisions`]), when they sit at a 4-byte boundary of
    /// a little-endian target.
    pub fn lane_major_rows(&self) -> Option<&'a [f32]> {
        match self.encoding {
            Encoding::F32 => aligned_f32(self.data),
            Encoding::I16 => None,
        }
    }
    /// An i16 model's rows as i16, when they sit at a 2-byte boundary of a
    /// little-endian target.
    pub fn i16_rows(&self) -> Option<&'a [i16]> {
        match self.encoding {
            Encoding::F32 => None,
            Encoding::I16 => aligned_i16(self.data_bytes()),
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
    pub(super) values: [f32; MAX_ACTIONS],
    pub(super) len: u8,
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

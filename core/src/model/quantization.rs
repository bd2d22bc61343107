//! An int16 model's common parameters ([`Quantization`]: γ, fraction bits,
//! per-dimension offset, scale and exponent) and observations put into its
//! kernel units ([`QuantizedObservation`]).

use super::ModelError;
use super::cursor::Cursor;
use crate::{MAX_DIM, fixed};

/// A quantized model's common parameters (see [`crate::fixed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantization<'a> {
    pub(super) gamma: f32,
    pub(super) coef_frac: u8,
    /// The base exponent `E = min_j E_j`.
    pub(super) base: u8,
    /// The per-dimension shifts `h_j = E_j − E`.
    pub(super) shifts: [u8; MAX_DIM],
    /// Per dimension [`QUANT_DIM_BYTES`] bytes borrowed from the file:
    /// offset (f32 LE), scale (f32 LE), exponent `E_j`.
    pub(super) dims: &'a [u8],
}

/// Bytes of one dimension's quantization record.
pub(super) const QUANT_DIM_BYTES: usize = 9;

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
    pub(super) u: [i32; MAX_DIM],
    pub(super) len: u8,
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

pub(super) fn quantize(q: &Quantization<'_>, x: &[f32]) -> QuantizedObservation {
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

pub(super) fn read_quantization<'a>(
    c: &mut Cursor<'a>,
    dim: usize,
) -> Result<Quantization<'a>, ModelError> {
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

//! # svrl-ffi: the C API of svrl-core
//!
//! A C program (firmware or host) loads an svrl model file from a pointer and
//! a length and asks for actions, through the same `svrl_core` code that the
//! trainer, `firmware-sim` and the Rust firmware run, so it decides exactly
//! as they do. The header `include/svrl.h` is generated from this file by
//! `cbindgen` (`ffi/cbindgen.toml`) and says what a caller must guarantee.
//!
//! * [`svrl_model_load`]: every check of [`Model::from_bytes`] into a
//!   caller-allocated [`SvrlModel`] that borrows the model bytes (no copy, no
//!   heap); [`svrl_model_get_info`] tells its dimension and action count.
//! * [`svrl_rng_seed`]: the caller-owned generator of the random rules
//!   ([`SvrlRng`], PCG32 seeded as `SvrlRng::seed_from_u64`).
//! * [`svrl_decide`]: validates the observation, evaluates every `g_k` and
//!   selects an action ([`SvrlPolicy`]) with the recommended deploy rule
//!   (`SVRL_POLICY_EPSILON_GREEDY` with `SVRL_RECOMMENDED_EPSILON`, svrl-core's
//!   `Policy::RECOMMENDED`), greedy, or the paper's rule.
//! * [`svrl_status_message`]: a static message per status code.
//!
//! Every function checks its pointers (null, alignment), lengths and
//! handles and returns a status code; none panics, allocates or keeps global
//! state. On an error nothing is written to the outputs.
#![cfg_attr(target_os = "none", no_std)]
#![warn(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

use core::ffi::c_char;
use core::mem::{align_of, size_of};
use core::ptr;

use rand::SeedableRng;
use svrl_core::kernel::ObservationError;
use svrl_core::model::{FORMAT_VERSION, ModelError};
use svrl_core::policy::{self, Policy, PolicyError};
use svrl_core::{MAX_ACTIONS, MAX_DIM, Model};

/// A status code: `SVRL_OK` (0) or one of the `SVRL_ERR_*` codes (> 0).
pub type SvrlStatus = i32;

/// Success.
pub const SVRL_OK: SvrlStatus = 0;
/// A required pointer argument is NULL.
pub const SVRL_ERR_NULL_POINTER: SvrlStatus = 1;
/// A pointer is not aligned for its type (`svrl_model`, `svrl_rng`, `float`,
/// `uint32_t`, `svrl_model_info`).
pub const SVRL_ERR_MISALIGNED: SvrlStatus = 2;
/// A byte length larger than `PTRDIFF_MAX`, or one that runs past the end of
/// the address space from its pointer.
pub const SVRL_ERR_BAD_LENGTH: SvrlStatus = 3;
/// The output buffer for the decision values holds fewer than the model's
/// action count.
pub const SVRL_ERR_BUFFER_TOO_SMALL: SvrlStatus = 4;
/// The `svrl_model` was never loaded, or its last `svrl_model_load` failed.
pub const SVRL_ERR_NOT_LOADED: SvrlStatus = 5;
/// The `svrl_rng` was never seeded with `svrl_rng_seed`.
pub const SVRL_ERR_RNG_NOT_SEEDED: SvrlStatus = 6;
/// `svrl_policy.kind` is not one of `SVRL_POLICY_GREEDY`,
/// `SVRL_POLICY_PAPER` and `SVRL_POLICY_EPSILON_GREEDY`.
pub const SVRL_ERR_BAD_POLICY: SvrlStatus = 7;
/// `svrl_policy.epsilon` of the paper's rule or of epsilon-greedy is NaN or
/// outside [0, 1].
pub const SVRL_ERR_BAD_EPSILON: SvrlStatus = 8;

/// Model: fewer bytes than the 16-byte header.
pub const SVRL_ERR_MODEL_TOO_SHORT: SvrlStatus = 20;
/// Model: the bytes do not start with "SVRL".
pub const SVRL_ERR_MODEL_BAD_MAGIC: SvrlStatus = 21;
/// Model: a format version this library does not read.
pub const SVRL_ERR_MODEL_UNSUPPORTED_VERSION: SvrlStatus = 22;
/// Model: reserved header flags are set.
pub const SVRL_ERR_MODEL_UNKNOWN_FLAGS: SvrlStatus = 23;
/// Model: the header's payload length disagrees with the length given
/// (truncated or padded).
pub const SVRL_ERR_MODEL_LENGTH_MISMATCH: SvrlStatus = 24;
/// Model: the payload's CRC-32 does not match the header (corrupt).
pub const SVRL_ERR_MODEL_CRC_MISMATCH: SvrlStatus = 25;
/// Model: the payload is not a valid model body.
pub const SVRL_ERR_MODEL_MALFORMED: SvrlStatus = 26;
/// Model: bytes follow the model body inside the payload.
pub const SVRL_ERR_MODEL_TRAILING_BYTES: SvrlStatus = 27;
/// Model: observation dimension 0 or above `SVRL_MAX_DIM`.
pub const SVRL_ERR_MODEL_BAD_DIMENSION: SvrlStatus = 28;
/// Model: action count 0 or above `SVRL_MAX_ACTIONS`.
pub const SVRL_ERR_MODEL_BAD_ACTION_COUNT: SvrlStatus = 29;
/// Model: an action's support-vector bytes do not hold `n_sv * dim` floats.
pub const SVRL_ERR_MODEL_SUPPORT_VECTOR_LENGTH: SvrlStatus = 30;
/// Model: an action's coefficient bytes do not hold `n_sv` floats.
pub const SVRL_ERR_MODEL_COEFFICIENT_LENGTH: SvrlStatus = 31;
/// Model: a support vector, coefficient, bias or parameter is NaN or infinite.
pub const SVRL_ERR_MODEL_NON_FINITE: SvrlStatus = 32;
/// Model: an action's kernel gamma is not positive.
pub const SVRL_ERR_MODEL_BAD_GAMMA: SvrlStatus = 33;
/// Model: coefficients so large that a decision value could overflow.
pub const SVRL_ERR_MODEL_DECISION_OVERFLOW: SvrlStatus = 34;
/// Model: too large for the format.
pub const SVRL_ERR_MODEL_TOO_LARGE: SvrlStatus = 35;
/// Model: rejected by a check that has no code of its own in this version of
/// the API (the message names the kind only generally).
pub const SVRL_ERR_MODEL_INVALID: SvrlStatus = 39;
/// The model's encoding is neither f32 nor int16.
pub const SVRL_ERR_MODEL_UNKNOWN_ENCODING: SvrlStatus = 60;
/// A name in the model (world, observation, action, method, parameter) is not UTF-8.
pub const SVRL_ERR_MODEL_NAME_NOT_UTF8: SvrlStatus = 61;
/// A name in the model is empty or longer than the format allows.
pub const SVRL_ERR_MODEL_NAME_LENGTH: SvrlStatus = 62;
/// A name in the model holds a control character, a comma or a double quote.
pub const SVRL_ERR_MODEL_NAME_CHARACTER: SvrlStatus = 63;
/// The model's observation or action names do not match its dimension or action count.
pub const SVRL_ERR_MODEL_NAME_COUNT: SvrlStatus = 64;
/// The model's alignment padding is not zero.
pub const SVRL_ERR_MODEL_NON_ZERO_PADDING: SvrlStatus = 65;
/// The int16 model's quantization parameters are out of range.
pub const SVRL_ERR_MODEL_BAD_QUANTIZATION: SvrlStatus = 66;
/// An int16 model's bias is out of the range its kernel can add.
pub const SVRL_ERR_MODEL_BIAS_RANGE: SvrlStatus = 67;
/// A format-3 model's layout byte names no known layout.
pub const SVRL_ERR_MODEL_UNKNOWN_LAYOUT: SvrlStatus = 68;

/// Observation: its length is not the model's dimension.
pub const SVRL_ERR_OBSERVATION_LENGTH: SvrlStatus = 40;
/// Observation: a component is NaN or infinite.
pub const SVRL_ERR_OBSERVATION_NOT_FINITE: SvrlStatus = 41;
/// Observation: a component's magnitude exceeds 1e6 (a sensor fault).
pub const SVRL_ERR_OBSERVATION_OUT_OF_RANGE: SvrlStatus = 42;
/// Observation: rejected by a check that has no code of its own in this
/// version of the API.
pub const SVRL_ERR_OBSERVATION_INVALID: SvrlStatus = 49;

/// `svrl_policy.kind`: the largest decision value, ties to the lowest index;
/// draws no random number (the generator may be NULL).
pub const SVRL_POLICY_GREEDY: u32 = 0;
/// `svrl_policy.kind`: the paper's rule: with probability `epsilon` a
/// uniformly random action, else one of the actions with `g_k > 0`
/// uniformly, else a uniformly random one, drawing from the caller's
/// `svrl_rng`.
pub const SVRL_POLICY_PAPER: u32 = 1;
/// `svrl_policy.kind`: epsilon-greedy: with probability `epsilon` a uniformly
/// random action, else the largest decision value (ties to the lowest
/// index), drawing from the caller's `svrl_rng`. With `epsilon =
/// SVRL_RECOMMENDED_EPSILON` (0.1) it is the recommended deploy rule:
/// `{SVRL_POLICY_EPSILON_GREEDY, SVRL_RECOMMENDED_EPSILON}`.
pub const SVRL_POLICY_EPSILON_GREEDY: u32 = 2;
/// Epsilon of the recommended deploy rule (svrl-core's `Policy::RECOMMENDED`):
/// on the trainer's default (`svm-q`) models it succeeds in 100 % of 10 runs
/// x 1000 starts, where greedy succeeds in 98.79 % (94.7 % in the worst
/// run; the svrl repository's `docs/results/ablation.md`).
pub const SVRL_RECOMMENDED_EPSILON: f32 = 0.1;

/// The largest number of actions a model may have (size of a values buffer
/// that fits every model).
pub const SVRL_MAX_ACTIONS: u32 = 8;
/// The largest observation dimension a model may have.
pub const SVRL_MAX_DIM: u32 = 16;
/// The newest model format version this library reads (it also reads
/// every older one svrl-core reads): 3, the shared-basis layout.
pub const SVRL_FORMAT_VERSION: u32 = 3;
/// Longest name in a model file, in bytes (`svrl_model_info.world` holds
/// one more for the terminating NUL).
pub const SVRL_NAME_MAX: u32 = 32;
/// Bytes of `svrl_model_info.world`: `SVRL_NAME_MAX` and the NUL.
pub const SVRL_WORLD_BYTES: usize = 33;
/// `svrl_model_info.encoding` of an f32 model.
pub const SVRL_ENCODING_F32: u32 = 0;
/// `svrl_model_info.encoding` of an int16 (quantized) model.
pub const SVRL_ENCODING_I16: u32 = 1;
/// `svrl_model_info.layout` of a model whose actions have their own support
/// sets (format version 1 or 2).
pub const SVRL_LAYOUT_PER_ACTION: u32 = 0;
/// `svrl_model_info.layout` of a shared-basis model (format version 3): one
/// support set for all actions, each support vector evaluated once.
pub const SVRL_LAYOUT_SHARED_BASIS: u32 = 1;

/// Size of `svrl_model` in `size_t` words (pointer-sized on the targets
/// svrl supports): 512 bytes on 32-bit targets, 1024 on 64-bit ones.
pub const SVRL_MODEL_WORDS: usize = 128;
/// Size of `svrl_rng` in 64-bit words (24 bytes).
pub const SVRL_RNG_WORDS: usize = 3;

const _: () = assert!(SVRL_MAX_ACTIONS as usize == MAX_ACTIONS);
const _: () = assert!(SVRL_RECOMMENDED_EPSILON == Policy::RECOMMENDED_EPSILON);
const _: () = assert!(SVRL_MAX_DIM as usize == MAX_DIM);
const _: () = assert!(SVRL_FORMAT_VERSION == FORMAT_VERSION as u32);
const _: () = assert!(SVRL_NAME_MAX as usize == svrl_core::model::NAME_MAX);
const _: () = assert!(SVRL_WORLD_BYTES == SVRL_NAME_MAX as usize + 1);

/// A loaded model: caller-allocated storage (static, stack or inside a
/// struct; no heap), `SVRL_MODEL_WORDS` words. Its contents are private.
///
/// Zero it before first use (`svrl_model m = {0};`, or static storage) so
/// that a use before a successful `svrl_model_load` is reported as
/// `SVRL_ERR_NOT_LOADED`. After loading it borrows the model bytes: they
/// must stay valid and unchanged as long as the handle is used. It holds no
/// pointer into itself, so a byte copy of a loaded handle is a loaded handle.
#[repr(C)]
pub union SvrlModel {
    /// Private.
    _opaque: [usize; SVRL_MODEL_WORDS],
    /// Aligns the storage for 64-bit members.
    _align: u64,
}

/// The generator of the random rules: caller-allocated, `SVRL_RNG_WORDS`
/// 64-bit words, contents private. Seed it with `svrl_rng_seed`; each
/// `svrl_decide` with `SVRL_POLICY_EPSILON_GREEDY` or `SVRL_POLICY_PAPER`
/// advances it. The same seed and the same observations in the same order
/// give the same actions as `firmware-sim replay --observations FILE
/// --policy epsilon-greedy|paper --epsilon E --seed SEED` (epsilon-greedy
/// with epsilon 0.1 is firmware-sim's default).
#[repr(C)]
pub struct SvrlRng {
    /// Private.
    _opaque: [u64; SVRL_RNG_WORDS],
}

/// How `svrl_decide` chooses an action.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvrlPolicy {
    /// `SVRL_POLICY_EPSILON_GREEDY` (recommended), `SVRL_POLICY_GREEDY` or
    /// `SVRL_POLICY_PAPER`.
    pub kind: u32,
    /// Exploration probability of `SVRL_POLICY_EPSILON_GREEDY` (recommended:
    /// `SVRL_RECOMMENDED_EPSILON`, 0.1) or `SVRL_POLICY_PAPER` (the paper:
    /// 0.3), in [0, 1]; ignored by greedy.
    pub epsilon: f32,
}

/// What a loaded model is.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SvrlModelInfo {
    /// Observation dimension: the length `svrl_decide` expects.
    pub dim: u32,
    /// Number of actions: the values `svrl_decide` writes.
    pub n_actions: u32,
    /// Support vectors over all actions (a shared-basis model's count once
    /// per action, as in its per-action file).
    pub n_support_vectors: u32,
    /// Format version of the model file (1, 2 or 3).
    pub format_version: u32,
    /// How the decision functions are stored: `SVRL_ENCODING_F32` or
    /// `SVRL_ENCODING_I16`.
    pub encoding: u32,
    /// How the support vectors are laid out: `SVRL_LAYOUT_PER_ACTION` or
    /// `SVRL_LAYOUT_SHARED_BASIS`.
    pub layout: u32,
    /// Support vectors stored and evaluated (decision cost is
    /// proportional): a shared-basis model's rows, else `n_support_vectors`.
    pub n_distinct_support_vectors: u32,
    /// The world the model was trained on (`"navigation"` for version-1
    /// files), NUL-terminated.
    pub world: [c_char; SVRL_WORLD_BYTES],
}

/// "SVRL" in the handle's first word marks a loaded model.
const LOADED: usize = 0x5356_524c;
/// "PCG3" in the generator's first word marks a seeded one.
const SEEDED: u64 = 0x5043_4733;

/// What an [`SvrlModel`] holds once loaded.
#[repr(C)]
struct Loaded {
    magic: usize,
    model: Model<'static>,
}

/// What an [`SvrlRng`] holds once seeded.
#[repr(C)]
struct Seeded {
    magic: u64,
    rng: svrl_core::SvrlRng,
}

const _: () = assert!(size_of::<Loaded>() <= size_of::<SvrlModel>());
const _: () = assert!(align_of::<Loaded>() <= align_of::<SvrlModel>());
const _: () = assert!(size_of::<Seeded>() <= size_of::<SvrlRng>());
const _: () = assert!(align_of::<Seeded>() <= align_of::<SvrlRng>());

fn aligned<T>(p: *const T, align: usize) -> bool {
    (p as usize).is_multiple_of(align)
}

/// Checks `model` and returns the loaded model it holds.
///
/// # Safety
///
/// `model` is NULL or points to a readable `SvrlModel` that is zeroed or was
/// passed to `svrl_model_load`, whose model bytes are still valid.
unsafe fn loaded<'h>(model: *const SvrlModel) -> Result<&'h Model<'static>, SvrlStatus> {
    if model.is_null() {
        return Err(SVRL_ERR_NULL_POINTER);
    }
    if !aligned(model, align_of::<Loaded>()) {
        return Err(SVRL_ERR_MISALIGNED);
    }
    let slot = model.cast::<Loaded>();
    // Safety: `slot` is non-null, aligned, and points to at least
    // `size_of::<Loaded>()` readable bytes (caller contract); the first word
    // is an integer, valid for any bit pattern.
    let magic = unsafe { (&raw const (*slot).magic).read() };
    if magic != LOADED {
        return Err(SVRL_ERR_NOT_LOADED);
    }
    // Safety: the magic is written only after a valid `Model` was written to
    // this slot by `svrl_model_load` (and cleared before any reload), and the
    // borrowed bytes are still valid by the caller contract.
    Ok(unsafe { &(*slot).model })
}

/// Loads a model file from `bytes[0..len]` into `*model`, running every
/// check of the format (magic, version, flags, length, CRC-32, structure,
/// dimension and action count, lengths, finiteness, gamma, overflow bound).
///
/// Nothing is copied: `*model` borrows the bytes, which need no alignment
/// and must stay valid and unchanged while the handle is used (a
/// `const uint8_t[]` in flash is). On any error `*model` is left not loaded
/// (a later `svrl_decide` on it returns `SVRL_ERR_NOT_LOADED`).
///
/// Returns `SVRL_OK`, `SVRL_ERR_NULL_POINTER` (`model` or `bytes` NULL),
/// `SVRL_ERR_MISALIGNED` (`model`), `SVRL_ERR_BAD_LENGTH` or one of the
/// `SVRL_ERR_MODEL_*` codes.
///
/// # Safety
///
/// `model` is NULL or points to writable storage of `sizeof(svrl_model)`
/// bytes; `bytes` is NULL or points to `len` readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn svrl_model_load(
    model: *mut SvrlModel,
    bytes: *const u8,
    len: usize,
) -> SvrlStatus {
    if model.is_null() || bytes.is_null() {
        return SVRL_ERR_NULL_POINTER;
    }
    if !aligned(model, align_of::<Loaded>()) {
        return SVRL_ERR_MISALIGNED;
    }
    let slot = model.cast::<Loaded>();
    // Safety: `slot` is non-null, aligned and points to writable storage of
    // `size_of::<SvrlModel>() >= size_of::<Loaded>()` bytes (caller contract).
    unsafe { (&raw mut (*slot).magic).write(0) };
    if len > isize::MAX as usize || (bytes as usize).checked_add(len).is_none() {
        return SVRL_ERR_BAD_LENGTH;
    }
    // Safety: `bytes` is non-null and points to `len` readable bytes (caller
    // contract), `len` fits `isize` and does not wrap the address space; the
    // caller keeps them valid and unchanged while the handle is used, which
    // is what the `'static` borrow stands for.
    let data: &'static [u8] = unsafe { core::slice::from_raw_parts(bytes, len) };
    match Model::from_bytes(data) {
        Ok(m) => {
            // Safety: as above; the magic is written last, after the model.
            unsafe {
                (&raw mut (*slot).model).write(m);
                (&raw mut (*slot).magic).write(LOADED);
            }
            SVRL_OK
        }
        Err(e) => model_status(&e),
    }
}

/// Writes what the loaded `*model` is to `*info`.
///
/// Returns `SVRL_OK`, `SVRL_ERR_NULL_POINTER`, `SVRL_ERR_MISALIGNED` or
/// `SVRL_ERR_NOT_LOADED`.
///
/// # Safety
///
/// `model` is NULL or a zeroed or loaded `svrl_model` whose model bytes are
/// still valid; `info` is NULL or points to a writable `svrl_model_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn svrl_model_get_info(
    model: *const SvrlModel,
    info: *mut SvrlModelInfo,
) -> SvrlStatus {
    // Safety: forwarded caller contract.
    let m = match unsafe { loaded(model) } {
        Ok(m) => m,
        Err(s) => return s,
    };
    if info.is_null() {
        return SVRL_ERR_NULL_POINTER;
    }
    if !aligned(info, align_of::<SvrlModelInfo>()) {
        return SVRL_ERR_MISALIGNED;
    }
    let mut world = [0 as c_char; SVRL_WORLD_BYTES];
    // The loader checked the name: 1 to SVRL_NAME_MAX bytes, no NUL (a
    // control character), so the last byte stays the terminator.
    for (slot, &b) in world
        .iter_mut()
        .zip(m.world().as_bytes())
        .take(SVRL_NAME_MAX as usize)
    {
        *slot = b as c_char;
    }
    let out = SvrlModelInfo {
        dim: m.dim() as u32,
        n_actions: m.n_actions() as u32,
        n_support_vectors: u32::try_from(m.total_support_vectors()).unwrap_or(u32::MAX),
        format_version: u32::from(m.version()),
        encoding: match m.encoding() {
            svrl_core::model::Encoding::F32 => SVRL_ENCODING_F32,
            svrl_core::model::Encoding::I16 => SVRL_ENCODING_I16,
        },
        layout: match m.layout() {
            svrl_core::model::Layout::PerAction => SVRL_LAYOUT_PER_ACTION,
            svrl_core::model::Layout::SharedBasis => SVRL_LAYOUT_SHARED_BASIS,
        },
        n_distinct_support_vectors: u32::try_from(m.distinct_support_vectors()).unwrap_or(u32::MAX),
        world,
    };
    // Safety: `info` is non-null, aligned and writable (caller contract).
    unsafe { info.write(out) };
    SVRL_OK
}

/// Seeds `*rng` as `SvrlRng::seed_from_u64(seed)` (PCG32), the generator
/// `firmware-sim --seed SEED` and the Rust firmware use.
///
/// Returns `SVRL_OK`, `SVRL_ERR_NULL_POINTER` or `SVRL_ERR_MISALIGNED`.
///
/// # Safety
///
/// `rng` is NULL or points to writable storage of `sizeof(svrl_rng)` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn svrl_rng_seed(rng: *mut SvrlRng, seed: u64) -> SvrlStatus {
    if rng.is_null() {
        return SVRL_ERR_NULL_POINTER;
    }
    if !aligned(rng, align_of::<Seeded>()) {
        return SVRL_ERR_MISALIGNED;
    }
    let value = Seeded {
        magic: SEEDED,
        rng: svrl_core::SvrlRng::seed_from_u64(seed),
    };
    // Safety: `rng` is non-null, aligned and points to writable storage of
    // `size_of::<SvrlRng>() >= size_of::<Seeded>()` bytes (caller contract).
    unsafe { rng.cast::<Seeded>().write(value) };
    SVRL_OK
}

/// Decides an action for one observation: validates it (length = the
/// model's dimension, every component finite and within +-1e6), evaluates
/// every action's decision value `g_k` and chooses with `policy`.
///
/// * `observation[0..observation_len]`: the observation (`float`, aligned).
/// * `rng`: the generator for `SVRL_POLICY_EPSILON_GREEDY` and
///   `SVRL_POLICY_PAPER` (seeded with `svrl_rng_seed`, advanced by the
///   draws); ignored by greedy, may then be NULL.
/// * `*action`: the chosen action, `0..n_actions`.
/// * `values[0..n_actions]`: the decision values `g_k` in action order, if
///   `values` is not NULL; `values_len` is its capacity (at least the
///   model's action count, `SVRL_MAX_ACTIONS` always suffices). Pass NULL
///   and 0 to skip them.
///
/// On any error nothing is written (and `*rng` is not advanced). Returns
/// `SVRL_OK`, `SVRL_ERR_NULL_POINTER`, `SVRL_ERR_MISALIGNED`,
/// `SVRL_ERR_NOT_LOADED`, `SVRL_ERR_BAD_POLICY`, `SVRL_ERR_BAD_EPSILON`,
/// `SVRL_ERR_RNG_NOT_SEEDED`, `SVRL_ERR_BUFFER_TOO_SMALL` or one of the
/// `SVRL_ERR_OBSERVATION_*` codes.
///
/// # Safety
///
/// `model` is NULL or a zeroed or loaded `svrl_model` whose model bytes are
/// still valid; `observation` is NULL or points to `observation_len`
/// readable floats; `rng` is NULL or a zeroed or seeded `svrl_rng` not used
/// by another thread meanwhile; `action` is NULL or writable; `values` is
/// NULL or points to `values_len` writable floats; the outputs do not
/// overlap the inputs or each other.
#[allow(clippy::too_many_arguments)]
#[unsafe(no_mangle)]
pub unsafe extern "C" fn svrl_decide(
    model: *const SvrlModel,
    observation: *const f32,
    observation_len: usize,
    policy: SvrlPolicy,
    rng: *mut SvrlRng,
    action: *mut u32,
    values: *mut f32,
    values_len: usize,
) -> SvrlStatus {
    // Safety: forwarded caller contract.
    let m = match unsafe { loaded(model) } {
        Ok(m) => m,
        Err(s) => return s,
    };
    if observation.is_null() || action.is_null() || (values.is_null() && values_len > 0) {
        return SVRL_ERR_NULL_POINTER;
    }
    if !aligned(observation, align_of::<f32>())
        || !aligned(action, align_of::<u32>())
        || !aligned(values, align_of::<f32>())
    {
        return SVRL_ERR_MISALIGNED;
    }
    let n = m.n_actions();
    if !values.is_null() && values_len < n {
        return SVRL_ERR_BUFFER_TOO_SMALL;
    }
    let policy = match policy.kind {
        SVRL_POLICY_GREEDY => Policy::Greedy,
        SVRL_POLICY_PAPER => match Policy::paper(policy.epsilon) {
            Ok(p) => p,
            Err(e) => return policy_status(&e),
        },
        SVRL_POLICY_EPSILON_GREEDY => match Policy::epsilon_greedy(policy.epsilon) {
            Ok(p) => p,
            Err(e) => return policy_status(&e),
        },
        _ => return SVRL_ERR_BAD_POLICY,
    };
    if observation_len != m.dim() {
        return SVRL_ERR_OBSERVATION_LENGTH;
    }
    // Copy the observation first, so no reference into caller memory is
    // alive while the outputs are written.
    let mut x = [0.0f32; MAX_DIM];
    let x = match x.get_mut(..observation_len) {
        Some(x) => x,
        None => return SVRL_ERR_OBSERVATION_LENGTH,
    };
    // Safety: `observation` is non-null, aligned and points to
    // `observation_len` readable floats (caller contract); `x` is a local
    // buffer of that length, so the two do not overlap.
    unsafe { ptr::copy_nonoverlapping(observation, x.as_mut_ptr(), observation_len) };
    let decision = match policy {
        // The C kinds above never give `Guarded` (it needs an episode's
        // memory, which the C API does not hold).
        Policy::Greedy | Policy::Guarded { .. } => {
            // Greedy draws nothing; a local generator stands in.
            let mut unused = svrl_core::SvrlRng::seed_from_u64(0);
            policy::select(policy, Some(m), n, x, &mut unused)
        }
        Policy::Paper { .. } | Policy::EpsilonGreedy { .. } => {
            if rng.is_null() {
                return SVRL_ERR_NULL_POINTER;
            }
            if !aligned(rng, align_of::<Seeded>()) {
                return SVRL_ERR_MISALIGNED;
            }
            let slot = rng.cast::<Seeded>();
            // Safety: non-null, aligned, readable storage of an `SvrlRng`
            // (caller contract); the magic is an integer.
            if unsafe { (&raw const (*slot).magic).read() } != SEEDED {
                return SVRL_ERR_RNG_NOT_SEEDED;
            }
            // Safety: the magic is written together with a valid generator
            // by `svrl_rng_seed`; no other reference to it exists during
            // this call (caller contract: not shared meanwhile, no overlap).
            let r = unsafe { &mut (*slot).rng };
            policy::select(policy, Some(m), n, x, r)
        }
    };
    let decision = match decision {
        Ok(d) => d,
        Err(e) => return observation_status(&e),
    };
    let g = decision.values.as_slice();
    if !values.is_null() {
        // Safety: `values` is non-null, aligned and points to
        // `values_len >= n == g.len()` writable floats that do not overlap
        // `g` (a local) (caller contract).
        unsafe { ptr::copy_nonoverlapping(g.as_ptr(), values, g.len()) };
    }
    // Safety: `action` is non-null, aligned and writable (caller contract).
    unsafe { action.write(decision.action as u32) };
    SVRL_OK
}

/// A static, NUL-terminated English message for a status code (never NULL;
/// "unknown status code" for a code this library does not define).
#[unsafe(no_mangle)]
pub extern "C" fn svrl_status_message(status: SvrlStatus) -> *const c_char {
    message(status).as_ptr()
}

/// The status code of a model error. A kind this version of the API has no
/// code for is `SVRL_ERR_MODEL_INVALID`.
pub fn model_status(e: &ModelError) -> SvrlStatus {
    match e {
        ModelError::TooShort { .. } => SVRL_ERR_MODEL_TOO_SHORT,
        ModelError::BadMagic => SVRL_ERR_MODEL_BAD_MAGIC,
        ModelError::UnsupportedVersion { .. } => SVRL_ERR_MODEL_UNSUPPORTED_VERSION,
        ModelError::UnknownFlags { .. } => SVRL_ERR_MODEL_UNKNOWN_FLAGS,
        ModelError::LengthMismatch { .. } => SVRL_ERR_MODEL_LENGTH_MISMATCH,
        ModelError::CrcMismatch { .. } => SVRL_ERR_MODEL_CRC_MISMATCH,
        ModelError::Malformed => SVRL_ERR_MODEL_MALFORMED,
        ModelError::TrailingBytes { .. } => SVRL_ERR_MODEL_TRAILING_BYTES,
        ModelError::BadDimension { .. } => SVRL_ERR_MODEL_BAD_DIMENSION,
        ModelError::BadActionCount { .. } => SVRL_ERR_MODEL_BAD_ACTION_COUNT,
        ModelError::SupportVectorLength { .. } => SVRL_ERR_MODEL_SUPPORT_VECTOR_LENGTH,
        ModelError::CoefficientLength { .. } => SVRL_ERR_MODEL_COEFFICIENT_LENGTH,
        ModelError::NonFinite { .. } => SVRL_ERR_MODEL_NON_FINITE,
        ModelError::BadGamma { .. } => SVRL_ERR_MODEL_BAD_GAMMA,
        ModelError::DecisionOverflow { .. } => SVRL_ERR_MODEL_DECISION_OVERFLOW,
        ModelError::TooLarge => SVRL_ERR_MODEL_TOO_LARGE,
        ModelError::UnknownEncoding { .. } => SVRL_ERR_MODEL_UNKNOWN_ENCODING,
        ModelError::NameNotUtf8 { .. } => SVRL_ERR_MODEL_NAME_NOT_UTF8,
        ModelError::NameLength { .. } => SVRL_ERR_MODEL_NAME_LENGTH,
        ModelError::NameCharacter { .. } => SVRL_ERR_MODEL_NAME_CHARACTER,
        ModelError::NameCount { .. } => SVRL_ERR_MODEL_NAME_COUNT,
        ModelError::NonZeroPadding => SVRL_ERR_MODEL_NON_ZERO_PADDING,
        ModelError::BadQuantization => SVRL_ERR_MODEL_BAD_QUANTIZATION,
        ModelError::BiasRange { .. } => SVRL_ERR_MODEL_BIAS_RANGE,
        ModelError::UnknownLayout { .. } => SVRL_ERR_MODEL_UNKNOWN_LAYOUT,
        _ => SVRL_ERR_MODEL_INVALID,
    }
}

/// The status code of an observation error.
pub fn observation_status(e: &ObservationError) -> SvrlStatus {
    match e {
        ObservationError::WrongLength { .. } => SVRL_ERR_OBSERVATION_LENGTH,
        ObservationError::NotFinite { .. } => SVRL_ERR_OBSERVATION_NOT_FINITE,
        ObservationError::OutOfRange { .. } => SVRL_ERR_OBSERVATION_OUT_OF_RANGE,
        _ => SVRL_ERR_OBSERVATION_INVALID,
    }
}

fn policy_status(e: &PolicyError) -> SvrlStatus {
    match e {
        PolicyError::BadEpsilon { .. } => SVRL_ERR_BAD_EPSILON,
        _ => SVRL_ERR_BAD_POLICY,
    }
}

/// Every status code with its message, in code order.
pub const STATUSES: [(SvrlStatus, &core::ffi::CStr); 39] = [
    (SVRL_OK, c"ok"),
    (
        SVRL_ERR_NULL_POINTER,
        c"a required pointer argument is NULL",
    ),
    (
        SVRL_ERR_MISALIGNED,
        c"a pointer is not aligned for its type",
    ),
    (
        SVRL_ERR_BAD_LENGTH,
        c"a length is larger than PTRDIFF_MAX or runs past the end of the address space",
    ),
    (
        SVRL_ERR_BUFFER_TOO_SMALL,
        c"the decision-values buffer is smaller than the model's action count",
    ),
    (
        SVRL_ERR_NOT_LOADED,
        c"the model handle is not loaded (never loaded, or its last load failed)",
    ),
    (
        SVRL_ERR_RNG_NOT_SEEDED,
        c"the random number generator was never seeded",
    ),
    (
        SVRL_ERR_BAD_POLICY,
        c"unknown policy kind (expected SVRL_POLICY_GREEDY, SVRL_POLICY_PAPER or SVRL_POLICY_EPSILON_GREEDY)",
    ),
    (
        SVRL_ERR_BAD_EPSILON,
        c"epsilon of the paper's rule or of epsilon-greedy must be within [0, 1]",
    ),
    (
        SVRL_ERR_MODEL_TOO_SHORT,
        c"model file too short: the header alone is 16 bytes",
    ),
    (
        SVRL_ERR_MODEL_BAD_MAGIC,
        c"not an svrl model: the file does not start with \"SVRL\"",
    ),
    (
        SVRL_ERR_MODEL_UNSUPPORTED_VERSION,
        c"unsupported model format version",
    ),
    (
        SVRL_ERR_MODEL_UNKNOWN_FLAGS,
        c"model header has unknown flags",
    ),
    (
        SVRL_ERR_MODEL_LENGTH_MISMATCH,
        c"model payload length mismatch (truncated or padded)",
    ),
    (
        SVRL_ERR_MODEL_CRC_MISMATCH,
        c"model CRC mismatch (the file is corrupt)",
    ),
    (
        SVRL_ERR_MODEL_MALFORMED,
        c"model payload is malformed (not a valid model body)",
    ),
    (
        SVRL_ERR_MODEL_TRAILING_BYTES,
        c"model payload has trailing bytes after the body",
    ),
    (
        SVRL_ERR_MODEL_BAD_DIMENSION,
        c"model observation dimension is out of range 1..=16",
    ),
    (
        SVRL_ERR_MODEL_BAD_ACTION_COUNT,
        c"model action count is out of range 1..=8",
    ),
    (
        SVRL_ERR_MODEL_SUPPORT_VECTOR_LENGTH,
        c"model support vectors do not fit n_sv * dim (dimension mismatch)",
    ),
    (
        SVRL_ERR_MODEL_COEFFICIENT_LENGTH,
        c"model coefficients do not fit n_sv",
    ),
    (
        SVRL_ERR_MODEL_NON_FINITE,
        c"model holds a NaN or infinite value",
    ),
    (SVRL_ERR_MODEL_BAD_GAMMA, c"model kernel gamma must be > 0"),
    (
        SVRL_ERR_MODEL_DECISION_OVERFLOW,
        c"model coefficients are so large that a decision value could overflow",
    ),
    (SVRL_ERR_MODEL_TOO_LARGE, c"model too large for the format"),
    (
        SVRL_ERR_MODEL_INVALID,
        c"model rejected by a check of the loader",
    ),
    (
        SVRL_ERR_OBSERVATION_LENGTH,
        c"invalid observation: its length is not the model's dimension",
    ),
    (
        SVRL_ERR_OBSERVATION_NOT_FINITE,
        c"invalid observation: a component is NaN or infinite",
    ),
    (
        SVRL_ERR_OBSERVATION_OUT_OF_RANGE,
        c"invalid observation: a component is beyond +-1e6",
    ),
    (SVRL_ERR_OBSERVATION_INVALID, c"invalid observation"),
    (
        SVRL_ERR_MODEL_UNKNOWN_ENCODING,
        c"model encoding is unknown (neither f32 nor int16)",
    ),
    (
        SVRL_ERR_MODEL_NAME_NOT_UTF8,
        c"a name in the model is not UTF-8",
    ),
    (
        SVRL_ERR_MODEL_NAME_LENGTH,
        c"a name in the model is empty or too long",
    ),
    (
        SVRL_ERR_MODEL_NAME_CHARACTER,
        c"a name in the model holds a forbidden character",
    ),
    (
        SVRL_ERR_MODEL_NAME_COUNT,
        c"the model's name count does not match its dimension or actions",
    ),
    (
        SVRL_ERR_MODEL_NON_ZERO_PADDING,
        c"model padding bytes are not zero",
    ),
    (
        SVRL_ERR_MODEL_BAD_QUANTIZATION,
        c"int16 model quantization parameters are out of range",
    ),
    (
        SVRL_ERR_MODEL_BIAS_RANGE,
        c"int16 model bias is out of range",
    ),
    (
        SVRL_ERR_MODEL_UNKNOWN_LAYOUT,
        c"model layout is unknown (format 3 reads 1 = shared basis)",
    ),
];

fn message(status: SvrlStatus) -> &'static core::ffi::CStr {
    STATUSES
        .iter()
        .find(|(s, _)| *s == status)
        .map_or(c"unknown status code", |(_, m)| m)
}

/// Bare-metal targets: a panic (none is reachable: the crate denies the
/// panicking constructs and the `panic-never` build proves it at link time)
/// traps with an undefined instruction, which the C firmware's HardFault
/// handler sees.
#[cfg(all(target_os = "none", not(test), not(feature = "panic-never")))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        #[cfg(target_arch = "arm")]
        // Safety: `udf` raises an UsageFault/HardFault; it touches no memory.
        unsafe {
            core::arch::asm!("udf #0");
        }
        core::hint::spin_loop();
    }
}

/// Link-time panic freedom: this symbol is defined nowhere, so a program
/// fails to link against the library if any call to the panic handler
/// survives optimisation.
#[cfg(all(target_os = "none", not(test), feature = "panic-never"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        fn svrl_ffi_panic_is_reachable() -> !;
    }
    // Safety: never executed; the link fails if this is reachable.
    unsafe { svrl_ffi_panic_is_reachable() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_status_has_a_distinct_message_and_codes_are_sorted() {
        for w in STATUSES.windows(2) {
            assert!(w[0].0 < w[1].0, "codes out of order at {}", w[1].0);
        }
        let mut msgs: Vec<_> = STATUSES.iter().map(|(_, m)| m.to_bytes()).collect();
        msgs.sort();
        msgs.dedup();
        assert_eq!(msgs.len(), STATUSES.len());
        for (s, m) in STATUSES {
            assert_eq!(message(s), m);
            assert!(!m.to_bytes().is_empty());
        }
        assert_eq!(message(-1).to_bytes(), b"unknown status code");
        assert_eq!(message(10_000).to_bytes(), b"unknown status code");
    }

    #[test]
    fn storage_sizes_are_the_documented_ones() {
        // The header's figures: SVRL_MODEL_WORDS words of size_t (512 bytes
        // on 32-bit targets, 1024 on 64-bit ones), 24 bytes of generator.
        assert_eq!(
            size_of::<SvrlModel>(),
            SVRL_MODEL_WORDS * size_of::<usize>()
        );
        assert_eq!(size_of::<SvrlRng>(), 24);
        assert_eq!(align_of::<SvrlRng>(), align_of::<u64>());
    }
}

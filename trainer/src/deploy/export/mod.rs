//! `trainer export`: a model as C source, for firmware written in C.
//!
//! * `c-array`: the model file itself as an aligned `const uint8_t NAME[]`
//!   and its length `NAME_len` (what `xxd -i` users expect), with a header.
//!   Load it with svrl-ffi's `svrl_model_load(&model, NAME, NAME_len)`: every
//!   check of the format runs on the chip, and decisions are svrl-core's, bit
//!   for bit.
//! * `cmsis-dsp`: per action, the arrays and parameters of a CMSIS-DSP
//!   `arm_svm_rbf_instance_f32` (support vectors, dual coefficients,
//!   intercept, gamma, classes `{0, 1}`) and an `NAME_init` that initialises
//!   one instance per action with `arm_svm_rbf_init_f32`, for firmware that
//!   already ships CMSIS-DSP. `arm_svm_rbf_predict_f32` then returns 1 for
//!   action `k` exactly when `intercept + Σ dual_i·exp(−gamma‖x − sv_i‖²) > 0`,
//!   the same function as svrl's `g_k(x) > 0`, evaluated with CMSIS's `expf`
//!   and summation order (so the sign can differ where `g_k` is within
//!   rounding of 0). Floats are written as C99 hexadecimal literals, which
//!   every C compiler reads back to the same bits.
//!
//! Both formats are a `NAME.c` and a `NAME.h` ([`export`]); the binary
//! writes them into the output directory. The C name is checked by
//! [`check_name`] against the identifiers in [`reserved`]; both formats
//! state the model's deploy rule in their comments ([`rule`]).

pub mod c_array;
pub mod cmsis_dsp;
pub mod reserved;
pub mod rule;

use svrl_core::Model;
use svrl_core::model::Encoding;

use reserved::{C_KEYWORDS, HEADER_NAMES, LIBRARY_NAMES};

/// What `trainer export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// The model file as a `const uint8_t[]` and its length (for svrl-ffi).
    CArray,
    /// Per-action `arm_svm_rbf_instance_f32` arrays and parameters (CMSIS-DSP).
    CmsisDsp,
}

impl ExportFormat {
    /// The default C name (file stem and identifier prefix).
    pub fn default_name(self) -> &'static str {
        match self {
            Self::CArray => "svrl_model_data",
            Self::CmsisDsp => "svrl_cmsis",
        }
    }
}

/// Why a model cannot be exported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// The C name is not a C identifier.
    #[error(
        "--name {0:?} is not a C identifier (letters, digits and `_`, not starting with a digit, at most 63 characters)"
    )]
    Name(String),
    /// The C name is an identifier that the generated C cannot use.
    #[error("--name {0:?} {1}; choose another")]
    ReservedName(String, &'static str),
    /// The bytes are not a valid model file.
    #[error("invalid model: {0}")]
    Model(#[from] svrl_core::ModelError),
    /// CMSIS-DSP's RBF SVM is f32; an int16 model has no such form.
    #[error(
        "the cmsis-dsp export needs an f32 model (this one is {0}); export the f32 model it was quantized from"
    )]
    NotF32(&'static str),
}

/// The C source and header (`NAME.c`, `NAME.h`) of the model file `bytes`
/// in `format`; `origin` names the file in the generated comments.
pub fn export(
    bytes: &[u8],
    format: ExportFormat,
    name: &str,
    origin: &str,
) -> Result<(String, String), ExportError> {
    check_name(name)?;
    let model = Model::from_bytes(bytes)?;
    match format {
        ExportFormat::CArray => Ok(c_array::c_array(bytes, model.version(), name, origin)),
        ExportFormat::CmsisDsp => {
            if model.encoding() != Encoding::F32 {
                return Err(ExportError::NotF32(model.encoding().name()));
            }
            Ok(cmsis_dsp::cmsis_dsp(&model, name, origin))
        }
    }
}

/// Whether `name` can be the C name: a C identifier of at most 63
/// characters that the generated files can use as it is — not a C or C++
/// keyword ([`C_KEYWORDS`]), not a name the C standard reserves (a leading
/// `_`; `_t` at the end; `str`, `mem`, `wcs`, `is` or `to` and a lowercase
/// letter), not a name of the C library or of the headers the exports
/// include ([`LIBRARY_NAMES`]), and not the name of a header that
/// `NAME.h` would shadow ([`HEADER_NAMES`]).
pub fn check_name(name: &str) -> Result<(), ExportError> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name.len() <= 63;
    if !ok {
        return Err(ExportError::Name(name.to_string()));
    }
    let reserved = |why| Err(ExportError::ReservedName(name.to_string(), why));
    if C_KEYWORDS.contains(&name) {
        return reserved("is a C or C++ keyword");
    }
    if name.starts_with('_') {
        return reserved("begins with `_`, which the C standard reserves");
    }
    if name.ends_with("_t") {
        return reserved("ends in `_t`, which POSIX reserves for types");
    }
    let lower_after = |prefix: &str| {
        name.strip_prefix(prefix)
            .and_then(|r| r.chars().next())
            .is_some_and(|c| c.is_ascii_lowercase())
    };
    if ["str", "mem", "wcs", "is", "to"]
        .into_iter()
        .any(lower_after)
    {
        return reserved(
            "begins like the C library's future names (str, mem, wcs, is, to + a lowercase letter)",
        );
    }
    if LIBRARY_NAMES.contains(&name) {
        return reserved("is a name of the C library or of the headers the export includes");
    }
    if HEADER_NAMES.contains(&name) || name.starts_with("arm_") || name.starts_with("cmsis") {
        return reserved("would name a header (NAME.h) that shadows a system or CMSIS header");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::c_array::c_array;
    use super::cmsis_dsp::cmsis_dsp;
    use super::*;
    use svrl_core::model::{ActionSpec, Layout, ModelSpec};

    fn spec() -> ModelSpec {
        ModelSpec::new(
            2,
            vec![
                ActionSpec {
                    gamma: 2.0,
                    bias: -0.25,
                    support_vectors: vec![0.5, -1.0, 0.25, 0.125],
                    coefs: vec![1.5, -0.75],
                },
                ActionSpec {
                    gamma: 2.0,
                    bias: 1.0,
                    support_vectors: vec![],
                    coefs: vec![],
                },
            ],
        )
    }

    #[test]
    fn a_shared_basis_is_kept_by_c_array_and_copied_per_action_by_cmsis_dsp() {
        let mut shared = spec();
        shared.actions[1] = ActionSpec {
            bias: 1.0,
            coefs: vec![0.5, 2.0],
            ..shared.actions[0].clone()
        };
        let shared = shared.with_layout(Layout::SharedBasis);
        let bytes = shared.to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let (_, h) = c_array(&bytes, model.version(), "m", "m.bin");
        assert!(h.contains("format version 3, shared basis"), "{h}");
        let (c, h) = cmsis_dsp(&model, "p", "m.bin");
        assert!(h.contains("The model has a shared basis: its 2 support vectors"));
        // Each instance holds its own copy of the two rows.
        for k in 0..2 {
            assert!(h.contains(&format!("#define P_N_SV_{k} 2u")), "{h}");
            assert!(c.contains(&format!("p_sv_{k}[P_N_SV_{k} * P_DIM]")), "{c}");
        }
        let per_bytes = spec().to_bytes().unwrap();
        let per = Model::from_bytes(&per_bytes).unwrap();
        let (_, h) = cmsis_dsp(&per, "p", "m.bin");
        assert!(!h.contains("shared basis"));
    }

    #[test]
    fn c_array_holds_the_file_bytes() {
        let bytes = spec().to_bytes().unwrap();
        let (c, h) = c_array(&bytes, 2, "my_model", "m.bin");
        assert!(h.contains(&format!("#define MY_MODEL_LEN {}u", bytes.len())));
        assert!(h.contains("extern const uint8_t my_model[MY_MODEL_LEN];"));
        assert!(h.contains("extern const size_t my_model_len;"));
        let body = c.split_once("= {\n").unwrap().1.split_once("};").unwrap().0;
        let parsed: Vec<u8> = body
            .split(',')
            .map(str::trim)
            .filter(|t| !t.is_empty())
            .map(|t| u8::from_str_radix(t.strip_prefix("0x").unwrap(), 16).unwrap())
            .collect();
        assert_eq!(parsed, bytes);
        assert!(c.contains("const size_t my_model_len = MY_MODEL_LEN;"));
    }

    #[test]
    fn cmsis_dsp_holds_every_parameter() {
        let bytes = spec().to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let (c, h) = cmsis_dsp(&model, "p", "m.bin");
        assert!(h.contains("#define P_N_ACTIONS 2u"));
        assert!(h.contains("#define P_DIM 2u"));
        assert!(h.contains("#define P_N_SV_0 2u"));
        assert!(h.contains("#define P_N_SV_1 0u"));
        assert!(h.contains("extern const float p_sv_0[P_N_SV_0 * P_DIM];"));
        assert!(!h.contains("p_sv_1"), "no array for an action without SVs");
        assert!(c.contains("0x1p-1f, -0x1p+0f,\n    0x1p-2f, 0x1p-3f,"));
        assert!(c.contains("0x1.8p+0f, -0x1.8p-1f,"));
        assert!(c.contains("p_support_vectors[P_N_ACTIONS] = {p_sv_0, NULL};"));
        assert!(c.contains("p_dual_coefficients[P_N_ACTIONS] = {p_dual_0, NULL};"));
        assert!(c.contains("-0x1p-2f, /* action 0"));
        assert!(c.contains("0x1p+0f, /* action 1"));
        assert!(c.contains("const int32_t p_classes[2] = {0, 1};"));
        assert!(c.contains("arm_svm_rbf_init_f32(&instances[k]"));
    }

    #[test]
    fn names_must_be_c_identifiers_the_generated_c_can_use() {
        for ok in [
            "a",
            "svrl_model_data",
            "M1",
            "model",
            "nav_policy",
            "item",
            "stdint2",
        ] {
            assert!(check_name(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "1a",
            "a-b",
            "a b",
            "é",
            &"x".repeat(64),
            &"x".repeat(300),
        ] {
            assert!(
                matches!(check_name(bad), Err(ExportError::Name(_))),
                "{bad}"
            );
        }
        for (bad, needle) in [
            ("int", "keyword"),
            ("_Bool", "begins with `_`"),
            ("_x", "begins with `_`"),
            ("class", "keyword"),
            ("NULL", "C library"),
            ("size_t", "`_t`"),
            ("main", "C library"),
            ("stdint", "shadows"),
            ("arm_math", "shadows"),
            ("math", "shadows"),
            ("strategy", "future names"),
            ("island", "future names"),
            ("expf", "C library"),
        ] {
            let e = check_name(bad).unwrap_err().to_string();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn names_and_paths_from_the_model_cannot_end_a_comment() {
        // A model file as another tool could write it: the format allows
        // `*` and `/` in names.
        let evil = "s_a*/int evil_v=42;/*";
        let mut spec = spec();
        spec.world = evil.into();
        spec.observation_names = vec![evil.into(), "b".into()];
        let bytes = spec.to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        for (c, h) in [
            cmsis_dsp(&model, "p", "x*/y.bin"),
            c_array(&bytes, 2, "p", "x*/y.bin"),
        ] {
            for text in [&c, &h] {
                // Every comment closes where the generator closes it: no
                // `int evil_v` outside a comment.
                let outside: String = text
                    .split("/*")
                    .map(|part| part.split_once("*/").map_or("", |(_, rest)| rest))
                    .collect();
                assert!(!outside.contains("evil_v"), "{text}");
                assert!(!outside.contains("y.bin"), "{text}");
            }
        }
    }

    #[test]
    fn every_export_states_the_deploy_rule_of_the_models_method() {
        let mut s = spec();
        s.provenance.method = "svm-q".into();
        let svm_q = s.to_bytes().unwrap();
        let (_, h) = c_array(&spec().to_bytes().unwrap(), 2, "p", "m.bin");
        assert!(h.contains("Deploy rule: unknown to this export"), "{h}");
        let mut s = spec();
        s.provenance.method = "paper".into();
        let paper = s.to_bytes().unwrap();
        let m = Model::from_bytes(&svm_q).unwrap();
        let (_, h) = cmsis_dsp(&m, "p", "m.bin");
        assert!(
            h.contains("Deploy rule (svm-q model): take the action with the largest"),
            "{h}"
        );
        assert!(!h.contains("among the actions with"), "{h}");
        let (_, h) = c_array(&svm_q, 2, "p", "m.bin");
        assert!(h.contains("Deploy rule (svm-q model)"), "{h}");
        let m = Model::from_bytes(&paper).unwrap();
        let (_, h) = cmsis_dsp(&m, "p", "m.bin");
        assert!(
            h.contains("Deploy rule (paper model): pick uniformly among"),
            "{h}"
        );
        let (_, h) = c_array(&paper, 2, "p", "m.bin");
        assert!(h.contains("Deploy rule (paper model)"), "{h}");
    }
}

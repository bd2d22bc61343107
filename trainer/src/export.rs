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
//! writes them into the output directory.

use std::fmt::Write as _;

use svrl_core::Model;
use svrl_core::model::{Encoding, HEADER_LEN, Layout, SHARED_BASIS_VERSION, crc32};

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
        ExportFormat::CArray => Ok(c_array(bytes, model.version(), name, origin)),
        ExportFormat::CmsisDsp => {
            if model.encoding() != Encoding::F32 {
                return Err(ExportError::NotF32(model.encoding().name()));
            }
            Ok(cmsis_dsp(&model, name, origin))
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

/// The keywords of C (C89 to C23) and C++ (the header is C++-ready).
pub const C_KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "alignas",
    "alignof",
    "bool",
    "constexpr",
    "false",
    "nullptr",
    "static_assert",
    "thread_local",
    "true",
    "typeof",
    "typeof_unqual",
    "asm",
    "catch",
    "class",
    "const_cast",
    "delete",
    "dynamic_cast",
    "explicit",
    "export",
    "friend",
    "mutable",
    "namespace",
    "new",
    "noexcept",
    "operator",
    "private",
    "protected",
    "public",
    "reinterpret_cast",
    "static_cast",
    "template",
    "this",
    "throw",
    "try",
    "typeid",
    "typename",
    "using",
    "virtual",
    "wchar_t",
    "char8_t",
    "char16_t",
    "char32_t",
    "concept",
    "requires",
    "co_await",
    "co_return",
    "co_yield",
    "decltype",
    "and",
    "and_eq",
    "bitand",
    "bitor",
    "compl",
    "not",
    "not_eq",
    "or",
    "or_eq",
    "xor",
    "xor_eq",
];

/// Names of the C library and of the headers the exports include that a
/// generated identifier must not take (the standard macros and the
/// functions a firmware is most likely to use beside the model).
pub const LIBRARY_NAMES: &[&str] = &[
    "main",
    "NULL",
    "EOF",
    "errno",
    "assert",
    "offsetof",
    "abs",
    "labs",
    "div",
    "exit",
    "abort",
    "atexit",
    "atoi",
    "atof",
    "atol",
    "calloc",
    "malloc",
    "realloc",
    "free",
    "rand",
    "srand",
    "qsort",
    "bsearch",
    "getenv",
    "system",
    "printf",
    "sprintf",
    "snprintf",
    "fprintf",
    "puts",
    "putchar",
    "getchar",
    "fopen",
    "fclose",
    "fread",
    "fwrite",
    "exp",
    "expf",
    "log",
    "logf",
    "pow",
    "powf",
    "sqrt",
    "sqrtf",
    "sin",
    "sinf",
    "cos",
    "cosf",
    "tan",
    "atan2",
    "fabs",
    "fabsf",
    "floor",
    "ceil",
    "round",
    "fmin",
    "fmax",
    "signal",
    "raise",
    "setjmp",
    "longjmp",
    "clock",
    "time",
    "va_list",
    "va_start",
    "va_end",
    "INFINITY",
    "NAN",
    "HUGE_VAL",
    "PI",
    "svrl_model",
    "svrl_status",
    "svrl_model_load",
    "svrl_decide",
];

/// Headers `NAME.h` would shadow (C standard, POSIX basics, CMSIS, svrl).
pub const HEADER_NAMES: &[&str] = &[
    "assert",
    "complex",
    "ctype",
    "errno",
    "fenv",
    "float",
    "inttypes",
    "iso646",
    "limits",
    "locale",
    "math",
    "setjmp",
    "signal",
    "stdalign",
    "stdarg",
    "stdatomic",
    "stdbit",
    "stdbool",
    "stdckdint",
    "stddef",
    "stdint",
    "stdio",
    "stdlib",
    "stdnoreturn",
    "string",
    "tgmath",
    "threads",
    "time",
    "uchar",
    "wchar",
    "wctype",
    "unistd",
    "svrl",
    "core_cm0",
    "core_cm3",
    "core_cm4",
    "core_cm7",
    "core_cm33",
];

/// The deploy rule of a model made by `method`, for the generated comments.
pub fn deploy_rule(method: &str) -> String {
    match method {
        "svm-q" => "Deploy rule (svm-q model): take the action with the largest
              * decision value g_k(x) (greedy; epsilon-greedy while exploring). The
              * sign of g_k does not choose the action: every g_k may be negative."
            .into(),
        svrl_core::model::PAPER_METHOD => {
            "Deploy rule (paper model): pick uniformly among the actions with
              * g_k(x) > 0 (a uniformly random one if none is, or with probability
              * epsilon)."
                .into()
        }
        other => format!(
            "Deploy rule: unknown to this export (the model's method is `{}`);
              * see that method's documentation.",
            crate::names::comment_text(other)
        ),
    }
}

/// A description of the model file for the generated comments.
fn describe(bytes: &[u8], version: u16, origin: &str) -> String {
    let crc = bytes.get(HEADER_LEN..).map_or(0, crc32);
    let origin = crate::names::comment_text(origin);
    let layout = if version == SHARED_BASIS_VERSION {
        ", shared basis"
    } else {
        ""
    };
    format!(
        "the svrl model file {origin} ({} bytes, format version {version}{layout}, payload CRC-32 {crc:#010x})",
        bytes.len()
    )
}

/// `c-array`: (`NAME.c`, `NAME.h`) holding the file bytes.
pub fn c_array(bytes: &[u8], version: u16, name: &str, origin: &str) -> (String, String) {
    let upper = name.to_ascii_uppercase();
    let what = describe(bytes, version, origin);
    let rule = Model::from_bytes(bytes).map_or_else(
        |_| "Deploy rule: the bytes are not a model svrl can read.".to_string(),
        |m| deploy_rule(m.provenance().method()),
    );
    let header = format!(
        "/* {name}.h: {what}, as a C array.\n\
         \x20* Generated by `trainer export --format c-array`; do not edit.\n\
         \x20*\n\
         \x20* {rule}\n\
         \x20*\n\
         \x20* Load it with svrl-ffi (svrl.h), which borrows the bytes in place:\n\
         \x20*     static svrl_model model;\n\
         \x20*     svrl_status s = svrl_model_load(&model, {name}, {name}_len);\n\
         \x20*/\n\
         #ifndef {upper}_H\n\
         #define {upper}_H\n\
         \n\
         #include <stddef.h>\n\
         #include <stdint.h>\n\
         \n\
         #ifdef __cplusplus\n\
         extern \"C\" {{\n\
         #endif\n\
         \n\
         /* Length of the model file in bytes. */\n\
         #define {upper}_LEN {len}u\n\
         \n\
         /* The model file (8-byte aligned; svrl itself needs no alignment). */\n\
         extern const uint8_t {name}[{upper}_LEN];\n\
         /* Its length, {len}. */\n\
         extern const size_t {name}_len;\n\
         \n\
         #ifdef __cplusplus\n\
         }}\n\
         #endif\n\
         \n\
         #endif /* {upper}_H */\n",
        len = bytes.len()
    );
    let mut source = format!(
        "/* {name}.c: {what}.\n\
         \x20* Generated by `trainer export --format c-array`; do not edit. */\n\
         #include \"{name}.h\"\n\
         \n\
         #if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L\n\
         #define {upper}_ALIGN _Alignas(8)\n\
         #elif defined(__GNUC__) || defined(__clang__) || defined(__ARMCC_VERSION) || defined(__ICCARM__)\n\
         #define {upper}_ALIGN __attribute__((aligned(8)))\n\
         #else\n\
         #define {upper}_ALIGN\n\
         #endif\n\
         \n\
         {upper}_ALIGN const uint8_t {name}[{upper}_LEN] = {{\n"
    );
    for line in bytes.chunks(12) {
        source.push_str("   ");
        for b in line {
            let _ = write!(source, " 0x{b:02x},");
        }
        source.push('\n');
    }
    let _ = write!(source, "}};\n\nconst size_t {name}_len = {upper}_LEN;\n");
    (source, header)
}

/// `v` as a C99 hexadecimal float literal with an `f` suffix, exact: a C
/// compiler (and Python's `float.fromhex`) reads back the same bits. `v`
/// must be finite (a loaded model's values are).
pub fn hex_f32(v: f32) -> String {
    let bits = v.to_bits();
    let sign = if bits >> 31 == 1 { "-" } else { "" };
    let exp = ((bits >> 23) & 0xff) as i32;
    let mant = bits & 0x7f_ffff;
    if exp == 0 && mant == 0 {
        return format!("{sign}0x0p+0f");
    }
    // 23 mantissa bits, shifted to 24 = six hex digits, trailing zeros cut.
    let digits = format!("{:06x}", mant << 1);
    let digits = digits.trim_end_matches('0');
    let (lead, e) = if exp == 0 { (0, -126) } else { (1, exp - 127) };
    let frac = if digits.is_empty() {
        String::new()
    } else {
        format!(".{digits}")
    };
    format!("{sign}0x{lead}{frac}p{e:+}f")
}

fn float_array(out: &mut String, values: impl Iterator<Item = f32>, per_line: usize) {
    let values: Vec<f32> = values.collect();
    for line in values.chunks(per_line.max(1)) {
        out.push_str("   ");
        for v in line {
            let _ = write!(out, " {},", hex_f32(*v));
        }
        out.push('\n');
    }
}

/// `cmsis-dsp`: (`NAME.c`, `NAME.h`) with one `arm_svm_rbf_instance_f32`'s
/// data per action and `NAME_init`.
pub fn cmsis_dsp(model: &Model<'_>, name: &str, origin: &str) -> (String, String) {
    let upper = name.to_ascii_uppercase();
    let dim = model.dim();
    let n = model.n_actions();
    let actions = model.actions();
    let origin = crate::names::comment_text(origin);
    let what = format!(
        "the svrl model {origin} ({n} actions, dimension {dim}, {} support vectors)",
        model.total_support_vectors()
    );
    let names = model.observation_names();
    let obs = if names.is_empty() {
        format!("{dim} unnamed components")
    } else {
        crate::names::comment_text(&names.iter().collect::<Vec<_>>().join(", "))
    };
    let world = crate::names::comment_text(model.world());
    let method = model.provenance().method();
    let mut rule = deploy_rule(method);
    if method == "svm-q" {
        rule.push_str(
            "\n\x20* arm_svm_rbf_predict_f32 gives only that sign: evaluate g_k by the sum\n\
             \x20* above from these tables, or use the c-array export with svrl-ffi.",
        );
    }
    if model.has_input_scale() {
        let w: Vec<String> = (0..dim).map(|j| hex_f32(model.input_scale(j))).collect();
        let _ = write!(
            rule,
            "\n\x20*\n\x20* The model has an input scale: multiply component j of x by\n\
             \x20* w_j = {{{}}} (float, in order) before predicting;\n\
             \x20* its support vectors are in those units.",
            w.join(", ")
        );
    }
    // CMSIS-DSP's SVM has one output: a shared basis becomes one copy of
    // the support vectors per action.
    let shared = match model.layout() {
        Layout::SharedBasis => format!(
            "\x20*\n\
             \x20* The model has a shared basis: its {d} support vectors are common to\n\
             \x20* the {n} actions (svrl stores and evaluates each once). CMSIS-DSP has no\n\
             \x20* multi-output SVM, so each action's instance below holds its own copy\n\
             \x20* of them ({n} x {d} rows) and predicts by evaluating them again; the\n\
             \x20* c-array export keeps the shared form.\n",
            d = model.distinct_support_vectors()
        ),
        Layout::PerAction => String::new(),
    };
    let mut header = format!(
        "/* {name}.h: {what} as CMSIS-DSP RBF SVMs, one arm_svm_rbf_instance_f32 per action.\n\
         \x20* Generated by `trainer export --format cmsis-dsp`; do not edit.\n\
         \x20*\n\
         \x20* Action k is positive at an observation x when\n\
         \x20*     intercept[k] + sum_i dual_k[i] * exp(-gamma[k] * |x - sv_k[i]|^2) > 0,\n\
         \x20* svrl's g_k(x) > 0: arm_svm_rbf_predict_f32(&instances[k], x, &c) sets c to\n\
         \x20* {name}_classes[1] = 1 then, else to {name}_classes[0] = 0 (a sum of exactly\n\
         \x20* 0 is negative, as in svrl).\n\
         \x20*\n\
         \x20* {rule}\n\
         \x20*\n\
         \x20* CMSIS-DSP evaluates with expf and its own summation order, so\n\
         \x20* the sign can differ from svrl-core's where g_k is within rounding of 0;\n\
         \x20* for svrl-core's exact decisions and values use the c-array export and\n\
         \x20* svrl-ffi. Observations are ({obs}), the model's world {world}.\n\
         {shared}\
         \x20*\n\
         \x20*     arm_svm_rbf_instance_f32 inst[{upper}_N_ACTIONS];\n\
         \x20*     {name}_init(inst);\n\
         \x20*     int32_t positive;\n\
         \x20*     arm_svm_rbf_predict_f32(&inst[k], x, &positive);\n\
         \x20*\n\
         \x20* Define {upper}_NO_CMSIS_INIT to use the tables without arm_math.h.\n\
         \x20*/\n\
         #ifndef {upper}_H\n\
         #define {upper}_H\n\
         \n\
         #include <stdint.h>\n\
         \n\
         #ifndef {upper}_NO_CMSIS_INIT\n\
         #include \"arm_math.h\"\n\
         #endif\n\
         \n\
         #ifdef __cplusplus\n\
         extern \"C\" {{\n\
         #endif\n\
         \n\
         /* Number of actions (one SVM each). */\n\
         #define {upper}_N_ACTIONS {n}u\n\
         /* Observation dimension (vectorDimension). */\n\
         #define {upper}_DIM {dim}u\n"
    );
    for (k, a) in actions.iter().enumerate() {
        let _ = writeln!(
            header,
            "/* Support vectors of action {k} (nbOfSupportVectors). */\n#define {upper}_N_SV_{k} {}u",
            a.n_sv()
        );
    }
    header.push('\n');
    for (k, a) in actions.iter().enumerate() {
        if a.n_sv() > 0 {
            let _ = writeln!(
                header,
                "/* Action {k}: support vectors, row-major ({upper}_N_SV_{k} rows of {upper}_DIM), and dual coefficients. */\n\
                 extern const float {name}_sv_{k}[{upper}_N_SV_{k} * {upper}_DIM];\n\
                 extern const float {name}_dual_{k}[{upper}_N_SV_{k}];"
            );
        }
    }
    let _ = write!(
        header,
        "\n/* Per action: nbOfSupportVectors, intercept, gamma, and the arrays above\n\
         \x20* (NULL for an action without support vectors: its decision is the\n\
         \x20* constant intercept). */\n\
         extern const uint32_t {name}_n_sv[{upper}_N_ACTIONS];\n\
         extern const float {name}_intercept[{upper}_N_ACTIONS];\n\
         extern const float {name}_gamma[{upper}_N_ACTIONS];\n\
         extern const float *const {name}_support_vectors[{upper}_N_ACTIONS];\n\
         extern const float *const {name}_dual_coefficients[{upper}_N_ACTIONS];\n\
         /* classes: 0 = g_k <= 0, 1 = g_k > 0. */\n\
         extern const int32_t {name}_classes[2];\n\
         \n\
         #ifndef {upper}_NO_CMSIS_INIT\n\
         /* Initialises instances[k] for every action k with arm_svm_rbf_init_f32. */\n\
         void {name}_init(arm_svm_rbf_instance_f32 instances[{upper}_N_ACTIONS]);\n\
         #endif\n\
         \n\
         #ifdef __cplusplus\n\
         }}\n\
         #endif\n\
         \n\
         #endif /* {upper}_H */\n"
    );

    let mut source = format!(
        "/* {name}.c: {what}, as CMSIS-DSP RBF SVMs.\n\
         \x20* Generated by `trainer export --format cmsis-dsp`; do not edit.\n\
         \x20* Floats are C99 hexadecimal literals: exactly the model's f32 values. */\n\
         #include <stddef.h>\n\
         \n\
         #include \"{name}.h\"\n"
    );
    for (k, a) in actions.iter().enumerate() {
        if a.n_sv() == 0 {
            continue;
        }
        let _ = write!(
            source,
            "\n/* Action {k}: {} support vectors. */\nconst float {name}_sv_{k}[{upper}_N_SV_{k} * {upper}_DIM] = {{\n",
            a.n_sv()
        );
        float_array(&mut source, a.sv_values(), dim);
        let _ = write!(
            source,
            "}};\n\nconst float {name}_dual_{k}[{upper}_N_SV_{k}] = {{\n"
        );
        float_array(&mut source, a.coefs(), 4);
        source.push_str("};\n");
    }
    let list = |f: &dyn Fn(usize) -> String| (0..n).map(f).collect::<Vec<_>>().join(", ");
    let _ = write!(
        source,
        "\nconst uint32_t {name}_n_sv[{upper}_N_ACTIONS] = {{{}}};\n",
        list(&|k| format!("{upper}_N_SV_{k}"))
    );
    let scalars = |what: &str, get: &dyn Fn(usize) -> f32| {
        let mut s = format!("const float {name}_{what}[{upper}_N_ACTIONS] = {{\n");
        for k in 0..n {
            let v = get(k);
            let _ = writeln!(s, "    {}, /* action {k}: {v:e} */", hex_f32(v));
        }
        s.push_str("};\n");
        s
    };
    let bias = |k: usize| actions.get(k).map_or(0.0, |a| a.bias());
    let gamma = |k: usize| actions.get(k).map_or(0.0, |a| a.gamma());
    source.push_str(&scalars("intercept", &bias));
    source.push_str(&scalars("gamma", &gamma));
    let pointers = |array: &str| {
        list(&|k| {
            if actions.get(k).is_some_and(|a| a.n_sv() > 0) {
                format!("{name}_{array}_{k}")
            } else {
                "NULL".into()
            }
        })
    };
    let _ = write!(
        source,
        "const float *const {name}_support_vectors[{upper}_N_ACTIONS] = {{{}}};\n\
         const float *const {name}_dual_coefficients[{upper}_N_ACTIONS] = {{{}}};\n\
         const int32_t {name}_classes[2] = {{0, 1}};\n\
         \n\
         #ifndef {upper}_NO_CMSIS_INIT\n\
         void {name}_init(arm_svm_rbf_instance_f32 instances[{upper}_N_ACTIONS])\n\
         {{\n\
         \x20   for (uint32_t k = 0; k < {upper}_N_ACTIONS; k++) {{\n\
         \x20       arm_svm_rbf_init_f32(&instances[k], {name}_n_sv[k], {upper}_DIM, {name}_intercept[k],\n\
         \x20                            {name}_dual_coefficients[k], {name}_support_vectors[k],\n\
         \x20                            {name}_classes, {name}_gamma[k]);\n\
         \x20   }}\n\
         }}\n\
         #endif\n",
        pointers("sv"),
        pointers("dual")
    );
    (source, header)
}

#[cfg(test)]
mod tests {
    use super::*;
    use svrl_core::model::{ActionSpec, ModelSpec};

    /// Reads a literal written by `hex_f32` back, exactly (what a C compiler
    /// does with it).
    fn parse_hex(s: &str) -> f32 {
        let s = s.strip_suffix('f').unwrap();
        let (neg, s) = match s.strip_prefix('-') {
            Some(r) => (true, r),
            None => (false, s),
        };
        let s = s.strip_prefix("0x").unwrap();
        let (mant, exp) = s.split_once('p').unwrap();
        let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
        let mut m = u64::from_str_radix(int, 16).unwrap();
        for c in frac.chars() {
            m = m * 16 + c.to_digit(16).unwrap() as u64;
        }
        let e: i32 = exp.parse::<i32>().unwrap() - 4 * frac.len() as i32;
        // m < 2^28 and the result is an f32: exact in f64.
        let v = (m as f64) * 2f64.powi(e);
        let v = v as f32;
        if neg { -v } else { v }
    }

    #[test]
    fn hex_literals_are_exact() {
        for v in [
            0.0f32,
            -0.0,
            1.0,
            -2.5,
            0.1,
            f32::MAX,
            f32::MIN_POSITIVE,
            1e-45,
            3e-39,
        ] {
            assert_eq!(
                parse_hex(&hex_f32(v)).to_bits(),
                v.to_bits(),
                "{v:e} -> {}",
                hex_f32(v)
            );
        }
        for bits in (0..0x7f80_0000u32).step_by(999_983) {
            for b in [bits, bits | 0x8000_0000] {
                let v = f32::from_bits(b);
                assert_eq!(parse_hex(&hex_f32(v)).to_bits(), b, "{}", hex_f32(v));
            }
        }
        assert_eq!(hex_f32(1.0), "0x1p+0f");
        assert_eq!(hex_f32(0.5), "0x1p-1f");
        assert_eq!(hex_f32(-1.5), "-0x1.8p+0f");
        assert_eq!(hex_f32(0.1), "0x1.99999ap-4f");
    }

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

//! The C API, driven from C: `tests/c/host_check.c` is compiled with the
//! system C compiler (`cc`, or `$CC`) against `include/svrl.h` and the
//! `libsvrl_ffi.a` that cargo built for this test run, then run on
//!
//! * the crate's example model (a trained one) and the observations of real
//!   episodes (svrl-core's closed-loop `replay` with the paper's rule): every
//!   greedy action and decision value (bit for bit), every action of the
//!   paper's rule and of the recommended rule (`SVRL_POLICY_EPSILON_GREEDY`
//!   with `SVRL_RECOMMENDED_EPSILON`, svrl-core's `Policy::RECOMMENDED`),
//!   each from its own seeded generator, and the three action hashes must
//!   be svrl-core's own;
//! * one corrupt model file per kind of `ModelError` the loader reports: the
//!   status must be that kind's code (checked against svrl-core's verdict on
//!   the same bytes), and the handle must be left not loaded;
//! * every error path of the API (NULL, misaligned, short buffers, wrong
//!   lengths, NaN/±∞/out-of-range observations, bad policies, unseeded
//!   generators, unloaded handles): the status code, and outputs and
//!   generator left untouched;
//! * every status message (`svrl_status_message`).
//!
//! The header is also compiled as C++ (`c++ -fsyntax-only`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use rand::SeedableRng;
use svrl_core::control::{self, ActionHash, NoClock};
use svrl_core::model::{HEADER_LEN, MAGIC, crc32};
use svrl_core::policy::{self, Policy};
use svrl_core::{Model, ModelError, NavConfig, NavWorld, SvrlRng, TrainParams};
use svrl_ffi::*;

const EXAMPLE_MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../core/examples/nav-model.bin"
);
const PAPER_SEED: u64 = 7;

/// The `libsvrl_ffi.a` cargo built for this run: the staticlib sits next to
/// the rlib this test links, in the `deps` directory of the test binary;
/// cargo keeps one per feature set, and the newest is the current one.
fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("deps directory");
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(deps)
        .expect("read deps directory")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("libsvrl_ffi-") && n.ends_with(".a"))
        })
        .filter_map(|p| Some((p.metadata().ok()?.modified().ok()?, p)))
        .collect();
    found.sort();
    found
        .pop()
        .map(|(_, p)| p)
        .unwrap_or_else(|| panic!("no libsvrl_ffi-*.a in {}", deps.display()))
}

fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

/// Compiles `tests/c/host_check.c` against the header and the staticlib.
fn build_host_check(dir: &Path) -> PathBuf {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = dir.join("host_check");
    let out = Command::new(cc())
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
            "-I",
        ])
        .arg(crate_dir.join("include"))
        .arg(crate_dir.join("tests/c/host_check.c"))
        .arg(staticlib())
        // What `--print native-static-libs` lists for a std staticlib on Linux.
        .args([
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
            "-o",
        ])
        .arg(&exe)
        .output()
        .expect("run the C compiler");
    assert!(
        out.status.success(),
        "C compile failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

/// Observations of real episodes: svrl-core's closed-loop replay of the
/// example model with the paper's rule (3 episodes, seed 1).
fn episode_observations(model: &Model<'_>) -> Vec<[f32; 4]> {
    let mut world = NavWorld::new(NavConfig::default()).unwrap();
    let mut rng = SvrlRng::seed_from_u64(1);
    let mut rows = Vec::new();
    let report = control::replay(
        &mut world,
        Some(model),
        Policy::paper(0.3).unwrap(),
        &mut rng,
        &mut NoClock,
        3,
        NavConfig::default().trial_cap,
        |_, rec, _| rows.push(rec.observation),
    )
    .unwrap();
    assert_eq!(rows.len() as u64, report.total_steps);
    assert!(rows.len() > 500, "too few observations: {}", rows.len());
    rows
}

// --- A hand-written encoder of the model file (postcard rules spelled
// out), so that each corrupt file below reaches exactly the check it means.

fn varint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

struct RawAction {
    gamma: f32,
    bias: f32,
    n_sv: u64,
    sv: Vec<f32>,
    coef: Vec<f32>,
}

impl RawAction {
    fn ok(n_sv: usize) -> Self {
        RawAction {
            gamma: 2.0,
            bias: -0.25,
            n_sv: n_sv as u64,
            sv: (0..n_sv * 4).map(|i| i as f32 * 0.1 - 0.5).collect(),
            coef: (0..n_sv).map(|i| i as f32 - 0.5).collect(),
        }
    }
}

fn le(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn payload(dim: u8, count: u64, actions: &[RawAction]) -> Vec<u8> {
    let mut out = vec![dim];
    // The version-1 training parameters: five f32, then l, m, seed,
    // trials and transitions as varints.
    let p = TrainParams::default();
    for v in [p.sigma_value, p.sigma_gen, p.c, p.epsilon, p.d_th] {
        out.extend(v.to_le_bytes());
    }
    for v in [
        u64::from(p.l),
        u64::from(p.m),
        p.seed,
        u64::from(p.trials),
        u64::from(p.transitions),
    ] {
        varint(&mut out, v);
    }
    varint(&mut out, count);
    for a in actions {
        out.extend(a.gamma.to_le_bytes());
        out.extend(a.bias.to_le_bytes());
        varint(&mut out, a.n_sv);
        for bytes in [le(&a.sv), le(&a.coef)] {
            varint(&mut out, bytes.len() as u64);
            out.extend(bytes);
        }
    }
    out
}

/// A whole file around `payload`, with the right length and CRC.
fn file(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::from(MAGIC);
    out.extend(1u16.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    out.extend((payload.len() as u32).to_le_bytes());
    out.extend(crc32(payload).to_le_bytes());
    out.extend(payload);
    out
}

fn four_actions() -> Vec<RawAction> {
    (0..4).map(|k| RawAction::ok(k + 1)).collect()
}

/// A corrupt file: name, bytes, expected code, and the `ModelError` kind
/// svrl-core must report for the same bytes.
type Corrupt = (&'static str, Vec<u8>, SvrlStatus, fn(&ModelError) -> bool);

/// One corrupt file per loader check.
fn corrupt_models() -> Vec<Corrupt> {
    let good = file(&payload(4, 4, &four_actions()));
    assert!(
        Model::from_bytes(&good).is_ok(),
        "the encoder's valid file loads"
    );
    let with = |edit: fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        edit(&mut b);
        b
    };
    // A shared-basis file whose layout byte (after dim, actions, encoding)
    // names no layout.
    let shared = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../firmware/models/svm-q.bin"
    ))
    .unwrap();
    let mut unknown_layout = shared[HEADER_LEN..].to_vec();
    unknown_layout[3] = 7;
    let mut unknown_layout_file = shared[..12].to_vec();
    unknown_layout_file.extend(crc32(&unknown_layout).to_le_bytes());
    unknown_layout_file.extend(&unknown_layout);
    let mut v: Vec<Corrupt> = vec![
        (
            "unknown_layout",
            unknown_layout_file,
            SVRL_ERR_MODEL_UNKNOWN_LAYOUT,
            |e| matches!(e, ModelError::UnknownLayout { code: 7 }),
        ),
        (
            "too_short",
            b"SVRL".to_vec(),
            SVRL_ERR_MODEL_TOO_SHORT,
            |e| matches!(e, ModelError::TooShort { .. }),
        ),
        (
            "bad_magic",
            with(|b| b[0] = b'X'),
            SVRL_ERR_MODEL_BAD_MAGIC,
            |e| matches!(e, ModelError::BadMagic),
        ),
        (
            "unsupported_version",
            with(|b| b[4] = 9),
            SVRL_ERR_MODEL_UNSUPPORTED_VERSION,
            |e| matches!(e, ModelError::UnsupportedVersion { .. }),
        ),
        (
            "unknown_flags",
            with(|b| b[6] = 1),
            SVRL_ERR_MODEL_UNKNOWN_FLAGS,
            |e| matches!(e, ModelError::UnknownFlags { .. }),
        ),
        (
            "length_mismatch",
            with(|b| {
                b.pop();
            }),
            SVRL_ERR_MODEL_LENGTH_MISMATCH,
            |e| matches!(e, ModelError::LengthMismatch { .. }),
        ),
        (
            "crc_mismatch",
            with(|b| *b.last_mut().unwrap() ^= 1),
            SVRL_ERR_MODEL_CRC_MISMATCH,
            |e| matches!(e, ModelError::CrcMismatch { .. }),
        ),
    ];
    let p = payload(4, 4, &four_actions());
    v.push((
        "malformed",
        file(&p[..p.len() - 7]),
        SVRL_ERR_MODEL_MALFORMED,
        |e| matches!(e, ModelError::Malformed),
    ));
    let mut trailing = p.clone();
    trailing.push(0);
    v.push((
        "trailing_bytes",
        file(&trailing),
        SVRL_ERR_MODEL_TRAILING_BYTES,
        |e| matches!(e, ModelError::TrailingBytes { .. }),
    ));
    v.push((
        "bad_dimension",
        file(&payload(0, 4, &four_actions())),
        SVRL_ERR_MODEL_BAD_DIMENSION,
        |e| matches!(e, ModelError::BadDimension { .. }),
    ));
    let nine: Vec<RawAction> = (0..9).map(|_| RawAction::ok(1)).collect();
    v.push((
        "bad_action_count",
        file(&payload(4, 9, &nine)),
        SVRL_ERR_MODEL_BAD_ACTION_COUNT,
        |e| matches!(e, ModelError::BadActionCount { .. }),
    ));
    let mut a = four_actions();
    a[1].n_sv = 3;
    v.push((
        "support_vector_length",
        file(&payload(4, 4, &a)),
        SVRL_ERR_MODEL_SUPPORT_VECTOR_LENGTH,
        |e| matches!(e, ModelError::SupportVectorLength { action: 1, .. }),
    ));
    let mut a = four_actions();
    a[2].coef.push(1.0);
    v.push((
        "coefficient_length",
        file(&payload(4, 4, &a)),
        SVRL_ERR_MODEL_COEFFICIENT_LENGTH,
        |e| matches!(e, ModelError::CoefficientLength { action: 2, .. }),
    ));
    let mut a = four_actions();
    a[3].sv[5] = f32::NAN;
    v.push((
        "non_finite",
        file(&payload(4, 4, &a)),
        SVRL_ERR_MODEL_NON_FINITE,
        |e| matches!(e, ModelError::NonFinite { action: Some(3) }),
    ));
    let mut a = four_actions();
    a[0].gamma = 0.0;
    v.push((
        "bad_gamma",
        file(&payload(4, 4, &a)),
        SVRL_ERR_MODEL_BAD_GAMMA,
        |e| matches!(e, ModelError::BadGamma { action: 0 }),
    ));
    let mut a = four_actions();
    a[1].coef = vec![3.0e38, -3.0e38];
    v.push((
        "decision_overflow",
        file(&payload(4, 4, &a)),
        SVRL_ERR_MODEL_DECISION_OVERFLOW,
        |e| matches!(e, ModelError::DecisionOverflow { action: 1 }),
    ));
    v.extend(corrupt_v2_models());
    v
}

/// A version-2 file's fields for [`v2_file`]: actions without support
/// vectors, so that each check of the format's own fields can be reached.
struct V2 {
    dim: u8,
    count: u8,
    encoding: u8,
    world: Vec<u8>,
    observation_names: Vec<Vec<u8>>,
    /// Every dimension's kernel exponent (16..=28 is valid).
    exponent: u8,
    padding: u8,
    bias: i64,
}

impl V2 {
    fn ok(encoding: u8) -> Self {
        V2 {
            dim: 4,
            count: 4,
            encoding,
            world: b"navigation".to_vec(),
            observation_names: Vec::new(),
            exponent: 20,
            padding: 0,
            bias: -5,
        }
    }
}

fn str_field(out: &mut Vec<u8>, s: &[u8]) {
    varint(out, s.len() as u64);
    out.extend(s);
}

/// A version-2 file (postcard rules spelled out, as in the module docs of
/// `svrl_core::model`): method "paper" without parameters, no provenance
/// numbers, no action names; for encoding 1 a quantization (γ 1, 8
/// coefficient fraction bits; per dimension offset 0, scale 64 and
/// `exponent`) and each action's bias block.
fn v2_file(v: &V2) -> Vec<u8> {
    let mut p = vec![v.dim, v.count, v.encoding];
    str_field(&mut p, &v.world);
    varint(&mut p, v.observation_names.len() as u64);
    for n in &v.observation_names {
        str_field(&mut p, n);
    }
    varint(&mut p, 0);
    str_field(&mut p, b"paper");
    varint(&mut p, 0);
    p.extend([0, 0, 0]);
    if v.encoding == 1 {
        p.extend(1.0f32.to_le_bytes());
        p.push(8);
        for _ in 0..v.dim {
            p.extend(0.0f32.to_le_bytes());
            p.extend(64.0f32.to_le_bytes());
            p.push(v.exponent);
        }
    }
    for _ in 0..v.count {
        if v.encoding != 1 {
            p.extend(1.0f32.to_le_bytes());
            p.extend(0.5f32.to_le_bytes());
        }
        varint(&mut p, 0);
    }
    while !(HEADER_LEN + p.len()).is_multiple_of(4) {
        p.push(v.padding);
    }
    if v.encoding == 1 {
        for _ in 0..v.count {
            p.extend(v.bias.to_le_bytes());
        }
    }
    let mut out = file(&p);
    out[4] = 2;
    out
}

/// One corrupt version-2 file per check of the format's own fields.
fn corrupt_v2_models() -> Vec<Corrupt> {
    for e in [0, 1] {
        assert!(
            Model::from_bytes(&v2_file(&V2::ok(e))).is_ok(),
            "the encoder's valid version-2 file (encoding {e}) loads"
        );
    }
    let mut padded = V2::ok(0);
    padded.padding = 1;
    // A world name whose length leaves padding before the data (without
    // any, the padding byte changes nothing).
    while v2_file(&padded)
        == v2_file(&V2 {
            world: padded.world.clone(),
            ..V2::ok(0)
        })
    {
        padded.world.push(b'x');
    }
    let edit = |f: fn(&mut V2)| {
        let mut v = V2::ok(0);
        f(&mut v);
        v2_file(&v)
    };
    vec![
        (
            "unknown_encoding",
            edit(|v| v.encoding = 2),
            SVRL_ERR_MODEL_UNKNOWN_ENCODING,
            |e| matches!(e, ModelError::UnknownEncoding { code: 2 }),
        ),
        (
            "name_not_utf8",
            edit(|v| v.world = vec![b'n', 0xff]),
            SVRL_ERR_MODEL_NAME_NOT_UTF8,
            |e| matches!(e, ModelError::NameNotUtf8 { .. }),
        ),
        (
            "name_length",
            edit(|v| v.world = Vec::new()),
            SVRL_ERR_MODEL_NAME_LENGTH,
            |e| matches!(e, ModelError::NameLength { len: 0, .. }),
        ),
        (
            "name_character",
            edit(|v| v.world = b"nav,igation".to_vec()),
            SVRL_ERR_MODEL_NAME_CHARACTER,
            |e| matches!(e, ModelError::NameCharacter { .. }),
        ),
        (
            "name_count",
            edit(|v| v.observation_names = vec![b"d1".to_vec(), b"th1".to_vec()]),
            SVRL_ERR_MODEL_NAME_COUNT,
            |e| {
                matches!(
                    e,
                    ModelError::NameCount {
                        found: 2,
                        expected: 4,
                        ..
                    }
                )
            },
        ),
        (
            "non_zero_padding",
            v2_file(&padded),
            SVRL_ERR_MODEL_NON_ZERO_PADDING,
            |e| matches!(e, ModelError::NonZeroPadding),
        ),
        (
            "bad_quantization",
            {
                let mut v = V2::ok(1);
                v.exponent = 0;
                v2_file(&v)
            },
            SVRL_ERR_MODEL_BAD_QUANTIZATION,
            |e| matches!(e, ModelError::BadQuantization),
        ),
        (
            "bias_range",
            {
                let mut v = V2::ok(1);
                v.bias = i64::MAX;
                v2_file(&v)
            },
            SVRL_ERR_MODEL_BIAS_RANGE,
            |e| matches!(e, ModelError::BiasRange { action: 0 }),
        ),
    ]
}

/// `key=value` fields of an output line.
fn fields(line: &str) -> HashMap<&str, &str> {
    line.split_whitespace()
        .filter_map(|f| f.split_once('='))
        .collect()
}

/// Every decision line of host_check's output, bit for bit, and the three
/// action hashes equal svrl-core's on the same observations.
fn check_decisions(lines: &[&str], model: &Model<'_>, rows: &[[f32; 4]]) {
    // Every decision, bit for bit.
    let row_lines: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with("row "))
        .collect();
    assert_eq!(row_lines.len(), rows.len());
    let mut paper_rng = SvrlRng::seed_from_u64(PAPER_SEED);
    let paper = Policy::paper(0.3).unwrap();
    let mut eg_rng = SvrlRng::seed_from_u64(PAPER_SEED);
    let mut unused = SvrlRng::seed_from_u64(0);
    let (mut h_greedy, mut h_paper, mut h_eg) =
        (ActionHash::new(), ActionHash::new(), ActionHash::new());
    let mut eg_not_greedy = 0;
    for (i, (line, x)) in row_lines.iter().zip(rows).enumerate() {
        let g = policy::select(Policy::Greedy, Some(model), 4, x, &mut unused).unwrap();
        let p = policy::select(paper, Some(model), 4, x, &mut paper_rng).unwrap();
        let e = policy::select(Policy::RECOMMENDED, Some(model), 4, x, &mut eg_rng).unwrap();
        let bits: Vec<String> = g
            .values
            .as_slice()
            .iter()
            .map(|v| format!("{:08x}", v.to_bits()))
            .collect();
        let want = format!(
            "row {i} greedy={} g={} paper={} epsilon-greedy={}",
            g.action,
            bits.join(","),
            p.action,
            e.action
        );
        assert_eq!(*line, want, "observation {x:?}");
        h_greedy.push(g.action);
        h_paper.push(p.action);
        h_eg.push(e.action);
        eg_not_greedy += usize::from(e.action != g.action);
    }
    // The recommended rule's random tenth shows: it is not greedy.
    assert!(
        eg_not_greedy > 0,
        "epsilon-greedy chose as greedy on every row"
    );
    let hash = lines.iter().find(|l| l.starts_with("hash ")).unwrap();
    assert_eq!(
        *hash,
        format!(
            "hash rows={} greedy={:016x} paper={:016x} epsilon-greedy={:016x}",
            rows.len(),
            h_greedy.value(),
            h_paper.value(),
            h_eg.value()
        )
    );
}

#[test]
fn c_program_decides_as_svrl_core_and_reports_every_error() {
    let dir = tempfile::tempdir().unwrap();
    let exe = build_host_check(dir.path());

    let model_bytes = std::fs::read(EXAMPLE_MODEL).unwrap();
    let model = Model::from_bytes(&model_bytes).unwrap();
    let rows = episode_observations(&model);
    let obs_path = dir.path().join("observations.f32");
    std::fs::write(
        &obs_path,
        rows.iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();

    let corrupt = corrupt_models();
    let mut corrupt_paths = Vec::new();
    for (name, bytes, _, is_kind) in &corrupt {
        let e = Model::from_bytes(bytes).expect_err(name);
        assert!(is_kind(&e), "{name}: svrl-core reports {e:?}");
        let p = dir.path().join(format!("{name}.bin"));
        std::fs::write(&p, bytes).unwrap();
        corrupt_paths.push(p);
    }

    let out = Command::new(&exe)
        .arg(EXAMPLE_MODEL)
        .arg(&obs_path)
        .arg(PAPER_SEED.to_string())
        .args(&corrupt_paths)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "host_check failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.last(), Some(&"done"));

    // Model info.
    let info = fields(lines[0]);
    assert_eq!(info["dim"], "4");
    assert_eq!(info["n_actions"], model.n_actions().to_string());
    assert_eq!(info["n_sv"], model.total_support_vectors().to_string());
    assert_eq!(info["version"], model.version().to_string());
    assert_eq!(info["encoding"], SVRL_ENCODING_F32.to_string());
    assert_eq!(info["world"], model.world());

    check_decisions(&lines, &model, &rows);

    // Every corrupt file: its kind's code, and the handle left not loaded.
    let loads: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with("load "))
        .collect();
    assert_eq!(loads.len(), corrupt.len());
    for ((name, _, code, _), line) in corrupt.iter().zip(&loads) {
        let f = fields(line);
        assert_eq!(f["status"], code.to_string(), "{name}: {line}");
        assert_eq!(f["then"], SVRL_ERR_NOT_LOADED.to_string(), "{name}: {line}");
    }

    // Every error path.
    let expected: &[(&str, SvrlStatus)] = &[
        ("load_null_model", SVRL_ERR_NULL_POINTER),
        ("load_null_bytes", SVRL_ERR_NULL_POINTER),
        ("load_misaligned_model", SVRL_ERR_MISALIGNED),
        ("load_len_above_ptrdiff_max", SVRL_ERR_BAD_LENGTH),
        ("load_len_wraps", SVRL_ERR_BAD_LENGTH),
        ("load_empty", SVRL_ERR_MODEL_TOO_SHORT),
        ("null_model", SVRL_ERR_NULL_POINTER),
        ("unloaded_model", SVRL_ERR_NOT_LOADED),
        ("misaligned_model", SVRL_ERR_MISALIGNED),
        ("null_observation", SVRL_ERR_NULL_POINTER),
        ("null_action", SVRL_ERR_NULL_POINTER),
        ("null_values_with_len", SVRL_ERR_NULL_POINTER),
        ("misaligned_observation", SVRL_ERR_MISALIGNED),
        ("misaligned_action", SVRL_ERR_MISALIGNED),
        ("misaligned_values", SVRL_ERR_MISALIGNED),
        ("values_too_short", SVRL_ERR_BUFFER_TOO_SMALL),
        ("observation_too_short", SVRL_ERR_OBSERVATION_LENGTH),
        ("observation_too_long", SVRL_ERR_OBSERVATION_LENGTH),
        ("observation_huge_len", SVRL_ERR_OBSERVATION_LENGTH),
        ("observation_nan", SVRL_ERR_OBSERVATION_NOT_FINITE),
        ("observation_inf", SVRL_ERR_OBSERVATION_NOT_FINITE),
        ("observation_neg_inf", SVRL_ERR_OBSERVATION_NOT_FINITE),
        (
            "observation_out_of_range",
            SVRL_ERR_OBSERVATION_OUT_OF_RANGE,
        ),
        ("paper_nan_observation", SVRL_ERR_OBSERVATION_NOT_FINITE),
        ("bad_policy_kind", SVRL_ERR_BAD_POLICY),
        ("epsilon_nan", SVRL_ERR_BAD_EPSILON),
        ("epsilon_negative", SVRL_ERR_BAD_EPSILON),
        ("epsilon_above_one", SVRL_ERR_BAD_EPSILON),
        ("paper_null_rng", SVRL_ERR_NULL_POINTER),
        ("paper_unseeded_rng", SVRL_ERR_RNG_NOT_SEEDED),
        ("paper_misaligned_rng", SVRL_ERR_MISALIGNED),
        (
            "epsilon_greedy_nan_observation",
            SVRL_ERR_OBSERVATION_NOT_FINITE,
        ),
        ("epsilon_greedy_epsilon_nan", SVRL_ERR_BAD_EPSILON),
        ("epsilon_greedy_epsilon_above_one", SVRL_ERR_BAD_EPSILON),
        ("epsilon_greedy_null_rng", SVRL_ERR_NULL_POINTER),
        ("epsilon_greedy_unseeded_rng", SVRL_ERR_RNG_NOT_SEEDED),
        ("epsilon_greedy_misaligned_rng", SVRL_ERR_MISALIGNED),
        ("ok_copied_handle", SVRL_OK),
        ("ok_no_values", SVRL_OK),
        ("ok_greedy_ignores_rng", SVRL_OK),
        ("info_unloaded", SVRL_ERR_NOT_LOADED),
        ("info_null", SVRL_ERR_NULL_POINTER),
        ("info_misaligned", SVRL_ERR_MISALIGNED),
        ("rng_seed_null", SVRL_ERR_NULL_POINTER),
        ("rng_seed_misaligned", SVRL_ERR_MISALIGNED),
    ];
    let cases: HashMap<&str, HashMap<&str, &str>> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("case "))
        .map(|l| (l.split_whitespace().next().unwrap(), fields(l)))
        .collect();
    assert_eq!(cases.len(), expected.len());
    for (name, code) in expected {
        let f = cases
            .get(name)
            .unwrap_or_else(|| panic!("case {name} missing"));
        assert_eq!(f["status"], code.to_string(), "case {name}");
        if *code != SVRL_OK {
            assert_eq!(f["untouched"], "1", "case {name} wrote an output");
        }
    }

    // Every message.
    let messages: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with("message "))
        .collect();
    assert_eq!(messages.len(), 62);
    for line in messages {
        let rest = line.strip_prefix("message ").unwrap();
        let (code, text) = rest.split_once(' ').unwrap();
        let code: SvrlStatus = code.parse().unwrap();
        let want = STATUSES
            .iter()
            .find(|(s, _)| *s == code)
            .map_or("unknown status code", |(_, m)| m.to_str().unwrap());
        assert_eq!(text, want, "message of {code}");
    }
}

/// The committed model at `firmware/models/NAME` decided by the C program
/// as by svrl-core, with its encoding, layout and support-vector counts in
/// the info line.
fn c_program_decides_as_svrl_core_on(name: &str, encoding: u32, layout: u32) {
    let dir = tempfile::tempdir().unwrap();
    let exe = build_host_check(dir.path());
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware/models")
        .join(name);
    let model_bytes = std::fs::read(&path).unwrap();
    let model = Model::from_bytes(&model_bytes).unwrap();
    let rows = episode_observations(&model);
    let obs_path = dir.path().join("observations.f32");
    std::fs::write(
        &obs_path,
        rows.iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    let out = Command::new(&exe)
        .arg(&path)
        .arg(&obs_path)
        .arg(PAPER_SEED.to_string())
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "host_check failed ({}):\n{stdout}",
        out.status
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.last(), Some(&"done"));
    let info = fields(lines[0]);
    assert_eq!(info["encoding"], encoding.to_string());
    assert_eq!(info["layout"], layout.to_string());
    assert_eq!(info["world"], "navigation");
    assert_eq!(info["version"], model.version().to_string());
    assert_eq!(info["n_sv"], model.total_support_vectors().to_string());
    assert_eq!(
        info["n_distinct_sv"],
        model.distinct_support_vectors().to_string()
    );
    check_decisions(&lines, &model, &rows);
}

#[test]
fn c_program_decides_as_svrl_core_on_an_int16_model() {
    c_program_decides_as_svrl_core_on("default-i16.bin", SVRL_ENCODING_I16, SVRL_LAYOUT_PER_ACTION);
}

#[test]
fn c_program_decides_as_svrl_core_on_shared_basis_models() {
    for (name, encoding) in [
        ("svm-q.bin", SVRL_ENCODING_F32),
        ("svm-q-i16.bin", SVRL_ENCODING_I16),
    ] {
        c_program_decides_as_svrl_core_on(name, encoding, SVRL_LAYOUT_SHARED_BASIS);
    }
}

#[test]
fn header_compiles_as_cpp() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("use_header.cpp");
    std::fs::write(
        &src,
        "#include \"svrl.h\"\nint main() { svrl_model m = {}; return svrl_model_load(&m, nullptr, 0) == SVRL_ERR_NULL_POINTER ? 0 : 1; }\n",
    )
    .unwrap();
    let out = Command::new(std::env::var("CXX").unwrap_or_else(|_| "c++".into()))
        .args([
            "-std=c++11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-fsyntax-only",
            "-I",
        ])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("include"))
        .arg(&src)
        .output()
        .expect("run the C++ compiler");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_model_error_kind_has_its_code() {
    for (name, bytes, code, _) in corrupt_models() {
        let e = Model::from_bytes(&bytes).unwrap_err();
        assert_eq!(model_status(&e), code, "{name}: {e}");
    }
    // Writer-only: no file makes the loader report it, but it has a code.
    assert_eq!(
        model_status(&ModelError::TooLarge),
        SVRL_ERR_MODEL_TOO_LARGE
    );
    // The crate's example model loads, and its header is the format's.
    let bytes = std::fs::read(EXAMPLE_MODEL).unwrap();
    assert!(bytes.len() > HEADER_LEN && bytes[..4] == MAGIC);
}

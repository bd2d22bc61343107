//! Shared checks of the fuzz targets.
//!
//! [`check_file`] loads a model file and, if it loads, asserts everything a
//! loaded model guarantees: its names and parameters read back as the loader
//! counted them; decisions on valid observations (the input's and each
//! action's first support vectors) are finite and within Σ|coef| + |b|, on
//! invalid ones an `ObservationError`; both policies pick a valid action; the
//! control loop runs; the writer re-encodes the model losslessly (in format
//! version 2, also a version-1 file).

use svrl_core::control::{ControlError, ControlLoop, NoClock};
use svrl_core::kernel::OBSERVATION_LIMIT;
use svrl_core::model::{
    ActionSpec, ModelSpec, ProvenanceSpec, QuantizedActionSpec, QuantizedSpec, crc32,
};
use svrl_core::policy::{self, Policy};
use svrl_core::{Model, NavConfig, NavWorld, ObservationError, SvrlRng, TrainParams};

/// Header of format `version` + `payload` with correct length and CRC.
pub fn wrap(version: u16, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(16 + payload.len());
    out.extend_from_slice(b"SVRL");
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(&crc32(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let b = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(b);
            return;
        }
        out.push(b | 0x80);
    }
}

/// A version-1 file of `spec`'s actions (default training parameters), as
/// version 1 wrote it.
pub fn version_1_file(spec: &ModelSpec) -> Vec<u8> {
    let mut p = vec![spec.dim as u8];
    for f in [0.3f32, 0.5, 10.0, 0.3, 0.2] {
        p.extend_from_slice(&f.to_le_bytes());
    }
    for v in [300u64, 30, 1, 20, 849] {
        varint(&mut p, v);
    }
    varint(&mut p, spec.actions.len() as u64);
    for a in &spec.actions {
        p.extend_from_slice(&a.gamma.to_le_bytes());
        p.extend_from_slice(&a.bias.to_le_bytes());
        varint(&mut p, a.coefs.len() as u64);
        for values in [&a.support_vectors, &a.coefs] {
            varint(&mut p, 4 * values.len() as u64);
            for v in values.iter() {
                p.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    wrap(1, &p)
}

/// Small valid models of different shapes, f32 and i16, version 2 and one
/// version 1 (the mutation seeds and the `model_load` seed corpus).
pub fn seed_models() -> Vec<Vec<u8>> {
    let mut rng = SvrlRng::new(0x5eed, 0x1234);
    let mut next = move |lo: f32, hi: f32| {
        use svrl_core::rng::uniform_f32;
        uniform_f32(&mut rng, lo, hi)
    };
    let mut specs = Vec::new();
    for (dim, n_actions, n_sv) in [(4usize, 4usize, 3usize), (2, 2, 2), (4, 4, 9), (3, 8, 1)] {
        let actions = (0..n_actions)
            .map(|k| {
                let n = if k == 1 { 0 } else { n_sv };
                ActionSpec {
                    gamma: next(0.5, 4.0),
                    bias: next(-1.0, 1.0),
                    support_vectors: (0..n * dim).map(|_| next(-2.0, 2.0)).collect(),
                    coefs: (0..n).map(|_| next(-10.0, 10.0)).collect(),
                }
            })
            .collect();
        specs.push(
            ModelSpec::new(dim, actions)
                .with_provenance(ProvenanceSpec::paper(&TrainParams::default())),
        );
    }
    let mut files: Vec<Vec<u8>> = specs
        .iter()
        .map(|s| s.to_bytes().expect("seed model encodes"))
        .collect();
    files.push(version_1_file(&specs[0]));
    // Quantized, with names: 4 actions in 4-D (9 SVs) and 2 in 3-D.
    for (dim, n_actions, n_sv) in [(4usize, 4usize, 9usize), (3, 2, 2)] {
        let mut s = ModelSpec::new(dim, Vec::new());
        s.observation_names = (0..dim).map(|j| format!("o{j}")).collect();
        s.action_names = (0..n_actions).map(|k| format!("a{k}")).collect();
        s.quantized = Some(QuantizedSpec {
            gamma: 2.0,
            coef_frac: 11,
            offsets: (0..dim).map(|j| j as f32 * 0.5).collect(),
            scales: (0..dim).map(|j| 5792.6 * (j + 1) as f32).collect(),
            exponents: (0..dim).map(|j| 24 + j as u8).collect(),
            actions: (0..n_actions)
                .map(|k| QuantizedActionSpec {
                    bias: (k as i64 - 1) * 1_000_000,
                    support_vectors: (0..n_sv * dim)
                        .map(|i| (((i * 7919 + k * 104_729) % 60_000) as i32 - 30_000) as i16)
                        .collect(),
                    coefs: (0..n_sv)
                        .map(|i| ((i * 4001) % 60_000) as i16 - 30_000)
                        .collect(),
                })
                .collect(),
        });
        files.push(s.to_bytes().expect("quantized seed model encodes"));
    }
    files
}

fn f32s(bytes: &[u8]) -> impl Iterator<Item = f32> + '_ {
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
}

fn expected_error(x: &[f32], dim: usize) -> Option<ObservationError> {
    if x.len() != dim {
        return Some(ObservationError::WrongLength {
            found: x.len(),
            expected: dim,
        });
    }
    x.iter().enumerate().find_map(|(index, &value)| {
        if !value.is_finite() {
            Some(ObservationError::NotFinite { index })
        } else if value.abs() > OBSERVATION_LIMIT {
            Some(ObservationError::OutOfRange { index, value })
        } else {
            None
        }
    })
}

fn bits(s: &ModelSpec) -> Vec<u32> {
    s.actions
        .iter()
        .flat_map(|a| {
            [a.gamma, a.bias]
                .into_iter()
                .chain(a.support_vectors.iter().copied())
                .chain(a.coefs.iter().copied())
        })
        .map(f32::to_bits)
        .collect()
}

/// Loads `file`; if it loads, checks it on the observations encoded in
/// `obs` (a length byte, then that many little-endian f32, repeated).
pub fn check_file(file: &[u8], obs: &[u8]) {
    let model = match Model::from_bytes(file) {
        Ok(m) => m,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return;
        }
    };
    let dim = model.dim();
    let n = model.n_actions();
    assert!((1..=svrl_core::MAX_DIM).contains(&dim));
    assert!((1..=svrl_core::MAX_ACTIONS).contains(&n));
    // The borrowed names and parameters read back as counted at load.
    for names in [model.observation_names(), model.action_names()] {
        assert_eq!(names.iter().count(), names.len());
        assert!(names.iter().all(|s| !s.is_empty() && s.len() <= 32));
    }
    assert!(!model.world().is_empty() && !model.provenance().method().is_empty());
    assert!(
        model
            .provenance()
            .params()
            .all(|(name, v)| !name.is_empty() && v.is_finite())
    );

    // The writer accepts every model the reader accepts, losslessly.
    let spec = model.to_spec();
    let again = spec.to_bytes().expect("a loaded model re-encodes");
    let reloaded = Model::from_bytes(&again).expect("a re-encoded model loads");
    let spec2 = reloaded.to_spec();
    assert_eq!(bits(&spec), bits(&spec2));
    assert_eq!(spec.dim, spec2.dim);

    let mut rng = SvrlRng::new(u64::from(crc32(obs)), 7);
    let mut rest = obs;
    let mut observations: Vec<Vec<f32>> = vec![vec![0.0; dim], vec![1.0e6; dim]];
    while let Some((&len, tail)) = rest.split_first() {
        let len = usize::from(len) % (dim + 2);
        let take = (len * 4).min(tail.len());
        observations.push(f32s(&tail[..take]).collect());
        rest = &tail[take..];
    }
    // Each action's first support vectors as observations: there its kernel
    // is 1, the worst case for an overflowing sum.
    for a in &spec.actions {
        let svs: Vec<f32> = a.support_vectors.iter().copied().take(8 * dim).collect();
        observations.extend(svs.chunks_exact(dim).map(<[f32]>::to_vec));
    }
    for x in observations.iter().take(128) {
        let want = expected_error(x, dim);
        match model.decisions(x) {
            Ok(d) => {
                assert!(want.is_none(), "{x:?} accepted");
                assert_eq!(d.as_slice().len(), n);
                for (k, v) in d.as_slice().iter().enumerate() {
                    assert!(v.is_finite(), "action {k}: {v} at {x:?}");
                    // Every kernel value is in [0, 1]: |f| ≤ Σ|coef| + |b|
                    // (real values: a quantized model's dequantized ones).
                    let a = &spec.actions[k];
                    let bound = a.coefs.iter().map(|c| f64::from(c.abs())).sum::<f64>()
                        + f64::from(a.bias.abs());
                    assert!(
                        f64::from(v.abs()) <= bound * (1.0 + 1e-5),
                        "action {k}: {v} beyond {bound} at {x:?}"
                    );
                    let r = reloaded.decision(k, x).expect("valid");
                    assert_eq!(r.map(f32::to_bits), Some(v.to_bits()));
                }
            }
            Err(e) => assert_eq!(Some(e), want),
        }
        for p in [Policy::Greedy, Policy::Paper { epsilon: 0.25 }] {
            match policy::select(p, Some(&model), n, x, &mut rng) {
                Ok(d) => {
                    assert!(want.is_none());
                    assert!(d.action < n);
                }
                Err(e) => assert_eq!(Some(e), want),
            }
        }
    }

    // A navigation model drives the control loop; a model of another world
    // is refused by it, with the model otherwise untouched.
    if dim == 4 && n == 4 && model.world() != svrl_core::model::NAVIGATION {
        let mut world = NavWorld::new(NavConfig::default()).expect("default config");
        let mut lp = ControlLoop::start(&mut world, &mut rng, 30).expect("the world resets");
        assert!(matches!(
            lp.tick(Some(&model), Policy::Greedy, &mut rng, &mut NoClock),
            Err(ControlError::WrongWorld)
        ));
    }
    if dim == 4 && n == 4 && model.world() == svrl_core::model::NAVIGATION {
        let mut world = NavWorld::new(NavConfig::default()).expect("default config");
        let mut lp = ControlLoop::start(&mut world, &mut rng, 30).expect("the world resets");
        while let Some(rec) = lp
            .tick(Some(&model), Policy::Greedy, &mut rng, &mut NoClock)
            .expect("a valid model runs in the loop")
        {
            assert!(rec.decision.action < 4);
        }
        assert!(lp.is_done());
    }
}

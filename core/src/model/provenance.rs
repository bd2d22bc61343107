//! How a model was made: the paper mode's fixed [`TrainParams`] (version 1)
//! and the [`Provenance`] every loaded model borrows from its file.

use super::cursor::Cursor;

/// The paper mode's training parameters as version 1 stores them (and as
/// the trainer records them for [`PAPER_METHOD`](super::PAPER_METHOD)).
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

/// The training method's parameters: `(name, value)` pairs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum ParamSource<'a> {
    /// Version 2: `count` encoded pairs, checked at load.
    Encoded { bytes: &'a [u8], count: usize },
    /// Version 1: the paper mode's fixed parameters, in the order of
    /// [`TrainParams::named`].
    V1([f32; 7]),
}

/// How a model was made, as far as is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Provenance<'a> {
    pub(super) method: &'a str,
    pub(super) params: ParamSource<'a>,
    pub(super) seed: Option<u64>,
    pub(super) trials: Option<u32>,
    pub(super) transitions: Option<u32>,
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

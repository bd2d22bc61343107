//! `svrl.Model`: a model file loaded and checked once by svrl-core
//! (`Model::from_bytes`: magic, version, flags, CRC, structure, names,
//! values), kept in an aligned buffer the loaded view borrows, and run by
//! svrl-core's policy — the decisions the chip makes, bit for bit.
//!
//! `predict` has Stable-Baselines3's signature and return value
//! (`(actions, state)`), so SB3's `evaluate_policy` runs a model as it runs
//! an SB3 one; `act` returns the action alone. `deterministic=True` is the
//! greedy rule (the largest decision value, ties to the lowest index);
//! `False` is svrl-core's recommended deploy rule, ε-greedy with ε =
//! `model.epsilon` (0.1), drawing from the model's own generator
//! (`SvrlRng::seed_from_u64(seed)`, reseeded by `model.seed(s)`), row after
//! row — what `firmware-sim replay --observations --policy epsilon-greedy
//! --seed s` draws.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use rand::SeedableRng;
use svrl_core::model::{Encoding, Layout, Model};
use svrl_core::policy::{self, Policy};
use svrl_core::{MountainCar, NavWorld, SvrlRng};

use crate::errors::{Kind, error, os_error};
use crate::obs::{self, Rows};

/// Batches at least this long are decided with the GIL released.
const DETACH_ROWS: usize = 64;
/// The largest model file read (the limit of `trainer evaluate`).
const MAX_FILE: u64 = 64 << 20;

/// Model bytes in a 4-aligned buffer, so that svrl-core's zero-copy views
/// of the f32 and i16 data always take the aligned path.
struct Aligned {
    words: Box<[u32]>,
    len: usize,
}

impl Aligned {
    fn new(bytes: &[u8]) -> Self {
        let mut words = vec![0u32; bytes.len().div_ceil(4)].into_boxed_slice();
        for (w, chunk) in words.iter_mut().zip(bytes.chunks(4)) {
            let mut b = [0u8; 4];
            for (d, s) in b.iter_mut().zip(chunk) {
                *d = *s;
            }
            *w = u32::from_ne_bytes(b);
        }
        Self {
            words,
            len: bytes.len(),
        }
    }

    fn as_bytes(&self) -> &[u8] {
        // Safety: the words are `4 · words.len() ≥ len` initialized bytes
        // (u8 has no alignment or validity requirement).
        unsafe { std::slice::from_raw_parts(self.words.as_ptr().cast::<u8>(), self.len) }
    }
}

/// The deploy rule of `deterministic=False` and its generator.
#[derive(Debug)]
struct Explore {
    rng: SvrlRng,
    epsilon: f32,
}

/// A loaded, checked svrl model (`svrl.Model`).
///
/// Load one with `Model.load(path)` or `Model.from_bytes(data)`; a file
/// svrl-core refuses raises `svrl.ModelError` with the command line's
/// message.
#[pyclass(module = "svrl._svrl", name = "Model", frozen)]
pub struct PyModel {
    // Declared before `buffer`: dropped first, as it borrows it.
    model: Model<'static>,
    buffer: Aligned,
    origin: Option<String>,
    explore: Mutex<Explore>,
}

impl PyModel {
    /// The model of file bytes `bytes` (`origin`: the file's name, for
    /// exports), or svrl-core's refusal.
    pub fn new(bytes: &[u8], origin: Option<String>) -> Result<Self, svrl_core::ModelError> {
        let buffer = Aligned::new(bytes);
        // Safety: the bytes live in the heap allocation of `buffer.words`,
        // which is never written or freed while `model` exists: both are
        // private fields of this struct, `buffer` is never replaced, and
        // `model` is declared first, so it is dropped first. Moving the
        // struct moves the box pointer, not the allocation.
        let view: &'static [u8] =
            unsafe { std::slice::from_raw_parts(buffer.as_bytes().as_ptr(), buffer.len) };
        let model = Model::from_bytes(view)?;
        Ok(Self {
            model,
            buffer,
            origin,
            explore: Mutex::new(Explore {
                rng: SvrlRng::seed_from_u64(0),
                epsilon: Policy::RECOMMENDED_EPSILON,
            }),
        })
    }

    /// The loaded model.
    pub fn model(&self) -> &Model<'static> {
        &self.model
    }

    /// The file's bytes.
    pub fn file_bytes(&self) -> &[u8] {
        self.buffer.as_bytes()
    }

    /// The name of the file it was loaded from, if any.
    pub fn origin(&self) -> Option<&str> {
        self.origin.as_deref()
    }

    fn observation_name(&self, i: usize) -> String {
        observation_names(&self.model)
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("x{i}"))
    }

    /// The decisions for `rows`: values (`n · n_actions`) and actions.
    fn decide(
        &self,
        py: Python<'_>,
        rows: &Rows,
        deterministic: bool,
    ) -> PyResult<(Vec<f32>, Vec<i64>)> {
        let run = |explore: Option<&mut Explore>| decide_rows(&self.model, rows, explore);
        let result = {
            let mut guard;
            let explore = if deterministic {
                None
            } else {
                guard = self
                    .explore
                    .lock()
                    .map_err(|_| error(Kind::Model, "the model's generator was poisoned"))?;
                Some(&mut *guard)
            };
            if rows.n >= DETACH_ROWS {
                py.detach(|| run(explore))
            } else {
                run(explore)
            }
        };
        result.map_err(|(i, e)| {
            let at = if rows.batch {
                format!("row {i}: ")
            } else {
                String::new()
            };
            let which = match e {
                svrl_core::ObservationError::NotFinite { index }
                | svrl_core::ObservationError::OutOfRange { index, .. } => {
                    format!(" (component `{}`)", self.observation_name(index))
                }
                _ => String::new(),
            };
            error(Kind::Observation, format!("{at}{e}{which}"))
        })
    }
}

/// The decisions of `model` for `rows`: the decision values (`n ·
/// n_actions`) and the actions, greedy without `explore`, else ε-greedy
/// from its generator; or the first row refused and why.
fn decide_rows(
    model: &Model<'_>,
    rows: &Rows,
    explore: Option<&mut Explore>,
) -> Result<(Vec<f32>, Vec<i64>), (usize, svrl_core::ObservationError)> {
    let dim = model.dim();
    let k = model.n_actions();
    let mut values = Vec::with_capacity(rows.n * k);
    let mut actions = Vec::with_capacity(rows.n);
    let mut explore = explore;
    for i in 0..rows.n {
        let x = rows.row(i, dim);
        let d = match explore.as_deref_mut() {
            None => {
                let v = model.decisions(x).map_err(|e| (i, e))?;
                policy::Decision {
                    action: policy::argmax(v.as_slice()),
                    values: v,
                    random: false,
                }
            }
            Some(ex) => {
                let rule = Policy::EpsilonGreedy {
                    epsilon: ex.epsilon,
                };
                policy::select(rule, Some(model), k, x, &mut ex.rng).map_err(|e| (i, e))?
            }
        };
        values.extend_from_slice(d.values.as_slice());
        actions.push(d.action as i64);
    }
    Ok((values, actions))
}

/// The observation names a model records, else its built-in world's,
/// else `x0…`.
fn observation_names(m: &Model<'_>) -> Vec<String> {
    let names = m.observation_names();
    if !names.is_empty() {
        return names.iter().map(String::from).collect();
    }
    match m.world() {
        svrl_core::model::NAVIGATION if m.dim() == 4 => {
            NavWorld::OBSERVATION_NAMES.map(String::from).to_vec()
        }
        svrl_core::mountain_car::MOUNTAIN_CAR if m.dim() == 2 => {
            MountainCar::OBSERVATION_NAMES.map(String::from).to_vec()
        }
        _ => (0..m.dim()).map(|i| format!("x{i}")).collect(),
    }
}

/// The action names a model records, else its built-in world's, else
/// `a0…`.
fn action_names(m: &Model<'_>) -> Vec<String> {
    let names = m.action_names();
    if !names.is_empty() {
        return names.iter().map(String::from).collect();
    }
    match m.world() {
        svrl_core::model::NAVIGATION if m.n_actions() == 4 => svrl_core::world::NavAction::ALL
            .iter()
            .map(|a| a.name().to_string())
            .collect(),
        svrl_core::mountain_car::MOUNTAIN_CAR if m.n_actions() == 3 => {
            MountainCar::ACTION_NAMES.map(String::from).to_vec()
        }
        _ => (0..m.n_actions()).map(|k| format!("a{k}")).collect(),
    }
}

/// Reads a model file as the command line does (header first, nothing
/// past the declared length but one byte).
pub fn read_file(path: &std::path::Path) -> PyResult<Vec<u8>> {
    svrl_io::read::read_model(path, MAX_FILE, "a model file may have").map_err(|e| match &e {
        svrl_io::read::ReadError::Io { source, .. } => os_error(source, e.to_string()),
        _ => error(Kind::Model, e.to_string()),
    })
}

#[pymethods]
impl PyModel {
    /// Loads and checks the model file at `path`.
    #[staticmethod]
    #[pyo3(signature = (path, /, *, seed = 0))]
    fn load(path: PathBuf, seed: u64) -> PyResult<Self> {
        let bytes = read_file(&path)?;
        let origin = path.file_name().map(|n| n.to_string_lossy().into_owned());
        let m = Self::new(&bytes, origin).map_err(|e| {
            error(
                Kind::Model,
                format!("invalid model {}: {e}", path.display()),
            )
        })?;
        m.reseed(seed)?;
        Ok(m)
    }

    /// Checks a model file's bytes and loads them.
    #[staticmethod]
    #[pyo3(signature = (data, /, *, seed = 0))]
    fn from_bytes(data: &[u8], seed: u64) -> PyResult<Self> {
        let m = Self::new(data, None).map_err(|e| error(Kind::Model, e.to_string()))?;
        m.reseed(seed)?;
        Ok(m)
    }

    /// Stable-Baselines3's `predict`: `(actions, state)`.
    #[pyo3(signature = (observation, state = None, episode_start = None, deterministic = true))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        observation: &Bound<'py, PyAny>,
        state: Option<Bound<'py, PyAny>>,
        episode_start: Option<Bound<'py, PyAny>>,
        deterministic: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let _ = episode_start;
        let rows = obs::read(observation, self.model.dim())?;
        let (_, actions) = self.decide(py, &rows, deterministic)?;
        let actions: Bound<'py, PyAny> = if rows.batch {
            PyArray1::from_vec(py, actions).into_any()
        } else {
            PyArray1::from_vec(py, actions)
                .reshape(Vec::<usize>::new())?
                .into_any()
        };
        let state = match state {
            Some(s) => s,
            None => py.None().into_bound(py),
        };
        PyTuple::new(py, [actions, state])
    }

    /// The action (an int) for one observation, or the actions (an int64
    /// array) for a batch.
    #[pyo3(signature = (observation, deterministic = true))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        observation: &Bound<'py, PyAny>,
        deterministic: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = obs::read(observation, self.model.dim())?;
        let (_, actions) = self.decide(py, &rows, deterministic)?;
        if rows.batch {
            Ok(PyArray1::from_vec(py, actions).into_any())
        } else {
            Ok(actions
                .first()
                .copied()
                .unwrap_or(0)
                .into_pyobject(py)?
                .into_any())
        }
    }

    /// The decision values `g_k(x)` (float32): shape `(n_actions,)` for one
    /// observation, `(n, n_actions)` for a batch.
    fn decision_values<'py>(
        &self,
        py: Python<'py>,
        observation: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = obs::read(observation, self.model.dim())?;
        let (values, _) = self.decide(py, &rows, true)?;
        let a = PyArray1::from_vec(py, values);
        if rows.batch {
            Ok(a.reshape([rows.n, self.model.n_actions()])?.into_any())
        } else {
            Ok(a.into_any())
        }
    }

    /// Reseeds the generator of `deterministic=False`
    /// (`SvrlRng::seed_from_u64(seed)`).
    fn seed(&self, seed: u64) -> PyResult<()> {
        self.reseed(seed)
    }

    /// ε of `deterministic=False` (the recommended 0.1 unless set).
    #[getter]
    fn epsilon(&self) -> PyResult<f32> {
        Ok(self.lock()?.epsilon)
    }

    #[setter]
    fn set_epsilon(&self, epsilon: f32) -> PyResult<()> {
        let Policy::EpsilonGreedy { epsilon } = Policy::epsilon_greedy(epsilon)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?
        else {
            return Ok(());
        };
        self.lock()?.epsilon = epsilon;
        Ok(())
    }

    /// Writes the model file to `path` as the command line does: a regular
    /// file atomically (a temporary file in the same directory, synced,
    /// renamed over it), a device or FIFO written through.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        svrl_io::write(&path, self.file_bytes()).map_err(|e| os_error(e.io_error(), e.to_string()))
    }

    /// The world the model was learned in.
    #[getter]
    fn world(&self) -> &str {
        self.model.world()
    }

    /// Observation dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.model.dim()
    }

    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.model.n_actions()
    }

    /// The observation components' names.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        observation_names(&self.model)
    }

    /// The actions' names.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        action_names(&self.model)
    }

    /// Support vectors per action.
    #[getter]
    fn support_vectors(&self) -> Vec<usize> {
        self.model.actions().iter().map(|a| a.n_sv()).collect()
    }

    /// Support vectors stored and evaluated (a shared basis counts once).
    #[getter]
    fn distinct_support_vectors(&self) -> usize {
        self.model.distinct_support_vectors()
    }

    /// The model file's bytes.
    #[getter]
    fn bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, self.file_bytes())
    }

    fn __bytes__<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, self.file_bytes())
    }

    /// The model file's size in bytes.
    #[getter]
    fn size(&self) -> usize {
        self.buffer.len
    }

    /// The file's format version.
    #[getter]
    fn version(&self) -> u16 {
        self.model.version()
    }

    /// `"f32"` or `"i16"` (quantized).
    #[getter]
    fn encoding(&self) -> &'static str {
        self.model.encoding().name()
    }

    /// `"per-action"` or `"shared-basis"`.
    #[getter]
    fn layout(&self) -> &'static str {
        match self.model.layout() {
            Layout::SharedBasis => "shared-basis",
            _ => "per-action",
        }
    }

    /// A quantized model's parameters (`gamma`, `coef_frac`, and per
    /// component `offsets`, `scales`, `exponents`), or None for f32.
    #[getter]
    fn quantization<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        if self.model.encoding() != Encoding::I16 {
            return Ok(None);
        }
        let Some(q) = self.model.quantization() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let dim = self.model.dim();
        d.set_item("gamma", q.gamma())?;
        d.set_item("coef_frac", q.coef_frac())?;
        d.set_item("offsets", (0..dim).map(|j| q.offset(j)).collect::<Vec<_>>())?;
        d.set_item("scales", (0..dim).map(|j| q.scale(j)).collect::<Vec<_>>())?;
        d.set_item(
            "exponents",
            (0..dim).map(|j| q.exponent(j)).collect::<Vec<_>>(),
        )?;
        Ok(Some(d))
    }

    /// The learning mode that made it (`"svm-q"`, `"paper"`, …).
    #[getter]
    fn method(&self) -> &str {
        self.model.provenance().method()
    }

    /// The learning seed, if recorded.
    #[getter]
    fn learn_seed(&self) -> Option<u64> {
        self.model.provenance().seed()
    }

    /// Trials learned, if recorded.
    #[getter]
    fn trials(&self) -> Option<u32> {
        self.model.provenance().trials()
    }

    /// Transitions learned from, if recorded.
    #[getter]
    fn transitions(&self) -> Option<u32> {
        self.model.provenance().transitions()
    }

    /// The learning parameters the file records (name → value).
    #[getter]
    fn params(&self) -> Vec<(String, f32)> {
        self.model
            .provenance()
            .params()
            .map(|(k, v)| (k.to_string(), v))
            .collect()
    }

    fn __len__(&self) -> usize {
        self.buffer.len
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyModel>()
            .is_ok_and(|o| o.get().file_bytes() == self.file_bytes())
    }

    fn __hash__(&self) -> u64 {
        u64::from(svrl_core::model::crc32(self.file_bytes()))
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let ctor = py.get_type::<PyModel>().getattr("from_bytes")?;
        Ok((ctor, (PyBytes::new(py, self.file_bytes()),)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(world={:?}, dim={}, n_actions={}, support_vectors={}, encoding={:?}, size={})",
            self.model.world(),
            self.model.dim(),
            self.model.n_actions(),
            self.model.distinct_support_vectors(),
            self.model.encoding().name(),
            self.buffer.len
        )
    }
}

impl PyModel {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Explore>> {
        self.explore
            .lock()
            .map_err(|_| error(Kind::Model, "the model's generator was poisoned"))
    }

    fn reseed(&self, seed: u64) -> PyResult<()> {
        self.lock()?.rng = SvrlRng::seed_from_u64(seed);
        Ok(())
    }
}

/// Seconds per decision of svrl-core alone (`Model::decisions` and the
/// greedy choice in the Rust loop of a batch `predict`, no Python), over
/// `repeats` passes of the observations `observations` (shape `(n,
/// dim)`, read once before timing): the reference of the overhead
/// benchmark (`python/bench/predict.py`).
#[pyfunction]
#[pyo3(signature = (model, observations, repeats = 1))]
pub fn decision_time(
    py: Python<'_>,
    model: &Bound<'_, PyModel>,
    observations: &Bound<'_, PyAny>,
    repeats: u32,
) -> PyResult<f64> {
    let m = model.get();
    let dim = m.model.dim();
    let rows = obs::read(observations, dim)?;
    let n = rows.n.max(1) * repeats.max(1) as usize;
    let elapsed = py.detach(|| {
        let t0 = std::time::Instant::now();
        for _ in 0..repeats.max(1) {
            let _ = std::hint::black_box(decide_rows(&m.model, std::hint::black_box(&rows), None));
        }
        t0.elapsed().as_secs_f64()
    });
    Ok(elapsed / n as f64)
}

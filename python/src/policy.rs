//! `Policy`: snapshot bytes, evaluated by the runtime that firmware links (`f32`, or the
//! fixed-point path for a quantized snapshot), batched over numpy arrays.

use crate::py_error;
use lawer_runtime::{Policy as F32Policy, PolicyOutput, QuantizedPolicy};
use lawer_shared::snapshot;
use lawer_trainer::cli::{convert_snapshot, inspect_summary, write_atomic, CliError};
use lawer_trainer::tasks::{dispatch_dims, DimsJob};
use numpy::ndarray::{Array1, Array2, ArrayView2};
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use std::path::PathBuf;

/// A LAWER policy snapshot (eq. 15's locally weighted Gaussian policy), evaluated by
/// `lawer-runtime`: the same code and arithmetic as on the microcontroller.
#[pyclass(module = "lawer", frozen)]
pub struct Policy {
    bytes: Vec<u8>,
    state_dim: usize,
    action_dim: usize,
    quantized: bool,
}

/// The runtime's outputs for a batch: means and stds `(N, A)`, kernel weights `(N,)`, and
/// the snapshot's action bounds.
struct Outputs {
    mean: Array2<f32>,
    std: Array2<f32>,
    weight: Array1<f32>,
    low: Vec<f64>,
    high: Vec<f64>,
}

/// One evaluation by the `f32` or the fixed-point runtime.
type Evaluator<'a, const S: usize, const A: usize> =
    dyn Fn(&[f32; S]) -> Result<PolicyOutput<f32, A>, lawer_runtime::EvalError> + 'a;

/// Evaluates a batch of states with the runtime at the snapshot's dims.
struct Evaluate<'a> {
    bytes: &'a [u8],
    states: ArrayView2<'a, f64>,
    quantized: bool,
}

impl DimsJob for Evaluate<'_> {
    type Output = Result<Outputs, CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let bad = |e: &dyn std::fmt::Display| CliError::input(e.to_string());
        let f32_policy;
        let fixed_policy;
        let (evaluate, params): (&Evaluator<'_, S, A>, _) = if self.quantized {
            fixed_policy = QuantizedPolicy::<S, A>::load(self.bytes).map_err(|e| bad(&e))?;
            (&|s| fixed_policy.evaluate(s), fixed_policy.params())
        } else {
            f32_policy = F32Policy::<S, A>::load(self.bytes).map_err(|e| bad(&e))?;
            (&|s| f32_policy.evaluate(s), f32_policy.params())
        };
        let n = self.states.nrows();
        let (mut mean, mut std) = (Array2::zeros((n, A)), Array2::zeros((n, A)));
        let mut weight = Array1::zeros(n);
        for (i, row) in self.states.rows().into_iter().enumerate() {
            let s: [f32; S] = std::array::from_fn(|k| row[k] as f32);
            let out =
                evaluate(&s).map_err(|e| CliError::input(format!("state {i} ({row}): {e}")))?;
            for k in 0..A {
                mean[(i, k)] = out.mean[k];
                std[(i, k)] = out.std[k];
            }
            weight[i] = out.kernel_weight;
        }
        Ok(Outputs {
            mean,
            std,
            weight,
            low: params.action_low.iter().map(|&x| f64::from(x)).collect(),
            high: params.action_high.iter().map(|&x| f64::from(x)).collect(),
        })
    }
}

impl Policy {
    /// Checks `bytes` by loading them with the runtime, as firmware would.
    pub(crate) fn from_snapshot(bytes: Vec<u8>) -> PyResult<Self> {
        let frame = snapshot::frame(&bytes)
            .map_err(|e| PyValueError::new_err(format!("not a lawer snapshot: {e}")))?;
        let quantized = frame.quantized;
        let bad = |e: snapshot::SnapshotError| {
            PyValueError::new_err(format!("not a lawer snapshot: {e}"))
        };
        let (s, a) = if quantized {
            let p = lawer_shared::quant::parse(&bytes).map_err(bad)?;
            (p.state_dim as usize, p.action_dim as usize)
        } else {
            let (_, s, a) = lawer_trainer::snapshot::shape(&bytes).map_err(bad)?;
            (s, a)
        };
        let policy = Policy {
            bytes,
            state_dim: s,
            action_dim: a,
            quantized,
        };
        // Loading is evaluating nothing: a batch of no states.
        policy.outputs(Array2::zeros((0, s)).view())?;
        Ok(policy)
    }

    /// The runtime's outputs at `states` (`N x S`).
    fn outputs(&self, states: ArrayView2<'_, f64>) -> PyResult<Outputs> {
        if states.ncols() != self.state_dim {
            return Err(PyValueError::new_err(format!(
                "observations have {} columns, the policy has {} state dims",
                states.ncols(),
                self.state_dim
            )));
        }
        if let Some((i, x)) = states.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "observation value {x} (row {}) is not finite",
                i / self.state_dim.max(1)
            )));
        }
        let job = Evaluate {
            bytes: &self.bytes,
            states,
            quantized: self.quantized,
        };
        dispatch_dims(self.state_dim, self.action_dim, job)
            .map_err(|_| PyValueError::new_err("the snapshot's dims are not supported"))?
            .map_err(py_error)
    }
}

#[pymethods]
impl Policy {
    /// A policy from snapshot bytes (`bytes`) or a snapshot file (`str` or `os.PathLike`),
    /// checked by the runtime's loader.
    #[staticmethod]
    fn load(source: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(bytes) = source.cast::<PyBytes>() {
            return Policy::from_snapshot(bytes.as_bytes().to_vec());
        }
        let path: PathBuf = source.extract()?;
        let limit = snapshot::MAX_SNAPSHOT_LEN;
        let bytes =
            lawer_trainer::cli::read_at_most(&path, limit, "a lawer snapshot").map_err(py_error)?;
        Policy::from_snapshot(bytes)
    }

    /// Writes the snapshot to `path` through a temporary file and a rename (a file there
    /// is replaced whole or kept as it was).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        write_atomic(&path, &self.bytes).map_err(py_error)
    }

    /// The snapshot bytes.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.bytes)
    }

    /// State dims.
    #[getter]
    fn state_dim(&self) -> usize {
        self.state_dim
    }

    /// Action dims.
    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Whether the snapshot is fixed point (`quantize()`).
    #[getter]
    fn quantized(&self) -> bool {
        self.quantized
    }

    /// `(mean, std, kernel_weight)` of eq. 15 at each row of `observations` (`(N, S)`, or
    /// one `(S,)`): `float32` arrays `(N, A)`, `(N, A)`, `(N,)` (`(A,)`, `(A,)` and a float
    /// for one), as the runtime computes them.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        observations: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (obs, single) = batch(py, observations)?;
        let out = self.outputs(obs.as_array())?;
        let (m, s) = (shaped(py, out.mean, single), shaped(py, out.std, single));
        if single {
            let w = out.weight.first().copied().unwrap_or(0.0);
            return (m, s, w).into_pyobject(py);
        }
        (m, s, out.weight.into_pyarray(py)).into_pyobject(py)
    }

    /// The exploration-free action (eq. 15's mean) at `observations` (`(N, S)` or `(S,)`):
    /// `float32`, `(N, A)` or `(A,)`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        observations: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (obs, single) = batch(py, observations)?;
        Ok(shaped(py, self.outputs(obs.as_array())?.mean, single))
    }

    /// Actions drawn from eq. 15's Gaussian, `clip(mean + std * z)` with `z` standard normal
    /// from `rng` (a `numpy.random.Generator`; default a fresh `default_rng()`), at
    /// `observations` (`(N, S)` or `(S,)`).
    #[pyo3(signature = (observations, rng = None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        observations: &Bound<'py, PyAny>,
        rng: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (obs, single) = batch(py, observations)?;
        let out = self.outputs(obs.as_array())?;
        let rng = match rng {
            Some(r) => r.clone(),
            None => py.import("numpy.random")?.call_method0("default_rng")?,
        };
        let shape = (out.mean.nrows(), self.action_dim);
        let noise = rng.call_method1("standard_normal", (shape,))?;
        let noise: PyReadonlyArray2<'_, f64> = noise.extract()?;
        let noise = noise.as_array();
        let mut actions = out.mean;
        for ((i, k), m) in actions.indexed_iter_mut() {
            let a = f64::from(*m) + f64::from(out.std[(i, k)]) * noise[(i, k)];
            *m = a.clamp(out.low[k], out.high[k]) as f32;
        }
        Ok(shaped(py, actions, single))
    }

    /// The snapshot compacted to at most `budget` support points (`lawer compact`), `f32`
    /// or, with `quantize`, fixed point.
    #[pyo3(signature = (budget, *, quantize = false))]
    fn compact(&self, py: Python<'_>, budget: usize, quantize: bool) -> PyResult<Self> {
        let bytes = py
            .detach(|| convert_snapshot(&self.bytes, Some(budget), quantize))
            .map_err(py_error)?;
        Policy::from_snapshot(bytes)
    }

    /// The snapshot as a fixed-point one (16-bit codes, integer evaluation: cores without
    /// an FPU), the same support.
    fn quantize(&self) -> PyResult<Self> {
        if self.quantized {
            return Err(PyValueError::new_err("the policy is already fixed point"));
        }
        Policy::from_snapshot(convert_snapshot(&self.bytes, None, true).map_err(py_error)?)
    }

    /// What `lawer inspect --json` prints of the snapshot, as a dict.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = inspect_summary(&self.bytes, "the policy")
            .map(|v| v.to_string())
            .map_err(py_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    fn __repr__(&self) -> String {
        let kind = if self.quantized { "fixed-point" } else { "f32" };
        format!(
            "Policy({} state dims, {} action dims, {kind}, {} bytes)",
            self.state_dim,
            self.action_dim,
            self.bytes.len()
        )
    }
}

/// `observations` as a `float64` `(N, S)` array, and whether it was one `(S,)` observation.
fn batch<'py>(
    py: Python<'py>,
    observations: &Bound<'py, PyAny>,
) -> PyResult<(PyReadonlyArray2<'py, f64>, bool)> {
    let numpy = py.import("numpy")?;
    let array = numpy
        .call_method1("asarray", (observations, "float64"))
        .map_err(|e| PyValueError::new_err(format!("observations are not numbers: {e}")))?;
    let ndim: usize = array.getattr("ndim")?.extract()?;
    let (array, single) = match ndim {
        1 => (array.call_method1("reshape", ((1, -1),))?, true),
        2 => (array, false),
        _ => {
            return Err(PyValueError::new_err(format!(
                "observations must be (N, S) or (S,), got {} dims",
                ndim
            )))
        }
    };
    Ok((array.extract()?, single))
}

/// A batch's `(N, A)` array as numpy, or its one row `(A,)` when the input was one
/// observation.
fn shaped<'py>(py: Python<'py>, a: Array2<f32>, single: bool) -> Bound<'py, PyAny> {
    match single {
        true => a.row(0).to_owned().into_pyarray(py).into_any(),
        false => a.into_pyarray(py).into_any(),
    }
}

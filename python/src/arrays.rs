//! `fit`: numpy arrays under the d3rlpy/Minari names through `lawer fit`'s own checks, fit
//! and export ([`lawer_trainer::cli::fit_arrays`]).

use crate::policy::Policy;
use crate::py_error;
use lawer_trainer::npz::Array;
use numpy::PyReadonlyArrayDyn;
use pyo3::prelude::*;
use std::collections::BTreeMap;

/// Fits LAWER to `arrays` (name to `float64` array, the `.npz` names) with `lawer fit`'s
/// arguments `argv` (without `fit`); returns the policy and `report.json` as text. The GIL
/// is released while it reads, fits and estimates.
#[pyfunction]
pub fn fit(
    py: Python<'_>,
    arrays: BTreeMap<String, PyReadonlyArrayDyn<'_, f64>>,
    argv: Vec<String>,
) -> PyResult<(Policy, String)> {
    let args = lawer_trainer::cli::parse_fit_args(argv).map_err(py_error)?;
    let arrays: Vec<Array> = arrays
        .into_iter()
        .map(|(name, a)| {
            let view = a.as_array();
            Array {
                name,
                shape: view.shape().to_vec(),
                // Row-major whatever the array's memory order, as an .npz's values are read.
                data: view.iter().copied().collect(),
            }
        })
        .collect();
    let fitted = py
        .detach(|| lawer_trainer::cli::fit_arrays(&args, arrays))
        .map_err(py_error)?;
    let policy = Policy::from_snapshot(fitted.snapshot)?;
    Ok((policy, fitted.report.to_string()))
}

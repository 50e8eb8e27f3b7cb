//! `lawer._lawer`: the Python face of lawer, a thin layer over the Rust crates. Fitting is
//! `lawer fit`'s own code ([`lawer_trainer::cli::fit_arrays`]), online training the trainer's
//! loop for stepped plants ([`lawer_trainer::env`]), and every policy evaluation the
//! `f32` or fixed-point runtime ([`lawer_runtime`]) that firmware runs. The Python package
//! `lawer` (python/lawer) adds argument handling only.
#![deny(unsafe_code)]
#![deny(missing_docs)]

mod arrays;
mod policy;
mod train;

use lawer_trainer::cli::CliError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// `lawer fit`'s errors as Python exceptions: bad input (the command's exit status 2) is a
/// `ValueError`, anything else a `RuntimeError`; the message is the command's.
pub(crate) fn py_error(e: CliError) -> PyErr {
    match e.code {
        2 => PyValueError::new_err(e.message),
        _ => PyRuntimeError::new_err(e.message),
    }
}

/// The extension module.
#[pymodule]
fn _lawer(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(arrays::fit, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    Ok(())
}

//! `nppf.optimize`: [`nppf_api::optimize::optimize`].

use nppf_api::optimize::{optimize as run, OptimizeRequest};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, to_python};

/// The NPPF's optimal β for the request: the `--json` object and the warnings.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn optimize<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let req: OptimizeRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    Ok((to_python(py, &result.to_json())?, result.warnings))
}

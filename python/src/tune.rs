//! `nppf.tune`: [`nppf_api::tune::tune`].

use nppf_api::tune::{tune as run, TuneRequest};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, to_python};

/// The H-infinity design of the request: the `--json` object and the warnings.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn tune<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let req: TuneRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    Ok((to_python(py, &result.to_json())?, result.warnings))
}

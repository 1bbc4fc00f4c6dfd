//! `nppf.loci`: [`nppf_api::loci::loci`].

use nppf_api::loci::{loci as run, LociRequest};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, to_python};

/// The fold and Neimark-Sacker loci of the request: the `--json` object and the warnings
/// (the grid's notes among them).
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn loci<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let req: LociRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    let mut warnings = result.warnings.clone();
    warnings.extend(result.notes.iter().cloned());
    Ok((to_python(py, &result.to_json())?, warnings))
}

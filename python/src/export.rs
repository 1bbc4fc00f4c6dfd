//! `nppf.export`: [`nppf_api::export::export`].

use nppf_api::export::{export as run, ExportRequest};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, to_python};

/// The exported controller of the request: `controller.json`'s object, the files (name,
/// text) and the warnings.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
#[allow(clippy::type_complexity)]
pub fn export<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<(String, String)>, Vec<String>)> {
    let req: ExportRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    let files = (result.files.iter())
        .map(|(name, text)| (name.to_string(), text.clone()))
        .collect();
    Ok((to_python(py, &result.json)?, files, result.warnings))
}

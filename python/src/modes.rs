//! `nppf.modes`: [`nppf_api::modes::modes`].

use nppf_api::modes::{modes as run, ModesRequest};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, to_python};

/// The modes of the request's structure: the `--json` object, the mass-normalised shapes
/// (DOFs x modes), the shapes table's header and rows, and the warnings.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
#[allow(clippy::type_complexity)]
pub fn modes<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(
    Bound<'py, PyAny>,
    Bound<'py, PyArray2<f64>>,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    Vec<String>,
)> {
    let req: ModesRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    let phi = &result.structure.modes.shapes;
    // Row-major for numpy.
    let shapes: Vec<f64> = (0..phi.nrows())
        .flat_map(|i| (0..phi.ncols()).map(move |r| phi[(i, r)]))
        .collect();
    let shapes = PyArray1::from_vec(py, shapes).reshape([phi.nrows(), phi.ncols()])?;
    let (header, rows) = result.structure.shapes_table();
    let (height, width) = (rows.len(), header.len());
    let table = PyArray1::from_vec(py, rows.concat()).reshape([height, width])?;
    Ok((
        to_python(py, &result.to_json())?,
        shapes,
        header,
        table,
        result.warnings,
    ))
}

//! `nppf.design` (one mode of the test bed's design file, or a structure):
//! [`nppf_api::design::design`].

use nppf_api::design::{design as run, frf_rows, DesignRequest, Designed, FrfRow};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::common::{call, request, to_python};

/// The columns of `frf.csv` (controller, force_n, branch, frequency_hz,
/// receptance_m_per_n, stable): a list of names and numpy arrays.
pub type Columns<'py> = (
    Vec<String>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

fn columns<'py>(py: Python<'py>, rows: &[FrfRow]) -> Columns<'py> {
    (
        rows.iter().map(|r| r.0.to_string()).collect(),
        PyArray1::from_iter(py, rows.iter().map(|r| r.1)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.2 as u64)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.3)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.4)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.5)),
    )
}

/// The design of the request: the `--json` object; without `structure` the columns of
/// `frf.csv`, with it per designed mode the columns of its `frf.csv` (the filters on the
/// whole structure) and of its `single_mode/frf.csv` (the single-mode prediction); and
/// the warnings.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn design<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Vec<String>)> {
    let req: DesignRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    let data: Bound<'py, PyAny> = match &result.designed {
        Designed::Mode { performance, .. } => columns(py, &frf_rows(performance))
            .into_pyobject(py)?
            .into_any(),
        Designed::Structure(designs) => {
            let list = PyList::empty(py);
            for d in designs {
                let whole = columns(py, &frf_rows(&d.as_performance()));
                list.append((whole, columns(py, &frf_rows(&d.sdof))))?;
            }
            list.into_any()
        }
    };
    Ok((to_python(py, &result.to_json())?, data, result.warnings))
}

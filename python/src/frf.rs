//! `nppf.frf`: [`nppf_api::frf::frf`].

use nppf_api::frf::{frf as run, FrfRequest};
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::common::{call, request, system_source, to_python};

/// The frequency response of the request (keyword arguments named as the request's
/// fields) for the PPF system or `system`: the `--json` object as a dict, per branch the
/// harmonic coefficients of every point, shape (points, 2H + 1, N) (slot 0 the mean,
/// 2k - 1 the cos(kΩt) and 2k the sin(kΩt) coefficient), and the warnings.
#[pyfunction]
#[pyo3(signature = (system=None, **kwargs))]
pub fn frf<'py>(
    py: Python<'py>,
    system: Option<&Bound<'py, PyAny>>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyList>, Vec<String>)> {
    let mut req: FrfRequest = request(py, kwargs)?;
    req.system = system_source(system)?;
    let result = call(py, |progress| run(&req, progress))?;
    let (per_branch, slots, dofs) = result.coefficients();
    let list = PyList::empty(py);
    for c in per_branch {
        let points = c.len() / (slots * dofs).max(1);
        let a: Bound<'py, PyArray3<f64>> =
            PyArray1::from_vec(py, c).reshape([points, slots, dofs])?;
        list.append(a)?;
    }
    Ok((to_python(py, &result.to_json())?, list, result.warnings))
}

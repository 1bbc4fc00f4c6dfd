//! `nppf.simulate`: [`nppf_api::simulate::simulate_on`].

use nppf_api::params::SystemChoice;
use nppf_api::simulate::{simulate_on, SimulateRequest};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, system_source, to_python, Series};

/// Time integration of the request on the PPF system or `system`: the `--json` object,
/// the named time series and the warnings.
#[pyfunction]
#[pyo3(signature = (system=None, **kwargs))]
pub fn simulate<'py>(
    py: Python<'py>,
    system: Option<&Bound<'py, PyAny>>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Series<'py>, Vec<String>)> {
    let req: SimulateRequest = request(py, kwargs)?;
    let source = system_source(system)?;
    let result = call(py, |progress| {
        let choice =
            SystemChoice::from_source(&req.ppf, source.as_ref()).map_err(nppf_api::Error::from)?;
        simulate_on(&req, &choice, progress)
    })?;
    let series = (result.series().into_iter())
        .map(|(name, v)| (name, PyArray1::from_vec(py, v)))
        .collect();
    Ok((to_python(py, &result.to_json())?, series, result.warnings))
}

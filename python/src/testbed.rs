//! `nppf.testbed.*`: [`nppf_api::testbed::testbed`].

use nppf_api::testbed::{testbed as run, TestbedRequest};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::common::{call, request, to_python, Series};

/// One test on the virtual test bed (`test="white-noise" | "sweep" | "sine"` beside the
/// test's keys): the `--json` object, the recorded signals and the warnings.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn testbed<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Series<'py>, Vec<String>)> {
    let req: TestbedRequest = request(py, kwargs)?;
    let result = call(py, |progress| run(&req, progress))?;
    let series = (result.series().into_iter())
        .map(|(name, v)| (name, PyArray1::from_vec(py, v)))
        .collect();
    Ok((
        to_python(py, &result.to_json())?,
        series,
        result.warnings().to_vec(),
    ))
}

//! `nppf.modes`.

#![allow(unused_imports)]
use crate::legacy::*;
use anyhow::Result;
use clap::{Args, Parser};
use nppf::commands::design::DesignArgs;
use nppf::commands::loci::LociArgs;
use nppf::commands::modes::ModesArgs;
use nppf::commands::optimize::OptimizeArgs;
use nppf::commands::simulate::SimulateArgs;
use nppf::commands::system_args::{parse_range, SystemChoice};
use nppf::commands::testbed::TestbedArgs;
use nppf::commands::tune::TuneArgs;
use nppf::commands::{self as cli, Report};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;

/// `nppf modes --structure FILE --json`: the JSON text, the mass-normalised mode shapes
/// (DOFs x modes, `Φᵀ M Φ = I`) and the table of `shapes.csv` (its header and rows).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn modes<'py>(
    py: Python<'py>,
    argv: Vec<String>,
) -> PyResult<(
    String,
    Bound<'py, PyArray2<f64>>,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
)> {
    let args: ModesArgs = parse(argv)?;
    let (json, shapes, (rows, cols), header, table) = detached(py, || {
        let s = cli::modes::load_structure(&args.structure)?;
        let json = cli::modes::summary_json(&s)?;
        let phi = &s.modes.shapes;
        // Row-major for numpy.
        let shapes: Vec<f64> = (0..phi.nrows())
            .flat_map(|i| (0..phi.ncols()).map(move |r| phi[(i, r)]))
            .collect();
        let (header, table) = s.shapes_table();
        Ok((json, shapes, (phi.nrows(), phi.ncols()), header, table))
    })?;
    let shapes = PyArray1::from_vec(py, shapes).reshape([rows, cols])?;
    let width = header.len();
    let height = table.len();
    let table = PyArray1::from_vec(py, table.concat()).reshape([height, width])?;
    Ok((json, shapes, header, table))
}

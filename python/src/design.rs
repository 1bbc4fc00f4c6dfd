//! `nppf.design` (the test bed's design file or a structure).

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

/// `nppf design --json` (no files written): the summary's JSON text and the responses of
/// `frf.csv` as columns (controller, force_n, branch, frequency_hz, receptance_m_per_n,
/// stable).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn design<'py>(
    py: Python<'py>,
    argv: Vec<String>,
) -> PyResult<(
    String,
    Vec<String>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
)> {
    let args: DesignArgs = parse(argv)?;
    if args.structure.is_some() {
        return Err(PyValueError::new_err(
            "--structure: use nppf._native.design_structure",
        ));
    }
    let (json, rows) = detached(py, || {
        let perf = cli::design::performance(&args)?;
        let summary = perf.summary();
        let json = nppf::commands::finite::json_text(&summary)?;
        Ok((json, cli::design::frf_rows(&perf)))
    })?;
    let c = columns(py, &rows);
    Ok((json, c.0, c.1, c.2, c.3, c.4, c.5))
}

/// The columns of `frf.csv` (controller, force_n, branch, frequency_hz,
/// receptance_m_per_n, stable) as a list of names and numpy arrays.
pub type Columns<'py> = (
    Vec<String>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

pub fn columns<'py>(py: Python<'py>, rows: &[cli::design::FrfRow]) -> Columns<'py> {
    (
        rows.iter().map(|r| r.0.to_string()).collect(),
        PyArray1::from_iter(py, rows.iter().map(|r| r.1)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.2 as u64)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.3)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.4)),
        PyArray1::from_iter(py, rows.iter().map(|r| r.5)),
    )
}

/// `nppf design --structure FILE --mode R[,S] --json` (no files written): the JSON text
/// and, per designed mode, the columns of its `frf.csv` (the filters on the whole
/// structure) and of its `single_mode/frf.csv` (the single-mode prediction).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn design_structure<'py>(
    py: Python<'py>,
    argv: Vec<String>,
) -> PyResult<(String, Vec<(Columns<'py>, Columns<'py>)>)> {
    let args: DesignArgs = parse(argv)?;
    let Some(path) = args.structure.clone() else {
        return Err(PyValueError::new_err(
            "--structure: a structure file is needed",
        ));
    };
    let (json, rows) = detached(py, || {
        let designs = cli::design::structure_designs(&args, &path)?;
        let json = cli::design::structure_json(&designs)?;
        let rows: Vec<_> = designs
            .iter()
            .map(|d| {
                (
                    cli::design::frf_rows(&d.as_performance()),
                    cli::design::frf_rows(&d.sdof),
                )
            })
            .collect();
        Ok((json, rows))
    })?;
    let per_mode = rows
        .iter()
        .map(|(whole, single)| (columns(py, whole), columns(py, single)))
        .collect();
    Ok((json, per_mode))
}

//! `nppf.testbed`.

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

/// `nppf testbed TEST --json` (argv starts with the test: `white-noise`, `sweep`,
/// `sine`): the JSON text and the recorded signals.
#[pyfunction]
pub fn testbed<'py>(
    py: Python<'py>,
    argv: Vec<String>,
) -> PyResult<(String, Vec<(String, Bound<'py, PyArray1<f64>>)>)> {
    let args: TestbedArgs = parse(argv)?;
    let r = detached(py, || cli::testbed::report_of(&args))?;
    report_out(py, r)
}

//! `nppf.tune`.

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

/// `nppf tune --json`: the JSON text.
#[pyfunction]
pub fn tune(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    let args: TuneArgs = parse(argv)?;
    detached(py, || {
        let (d, test_bed) = cli::tune::design(&args)?;
        Ok(cli::tune::json(&d, test_bed)?.to_string())
    })
}

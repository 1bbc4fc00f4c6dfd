//! `nppf.loci`.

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

/// `nppf loci --json`: the JSON text.
#[pyfunction]
pub fn loci(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    let args: LociArgs = parse(argv)?;
    detached(py, || Ok(cli::loci::json(&args)?.to_string()))
}

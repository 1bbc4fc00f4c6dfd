//! `nppf.simulate`.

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

/// `nppf simulate --json` for the flags or a system file's text: the JSON text and the
/// time series (a steady state's `time` and displacements, a continuous sweep's `time`,
/// `omega`, displacements and envelopes; none for a stepped sweep).
#[pyfunction]
#[pyo3(signature = (argv, system=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    argv: Vec<String>,
    system: Option<String>,
) -> PyResult<(String, Vec<(String, Bound<'py, PyArray1<f64>>)>)> {
    let args: SimulateArgs = parse(argv)?;
    let r = detached(py, || {
        let chosen = choice(&args.ppf, args.system.as_ref(), system.as_deref())?;
        let mut r = Report::default();
        cli::simulate::run_on(&args, &chosen, Some(&mut r))?;
        Ok(r)
    })?;
    report_out(py, r)
}

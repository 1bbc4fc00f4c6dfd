//! `nppf.frf`.

#![allow(unused_imports)]
use crate::common::*;
use anyhow::Result;
use clap::{Args, Parser};
use nppf::commands::design::DesignArgs;
use nppf::commands::frf::{FrfArgs, IsolaSearch, Problem};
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

/// `nppf frf --json` for the flags, or for a system file's text (`system`): the JSON text
/// and, per branch, the harmonic coefficients of every point, shape (points, 2H + 1, N):
/// slot 0 the mean, slot 2k - 1 the cos(kΩt) and 2k the sin(kΩt) coefficient.
#[pyfunction]
#[pyo3(signature = (argv, system=None))]
pub fn frf<'py>(
    py: Python<'py>,
    argv: Vec<String>,
    system: Option<String>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let args: FrfArgs = parse(argv)?;
    let (json, coefficients, shape) = detached(py, || {
        let omega = args
            .omega
            .as_deref()
            .map(|o| parse_range("--omega", o))
            .transpose()?;
        // A system file under --solver condensed or auto (the CLI's default) may take the
        // condensed balance; a System's text always takes the full one (nppf.frf writes a
        // System to a file for the other solvers).
        if let (Some(path), None) = (&args.system, &system) {
            if let Some(out) = cli::frf_condensed::solve_if_condensed(&args, path)? {
                let json = out.json();
                let h = json["harmonics"].as_u64().unwrap_or(0) as usize;
                let (recovered, reported) = out.coefficients();
                let shape = (2 * h + 1, reported.len());
                return Ok((json.to_string(), vec![recovered.concat()], shape));
            }
        }
        let chosen = choice(&args.ppf, args.system.as_ref(), system.as_deref())?;
        let general = system.is_some() || args.system.is_some();
        let mut problem = Problem::from_choice(chosen, args.harmonics, omega, args.output_dof)?;
        problem.stability = args.stability.into();
        let isolas = match (args.all, general) {
            (false, _) => None,
            (true, true) => Some(IsolaSearch::General),
            (true, false) => Some(IsolaSearch::Ppf(args.ppf.normalised()?, args.ppf.control())),
        };
        let computed = cli::frf::solve(&problem, args.max_step, isolas)?;
        let json = cli::frf::to_json(&problem, &computed).to_string();
        let coefficients: Vec<Vec<f64>> = computed
            .iter()
            .map(|c| {
                c.response
                    .points()
                    .iter()
                    .flat_map(|p| p.x.iter().copied())
                    .collect()
            })
            .collect();
        let slots = 2 * problem.harmonics + 1;
        Ok((json, coefficients, (slots, problem.system.dofs())))
    })?;
    let list = PyList::empty(py);
    for c in coefficients {
        let points = c.len() / (shape.0 * shape.1);
        let a = PyArray1::from_vec(py, c).reshape([points, shape.0, shape.1])?;
        let a: Bound<'py, PyArray3<f64>> = a;
        list.append(a)?;
    }
    Ok((json, list))
}

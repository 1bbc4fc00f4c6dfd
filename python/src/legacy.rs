//! The argv bindings still to be moved onto the typed requests of `nppf_api` (removed once every command is).

#![allow(unused_imports)]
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

/// One command's flags, parsed by clap as `nppf COMMAND` would.
#[derive(Parser)]
#[command(name = "nppf", no_binary_name = true)]
struct Flags<T: Args> {
    #[command(flatten)]
    args: T,
}

/// The flags of `command`, or a `ValueError` with clap's first line (the one that names
/// the argument, as the CLI prints it).
pub fn parse<T: Args>(argv: Vec<String>) -> PyResult<T> {
    Flags::<T>::try_parse_from(argv)
        .map(|f| f.args)
        .map_err(|e| {
            let text = e.to_string();
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            let first = lines
                .next()
                .unwrap_or("error: invalid arguments")
                .to_string();
            let line = if e.kind() == clap::error::ErrorKind::MissingRequiredArgument {
                let names: Vec<&str> = lines
                    .take_while(|l| l.starts_with(' '))
                    .map(str::trim)
                    .collect();
                format!("{first} {}", names.join(", "))
            } else {
                first
            };
            PyValueError::new_err(line.trim_start_matches("error: ").to_string())
        })
}

/// An error of the library as the CLI prints it (after `error: `).
pub fn value_error(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// `f` with the GIL released, its error a `ValueError`.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T> + Send) -> PyResult<T> {
    py.detach(f).map_err(value_error)
}

/// A system given as the text of a system file (the Python `System`), checked as the CLI
/// checks a file; the PPF flags are refused beside it, as with `--system`.
pub fn text_choice(ppf: &nppf::commands::system_args::PpfArgs, text: &str) -> Result<SystemChoice> {
    nppf::commands::refuse_ignored(&ppf.given(), "with a System (it defines the whole system)")?;
    let loaded = nppf::system_file::parse(text)?;
    Ok(SystemChoice {
        dof_names: (0..loaded.system.dofs()).map(|i| format!("q{i}")).collect(),
        description: serde_json::json!({ "system": "nppf.System" }),
        system: loaded.system,
        analysis: loaded.analysis,
    })
}

/// The chosen system: a `System`'s text, `--system FILE`, or the PPF system of the flags.
pub fn choice(
    ppf: &nppf::commands::system_args::PpfArgs,
    file: Option<&std::path::PathBuf>,
    text: Option<&str>,
) -> Result<SystemChoice> {
    match text {
        Some(t) => text_choice(ppf, t),
        None => SystemChoice::from_args(ppf, file),
    }
}

/// A report as JSON text and named numpy series.
pub fn report_out<'py>(
    py: Python<'py>,
    r: Report,
) -> PyResult<(String, Vec<(String, Bound<'py, PyArray1<f64>>)>)> {
    let series = r
        .series
        .into_iter()
        .map(|(name, v)| (name, PyArray1::from_vec(py, v)))
        .collect();
    Ok((r.json.to_string(), series))
}

//! `nppf._native`: the thin binding between Python and the `nppf` library. Every function
//! takes the command's flags as an argument list (`["--g", "0.05", ...]`, built by the
//! Python package from keyword arguments), parses them with the CLI's own parser, runs the
//! same library function as the CLI with the GIL released, and returns the object that
//! `--json` prints (as JSON text) with the bulk data (harmonic coefficients, time series)
//! as numpy arrays. Errors are `ValueError`s holding the CLI's message.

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

/// One command's flags, parsed by clap as `nppf COMMAND` would.
#[derive(Parser)]
#[command(name = "nppf", no_binary_name = true)]
struct Flags<T: Args> {
    #[command(flatten)]
    args: T,
}

/// The flags of `command`, or a `ValueError` with clap's first line (the one that names
/// the argument, as the CLI prints it).
fn parse<T: Args>(argv: Vec<String>) -> PyResult<T> {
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
fn value_error(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// `f` with the GIL released, its error a `ValueError`.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T> + Send) -> PyResult<T> {
    py.detach(f).map_err(value_error)
}

/// A system given as the text of a system file (the Python `System`), checked as the CLI
/// checks a file; the PPF flags are refused beside it, as with `--system`.
fn text_choice(ppf: &nppf::commands::system_args::PpfArgs, text: &str) -> Result<SystemChoice> {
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
fn choice(
    ppf: &nppf::commands::system_args::PpfArgs,
    file: Option<&std::path::PathBuf>,
    text: Option<&str>,
) -> Result<SystemChoice> {
    match text {
        Some(t) => text_choice(ppf, t),
        None => SystemChoice::from_args(ppf, file),
    }
}

/// `nppf tune --json`: the JSON text.
#[pyfunction]
fn tune(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    let args: TuneArgs = parse(argv)?;
    detached(py, || {
        let (d, test_bed) = cli::tune::design(&args)?;
        Ok(cli::tune::json(&d, test_bed)?.to_string())
    })
}

/// `nppf frf --json` for the flags, or for a system file's text (`system`): the JSON text
/// and, per branch, the harmonic coefficients of every point, shape (points, 2H + 1, N):
/// slot 0 the mean, slot 2k - 1 the cos(kΩt) and 2k the sin(kΩt) coefficient.
#[pyfunction]
#[pyo3(signature = (argv, system=None))]
fn frf<'py>(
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

/// A report as JSON text and named numpy series.
fn report_out<'py>(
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

/// `nppf simulate --json` for the flags or a system file's text: the JSON text and the
/// time series (a steady state's `time` and displacements, a continuous sweep's `time`,
/// `omega`, displacements and envelopes; none for a stepped sweep).
#[pyfunction]
#[pyo3(signature = (argv, system=None))]
fn simulate<'py>(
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

/// `nppf design --json` (no files written): the summary's JSON text and the responses of
/// `frf.csv` as columns (controller, force_n, branch, frequency_hz, receptance_m_per_n,
/// stable).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn design<'py>(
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
type Columns<'py> = (
    Vec<String>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

fn columns<'py>(py: Python<'py>, rows: &[cli::design::FrfRow]) -> Columns<'py> {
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
fn design_structure<'py>(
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

/// `nppf modes --structure FILE --json`: the JSON text, the mass-normalised mode shapes
/// (DOFs x modes, `Φᵀ M Φ = I`) and the table of `shapes.csv` (its header and rows).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn modes<'py>(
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

/// `nppf optimize --json`: the JSON text.
#[pyfunction]
fn optimize(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    let args: OptimizeArgs = parse(argv)?;
    detached(py, || Ok(cli::optimize::json(&args)?.to_string()))
}

/// `nppf loci --json`: the JSON text.
#[pyfunction]
fn loci(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    let args: LociArgs = parse(argv)?;
    detached(py, || Ok(cli::loci::json(&args)?.to_string()))
}

/// `nppf testbed TEST --json` (argv starts with the test: `white-noise`, `sweep`,
/// `sine`): the JSON text and the recorded signals.
#[pyfunction]
fn testbed<'py>(
    py: Python<'py>,
    argv: Vec<String>,
) -> PyResult<(String, Vec<(String, Bound<'py, PyArray1<f64>>)>)> {
    let args: TestbedArgs = parse(argv)?;
    let r = detached(py, || cli::testbed::report_of(&args))?;
    report_out(py, r)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(frf, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(design_structure, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(loci, m)?)?;
    m.add_function(wrap_pyfunction!(testbed, m)?)?;
    Ok(())
}

//! `nppf._native`: the thin binding between Python and the `nppf` library. Every function
//! takes the command's flags as an argument list (`["--g", "0.05", ...]`, built by the
//! Python package from keyword arguments), parses them with the CLI's own parser, runs the
//! same library function as the CLI with the GIL released, and returns the object that
//! `--json` prints (as JSON text) with the bulk data (harmonic coefficients, time series)
//! as numpy arrays. Errors are `ValueError`s holding the CLI's message.

mod common;
mod legacy;
mod design;
mod frf;
mod loci;
mod modes;
mod optimize;
mod simulate;
mod testbed;
mod tune;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", m.py().get_type::<common::InputError>())?;
    m.add("ComputationError", m.py().get_type::<common::ComputationError>())?;
    m.add_function(wrap_pyfunction!(tune::tune, m)?)?;
    m.add_function(wrap_pyfunction!(frf::frf, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(design::design, m)?)?;
    m.add_function(wrap_pyfunction!(design::design_structure, m)?)?;
    m.add_function(wrap_pyfunction!(modes::modes, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(loci::loci, m)?)?;
    m.add_function(wrap_pyfunction!(testbed::testbed, m)?)?;
    Ok(())
}

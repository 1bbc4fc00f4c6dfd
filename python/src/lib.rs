//! `nppf._native`: the thin binding between Python and the typed library `nppf_api`. Each
//! function takes the request's fields as keyword arguments (deserialised into the
//! command's request struct: an unknown or mistyped one is an `InputError` naming it), runs
//! the library function on a worker thread with the GIL released (Ctrl-C requests its
//! interrupt token), and returns the result's `--json` object as Python dicts and lists,
//! the bulk data (harmonic coefficients, time series) as numpy arrays, and the warnings.

mod common;
mod design;
mod frf;
mod loci;
mod modes;
mod optimize;
mod simulate;
mod testbed;
mod tune;
mod export;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", m.py().get_type::<common::InputError>())?;
    m.add(
        "ComputationError",
        m.py().get_type::<common::ComputationError>(),
    )?;
    m.add_function(wrap_pyfunction!(tune::tune, m)?)?;
    m.add_function(wrap_pyfunction!(export::export, m)?)?;
    m.add_function(wrap_pyfunction!(frf::frf, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(design::design, m)?)?;
    m.add_function(wrap_pyfunction!(modes::modes, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(loci::loci, m)?)?;
    m.add_function(wrap_pyfunction!(testbed::testbed, m)?)?;
    Ok(())
}

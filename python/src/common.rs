//! What every binding shares: keyword arguments to a typed request, a call on a worker
//! thread that Ctrl-C stops, the library's errors as Python exceptions, results as Python
//! objects, and systems from Python (a file path or an `nppf.System` in memory).

use std::sync::mpsc;
use std::time::Duration;

use nppf_api::system_file::SystemSource;
use nppf_api::{Error, Interrupt, Progress};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::de::DeserializeOwned;

create_exception!(
    _native,
    InputError,
    PyValueError,
    "Input refused by nppf: `.key` names the keyword argument or system key."
);
create_exception!(
    _native,
    ComputationError,
    PyRuntimeError,
    "A computation of nppf that failed (no convergence, a singular solve, ...)."
);

/// How often a running call looks for Ctrl-C (Python's signal handlers).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// The library's error as a Python exception: refused input an `InputError` (a
/// `ValueError`) with `.key`, a failed computation a `ComputationError` (a
/// `RuntimeError`), a file an `OSError`, a stop a `KeyboardInterrupt`.
pub fn error(py: Python<'_>, e: Error) -> PyErr {
    match e {
        Error::Input { key, message } => {
            let err = InputError::new_err(message);
            let _ = err.value(py).setattr("key", key);
            err
        }
        Error::Computation(m) => ComputationError::new_err(m),
        Error::Io(m) => PyOSError::new_err(m),
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
    }
}

/// Refused input naming `key`.
pub fn input_error(py: Python<'_>, key: &str, message: String) -> PyErr {
    error(
        py,
        Error::Input {
            key: key.into(),
            message,
        },
    )
}

/// The request `T` from keyword arguments (`None` values left out: the default). An
/// unknown or mistyped argument is an `InputError` naming it.
pub fn request<T: DeserializeOwned>(
    py: Python<'_>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let given = PyDict::new(py);
    for (k, v) in kwargs.iter().flat_map(|d| d.iter()) {
        if !v.is_none() {
            given.set_item(k, v)?;
        }
    }
    let mut de = pythonize::Depythonizer::from_object(given.as_any());
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        // An unknown argument is reported at the top level, its name in the message.
        let key = if path == "." || path.is_empty() {
            inner.split('`').nth(1).unwrap_or("").to_string()
        } else {
            path
        };
        input_error(py, &key, nppf_api::text::short_message(&format!("{key}: {inner}")))
    })
}

/// The progress sink of a Python call: no display, the call's interrupt token.
struct Sink(Interrupt);

impl Progress for Sink {
    fn interrupt(&self) -> Option<&Interrupt> {
        Some(&self.0)
    }
}

/// Runs `f` on a worker thread with the GIL released, looking for Ctrl-C every
/// [`SIGNAL_POLL`]: on one the call's token is requested, the worker stops at its next
/// check (within one continuation step or block of time steps) and `KeyboardInterrupt` is
/// raised. Errors become Python exceptions ([`error`]).
pub fn call<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&dyn Progress) -> nppf_api::Result<T> + Send,
) -> PyResult<T> {
    let sink = Sink(Interrupt::new());
    let outcome = std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        let sink = &sink;
        s.spawn(move || {
            // A panic in the library drops `tx`: reported below as a failure.
            let _ = tx.send(f(sink));
        });
        let mut rx = Some(rx);
        loop {
            // The receiver goes into the GIL-free wait and comes back (it is not `Sync`).
            let (received, back) = py.detach(|| {
                let rx = rx.take().expect("the receiver is back after each wait");
                (rx.recv_timeout(SIGNAL_POLL), rx)
            });
            rx = Some(back);
            match received {
                Ok(r) => return Ok(r),
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Ok(Err(Error::Computation(
                        "internal error: the computation panicked (please report it)".into(),
                    )))
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        sink.0.request();
                        // The worker ends at its next check; its result is dropped.
                        let rx = rx.take().expect("the receiver is back after each wait");
                        let _ = py.detach(move || rx.recv());
                        return Err(signal);
                    }
                }
            }
        }
    })?;
    outcome.map_err(|e| error(py, e))
}

/// A system from Python: `None`, a file path (`str` or `os.PathLike`), or an
/// `nppf.System`, which hands over its file text and its matrices (`System._memory()`:
/// `(text, [(name, n, rows, cols, values)])`, matrix keys `"memory:NAME"`).
pub fn system_source(system: Option<&Bound<'_, PyAny>>) -> PyResult<Option<SystemSource>> {
    let Some(system) = system.filter(|s| !s.is_none()) else {
        return Ok(None);
    };
    if system.hasattr("_memory")? {
        type Matrix = (String, usize, Vec<usize>, Vec<usize>, Vec<f64>);
        let (text, matrices): (String, Vec<Matrix>) = system.call_method0("_memory")?.extract()?;
        let matrices = matrices
            .into_iter()
            .map(|(name, n, rows, cols, values)| {
                let entries: Vec<(usize, usize, f64)> = (rows.into_iter().zip(cols))
                    .zip(values)
                    .map(|((i, j), v)| (i, j, v))
                    .collect();
                nppf_engine::sparse::SparseMatrix::from_triplets(n, &entries)
                    .map(|m| (name.clone(), m))
                    .map_err(|e| input_error(system.py(), &name, format!("{name}: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Some(SystemSource::Memory {
            text,
            matrices,
            name: "nppf.System".into(),
        }));
    }
    let path: std::path::PathBuf = system.extract().map_err(|_| {
        input_error(
            system.py(),
            "system",
            format!(
                "system: expected an nppf.System or a file path, got {}",
                system
                    .get_type()
                    .name()
                    .map_or("?".into(), |n| n.to_string())
            ),
        )
    })?;
    Ok(Some(SystemSource::File(path)))
}

/// Named numpy series (time histories, signals).
pub type Series<'py> = Vec<(String, Bound<'py, numpy::PyArray1<f64>>)>;

/// A JSON value as the Python object `json.loads` would give.
pub fn to_python<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, value)?)
}

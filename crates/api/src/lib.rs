//! `nppf-api`: the typed library under every front end of nppf (the CLI, the Python
//! package, the design page). Each command is one function taking a request struct (its
//! `Default` is the CLI's default; `Deserialize` from the Python keyword arguments) and a
//! [`Progress`], returning a result struct with its `warnings` and a `to_json()` that is
//! the object the CLI's `--json` prints, or an [`Error`] that names the refused key.
//!
//! | module | what |
//! |---|---|
//! | [`error`] | [`Error`]: refused input (key, message), failed computation, I/O, interrupt |
//! | [`progress`] | [`Progress`]: the caller's progress callback and interrupt token |
//! | [`frf`] | `frf`: frequency responses by harmonic balance and continuation (section 2.4) |
//! | [`params`] | the PPF system's parameters (eq. 4-6, 11, 14, 36-37) or a system file |
//! | [`system_file`] | the system file format (TOML, Matrix Market matrices) |
//! | [`tune`] | `tune`: the H-infinity design of the LPPF and NPPF (eq. 7-37) |
//! | [`design`] | `design`: the tuned controllers' predicted responses at every level, on one mode or a structure |
//! | [`modes`] | `modes`: a structure's modes referred to the actuator point |
//! | [`optimize`] | `optimize`: the NPPF's β minimising the largest response (beyond the paper) |
//! | [`simulate`] | `simulate`: time integration, steady states and sweeps |
//! | [`testbed`] | `testbed`: the virtual test bed of section 3 |
//! | [`export`] | `export`: the designed controller as C99 and Rust for the rig (eq. 2-3) |
//! | [`loci`] | `loci`: the isola's and folds' loci in (Ω, δ / β / g / scale) |
//! | [`check`], [`warnings`] | refusals of ignored parameters, the warnings of a call |
//! | [`json`], [`table`], [`text`] | finite-only JSON, checked CSV tables, numbers in messages |
//!
//! With the `clap` feature the request structs also derive `clap::Args` (their doc
//! comments are the flags' help), so that the CLI's flags, the Python keyword arguments and
//! the request fields are one definition.

pub mod check;
pub mod design;
pub mod error;
pub mod export;
pub mod frf;
pub mod json;
pub mod loci;
pub mod modes;
pub mod optimize;
pub mod params;
pub mod progress;
pub mod simulate;
pub mod system_file;
pub mod table;
pub mod testbed;
pub mod text;
pub mod tune;
pub mod warnings;

pub use error::{Error, Result};

/// The tests' way to parse a request as the CLI does.
#[cfg(all(test, feature = "clap"))]
pub(crate) mod clap_parse {
    #[derive(clap::Parser)]
    struct Cli<T: clap::Args> {
        #[command(flatten)]
        request: T,
    }

    /// The request clap parses from `flags` (after the program's name).
    pub fn request<T: clap::Args>(flags: &[&str]) -> Result<T, clap::Error> {
        use clap::Parser;
        Cli::<T>::try_parse_from(std::iter::once("nppf").chain(flags.iter().copied()))
            .map(|c| c.request)
    }
}
pub use progress::{Interrupt, Progress, Silent, Update};

#[cfg(doctest)]
#[doc = include_str!("../../../docs/rust.md")]
pub struct RustGuideDoctests;

#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

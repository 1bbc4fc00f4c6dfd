//! `nppf-api`: the typed library under every front end of nppf (the CLI, the Python
//! package, the design page). Each command is one function taking a request struct (its
//! `Default` is the CLI's default) and a [`Progress`], returning a result struct
//! (`Serialize`: the CLI's `--json` is that result serialised) with its `warnings`, or an
//! [`Error`] that names the refused key.
//!
//! | module | what |
//! |---|---|
//! | [`error`] | [`Error`]: refused input (key, message), failed computation, I/O, interrupt |
//! | [`progress`] | [`Progress`]: the caller's progress callback and interrupt token |
//! | [`frf`] | frequency responses by harmonic balance and continuation (section 2.4) |
//! | [`params`] | the PPF system's parameters (eq. 4-6, 11, 14, 36-37) or a system file |
//! | [`system_file`] | the system file format (TOML, Matrix Market matrices) |
//! | [`json`], [`table`], [`text`] | finite-only JSON, checked CSV tables, numbers in messages |
//!
//! With the `clap` feature the request structs also derive `clap::Args` (their doc
//! comments are the flags' help), so that the CLI's flags, the Python keyword arguments and
//! the request fields are one definition.

pub mod check;
pub mod error;
pub mod frf;
pub mod json;
pub mod params;
pub mod progress;
pub mod system_file;
pub mod table;
pub mod text;
pub mod warnings;

pub use error::{Error, Result};
pub use progress::{Interrupt, Progress, Silent, Update};

#[cfg(doctest)]
#[doc = include_str!("../../../docs/rust.md")]
pub struct RustGuideDoctests;

#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

//! The `nppf` command-line program's own code as a library: its commands (argument parsing
//! and output over the library crates), the paper's figures, and the file formats it
//! reads, so that tests and fuzz targets call them directly. The binary is `src/main.rs`.

// The program's docs are read with `--document-private-items`: links to private items are
// meant.
#![allow(rustdoc::private_intra_doc_links)]

pub mod commands;
pub mod figures;
pub mod output;
pub mod plots;
pub mod progress;
pub mod signals;
pub use nppf_api::system_file;

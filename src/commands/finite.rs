//! The CLI's side of the finite-only outputs ([`nppf_api::json`]): stdout's errors, and
//! CSVs to a file or stdout.

use std::path::Path;

use anyhow::Result;
pub use nppf_api::json::json_text;
use nppf_api::json::refused;

use nppf_api::table::{check_table, write_table, Cell};

/// A failed write to stdout, with the context that says so (a closed pipe stays a
/// `BrokenPipe` in the chain, which `main` ends quietly).
pub fn stdout_error(e: std::io::Error) -> anyhow::Error {
    anyhow::Error::new(e).context("cannot write to stdout")
}

/// A CSV from a header and rows of [`Cell`]s by the `csv` crate, to `path` (atomically)
/// or to stdout: labels quoted, numbers in their shortest exact form; refused before a
/// byte is written when a number is not finite or a row has the wrong length
/// ([`check_table`]).
pub fn write_csv(path: Option<&Path>, header: &[&str], rows: &[Vec<Cell>]) -> Result<()> {
    let name = path.map_or("the CSV".into(), |p| p.display().to_string());
    check_table(&name, header, rows).map_err(|e| refused(format!("{e:#}")))?;
    match path {
        Some(p) => super::write_file(p, |w| write_table(w, header, rows)),
        None => Ok(write_table(&mut std::io::stdout().lock(), header, rows)?),
    }
}

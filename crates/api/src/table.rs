//! Tables (the CSVs of every command and figure): [`Cell`]s, checked before a byte is
//! written ([`check_table`]: rows of the header's length, finite numbers, labels that do
//! not read as numbers) and written by the `csv` crate ([`write_table`]).

use anyhow::{bail, Result};

/// One field of a figure's CSV.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A name (a curve, a kind); quoted, and never a bare number.
    Label(String),
    /// A finite number.
    Number(f64),
    /// A flag, written 1 or 0.
    Flag(bool),
    /// No value (the section says what that means).
    Empty,
}

impl From<f64> for Cell {
    fn from(v: f64) -> Self {
        Cell::Number(v)
    }
}

impl From<bool> for Cell {
    fn from(v: bool) -> Self {
        Cell::Flag(v)
    }
}

impl From<&str> for Cell {
    fn from(v: &str) -> Self {
        Cell::Label(v.into())
    }
}

impl From<String> for Cell {
    fn from(v: String) -> Self {
        Cell::Label(v)
    }
}

impl From<Option<f64>> for Cell {
    /// `None` is [`Cell::Empty`].
    fn from(v: Option<f64>) -> Self {
        v.map_or(Cell::Empty, Cell::Number)
    }
}

/// A row of cells from values convertible into them: `row![label, omega, y]`.
#[macro_export]
macro_rules! row {
    ($($v:expr),* $(,)?) => {
        vec![$($crate::table::Cell::from($v)),*]
    };
}

/// Checks a table before it is written: each row as long as the header, every number
/// finite, no label that reads as a number, no column mixing labels and numbers.
pub fn check_table(file: &str, header: &[&str], rows: &[Vec<Cell>]) -> Result<()> {
    let mut label_column = vec![None::<bool>; header.len()];
    for (r, row) in rows.iter().enumerate() {
        if row.len() != header.len() {
            bail!(
                "{file}: row {} has {} fields for {} columns",
                r + 1,
                row.len(),
                header.len()
            );
        }
        for (c, cell) in row.iter().enumerate() {
            let is_label = match cell {
                Cell::Label(l) if l.trim().parse::<f64>().is_ok() => bail!(
                    "{file}: column {}, row {}: the label {l:?} reads as a number",
                    header[c],
                    r + 1
                ),
                Cell::Label(_) => true,
                Cell::Number(v) if !v.is_finite() => bail!(
                    "{file}: column {}, row {}: the number {v} is not finite",
                    header[c],
                    r + 1
                ),
                Cell::Number(_) | Cell::Flag(_) => false,
                Cell::Empty => continue,
            };
            match label_column[c] {
                Some(was) if was != is_label => bail!(
                    "{file}: column {} mixes labels and numbers (row {})",
                    header[c],
                    r + 1
                ),
                _ => label_column[c] = Some(is_label),
            }
        }
    }
    Ok(())
}

/// Writes a checked table as CSV.
pub fn write_table(
    w: &mut dyn std::io::Write,
    header: &[&str],
    rows: &[Vec<Cell>],
) -> std::io::Result<()> {
    write_records(w, header, rows).map_err(io_error)
}

fn write_records(
    w: &mut dyn std::io::Write,
    header: &[&str],
    rows: &[Vec<Cell>],
) -> csv::Result<()> {
    // Non-numeric fields quoted: every label (and an empty field, read as missing).
    let mut out = csv::WriterBuilder::new()
        .quote_style(csv::QuoteStyle::NonNumeric)
        .from_writer(w);
    out.write_record(header)?;
    for row in rows {
        for cell in row {
            match cell {
                Cell::Label(l) => out.write_field(l)?,
                Cell::Number(v) => out.write_field(number(*v))?,
                Cell::Flag(b) => out.write_field(if *b { "1" } else { "0" })?,
                Cell::Empty => out.write_field("")?,
            }
        }
        out.write_record(None::<&[u8]>)?;
    }
    out.flush()?;
    Ok(())
}

/// A `csv` error as an I/O error of the kind it holds (so that a closed pipe stays a
/// `BrokenPipe`, which the CLI ends quietly), else of kind `Other`.
fn io_error(e: csv::Error) -> std::io::Error {
    let kind = match e.kind() {
        csv::ErrorKind::Io(io) => io.kind(),
        _ => std::io::ErrorKind::Other,
    };
    std::io::Error::new(kind, e)
}

/// A finite number in the shortest form that reads back exactly: plain between 1e-4 and
/// 1e15, else with an exponent.
fn number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

//! Matrix Market files (`%%MatrixMarket matrix coordinate real general|symmetric`), the
//! exchange format of finite-element codes for sparse mass, damping and stiffness
//! matrices.
//!
//! Indices are 1-based in the file. A `symmetric` file lists one triangle (either one, as
//! writers differ); the other is mirrored. Repeated entries are summed (an assembly).
//! `integer` values are read as reals; `pattern`, `complex` and dense `array` files are
//! refused. Every error names the line.

use crate::sparse::SparseMatrix;
use crate::EngineError;

/// Symmetry declared in the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symmetry {
    General,
    Symmetric,
}

/// A parsed coordinate file: its size, symmetry and entries (0-based, the mirrored
/// triangle of a symmetric file included).
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinate {
    pub rows: usize,
    pub cols: usize,
    pub symmetry: Symmetry,
    pub entries: Vec<(usize, usize, f64)>,
}

/// Largest dimension a file may declare (`10^7`): the sparse matrix's column pointers
/// alone take 8 bytes per row, so a size line must not make the reader allocate
/// gigabytes for a file of one line.
pub const MAX_DIM: usize = 10_000_000;

/// Reads the text of a matrix file, which must be a regular file: a FIFO would block
/// until some process writes to it, and a device (`/dev/zero`) would never end.
pub fn read_text(path: &std::path::Path) -> std::io::Result<String> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a folder, a FIFO or a device); a matrix is read from a file",
        ));
    }
    std::fs::read_to_string(path)
}

fn err(line: usize, message: impl std::fmt::Display) -> EngineError {
    EngineError::InvalidInput(format!("line {line}: {message}"))
}

/// Parses the text of a Matrix Market coordinate file.
pub fn parse(text: &str) -> Result<Coordinate, EngineError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines
        .next()
        .ok_or_else(|| err(1, "empty file (expected a %%MatrixMarket header)"))?;
    let words: Vec<String> = header
        .split_whitespace()
        .map(|w| w.to_ascii_lowercase())
        .collect();
    if words.first().map(String::as_str) != Some("%%matrixmarket") || words.len() != 5 {
        return Err(err(
            1,
            "expected the header `%%MatrixMarket matrix coordinate real general` (or symmetric)",
        ));
    }
    if words[1] != "matrix" {
        return Err(err(
            1,
            format!("object `{}`: only `matrix` is read", words[1]),
        ));
    }
    if words[2] != "coordinate" {
        return Err(err(
            1,
            format!(
                "format `{}`: only sparse `coordinate` files are read",
                words[2]
            ),
        ));
    }
    if !(words[3] == "real" || words[3] == "integer") {
        return Err(err(
            1,
            format!(
                "field `{}`: only `real` (or `integer`) values are read",
                words[3]
            ),
        ));
    }
    let symmetry = match words[4].as_str() {
        "general" => Symmetry::General,
        "symmetric" => Symmetry::Symmetric,
        other => {
            return Err(err(
                1,
                format!("symmetry `{other}`: only `general` and `symmetric` are read"),
            ))
        }
    };
    let mut data = lines.filter(|(_, l)| {
        let t = l.trim();
        !(t.is_empty() || t.starts_with('%'))
    });
    let (size_line, size) = data
        .next()
        .ok_or_else(|| err(2, "missing the size line `rows columns entries`"))?;
    let size: Vec<&str> = size.split_whitespace().collect();
    let parse_count = |w: &str, what: &str| {
        w.parse::<usize>().map_err(|_| {
            err(
                size_line,
                format!("{what} `{w}` is not a non-negative integer"),
            )
        })
    };
    if size.len() != 3 {
        return Err(err(
            size_line,
            format!(
                "expected `rows columns entries` (3 integers), got {} values",
                size.len()
            ),
        ));
    }
    let rows = parse_count(size[0], "rows")?;
    let cols = parse_count(size[1], "columns")?;
    let count = parse_count(size[2], "entries")?;
    if symmetry == Symmetry::Symmetric && rows != cols {
        return Err(err(
            size_line,
            format!("a symmetric matrix must be square, got {rows} x {cols}"),
        ));
    }
    if rows.max(cols) > MAX_DIM {
        return Err(err(
            size_line,
            format!("{rows} x {cols} is larger than the {MAX_DIM} rows a matrix file may have"),
        ));
    }
    // Each entry takes a line of at least 6 bytes (`1 1 1\n`): no more room is reserved
    // than the text can fill, whatever the size line declares.
    let room = count.min(text.len() / 6 + 1);
    let mut entries = Vec::with_capacity(if symmetry == Symmetry::Symmetric {
        2 * room
    } else {
        room
    });
    let (mut lower, mut upper) = (None, None);
    let mut read = 0usize;
    for (line, text) in data {
        read += 1;
        if read > count {
            return Err(err(
                line,
                format!("more entries than the {count} the size line declares"),
            ));
        }
        let w: Vec<&str> = text.split_whitespace().collect();
        if w.len() != 3 {
            return Err(err(
                line,
                format!("expected `row column value`, got {} values", w.len()),
            ));
        }
        let index = |s: &str, what: &str, bound: usize| -> Result<usize, EngineError> {
            match s.parse::<usize>() {
                Ok(i) if (1..=bound).contains(&i) => Ok(i - 1),
                _ => Err(err(
                    line,
                    format!("{what} index `{s}` is not in 1..={bound}"),
                )),
            }
        };
        let i = index(w[0], "row", rows)?;
        let j = index(w[1], "column", cols)?;
        let v: f64 = w[2]
            .parse()
            .map_err(|_| err(line, format!("value `{}` is not a number", w[2])))?;
        if !v.is_finite() {
            return Err(err(line, format!("value `{}` is not finite", w[2])));
        }
        entries.push((i, j, v));
        if symmetry == Symmetry::Symmetric && i != j {
            if i > j {
                lower.get_or_insert(line);
            } else {
                upper.get_or_insert(line);
            }
            entries.push((j, i, v));
        }
    }
    if read < count {
        return Err(EngineError::InvalidInput(format!(
            "{read} entries, but the size line (line {size_line}) declares {count}"
        )));
    }
    if let (Some(l), Some(u)) = (lower, upper) {
        return Err(err(
            l.max(u),
            format!(
                "a symmetric file lists one triangle, but this one has entries below (line {l}) \
                 and above (line {u}) the diagonal"
            ),
        ));
    }
    Ok(Coordinate {
        rows,
        cols,
        symmetry,
        entries,
    })
}

impl Coordinate {
    /// The square sparse matrix (repeated entries summed).
    pub fn to_matrix(&self) -> Result<SparseMatrix, EngineError> {
        if self.rows != self.cols {
            return Err(EngineError::InvalidInput(format!(
                "expected a square matrix, got {} x {}",
                self.rows, self.cols
            )));
        }
        SparseMatrix::from_triplets(self.rows, &self.entries)
    }
}

/// Writes a square sparse matrix as a Matrix Market file (`general`, 17 significant
/// digits, so a round trip is exact).
pub fn write(matrix: &SparseMatrix) -> String {
    let mut out = String::from("%%MatrixMarket matrix coordinate real general\n");
    out.push_str(&format!(
        "{} {} {}\n",
        matrix.dim(),
        matrix.dim(),
        matrix.nnz()
    ));
    for (i, j, v) in matrix.triplets() {
        out.push_str(&format!("{} {} {:.17e}\n", i + 1, j + 1, v));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_general_and_symmetric_files() {
        let general = "%%MatrixMarket matrix coordinate real general\n% a comment\n2 2 3\n1 1 2.0\n2 1 -1\n2 2 1e0\n";
        let m = parse(general).unwrap().to_matrix().unwrap();
        assert_eq!(m.get(0, 0), 2.0);
        assert_eq!(m.get(1, 0), -1.0);
        assert_eq!(m.get(0, 1), 0.0);
        let sym = "%%MatrixMarket matrix coordinate real symmetric\n3 3 3\n1 1 2\n2 1 -1\n3 3 4\n";
        let m = parse(sym).unwrap().to_matrix().unwrap();
        assert_eq!((m.get(0, 1), m.get(1, 0), m.get(2, 2)), (-1.0, -1.0, 4.0));
        assert_eq!(m.nnz(), 4);
        // Upper triangle only is accepted too; repeated entries are summed.
        let upper =
            "%%MatrixMarket matrix coordinate integer symmetric\n2 2 3\n1 2 3\n1 2 1\n2 2 5\n";
        let m = parse(upper).unwrap().to_matrix().unwrap();
        assert_eq!((m.get(0, 1), m.get(1, 0)), (4.0, 4.0));
    }

    #[test]
    fn a_declared_count_reserves_no_more_than_the_text_holds() {
        let c = parse("%%MatrixMarket matrix coordinate real general\n3 3 4000000000\n1 1 1\n");
        assert!(
            matches!(c, Err(EngineError::InvalidInput(m)) if m.contains("declares 4000000000"))
        );
    }

    #[test]
    fn only_regular_files_are_read() {
        let e = read_text(std::path::Path::new("/dev/null")).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(read_text(std::path::Path::new(".")).is_err());
    }

    #[test]
    fn round_trip_is_exact() {
        let m =
            SparseMatrix::from_triplets(3, &[(0, 0, 1.0 / 3.0), (2, 1, -7.25e-13), (1, 2, 1e300)])
                .unwrap();
        let back = parse(&write(&m)).unwrap().to_matrix().unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn errors_name_the_line() {
        let e = |t: &str| match parse(t) {
            Err(EngineError::InvalidInput(m)) => m,
            other => panic!("{t}: {other:?}"),
        };
        let h = "%%MatrixMarket matrix coordinate real general\n";
        assert!(e("").contains("line 1"));
        assert!(e("%%MatrixMarket matrix array real general\n2 2\n").contains("coordinate"));
        assert!(e("%%MatrixMarket matrix coordinate complex general\n").contains("real"));
        assert!(e("%%MatrixMarket matrix coordinate real hermitian\n").contains("symmetry"));
        assert!(e(&format!("{h}2 2\n")).starts_with("line 2:"));
        assert!(e(&format!("{h}2 2 1\n3 1 1.0\n")).starts_with("line 3: row index `3`"));
        assert!(e(&format!("{h}2 2 1\n1 0 1.0\n")).contains("column index `0`"));
        assert!(e(&format!("{h}2 2 1\n1 1 abc\n")).contains("not a number"));
        assert!(e(&format!("{h}2 2 2\n1 1 1\n\n2 2 nan\n"))
            .starts_with("line 5: value `nan` is not finite"));
        assert!(e(&format!("{h}2 2 1\n1 1 inf\n")).contains("not finite"));
        assert!(e(&format!("{h}2 2 2\n1 1 1\n")).contains("declares 2"));
        assert!(e(&format!("{h}2 2 1\n1 1 1\n2 2 1\n")).starts_with("line 4: more entries"));
        assert!(e(&format!("{h}2 2 1\n1 1\n")).contains("row column value"));
        let both = "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n2 1 1\n1 2 1\n";
        assert!(e(both).contains("below (line 3) and above (line 4)"));
        assert!(e(&format!("{h}1000000000 1000000000 1\n1 1 1\n"))
            .starts_with("line 2: 1000000000 x 1000000000 is larger than the 10000000 rows"));
        let rect = "%%MatrixMarket matrix coordinate real general\n2 3 0\n";
        assert!(parse(rect).unwrap().to_matrix().is_err());
    }
}

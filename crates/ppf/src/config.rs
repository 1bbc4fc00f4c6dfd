//! The TOML description of a design input ([`Setup`]): the plant, the controller gain and
//! the excitation levels. Unknown keys are refused; every error is one line.
//!
//! ```toml
//! [plant]            # m1 and k3 required; k1 (+ optional k2) or k_t; zeta optional
//! m1 = 0.093         # kg
//! k_t = 270.27       # N/m
//! k3 = 2e8           # N/m^3
//! zeta = 0.01        # modal damping ratio of the primary (default 0)
//!
//! [controller]
//! g1 = 39000         # feedback gain
//!
//! [excitation]       # optional
//! levels = [0.004, 0.0165]   # F_d in N
//! ```

use std::path::Path;

use crate::error::PpfError;
use crate::model::Setup;

/// Parses a TOML design input. Errors give the line and column and name the key.
pub fn parse(text: &str) -> Result<Setup, PpfError> {
    toml::from_str(text).map_err(|e| PpfError::Config(toml_error_message(text, &e)))
}

/// A TOML error of `text` as one line, `line L, column C: message` (1-based; the column
/// counts characters), or the message alone when the error has no position. Shared by
/// every TOML file the project reads.
pub fn toml_error_message(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => {
            let (line, column) = line_and_column(text, span.start);
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

/// The 1-based line and column (in characters) of byte offset `at` in `text`; an offset
/// inside a character counts as that character, one past the end as after the last.
fn line_and_column(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}

/// Reads and parses the TOML design input at `path`; errors start with the path.
pub fn load(path: &Path) -> Result<Setup, PpfError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| PpfError::Config(format!("{}: {e}", path.display())))?;
    parse(&text).map_err(|e| PpfError::Config(format!("{}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE1: &str = r#"
[plant]
m1 = 0.093
k_t = 270.27
k3 = 2e8
zeta = 0.01

[controller]
g1 = 39000

[excitation]
levels = [0.004, 0.008, 0.012, 0.0165, 0.020, 0.023, 0.027]
"#;

    #[test]
    fn table1_as_toml_is_the_built_in_default() {
        assert_eq!(parse(TABLE1).unwrap(), Setup::table1());
    }

    #[test]
    fn k1_and_k2_add_up() {
        let s = parse("[plant]\nm1 = 1\nk1 = 3\nk2 = 1\nk3 = 5\n[controller]\ng1 = 1\n").unwrap();
        assert_eq!((s.plant.k_t(), s.plant.zeta), (4.0, 0.0));
        assert!(s.excitation.levels.is_empty());
    }

    fn error(text: &str) -> String {
        let e = parse(text).unwrap_err().to_string();
        assert!(!e.contains('\n'), "multi-line error: {e}");
        e
    }

    #[test]
    fn errors_are_one_line_and_name_the_key() {
        let e = error(&TABLE1.replace("zeta = 0.01", "zeta = 0.01\ncolour = 3"));
        assert!(e.contains("line 7") && e.contains("colour"), "{e}");
        let e = error(&TABLE1.replace("m1 = 0.093", "m1 = -0.093"));
        assert!(e.contains("plant.m1: must be positive"), "{e}");
        let e = error(&TABLE1.replace("m1 = 0.093", "m1 = nan"));
        assert!(e.contains("plant.m1: must be a finite number"), "{e}");
        let e = error(&TABLE1.replace("k3 = 2e8", ""));
        assert!(e.contains("k3"), "{e}");
        let e = error(&TABLE1.replace("k_t = 270.27", "k_t = 270.27\nk1 = 200"));
        assert!(e.contains("not both"), "{e}");
        let e = error(&TABLE1.replace("0.0165", "-0.0165"));
        assert!(e.contains("excitation.levels[3]"), "{e}");
        let e = error(&TABLE1.replace("g1 = 39000", "g1 = \"strong\""));
        assert!(e.contains("line 9"), "{e}");
        let e = error("[plant\nm1 = 1");
        assert!(e.starts_with("line 1"), "{e}");
    }

    fn toml_error(text: &str) -> String {
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        toml_error_message(text, &e)
    }

    #[test]
    fn toml_errors_give_the_line_and_column_where_they_start() {
        // A duplicate key at the start of line 5: the span starts a line, which counting
        // the lines before it (4) would misreport.
        let e = toml_error("a = 1\nb = 2\nc = 3\nd = 4\na = 5\n");
        assert!(e.starts_with("line 5, column 1: "), "{e}");
        assert!(e.contains("duplicate"), "{e}");
        // Columns count characters: "é" is two bytes. The bad value starts at column 7.
        let e = toml_error("[t]\n\"é\" = @\n");
        assert!(e.starts_with("line 2, column 7: "), "{e}");
        // An error at the very end of the text.
        let e = toml_error("a = ");
        assert!(e.starts_with("line 1, column 5: "), "{e}");
        assert_eq!(line_and_column("ab\ncd", 3), (2, 1));
        assert_eq!(line_and_column("ab\ncd", 99), (2, 3));
        assert_eq!(line_and_column("é", 1), (1, 1));
    }
}

//! The file parsers under mutated input, on stable (the cargo-fuzz targets in `fuzz/` run
//! the same invariants under libFuzzer): the shipped example files with numbers replaced
//! by extreme or non-finite values, lines dropped, duplicated or cut, and bytes inserted:
//! design, system and structure files (beam and matrices) and Matrix Market files.
//! Never a panic or an abort (a size line of 10^9 rows); an accepted file gives valid
//! data; a refusal is one line naming the line or the key.

use proptest::prelude::*;

const DESIGN: &str = include_str!("../examples/test_bed.toml");
const SYSTEM: &str = include_str!("../examples/two_dof_duffing.toml");
const BEAM: &str = include_str!("../examples/testbed_beam.toml");
const CHAIN: &str = include_str!("../examples/two_mode_chain.toml");
/// A symmetric Matrix Market file with a comment, as finite-element codes write them.
const MTX: &str = "%%MatrixMarket matrix coordinate real symmetric\n% a 3-DOF chain\n3 3 5\n1 1 2.0\n2 1 -1.0\n2 2 2.0\n3 2 -1.0\n3 3 1.0\n";

/// Values a number may be replaced with.
const VALUES: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "0.5",
    "2",
    "1e9",
    "\"1\"",
    "[]",
    "[1.0]",
    "{}",
    "true",
    "9999999999999999999",
];

/// One edit of a text.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the `n`-th number-like token by `VALUES[v]`.
    Number(usize, usize),
    DropLine(usize),
    DuplicateLine(usize),
    Truncate(usize),
    Insert(usize, String),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (0..64usize, 0..VALUES.len()).prop_map(|(n, v)| Edit::Number(n, v)),
        1 => (0..64usize).prop_map(Edit::DropLine),
        1 => (0..64usize).prop_map(Edit::DuplicateLine),
        1 => (0..2048usize).prop_map(Edit::Truncate),
        1 => (0..2048usize, "[\\[\\]{}=,.\"a-z0-9 \n-]{1,12}").prop_map(|(i, s)| Edit::Insert(i, s)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    for e in edits {
        t = match e {
            Edit::Number(n, v) => {
                let bytes = t.as_bytes();
                let starts: Vec<usize> = (0..bytes.len())
                    .filter(|&i| {
                        bytes[i].is_ascii_digit()
                            && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric())
                    })
                    .collect();
                if starts.is_empty() {
                    t
                } else {
                    let s = starts[n % starts.len()];
                    let mut end = s;
                    while end < bytes.len()
                        && (bytes[end].is_ascii_alphanumeric() || b".-+".contains(&bytes[end]))
                    {
                        end += 1;
                    }
                    format!("{}{}{}", &t[..s], VALUES[*v], &t[end..])
                }
            }
            Edit::DropLine(i) | Edit::DuplicateLine(i) => {
                let mut lines: Vec<&str> = t.lines().collect();
                if !lines.is_empty() {
                    let k = i % lines.len();
                    if matches!(e, Edit::DropLine(_)) {
                        lines.remove(k);
                    } else {
                        lines.insert(k, lines[k]);
                    }
                }
                lines.join("\n")
            }
            Edit::Truncate(i) => {
                let mut k = i % (t.len() + 1);
                while !t.is_char_boundary(k) {
                    k -= 1;
                }
                t[..k].to_string()
            }
            Edit::Insert(i, s) => {
                let mut k = i % (t.len() + 1);
                while !t.is_char_boundary(k) {
                    k -= 1;
                }
                format!("{}{s}{}", &t[..k], &t[k..])
            }
        };
    }
    t
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn design_files(edits in prop::collection::vec(edit(), 1..4)) {
        let text = apply(DESIGN, &edits);
        match nppf_ppf::config::parse(&text) {
            Ok(setup) => {
                let p = &setup.plant;
                for v in [p.m1, p.k_t(), p.k3, p.zeta, setup.controller.g1] {
                    prop_assert!(v.is_finite(), "{text}");
                }
                prop_assert!(p.m1 > 0.0 && p.k_t() > 0.0 && p.k3 > 0.0 && p.zeta >= 0.0);
                prop_assert!(setup.excitation.levels.iter().all(|f| f.is_finite() && *f > 0.0));
            }
            Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
        }
    }

    #[test]
    fn system_files(edits in prop::collection::vec(edit(), 1..4)) {
        let text = apply(SYSTEM, &edits);
        match nppf::system_file::parse(&text) {
            Ok(loaded) => {
                let s = &loaded.system;
                prop_assert!(s.dofs() > 0);
                prop_assert!(s.mass().iter().all(|v| v.is_finite()));
                prop_assert!(s.mass().nrows() == s.dofs() && s.mass().ncols() == s.dofs());
                // Positive definite mass: its Cholesky factor exists.
                prop_assert!(s.mass().clone().cholesky().is_some(), "{text}");
            }
            Err(e) => {
                let m = format!("{e:#}");
                prop_assert!(!m.trim().is_empty());
                prop_assert!(m.lines().count() <= 1 || m.contains("TOML"), "{m}");
            }
        }
    }

    #[test]
    fn structure_files(edits in prop::collection::vec(edit(), 1..4), beam in any::<bool>()) {
        let text = apply(if beam { BEAM } else { CHAIN }, &edits);
        match nppf_structure::file::parse(&text, std::path::Path::new(".")) {
            Ok(s) => {
                prop_assert!(s.dofs() > 0 && s.dofs() <= nppf_structure::file::MAX_DOFS);
                prop_assert!(s.modes.omega.iter().all(|w| w.is_finite() && *w >= 0.0), "{text}");
                prop_assert!(s.modes.shapes.iter().all(|v| v.is_finite()), "{text}");
                prop_assert!(s.levels.iter().all(|f| f.is_finite() && *f > 0.0));
            }
            Err(e) => {
                let m = e.to_string();
                prop_assert!(!m.trim().is_empty() && m.lines().count() == 1, "{m}");
                prop_assert!(m.len() < 2000, "{m}");
            }
        }
    }

    #[test]
    fn matrix_market_files(edits in prop::collection::vec(edit(), 1..4)) {
        let text = apply(MTX, &edits);
        match nppf_engine::matrix_market::parse(&text) {
            Ok(c) => {
                prop_assert!(c.rows <= nppf_engine::matrix_market::MAX_DIM);
                prop_assert!(c.entries.iter().all(|&(i, j, v)| i < c.rows && j < c.cols && v.is_finite()));
                if let Ok(m) = c.to_matrix() {
                    prop_assert_eq!(m.dim(), c.rows);
                }
            }
            Err(e) => {
                let m = e.to_string();
                prop_assert!(m.lines().count() == 1, "{m}");
                prop_assert!(m.contains("line") || m.contains("entries"), "{m}");
            }
        }
    }
}

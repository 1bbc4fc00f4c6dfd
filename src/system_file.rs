//! The general-system file read by `nppf frf --system FILE.toml` and
//! `nppf simulate --system FILE.toml`:
//! `M q'' + C q' + K q + Σ cubic/polynomial springs = force cos(Ω t)`.
//!
//! ```toml
//! mass = [[1.0, 0.0], [0.0, 1.0]]      # N x N, rows; symmetric positive definite
//! damping = [[0.02, 0.0], [0.0, 0.28]]  # symmetric positive semi-definite
//! stiffness = [[1.0, -0.05], [-0.05, 1.0]] # symmetric positive semi-definite
//! force = [1.0, 0.0]                    # amplitude per DOF of the cos(Omega t) forcing
//! # allow_non_symmetric = true         # optional: gyroscopic / circulatory terms (or a
//! #                                     # feedback loop); the symmetric parts of damping
//! #                                     # and stiffness must still be semi-definite
//!
//! [[cubic]]                             # k r^3, r = q[dof] (grounded) or q[dof] - q[to]
//! dof = 0
//! k = 0.003
//!
//! [[polynomial]]                        # k r^exponent, same r (optional)
//! dof = 1
//! to = 0
//! k = 0.1
//! exponent = 2
//!
//! [analysis]                            # optional; command-line flags override it
//! harmonics = 5                         # nppf frf: H, 1 to 64 (--harmonics)
//! omega = [0.6, 1.5]                    # nppf frf: [start, end] (--omega)
//! output_dof = 0                        # nppf frf and simulate (--output-dof)
//! ```
//!
//! `nppf simulate` reads only `output_dof` from `[analysis]`: its frequencies come from
//! its own `--omega`. The PPF system's flags (`--controller`, `--g`, ...) are refused
//! with `--system`.
//!
//! **Checked when read** (each error starts with the key, e.g. `damping: ...`,
//! `cubic[1].dof: ...`, `analysis.omega: ...`, or for TOML syntax and type errors with
//! the line and column, [`nppf_ppf::config::toml_error_message`]): matrices square, of
//! one size, every entry finite; the mass symmetric positive definite, damping and
//! stiffness symmetric positive semi-definite (no energy source, no negative spring;
//! [`MechanicalSystem::check_passive`]), unless `allow_non_symmetric = true`, when only
//! their symmetric parts must be semi-definite; springs on existing, distinct DOFs with
//! finite coefficients and exponents up to [`MAX_EXPONENT`]; the analysis settings in
//! their ranges.

use std::path::Path;

use anyhow::{bail, Context, Result};
use nppf_engine::nalgebra::DMatrix;
use nppf_engine::system::{MechanicalSystem, NonlinearElement, MAX_EXPONENT};
use nppf_engine::EngineError;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SystemFile {
    mass: Vec<Vec<f64>>,
    damping: Vec<Vec<f64>>,
    stiffness: Vec<Vec<f64>>,
    force: Vec<f64>,
    #[serde(default)]
    cubic: Vec<Spring>,
    #[serde(default)]
    polynomial: Vec<PolynomialSpring>,
    #[serde(default)]
    analysis: AnalysisTable,
    #[serde(default)]
    allow_non_symmetric: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Spring {
    dof: usize,
    to: Option<usize>,
    k: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolynomialSpring {
    dof: usize,
    to: Option<usize>,
    k: f64,
    exponent: u32,
}

/// The largest number of harmonics `nppf frf` accepts (larger H takes minutes).
pub const MAX_HARMONICS: usize = 64;

/// The optional `[analysis]` table as written: `omega` is read as a list so that a
/// wrong length is reported as such.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnalysisTable {
    harmonics: Option<usize>,
    omega: Option<Vec<f64>>,
    output_dof: Option<usize>,
}

/// The optional `[analysis]` table, checked.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Analysis {
    /// Number of harmonics H, in `1..=MAX_HARMONICS`.
    pub harmonics: Option<usize>,
    /// Frequency range `[start, end]`: finite, positive and distinct.
    pub omega: Option<[f64; 2]>,
    /// Output DOF, below the number of DOFs.
    pub output_dof: Option<usize>,
}

impl AnalysisTable {
    fn check(self, dofs: usize) -> Result<Analysis> {
        if let Some(h) = self.harmonics {
            if !(1..=MAX_HARMONICS).contains(&h) {
                bail!("analysis.harmonics: must be from 1 to {MAX_HARMONICS}, got {h}");
            }
        }
        let omega = match self.omega.as_deref() {
            None => None,
            Some(&[a, b]) => {
                if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0) {
                    bail!(
                        "analysis.omega: both values must be positive and finite, got [{}, {}]",
                        num(a),
                        num(b)
                    );
                }
                if a == b {
                    bail!(
                        "analysis.omega: the range [{}, {}] is empty",
                        num(a),
                        num(b)
                    );
                }
                Some([a, b])
            }
            Some(other) => bail!(
                "analysis.omega: expected 2 values [start, end], got {}",
                other.len()
            ),
        };
        if let Some(d) = self.output_dof {
            if d >= dofs {
                bail!(
                    "analysis.output_dof: {d} is out of range (the system has {dofs} DOFs, counted from 0)"
                );
            }
        }
        Ok(Analysis {
            harmonics: self.harmonics,
            omega,
            output_dof: self.output_dof,
        })
    }
}

fn num(x: f64) -> String {
    crate::commands::num(x)
}

/// A system read from a file, with its analysis settings.
pub struct LoadedSystem {
    pub system: MechanicalSystem,
    pub analysis: Analysis,
}

fn matrix(name: &str, rows: &[Vec<f64>]) -> Result<DMatrix<f64>> {
    let n = rows.len();
    if n == 0 {
        bail!("{name}: the matrix is empty");
    }
    if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != n) {
        bail!(
            "{name}: row {i} has {} entries, expected {n} (the matrix must be square)",
            r.len()
        );
    }
    for (i, r) in rows.iter().enumerate() {
        if let Some((j, v)) = r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            bail!("{name}[{i}][{j}]: must be a finite number, got {v}");
        }
    }
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

/// Checks a spring's DOFs, coefficient and exponent against `dofs`, naming `key`
/// (`cubic[0]`, `polynomial[2]`).
fn check_spring(key: &str, dof: usize, to: Option<usize>, k: f64, dofs: usize) -> Result<()> {
    for (field, d) in [("dof", Some(dof)), ("to", to)] {
        if let Some(d) = d.filter(|&d| d >= dofs) {
            bail!(
                "{key}.{field}: {d} is out of range (the system has {dofs} DOFs, counted from 0)"
            );
        }
    }
    if to == Some(dof) {
        bail!("{key}.to: must differ from dof ({dof}); leave it out for a grounded spring");
    }
    if !k.is_finite() {
        bail!("{key}.k: must be a finite number, got {k}");
    }
    Ok(())
}

/// An engine error's message without its kind, so that it starts with the key.
fn engine_message(e: EngineError) -> anyhow::Error {
    match e {
        EngineError::InvalidInput(m) | EngineError::Singular(m) | EngineError::Diverged(m) => {
            anyhow::anyhow!(m)
        }
    }
}

/// Parses and checks a system file's text.
pub fn parse(text: &str) -> Result<LoadedSystem> {
    let file: SystemFile = toml::from_str(text)
        .map_err(|e| anyhow::anyhow!(nppf_ppf::config::toml_error_message(text, &e)))?;
    let mass = matrix("mass", &file.mass)?;
    let damping = matrix("damping", &file.damping)?;
    let stiffness = matrix("stiffness", &file.stiffness)?;
    let n = mass.nrows();
    for (name, m) in [("damping", &damping), ("stiffness", &stiffness)] {
        if m.nrows() != n {
            bail!(
                "{name}: the matrix is {0} x {0}, but mass is {n} x {n}",
                m.nrows()
            );
        }
    }
    if file.force.len() != n {
        bail!(
            "force: expected {n} amplitudes (one per DOF), got {}",
            file.force.len()
        );
    }
    if let Some((i, v)) = file.force.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        bail!("force[{i}]: must be a finite number, got {v}");
    }
    for (i, s) in file.cubic.iter().enumerate() {
        check_spring(&format!("cubic[{i}]"), s.dof, s.to, s.k, n)?;
    }
    for (i, p) in file.polynomial.iter().enumerate() {
        let key = format!("polynomial[{i}]");
        check_spring(&key, p.dof, p.to, p.k, n)?;
        if p.exponent > MAX_EXPONENT {
            bail!(
                "{key}.exponent: must be from 0 to {MAX_EXPONENT}, got {}",
                p.exponent
            );
        }
    }
    let elements = file
        .cubic
        .iter()
        .map(|s| NonlinearElement::cubic(s.dof, s.to, s.k))
        .chain(
            file.polynomial
                .iter()
                .map(|p| NonlinearElement::Polynomial {
                    dof: p.dof,
                    to: p.to,
                    coefficient: p.k,
                    exponent: p.exponent,
                }),
        )
        .collect();
    let system = MechanicalSystem::new(mass, damping, stiffness, file.force, elements)
        .map_err(engine_message)?;
    system
        .check_passive(file.allow_non_symmetric)
        .map_err(engine_message)?;
    let analysis = file.analysis.check(system.dofs())?;
    Ok(LoadedSystem { system, analysis })
}

/// Reads and checks a system file.
pub fn load(path: &Path) -> Result<LoadedSystem> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse(&text).with_context(|| format!("in {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = r#"
allow_non_symmetric = true
mass = [[1.0, 0.0], [0.0, 1.0]]
damping = [[0.02, 0.0], [0.0, 0.28]]
stiffness = [[1.0, -0.05], [-1.0, 1.0]]
force = [1.0, 0.0]

[[cubic]]
dof = 0
k = 0.003

[[cubic]]
dof = 1
to = 0
k = 0.0003

[analysis]
harmonics = 3
omega = [0.6, 1.5]
output_dof = 0
"#;

    #[test]
    fn parses_the_documented_example() {
        let loaded = parse(EXAMPLE).unwrap();
        assert_eq!(loaded.system.dofs(), 2);
        assert_eq!(loaded.system.nonlinear().len(), 2);
        assert_eq!(loaded.analysis.harmonics, Some(3));
        assert_eq!(loaded.system.stiffness()[(1, 0)], -1.0);
    }

    #[test]
    fn errors_name_the_field() {
        let err = |t: &str| format!("{:#}", parse(t).err().expect("must fail"));
        assert!(err(&EXAMPLE.replace("[0.0, 0.28]", "[0.0]")).contains("damping: row 1"));
        assert!(err(&EXAMPLE.replace("output_dof = 0", "output_dof = 2")).contains("output_dof"));
        assert!(err(&EXAMPLE.replace("harmonics = 3", "harmonic = 3")).contains("unknown field"));
        assert!(err(&EXAMPLE.replace("dof = 0\nk", "dof = 5\nk")).contains("out of range"));
        assert!(err(&EXAMPLE.replace("force = [1.0, 0.0]", "force = [1.0]")).contains("force"));
        assert!(err("mass = [[1.0]]\n").contains("missing field"));
        assert!(err("mass = [[1.0]").starts_with("line 1, column "));
        assert!(
            err(&EXAMPLE.replace("[[1.0, 0.0], [0.0, 1.0]]", "[[1.0, 2.0], [2.0, 4.0]]"))
                .contains("singular")
        );
    }

    #[test]
    fn analysis_omega_needs_two_finite_positive_distinct_values() {
        let with = |omega: &str| EXAMPLE.replace("omega = [0.6, 1.5]", omega);
        let err = |omega: &str| format!("{:#}", parse(&with(omega)).err().expect(omega));
        for (omega, needle) in [
            (
                "omega = [0.5, 2, 3]",
                "analysis.omega: expected 2 values [start, end], got 3",
            ),
            (
                "omega = [0.5]",
                "analysis.omega: expected 2 values [start, end], got 1",
            ),
            (
                "omega = []",
                "analysis.omega: expected 2 values [start, end], got 0",
            ),
            (
                "omega = [0.0, 1.5]",
                "analysis.omega: both values must be positive",
            ),
            (
                "omega = [-1.0, 1.5]",
                "analysis.omega: both values must be positive",
            ),
            (
                "omega = [nan, 1.5]",
                "analysis.omega: both values must be positive",
            ),
            (
                "omega = [0.6, inf]",
                "analysis.omega: both values must be positive",
            ),
            (
                "omega = [1.5, 1.5]",
                "analysis.omega: the range [1.5, 1.5] is empty",
            ),
        ] {
            let e = err(omega);
            assert!(e.contains(needle), "{omega}: {e}");
        }
        // A huge value is printed briefly, not with 300 digits.
        let e = err("omega = [-1e300, 1.5]");
        assert!(e.contains("-1.00000e300") && e.len() < 120, "{e}");
        // Integers are numbers too, and a downward range is a range.
        let a = parse(&with("omega = [2, 1]")).unwrap().analysis;
        assert_eq!(a.omega, Some([2.0, 1.0]));
        assert_eq!(parse(EXAMPLE).unwrap().analysis.omega, Some([0.6, 1.5]));
    }

    #[test]
    fn analysis_harmonics_must_be_from_1_to_64() {
        let err = |h: &str| {
            let text = EXAMPLE.replace("harmonics = 3", h);
            format!("{:#}", parse(&text).err().expect(h))
        };
        for h in ["harmonics = 0", "harmonics = 65"] {
            assert!(
                err(h).contains("analysis.harmonics: must be from 1 to 64"),
                "{h}"
            );
        }
        // EXAMPLE starts with an empty line: harmonics is on line 18.
        assert!(
            err("harmonics = -1").starts_with("line 18, column 13"),
            "{}",
            err("harmonics = -1")
        );
        let text = EXAMPLE.replace("harmonics = 3", "harmonics = 64");
        assert_eq!(parse(&text).unwrap().analysis.harmonics, Some(64));
    }

    #[test]
    fn physically_invalid_systems_are_refused_naming_the_key() {
        let sym = EXAMPLE.replace("allow_non_symmetric = true\n", "").replace(
            "[[1.0, -0.05], [-1.0, 1.0]]",
            "[[1.0, -0.05], [-0.05, 1.0]]",
        );
        assert!(parse(&sym).is_ok());
        let err = |from: &str, to: &str| {
            let text = sym.replace(from, to);
            assert_ne!(text, sym, "{from}");
            format!("{:#}", parse(&text).err().expect(to))
        };
        for (from, to, needle) in [
            ("mass = [[1.0, 0.0], [0.0, 1.0]]", "mass = [[-1.0, 0.0], [0.0, -1.0]]", "mass: must be positive definite, but has the eigenvalue -1 "),
            ("mass = [[1.0, 0.0], [0.0, 1.0]]", "mass = [[1.0, 0.3], [0.0, 1.0]]", "mass: must be symmetric, but [0][1] = 0.3 and [1][0] = 0"),
            ("[0.0, 0.28]", "[0.0, -0.28]", "damping: must be positive semi-definite, but has the eigenvalue -0.28 (an energy source)"),
            ("[-0.05, 1.0]]", "[-0.05, -1.0]]", "stiffness: must be positive semi-definite"),
            ("[-0.05, 1.0]]", "[-1.0, 1.0]]", "stiffness: must be symmetric, but [0][1] = -0.05 and [1][0] = -1 (set allow_non_symmetric"),
            ("[0.0, 0.28]", "[0.0, inf]", "damping[1][1]: must be a finite number, got inf"),
            ("force = [1.0, 0.0]", "force = [1.0, nan]", "force[1]: must be a finite number, got NaN"),
            ("dof = 1\nto = 0", "dof = 1\nto = 1", "cubic[1].to: must differ from dof"),
            ("dof = 1\nto = 0", "dof = 1\nto = 7", "cubic[1].to: 7 is out of range"),
            ("k = 0.003", "k = -inf", "cubic[0].k: must be a finite number"),
            ("damping = [[0.02, 0.0], [0.0, 0.28]]", "damping = [[0.02]]", "damping: the matrix is 1 x 1, but mass is 2 x 2"),
        ] {
            let e = err(from, to);
            assert!(e.starts_with(needle), "{to}: {e}");
        }
        let poly = format!("{sym}\n[[polynomial]]\ndof = 0\nk = 1.0\nexponent = 16\n");
        let e = format!("{:#}", parse(&poly).err().unwrap());
        assert!(
            e.starts_with("polynomial[0].exponent: must be from 0 to 15, got 16"),
            "{e}"
        );
    }

    #[test]
    fn toml_errors_report_the_line_where_they_start() {
        // A duplicate key at the start of line 5.
        let text = "mass = [[1.0]]\ndamping = [[0.0]]\nstiffness = [[1.0]]\nforce = [1.0]\nmass = [[2.0]]\n";
        let e = format!("{:#}", parse(text).err().unwrap());
        assert!(e.starts_with("line 5, column 1: "), "{e}");
        assert!(e.contains("duplicate"), "{e}");
    }

    /// Property tests: random matrices (symmetric definite ones, arbitrary ones, entries
    /// from 1e-300 to 1e300, zero, NaN and infinities), forces and springs never panic the
    /// parser; it accepts a system only if it is valid (checked by a second method,
    /// Cholesky) and refuses with a message that starts with the culprit's key.
    mod properties {
        use super::*;
        use proptest::prelude::*;

        /// A TOML float: finite ones in Rust's shortest round-trip form.
        fn toml_float(v: f64) -> String {
            if v.is_nan() {
                "nan".into()
            } else if v.is_infinite() {
                if v > 0.0 { "inf" } else { "-inf" }.into()
            } else {
                format!("{v:?}")
            }
        }

        fn value() -> impl Strategy<Value = f64> {
            prop_oneof![
                4 => -10.0..10.0f64,
                1 => (-300i32..300).prop_map(|e| 10f64.powi(e)),
                1 => (-300i32..300).prop_map(|e| -(10f64.powi(e))),
                1 => Just(0.0),
                1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
            ]
        }

        /// An n x n matrix as rows: arbitrary entries, or B Bᵀ + d I scaled (symmetric
        /// semi-definite or definite), or with a row of the wrong length.
        fn matrix_rows(n: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
            prop_oneof![
                2 => proptest::collection::vec(proptest::collection::vec(value(), n), n),
                3 => (
                    proptest::collection::vec(-2.0..2.0f64, n * n),
                    0.0..1.0f64,
                    -30i32..30
                )
                    .prop_map(move |(b, d, e)| {
                        let scale = 10f64.powi(e);
                        (0..n)
                            .map(|i| {
                                (0..n)
                                    .map(|j| {
                                        let bb: f64 =
                                            (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum();
                                        (bb + if i == j { d } else { 0.0 }) * scale
                                    })
                                    .collect()
                            })
                            .collect()
                    }),
                1 => proptest::collection::vec(proptest::collection::vec(value(), 1..4), n),
            ]
        }

        fn rows_toml(rows: &[Vec<f64>]) -> String {
            let r: Vec<String> = rows
                .iter()
                .map(|r| {
                    let v: Vec<String> = r.iter().map(|&x| toml_float(x)).collect();
                    format!("[{}]", v.join(", "))
                })
                .collect();
            format!("[{}]", r.join(", "))
        }

        fn system_text() -> impl Strategy<Value = String> {
            (1usize..4).prop_flat_map(|n| {
                (
                    matrix_rows(n),
                    matrix_rows(n),
                    matrix_rows(n),
                    proptest::collection::vec(value(), n..n + 2),
                    proptest::collection::vec((0usize..4, proptest::option::of(0usize..4), value()), 0..3),
                    any::<bool>(),
                    proptest::option::of((0usize..70, value(), value())),
                )
                    .prop_map(|(m, c, k, f, springs, skew, analysis)| {
                        let mut t = format!(
                            "allow_non_symmetric = {skew}\nmass = {}\ndamping = {}\nstiffness = {}\nforce = [{}]\n",
                            rows_toml(&m),
                            rows_toml(&c),
                            rows_toml(&k),
                            f.iter().map(|&x| toml_float(x)).collect::<Vec<_>>().join(", ")
                        );
                        for (dof, to, kk) in springs {
                            t += &format!("[[cubic]]\ndof = {dof}\nk = {}\n", toml_float(kk));
                            if let Some(to) = to {
                                t += &format!("to = {to}\n");
                            }
                        }
                        if let Some((h, a, b)) = analysis {
                            t += &format!(
                                "[analysis]\nharmonics = {h}\nomega = [{}, {}]\n",
                                toml_float(a),
                                toml_float(b)
                            );
                        }
                        t
                    })
            })
        }

        const KEYS: [&str; 9] = [
            "mass",
            "damping",
            "stiffness",
            "force",
            "cubic[",
            "polynomial[",
            "analysis.",
            "line ",
            "nonlinear",
        ];

        proptest! {
            #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

            #[test]
            fn the_parser_accepts_valid_systems_or_names_the_culprit(text in system_text()) {
                match parse(&text) {
                    Ok(loaded) => {
                        let sys = &loaded.system;
                        let finite = |m: &DMatrix<f64>| m.iter().all(|v| v.is_finite());
                        prop_assert!(finite(sys.mass()) && finite(sys.damping()) && finite(sys.stiffness()));
                        prop_assert!(sys.forcing().iter().all(|v| v.is_finite()));
                        // Positive definite by a second method, scaled against overflow.
                        let m = sys.mass() / sys.mass().amax();
                        prop_assert!(m.clone().cholesky().is_some(), "{text}");
                        prop_assert!((&m - m.transpose()).amax() <= 1e-10);
                        if let Some(o) = loaded.analysis.omega {
                            prop_assert!(o[0] > 0.0 && o[1] > 0.0 && o[0] != o[1]);
                        }
                    }
                    Err(e) => {
                        let e = format!("{e:#}");
                        prop_assert!(KEYS.iter().any(|k| e.starts_with(k)), "{e}\n{text}");
                        prop_assert!(!e.contains('\n') || e.starts_with("line "), "{e}");
                        prop_assert!(e.len() < 400, "{e}");
                    }
                }
            }

            #[test]
            fn arbitrary_text_never_panics(text in "[a-z_\\[\\]=., 0-9\\-\n\"]{0,200}") {
                let _ = parse(&text);
            }
        }
    }
}

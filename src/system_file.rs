//! The general-system file of `nppf frf --system FILE.toml` and `nppf simulate --system`:
//! `M q'' + C q' + K q + Σ cubic/polynomial springs = force cos(Ω t)`.
//!
//! ```toml
//! mass = [[1.0, 0.0], [0.0, 1.0]]      # N x N, rows
//! damping = [[0.02, 0.0], [0.0, 0.28]]
//! stiffness = [[1.0, -0.05], [-1.0, 1.0]]
//! force = [1.0, 0.0]                    # amplitude per DOF of the cos(Omega t) forcing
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
//! harmonics = 5
//! omega = [0.6, 1.5]
//! output_dof = 0
//! ```

use std::path::Path;

use anyhow::{bail, Context, Result};
use nppf_engine::nalgebra::DMatrix;
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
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
    analysis: Analysis,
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

/// The optional `[analysis]` table.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analysis {
    pub harmonics: Option<usize>,
    pub omega: Option<[f64; 2]>,
    pub output_dof: Option<usize>,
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
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

/// Parses and checks a system file's text.
pub fn parse(text: &str) -> Result<LoadedSystem> {
    let file: SystemFile = toml::from_str(text)
        .map_err(|e| anyhow::anyhow!("{}", e.message()).context(describe(&e, text)))?;
    let mass = matrix("mass", &file.mass)?;
    let damping = matrix("damping", &file.damping)?;
    let stiffness = matrix("stiffness", &file.stiffness)?;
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
    let system = MechanicalSystem::new(mass, damping, stiffness, file.force, elements)?;
    if let Some(d) = file.analysis.output_dof {
        if d >= system.dofs() {
            bail!(
                "analysis.output_dof: {d} is out of range (the system has {} DOFs, counted from 0)",
                system.dofs()
            );
        }
    }
    Ok(LoadedSystem {
        system,
        analysis: file.analysis,
    })
}

/// Where in the file a TOML error is, as "line L".
fn describe(e: &toml::de::Error, text: &str) -> String {
    match e.span() {
        Some(span) => format!(
            "line {}",
            text[..span.start.min(text.len())].lines().count().max(1)
        ),
        None => "system file".into(),
    }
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
        assert!(err("mass = [[1.0]").contains("line"));
        assert!(
            err(&EXAMPLE.replace("[[1.0, 0.0], [0.0, 1.0]]", "[[1.0, 2.0], [2.0, 4.0]]"))
                .contains("singular")
        );
    }
}

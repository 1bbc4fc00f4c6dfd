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
//! time_samples = 512                    # nppf frf: AFT samples per period (optional)
//! ```
//!
//! **Other nonlinear elements** (each optional and repeatable, with `dof` and the optional
//! `to` as for `[[cubic]]`, laws in `nppf_engine::elements`; `r` and `r'` are the relative
//! displacement and velocity):
//!
//! ```toml
//! [[saturation]]      # actuator force limit
//! dof = 0
//! k = 0.5             # initial stiffness (> 0)
//! limit = 0.2         # F_max (> 0)
//! shape = "smooth"    # "smooth": F_max tanh(k r / F_max) (default); "hard": clamp(k r, -F_max, F_max)
//!
//! [[gap]]             # clearance / contact spring
//! dof = 0
//! k = 2.0             # contact stiffness (> 0)
//! gap = 0.1           # clearance (>= 0)
//! sides = "both"      # "both": k (|r| - gap) sign(r) beyond the gap (default);
//!                     # "positive": one stop, k (r - gap) for r > gap;
//!                     # "negative": one stop, k (r + gap) for r < -gap
//!
//! [[friction]]        # Coulomb friction regularised: limit tanh(r' / regularisation)
//! dof = 0
//! limit = 0.1         # mu N, the sliding force (> 0)
//! regularisation = 0.01 # epsilon, a velocity (> 0)
//!
//! [[jenkins]]         # elastic dry friction: spring k in series with a slider of limit mu N
//! dof = 0
//! k = 1.0             # spring (> 0)
//! limit = 0.1         # mu N (> 0)
//!
//! [[damper]]          # nonlinear damper
//! dof = 0
//! c = 0.3             # coefficient (> 0)
//! law = "quadratic"   # "quadratic": c |r'| r'; "cubic": c r'^3
//! ```
//!
//! With any element that is not a polynomial (all of these but the cubic damper) the
//! harmonic balance samples the period more finely by default
//! (`nppf_engine::hb::NON_SMOOTH_SAMPLES_PER_SLOT` samples per harmonic slot, a power of
//! two: 256 at `H = 5`); `analysis.time_samples` sets the number (from 8 to 65536, and at
//! least `2H + 2`). A Jenkins element's slider starts at rest at 0 in `nppf simulate`.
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
//! finite coefficients and exponents up to [`MAX_EXPONENT`]; the other elements on
//! existing, distinct DOFs with finite, positive parameters (a non-negative `gap`) and
//! known `shape`, `sides` and `law` names (e.g. `jenkins[0].limit: ...`); the analysis
//! settings in their ranges.

use std::path::Path;

use anyhow::{bail, Context, Result};
use nppf_engine::elements::{
    Damper, DamperLaw, Friction, Gap, GapSides, Jenkins, Saturation, SaturationShape,
};
use nppf_engine::nalgebra::DMatrix;
use nppf_engine::sparse::{modal_damping, SparseMatrix, SparseSystem};
use nppf_engine::system::{MechanicalSystem, NonlinearElement, MAX_EXPONENT};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SystemFile {
    mass: toml::Value,
    damping: toml::Value,
    stiffness: toml::Value,
    force: Vec<f64>,
    #[serde(default)]
    cubic: Vec<Spring>,
    #[serde(default)]
    polynomial: Vec<PolynomialSpring>,
    #[serde(default)]
    saturation: Vec<SaturationEntry>,
    #[serde(default)]
    gap: Vec<GapEntry>,
    #[serde(default)]
    friction: Vec<FrictionEntry>,
    #[serde(default)]
    jenkins: Vec<JenkinsEntry>,
    #[serde(default)]
    damper: Vec<DamperEntry>,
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SaturationEntry {
    dof: usize,
    to: Option<usize>,
    k: f64,
    limit: f64,
    shape: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GapEntry {
    dof: usize,
    to: Option<usize>,
    k: f64,
    gap: f64,
    sides: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrictionEntry {
    dof: usize,
    to: Option<usize>,
    limit: f64,
    regularisation: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JenkinsEntry {
    dof: usize,
    to: Option<usize>,
    k: f64,
    limit: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DamperEntry {
    dof: usize,
    to: Option<usize>,
    c: f64,
    law: String,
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
    time_samples: Option<usize>,
}

/// The range of `analysis.time_samples`.
pub const TIME_SAMPLES: std::ops::RangeInclusive<usize> = 8..=65536;

/// The optional `[analysis]` table, checked.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Analysis {
    /// Number of harmonics H, in `1..=MAX_HARMONICS`.
    pub harmonics: Option<usize>,
    /// Frequency range `[start, end]`: finite, positive and distinct.
    pub omega: Option<[f64; 2]>,
    /// Output DOF, below the number of DOFs.
    pub output_dof: Option<usize>,
    /// AFT samples per period, in [`TIME_SAMPLES`] (the harmonic balance checks it against
    /// `2H + 2`).
    pub time_samples: Option<usize>,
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
        if let Some(ns) = self.time_samples {
            if !TIME_SAMPLES.contains(&ns) {
                bail!(
                    "analysis.time_samples: must be from {} to {}, got {ns}",
                    TIME_SAMPLES.start(),
                    TIME_SAMPLES.end()
                );
            }
            if let Some(h) = self.harmonics.filter(|&h| ns < 2 * h + 2) {
                bail!(
                    "analysis.time_samples: {ns} samples cannot resolve {h} harmonics (need at least {})",
                    2 * h + 2
                );
            }
        }
        Ok(Analysis {
            harmonics: self.harmonics,
            omega,
            output_dof: self.output_dof,
            time_samples: self.time_samples,
        })
    }
}

fn num(x: f64) -> String {
    crate::text::num(x)
}

/// The prefix of a matrix key's string that names an in-memory matrix of a
/// [`SystemSource::Memory`] (`mass = "memory:mass"`) instead of a Matrix Market file.
pub const MEMORY: &str = "memory:";

/// Where a general system comes from: a system file, or (from a library caller such as
/// the Python package) a system file's text whose matrices are given in memory.
#[derive(Debug, Clone)]
pub enum SystemSource {
    /// A system file (TOML); Matrix Market paths relative to its folder.
    File(std::path::PathBuf),
    /// A system file's text; a matrix key's string `"memory:NAME"` takes the matrix
    /// `NAME` of `matrices` (sparse, checked as a Matrix Market file's would be), any other
    /// string is a Matrix Market path relative to the current folder. `name` describes the
    /// system in outputs (`parameters: {"system": NAME}`).
    Memory {
        text: String,
        matrices: Vec<(String, SparseMatrix)>,
        name: String,
    },
}

impl SystemSource {
    /// The CLI's `--system FILE` (clap's value parser).
    pub fn file(path: &str) -> std::result::Result<Self, String> {
        Ok(Self::File(path.into()))
    }

    /// The JSON `parameters` of an output about this system.
    pub fn description(&self) -> serde_json::Value {
        match self {
            Self::File(p) => serde_json::json!({ "system_file": p.display().to_string() }),
            Self::Memory { name, .. } => serde_json::json!({ "system": name }),
        }
    }

    /// Reads and checks the system (dense).
    pub fn load(&self) -> Result<LoadedSystem> {
        match self {
            Self::File(path) => load(path),
            Self::Memory { text, matrices, .. } => parse_in(text, &Base::memory(matrices)),
        }
    }

    /// Reads and checks the system, keeping its matrices sparse.
    pub fn load_sparse(&self) -> Result<LoadedSparse> {
        match self {
            Self::File(path) => load_sparse(path),
            Self::Memory { text, matrices, .. } => parse_sparse(text, &Base::memory(matrices)),
        }
    }
}

/// What a system file's strings are resolved against: its folder for Matrix Market paths,
/// and the in-memory matrices of a [`SystemSource::Memory`].
struct Base<'a> {
    folder: &'a Path,
    memory: &'a [(String, SparseMatrix)],
}

impl<'a> Base<'a> {
    fn folder(folder: &'a Path) -> Self {
        Self {
            folder,
            memory: &[],
        }
    }

    fn memory(memory: &'a [(String, SparseMatrix)]) -> Self {
        Self {
            folder: Path::new("."),
            memory,
        }
    }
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

/// Checks a spring's DOFs and coefficient against `dofs`, naming `key`
/// (`cubic[0]`, `polynomial[2]`).
fn check_spring(key: &str, dof: usize, to: Option<usize>, k: f64, dofs: usize) -> Result<()> {
    check_dofs(key, dof, to, dofs)?;
    if !k.is_finite() {
        bail!("{key}.k: must be a finite number, got {k}");
    }
    Ok(())
}

/// Checks an element's `dof` and `to` against `dofs`, naming `key`.
fn check_dofs(key: &str, dof: usize, to: Option<usize>, dofs: usize) -> Result<()> {
    for (field, d) in [("dof", Some(dof)), ("to", to)] {
        if let Some(d) = d.filter(|&d| d >= dofs) {
            bail!(
                "{key}.{field}: {d} is out of range (the system has {dofs} DOFs, counted from 0)"
            );
        }
    }
    if to == Some(dof) {
        bail!("{key}.to: must differ from dof ({dof}); leave it out for a grounded element");
    }
    Ok(())
}

/// Checks that the parameter `key.field` is finite and positive (or non-negative with
/// `zero_ok`).
fn check_positive(key: &str, field: &str, v: f64, zero_ok: bool) -> Result<()> {
    if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
        let what = if zero_ok { "non-negative" } else { "positive" };
        bail!(
            "{key}.{field}: must be a finite, {what} number, got {}",
            num(v)
        );
    }
    Ok(())
}

/// The variant of a named choice `key.field` among `options` (`(name, value)`), or the
/// default when absent.
fn choice<T: Copy>(
    key: &str,
    field: &str,
    given: Option<&str>,
    options: &[(&str, T)],
) -> Result<T> {
    let Some(name) = given else {
        return Ok(options[0].1);
    };
    match options.iter().find(|(n, _)| *n == name) {
        Some((_, v)) => Ok(*v),
        None => bail!(
            "{key}.{field}: expected {}, got \"{name}\"",
            options
                .iter()
                .map(|(n, _)| format!("\"{n}\""))
                .collect::<Vec<_>>()
                .join(" or ")
        ),
    }
}

/// The elements of the `[[saturation]]`, `[[gap]]`, `[[friction]]`, `[[jenkins]]` and
/// `[[damper]]` tables, checked against `n` DOFs.
fn other_elements(file: &SystemFile, n: usize) -> Result<Vec<NonlinearElement>> {
    let mut out = Vec::new();
    for (i, e) in file.saturation.iter().enumerate() {
        let key = format!("saturation[{i}]");
        check_dofs(&key, e.dof, e.to, n)?;
        check_positive(&key, "k", e.k, false)?;
        check_positive(&key, "limit", e.limit, false)?;
        let shape = choice(
            &key,
            "shape",
            e.shape.as_deref(),
            &[
                ("smooth", SaturationShape::Smooth),
                ("hard", SaturationShape::Hard),
            ],
        )?;
        out.push(NonlinearElement::Saturation {
            dof: e.dof,
            to: e.to,
            law: Saturation {
                stiffness: e.k,
                limit: e.limit,
                shape,
            },
        });
    }
    for (i, e) in file.gap.iter().enumerate() {
        let key = format!("gap[{i}]");
        check_dofs(&key, e.dof, e.to, n)?;
        check_positive(&key, "k", e.k, false)?;
        check_positive(&key, "gap", e.gap, true)?;
        let sides = choice(
            &key,
            "sides",
            e.sides.as_deref(),
            &[
                ("both", GapSides::Both),
                ("positive", GapSides::Positive),
                ("negative", GapSides::Negative),
            ],
        )?;
        out.push(NonlinearElement::Gap {
            dof: e.dof,
            to: e.to,
            law: Gap {
                stiffness: e.k,
                gap: e.gap,
                sides,
            },
        });
    }
    for (i, e) in file.friction.iter().enumerate() {
        let key = format!("friction[{i}]");
        check_dofs(&key, e.dof, e.to, n)?;
        check_positive(&key, "limit", e.limit, false)?;
        check_positive(&key, "regularisation", e.regularisation, false)?;
        out.push(NonlinearElement::Friction {
            dof: e.dof,
            to: e.to,
            law: Friction {
                limit: e.limit,
                regularisation: e.regularisation,
            },
        });
    }
    for (i, e) in file.jenkins.iter().enumerate() {
        let key = format!("jenkins[{i}]");
        check_dofs(&key, e.dof, e.to, n)?;
        check_positive(&key, "k", e.k, false)?;
        check_positive(&key, "limit", e.limit, false)?;
        out.push(NonlinearElement::Jenkins {
            dof: e.dof,
            to: e.to,
            law: Jenkins {
                stiffness: e.k,
                limit: e.limit,
            },
        });
    }
    for (i, e) in file.damper.iter().enumerate() {
        let key = format!("damper[{i}]");
        check_dofs(&key, e.dof, e.to, n)?;
        check_positive(&key, "c", e.c, false)?;
        let law = choice(
            &key,
            "law",
            Some(&e.law),
            &[
                ("quadratic", DamperLaw::Quadratic),
                ("cubic", DamperLaw::Cubic),
            ],
        )?;
        out.push(NonlinearElement::Damper {
            dof: e.dof,
            to: e.to,
            law: Damper {
                coefficient: e.c,
                law,
            },
        });
    }
    Ok(out)
}

/// A matrix key as written: rows, or the path of a Matrix Market file (relative to the
/// system file's folder, `base`).
fn matrix_value(name: &str, value: &toml::Value, base: &Base) -> Result<(SparseMatrix, bool)> {
    match value {
        toml::Value::String(file) if file.starts_with(MEMORY) => base
            .memory
            .iter()
            .find(|(key, _)| key.as_str() == &file[MEMORY.len()..])
            // Not a file: a library caller's matrices leave `--solver auto` to the size.
            .map(|(_, m)| (m.clone(), false))
            .with_context(|| format!("{name}: no in-memory matrix {file:?} was given")),
        toml::Value::String(file) => {
            let path = base.folder.join(file);
            let text = nppf_engine::matrix_market::read_text(&path)
                .with_context(|| format!("{name}: cannot read the Matrix Market file {file}"))?;
            let m = nppf_engine::matrix_market::parse(&text)
                .and_then(|c| c.to_matrix())
                .map_err(|e| {
                    anyhow::anyhow!("{name}: {file}: {}", crate::error::engine_anyhow(e))
                })?;
            Ok((m, true))
        }
        toml::Value::Array(rows) => {
            let mut out = Vec::with_capacity(rows.len());
            for (i, r) in rows.iter().enumerate() {
                let toml::Value::Array(r) = r else {
                    bail!("{name}[{i}]: expected a row (a list of numbers)");
                };
                let mut row = Vec::with_capacity(r.len());
                for (j, v) in r.iter().enumerate() {
                    row.push(match v {
                        toml::Value::Float(x) => *x,
                        toml::Value::Integer(k) => *k as f64,
                        _ => bail!("{name}[{i}][{j}]: expected a number"),
                    });
                }
                out.push(row);
            }
            Ok((
                SparseMatrix::from_dense(&matrix(name, &out)?)
                    .map_err(crate::error::engine_anyhow)?,
                false,
            ))
        }
        _ => bail!(
            "{name}: expected the rows [[...], ...] or the path of a Matrix Market file (a string)"
        ),
    }
}

/// A finite number from TOML, naming `key`.
fn number(key: &str, v: &toml::Value) -> Result<f64> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(k) => *k as f64,
        _ => bail!("{key}: expected a number"),
    };
    if !x.is_finite() {
        bail!("{key}: must be a finite number, got {x}");
    }
    Ok(x)
}

/// The damping key: rows, a Matrix Market file, `{ rayleigh = [a, b] }` (C = aM + bK) or
/// `{ modal = ζ }` / `{ modal = [ζ1, ζ2, ...] }` (every mode, or one ratio per mode).
fn damping_value(
    value: &toml::Value,
    mass: &SparseMatrix,
    stiffness: &SparseMatrix,
    base: &Base,
) -> Result<(SparseMatrix, bool)> {
    let toml::Value::Table(t) = value else {
        return matrix_value("damping", value, base);
    };
    let n = mass.dim();
    if stiffness.dim() != n {
        bail!(
            "stiffness: the matrix is {0} x {0}, but mass is {n} x {n}",
            stiffness.dim()
        );
    }
    let keys: Vec<&String> = t.keys().collect();
    match (keys.as_slice(), t.get("rayleigh"), t.get("modal")) {
        ([_], Some(toml::Value::Array(ab)), None) if ab.len() == 2 => {
            let a = number("damping.rayleigh[0]", &ab[0])?;
            let b = number("damping.rayleigh[1]", &ab[1])?;
            let c = SparseMatrix::combination(a, mass, b, stiffness).map_err(crate::error::engine_anyhow)?;
            Ok((c, false))
        }
        ([_], Some(_), None) => bail!("damping.rayleigh: expected [a, b] (C = a M + b K)"),
        ([_], None, Some(z)) => {
            let zetas = match z {
                toml::Value::Array(list) => list
                    .iter()
                    .enumerate()
                    .map(|(i, v)| number(&format!("damping.modal[{i}]"), v))
                    .collect::<Result<Vec<_>>>()?,
                other => vec![number("damping.modal", other)?],
            };
            let c = modal_damping(mass, stiffness, &zetas)
                .map_err(|e| anyhow::anyhow!("damping.modal: {}", crate::error::engine_anyhow(e)))?;
            Ok((c, false))
        }
        _ => bail!(
            "damping: a table must be {{ rayleigh = [a, b] }} or {{ modal = zeta }} (one key), got {}",
            keys.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// A system file parsed and checked except for the physical checks.
struct Parsed {
    mass: SparseMatrix,
    damping: SparseMatrix,
    stiffness: SparseMatrix,
    force: Vec<f64>,
    elements: Vec<NonlinearElement>,
    allow_non_symmetric: bool,
    analysis: Analysis,
    from_files: bool,
}

/// Parses a system file's text; Matrix Market paths are relative to `base`.
fn parse_parts(text: &str, base: &Base) -> Result<Parsed> {
    let file: SystemFile = toml::from_str(text)
        .map_err(|e| anyhow::anyhow!(nppf_ppf::config::toml_error_message(text, &e)))?;
    let (mass, mass_file) = matrix_value("mass", &file.mass, base)?;
    let (stiffness, stiffness_file) = matrix_value("stiffness", &file.stiffness, base)?;
    let (damping, damping_file) = damping_value(&file.damping, &mass, &stiffness, base)?;
    let n = mass.dim();
    for (name, m) in [("damping", &damping), ("stiffness", &stiffness)] {
        if m.dim() != n {
            bail!(
                "{name}: the matrix is {0} x {0}, but mass is {n} x {n}",
                m.dim()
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
    let others = other_elements(&file, n)?;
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
        .chain(others)
        .collect();
    let analysis = file.analysis.check(n)?;
    Ok(Parsed {
        mass,
        damping,
        stiffness,
        force: file.force,
        elements,
        allow_non_symmetric: file.allow_non_symmetric,
        analysis,
        from_files: mass_file || stiffness_file || damping_file,
    })
}

/// Largest system an analysis that needs the matrices dense takes (`simulate`, `loci`,
/// `frf --solver full` or `--all`): three 2000 x 2000 matrices are 96 MB, and their
/// checks and solves cost `O(N³)`; the condensed balance keeps larger ones sparse.
pub const MAX_DENSE_DOFS: usize = 2000;

/// The dense system with the physical checks ([`MechanicalSystem::check_passive`]),
/// refused above [`MAX_DENSE_DOFS`] before any dense copy is made.
fn dense(p: &Parsed) -> Result<MechanicalSystem> {
    let n = p.mass.dim();
    if n > MAX_DENSE_DOFS {
        bail!(
            "mass: {n} DOFs is more than the {MAX_DENSE_DOFS} of an analysis on dense matrices \
             (simulate, loci, frf --solver full or --all: 8 N^2 bytes per matrix, O(N^3) \
             solves); frf --solver condensed keeps the system sparse"
        );
    }
    let system = MechanicalSystem::new(
        p.mass.to_dense(),
        p.damping.to_dense(),
        p.stiffness.to_dense(),
        p.force.clone(),
        p.elements.clone(),
    )
    .map_err(crate::error::engine_anyhow)?;
    system
        .check_passive(p.allow_non_symmetric)
        .map_err(crate::error::engine_anyhow)?;
    Ok(system)
}

/// Parses and checks a system file's text (Matrix Market paths relative to the current
/// folder).
pub fn parse(text: &str) -> Result<LoadedSystem> {
    parse_in(text, &Base::folder(Path::new(".")))
}

/// Parses and checks a system file's text, Matrix Market paths relative to `base`.
fn parse_in(text: &str, base: &Base) -> Result<LoadedSystem> {
    let p = parse_parts(text, base)?;
    let system = dense(&p)?;
    Ok(LoadedSystem {
        system,
        analysis: p.analysis,
    })
}

/// Reads and checks a system file.
pub fn load(path: &Path) -> Result<LoadedSystem> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse_in(
        &text,
        &Base::folder(path.parent().unwrap_or(Path::new("."))),
    )
    .with_context(|| format!("in {}", path.display()))
}

/// Largest system whose physical checks (definiteness by dense eigenvalues) are done
/// dense when read sparse; above it definiteness is checked by sparse Cholesky factors
/// (`SparseMatrix::cholesky_exists`), since a dense eigenproblem would cost `O(N³)`.
pub const DENSE_CHECK_DOFS: usize = 200;

/// Relative tolerance of the sparse semi-definiteness checks: `A + τ (max|A| / max|M|) M`
/// must have a Cholesky factor, so an eigenvalue of `(A, M)` below `−τ max|A| / max|M|`
/// (a negative spring, an energy source) is refused.
const SEMI_DEFINITE_TOLERANCE: f64 = 1e-8;

/// The physical checks of a large sparse system: `M` positive definite, the symmetric
/// parts of `C` and `K` positive semi-definite to [`SEMI_DEFINITE_TOLERANCE`], each by
/// a sparse Cholesky factor (`SparseMatrix::cholesky_exists`).
fn definite_sparse(p: &Parsed) -> Result<()> {
    if !p.mass.cholesky_exists(0.0, &p.mass) {
        bail!("mass: must be positive definite (its sparse Cholesky factor failed)");
    }
    let largest = |m: &SparseMatrix| m.values().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mass = largest(&p.mass);
    for (name, m, what) in [
        ("stiffness", &p.stiffness, "a negative spring"),
        ("damping", &p.damping, "an energy source"),
    ] {
        let scale = largest(m);
        if scale > 0.0 && !m.cholesky_exists(SEMI_DEFINITE_TOLERANCE * scale / mass, &p.mass) {
            bail!(
                "{name}: must be positive semi-definite ({what}): the sparse Cholesky factor of \
                 its symmetric part + {} (max|{name}| / max|mass|) mass failed",
                num(SEMI_DEFINITE_TOLERANCE)
            );
        }
    }
    Ok(())
}

/// A system read from a file, kept sparse, with its analysis settings.
pub struct LoadedSparse {
    pub system: SparseSystem,
    pub analysis: Analysis,
    /// Some matrix came from a Matrix Market file (in-memory matrices do not count).
    pub from_files: bool,
}

/// Reads and checks a system file, keeping its matrices sparse.
pub fn load_sparse(path: &Path) -> Result<LoadedSparse> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse_sparse(
        &text,
        &Base::folder(path.parent().unwrap_or(Path::new("."))),
    )
    .with_context(|| format!("in {}", path.display()))
}

/// Parses and checks a system file's text, keeping its matrices sparse.
fn parse_sparse(text: &str, base: &Base) -> Result<LoadedSparse> {
    let inner = || -> Result<LoadedSparse> {
        let p = parse_parts(text, base)?;
        let n = p.mass.dim();
        if n <= DENSE_CHECK_DOFS {
            dense(&p)?;
        } else {
            for (name, m, may_skew) in [
                ("mass", &p.mass, false),
                ("stiffness", &p.stiffness, p.allow_non_symmetric),
                ("damping", &p.damping, p.allow_non_symmetric),
            ] {
                if !may_skew && !m.is_symmetric() {
                    let hint = if name == "mass" {
                        ""
                    } else {
                        " (set allow_non_symmetric = true for gyroscopic or circulatory terms)"
                    };
                    bail!("{name}: must be symmetric{hint}");
                }
                let positive = name == "mass";
                if let Some(i) = (0..n).find(|&i| {
                    let d = m.get(i, i);
                    if positive {
                        d <= 0.0
                    } else {
                        d < 0.0
                    }
                }) {
                    bail!(
                        "{name}[{i}][{i}]: a diagonal entry must be {}, got {}",
                        if positive { "positive" } else { "non-negative" },
                        num(m.get(i, i))
                    );
                }
            }
            definite_sparse(&p)?;
        }
        let system = SparseSystem::new(p.mass, p.damping, p.stiffness, p.force, p.elements)
            .map_err(crate::error::engine_anyhow)?;
        Ok(LoadedSparse {
            system,
            analysis: p.analysis,
            from_files: p.from_files,
        })
    };
    inner()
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
            // Rayleigh damping inherits a non-symmetric stiffness: the stiffness is blamed.
            ("damping = [[0.02, 0.0], [0.0, 0.28]]\nstiffness = [[1.0, -0.05], [-0.05, 1.0]]", "damping = { rayleigh = [0.01, 0.01] }\nstiffness = [[1.0, -0.05], [-1.5, 1.0]]", "stiffness: must be symmetric, but [0][1] = -0.05 and [1][0] = -1.5"),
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

    const ELEMENTS: &str = r#"
mass = [[1.0, 0.0], [0.0, 1.0]]
damping = [[0.02, 0.0], [0.0, 0.02]]
stiffness = [[2.0, -1.0], [-1.0, 1.0]]
force = [0.1, 0.0]

[[saturation]]
dof = 0
k = 0.5
limit = 0.2
shape = "hard"

[[gap]]
dof = 1
to = 0
k = 2.0
gap = 0.1
sides = "positive"

[[friction]]
dof = 1
limit = 0.05
regularisation = 0.01

[[jenkins]]
dof = 0
k = 1.0
limit = 0.1

[[damper]]
dof = 0
to = 1
c = 0.3
law = "quadratic"

[analysis]
harmonics = 7
time_samples = 512
"#;

    #[test]
    fn parses_every_element_kind() {
        use nppf_engine::elements::*;
        let loaded = parse(ELEMENTS).unwrap();
        let e = loaded.system.nonlinear();
        assert_eq!(e.len(), 5);
        assert_eq!(loaded.analysis.time_samples, Some(512));
        assert_eq!(loaded.system.internal_states(), 1);
        assert!(matches!(
            e[0],
            NonlinearElement::Saturation { dof: 0, to: None, law: Saturation { stiffness, limit, shape: SaturationShape::Hard } }
                if stiffness == 0.5 && limit == 0.2
        ));
        assert!(matches!(
            e[1],
            NonlinearElement::Gap {
                dof: 1,
                to: Some(0),
                law: Gap {
                    sides: GapSides::Positive,
                    ..
                }
            }
        ));
        assert!(matches!(
            e[2],
            NonlinearElement::Friction { dof: 1, to: None, law: Friction { limit, regularisation } }
                if limit == 0.05 && regularisation == 0.01
        ));
        assert!(
            matches!(e[3], NonlinearElement::Jenkins { dof: 0, law: Jenkins { stiffness, limit }, .. } if stiffness == 1.0 && limit == 0.1)
        );
        assert!(matches!(
            e[4],
            NonlinearElement::Damper {
                dof: 0,
                to: Some(1),
                law: Damper {
                    law: DamperLaw::Quadratic,
                    ..
                }
            }
        ));
        // The defaults: a smooth saturation, a two-sided gap.
        let defaults = ELEMENTS
            .replace("shape = \"hard\"\n", "")
            .replace("sides = \"positive\"\n", "");
        let e = parse(&defaults).unwrap().system.nonlinear().to_vec();
        assert!(matches!(
            e[0],
            NonlinearElement::Saturation {
                law: Saturation {
                    shape: SaturationShape::Smooth,
                    ..
                },
                ..
            }
        ));
        assert!(matches!(
            e[1],
            NonlinearElement::Gap {
                law: Gap {
                    sides: GapSides::Both,
                    ..
                },
                ..
            }
        ));
    }

    #[test]
    fn element_errors_name_the_key() {
        let err = |from: &str, to: &str| {
            let text = ELEMENTS.replace(from, to);
            assert_ne!(text, ELEMENTS, "{from}");
            format!("{:#}", parse(&text).err().expect(to))
        };
        for (from, to, needle) in [
            (
                "k = 0.5",
                "k = -0.5",
                "saturation[0].k: must be a finite, positive number, got -0.5",
            ),
            (
                "limit = 0.2",
                "limit = 0",
                "saturation[0].limit: must be a finite, positive number, got 0",
            ),
            (
                "shape = \"hard\"",
                "shape = \"soft\"",
                "saturation[0].shape: expected \"smooth\" or \"hard\", got \"soft\"",
            ),
            (
                "gap = 0.1",
                "gap = -0.1",
                "gap[0].gap: must be a finite, non-negative number, got -0.1",
            ),
            (
                "k = 2.0\ngap",
                "k = nan\ngap",
                "gap[0].k: must be a finite, positive number, got NaN",
            ),
            (
                "sides = \"positive\"",
                "sides = \"up\"",
                "gap[0].sides: expected \"both\" or \"positive\" or \"negative\", got \"up\"",
            ),
            (
                "dof = 1\nto = 0",
                "dof = 1\nto = 1",
                "gap[0].to: must differ from dof (1)",
            ),
            (
                "limit = 0.05",
                "limit = inf",
                "friction[0].limit: must be a finite, positive number, got inf",
            ),
            (
                "regularisation = 0.01",
                "regularisation = 0.0",
                "friction[0].regularisation: must be a finite, positive number, got 0",
            ),
            (
                "dof = 1\nlimit",
                "dof = 4\nlimit",
                "friction[0].dof: 4 is out of range",
            ),
            (
                "k = 1.0\nlimit = 0.1",
                "k = 1.0\nlimit = -1",
                "jenkins[0].limit: must be a finite, positive number, got -1",
            ),
            (
                "k = 1.0\nlimit = 0.1",
                "k = 0\nlimit = 0.1",
                "jenkins[0].k: must be a finite, positive number, got 0",
            ),
            (
                "c = 0.3",
                "c = -0.3",
                "damper[0].c: must be a finite, positive number, got -0.3",
            ),
            (
                "law = \"quadratic\"",
                "law = \"linear\"",
                "damper[0].law: expected \"quadratic\" or \"cubic\", got \"linear\"",
            ),
            (
                "time_samples = 512",
                "time_samples = 4",
                "analysis.time_samples: must be from 8 to 65536, got 4",
            ),
            (
                "time_samples = 512",
                "time_samples = 10",
                "analysis.time_samples: 10 samples cannot resolve 7 harmonics (need at least 16)",
            ),
        ] {
            let e = err(from, to);
            assert!(e.starts_with(needle), "{to}: {e}");
        }
        // A missing required key and an unknown one.
        let e = err("c = 0.3\n", "");
        assert!(e.contains("missing field `c`"), "{e}");
        let e = err(
            "regularisation = 0.01",
            "regularisation = 0.01\nepsilon = 0.01",
        );
        assert!(e.contains("unknown field `epsilon`"), "{e}");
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

        const KEYS: [&str; 14] = [
            "mass",
            "damping",
            "stiffness",
            "force",
            "cubic[",
            "polynomial[",
            "saturation[",
            "gap[",
            "friction[",
            "jenkins[",
            "damper[",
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

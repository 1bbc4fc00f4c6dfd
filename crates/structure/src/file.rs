//! The structure file (TOML, SI units, every key checked; errors start with the key path,
//! or for TOML syntax and type errors with the line and column).
//!
//! A beam:
//!
//! ```toml
//! [beam]                # Euler-Bernoulli cantilever, clamped at x = 0
//! length = 0.45
//! width = 0.03
//! thickness = 0.003
//! youngs_modulus = 70e9
//! density = 2700
//! elements = 40
//! tip_mass = 0.0274     # kg at the free end (optional, default 0)
//! damping_ratio = 0.01  # modal, every mode (optional, default 0)
//!
//! [actuator]            # transverse force and displacement
//! position = 0.45       # m from the clamp
//! k3 = 2e8              # N/m^3, the cubic stiffness acting there
//!
//! [sensor]              # optional: default collocated with the actuator
//! position = 0.45
//!
//! [controller]          # g1 (eq. 2) or a target g on the targeted mode (eq. 4);
//!                       # not needed by `nppf modes`
//! g1 = 39000
//!
//! [excitation]          # disturbance force amplitudes at the actuator (N)
//! levels = [0.004, 0.0165, 0.027]
//! ```
//!
//! or matrices, inline rows or the path of a Matrix Market file (relative to the file's
//! folder): `mass`, `stiffness`, and either `damping` (a matrix) or `damping_ratio`
//! (modal, every mode), with `[actuator] dof = i` (and `[sensor] dof = j`, from 0) in
//! place of `position`.

use std::path::Path;

use nppf_engine::nalgebra::DMatrix;
use serde::Deserialize;

use crate::beam::{Beam, MAX_ELEMENTS};
use crate::error::StructureError;
use crate::structure::{Gain, Structure};

/// Largest structure given by matrices: as many DOFs as the finest beam
/// ([`MAX_ELEMENTS`] elements), whose modes take about 4 s.
pub const MAX_DOFS: usize = 2 * MAX_ELEMENTS;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    beam: Option<BeamTable>,
    mass: Option<toml::Value>,
    stiffness: Option<toml::Value>,
    damping: Option<toml::Value>,
    damping_ratio: Option<f64>,
    actuator: PointTable,
    sensor: Option<SensorTable>,
    #[serde(default)]
    controller: Option<ControllerTable>,
    #[serde(default)]
    excitation: ExcitationTable,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BeamTable {
    length: f64,
    width: f64,
    thickness: f64,
    youngs_modulus: f64,
    density: f64,
    elements: usize,
    #[serde(default)]
    tip_mass: f64,
    #[serde(default)]
    damping_ratio: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointTable {
    position: Option<f64>,
    dof: Option<usize>,
    k3: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorTable {
    position: Option<f64>,
    dof: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerTable {
    g1: Option<f64>,
    g: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExcitationTable {
    #[serde(default)]
    levels: Vec<f64>,
}

fn bad<T>(m: impl Into<String>) -> Result<T, StructureError> {
    Err(StructureError::invalid(m))
}

/// A matrix key: rows of numbers, or the path of a Matrix Market file relative to `base`.
fn matrix(name: &str, value: &toml::Value, base: &Path) -> Result<DMatrix<f64>, StructureError> {
    match value {
        toml::Value::String(file) => {
            let text = nppf_engine::matrix_market::read_text(&base.join(file)).map_err(|e| {
                StructureError::invalid(format!(
                    "{name}: cannot read the Matrix Market file {file}: {e}"
                ))
            })?;
            let m = nppf_engine::matrix_market::parse(&text)
                .and_then(|c| c.to_matrix())
                .map_err(|e| StructureError::invalid(format!("{name}: {file}: {e}")))?;
            within_budget(name, m.dim())?;
            Ok(m.to_dense())
        }
        toml::Value::Array(rows) => {
            let n = rows.len();
            within_budget(name, n)?;
            if n == 0 {
                return bad(format!("{name}: expected at least one row"));
            }
            let mut m = DMatrix::zeros(n, n);
            for (i, r) in rows.iter().enumerate() {
                let toml::Value::Array(r) = r else {
                    return bad(format!("{name}[{i}]: expected a row (a list of numbers)"));
                };
                if r.len() != n {
                    return bad(format!(
                        "{name}[{i}]: expected {n} entries (a square matrix), got {}",
                        r.len()
                    ));
                }
                for (j, v) in r.iter().enumerate() {
                    m[(i, j)] = match v {
                        toml::Value::Float(x) if x.is_finite() => *x,
                        toml::Value::Integer(k) => *k as f64,
                        _ => return bad(format!("{name}[{i}][{j}]: expected a finite number")),
                    };
                }
            }
            Ok(m)
        }
        _ => bad(format!(
            "{name}: expected the rows [[...], ...] or the path of a Matrix Market file (a string)"
        )),
    }
}

/// A structure is solved dense (every mode, `O(N³)`): at most [`MAX_DOFS`] DOFs.
fn within_budget(name: &str, n: usize) -> Result<(), StructureError> {
    if n > MAX_DOFS {
        return bad(format!(
            "{name}: {n} DOFs is more than the {MAX_DOFS} of a structure file (its modes are \
             computed dense, O(N³) time and 8 N² bytes per matrix); a larger model goes in a \
             system file, solved sparse (nppf frf --system)"
        ));
    }
    Ok(())
}

/// The unit vector of DOF `dof` among `n`, naming `key` when out of range.
fn unit(key: &str, dof: usize, n: usize) -> Result<Vec<f64>, StructureError> {
    if dof >= n {
        return bad(format!(
            "{key}: DOF {dof} is out of range (the structure has {n} DOFs, counted from 0)"
        ));
    }
    let mut v = vec![0.0; n];
    v[dof] = 1.0;
    Ok(v)
}

/// Parses a structure file's text; Matrix Market paths are relative to `base`.
pub fn parse(text: &str, base: &Path) -> Result<Structure, StructureError> {
    let f: File = toml::from_str(text)
        .map_err(|e| StructureError::invalid(nppf_ppf::config::toml_error_message(text, &e)))?;
    let gain = match f.controller.map(|c| (c.g1, c.g)) {
        None => None,
        Some((Some(g1), None)) => Some(Gain::G1(g1)),
        Some((None, Some(g))) => Some(Gain::G(g)),
        _ => return bad("controller: give either g1 or g (a target normalised gain), one of them"),
    };
    let levels = f.excitation.levels;
    let k3 = f.actuator.k3;
    match f.beam {
        Some(b) => {
            for (key, given) in [
                ("mass", f.mass.is_some()),
                ("stiffness", f.stiffness.is_some()),
                ("damping", f.damping.is_some()),
                ("damping_ratio", f.damping_ratio.is_some()),
                ("actuator.dof", f.actuator.dof.is_some()),
                (
                    "sensor.dof",
                    f.sensor.as_ref().is_some_and(|s| s.dof.is_some()),
                ),
            ] {
                if given {
                    return bad(format!(
                        "{key}: not used with [beam] (give positions along the beam, the damping as beam.damping_ratio)"
                    ));
                }
            }
            let beam = Beam::new(
                b.length,
                b.width,
                b.thickness,
                b.youngs_modulus,
                b.density,
                b.elements,
                b.tip_mass,
            )?;
            let Some(xa) = f.actuator.position else {
                return bad("actuator.position: missing (m from the clamp)");
            };
            let xs = match &f.sensor {
                None => xa,
                Some(s) => s
                    .position
                    .ok_or_else(|| StructureError::invalid("sensor.position: missing"))?,
            };
            Structure::from_beam(beam, b.damping_ratio, xa, xs, k3, gain, levels)
        }
        None => {
            let (Some(mv), Some(kv)) = (&f.mass, &f.stiffness) else {
                return bad(
                    "mass: give [beam], or the matrices mass and stiffness (and damping or damping_ratio)",
                );
            };
            let m = matrix("mass", mv, base)?;
            let k = matrix("stiffness", kv, base)?;
            let n = m.nrows();
            if k.nrows() != n {
                return bad(format!(
                    "stiffness: the matrix is {0} x {0}, but mass is {n} x {n}",
                    k.nrows()
                ));
            }
            if f.actuator.position.is_some() {
                return bad("actuator.position: only with [beam]; give actuator.dof");
            }
            let Some(da) = f.actuator.dof else {
                return bad("actuator.dof: missing (the DOF, from 0, where the actuator acts)");
            };
            let b = unit("actuator.dof", da, n)?;
            let c = match &f.sensor {
                None => b.clone(),
                Some(s) => {
                    if s.position.is_some() {
                        return bad("sensor.position: only with [beam]; give sensor.dof");
                    }
                    let Some(ds) = s.dof else {
                        return bad("sensor.dof: missing");
                    };
                    unit("sensor.dof", ds, n)?
                }
            };
            let c_mat =
                match (&f.damping, f.damping_ratio) {
                    (Some(d), None) => matrix("damping", d, base)?,
                    (None, Some(z)) => {
                        if !(z.is_finite() && (0.0..1.0).contains(&z)) {
                            return bad(format!(
                                "damping_ratio: must be in [0, 1), got {}",
                                nppf_engine::text::num(z)
                            ));
                        }
                        return Structure::modally_damped(m, k, z, b, c, k3, gain, levels, None);
                    }
                    (None, None) => DMatrix::zeros(n, n),
                    (Some(_), Some(_)) => return bad(
                        "damping_ratio: give either damping (a matrix) or damping_ratio, not both",
                    ),
                };
            if c_mat.nrows() != n {
                return bad(format!(
                    "damping: the matrix is {0} x {0}, but mass is {n} x {n}",
                    c_mat.nrows()
                ));
            }
            Structure::new(m, c_mat, k, b, c, k3, gain, levels, None)
        }
    }
}

/// Reads a structure file, or `builtin:testbed-beam` ([`crate::testbed::testbed_beam`]);
/// errors start with the path.
pub fn load(path: &Path) -> Result<Structure, StructureError> {
    if path.to_str() == Some(crate::testbed::BUILTIN) {
        return crate::testbed::testbed_beam();
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| StructureError::invalid(format!("{}: {e}", path.display())))?;
    let base = path.parent().unwrap_or(Path::new("."));
    parse(&text, base).map_err(|e| match e {
        StructureError::InvalidInput(m) => {
            StructureError::InvalidInput(format!("{}: {m}", path.display()))
        }
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const BEAM: &str = r#"
[beam]
length = 0.45
width = 0.03
thickness = 0.003
youngs_modulus = 70e9
density = 2700
elements = 10
tip_mass = 0.0274
damping_ratio = 0.01

[actuator]
position = 0.45
k3 = 2e8

[controller]
g1 = 39000

[excitation]
levels = [0.004, 0.0165, 0.027]
"#;

    fn error(text: &str) -> String {
        let e = parse(text, Path::new(".")).unwrap_err().to_string();
        assert!(!e.contains('\n'), "multi-line error: {e}");
        e
    }

    #[test]
    fn the_documented_beam_parses() {
        let s = parse(BEAM, Path::new(".")).unwrap();
        assert_eq!(s.dofs(), 20);
        assert!(s.collocated());
        assert_eq!(s.levels.len(), 3);
        assert_eq!(s.gain, Some(Gain::G1(39000.0)));
        // Modal damping: 1 % in mode 1.
        assert!((s.modes.damping_ratio(0, &s.damping) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn matrices_parse_and_errors_name_the_key() {
        let text =
            "mass = [[1, 0], [0, 1]]\nstiffness = [[2, -1], [-1, 1]]\ndamping_ratio = 0.02\n\
                    [actuator]\ndof = 1\nk3 = 5\n[sensor]\ndof = 0\n[controller]\ng = 0.05\n";
        let s = parse(text, Path::new(".")).unwrap();
        assert_eq!(
            (s.actuator.clone(), s.sensor.clone()),
            (vec![0.0, 1.0], vec![1.0, 0.0])
        );
        assert_eq!(s.gain, Some(Gain::G(0.05)));
        let e = error(&text.replace("dof = 1", "dof = 2"));
        assert!(e.starts_with("actuator.dof: DOF 2 is out of range"), "{e}");
        let e = error(&text.replace("[[2, -1], [-1, 1]]", "[[2, -1], [-1]]"));
        assert!(e.starts_with("stiffness[1]: expected 2 entries"), "{e}");
        let e = error(&text.replace("[[2, -1], [-1, 1]]", "[[2, -1], [-1.5, 1]]"));
        assert!(e.starts_with("stiffness: must be symmetric"), "{e}");
        let e = error(&text.replace("g = 0.05", "g = 0.05\ng1 = 3"));
        assert!(e.starts_with("controller: give either g1 or g"), "{e}");
        let e = error(&text.replace("k3 = 5", "k3 = -5"));
        assert!(
            e.starts_with("actuator.k3: must be a finite positive"),
            "{e}"
        );
        let e = error(&text.replace("damping_ratio = 0.02", "damping_ratio = 0.02\ncolour = 1"));
        assert!(e.starts_with("line 4") && e.contains("colour"), "{e}");
        let e = error(&text.replace(
            "[controller]\ng = 0.05\n",
            "[controller]\ng = 0.05\n[excitation]\nlevels = [0.1, -1]\n",
        ));
        assert!(e.starts_with("excitation.levels[1]"), "{e}");
    }

    #[test]
    fn beam_errors_name_the_key() {
        let e = error(&BEAM.replace("position = 0.45", "position = 0.6"));
        assert!(
            e.starts_with("actuator.position: must be in (0, beam.length"),
            "{e}"
        );
        let e = error(&BEAM.replace("elements = 10", "elements = 0"));
        assert!(e.starts_with("beam.elements"), "{e}");
        let e = error(&BEAM.replace("damping_ratio = 0.01", "damping_ratio = 1.5"));
        assert!(e.starts_with("beam.damping_ratio"), "{e}");
        let e = error(&BEAM.replace("k3 = 2e8", "k3 = 2e8\ndof = 3"));
        assert!(e.starts_with("actuator.dof: not used with [beam]"), "{e}");
        let e = error(&BEAM.replace("density = 2700", ""));
        assert!(e.contains("density"), "{e}");
        // Numbers whose matrices over- or underflow are blamed on the key written, with
        // the value in six digits (they were `mass: every entry must be finite`,
        // `damping: ...` and a rigid-body mode).
        let e = error(&BEAM.replace("length = 0.45", "length = 1e300"));
        assert!(
            e.starts_with("beam.length: must be from") && e.ends_with("got 1.00000e300"),
            "{e}"
        );
        let e = error(&BEAM.replace("density = 2700", "density = 1e-300"));
        assert!(e.starts_with("beam.density: must be from"), "{e}");
        let e = error(&BEAM.replace("tip_mass = 0.0274", "tip_mass = 1e30"));
        assert!(e.starts_with("beam.tip_mass: must be from 0 to"), "{e}");
        // A target g must be in the design's range (g = 1 used to fail as a singular matrix).
        for g in ["1", "2", "0"] {
            let e = error(&BEAM.replace("g1 = 39000", &format!("g = {g}")));
            assert!(e.starts_with("controller.g: must be in (0, 1)"), "{e}");
        }
    }

    #[test]
    fn a_structure_without_a_controller_has_its_modes() {
        let text = BEAM.replace("[controller]\ng1 = 39000\n", "");
        let s = parse(&text, Path::new(".")).unwrap();
        assert_eq!(s.gain, None);
        assert!((s.modes.damping_ratios(&s.damping)[0] - 0.01).abs() < 1e-12);
    }

    #[test]
    fn matrices_above_the_dense_budget_are_refused_before_they_are_built() {
        let dir = std::env::temp_dir().join(format!("nppf-structure-big-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 20 000 diagonal entries: densified, 3.2 GB per matrix.
        let mut big =
            String::from("%%MatrixMarket matrix coordinate real general\n20000 20000 20000\n");
        for i in 1..=20000 {
            big.push_str(&format!("{i} {i} 1\n"));
        }
        std::fs::write(dir.join("m.mtx"), big).unwrap();
        let text = "mass = \"m.mtx\"\nstiffness = \"m.mtx\"\n[actuator]\ndof = 1\nk3 = 5\n";
        let e = parse(text, &dir).unwrap_err().to_string();
        assert!(
            e.starts_with("mass: 20000 DOFs is more than the 2000 of a structure file"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn matrix_market_paths_are_read_relative_to_the_file() {
        let dir = std::env::temp_dir().join(format!("nppf-structure-mm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("k.mtx"),
            "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 2\n2 1 -1\n2 2 1\n",
        )
        .unwrap();
        let text = "mass = [[1, 0], [0, 1]]\nstiffness = \"k.mtx\"\n[actuator]\ndof = 1\nk3 = 5\n[controller]\ng1 = 0.01\n";
        let s = parse(text, &dir).unwrap();
        assert_eq!(s.stiffness[(0, 1)], -1.0);
        assert_eq!(s.stiffness[(1, 0)], -1.0);
        let e = parse(&text.replace("k.mtx", "none.mtx"), &dir)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("stiffness: cannot read the Matrix Market file none.mtx"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

//! `modes`: the natural frequencies of a structure and each mode's modal mass and stiffness
//! referred to the actuator point (`nppf_structure`), with the mass-normalised shapes.

use std::path::{Path, PathBuf};

use nppf_structure::structure::{ModesSummary, Structure};
use serde_json::Value;

use crate::progress::Progress;
use crate::table::Cell;

/// The modes of a structure.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct ModesRequest {
    /// Structure file (a beam or matrices, with the actuator), or builtin:testbed-beam.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE"))]
    pub structure: PathBuf,
}

/// The modes of a [`ModesRequest`]'s structure.
#[derive(Debug, Clone)]
pub struct ModesResult {
    /// The structure as loaded (its modes computed).
    pub structure: Structure,
    /// Every mode's frequency, modal mass and stiffness at the actuator, damping ratio.
    pub summary: ModesSummary,
    pub warnings: Vec<String>,
}

/// Loads a structure file (or `builtin:testbed-beam`), the engine's failures kept as such
/// for the error's kind.
pub fn load_structure(path: &Path) -> anyhow::Result<Structure> {
    if path.as_os_str().is_empty() {
        anyhow::bail!("--structure: give a structure file or builtin:testbed-beam");
    }
    nppf_structure::file::load(path).map_err(structure_error)
}

/// A structure-crate error as an `anyhow` error whose chain holds the engine's or the
/// PPF crate's error (so that [`crate::Error`] tells a failure from a refused input).
pub fn structure_error(e: nppf_structure::StructureError) -> anyhow::Error {
    use nppf_structure::StructureError as E;
    match e {
        E::Engine(e) => anyhow::Error::new(e),
        E::Ppf(e) => anyhow::Error::new(e),
        E::InvalidInput(m) => anyhow::anyhow!(m),
        E::Unstable(m) => anyhow::Error::new(crate::Error::Computation(m)),
    }
}

/// The modes of the structure (section 3's identification at the actuator point, on the
/// model): natural frequencies, `m_r = 1 / (bᵀ φ_r)²`, `k_r = ω_r² m_r`, damping ratios,
/// the static flexibility `cᵀ K⁻¹ b`. Every number is checked finite.
pub fn modes(request: &ModesRequest, progress: &dyn Progress) -> crate::Result<ModesResult> {
    let ((structure, summary), warnings) = crate::progress::run(progress, || {
        let mut stage = crate::progress::Stage::spinner(progress, "modes");
        stage.set_message(format!(
            "{}: every mode, dense",
            request.structure.display()
        ));
        let structure = load_structure(&request.structure)?;
        let summary = structure.modes_summary();
        crate::json::json_text(&summary)?;
        Ok((structure, summary))
    })?;
    Ok(ModesResult {
        structure,
        summary,
        warnings,
    })
}

impl ModesResult {
    /// The object `nppf modes --json` prints (and `modes.json` holds; the CLI writes
    /// [`ModesResult::summary`] itself, to keep the fields' order).
    pub fn to_json(&self) -> Value {
        serde_json::to_value(&self.summary).unwrap_or(Value::Null)
    }

    /// `shapes.csv`: the mass-normalised mode shapes, for a beam at the clamp and every
    /// node (`x_m`, `mode_1`, ...), else one row per DOF (`dof`, `mode_1`, ...).
    pub fn shapes_rows(&self) -> (Vec<String>, Vec<Vec<Cell>>) {
        let (header, rows) = self.structure.shapes_table();
        let rows = rows
            .into_iter()
            .map(|r| r.into_iter().map(Cell::Number).collect())
            .collect();
        (header, rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Silent;

    fn beam() -> ModesResult {
        modes(
            &ModesRequest {
                structure: "builtin:testbed-beam".into(),
            },
            &Silent,
        )
        .unwrap()
    }

    #[test]
    fn modal_stiffness_is_omega_squared_times_modal_mass_and_frequencies_rise() {
        let r = beam();
        let s = &r.summary;
        assert!(!s.natural_frequencies_hz.is_empty());
        for w in s.natural_frequencies_hz.windows(2) {
            assert!(w[0] <= w[1], "{w:?}");
        }
        for (i, f) in s.natural_frequencies_hz.iter().enumerate() {
            if let (Some(m), Some(k)) = (s.modal_mass[i], s.modal_stiffness[i]) {
                let w = 2.0 * std::f64::consts::PI * f;
                assert!((k - w * w * m).abs() <= 1e-9 * k, "mode {}", i + 1);
            }
        }
        let j = r.to_json();
        assert_eq!(j["dofs"], s.dofs);
        let (header, rows) = r.shapes_rows();
        assert_eq!(header.len(), s.natural_frequencies_hz.len() + 1);
        assert!(rows.iter().all(|row| row.len() == header.len()));
    }

    #[test]
    fn one_mass_on_a_spring_has_its_closed_form_mode() {
        // f = sqrt(k/m) / 2 pi, m_r = m (the actuator on the mass), k_r = k, flexibility 1/k.
        let dir = std::env::temp_dir().join(format!("nppf-api-modes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("one.toml");
        std::fs::write(
            &path,
            "mass = [[2.0]]\nstiffness = [[800.0]]\ndamping = [[0.8]]\n[actuator]\ndof = 0\n\
             k3 = 2e8\n[controller]\ng1 = 100\n[excitation]\nlevels = [1e-3]\n",
        )
        .unwrap();
        let r = modes(&ModesRequest { structure: path }, &Silent).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        let s = &r.summary;
        let f = 20.0 / std::f64::consts::TAU;
        assert_eq!(s.dofs, 1);
        assert!((s.natural_frequencies_hz[0] - f).abs() < 1e-12 * f);
        assert!((s.modal_mass[0].unwrap() - 2.0).abs() < 1e-12);
        assert!((s.modal_stiffness[0].unwrap() - 800.0).abs() < 1e-9);
        // zeta = c / (2 sqrt(k m)) = 0.8 / 80.
        assert!((s.damping_ratios[0] - 0.01).abs() < 1e-12);
        assert!((s.static_flexibility_m_per_n.unwrap() - 1.0 / 800.0).abs() < 1e-15);
    }

    #[test]
    fn a_missing_file_or_no_file_is_an_error() {
        let e = modes(&ModesRequest::default(), &Silent).unwrap_err();
        assert_eq!(e.key(), Some("structure"));
        assert!(modes(
            &ModesRequest {
                structure: "/nonexistent/beam.toml".into()
            },
            &Silent
        )
        .is_err());
    }

    #[cfg(feature = "clap")]
    #[test]
    fn the_default_is_what_clap_parses_but_the_required_file() {
        use crate::clap_parse::request;
        assert!(
            request::<ModesRequest>(&[]).is_err(),
            "--structure is required"
        );
        let mut parsed: ModesRequest = request(&["--structure", "beam.toml"]).unwrap();
        assert_eq!(parsed.structure, PathBuf::from("beam.toml"));
        parsed.structure = PathBuf::new();
        assert_eq!(
            format!("{parsed:?}"),
            format!("{:?}", ModesRequest::default())
        );
    }
}

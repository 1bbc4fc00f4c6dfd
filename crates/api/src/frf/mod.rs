//! `frf`: frequency responses by harmonic balance and pseudo-arclength continuation, with
//! the stability of every point and located bifurcations (section 2.4), for the PPF system
//! of eq. (5)-(6) or a general system ([`crate::system_file::SystemSource`]).
//!
//! | file | what |
//! |---|---|
//! | [`problem`] | the system and settings of one response, its largest response |
//! | [`full`] | the full balance: main branch, isola search, JSON and CSV |
//! | [`condensed`] | the condensed balance of a large general system (`solver`) |

pub mod condensed;
pub mod full;
pub mod problem;

use nppf_engine::stability::StabilityMethod;
use serde_json::Value;

pub use condensed::{Condensed, Solver, AUTO_DOFS, REPORT_ALL_DOFS};
pub use full::{BranchKind, Computed, IsolaSearch};
pub use problem::{Maximum, Problem};

use crate::params::PpfArgs;
use crate::progress::Progress;
use crate::system_file::SystemSource;
use crate::table::Cell;

/// The request of [`frf()`]: the PPF system's parameters or a general system, and the
/// analysis settings (`None`: the system file's `[analysis]`, else the default).
#[derive(Debug, Clone, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, default)]
pub struct FrfRequest {
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub ppf: PpfArgs,
    /// A general system file (TOML) instead of the PPF system (the PPF flags are then
    /// refused).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "FILE.toml", value_parser = SystemSource::file)
    )]
    #[serde(skip)]
    pub system: Option<SystemSource>,
    /// Number of harmonics H, 1 to 64 (default 5, or the file's analysis.harmonics).
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub harmonics: Option<usize>,
    /// Frequency range MIN:MAX (default 0.6:1.5, or the file's analysis.omega).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)
    )]
    #[serde(deserialize_with = "crate::params::range_text")]
    pub omega: Option<String>,
    /// DOF whose amplitude is the response (default 0: y1).
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub output_dof: Option<usize>,
    /// Largest continuation step (scaled arclength), from 1e-7 (the smallest step) to 1.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0.1))]
    pub max_step: f64,
    /// Also search for isolas (closed branches the main branch never reaches) at 60 probe
    /// frequencies and report them as further branches. The PPF system: every solution of
    /// its one-term balance (a polynomial), refined. A system file: deflated Newton from
    /// the linear solution scaled (0.1 to 30 times) and shifted in phase, which finds only
    /// the solutions those starts reach; an isola between two probes is missed either way.
    #[cfg_attr(feature = "clap", arg(long))]
    pub all: bool,
    /// Harmonic balance for --system: full (every DOF's harmonics are unknowns), condensed
    /// (only the DOFs with a nonlinear element; the linear ones solved exactly per
    /// harmonic, sparse), or auto: condensed above 8 DOFs or with Matrix Market matrices.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "auto"))]
    pub solver: Solver,
    /// Stability of every point: monodromy (the monodromy matrix integrated along the
    /// orbit), hill (the paper's Hill method: the same answers, dearer), or auto: monodromy,
    /// but Hill's method with a hysteretic (jenkins) element, where the monodromy would cost
    /// more (a stiff or fast linear part), fails, or misses a fold's multiplier +1 (too few
    /// harmonics). With the condensed solver, on its Craig-Bampton model (auto: Hill's).
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "auto"))]
    pub stability: Stability,
}

impl Default for FrfRequest {
    fn default() -> Self {
        Self {
            ppf: PpfArgs::default(),
            system: None,
            harmonics: None,
            omega: None,
            output_dof: None,
            max_step: 0.1,
            all: false,
            solver: Solver::Auto,
            stability: Stability::Auto,
        }
    }
}

/// `stability`: how the stability of every point is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Stability {
    #[default]
    Auto,
    Hill,
    Monodromy,
}

impl From<Stability> for StabilityMethod {
    fn from(s: Stability) -> Self {
        match s {
            Stability::Auto => StabilityMethod::Auto,
            Stability::Hill => StabilityMethod::Hill,
            Stability::Monodromy => StabilityMethod::Monodromy,
        }
    }
}

/// The frequency response of [`frf()`], by the balance the request chose.
pub enum Response {
    /// The full balance: the problem and its branches (main first, then detached).
    Full {
        problem: Problem,
        branches: Vec<Computed>,
    },
    /// The condensed balance of a general system.
    Condensed(Condensed),
}

/// What [`frf()`] returns: the response and the warnings of the call.
pub struct FrfResult {
    pub response: Response,
    pub warnings: Vec<String>,
}

impl FrfResult {
    /// The object `nppf frf --json` prints.
    pub fn to_json(&self) -> Value {
        match &self.response {
            Response::Full { problem, branches } => full::to_json(problem, branches),
            Response::Condensed(c) => c.json(),
        }
    }

    /// The CSV table `branch,omega,stable,max_<dof>...,h1_<dof>...`: header and rows.
    pub fn csv_table(&self) -> (Vec<String>, Vec<Vec<Cell>>) {
        match &self.response {
            Response::Full { problem, branches } => full::csv_table(problem, branches),
            Response::Condensed(c) => c.csv_table(),
        }
    }

    /// Per branch, the harmonic coefficients of every point, point-major, with the number
    /// of harmonic slots `2H + 1` and of DOFs per point: point `i`'s slot `s` of DOF `k`
    /// at `(i * slots + s) * dofs + k` (slot 0 the mean, `2k - 1` the cos(kΩt) and `2k`
    /// the sin(kΩt) coefficient). The condensed balance gives its reported DOFs.
    pub fn coefficients(&self) -> (Vec<Vec<f64>>, usize, usize) {
        match &self.response {
            Response::Full { problem, branches } => {
                let per_branch = branches
                    .iter()
                    .map(|c| {
                        (c.response.points().iter())
                            .flat_map(|p| p.x.iter().copied())
                            .collect()
                    })
                    .collect();
                (per_branch, 2 * problem.harmonics + 1, problem.system.dofs())
            }
            Response::Condensed(c) => {
                let (per_branch, reported) = c.coefficients();
                let slots = (per_branch.first().and_then(|b| b.first()))
                    .map_or(1, |x| x.len() / reported.len().max(1));
                let per_branch = per_branch.iter().map(|b| b.concat()).collect();
                (per_branch, slots, reported.len())
            }
        }
    }
}

/// The frequency response of the request's system (section 2.4): by the condensed balance
/// when `solver` chooses it for a general system, else by the full balance with, under
/// `all`, the isola search (eq. 5-6's one-term polynomial for the PPF system, deflated
/// Newton for a general one).
pub fn frf(request: &FrfRequest, progress: &dyn Progress) -> crate::Result<FrfResult> {
    let (response, warnings) = crate::progress::run(progress, || {
        if let Some(source) = &request.system {
            if let Some(c) = condensed::solve_if_condensed(request, source, progress)? {
                return Ok(Response::Condensed(c));
            }
        }
        let mut problem = Problem::from_args(
            &request.ppf,
            request.system.as_ref(),
            request.harmonics,
            request.omega.as_deref(),
            request.output_dof,
        )?;
        problem.stability = request.stability.into();
        // The options are checked before the isola search's parameters.
        problem.frf_options(request.max_step)?;
        let isolas = match (request.all, &request.system) {
            (false, _) => None,
            (true, Some(_)) => Some(IsolaSearch::General),
            (true, None) => Some(IsolaSearch::Ppf(
                request.ppf.normalised()?,
                request.ppf.control(),
            )),
        };
        let branches = full::solve(&problem, request.max_step, isolas, progress)?;
        Ok(Response::Full { problem, branches })
    })?;
    Ok(FrfResult { response, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear oscillator `q'' + 2ζ q' + q = cos(Ωt)` (`controller none`, δ = 0):
    /// its amplitude is `1 / sqrt((1 - Ω²)² + (2ζΩ)²)` exactly, at every point, and the
    /// peak is at `Ω = sqrt(1 - 2ζ²)` with `1 / (2ζ sqrt(1 - ζ²))`.
    #[test]
    fn the_linear_oscillator_matches_its_closed_form() {
        let zeta = 0.05;
        let request = FrfRequest {
            ppf: PpfArgs {
                controller: Some(crate::params::ControllerArg::None),
                delta: Some(0.0),
                zeta: Some(zeta),
                ..PpfArgs::default()
            },
            harmonics: Some(1),
            ..FrfRequest::default()
        };
        let result = frf(&request, &crate::Silent).unwrap();
        let json = result.to_json();
        let points = json["branches"][0]["points"].as_array().unwrap();
        assert!(points.len() > 10);
        for p in points {
            let w = p["omega"].as_f64().unwrap();
            let exact = 1.0 / ((1.0 - w * w).powi(2) + (2.0 * zeta * w).powi(2)).sqrt();
            approx::assert_relative_eq!(p["amplitude"].as_f64().unwrap(), exact, epsilon = 1e-9);
        }
        let peak = &json["peaks"][0];
        approx::assert_relative_eq!(
            peak["omega"].as_f64().unwrap(),
            (1.0 - 2.0 * zeta * zeta).sqrt(),
            epsilon = 1e-6
        );
        approx::assert_relative_eq!(
            peak["amplitude"].as_f64().unwrap(),
            1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()),
            epsilon = 1e-6
        );
        assert!(result.warnings.is_empty(), "{:?}", result.warnings);
    }

    /// A range below the resonance ends still rising: the call warns (and says where).
    #[test]
    fn a_range_without_the_resonance_warns() {
        let request = FrfRequest {
            omega: Some("0.3:0.6".into()),
            ..FrfRequest::default()
        };
        let result = frf(&request, &crate::Silent).unwrap();
        assert!(
            result
                .warnings
                .iter()
                .any(|w| w.contains("at the range's end, Omega = 0.6")),
            "{:?}",
            result.warnings
        );
    }

    /// Python passes a pair; a bad key is refused with its name.
    #[test]
    fn a_request_reads_pairs_and_refuses_unknown_keys() {
        let r: FrfRequest =
            serde_json::from_str(r#"{"omega": [0.6, 1.5], "g": 0.05, "solver": "full"}"#).unwrap();
        assert_eq!(r.omega.as_deref(), Some("0.6:1.5"));
        assert_eq!(r.ppf.g, Some(0.05));
        assert_eq!(r.solver, Solver::Full);
        let e = serde_json::from_str::<FrfRequest>(r#"{"omegaa": [0.6, 1.5]}"#).unwrap_err();
        assert!(e.to_string().contains("omegaa"), "{e}");
    }

    #[cfg(feature = "clap")]
    #[test]
    fn the_default_request_is_the_clis() {
        let parsed: FrfRequest = crate::clap_parse::request(&[]).unwrap();
        assert_eq!(
            format!("{parsed:?}"),
            format!("{:?}", FrfRequest::default())
        );
    }
}

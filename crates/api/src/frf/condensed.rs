//! `frf` of a general system by the condensed harmonic balance
//! ([`nppf_engine::condensed`]): the choice of solver (`solver`) and the output, in the
//! CSV and JSON layouts of the full balance ([`super::full`]).

use anyhow::{bail, Result};
use nppf_engine::condensed::{self, CondensedBalance, CondensedResponse, Event, StabilityModel};
use nppf_engine::frf::{FrequencyResponse, Peak};
use nppf_engine::hb::{amplitude_h1, max_abs};
use nppf_engine::sparse::SparseSystem;
use nppf_engine::stability::reduced::ReducedOptions;
use serde_json::{json, Value};

use super::full::termination;
use super::problem::Problem;
use super::FrfRequest;
use crate::error::engine_anyhow;
use crate::params::parse_range;
use crate::progress::{Progress, Stage};
use crate::system_file::{SystemSource, MAX_HARMONICS};
use crate::table::Cell;
use crate::text::num;

/// Which harmonic balance `nppf frf --system` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// Every DOF's harmonics are Newton unknowns (dense).
    Full,
    /// Only the harmonics of the DOFs with a nonlinear element; the linear DOFs solved
    /// exactly per harmonic (sparse).
    Condensed,
    /// Condensed above 8 DOFs or with Matrix Market (sparse) matrices, else full.
    #[default]
    Auto,
}

/// Systems with more DOFs than this use the condensed balance under `--solver auto` (the
/// help of [`Solver::Auto`] says 8: a test keeps them equal).
pub const AUTO_DOFS: usize = 8;

/// Systems with at most this many DOFs report every DOF; larger ones the output DOF and
/// the nonlinear DOFs.
pub const REPORT_ALL_DOFS: usize = 100;

/// The condensed response of a general system when `solver` (or `auto`) chooses the
/// condensed balance, checked finite; `None` when the full balance is to be used.
pub fn solve_if_condensed(
    args: &FrfRequest,
    source: &SystemSource,
    sink: &dyn Progress,
) -> Result<Option<Condensed>> {
    if args.solver == Solver::Full {
        return Ok(None);
    }
    if !args.ppf.given().is_empty() {
        // The full path refuses the PPF flags with its message.
        return Ok(None);
    }
    let loaded = source.load_sparse()?;
    let sys = &loaded.system;
    let n = sys.dofs();
    let linear = sys.nonlinear().is_empty();
    if args.solver == Solver::Auto && (linear || args.all || !(n > AUTO_DOFS || loaded.from_files))
    {
        return Ok(None);
    }
    if linear {
        bail!("--solver condensed: the system has no nonlinear element (use --solver full)");
    }
    if args.all {
        bail!("--all: the isola search needs the full balance (--solver full)");
    }
    let omega_flag = args
        .omega
        .as_deref()
        .map(|o| parse_range("--omega", o))
        .transpose()?;
    if let Some(h) = args.harmonics {
        if !(1..=MAX_HARMONICS).contains(&h) {
            bail!("--harmonics: must be from 1 to {MAX_HARMONICS}, got {h}");
        }
    }
    let harmonics = args.harmonics.or(loaded.analysis.harmonics).unwrap_or(5);
    let omega = omega_flag.or(loaded.analysis.omega).unwrap_or([0.6, 1.5]);
    let output_dof = args.output_dof.or(loaded.analysis.output_dof).unwrap_or(0);
    if output_dof >= n {
        bail!(
            "--output-dof: {output_dof} is out of range (the system has {n} DOFs, counted from 0)"
        );
    }
    let mut options = Problem::options(harmonics, omega, args.max_step)?;
    options.hb.time_samples = loaded.analysis.time_samples;
    options.stability = args.stability.into();
    let mut progress = Stage::spinner(sink, "continuation (condensed)");
    let describe = |e: Event<'_>| match e {
        Event::Point(i, p) => format!("point {}, Omega = {}", i + 1, num(p.omega)),
        Event::Stability { done, total } => {
            format!("stability (reduced model): point {done} of {total}")
        }
        Event::Bifurcations => "locating bifurcations".into(),
    };
    let reduced = ReducedOptions::default();
    let response = condensed::frequency_response_observed(sys, &options, reduced, |e| {
        progress.set_message(describe(e))
    })
    .map_err(engine_anyhow)?;
    progress.finish();
    let mut progress = Stage::spinner(sink, "branch switching (condensed)");
    let crossing = condensed::crossing_responses(sys, &options, reduced, &response, |e| {
        progress.set_message(describe(e))
    })
    .map_err(engine_anyhow)?;
    progress.finish();
    let mut reported: Vec<usize> = if n <= REPORT_ALL_DOFS {
        (0..n).collect()
    } else {
        sys.nonlinear_dofs().to_vec()
    };
    if !reported.contains(&output_dof) {
        reported.push(output_dof);
        reported.sort_unstable();
    }
    let branch_point = |from: usize| {
        (response.stability.as_ref()).map_or(f64::NAN, |s| s.bifurcations[from].omega)
    };
    let crossing: Vec<(Option<f64>, CondensedResponse)> = crossing
        .into_iter()
        .map(|(from, r)| (Some(branch_point(from)), r))
        .collect();
    let mut parts = Vec::new();
    for (crosses, response) in std::iter::once((None, response)).chain(crossing) {
        let peaks =
            condensed::peaks(sys, &options, &response.branch, output_dof).map_err(engine_anyhow)?;
        parts.push(Part::new(
            sys,
            &options.hb,
            response,
            peaks,
            &reported,
            output_dof,
            crosses,
        )?);
    }
    for (id, part) in parts.iter().enumerate() {
        let t = &part.response.branch.termination;
        if !t.is_complete() {
            let which = if id == 0 {
                "the branch"
            } else {
                "a crossing branch"
            };
            crate::warn!(
                "warning: {which} is incomplete ({}); the output holds what was computed",
                termination(t)
            );
        }
        if let Some(w) = super::problem::truncation_warning(id, harmonics, part.truncation) {
            crate::warn!("{w}");
        }
        crate::json::ensure_finite(
            (part.response.points().iter())
                .map(|p| ("omega of a point", p.omega))
                .chain((part.recovered.iter().flatten()).map(|&v| ("a harmonic coefficient", v))),
        )?;
    }
    let out = reported
        .iter()
        .position(|&d| d == output_dof)
        .expect("the output DOF is reported");
    Ok(Some(Condensed {
        parts,
        reported,
        out,
        h: harmonics,
        n,
        nonlinear: sys.nonlinear_dofs().to_vec(),
        description: source.description(),
        omega,
    }))
}

/// One branch of a condensed response with the reported DOFs' coefficients recovered at
/// every point.
struct Part {
    response: CondensedResponse,
    peaks: Vec<Peak>,
    /// Per point: coefficients of the reported DOFs (harmonic-major over them).
    recovered: Vec<Vec<f64>>,
    /// Per located bifurcation: the output DOF's coefficients.
    bifurcation_coefficients: Vec<Vec<f64>>,
    /// The largest harmonic-truncation estimate over the reported DOFs' points, and its Ω.
    truncation: Option<(f64, f64)>,
    /// A branch crossing the main one: the Ω of the branch point it crosses at.
    crosses: Option<f64>,
}

impl Part {
    fn new(
        sys: &SparseSystem,
        hb: &nppf_engine::hb::HbOptions,
        response: CondensedResponse,
        peaks: Vec<Peak>,
        reported: &[usize],
        output_dof: usize,
        crosses: Option<f64>,
    ) -> Result<Self> {
        let mut balance = CondensedBalance::new(sys, *hb).map_err(engine_anyhow)?;
        let recovered = response
            .points()
            .iter()
            .map(|p| balance.recover(&p.x, p.omega, reported))
            .collect::<Result<Vec<_>, _>>()
            .map_err(engine_anyhow)?;
        let bifurcation_coefficients = response
            .stability
            .iter()
            .flat_map(|s| &s.bifurcations)
            .map(|b| balance.recover(&b.x, b.omega, &[output_dof]))
            .collect::<Result<Vec<_>, _>>()
            .map_err(engine_anyhow)?;
        let points = recovered.iter().zip(response.points());
        let truncation = super::problem::truncation(
            points.map(|(x, p)| (p.omega, x.as_slice())),
            reported.len(),
            hb.harmonics,
        );
        Ok(Self {
            truncation,
            response,
            peaks,
            recovered,
            bifurcation_coefficients,
            crosses,
        })
    }
}

/// A condensed response: the main branch, then the branches crossing it at its branch
/// points, each with the reported DOFs' coefficients recovered at every point.
pub struct Condensed {
    parts: Vec<Part>,
    reported: Vec<usize>,
    /// Index of the output DOF among the reported ones.
    out: usize,
    h: usize,
    n: usize,
    nonlinear: Vec<usize>,
    /// The `parameters` of the JSON.
    description: Value,
    omega: [f64; 2],
}

impl Condensed {
    /// Per branch and point, the harmonic coefficients of the reported DOFs, slot-major
    /// (slot `s` of the `r`-th reported DOF at `s * reported + r`; slot 0 the mean,
    /// 2k - 1 the cos(kΩt) and 2k the sin(kΩt) coefficient), and the reported DOFs.
    pub fn coefficients(&self) -> (Vec<&[Vec<f64>]>, &[usize]) {
        let per_branch = self.parts.iter().map(|p| p.recovered.as_slice()).collect();
        (per_branch, &self.reported)
    }

    /// What `nppf frf --solver condensed --json` prints.
    pub fn json(&self) -> Value {
        let (nr, h, d) = (self.reported.len(), self.h, self.out);
        let branch = |id: usize, part: &Part| {
            let points: Vec<Value> = (part.recovered.iter())
                .zip(part.response.points())
                .enumerate()
                .map(|(i, (x, p))| {
                    json!({
                        "omega": p.omega,
                        "amplitude": max_abs(x, nr, h, d),
                        "amplitude_h1": amplitude_h1(x, nr, d),
                        "amplitudes": (0..nr).map(|k| max_abs(x, nr, h, k)).collect::<Vec<_>>(),
                        "stable": part.response.stable(i),
                    })
                })
                .collect();
            let t = &part.response.branch.termination;
            json!({
                "id": id,
                "kind": if part.crosses.is_some() { "crossing" } else { "main" },
                "isola": false,
                "complete": t.is_complete(),
                "termination": termination(t),
                "crosses": part.crosses.map(|omega| json!({ "branch": 0, "omega": omega })),
                "truncation": part.truncation.map(|t| t.0),
                "points": points,
            })
        };
        let bifurcations: Vec<Value> = (self.parts.iter().enumerate())
            .flat_map(|(id, part)| {
                (part.response.stability.iter())
                    .flat_map(|s| s.bifurcations.iter().zip(&s.omega_errors))
                    .zip(&part.bifurcation_coefficients)
                    .map(move |((b, err), coefficients)| {
                        json!({
                            "kind": b.kind.name(),
                            "branch": id,
                            "omega": b.omega,
                            "omega_error_estimate": err,
                            "amplitude": max_abs(coefficients, 1, h, 0),
                            "located": b.located,
                            "critical_multipliers": b.critical_multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
                        })
                    })
            })
            .collect();
        let peaks: Vec<Value> = (self.parts.iter().enumerate())
            .flat_map(|(id, part)| {
                (part.peaks.iter()).map(
                    move |p| json!({ "branch": id, "omega": p.omega, "amplitude": p.amplitude }),
                )
            })
            .collect();
        json!({
            "parameters": self.description,
            "solver": "condensed",
            "harmonics": h,
            "output_dof": format!("q{}", self.reported[d]),
            "dofs": self.n,
            "nonlinear_dofs": self.nonlinear.iter().map(|k| format!("q{k}")).collect::<Vec<_>>(),
            "reported_dofs": self.reported.iter().map(|k| format!("q{k}")).collect::<Vec<_>>(),
            "stability_computed": self.parts[0].response.stability.is_some(),
            "stability_method": self.stability_method(),
            "branches": self.parts.iter().enumerate().map(|(id, p)| branch(id, p)).collect::<Vec<_>>(),
            "bifurcations": bifurcations,
            "peaks": peaks,
            "maximum": self.maximum(),
        })
    }

    /// Per branch, the output DOF's response against Ω with its stability and
    /// bifurcations, as a one-DOF [`FrequencyResponse`] (what a plot of the full balance's
    /// branch draws) with the Ω of the branch point a crossing branch crosses at; and the
    /// output DOF's name.
    pub fn output_responses(&self) -> (Vec<(FrequencyResponse, Option<f64>)>, String) {
        let (nr, h, d) = (self.reported.len(), self.h, self.out);
        // The output DOF's coefficients alone (one DOF), points and bifurcations.
        let own = |x: &[f64]| -> Vec<f64> { (0..2 * h + 1).map(|c| x[c * nr + d]).collect() };
        let responses = self.parts.iter().map(|part| {
            let mut branch = part.response.branch.clone();
            for (p, x) in branch.points.iter_mut().zip(&part.recovered) {
                p.x = own(x);
            }
            let (floquet, bifurcations) = match &part.response.stability {
                Some(s) => (
                    s.floquet.clone(),
                    (s.bifurcations.iter())
                        .zip(&part.bifurcation_coefficients)
                        .map(|(b, x)| nppf_engine::bifurcation::Bifurcation {
                            x: x.clone(),
                            ..b.clone()
                        })
                        .collect(),
                ),
                None => (vec![], vec![]),
            };
            let stability = match part.response.stability.as_ref().map(|s| &s.method) {
                Some(
                    StabilityModel::Reduced { floquet, .. } | StabilityModel::Full { floquet },
                ) => *floquet,
                None => nppf_engine::stability::StabilityMethod::Hill,
            };
            let response = FrequencyResponse {
                harmonics: h,
                branch,
                stability,
                floquet,
                bifurcations,
            };
            (response, part.crosses)
        });
        (responses.collect(), format!("q{}", self.reported[d]))
    }

    /// How stability was computed: the reduced models and the error estimate (of the
    /// main branch).
    fn stability_method(&self) -> Value {
        match self.parts[0].response.stability.as_ref() {
            None => Value::Null,
            Some(s) => match &s.method {
                StabilityModel::Reduced {
                    floquet,
                    modes,
                    cutoff,
                    check_modes,
                    check_cutoff,
                } => json!({
                    "method": format!("{}_craig_bampton", floquet.name()),
                    "fixed_interface_modes": modes,
                    "cutoff": cutoff,
                    "check_modes": check_modes,
                    "check_cutoff": check_cutoff,
                    "exponent_error_estimate": s.exponent_error,
                    "flag_disagreements": s.flag_disagreements,
                }),
                StabilityModel::Full { floquet } => {
                    json!({ "method": format!("{}_full", floquet.name()) })
                }
            },
        }
    }

    /// As [`super::frf`]'s `maximum`: the highest peak, or a range end still rising, over
    /// every branch.
    pub fn maximum(&self) -> Value {
        let (nr, h, d) = (self.reported.len(), self.h, self.out);
        let (omega, amplitude, at_end) = (self.parts.iter())
            .flat_map(|part| {
                let points = (part.recovered.iter())
                    .zip(part.response.points())
                    .map(move |(x, p)| (p.omega, max_abs(x, nr, h, d), true));
                (part.peaks.iter())
                    .map(|p| (p.omega, p.amplitude, false))
                    .chain(points)
            })
            .fold((f64::NAN, f64::NEG_INFINITY, false), |a, b| {
                if b.1 > a.1 {
                    b
                } else {
                    a
                }
            });
        let at_range_end = at_end && self.omega.iter().any(|&w| (w - omega).abs() < 1e-12);
        json!({ "omega": omega, "amplitude": amplitude, "at_range_end": at_range_end })
    }

    /// The CSV table `branch,omega,stable,max_<dof>...,h1_<dof>...` over the reported
    /// DOFs, header and rows.
    pub fn csv_table(&self) -> (Vec<String>, Vec<Vec<Cell>>) {
        let (nr, h) = (self.reported.len(), self.h);
        let names: Vec<String> = self.reported.iter().map(|k| format!("q{k}")).collect();
        let header: Vec<String> = ["branch".into(), "omega".into(), "stable".into()]
            .into_iter()
            .chain(names.iter().map(|s| format!("max_{s}")))
            .chain(names.iter().map(|s| format!("h1_{s}")))
            .collect();
        let mut rows: Vec<Vec<Cell>> = Vec::new();
        for (id, part) in self.parts.iter().enumerate() {
            for (i, (x, p)) in part
                .recovered
                .iter()
                .zip(part.response.points())
                .enumerate()
            {
                let stable = part.response.stable(i).map_or(Cell::Empty, Cell::Flag);
                rows.push(
                    [Cell::Number(id as f64), Cell::Number(p.omega), stable]
                        .into_iter()
                        .chain((0..nr).map(|k| Cell::Number(max_abs(x, nr, h, k))))
                        .chain((0..nr).map(|k| Cell::Number(amplitude_h1(x, nr, k))))
                        .collect(),
                );
            }
        }
        (header, rows)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_help_states_the_auto_rule() {
        // Solver::Auto's doc comment (the CLI's help) says "above 8 DOFs".
        assert_eq!(super::AUTO_DOFS, 8);
    }
}

//! The full harmonic balance's frequency response (every DOF's harmonics unknowns):
//! the main branch and, with the isola search, the detached branches; their JSON and CSV.

use anyhow::Result;
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::Termination;
use nppf_engine::deflation::IsolaSearchOptions;
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{amplitude_h1, max_abs};
use nppf_engine::isola::DetachedKind;
use nppf_ppf::model::Normalised;
use nppf_ppf::system::Control;
use serde_json::{json, Value};

use super::problem::{beyond_range_warning, maximum, truncation_warning, Problem};
use crate::error::engine_anyhow;
use crate::progress::{Progress, Stage};
use crate::table::Cell;
use crate::text::num;

/// What a computed branch is.
#[derive(Debug, Clone, PartialEq)]
pub enum BranchKind {
    /// Continued from the linear solution at the start of the range.
    Main,
    /// A closed branch the main branch never reaches.
    Isola,
    /// A branch the main branch never reaches that leaves the range; `start` is how its
    /// first point ended (its last point's is the branch's termination).
    Open { start: Termination, complete: bool },
    /// A branch crossing branch `parent` at its branch point at `omega`
    /// ([`nppf_engine::branching`]).
    Crossing { parent: usize, omega: f64 },
}

impl BranchKind {
    /// `main`, `isola`, `detached` or `crossing`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Main => "main",
            Self::Isola => "isola",
            Self::Open { .. } => "detached",
            Self::Crossing { .. } => "crossing",
        }
    }
}

/// One computed branch with its refined peaks, and every DOF's `max |q|` (computed once,
/// for every output).
pub struct Computed {
    pub kind: BranchKind,
    pub response: FrequencyResponse,
    pub peaks: Vec<nppf_engine::frf::Peak>,
    /// `max_t |q_k(t)|` for every DOF `k`, per branch point.
    pub amplitudes: Vec<Vec<f64>>,
    /// The same per bifurcation.
    pub bifurcation_amplitudes: Vec<Vec<f64>>,
    /// The largest harmonic-truncation estimate over the points and its Ω
    /// ([`super::problem::truncation`]); `None` below 3 harmonics.
    pub truncation: Option<(f64, f64)>,
}

impl Computed {
    fn new(
        problem: &Problem,
        options: &FrfOptions,
        kind: BranchKind,
        response: FrequencyResponse,
    ) -> Result<Self> {
        let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
        let peaks = peaks(&problem.system, options, &response, |x| max_abs(x, n, h, d))
            .map_err(engine_anyhow)?;
        let all = |x: &[f64]| (0..n).map(|k| max_abs(x, n, h, k)).collect();
        let points = response.points().iter().map(|p| (p.omega, p.x.as_slice()));
        Ok(Self {
            truncation: super::problem::truncation(points, n, h),
            amplitudes: response.points().iter().map(|p| all(&p.x)).collect(),
            bifurcation_amplitudes: response.bifurcations.iter().map(|b| all(&b.x)).collect(),
            kind,
            response,
            peaks,
        })
    }

    /// Whether the whole branch inside the range was traced.
    pub fn complete(&self) -> bool {
        match &self.kind {
            BranchKind::Open { complete, .. } => *complete,
            _ => self.response.branch.termination.is_complete(),
        }
    }

    /// Why the branch ended, in words (both ends for a detached branch that leaves the range).
    pub fn termination(&self) -> String {
        let last = &self.response.branch.termination;
        match &self.kind {
            BranchKind::Open { start, .. } => {
                let points = self.response.points();
                let end = |t: &Termination, omega: f64| match t {
                    Termination::Completed | Termination::LeftRange { .. } => {
                        format!("leaves the range at Omega = {}", num(omega))
                    }
                    other => termination(other),
                };
                format!(
                    "open: one end {}, the other {}",
                    end(start, points[0].omega),
                    end(last, points[points.len() - 1].omega)
                )
            }
            _ => termination(last),
        }
    }
}

/// How `nppf frf --all` searches for isolas.
#[derive(Debug, Clone, Copy)]
pub enum IsolaSearch {
    /// The PPF system: every solution of the one-term polynomial
    /// ([`nppf_ppf::isola::detached`]).
    Ppf(Normalised, Control),
    /// Any system: deflated Newton ([`nppf_engine::deflation::detached`]).
    General,
}

/// Probe frequencies of the isola searches.
pub const ISOLA_PROBES: usize = 60;

/// The main branch from the start of the range (with a spinner on stderr), then, with
/// `isolas`, the detached branches (isolas and branches leaving the range) found by that
/// search at [`ISOLA_PROBES`] probe frequencies, then the branches crossing each of them
/// at a branch point.
pub fn compute(
    problem: &Problem,
    options: &FrfOptions,
    isolas: Option<IsolaSearch>,
    sink: &dyn Progress,
) -> Result<Vec<Computed>> {
    let mut progress = Stage::spinner(sink, "continuation");
    let response = frequency_response(&problem.system, options, |p| {
        progress.set_message(format!("Omega = {}", num(p.omega)))
    })
    .map_err(engine_anyhow)?;
    progress.finish();
    let mut detached = match isolas {
        Some(IsolaSearch::Ppf(p, control)) => {
            let progress = Stage::spinner(sink, "isola search (one-term balance)");
            let found = nppf_ppf::isola::detached(&p, control, options, &response, ISOLA_PROBES)
                .map_err(engine_anyhow)?;
            progress.finish();
            found
        }
        Some(IsolaSearch::General) => {
            let progress = Stage::spinner(sink, "isola search (deflated Newton)");
            let found = nppf_engine::deflation::detached(
                &problem.system,
                options,
                &response,
                &IsolaSearchOptions {
                    probes: ISOLA_PROBES,
                    ..Default::default()
                },
            )
            .map_err(engine_anyhow)?;
            progress.finish();
            found
        }
        None => Vec::new(),
    };
    let mut all = vec![Computed::new(problem, options, BranchKind::Main, response)?];
    for d in detached.drain(..) {
        let kind = match d.kind {
            DetachedKind::Isola => BranchKind::Isola,
            DetachedKind::Open => BranchKind::Open {
                complete: d.is_complete(),
                start: d.start,
            },
        };
        all.push(Computed::new(problem, options, kind, d.response)?);
    }
    for parent in 0..all.len() {
        let bifurcations = &all[parent].response.bifurcations;
        if !bifurcations
            .iter()
            .any(|b| b.kind == BifurcationKind::BranchPoint)
        {
            continue;
        }
        let mut progress = Stage::spinner(sink, "branch switching");
        // A crossing branch the isola search found already is not traced again.
        let known: Vec<&[_]> = (all.iter().enumerate())
            .filter(|&(id, _)| id != parent)
            .map(|(_, c)| c.response.points())
            .collect();
        let crossing = nppf_engine::frf::crossing_responses(
            &problem.system,
            options,
            &all[parent].response,
            &known,
            |p| progress.set_message(format!("Omega = {}", num(p.omega))),
        )
        .map_err(engine_anyhow)?;
        progress.finish();
        for (from, response) in crossing {
            let omega = all[parent].response.bifurcations[from].omega;
            let kind = BranchKind::Crossing { parent, omega };
            all.push(Computed::new(problem, options, kind, response)?);
        }
    }
    Ok(all)
}

pub fn termination(t: &Termination) -> String {
    match t {
        Termination::Completed => "completed".into(),
        Termination::LeftRange { omega } => format!("left the range at Omega = {}", num(*omega)),
        Termination::StepTooSmall { omega } => {
            format!("step below the minimum at Omega = {}", num(*omega))
        }
        Termination::Closed => "closed (an isola)".into(),
        Termination::Joined { omega } => {
            format!(
                "joined the branch it crosses at its branch point at Omega = {}",
                num(*omega)
            )
        }
        Termination::MaxPoints { omega } => {
            format!("too many points, stopped at Omega = {}", num(*omega))
        }
    }
}

/// The JSON object of `nppf frf --json`: branch 0 is the main branch, the others detached
/// branches (`kind`: `isola` when closed, `detached` when it leaves the range).
pub fn to_json(problem: &Problem, branches: &[Computed]) -> Value {
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let branch = |id: usize, c: &Computed| {
        let r = &c.response;
        let points: Vec<Value> = r
            .points()
            .iter()
            .zip(&c.amplitudes)
            .enumerate()
            .map(|(i, (p, a))| {
                json!({
                    "omega": p.omega,
                    "amplitude": a[d],
                    "amplitude_h1": amplitude_h1(&p.x, n, d),
                    "amplitudes": a,
                    "stable": r.stable(i),
                })
            })
            .collect();
        json!({
            "id": id,
            "kind": c.kind.name(),
            "isola": c.kind == BranchKind::Isola,
            "complete": c.complete(),
            "termination": c.termination(),
            "crosses": match c.kind {
                BranchKind::Crossing { parent, omega } => json!({ "branch": parent, "omega": omega }),
                _ => Value::Null,
            },
            "stability_method": (!r.floquet.is_empty()).then(|| r.stability.name()),
            "truncation": c.truncation.map(|t| t.0),
            "points": points,
        })
    };
    let bifurcations: Vec<Value> = branches
        .iter()
        .enumerate()
        .flat_map(|(id, c)| {
            (c.response.bifurcations.iter().zip(&c.bifurcation_amplitudes)).map(move |(b, a)| {
                json!({
                    "kind": b.kind.name(),
                    "branch": id,
                    "omega": b.omega,
                    "amplitude": a[d],
                    "located": b.located,
                    "critical_multipliers": b.critical_multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
                })
            })
        })
        .collect();
    let peaks: Vec<Value> = branches
        .iter()
        .enumerate()
        .flat_map(|(id, c)| {
            c.peaks
                .iter()
                .map(move |p| json!({ "branch": id, "omega": p.omega, "amplitude": p.amplitude }))
        })
        .collect();
    json!({
        "parameters": problem.description,
        "harmonics": h,
        "output_dof": problem.dof_names[d],
        "branches": branches.iter().enumerate().map(|(id, c)| branch(id, c)).collect::<Vec<_>>(),
        "bifurcations": bifurcations,
        "peaks": peaks,
        "maximum": maximum(problem, branches).to_json(),
    })
}

/// The CSV table of `nppf frf`: `branch,omega,stable,max_<dof>...,h1_<dof>...`
/// (`stable` 1 or 0, empty where not computed), header and rows.
pub fn csv_table(problem: &Problem, branches: &[Computed]) -> (Vec<String>, Vec<Vec<Cell>>) {
    let n = problem.system.dofs();
    let names = &problem.dof_names;
    let header: Vec<String> = ["branch".into(), "omega".into(), "stable".into()]
        .into_iter()
        .chain(names.iter().map(|s| format!("max_{s}")))
        .chain(names.iter().map(|s| format!("h1_{s}")))
        .collect();
    let mut rows = Vec::new();
    for (id, c) in branches.iter().enumerate() {
        let r = &c.response;
        for (i, (p, a)) in r.points().iter().zip(&c.amplitudes).enumerate() {
            let stable = r.stable(i).map_or(Cell::Empty, Cell::Flag);
            let row: Vec<Cell> = [Cell::Number(id as f64), Cell::Number(p.omega), stable]
                .into_iter()
                .chain(a.iter().map(|&v| Cell::Number(v)))
                .chain((0..n).map(|k| Cell::Number(amplitude_h1(&p.x, n, k))))
                .collect();
            rows.push(row);
        }
    }
    (header, rows)
}

/// Refuses a non-finite number anywhere in the JSON of [`to_json`] before it is built
/// (`serde_json` would print it as `null`).
pub(super) fn check_finite(problem: &Problem, branches: &[Computed]) -> Result<()> {
    let n = problem.system.dofs();
    for c in branches {
        for (p, a) in c.response.points().iter().zip(&c.amplitudes) {
            crate::json::ensure_finite(std::iter::once(("omega of a point", p.omega)).chain(
                (0..n).flat_map(|k| {
                    [
                        ("amplitude of a point", a[k]),
                        ("amplitude_h1 of a point", amplitude_h1(&p.x, n, k)),
                    ]
                }),
            ))?;
        }
        for (b, a) in c
            .response
            .bifurcations
            .iter()
            .zip(&c.bifurcation_amplitudes)
        {
            crate::json::ensure_finite(
                [("omega of a bifurcation", b.omega)]
                    .into_iter()
                    .chain(a.iter().map(|&v| ("amplitude of a bifurcation", v)))
                    .chain(b.critical_multipliers.iter().flat_map(|m| {
                        [
                            ("critical_multipliers", m.re),
                            ("critical_multipliers", m.im),
                        ]
                    })),
            )?;
        }
        for p in &c.peaks {
            crate::json::ensure_finite([
                ("omega of a peak", p.omega),
                ("amplitude of a peak", p.amplitude),
            ])?;
        }
    }
    Ok(())
}

/// The analysis of `frf` after its request: the options for `max_step`, the main branch
/// and, with `isolas`, the detached branches ([`compute`]), with the warnings (an isola
/// search too sparse, an incomplete branch, a maximum at a range end); a non-finite number
/// is refused.
pub fn solve(
    problem: &Problem,
    max_step: f64,
    isolas: Option<IsolaSearch>,
    sink: &dyn Progress,
) -> Result<Vec<Computed>> {
    let options = problem.frf_options(max_step)?;
    if isolas.is_some() {
        crate::check::warn_isola_resolution(
            [
                options.continuation.omega_start,
                options.continuation.omega_end,
            ],
            ISOLA_PROBES,
        );
    }
    let computed = compute(problem, &options, isolas, sink)?;
    let main = &computed[0].response.branch.termination;
    if !main.is_complete() {
        crate::warn!(
            "warning: the branch is incomplete ({}); the output holds what was computed",
            termination(main)
        );
    }
    for c in &computed[1..] {
        if !c.complete() {
            crate::warn!(
                "warning: a detached branch is incomplete ({}); the output holds what was computed",
                c.termination()
            );
        }
    }
    for (id, c) in computed.iter().enumerate() {
        if let Some(w) = truncation_warning(id, problem.harmonics, c.truncation) {
            crate::warn!("{w}");
        }
    }
    if let Some(w) = beyond_range_warning(problem, &maximum(problem, &computed)) {
        crate::warn!("{w}");
    }
    check_finite(problem, &computed)?;
    Ok(computed)
}

//! `nppf frf`: frequency responses by harmonic balance and pseudo-arclength continuation,
//! with Hill stability and located bifurcations (section 2.4), for the PPF system of
//! eq. (5)-(6) or a general system file.
//!
//! Output: CSV (one row per point: branch, Ω, stability, max |q| and first-harmonic
//! amplitude per DOF) on stdout or `--out FILE`; or `--json`, one object with `branches`,
//! `bifurcations` and `peaks`.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use clap::Args;
use nppf_engine::continuation::{ContinuationOptions, Termination};
use nppf_engine::deflation::IsolaSearchOptions;
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{amplitude_h1, max_abs, HbOptions};
use nppf_engine::isola::DetachedKind;
use nppf_engine::stability::StabilityMethod;
use nppf_engine::system::MechanicalSystem;
use nppf_ppf::model::Normalised;
use nppf_ppf::system::Control;
use serde_json::{json, Value};

use crate::figures::Cell;
use crate::output::{outln, warnln};
use crate::progress::Progress;

use super::num;
use super::system_args::{parse_range, PpfArgs, SystemChoice};
use crate::system_file::MAX_HARMONICS;
use nppf_api::text::short_numbers;

/// Arguments of `nppf frf`.
#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub ppf: PpfArgs,
    /// A general system file (TOML) instead of the PPF system (the PPF flags are then
    /// refused).
    #[arg(long, value_name = "FILE.toml")]
    pub system: Option<PathBuf>,
    /// Number of harmonics H, 1 to 64 (default 5, or the file's analysis.harmonics).
    #[arg(long)]
    pub harmonics: Option<usize>,
    /// Frequency range MIN:MAX (default 0.6:1.5, or the file's analysis.omega).
    #[arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// DOF whose amplitude is the response (default 0: y1).
    #[arg(long)]
    pub output_dof: Option<usize>,
    /// Largest continuation step (scaled arclength), from 1e-7 (the smallest step) to 1.
    #[arg(long, default_value_t = 0.1)]
    pub max_step: f64,
    /// Write the CSV here instead of stdout (with --json too: the CSV to this file, the
    /// JSON to stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of CSV on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also search for isolas (closed branches the main branch never reaches) at 60 probe
    /// frequencies and report them as further branches. The PPF system: every solution of
    /// its one-term balance (a polynomial), refined. A system file: deflated Newton from
    /// the linear solution scaled (0.1 to 30 times) and shifted in phase, which finds only
    /// the solutions those starts reach; an isola between two probes is missed either way.
    #[arg(long)]
    pub all: bool,
    /// Harmonic balance for --system: full (every DOF's harmonics are unknowns), condensed
    /// (only the DOFs with a nonlinear element; the linear ones solved exactly per
    /// harmonic, sparse), or auto: condensed above 8 DOFs or with Matrix Market matrices.
    #[arg(long, value_enum, default_value = "auto")]
    pub solver: super::frf_condensed::Solver,
    /// Also draw the response to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
    /// Stability of every point: monodromy (the monodromy matrix integrated along the
    /// orbit), hill (the paper's Hill method: the same answers, dearer), or auto: monodromy,
    /// but Hill's method with a hysteretic (jenkins) element, where the monodromy would cost
    /// more (a stiff or fast linear part), fails, or misses a fold's multiplier +1 (too few
    /// harmonics). With the condensed solver, on its Craig-Bampton model (auto: Hill's).
    #[arg(long, value_enum, default_value = "auto")]
    pub stability: Stability,
}

/// `--stability`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Stability {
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

/// A system to analyse, with names for its DOFs and the analysis settings.
pub struct Problem {
    pub system: MechanicalSystem,
    pub dof_names: Vec<String>,
    pub harmonics: usize,
    pub omega: [f64; 2],
    pub output_dof: usize,
    pub description: Value,
    /// AFT samples per period (the file's `analysis.time_samples`), else the default.
    pub time_samples: Option<usize>,
    /// How the stability is computed (monodromy where it applies, unless changed).
    pub stability: StabilityMethod,
}

impl Problem {
    /// The PPF system or a general system file, with command-line overrides.
    pub fn from_args(
        ppf: &PpfArgs,
        system: Option<&PathBuf>,
        harmonics: Option<usize>,
        omega: Option<&str>,
        output_dof: Option<usize>,
    ) -> Result<Self> {
        let omega_flag = omega.map(|o| parse_range("--omega", o)).transpose()?;
        let choice = SystemChoice::from_args(ppf, system)?;
        Self::from_choice(choice, harmonics, omega_flag, output_dof)
    }

    /// A chosen system (the PPF system, a file, or one built by a library caller) with the
    /// analysis settings: the flags' values, else the file's, else the defaults; checked.
    pub fn from_choice(
        choice: SystemChoice,
        harmonics: Option<usize>,
        omega_flag: Option<[f64; 2]>,
        output_dof: Option<usize>,
    ) -> Result<Self> {
        let output_dof = choice.output_dof(output_dof)?;
        if let Some(h) = harmonics {
            if !(1..=MAX_HARMONICS).contains(&h) {
                bail!(
                    "--harmonics: must be from 1 to {MAX_HARMONICS} (larger H takes minutes), got {h}"
                );
            }
        }
        // The file's analysis.harmonics is checked when the file is read.
        let harmonics = harmonics.or(choice.analysis.harmonics).unwrap_or(5);
        if let Some(w) = super::system_args::harmonics_warning(harmonics, choice.system.dofs()) {
            crate::output::warnln!("{w}");
        }
        let omega = omega_flag.or(choice.analysis.omega).unwrap_or([0.6, 1.5]);
        let time_samples = choice.analysis.time_samples;
        let SystemChoice {
            system,
            dof_names,
            description,
            ..
        } = choice;
        Ok(Self {
            system,
            dof_names,
            harmonics,
            omega,
            output_dof,
            description,
            time_samples,
            stability: StabilityMethod::default(),
        })
    }

    pub fn frf_options(&self, max_step: f64) -> Result<FrfOptions> {
        let mut options = Self::options(self.harmonics, self.omega, max_step)?;
        options.hb.time_samples = self.time_samples;
        options.stability = self.stability;
        Ok(options)
    }

    /// The analysis options for `harmonics`, the range `omega` and `--max-step`.
    pub fn options(harmonics: usize, omega: [f64; 2], max_step: f64) -> Result<FrfOptions> {
        let defaults = ContinuationOptions::default();
        if !(max_step >= defaults.min_step && max_step <= 1.0) {
            bail!(
                "--max-step: must be from {:e} (the continuation's smallest step) to 1, got {}",
                defaults.min_step,
                num(max_step)
            );
        }
        Ok(FrfOptions {
            hb: HbOptions {
                harmonics,
                time_samples: None,
            },
            continuation: ContinuationOptions {
                omega_start: omega[0],
                omega_end: omega[1],
                max_step,
                initial_step: defaults.initial_step.min(max_step),
                ..defaults
            },
            skip_stability: false,
            ..Default::default()
        })
    }
}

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
}

impl BranchKind {
    /// `main`, `isola` or `detached`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Main => "main",
            Self::Isola => "isola",
            Self::Open { .. } => "detached",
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
            .map_err(engine_error)?;
        let all = |x: &[f64]| (0..n).map(|k| max_abs(x, n, h, k)).collect();
        Ok(Self {
            amplitudes: response.points().iter().map(|p| all(&p.x)).collect(),
            bifurcation_amplitudes: response.bifurcations.iter().map(|b| all(&b.x)).collect(),
            kind,
            response,
            peaks,
        })
    }

    /// Whether the whole branch inside the range was traced.
    fn complete(&self) -> bool {
        match &self.kind {
            BranchKind::Open { complete, .. } => *complete,
            _ => self.response.branch.termination.is_complete(),
        }
    }

    /// Why the branch ended, in words (both ends for a detached branch that leaves the range).
    fn termination(&self) -> String {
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
const ISOLA_PROBES: usize = 60;

/// The main branch from the start of the range (with a spinner on stderr), then, with
/// `isolas`, the detached branches (isolas and branches leaving the range) found by that
/// search at [`ISOLA_PROBES`] probe frequencies.
pub fn compute(
    problem: &Problem,
    options: &FrfOptions,
    isolas: Option<IsolaSearch>,
) -> Result<Vec<Computed>> {
    let mut progress = Progress::spinner("continuation");
    let response = frequency_response(&problem.system, options, |p| {
        progress.set_message(format!("Omega = {}", num(p.omega)))
    })
    .map_err(engine_error)?;
    progress.finish();
    let mut detached = match isolas {
        Some(IsolaSearch::Ppf(p, control)) => {
            let progress = Progress::spinner("isola search (one-term balance)");
            let found = nppf_ppf::isola::detached(&p, control, options, &response, ISOLA_PROBES)
                .map_err(engine_error)?;
            progress.finish();
            found
        }
        Some(IsolaSearch::General) => {
            let progress = Progress::spinner("isola search (deflated Newton)");
            let found = nppf_engine::deflation::detached(
                &problem.system,
                options,
                &response,
                &IsolaSearchOptions {
                    probes: ISOLA_PROBES,
                    ..Default::default()
                },
            )
            .map_err(engine_error)?;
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
    Ok(all)
}

/// An engine error as one line, its long numbers shortened.
pub(crate) fn engine_error(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!(short_numbers(&e.to_string()))
}

pub(crate) fn termination(t: &Termination) -> String {
    match t {
        Termination::Completed => "completed".into(),
        Termination::LeftRange { omega } => format!("left the range at Omega = {}", num(*omega)),
        Termination::StepTooSmall { omega } => {
            format!("step below the minimum at Omega = {}", num(*omega))
        }
        Termination::Closed => "closed (an isola)".into(),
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
            "stability_method": (!r.floquet.is_empty()).then(|| r.stability.name()),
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

/// The largest response over the range on any branch.
#[derive(Debug, Clone, Copy)]
pub struct Maximum {
    pub omega: f64,
    pub amplitude: f64,
    /// At an end of the range, the response still rising towards it: a resonance lies
    /// beyond the range.
    pub at_range_end: bool,
}

impl Maximum {
    fn to_json(self) -> Value {
        json!({ "omega": self.omega, "amplitude": self.amplitude, "at_range_end": self.at_range_end })
    }
}

/// The largest response over the range on any branch: the highest peak, or a range end
/// when the response is still rising there (a resonance beyond the range).
pub fn maximum(problem: &Problem, branches: &[Computed]) -> Maximum {
    let d = problem.output_dof;
    let (omega, amplitude, at_end) = branches
        .iter()
        .flat_map(|c| {
            let points = (c.response.points().iter())
                .zip(&c.amplitudes)
                .map(|(p, a)| (p.omega, a[d], true));
            c.peaks
                .iter()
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
    let at_range_end = at_end && problem.omega.iter().any(|&w| (w - omega).abs() < 1e-12);
    Maximum {
        omega,
        amplitude,
        at_range_end,
    }
}

/// The stderr warning for a response still rising at an end of the range: where, and an
/// `--omega` twice as wide on that side.
fn beyond_range_warning(problem: &Problem, m: &Maximum) -> Option<String> {
    if !m.at_range_end {
        return None;
    }
    let [a, b] = problem.omega;
    let (lo, hi) = (a.min(b), a.max(b));
    // Twice as wide on the side of the maximum (and still above 0 from a positive start).
    let (lo, hi) = if (m.omega - hi).abs() <= (m.omega - lo).abs() {
        (lo, hi + (hi - lo))
    } else if lo > 0.0 {
        ((lo - (hi - lo)).max(0.5 * lo), hi)
    } else {
        (lo - (hi - lo), hi)
    };
    let wider = if a <= b { [lo, hi] } else { [hi, lo] };
    Some(format!(
        "warning: the largest response ({}) is at the range's end, Omega = {}, still rising: a \
         resonance lies beyond the range; widen --omega (e.g. --omega {}:{})",
        num(m.amplitude),
        num(m.omega),
        num(wider[0]),
        num(wider[1])
    ))
}

/// The CSV of `nppf frf`: `branch,omega,stable,max_<dof>...,h1_<dof>...` (`stable`
/// 1 or 0, empty where not computed), written by the `csv` crate to `path` or stdout; a
/// non-finite number is refused before anything is written.
pub fn write_csv(
    path: Option<&std::path::Path>,
    problem: &Problem,
    branches: &[Computed],
) -> Result<()> {
    let n = problem.system.dofs();
    let names = &problem.dof_names;
    let header: Vec<String> = ["branch".into(), "omega".into(), "stable".into()]
        .into_iter()
        .chain(names.iter().map(|s| format!("max_{s}")))
        .chain(names.iter().map(|s| format!("h1_{s}")))
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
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
    super::finite::write_csv(path, &header, &rows)
}

/// Refuses a non-finite number anywhere in the JSON of [`to_json`] before it is built
/// (`serde_json` would print it as `null`).
fn check_finite(problem: &Problem, branches: &[Computed]) -> Result<()> {
    let n = problem.system.dofs();
    for c in branches {
        for (p, a) in c.response.points().iter().zip(&c.amplitudes) {
            super::finite::ensure_finite(std::iter::once(("omega of a point", p.omega)).chain(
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
            super::finite::ensure_finite(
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
            super::finite::ensure_finite([
                ("omega of a peak", p.omega),
                ("amplitude of a peak", p.amplitude),
            ])?;
        }
    }
    Ok(())
}

/// The response of the output DOF against Ω, with its bifurcations.
pub fn figure(problem: &Problem, branches: &[Computed]) -> nppf_plot::Figure {
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let name = &problem.dof_names[d];
    let mut plot =
        crate::plots::FrfPlot::new("Ω", &format!("max |{}|", crate::plots::pretty(name)));
    for (id, c) in branches.iter().enumerate() {
        let label = match c.kind {
            BranchKind::Main => format!("H = {h}"),
            BranchKind::Isola => format!("isola {id}"),
            BranchKind::Open { .. } => format!("detached branch {id}"),
        };
        plot.add_response(&c.response, |x| max_abs(x, n, h, d), &label);
    }
    plot.finish()
}

/// The analysis of `nppf frf` after its arguments: the options for `max_step`, the main
/// branch and, with `isolas`, the detached branches ([`compute`]), with the warnings on
/// stderr (an isola search too sparse, an incomplete branch, a maximum at a range end); a
/// non-finite number is refused. The CLI and the Python package call it.
pub fn solve(
    problem: &Problem,
    max_step: f64,
    isolas: Option<IsolaSearch>,
) -> Result<Vec<Computed>> {
    let options = problem.frf_options(max_step)?;
    if isolas.is_some() {
        super::warn_isola_resolution(
            [
                options.continuation.omega_start,
                options.continuation.omega_end,
            ],
            ISOLA_PROBES,
        );
    }
    let computed = compute(problem, &options, isolas)?;
    let main = &computed[0].response.branch.termination;
    if !main.is_complete() {
        warnln!(
            "warning: the branch is incomplete ({}); the output holds what was computed",
            termination(main)
        );
    }
    for c in &computed[1..] {
        if !c.complete() {
            warnln!(
                "warning: a detached branch is incomplete ({}); the output holds what was computed",
                c.termination()
            );
        }
    }
    if let Some(w) = beyond_range_warning(problem, &maximum(problem, &computed)) {
        warnln!("{w}");
    }
    check_finite(problem, &computed)?;
    Ok(computed)
}

/// Runs `nppf frf`.
pub fn run(args: &FrfArgs) -> Result<()> {
    if let Some(path) = &args.system {
        if super::frf_condensed::run_if_condensed(args, path)? {
            return Ok(());
        }
    }
    let mut problem = Problem::from_args(
        &args.ppf,
        args.system.as_ref(),
        args.harmonics,
        args.omega.as_deref(),
        args.output_dof,
    )?;
    problem.stability = args.stability.into();
    // The options are checked before the outputs, as they always were.
    problem.frf_options(args.max_step)?;
    super::distinct_outputs(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    let isolas = match (args.all, &args.system) {
        (false, _) => None,
        (true, Some(_)) => Some(IsolaSearch::General),
        (true, None) => Some(IsolaSearch::Ppf(args.ppf.normalised()?, args.ppf.control())),
    };
    let computed = solve(&problem, args.max_step, isolas)?;
    if let Some(path) = &args.plot {
        crate::plots::save(&figure(&problem, &computed), path)?;
    }
    // --out is the CSV file, --json what stdout holds: with both, the CSV goes to the
    // file and the JSON to stdout.
    if let Some(path) = &args.out {
        write_csv(Some(path), &problem, &computed)?;
    }
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&to_json(&problem, &computed))?
        )
        .map_err(super::finite::stdout_error)?;
    } else if args.out.is_none() {
        write_csv(None, &problem, &computed)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_in_messages_are_shortened() {
        let huge = format!("singular at Omega = {} (undamped?)", 1e300);
        assert_eq!(
            short_numbers(&huge),
            "singular at Omega = 1.00000e300 (undamped?)"
        );
        let tiny = format!("at {}.", 1e-20);
        assert_eq!(short_numbers(&tiny), "at 1.00000e-20.");
        // Short numbers, words with digits and the rest are kept as written.
        let plain = "line 5, column 12: q0 at Omega = 1.0123456789, 3 points; é 7";
        assert_eq!(short_numbers(plain), plain);
        assert_eq!(short_numbers(""), "");
        assert_eq!(short_numbers("12345678901234567890"), "1.23457e19");
    }
}

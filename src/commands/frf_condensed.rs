//! `nppf frf --system FILE` by the condensed harmonic balance
//! ([`nppf_engine::condensed`]): the choice of solver (`--solver`) and the output, in the
//! CSV and JSON layouts of [`super::frf`].

use std::path::Path;

use anyhow::{bail, Result};
use clap::ValueEnum;
use nppf_engine::condensed::{self, CondensedBalance, CondensedResponse, FULL_STABILITY_LIMIT};
use nppf_engine::frf::Peak;
use nppf_engine::hb::{amplitude_h1, max_abs};
use nppf_engine::sparse::SparseSystem;
use serde_json::{json, Value};

use super::frf::{engine_error, termination, FrfArgs, Problem};
use super::num;
use super::system_args::parse_range;
use crate::figures::Cell;
use crate::progress::Progress;
use crate::system_file::{self, MAX_HARMONICS};

/// Which harmonic balance `nppf frf --system` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Solver {
    /// Every DOF's harmonics are Newton unknowns (dense).
    Full,
    /// Only the harmonics of the DOFs with a nonlinear element; the linear DOFs solved
    /// exactly per harmonic (sparse).
    Condensed,
    /// Condensed for more than `AUTO_DOFS` DOFs or Matrix Market input, else full.
    Auto,
}

/// Systems with more DOFs than this use the condensed balance under `--solver auto`.
pub const AUTO_DOFS: usize = 8;

/// Systems with at most this many DOFs report every DOF; larger ones the output DOF and
/// the nonlinear DOFs.
pub const REPORT_ALL_DOFS: usize = 100;

/// Runs `nppf frf --system` by the condensed balance when `--solver` (or `auto`) chooses
/// it; returns false, having done nothing, when the full balance is to be used.
pub fn run_if_condensed(args: &FrfArgs, path: &Path) -> Result<bool> {
    let Some(out) = solve_if_condensed(args, path)? else {
        return Ok(false);
    };
    // As the full path: --out is the CSV file, --json what stdout holds.
    if let Some(file) = &args.out {
        out.csv(Some(file))?;
    }
    if args.json {
        crate::output::outln!("{}", serde_json::to_string_pretty(&out.json())?)
            .map_err(super::finite::stdout_error)?;
    } else if args.out.is_none() {
        out.csv(None)?;
    }
    Ok(true)
}

/// The condensed response of `nppf frf --system` when `--solver` (or `auto`) chooses the
/// condensed balance, checked finite; `None` when the full balance is to be used. The CLI
/// and the Python package call it.
pub fn solve_if_condensed(args: &FrfArgs, path: &Path) -> Result<Option<Output>> {
    if args.solver == Solver::Full {
        return Ok(None);
    }
    if !args.ppf.given().is_empty() {
        // The full path refuses the PPF flags with its message.
        return Ok(None);
    }
    let loaded = system_file::load_sparse(path)?;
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
    if args.plot.is_some() {
        bail!("--plot: not available with the condensed balance yet (use --solver full)");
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
    if !options.skip_stability && n * (2 * harmonics + 1) > FULL_STABILITY_LIMIT {
        crate::output::warnln!(
            "note: stability not computed: the full system ({n} DOFs, H = {harmonics}: {} \
             unknowns) is above the {FULL_STABILITY_LIMIT} of Hill's method on the condensed \
             path; the `stable` column is empty",
            n * (2 * harmonics + 1)
        );
    }
    let mut progress = Progress::spinner("continuation (condensed)");
    let response = condensed::frequency_response(sys, &options, |p| {
        progress.set_message(format!("Omega = {}", num(p.omega)))
    })
    .map_err(engine_error)?;
    progress.finish();
    let peaks =
        condensed::peaks(sys, &options, &response.branch, output_dof).map_err(engine_error)?;
    let main = &response.branch.termination;
    if !main.is_complete() {
        crate::output::warnln!(
            "warning: the branch is incomplete ({}); the output holds what was computed",
            termination(main)
        );
    }
    let mut reported: Vec<usize> = if n <= REPORT_ALL_DOFS {
        (0..n).collect()
    } else {
        sys.nonlinear_dofs().to_vec()
    };
    if !reported.contains(&output_dof) {
        reported.push(output_dof);
        reported.sort_unstable();
    }
    let out = Output::new(
        sys,
        &options.hb,
        response,
        peaks,
        reported,
        output_dof,
        path,
        omega,
    )?;
    super::finite::ensure_finite(
        out.response
            .points()
            .iter()
            .map(|p| ("omega of a point", p.omega))
            .chain(
                out.recovered
                    .iter()
                    .flatten()
                    .map(|&v| ("a harmonic coefficient", v)),
            ),
    )?;
    Ok(Some(out))
}

/// A condensed response with the reported DOFs' coefficients recovered at every point.
pub struct Output {
    response: CondensedResponse,
    peaks: Vec<Peak>,
    /// Per point: coefficients of the reported DOFs (harmonic-major over them).
    recovered: Vec<Vec<f64>>,
    reported: Vec<usize>,
    /// Index of the output DOF among the reported ones.
    out: usize,
    h: usize,
    n: usize,
    nonlinear: Vec<usize>,
    file: String,
    omega: [f64; 2],
}

impl Output {
    #[allow(clippy::too_many_arguments)]
    fn new(
        sys: &SparseSystem,
        hb: &nppf_engine::hb::HbOptions,
        response: CondensedResponse,
        peaks: Vec<Peak>,
        reported: Vec<usize>,
        output_dof: usize,
        path: &Path,
        omega: [f64; 2],
    ) -> Result<Self> {
        let mut balance = CondensedBalance::new(sys, *hb).map_err(engine_error)?;
        let recovered = response
            .points()
            .iter()
            .map(|p| balance.recover(&p.x, p.omega, &reported))
            .collect::<Result<Vec<_>, _>>()
            .map_err(engine_error)?;
        let out = reported
            .iter()
            .position(|&d| d == output_dof)
            .expect("the output DOF is reported");
        Ok(Self {
            response,
            peaks,
            recovered,
            out,
            h: hb.harmonics,
            n: sys.dofs(),
            nonlinear: sys.nonlinear_dofs().to_vec(),
            reported,
            file: path.display().to_string(),
            omega,
        })
    }

    /// Per point, the harmonic coefficients of the reported DOFs, slot-major (slot `s`
    /// of the `r`-th reported DOF at `s * reported + r`; slot 0 the mean, 2k - 1 the
    /// cos(kΩt) and 2k the sin(kΩt) coefficient), and the reported DOFs.
    pub fn coefficients(&self) -> (&[Vec<f64>], &[usize]) {
        (&self.recovered, &self.reported)
    }

    /// What `nppf frf --solver condensed --json` prints.
    pub fn json(&self) -> Value {
        let (nr, h, d) = (self.reported.len(), self.h, self.out);
        let points: Vec<Value> = self
            .recovered
            .iter()
            .zip(self.response.points())
            .enumerate()
            .map(|(i, (x, p))| {
                json!({
                    "omega": p.omega,
                    "amplitude": max_abs(x, nr, h, d),
                    "amplitude_h1": amplitude_h1(x, nr, d),
                    "amplitudes": (0..nr).map(|k| max_abs(x, nr, h, k)).collect::<Vec<_>>(),
                    "stable": self.response.stable(i),
                })
            })
            .collect();
        let t = &self.response.branch.termination;
        let output_dof = self.reported[d];
        let bifurcations: Vec<Value> = self
            .response
            .stability
            .iter()
            .flat_map(|s| &s.bifurcations)
            .map(|b| {
                json!({
                    "kind": b.kind.name(),
                    "branch": 0,
                    "omega": b.omega,
                    "amplitude": max_abs(&b.x, self.n, h, output_dof),
                    "located": b.located,
                    "critical_multipliers": b.critical_multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
                })
            })
            .collect();
        let peaks: Vec<Value> = self
            .peaks
            .iter()
            .map(|p| json!({ "branch": 0, "omega": p.omega, "amplitude": p.amplitude }))
            .collect();
        json!({
            "parameters": { "system_file": self.file },
            "solver": "condensed",
            "harmonics": h,
            "output_dof": format!("q{output_dof}"),
            "dofs": self.n,
            "nonlinear_dofs": self.nonlinear.iter().map(|k| format!("q{k}")).collect::<Vec<_>>(),
            "reported_dofs": self.reported.iter().map(|k| format!("q{k}")).collect::<Vec<_>>(),
            "stability_computed": self.response.stability.is_some(),
            "branches": [{
                "id": 0,
                "isola": false,
                "complete": t.is_complete(),
                "termination": termination(t),
                "points": points,
            }],
            "bifurcations": bifurcations,
            "peaks": peaks,
            "maximum": self.maximum(),
        })
    }

    /// As [`super::frf`]'s `maximum`: the highest peak, or a range end still rising.
    fn maximum(&self) -> Value {
        let (nr, h, d) = (self.reported.len(), self.h, self.out);
        let (omega, amplitude, at_end) = self
            .peaks
            .iter()
            .map(|p| (p.omega, p.amplitude, false))
            .chain(
                self.recovered
                    .iter()
                    .zip(self.response.points())
                    .map(|(x, p)| (p.omega, max_abs(x, nr, h, d), true)),
            )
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

    /// `branch,omega,stable,max_<dof>...,h1_<dof>...` over the reported DOFs, to `path`
    /// or stdout, through the checked writer (finite numbers only).
    fn csv(&self, path: Option<&std::path::Path>) -> Result<()> {
        let (nr, h) = (self.reported.len(), self.h);
        let names: Vec<String> = self.reported.iter().map(|k| format!("q{k}")).collect();
        let header: Vec<String> = ["branch".into(), "omega".into(), "stable".into()]
            .into_iter()
            .chain(names.iter().map(|s| format!("max_{s}")))
            .chain(names.iter().map(|s| format!("h1_{s}")))
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        let rows: Vec<Vec<Cell>> = self
            .recovered
            .iter()
            .zip(self.response.points())
            .enumerate()
            .map(|(i, (x, p))| {
                let stable = self.response.stable(i).map_or(Cell::Empty, Cell::Flag);
                [Cell::Number(0.0), Cell::Number(p.omega), stable]
                    .into_iter()
                    .chain((0..nr).map(|k| Cell::Number(max_abs(x, nr, h, k))))
                    .chain((0..nr).map(|k| Cell::Number(amplitude_h1(x, nr, k))))
                    .collect()
            })
            .collect();
        super::finite::write_csv(path, &header, &rows)
    }
}

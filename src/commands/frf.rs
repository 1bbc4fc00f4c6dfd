//! `nppf frf`: frequency responses by harmonic balance and pseudo-arclength continuation,
//! with Hill stability and located bifurcations (section 2.4), for the PPF system of
//! eq. (5)-(6) or a general system file.
//!
//! Output: CSV (one row per point: branch, Ω, stability, max |q| and first-harmonic
//! amplitude per DOF) on stdout or `--out FILE`; or `--json`, one object with `branches`,
//! `bifurcations` and `peaks`.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use nppf_engine::continuation::{ContinuationOptions, Termination};
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{amplitude_h1, max_abs, HbOptions};
use nppf_engine::system::MechanicalSystem;
use serde_json::{json, Value};

use crate::progress::Progress;

use super::system_args::{parse_range, PpfArgs, SystemChoice};
use super::write_file;

/// Arguments of `nppf frf`.
#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub ppf: PpfArgs,
    /// A general system file (TOML) instead of the PPF system.
    #[arg(long, value_name = "FILE.toml")]
    pub system: Option<PathBuf>,
    /// Number of harmonics H (default 5, or the file's analysis.harmonics).
    #[arg(long)]
    pub harmonics: Option<usize>,
    /// Frequency range MIN:MAX (default 0.6:1.5, or the file's analysis.omega).
    #[arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// DOF whose amplitude is the response (default 0: y1).
    #[arg(long)]
    pub output_dof: Option<usize>,
    /// Largest continuation step (scaled arclength).
    #[arg(long, default_value_t = 0.1)]
    pub max_step: f64,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of CSV.
    #[arg(long)]
    pub json: bool,
    /// Also draw the response to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
}

/// A system to analyse, with names for its DOFs and the analysis settings.
pub struct Problem {
    pub system: MechanicalSystem,
    pub dof_names: Vec<String>,
    pub harmonics: usize,
    pub omega: [f64; 2],
    pub output_dof: usize,
    pub description: Value,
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
        let output_dof = choice.output_dof(output_dof)?;
        let harmonics = harmonics.or(choice.analysis.harmonics).unwrap_or(5);
        if harmonics == 0 {
            bail!("--harmonics: must be at least 1");
        }
        let omega = omega_flag.or(choice.analysis.omega).unwrap_or([0.6, 1.5]);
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
        })
    }

    pub fn frf_options(&self, max_step: f64) -> Result<FrfOptions> {
        if !(max_step > 0.0 && max_step <= 1.0) {
            bail!("--max-step: must be in (0, 1], got {max_step}");
        }
        let defaults = ContinuationOptions::default();
        Ok(FrfOptions {
            hb: HbOptions {
                harmonics: self.harmonics,
                time_samples: None,
            },
            continuation: ContinuationOptions {
                omega_start: self.omega[0],
                omega_end: self.omega[1],
                max_step,
                initial_step: defaults.initial_step.min(max_step),
                ..defaults
            },
            skip_stability: false,
        })
    }
}

/// A computed frequency response with the problem it belongs to.
pub struct Computed {
    pub response: FrequencyResponse,
    pub peaks: Vec<nppf_engine::frf::Peak>,
}

/// Runs the analysis of a problem, with a spinner on stderr.
pub fn compute(problem: &Problem, options: &FrfOptions) -> Result<Computed> {
    let mut progress = Progress::spinner("continuation");
    let response = frequency_response(&problem.system, options, |p| {
        progress.set_message(format!("Omega = {:.4}", p.omega))
    })?;
    progress.finish();
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let peaks = peaks(&problem.system, options, &response, |x| max_abs(x, n, h, d))?;
    Ok(Computed { response, peaks })
}

fn termination(t: &Termination) -> String {
    match t {
        Termination::Completed => "completed".into(),
        Termination::LeftRange { omega } => format!("left the range at Omega = {omega}"),
        Termination::StepTooSmall { omega } => format!("step below the minimum at Omega = {omega}"),
        Termination::MaxPoints { omega } => format!("too many points, stopped at Omega = {omega}"),
    }
}

/// The JSON object of `nppf frf --json`.
pub fn to_json(problem: &Problem, c: &Computed) -> Value {
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let r = &c.response;
    let points: Vec<Value> = r
        .points()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            json!({
                "omega": p.omega,
                "amplitude": max_abs(&p.x, n, h, d),
                "amplitude_h1": amplitude_h1(&p.x, n, d),
                "amplitudes": (0..n).map(|k| max_abs(&p.x, n, h, k)).collect::<Vec<_>>(),
                "stable": r.stable(i),
            })
        })
        .collect();
    json!({
        "parameters": problem.description,
        "harmonics": h,
        "output_dof": problem.dof_names[d],
        "branches": [{
            "id": 0,
            "complete": r.branch.termination.is_complete(),
            "termination": termination(&r.branch.termination),
            "points": points,
        }],
        "bifurcations": r.bifurcations.iter().map(|b| json!({
            "kind": b.kind.name(),
            "branch": 0,
            "omega": b.omega,
            "amplitude": max_abs(&b.x, n, h, d),
            "located": b.located,
            "critical_multipliers": b.critical_multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "peaks": c.peaks.iter().map(|p| json!({ "branch": 0, "omega": p.omega, "amplitude": p.amplitude })).collect::<Vec<_>>(),
    })
}

/// The CSV of `nppf frf`: `branch,omega,stable,max_<dof>...,h1_<dof>...`.
pub fn write_csv(w: &mut dyn Write, problem: &Problem, c: &Computed) -> std::io::Result<()> {
    let (n, h) = (problem.system.dofs(), problem.harmonics);
    let names = &problem.dof_names;
    let header: Vec<String> = ["branch".into(), "omega".into(), "stable".into()]
        .into_iter()
        .chain(names.iter().map(|s| format!("max_{s}")))
        .chain(names.iter().map(|s| format!("h1_{s}")))
        .collect();
    writeln!(w, "{}", header.join(","))?;
    let r = &c.response;
    for (i, p) in r.points().iter().enumerate() {
        let stable = r.stable(i).map_or("", |s| if s { "1" } else { "0" });
        let maxes = (0..n).map(|k| format!("{:.10e}", max_abs(&p.x, n, h, k)));
        let h1s = (0..n).map(|k| format!("{:.10e}", amplitude_h1(&p.x, n, k)));
        let row: Vec<String> = ["0".into(), format!("{:.10}", p.omega), stable.into()]
            .into_iter()
            .chain(maxes)
            .chain(h1s)
            .collect();
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}

/// The response of the output DOF against Ω, with its bifurcations.
pub fn figure(problem: &Problem, c: &Computed) -> nppf_plot::Figure {
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let name = &problem.dof_names[d];
    let mut plot =
        crate::plots::FrfPlot::new("Ω", &format!("max |{}|", crate::plots::pretty(name)));
    plot.add_response(&c.response, |x| max_abs(x, n, h, d), &format!("H = {h}"));
    plot.finish()
}

/// Runs `nppf frf`.
pub fn run(args: &FrfArgs) -> Result<()> {
    let problem = Problem::from_args(
        &args.ppf,
        args.system.as_ref(),
        args.harmonics,
        args.omega.as_deref(),
        args.output_dof,
    )?;
    let options = problem.frf_options(args.max_step)?;
    let computed = compute(&problem, &options)?;
    if !computed.response.branch.termination.is_complete() {
        eprintln!(
            "warning: the branch is incomplete ({}); the output holds what was computed",
            termination(&computed.response.branch.termination)
        );
    }
    if let Some(path) = &args.plot {
        crate::plots::save(&figure(&problem, &computed), path)?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&to_json(&problem, &computed))?
        );
    } else if let Some(path) = &args.out {
        write_file(path, |w| write_csv(w, &problem, &computed))?;
    } else {
        write_csv(&mut std::io::stdout().lock(), &problem, &computed)?;
    }
    Ok(())
}

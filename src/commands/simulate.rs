//! `nppf simulate`: direct time integration (DOP853) of the PPF system of eq. (5)-(6) or a
//! general system file ([`nppf_api::simulate`]): a steady state at one frequency
//! (`--omega W`), a stepped sine sweep (`--sweep up|down --omega MIN:MAX --step S`) or a
//! continuous linear sweep (`--rate R --omega MIN:MAX`). Every run starts from rest.
//!
//! Frequencies are angular, in the system's time unit (Ω for the normalised PPF system);
//! `--rate` is `dΩ/dt`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use nppf_api::simulate::{envelope_peak, Run, SimulateRequest, SimulateResult};
use nppf_engine::time::SteadyState;

use super::{distinct_outputs, num, write_file};
use crate::output::outln;
use crate::plots::{lines, pretty, save};

pub use nppf_api::simulate::Direction;

/// Arguments of `nppf simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub request: SimulateRequest,
    /// Write the CSV here: the time series of a steady state or a continuous sweep, the
    /// per-frequency results of a stepped sweep.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print JSON on stdout (an object for a steady state or a continuous sweep, a list
    /// of objects for a stepped sweep).
    #[arg(long)]
    pub json: bool,
    /// Also draw the result to this file (.svg or .png): the time series, the stepped
    /// sweep's amplitudes, or the continuous sweep's response and envelope.
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
}

/// Runs `nppf simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    distinct_outputs(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    let result = nppf_api::simulate::simulate(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    if let Some(path) = &args.out {
        write_file(path, |w| result.write_csv(w))?;
    }
    if let Some(path) = &args.plot {
        plot(&result, path)?;
    }
    let summary = result.to_json();
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?)?;
        return Ok(());
    }
    let dof = result.output_dof;
    let name = &result.dof_names[dof];
    let tau = std::f64::consts::TAU;
    match &result.run {
        Run::Steady(state) => {
            outln!(
                "Omega = {}: {} ({}), max |{}| = {:.6}, first harmonic {:.6}",
                num(state.omega),
                state.classification.label(),
                settling(state),
                name,
                state.max_abs[dof],
                state.amplitude_h1[dof]
            )?;
            let freqs: Vec<String> = summary["frequencies"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|f| format!("{:.5}", f.as_f64().unwrap_or(f64::NAN)))
                .collect();
            outln!("dominant frequencies: {}", freqs.join(", "))?;
        }
        Run::Stepped(states) => {
            outln!("omega        classification   max |{name}|")?;
            for s in states {
                outln!(
                    "{:<12.6} {:<16} {:.6}",
                    s.omega,
                    s.classification.label(),
                    s.max_abs[dof]
                )?;
            }
        }
        Run::Sweep(r) => {
            let (jmax, emax) = envelope_peak(r, dof);
            outln!(
                "sweep {:.4} -> {:.4}: {} samples, envelope max |{}| = {:.6} at Omega = {:.5}",
                tau * r.frequency[0],
                tau * r.frequency[r.frequency.len() - 1],
                r.time.len(),
                name,
                emax,
                tau * r.frequency[jmax]
            )?;
        }
    }
    Ok(())
}

/// Draws the run: the time series, the stepped sweep's amplitudes, or the continuous
/// sweep's response and envelope.
fn plot(result: &SimulateResult, path: &std::path::Path) -> Result<()> {
    let dof = result.output_dof;
    let name = pretty(&result.dof_names[dof]);
    let figure = match &result.run {
        Run::Steady(state) => lines("t", &name, &[("", &state.time, &state.displacements[dof])]),
        Run::Stepped(states) => {
            let omega: Vec<f64> = states.iter().map(|s| s.omega).collect();
            let max: Vec<f64> = states.iter().map(|s| s.max_abs[dof]).collect();
            let label = format!("max |{name}|");
            lines("Ω", &label, &[("stepped sweep", &omega, &max)])
        }
        Run::Sweep(r) => {
            let omega: Vec<f64> = r
                .frequency
                .iter()
                .map(|f| std::f64::consts::TAU * f)
                .collect();
            lines(
                "Ω(t)",
                &name,
                &[
                    (name.as_str(), &omega, &r.response[dof]),
                    ("envelope", &omega, &r.envelope[dof]),
                ],
            )
        }
    };
    save(&figure, path)
}

/// How the run ended its transient, in words.
fn settling(s: &SteadyState) -> &'static str {
    match (s.converged, s.stationary) {
        (true, _) => "settled",
        // A torus (or a chaotic attractor) never settles to a fixed point of the section.
        (false, true) => "on its attractor, no fixed point of the section",
        (false, false) => "not settled",
    }
}

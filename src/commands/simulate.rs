//! `nppf simulate`: direct time integration (DOP853) of the PPF system of eq. (5)-(6) or a
//! general system file: a steady state at one frequency (`--omega W`), a stepped sine sweep
//! (`--sweep up|down --omega MIN:MAX --step S`) or a continuous linear sweep
//! (`--rate R --omega MIN:MAX`). Every run starts from rest.
//!
//! Frequencies are angular, in the system's time unit (Ω for the normalised PPF system);
//! `--rate` is `dΩ/dt`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use nppf_engine::signal::EnvelopeMethod;
use nppf_engine::time::{
    linear_sweep, omega_steps, steady_state, stepped_sweep, Dop853Options, LinearSweepOptions,
    SteadyState, SteadyStateOptions, SweepRecord,
};
use serde_json::{json, Value};

use super::system_args::{parse_range, PpfArgs, SystemChoice};
use super::{num, write_file};
use crate::plots::{lines, pretty, save};
use crate::progress::Progress;

/// Direction of a stepped sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Direction {
    Up,
    Down,
}

/// Arguments of `nppf simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub ppf: PpfArgs,
    /// A general system file (TOML) instead of the PPF system.
    #[arg(long, value_name = "FILE.toml")]
    pub system: Option<PathBuf>,
    /// W for a steady state, or MIN:MAX with --sweep or --rate.
    #[arg(long, value_name = "W|MIN:MAX", allow_hyphen_values = true)]
    pub omega: String,
    /// A stepped sweep in this direction over --omega MIN:MAX.
    #[arg(long, value_enum, conflicts_with = "rate")]
    pub sweep: Option<Direction>,
    /// Frequency step of a stepped sweep (default: the range / 50).
    #[arg(long, requires = "sweep", allow_negative_numbers = true)]
    pub step: Option<f64>,
    /// A continuous linear sweep at this rate dOmega/dt over --omega MIN:MAX (MIN:MAX
    /// in the order swept).
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Forcing periods recorded at each steady state.
    #[arg(long, default_value_t = 64)]
    pub periods: usize,
    /// Largest number of transient periods before recording.
    #[arg(long, default_value_t = 1000)]
    pub max_transient: usize,
    /// DOF whose response is reported (default 0: y1).
    #[arg(long)]
    pub output_dof: Option<usize>,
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
    let choice = SystemChoice::from_args(&args.ppf, args.system.as_ref())?;
    let dof = choice.output_dof(args.output_dof)?;
    let n = choice.system.dofs();
    let rest = vec![0.0; 2 * n];
    let options = SteadyStateOptions {
        max_transient_periods: args.max_transient,
        record_periods: args.periods,
        output_dof: dof,
        ..Default::default()
    };
    if let Some(rate) = args.rate {
        let [from, to] = parse_range("--omega", &args.omega)?;
        if !(rate.is_finite() && rate > 0.0) {
            bail!("--rate: must be positive and finite, got {rate}");
        }
        let tau = std::f64::consts::TAU;
        let sweep = LinearSweepOptions {
            f_start: from / tau,
            f_end: to / tau,
            rate: rate / tau,
            // 40 samples per period of the highest frequency.
            sample_rate: 40.0 * from.max(to) / tau,
            dofs: (0..n).collect(),
            integrator: Dop853Options::default().with_tolerances(1e-9, 1e-12),
            envelope: EnvelopeMethod::default(),
        };
        let mut progress = Progress::bar("sweep");
        let record = linear_sweep(&choice.system, &rest, &sweep, |f| progress.set_fraction(f))?;
        progress.finish();
        return report_linear(args, &choice, dof, &record);
    }
    if let Some(direction) = args.sweep {
        let [a, b] = parse_range("--omega", &args.omega)?;
        let (lo, hi) = (a.min(b), a.max(b));
        let step = args.step.unwrap_or((hi - lo) / 50.0);
        let omegas = match direction {
            Direction::Up => omega_steps(lo, hi, step)?,
            Direction::Down => omega_steps(hi, lo, step)?,
        };
        let options = SteadyStateOptions {
            keep_time_series: false,
            ..options
        };
        let mut progress = Progress::bar("stepped sweep");
        let states = stepped_sweep(&choice.system, &omegas, &rest, &options, |f| {
            progress.set_fraction(f)
        })?;
        progress.finish();
        return report_stepped(args, &choice, dof, &states);
    }
    if args.omega.contains(':') {
        bail!("--omega: a range needs --sweep or --rate; give one frequency W for a steady state");
    }
    let omega: f64 = args
        .omega
        .trim()
        .parse()
        .with_context(|| format!("--omega: {:?} is not a number", args.omega))?;
    if !(omega.is_finite() && omega > 0.0) {
        bail!("--omega: must be positive and finite, got {omega}");
    }
    let mut progress = Progress::spinner("steady state");
    progress.set_message(format!("Omega = {omega}"));
    let state = steady_state(&choice.system, omega, &rest, &options)?;
    progress.finish();
    if !state.stationary {
        eprintln!(
            "warning: the Poincaré section was still drifting after {} periods (its halves differ by {}); \
             the classification may describe the transient (raise --max-transient)",
            state.transient_periods,
            num(state.drift)
        );
    }
    if let Some(path) = &args.out {
        write_file(path, |w| {
            writeln!(w, "time,{}", choice.dof_names.join(","))?;
            for (j, t) in state.time.iter().enumerate() {
                let row: Vec<String> = state
                    .displacements
                    .iter()
                    .map(|q| format!("{:.10e}", q[j]))
                    .collect();
                writeln!(w, "{t:.10},{}", row.join(","))?;
            }
            Ok(())
        })?;
    }
    if let Some(path) = &args.plot {
        let name = pretty(&choice.dof_names[dof]);
        save(
            &lines("t", &name, &[("", &state.time, &state.displacements[dof])]),
            path,
        )?;
    }
    let summary = steady_json(&state, dof);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "Omega = {omega}: {} ({}), max |{}| = {:.6}, first harmonic {:.6}",
            state.classification.label(),
            settling(&state),
            choice.dof_names[dof],
            state.max_abs[dof],
            state.amplitude_h1[dof]
        );
        let freqs: Vec<String> = summary["frequencies"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|f| format!("{:.5}", f.as_f64().unwrap_or(f64::NAN)))
            .collect();
        println!("dominant frequencies: {}", freqs.join(", "));
    }
    Ok(())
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

/// The JSON summary of one steady state.
fn steady_json(s: &SteadyState, dof: usize) -> Value {
    json!({
        "omega": s.omega,
        "classification": s.classification.label(),
        "subharmonic_order": match s.classification {
            nppf_engine::time::Classification::Subharmonic { k } => Some(k),
            _ => None,
        },
        "max_amplitude": s.max_abs[dof],
        "amplitude_h1": s.amplitude_h1[dof],
        "max_amplitudes": s.max_abs,
        "frequencies": s.dominant_frequencies.iter().map(|p| p.angular()).collect::<Vec<_>>(),
        "converged": s.converged,
        "stationary": s.stationary,
        "section_drift": s.drift,
        "transient_periods": s.transient_periods,
        "poincare_spread": s.evidence.spread,
    })
}

fn report_stepped(
    args: &SimulateArgs,
    choice: &SystemChoice,
    dof: usize,
    states: &[SteadyState],
) -> Result<()> {
    if let Some(path) = &args.plot {
        let omega: Vec<f64> = states.iter().map(|s| s.omega).collect();
        let max: Vec<f64> = states.iter().map(|s| s.max_abs[dof]).collect();
        let label = format!("max |{}|", pretty(&choice.dof_names[dof]));
        save(
            &lines("Ω", &label, &[("stepped sweep", &omega, &max)]),
            path,
        )?;
    }
    if let Some(path) = &args.out {
        write_file(path, |w| {
            let names = &choice.dof_names;
            let max: Vec<String> = names.iter().map(|s| format!("max_{s}")).collect();
            let h1: Vec<String> = names.iter().map(|s| format!("h1_{s}")).collect();
            writeln!(
                w,
                "omega,classification,{},{},converged",
                max.join(","),
                h1.join(",")
            )?;
            for s in states {
                let m: Vec<String> = s.max_abs.iter().map(|v| format!("{v:.10e}")).collect();
                let h: Vec<String> = s.amplitude_h1.iter().map(|v| format!("{v:.10e}")).collect();
                writeln!(
                    w,
                    "{:.10},{},{},{},{}",
                    s.omega,
                    s.classification.label(),
                    m.join(","),
                    h.join(","),
                    s.converged as u8
                )?;
            }
            Ok(())
        })?;
    }
    if args.json {
        let list: Vec<Value> = states.iter().map(|s| steady_json(s, dof)).collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
    } else {
        println!(
            "omega        classification   max |{}|",
            choice.dof_names[dof]
        );
        for s in states {
            println!(
                "{:<12.6} {:<16} {:.6}",
                s.omega,
                s.classification.label(),
                s.max_abs[dof]
            );
        }
    }
    Ok(())
}

fn report_linear(
    args: &SimulateArgs,
    choice: &SystemChoice,
    dof: usize,
    r: &SweepRecord,
) -> Result<()> {
    let tau = std::f64::consts::TAU;
    if let Some(path) = &args.out {
        write_file(path, |w| {
            let env: Vec<String> = choice
                .dof_names
                .iter()
                .map(|s| format!("envelope_{s}"))
                .collect();
            writeln!(
                w,
                "time,omega,{},{}",
                choice.dof_names.join(","),
                env.join(",")
            )?;
            for j in 0..r.time.len() {
                let q: Vec<String> = r.response.iter().map(|x| format!("{:.8e}", x[j])).collect();
                let e: Vec<String> = r.envelope.iter().map(|x| format!("{:.8e}", x[j])).collect();
                writeln!(
                    w,
                    "{:.8},{:.8},{},{}",
                    r.time[j],
                    tau * r.frequency[j],
                    q.join(","),
                    e.join(",")
                )?;
            }
            Ok(())
        })?;
    }
    if let Some(path) = &args.plot {
        let omega: Vec<f64> = r.frequency.iter().map(|f| tau * f).collect();
        let name = pretty(&choice.dof_names[dof]);
        save(
            &lines(
                "Ω(t)",
                &name,
                &[
                    (name.as_str(), &omega, &r.response[dof]),
                    ("envelope", &omega, &r.envelope[dof]),
                ],
            ),
            path,
        )?;
    }
    let env = &r.envelope[dof];
    let (jmax, emax) =
        env.iter().enumerate().fold(
            (0, 0.0f64),
            |(i, m), (j, &v)| if v > m { (j, v) } else { (i, m) },
        );
    let summary = json!({
        "omega_start": tau * r.frequency.first().copied().unwrap_or(0.0),
        "omega_end": tau * r.frequency.last().copied().unwrap_or(0.0),
        "samples": r.time.len(),
        "envelope_max": emax,
        "envelope_max_omega": tau * r.frequency[jmax],
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "sweep {:.4} -> {:.4}: {} samples, envelope max |{}| = {:.6} at Omega = {:.5}",
            tau * r.frequency[0],
            tau * r.frequency[r.frequency.len() - 1],
            r.time.len(),
            choice.dof_names[dof],
            emax,
            tau * r.frequency[jmax]
        );
    }
    Ok(())
}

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
use nppf_engine::system::MechanicalSystem;
use nppf_engine::time::{
    estimated_steps, fastest_rate, frequency_scale, linear_sweep, omega_steps, steady_state,
    stepped_sweep, Dop853Options, LinearSweepOptions, SteadyState, SteadyStateOptions, SweepRecord,
};
use serde_json::{json, Value};

use super::system_args::{parse_range, PpfArgs, SystemChoice};
use super::{distinct_outputs, num, write_file, Report};
use crate::output::{outln, warnln};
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

/// The most integration steps a run may take: about a minute on the 2-core reference
/// machine (DOP853 on the PPF system: about 0.7 million steps a second). A run estimated
/// above it ([`estimated_steps`]) is refused with the estimate.
pub const MAX_STEPS: f64 = 3e7;

/// `--omega` must lie within this factor of the system's frequency scale (`sqrt(‖M⁻¹K‖)`,
/// about 1 for the PPF system) either way: further below, the response is the static
/// deflection to 1e-6; further above, the mass-line response `F / (M Ω²)`, nothing left to
/// integrate (and the forcing period leaves the range of the integrator's time steps).
pub const OMEGA_SPAN: f64 = 1e3;

/// The most frequencies of a stepped sweep.
pub const MAX_FREQUENCIES: usize = 100_000;

/// The most recorded periods (`--periods`): 64 samples each, kept in memory.
pub const MAX_PERIODS: usize = 10_000;

/// The fewest forcing periods (of its highest frequency) a continuous sweep lasts.
const MIN_SWEEP_PERIODS: f64 = 10.0;

/// The range of `--omega` for `system`: [`OMEGA_SPAN`] either side of its frequency scale.
fn omega_bounds(system: &MechanicalSystem) -> [f64; 2] {
    let scale = [frequency_scale(system), fastest_rate(system), 1.0]
        .into_iter()
        .find(|v| *v > 0.0 && v.is_finite())
        .unwrap_or(1.0);
    [scale / OMEGA_SPAN, scale * OMEGA_SPAN]
}

/// Refuses a frequency of `--omega` outside `bounds`, stating them.
fn check_omega(value: f64, bounds: [f64; 2]) -> Result<()> {
    if !(value.is_finite() && value >= bounds[0] && value <= bounds[1]) {
        bail!(
            "--omega: must be from {} to {} ({} times either way the system's frequency scale \
             sqrt(|M^-1 K|) = {}; beyond, the response is static or mass-line), got {}",
            num(bounds[0]),
            num(bounds[1]),
            num(OMEGA_SPAN),
            num(bounds[0] * OMEGA_SPAN),
            if value.is_finite() {
                num(value)
            } else {
                value.to_string()
            }
        );
    }
    Ok(())
}

/// The integrator's step limit for one call estimated at `steps`: four times the
/// estimate, at least the default million, so that reaching it means the integration
/// is in trouble (stiff or growing), not that the run is long.
fn step_limit(steps: f64) -> usize {
    (4.0 * steps).clamp(1e6, 4.0 * MAX_STEPS) as usize
}

/// Worst-case integration steps of one steady state at `omega` (every transient period
/// run) and the forcing periods that takes.
fn steady_work(system: &MechanicalSystem, omega: f64, o: &SteadyStateOptions) -> (f64, f64) {
    let periods = (o.max_transient_periods + o.record_periods) as f64;
    let duration = periods * std::f64::consts::TAU / omega;
    (
        estimated_steps(system, duration, omega, o.integrator.rtol),
        periods,
    )
}

/// Runs `nppf simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    distinct_outputs(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    let choice = SystemChoice::from_args(&args.ppf, args.system.as_ref())?;
    run_on(args, &choice, None)
}

/// `nppf simulate` on a chosen system (the PPF system, a file, or one a library caller
/// built). With `report`, the JSON that `--json` prints and the time series go there
/// instead of stdout (the Python package's path); without it, the CLI's output.
pub fn run_on(
    args: &SimulateArgs,
    choice: &SystemChoice,
    report: Option<&mut Report>,
) -> Result<()> {
    let dof = choice.output_dof(args.output_dof)?;
    let n = choice.system.dofs();
    let rest = vec![0.0; 2 * n];
    let defaults = SteadyStateOptions::default();
    let min_periods = 2 * defaults.max_subharmonic;
    if !(min_periods..=MAX_PERIODS).contains(&args.periods) {
        bail!(
            "--periods: must be from {min_periods} (twice the largest subharmonic order \
             looked for) to {MAX_PERIODS}, got {}",
            args.periods
        );
    }
    let mut options = SteadyStateOptions {
        max_transient_periods: args.max_transient,
        record_periods: args.periods,
        output_dof: dof,
        ..defaults
    };
    let bounds = omega_bounds(&choice.system);
    let tau = std::f64::consts::TAU;
    if let Some(rate) = args.rate {
        let [from, to] = parse_range("--omega", &args.omega)?;
        check_omega(from, bounds)?;
        check_omega(to, bounds)?;
        if !(rate.is_finite() && rate > 0.0) {
            bail!(
                "--rate: must be positive and finite, got {}",
                if rate.is_finite() {
                    num(rate)
                } else {
                    rate.to_string()
                }
            );
        }
        let (width, top) = ((to - from).abs(), from.max(to));
        let fastest = width * top / (tau * MIN_SWEEP_PERIODS);
        if rate > fastest {
            bail!(
                "--rate: the sweep over {} must last at least {} periods of its highest \
                 frequency; use --rate {} or less, got {}",
                args.omega,
                num(MIN_SWEEP_PERIODS),
                num(fastest),
                num(rate)
            );
        }
        let mut integrator = Dop853Options::default().with_tolerances(1e-9, 1e-12);
        let duration = width / rate;
        let steps = estimated_steps(&choice.system, duration, top, integrator.rtol);
        if steps > MAX_STEPS {
            bail!(
                "--rate: a sweep over {} at {} lasts {} time units, about {} integration \
                 steps, more than the limit of {} (about a minute); use --rate {} or more",
                args.omega,
                num(rate),
                num(duration),
                num(steps),
                num(MAX_STEPS),
                num(rate * steps / MAX_STEPS)
            );
        }
        integrator.max_steps = step_limit(steps);
        let sweep = LinearSweepOptions {
            f_start: from / tau,
            f_end: to / tau,
            rate: rate / tau,
            // 40 samples per period of the highest frequency.
            sample_rate: 40.0 * top / tau,
            dofs: (0..n).collect(),
            integrator,
            envelope: EnvelopeMethod::default(),
        };
        let mut progress = Progress::bar("sweep");
        let record = linear_sweep(&choice.system, &rest, &sweep, |f| progress.set_fraction(f));
        progress.finish();
        return report_linear(args, choice, dof, &record?, report);
    }
    if let Some(direction) = args.sweep {
        let [a, b] = parse_range("--omega", &args.omega)?;
        check_omega(a, bounds)?;
        check_omega(b, bounds)?;
        let (lo, hi) = (a.min(b), a.max(b));
        let width = hi - lo;
        let step = args.step.unwrap_or(width / 50.0);
        if !(step.is_finite() && step > 0.0 && step <= width) {
            bail!(
                "--step: must be positive and at most the range's width {}, got {}",
                num(width),
                if step.is_finite() {
                    num(step)
                } else {
                    step.to_string()
                }
            );
        }
        let count = (width / step + 1e-9).floor() + 1.0;
        // Worst case per frequency (every transient period run), the lower end dearest.
        let (per_frequency, periods) = [lo, hi]
            .map(|w| steady_work(&choice.system, w, &options))
            .into_iter()
            .fold((0.0f64, 0.0f64), |(s, p), (a, b)| (s.max(a), p.max(b)));
        let most = (MAX_STEPS / per_frequency)
            .floor()
            .min(MAX_FREQUENCIES as f64);
        if count > most {
            let hint = if most >= 2.0 {
                format!("use --step {} or more", num(width / (most - 1.0)))
            } else {
                "lower --max-transient or --periods".into()
            };
            bail!(
                "--step: {} in steps of {} is {} frequencies of up to {} forcing periods each \
                 (--max-transient {} + --periods {}), about {} integration steps; the limits \
                 are {MAX_FREQUENCIES} frequencies and {} steps (about a minute); {hint}",
                args.omega,
                num(step),
                num(count),
                num(periods),
                args.max_transient,
                args.periods,
                num(count * per_frequency),
                num(MAX_STEPS)
            );
        }
        let omegas = match direction {
            Direction::Up => omega_steps(lo, hi, step)?,
            Direction::Down => omega_steps(hi, lo, step)?,
        };
        let steps = per_frequency * omegas.len() as f64;
        let per_call = steps / omegas.len() as f64;
        options.integrator.max_steps = step_limit(per_call);
        let options = SteadyStateOptions {
            keep_time_series: false,
            ..options
        };
        let mut progress = Progress::bar("stepped sweep");
        let states = stepped_sweep(&choice.system, &omegas, &rest, &options, |f| {
            progress.set_fraction(f)
        });
        progress.finish();
        let states = states?;
        for s in &states {
            finite_state(s)?;
        }
        return report_stepped(args, choice, dof, &states, report);
    }
    if args.omega.contains(':') {
        bail!("--omega: a range needs --sweep or --rate; give one frequency W for a steady state");
    }
    let omega: f64 = args
        .omega
        .trim()
        .parse()
        .with_context(|| format!("--omega: {:?} is not a number", args.omega))?;
    check_omega(omega, bounds)?;
    let (steps, periods) = steady_work(&choice.system, omega, &options);
    if steps > MAX_STEPS {
        let per_period = steps / periods;
        let room = (MAX_STEPS / per_period).floor() - args.periods as f64;
        if room >= 1.0 {
            bail!(
                "--max-transient: up to {} forcing periods at Omega = {} are about {} \
                 integration steps, more than the limit of {} (about a minute); use \
                 --max-transient {} or less",
                num(periods),
                num(omega),
                num(steps),
                num(MAX_STEPS),
                num(room)
            );
        }
        bail!(
            "--omega: {} forcing periods at Omega = {} are about {} integration steps, more \
             than the limit of {} (about a minute); use a higher --omega or fewer --periods",
            num(periods),
            num(omega),
            num(steps),
            num(MAX_STEPS)
        );
    }
    // One integrator call covers at most the recorded window or a chunk of 8 periods.
    options.integrator.max_steps = step_limit(steps * (args.periods.max(8) as f64) / periods);
    let mut progress = Progress::spinner("steady state");
    progress.set_message(format!("Omega = {}", num(omega)));
    let state = steady_state(&choice.system, omega, &rest, &options);
    progress.finish();
    let state = state?;
    finite_state(&state)?;
    if !state.stationary {
        warnln!(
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
    if let Some(report) = report {
        report.series = std::iter::once(("time".to_string(), state.time.clone()))
            .chain(
                choice
                    .dof_names
                    .iter()
                    .cloned()
                    .zip(state.displacements.clone()),
            )
            .collect();
        report.json = summary;
        return Ok(());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else {
        outln!(
            "Omega = {}: {} ({}), max |{}| = {:.6}, first harmonic {:.6}",
            num(omega),
            state.classification.label(),
            settling(&state),
            choice.dof_names[dof],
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
    Ok(())
}

/// Refuses a steady state holding a non-finite number before anything is written.
fn finite_state(s: &SteadyState) -> Result<()> {
    let finite = s
        .max_abs
        .iter()
        .chain(&s.amplitude_h1)
        .all(|v| v.is_finite())
        && s.displacements.iter().flatten().all(|v| v.is_finite())
        && s.dominant_frequencies
            .iter()
            .all(|p| p.angular().is_finite())
        && [s.drift, s.evidence.spread].iter().all(|v| v.is_finite());
    if !finite {
        bail!(
            "steady state at Omega = {}: the response is not finite (nothing written)",
            num(s.omega)
        );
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
    report: Option<&mut Report>,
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
    if let Some(report) = report {
        report.json = Value::Array(states.iter().map(|s| steady_json(s, dof)).collect());
        return Ok(());
    }
    if args.json {
        let list: Vec<Value> = states.iter().map(|s| steady_json(s, dof)).collect();
        outln!("{}", serde_json::to_string_pretty(&list)?)?;
    } else {
        outln!(
            "omega        classification   max |{}|",
            choice.dof_names[dof]
        )?;
        for s in states {
            outln!(
                "{:<12.6} {:<16} {:.6}",
                s.omega,
                s.classification.label(),
                s.max_abs[dof]
            )?;
        }
    }
    Ok(())
}

fn report_linear(
    args: &SimulateArgs,
    choice: &SystemChoice,
    dof: usize,
    r: &SweepRecord,
    report: Option<&mut Report>,
) -> Result<()> {
    let tau = std::f64::consts::TAU;
    let finite = |x: &Vec<f64>| x.iter().all(|v| v.is_finite());
    if r.time.is_empty() || !(r.response.iter().all(finite) && r.envelope.iter().all(finite)) {
        bail!("continuous sweep: the response is not finite (nothing written)");
    }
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
    if let Some(report) = report {
        let omega: Vec<f64> = r.frequency.iter().map(|f| tau * f).collect();
        report.series = [
            ("time".to_string(), r.time.clone()),
            ("omega".into(), omega),
        ]
        .into_iter()
        .chain(choice.dof_names.iter().cloned().zip(r.response.clone()))
        .chain(
            choice
                .dof_names
                .iter()
                .map(|n| format!("envelope_{n}"))
                .zip(r.envelope.clone()),
        )
        .collect();
        report.json = summary;
        return Ok(());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else {
        outln!(
            "sweep {:.4} -> {:.4}: {} samples, envelope max |{}| = {:.6} at Omega = {:.5}",
            tau * r.frequency[0],
            tau * r.frequency[r.frequency.len() - 1],
            r.time.len(),
            choice.dof_names[dof],
            emax,
            tau * r.frequency[jmax]
        )?;
    }
    Ok(())
}

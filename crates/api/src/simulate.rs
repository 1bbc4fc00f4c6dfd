//! `simulate`: direct time integration (DOP853) of the PPF system of eq. (5)-(6) or a
//! general system file: a steady state at one frequency (`omega = W`), a stepped sine sweep
//! (`sweep = up|down`, `omega = MIN:MAX`, `step = S`) or a continuous linear sweep
//! (`rate = R`, `omega = MIN:MAX`). Every run starts from rest.
//!
//! Frequencies are angular, in the system's time unit (Ω for the normalised PPF system);
//! `rate` is `dΩ/dt`.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use nppf_engine::signal::EnvelopeMethod;
use nppf_engine::system::MechanicalSystem;
use nppf_engine::time::{
    estimated_steps, fastest_rate, frequency_scale, linear_sweep, omega_steps, steady_state,
    stepped_sweep, Classification, Dop853Options, LinearSweepOptions, SteadyState,
    SteadyStateOptions, SweepRecord,
};
use serde_json::{json, Value};

use crate::params::{parse_range, PpfArgs, SystemChoice};
use crate::progress::{Progress, Stage};
use crate::text::num;

/// Direction of a stepped sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Direction {
    Up,
    Down,
}

/// What `simulate` computes: the system (the PPF flags or `system`), the frequency or
/// range and the kind of run, the recording.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct SimulateRequest {
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub ppf: PpfArgs,
    /// A general system file (TOML) instead of the PPF system.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub system: Option<PathBuf>,
    /// W for a steady state, or MIN:MAX with --sweep or --rate.
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "W|MIN:MAX",
            allow_hyphen_values = true,
            required = true
        )
    )]
    #[serde(deserialize_with = "omega_text")]
    pub omega: Option<String>,
    /// A stepped sweep in this direction over --omega MIN:MAX.
    #[cfg_attr(feature = "clap", arg(long, value_enum, conflicts_with = "rate"))]
    pub sweep: Option<Direction>,
    /// Frequency step of a stepped sweep (default: the range / 50).
    #[cfg_attr(
        feature = "clap",
        arg(long, requires = "sweep", allow_negative_numbers = true)
    )]
    pub step: Option<f64>,
    /// A continuous linear sweep at this rate dOmega/dt over --omega MIN:MAX (MIN:MAX
    /// in the order swept).
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub rate: Option<f64>,
    /// Forcing periods recorded at each steady state.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, default_value_t = 64)
    )]
    pub periods: usize,
    /// Largest number of transient periods before recording.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, default_value_t = 1000)
    )]
    pub max_transient: usize,
    /// DOF whose response is reported (default 0: y1).
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub output_dof: Option<usize>,
}

impl Default for SimulateRequest {
    fn default() -> Self {
        Self {
            ppf: PpfArgs::default(),
            system: None,
            omega: None,
            sweep: None,
            step: None,
            rate: None,
            periods: 64,
            max_transient: 1000,
            output_dof: None,
        }
    }
}

/// `omega` from the CLI's text (`W` or `MIN:MAX`), one number, or a pair `[MIN, MAX]`,
/// into the text the run parses (numbers in Rust's shortest round-trip form).
fn omega_text<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum Omega {
        One(f64),
        Text(String),
        Pair(f64, f64),
    }
    Ok(
        match <Option<Omega> as serde::Deserialize>::deserialize(d)? {
            None => None,
            Some(Omega::One(w)) => Some(format!("{w:?}")),
            Some(Omega::Text(t)) => Some(t),
            Some(Omega::Pair(a, b)) => Some(format!("{a:?}:{b:?}")),
        },
    )
}

/// The run `simulate` made.
#[derive(Debug, Clone, PartialEq)]
pub enum Run {
    /// The steady state at one frequency, with its time series.
    Steady(SteadyState),
    /// The steady states of a stepped sweep, in the order swept (no time series).
    Stepped(Vec<SteadyState>),
    /// The record of a continuous linear sweep (its frequencies in Hz: Ω / 2π).
    Sweep(SweepRecord),
}

/// What `simulate` found: the run, the names of the system's DOFs (`y1`, `y2` for the
/// PPF system, `q0`, `q1`, ... for a file) and the DOF reported.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateResult {
    pub run: Run,
    pub dof_names: Vec<String>,
    pub output_dof: usize,
    pub warnings: Vec<String>,
}

/// The most integration steps a run may take: about a minute on the 2-core reference
/// machine (DOP853 on the PPF system: about 0.7 million steps a second). A run estimated
/// above it ([`estimated_steps`]) is refused with the estimate.
pub const MAX_STEPS: f64 = 3e7;

/// The cost of one integration step of `system` in steps of the PPF system (2 DOFs),
/// which [`MAX_STEPS`] counts: DOP853 evaluates the dense right-hand side 12 times a
/// step, each `O(N²)` (the mass solve, damping and stiffness), so `1 + N² / 200`,
/// measured on a 300-DOF chain (0.63 ms a step against the PPF system's 1.4 µs: 450).
pub fn step_cost(system: &MechanicalSystem) -> f64 {
    let n = system.dofs() as f64;
    1.0 + n * n / 200.0
}

/// What a limit's message adds for a large system: why its limit is lower.
fn dofs_note(system: &MechanicalSystem) -> String {
    let cost = step_cost(system);
    if cost < 2.0 {
        String::new()
    } else {
        format!(
            ": {} DOFs, each step as costly as {} of the PPF system's",
            system.dofs(),
            num(cost.round())
        )
    }
}

/// [`MAX_STEPS`] in steps of `system`.
fn max_steps(system: &MechanicalSystem) -> f64 {
    MAX_STEPS / step_cost(system)
}

/// `omega` must lie within this factor of the system's frequency scale (`sqrt(‖M⁻¹K‖)`,
/// about 1 for the PPF system) either way: further below, the response is the static
/// deflection to 1e-6; further above, the mass-line response `F / (M Ω²)`, nothing left to
/// integrate (and the forcing period leaves the range of the integrator's time steps).
pub const OMEGA_SPAN: f64 = 1e3;

/// The most frequencies of a stepped sweep.
pub const MAX_FREQUENCIES: usize = 100_000;

/// The most recorded periods (`periods`): 64 samples each, kept in memory.
pub const MAX_PERIODS: usize = 10_000;

/// The fewest forcing periods (of its highest frequency) a continuous sweep lasts.
const MIN_SWEEP_PERIODS: f64 = 10.0;

/// The range of `omega` for `system`: [`OMEGA_SPAN`] either side of its frequency scale.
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
            shown(value)
        );
    }
    Ok(())
}

/// A number for a message: short, `NaN` and `inf` as themselves.
fn shown(v: f64) -> String {
    if v.is_finite() {
        num(v)
    } else {
        v.to_string()
    }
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

/// Runs `simulate`: DOP853 from rest on the PPF system of eq. (5)-(6) (tuned by eq. 11,
/// 14, 37 unless the flags say otherwise) or on the request's `system` file
/// ([`SystemChoice::from_args`]): a steady state classified by its Poincaré section, a
/// stepped sweep of steady states, or a continuous linear sweep with its envelope.
pub fn simulate(
    request: &SimulateRequest,
    progress: &dyn Progress,
) -> crate::Result<SimulateResult> {
    let (run, warnings) = crate::progress::run(progress, || {
        let choice = SystemChoice::from_args(&request.ppf, request.system.as_ref())?;
        compute(request, &choice, progress)
    })?;
    Ok(SimulateResult { warnings, ..run })
}

/// Runs `simulate` on a chosen system (the PPF system, a file, or one a library caller
/// built): the request's `ppf` flags and `system` are not read.
pub fn simulate_on(
    request: &SimulateRequest,
    choice: &SystemChoice,
    progress: &dyn Progress,
) -> crate::Result<SimulateResult> {
    let (run, warnings) = crate::progress::run(progress, || compute(request, choice, progress))?;
    Ok(SimulateResult { warnings, ..run })
}

/// The run, its warnings given through [`crate::warn!`].
fn compute(
    request: &SimulateRequest,
    choice: &SystemChoice,
    progress: &dyn Progress,
) -> Result<SimulateResult> {
    let dof = choice.output_dof(request.output_dof)?;
    let done = |run| SimulateResult {
        run,
        dof_names: choice.dof_names.clone(),
        output_dof: dof,
        warnings: Vec::new(),
    };
    let omega_text = request
        .omega
        .as_deref()
        .context("--omega: required (W for a steady state, or MIN:MAX with --sweep or --rate)")?;
    let n = choice.system.dofs();
    let rest = vec![0.0; 2 * n];
    let defaults = SteadyStateOptions::default();
    let min_periods = 2 * defaults.max_subharmonic;
    if !(min_periods..=MAX_PERIODS).contains(&request.periods) {
        bail!(
            "--periods: must be from {min_periods} (twice the largest subharmonic order \
             looked for) to {MAX_PERIODS}, got {}",
            request.periods
        );
    }
    let mut options = SteadyStateOptions {
        max_transient_periods: request.max_transient,
        record_periods: request.periods,
        output_dof: dof,
        ..defaults
    };
    let bounds = omega_bounds(&choice.system);
    let tau = std::f64::consts::TAU;
    if let Some(rate) = request.rate {
        let [from, to] = parse_range("--omega", omega_text)?;
        check_omega(from, bounds)?;
        check_omega(to, bounds)?;
        if !(rate.is_finite() && rate > 0.0) {
            bail!("--rate: must be positive and finite, got {}", shown(rate));
        }
        let (width, top) = ((to - from).abs(), from.max(to));
        let fastest = width * top / (tau * MIN_SWEEP_PERIODS);
        if rate > fastest {
            bail!(
                "--rate: the sweep over {} must last at least {} periods of its highest \
                 frequency; use --rate {} or less, got {}",
                omega_text,
                num(MIN_SWEEP_PERIODS),
                num(fastest),
                num(rate)
            );
        }
        let mut integrator = Dop853Options::default().with_tolerances(1e-9, 1e-12);
        let duration = width / rate;
        let steps = estimated_steps(&choice.system, duration, top, integrator.rtol);
        let limit = max_steps(&choice.system);
        if steps > limit {
            bail!(
                "--rate: a sweep over {} at {} lasts {} time units, about {} integration \
                 steps, more than the limit of {} (about a minute{}); use --rate {} or more",
                omega_text,
                num(rate),
                num(duration),
                num(steps),
                num(limit),
                dofs_note(&choice.system),
                num(rate * steps / limit)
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
        let mut stage = Stage::bar(progress, "sweep");
        let record = linear_sweep(&choice.system, &rest, &sweep, |f| stage.set_fraction(f));
        stage.finish();
        let record = record?;
        let finite = |x: &Vec<f64>| x.iter().all(|v| v.is_finite());
        if record.time.is_empty()
            || !(record.response.iter().all(finite) && record.envelope.iter().all(finite))
        {
            bail!("continuous sweep: the response is not finite (nothing written)");
        }
        return Ok(done(Run::Sweep(record)));
    }
    if let Some(direction) = request.sweep {
        let [a, b] = parse_range("--omega", omega_text)?;
        check_omega(a, bounds)?;
        check_omega(b, bounds)?;
        let (lo, hi) = (a.min(b), a.max(b));
        let width = hi - lo;
        let step = request.step.unwrap_or(width / 50.0);
        if !(step.is_finite() && step > 0.0 && step <= width) {
            bail!(
                "--step: must be positive and at most the range's width {}, got {}",
                num(width),
                shown(step)
            );
        }
        let count = (width / step + 1e-9).floor() + 1.0;
        // Worst case per frequency (every transient period run), the lower end dearest.
        let (per_frequency, periods) = [lo, hi]
            .map(|w| steady_work(&choice.system, w, &options))
            .into_iter()
            .fold((0.0f64, 0.0f64), |(s, p), (a, b)| (s.max(a), p.max(b)));
        let limit = max_steps(&choice.system);
        let most = (limit / per_frequency).floor().min(MAX_FREQUENCIES as f64);
        if count > most {
            let hint = if most >= 2.0 {
                format!("use --step {} or more", num(width / (most - 1.0)))
            } else {
                "lower --max-transient or --periods".into()
            };
            bail!(
                "--step: {} in steps of {} is {} frequencies of up to {} forcing periods each \
                 (--max-transient {} + --periods {}), about {} integration steps; the limits \
                 are {MAX_FREQUENCIES} frequencies and {} steps (about a minute{}); {hint}",
                omega_text,
                num(step),
                num(count),
                num(periods),
                request.max_transient,
                request.periods,
                num(count * per_frequency),
                num(limit),
                dofs_note(&choice.system)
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
        let mut stage = Stage::bar(progress, "stepped sweep");
        let states = stepped_sweep(&choice.system, &omegas, &rest, &options, |f| {
            stage.set_fraction(f)
        });
        stage.finish();
        let states = states?;
        for s in &states {
            finite_state(s)?;
        }
        return Ok(done(Run::Stepped(states)));
    }
    if omega_text.contains(':') {
        bail!("--omega: a range needs --sweep or --rate; give one frequency W for a steady state");
    }
    let omega: f64 = omega_text
        .trim()
        .parse()
        .with_context(|| format!("--omega: {omega_text:?} is not a number"))?;
    check_omega(omega, bounds)?;
    let (steps, periods) = steady_work(&choice.system, omega, &options);
    let limit = max_steps(&choice.system);
    if steps > limit {
        let per_period = steps / periods;
        let room = (limit / per_period).floor() - request.periods as f64;
        if room >= 1.0 {
            bail!(
                "--max-transient: up to {} forcing periods at Omega = {} are about {} \
                 integration steps, more than the limit of {} (about a minute{}); use \
                 --max-transient {} or less",
                num(periods),
                num(omega),
                num(steps),
                num(limit),
                dofs_note(&choice.system),
                num(room)
            );
        }
        bail!(
            "--omega: {} forcing periods at Omega = {} are about {} integration steps, more \
             than the limit of {} (about a minute{}); use a higher --omega or fewer --periods",
            num(periods),
            num(omega),
            num(steps),
            num(limit),
            dofs_note(&choice.system)
        );
    }
    // One integrator call covers at most the recorded window or a chunk of 8 periods.
    options.integrator.max_steps = step_limit(steps * (request.periods.max(8) as f64) / periods);
    let mut stage = Stage::spinner(progress, "steady state");
    stage.set_message(format!("Omega = {}", num(omega)));
    let state = steady_state(&choice.system, omega, &rest, &options);
    stage.finish();
    let state = state?;
    finite_state(&state)?;
    if !state.stationary {
        crate::warn!(
            "warning: the Poincaré section was still drifting after {} periods (its halves differ by {}); \
             the classification may describe the transient (raise --max-transient)",
            state.transient_periods,
            num(state.drift)
        );
    }
    Ok(done(Run::Steady(state)))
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

/// The JSON summary of one steady state, `dof` the reported DOF.
pub fn steady_json(s: &SteadyState, dof: usize) -> Value {
    json!({
        "omega": s.omega,
        "classification": s.classification.label(),
        "subharmonic_order": match s.classification {
            Classification::Subharmonic { k } => Some(k),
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

/// The sample where the envelope of `dof` in a continuous sweep peaks, and the peak (the
/// first sample and 0 when it never rises above 0).
pub fn envelope_peak(r: &SweepRecord, dof: usize) -> (usize, f64) {
    r.envelope[dof].iter().enumerate().fold(
        (0, 0.0f64),
        |(i, m), (j, &v)| if v > m { (j, v) } else { (i, m) },
    )
}

impl SimulateResult {
    /// The object (a steady state, a continuous sweep) or list of objects (a stepped
    /// sweep) the CLI's `--json` prints.
    pub fn to_json(&self) -> Value {
        let dof = self.output_dof;
        match &self.run {
            Run::Steady(s) => steady_json(s, dof),
            Run::Stepped(states) => {
                Value::Array(states.iter().map(|s| steady_json(s, dof)).collect())
            }
            Run::Sweep(r) => {
                let tau = std::f64::consts::TAU;
                let (jmax, emax) = envelope_peak(r, dof);
                json!({
                    "omega_start": tau * r.frequency.first().copied().unwrap_or(0.0),
                    "omega_end": tau * r.frequency.last().copied().unwrap_or(0.0),
                    "samples": r.time.len(),
                    "envelope_max": emax,
                    "envelope_max_omega": tau * r.frequency[jmax],
                })
            }
        }
    }

    /// The time histories as named series: a steady state's `time` and displacements (by
    /// DOF name), a continuous sweep's `time`, `omega`, displacements and
    /// `envelope_<name>`s; none for a stepped sweep.
    pub fn series(&self) -> Vec<(String, Vec<f64>)> {
        let names = self.dof_names.iter().cloned();
        match &self.run {
            Run::Steady(s) => std::iter::once(("time".to_string(), s.time.clone()))
                .chain(names.zip(s.displacements.clone()))
                .collect(),
            Run::Stepped(_) => Vec::new(),
            Run::Sweep(r) => {
                let omega: Vec<f64> = r
                    .frequency
                    .iter()
                    .map(|f| std::f64::consts::TAU * f)
                    .collect();
                [
                    ("time".to_string(), r.time.clone()),
                    ("omega".into(), omega),
                ]
                .into_iter()
                .chain(names.zip(r.response.clone()))
                .chain(
                    self.dof_names
                        .iter()
                        .map(|n| format!("envelope_{n}"))
                        .zip(r.envelope.clone()),
                )
                .collect()
            }
        }
    }

    /// Writes the CSV of the CLI's `--out`: the time series of a steady state or a
    /// continuous sweep, the per-frequency results of a stepped sweep.
    pub fn write_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let names = &self.dof_names;
        match &self.run {
            Run::Steady(state) => {
                writeln!(w, "time,{}", names.join(","))?;
                for (j, t) in state.time.iter().enumerate() {
                    let row: Vec<String> = state
                        .displacements
                        .iter()
                        .map(|q| format!("{:.10e}", q[j]))
                        .collect();
                    writeln!(w, "{t:.10},{}", row.join(","))?;
                }
            }
            Run::Stepped(states) => {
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
                    let h: Vec<String> =
                        s.amplitude_h1.iter().map(|v| format!("{v:.10e}")).collect();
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
            }
            Run::Sweep(r) => {
                let env: Vec<String> = names.iter().map(|s| format!("envelope_{s}")).collect();
                writeln!(w, "time,omega,{},{}", names.join(","), env.join(","))?;
                for j in 0..r.time.len() {
                    let q: Vec<String> =
                        r.response.iter().map(|x| format!("{:.8e}", x[j])).collect();
                    let e: Vec<String> =
                        r.envelope.iter().map(|x| format!("{:.8e}", x[j])).collect();
                    writeln!(
                        w,
                        "{:.8},{:.8},{},{}",
                        r.time[j],
                        std::f64::consts::TAU * r.frequency[j],
                        q.join(","),
                        e.join(",")
                    )?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(all(test, feature = "clap"))]
mod clap_tests {
    use super::*;
    use crate::clap_parse::request;

    #[test]
    fn the_default_is_what_the_cli_parses_without_flags() {
        // --omega is required on the command line; the default has none.
        let parsed: SimulateRequest = request(&["--omega", "1.2"]).unwrap();
        let default = SimulateRequest {
            omega: Some("1.2".into()),
            ..SimulateRequest::default()
        };
        assert_eq!(format!("{parsed:?}"), format!("{default:?}"));
        assert!(request::<SimulateRequest>(&[]).is_err());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Silent;
    use nppf_engine::nalgebra::DMatrix;

    #[test]
    fn a_large_system_has_a_lower_step_limit_named_in_the_refusal() {
        // 300 DOFs: 1 + 300² / 200 = 451 PPF steps a step, so 3e7 / 451 = 66519 steps.
        let n = 300;
        let k = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 if i == n - 1 => 1.0,
            0 => 2.0,
            1 => -1.0,
            _ => 0.0,
        });
        let mut force = vec![0.0; n];
        force[n - 1] = 0.1;
        let system =
            MechanicalSystem::new(DMatrix::identity(n, n), &k * 0.01, k, force, Vec::new())
                .unwrap();
        assert_eq!(step_cost(&system), 451.0);
        assert!((max_steps(&system) - 3e7 / 451.0).abs() < 1e-6);
        assert!(dofs_note(&system).contains("300 DOFs, each step as costly as 451"));
        // The 2-DOF PPF system is the unit.
        let two = MechanicalSystem::new(
            DMatrix::identity(2, 2),
            DMatrix::identity(2, 2) * 0.01,
            DMatrix::identity(2, 2),
            vec![1.0, 0.0],
            Vec::new(),
        )
        .unwrap();
        assert_eq!(step_cost(&two), 1.02);
    }

    fn request(json: Value) -> SimulateRequest {
        serde_json::from_value(json).unwrap()
    }

    #[test]
    fn requests_read_the_python_keywords() {
        let r = request(json!({"omega": [1.0, 1.1], "sweep": "down", "g": 0.1}));
        assert_eq!(r.omega.as_deref(), Some("1.0:1.1"));
        assert_eq!(
            (r.sweep, r.ppf.g, r.periods),
            (Some(Direction::Down), Some(0.1), 64)
        );
        assert_eq!(request(json!({"omega": 1.2})).omega.as_deref(), Some("1.2"));
        assert!(serde_json::from_value::<SimulateRequest>(json!({"omeg": 1.2})).is_err());
        let e = simulate(&SimulateRequest::default(), &Silent).unwrap_err();
        assert_eq!(e.key(), Some("omega"));
    }

    #[test]
    fn a_linear_steady_state_has_the_closed_form_amplitude() {
        // Without a controller and with delta = 0 the system is y'' + 2 zeta y' + y =
        // cos(Omega t): |Y| = 1 / sqrt((1 - Omega^2)^2 + (2 zeta Omega)^2).
        let (zeta, omega) = (0.05f64, 0.8f64);
        let r = simulate(
            &request(json!({
                "controller": "none", "delta": 0.0, "zeta": zeta, "omega": omega,
                "max_transient": 400,
            })),
            &Silent,
        )
        .unwrap();
        let exact = 1.0 / ((1.0 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2)).sqrt();
        let Run::Steady(s) = &r.run else {
            panic!("{:?}", r.run)
        };
        assert!(
            (s.amplitude_h1[0] - exact).abs() < 1e-4 * exact,
            "{} vs {exact}",
            s.amplitude_h1[0]
        );
        let j = r.to_json();
        assert_eq!(j["amplitude_h1"], json!(s.amplitude_h1[0]));
        assert_eq!(j["classification"], "periodic");
        let series = r.series();
        assert_eq!(series[0].0, "time");
        assert_eq!(series[1].0, "y1");
        assert_eq!(series[1].1.len(), series[0].1.len());
    }
}

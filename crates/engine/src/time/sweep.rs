//! Frequency sweeps by direct time integration: the stepped sine sweep (one steady state
//! per frequency, each started from the state the previous one reached, so the response
//! stays on its branch up to a fold and then jumps) and the continuous linear sine sweep.

use std::f64::consts::TAU;

use super::steady::{steady_state, SteadyState, SteadyStateOptions, MAX_SAMPLES};
use super::{Dop853, Dop853Options, Dop853Stats, ForcedOde, OutputTimes};
use crate::signal::{envelope, EnvelopeMethod};
use crate::system::MechanicalSystem;
use crate::EngineError;

/// `from, from ± step, from ± 2 step, …` towards `to`, up to and including `to` when it lies
/// on the grid (to `1e-9` steps); a sweep up when `to > from`, down when `to < from`.
pub fn omega_steps(from: f64, to: f64, step: f64) -> Result<Vec<f64>, EngineError> {
    if !(from.is_finite() && to.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "omega range: must be finite, got {from} to {to}"
        )));
    }
    if !(step > 0.0 && step.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "step: must be finite and positive, got {step}"
        )));
    }
    let intervals = ((to - from).abs() / step + 1e-9).floor();
    if intervals >= MAX_STEPS as f64 {
        return Err(EngineError::InvalidInput(format!(
            "step: {from} to {to} in steps of {step} is more than {MAX_STEPS} steps"
        )));
    }
    let direction = if to >= from { step } else { -step };
    Ok((0..=intervals as usize)
        .map(|i| from + i as f64 * direction)
        .collect())
}

/// The most frequencies [`omega_steps`] generates.
const MAX_STEPS: usize = 10_000_000;

/// A stepped sine sweep over `omegas` in the order given: the steady state at each Ω
/// ([`steady_state`]) starts from the final state of the previous one (the first from
/// `initial_state`), at the same forcing phase. `progress(fraction_done)` is called after
/// each frequency.
pub fn stepped_sweep<P: FnMut(f64)>(
    system: &MechanicalSystem,
    omegas: &[f64],
    initial_state: &[f64],
    options: &SteadyStateOptions,
    mut progress: P,
) -> Result<Vec<SteadyState>, EngineError> {
    if omegas.is_empty() {
        return Err(EngineError::InvalidInput(
            "omegas: the sweep needs at least one frequency".into(),
        ));
    }
    let mut results: Vec<SteadyState> = Vec::with_capacity(omegas.len());
    for (i, &omega) in omegas.iter().enumerate() {
        let start = results.last().map_or(initial_state, |r| &r.final_state);
        let result = steady_state(system, omega, start, options).map_err(|e| match e {
            EngineError::Diverged(m) => {
                EngineError::Diverged(format!("stepped sweep, step {i}: {m}"))
            }
            other => other,
        })?;
        results.push(result);
        progress((i + 1) as f64 / omegas.len() as f64);
    }
    Ok(results)
}

/// Options of [`linear_sweep`]. Frequencies are in cycles per unit time (`Ω = 2π f`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSweepOptions {
    /// Instantaneous frequency at `t = 0`, non-negative.
    pub f_start: f64,
    /// Instantaneous frequency at the end, non-negative and different from `f_start`.
    pub f_end: f64,
    /// `|df/dt|`, positive; the sweep lasts `|f_end − f_start| / rate`.
    pub rate: f64,
    /// Samples per unit time, above twice the highest swept frequency.
    pub sample_rate: f64,
    /// DOFs whose displacement is recorded.
    pub dofs: Vec<usize>,
    pub integrator: Dop853Options,
    pub envelope: EnvelopeMethod,
}

impl Default for LinearSweepOptions {
    /// 0.1 to 0.3 cycles per unit time (around a unit natural frequency, 1/(2π) ≈ 0.16)
    /// at `1e-4` per unit time, 20 samples per unit time, DOF 0, DOP853 at
    /// `rtol = 1e-9`, `atol = 1e-12`, and the peak-hold envelope.
    fn default() -> Self {
        Self {
            f_start: 0.1,
            f_end: 0.3,
            rate: 1e-4,
            sample_rate: 20.0,
            dofs: vec![0],
            integrator: Dop853Options::default().with_tolerances(1e-9, 1e-12),
            envelope: EnvelopeMethod::default(),
        }
    }
}

/// The record of a [`linear_sweep`], one entry per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRecord {
    /// `t_j = j / sample_rate` from 0 to the end of the sweep.
    pub time: Vec<f64>,
    /// The instantaneous frequency `f(t_j) = f_start + r t_j`.
    pub frequency: Vec<f64>,
    /// The recorded DOFs, as in the options.
    pub dofs: Vec<usize>,
    /// `response[i][j] = q_{dofs[i]}(t_j)`.
    pub response: Vec<Vec<f64>>,
    /// The envelope of each response.
    pub envelope: Vec<Vec<f64>>,
    /// `[q, q']` at the end of the sweep.
    pub final_state: Vec<f64>,
    pub stats: Dop853Stats,
}

/// A linear sine sweep: `system` forced by `f cos(φ(t))` with the phase
/// `φ(t) = 2π (f_start t + r t² / 2)`, so the instantaneous frequency is
/// `φ'(t) / 2π = f_start + r t` (`r = ±rate` towards `f_end`), integrated from
/// `initial_state = [q, q']` at `t = 0` and sampled at `sample_rate` by the integrator's
/// dense output. The sample buffers are allocated once for the known number of samples,
/// so nothing is allocated while integrating. `progress(fraction_done)` is called about
/// 200 times during the integration and with 1 at the end.
pub fn linear_sweep<P: FnMut(f64)>(
    system: &MechanicalSystem,
    initial_state: &[f64],
    options: &LinearSweepOptions,
    mut progress: P,
) -> Result<SweepRecord, EngineError> {
    let n = system.dofs();
    let LinearSweepOptions {
        f_start,
        f_end,
        rate,
        sample_rate,
        ..
    } = *options;
    let invalid = |msg: String| Err(EngineError::InvalidInput(msg));
    if !(f_start >= 0.0 && f_end >= 0.0 && f_start.is_finite() && f_end.is_finite())
        || f_start == f_end
    {
        return invalid(format!(
            "f_start, f_end: must be finite, non-negative and different, got {f_start} and {f_end}"
        ));
    }
    if !(rate > 0.0 && rate.is_finite()) {
        return invalid(format!("rate: must be finite and positive, got {rate}"));
    }
    if !(sample_rate > 2.0 * f_start.max(f_end) && sample_rate.is_finite()) {
        return invalid(format!(
            "sample_rate: must be finite and above twice the highest frequency ({}), got {sample_rate}",
            2.0 * f_start.max(f_end)
        ));
    }
    if options.dofs.is_empty() || options.dofs.iter().any(|&d| d >= n) {
        return invalid(format!(
            "dofs: need at least one DOF, each below {n} (counted from 0), got {:?}",
            options.dofs
        ));
    }
    if initial_state.len() != 2 * n || initial_state.iter().any(|v| !v.is_finite()) {
        return invalid(format!(
            "initial_state: expected {} finite values [q, q'], got {}",
            2 * n,
            initial_state.len()
        ));
    }
    let r = if f_end > f_start { rate } else { -rate };
    let duration = (f_end - f_start) / r;
    let last = (duration * sample_rate + 1e-9).floor();
    if last >= MAX_SAMPLES as f64 {
        return invalid(format!(
            "rate, sample_rate: the sweep would take more than {MAX_SAMPLES} samples"
        ));
    }
    let samples = last as usize + 1;

    // Hysteretic elements' sliders (if any) start at rest: y = [q, q', 0].
    let dim = 2 * n + system.internal_states();
    let mut solver = Dop853::new(dim, options.integrator)?;
    let mut ode = ForcedOde::new(system, move |t: f64| {
        (TAU * (f_start * t + 0.5 * r * t * t)).cos()
    });
    let mut y = initial_state.to_vec();
    y.resize(dim, 0.0);
    let mut time = Vec::with_capacity(samples);
    let mut frequency = Vec::with_capacity(samples);
    let mut response: Vec<Vec<f64>> = options
        .dofs
        .iter()
        .map(|_| Vec::with_capacity(samples))
        .collect();
    let stride = (samples / 200).max(1);
    progress(0.0);
    let stats = solver.integrate_dense(
        &mut ode,
        0.0,
        &mut y,
        duration,
        OutputTimes::Uniform {
            start: 0.0,
            step: 1.0 / sample_rate,
        },
        |t, state| {
            if time.len() == samples {
                return;
            }
            time.push(t);
            frequency.push(f_start + r * t);
            for (out, &dof) in response.iter_mut().zip(&options.dofs) {
                out.push(state[dof]);
            }
            if time.len() % stride == 0 {
                progress(time.len() as f64 / samples as f64);
            }
        },
    );
    let stats = stats.map_err(|e| match e {
        EngineError::Diverged(m) => EngineError::Diverged(format!("linear sweep: {m}")),
        other => other,
    })?;
    let envelope = response
        .iter()
        .map(|x| envelope(x, options.envelope))
        .collect::<Result<Vec<_>, _>>()?;
    progress(1.0);
    Ok(SweepRecord {
        time,
        frequency,
        dofs: options.dofs.clone(),
        response,
        envelope,
        final_state: y,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn omega_grids() {
        let up = omega_steps(1.0, 1.5, 0.1).unwrap();
        assert_eq!(up.len(), 6);
        assert!((up[5] - 1.5).abs() < 1e-12);
        let down = omega_steps(2.0, 1.75, 0.1).unwrap();
        assert_eq!(down.len(), 3);
        assert!((down[2] - 1.8).abs() < 1e-12);
        assert_eq!(omega_steps(1.0, 1.0, 0.1).unwrap(), vec![1.0]);
        assert!(omega_steps(1.0, 2.0, 0.0).is_err());
        assert!(omega_steps(1.0, f64::NAN, 0.1).is_err());
        assert!(omega_steps(0.0, 1.0, 1e-300).is_err());
    }
}

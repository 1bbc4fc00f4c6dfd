//! Steady-state response of a [`MechanicalSystem`] to `f cos(Ω t)` by direct time
//! integration. The state sampled once per forcing period `T = 2π/Ω` (the Poincaré
//! section of the stroboscopic map) is followed until it settles; then a window of whole
//! periods is recorded and the response is classified from its section as periodic with
//! period `T`, subharmonic with period `k T`, or neither (quasi-periodic or chaotic), with
//! the evidence: return distances of the section, its spread, and the dominant frequencies
//! of the recorded output.

use std::f64::consts::TAU;

use super::{Dop853, Dop853Options, Dop853Stats, Harmonic, HarmonicOde, OutputTimes};
use crate::signal::{dominant_frequencies, peak_abs, PeakOptions, SpectralPeak};
use crate::system::MechanicalSystem;
use crate::EngineError;

/// Options of [`steady_state`].
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyStateOptions {
    pub integrator: Dop853Options,
    /// The transient ends after at most this many forcing periods (0: record at once).
    pub max_transient_periods: usize,
    /// The section has settled when the relative distance `‖s_n − s_{n−k}‖ / max(‖s_n‖,
    /// ‖s_{n−k}‖)` of section points `k` periods apart (some `k ≤ max_subharmonic`) stays
    /// below this for `settle_periods` consecutive periods. With a contraction `ρ` per
    /// period, the remaining distance to the attractor is about `tolerance / (1 − ρ)`.
    pub tolerance: f64,
    /// Consecutive periods the settling test must pass, at least 1.
    pub settle_periods: usize,
    /// Whole forcing periods recorded after the transient, at least `2 max_subharmonic`.
    pub record_periods: usize,
    /// Samples per forcing period in the recorded window, at least 8.
    pub samples_per_period: usize,
    /// Largest subharmonic order `k` (period `k T`) looked for, at least 1.
    pub max_subharmonic: usize,
    /// A recorded section with return distance (see [`PoincareEvidence`]) below this for
    /// some `k` is `k T`-periodic.
    pub classify_tolerance: f64,
    /// The recorded section is stationary ([`SteadyState::stationary`]) when the bounding
    /// boxes of its two halves differ by at most this, relative to the section's size.
    pub stationary_tolerance: f64,
    /// The DOF whose recorded displacement gives the dominant frequencies.
    pub output_dof: usize,
    pub peaks: PeakOptions,
    /// Keep the recorded time series in the result (sweeps may not need them).
    pub keep_time_series: bool,
}

impl Default for SteadyStateOptions {
    /// DOP853 at `rtol = 1e-10`, `atol = 1e-12`; at most 1000 transient periods; settled
    /// at `1e-8` over 4 periods; 64 recorded periods of 64 samples; subharmonics up to
    /// `k = 8`, classified at `1e-6`; stationary at `2e-2`; dominant frequencies of DOF 0 with the default
    /// [`PeakOptions`]; time series kept.
    fn default() -> Self {
        Self {
            integrator: Dop853Options::default().with_tolerances(1e-10, 1e-12),
            max_transient_periods: 1000,
            tolerance: 1e-8,
            settle_periods: 4,
            record_periods: 64,
            samples_per_period: 64,
            max_subharmonic: 8,
            classify_tolerance: 1e-6,
            stationary_tolerance: 2e-2,
            output_dof: 0,
            peaks: PeakOptions::default(),
            keep_time_series: true,
        }
    }
}

impl SteadyStateOptions {
    fn validate(&self, dofs: usize) -> Result<(), EngineError> {
        let invalid = |msg: String| Err(EngineError::InvalidInput(msg));
        for (name, v) in [
            ("tolerance", self.tolerance),
            ("classify_tolerance", self.classify_tolerance),
            ("stationary_tolerance", self.stationary_tolerance),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return invalid(format!("{name}: must be finite and positive, got {v}"));
            }
        }
        if self.settle_periods == 0 {
            return invalid("settle_periods: must be at least 1".into());
        }
        if self.max_subharmonic == 0 {
            return invalid("max_subharmonic: must be at least 1".into());
        }
        if self.record_periods < 2 * self.max_subharmonic {
            return invalid(format!(
                "record_periods: must be at least 2 max_subharmonic = {}, got {}",
                2 * self.max_subharmonic,
                self.record_periods
            ));
        }
        if self.samples_per_period < 8 {
            return invalid(format!(
                "samples_per_period: must be at least 8, got {}",
                self.samples_per_period
            ));
        }
        if self
            .record_periods
            .checked_mul(self.samples_per_period)
            .map_or(true, |total| total > MAX_SAMPLES)
        {
            return invalid(format!(
                "record_periods * samples_per_period: at most {MAX_SAMPLES} samples"
            ));
        }
        if self.output_dof >= dofs {
            return invalid(format!(
                "output_dof: the system has {dofs} DOFs (counted from 0), got {}",
                self.output_dof
            ));
        }
        Ok(())
    }
}

/// The largest recorded window, in samples.
pub(super) const MAX_SAMPLES: usize = 100_000_000;

/// Forcing periods integrated per call of the integrator during the transient.
const TRANSIENT_CHUNK: usize = 8;

/// What kind of steady state a Poincaré section shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Classification {
    /// The section is one point: the response has the forcing period `T`.
    Periodic,
    /// The section cycles through `k ≥ 2` points: period `k T`.
    Subharmonic { k: usize },
    /// Neither within `max_subharmonic`: quasi-periodic, chaotic, or a longer period. The
    /// classification does not separate chaos from quasi-periodicity; the section (a closed
    /// curve for a quasi-periodic response) and the spectrum (discrete lines at
    /// combinations of two frequencies, or a broadband floor) are the evidence for that.
    QuasiPeriodic,
}

impl Classification {
    /// `periodic`, `subharmonic` or `quasi_periodic`.
    pub fn label(&self) -> &'static str {
        match self {
            Self::Periodic => "periodic",
            Self::Subharmonic { .. } => "subharmonic",
            Self::QuasiPeriodic => "quasi_periodic",
        }
    }
}

/// What the Poincaré section of a recorded window shows, relative to the size of the
/// section `S = max_n ‖s_n‖` (Euclidean norm of the state `[q, q']`).
#[derive(Debug, Clone, PartialEq)]
pub struct PoincareEvidence {
    /// `return_distances[k − 1] = max_n ‖s_n − s_{n−k}‖ / S` for `k = 1..=max_subharmonic`:
    /// near 0 when the response has period `k T`.
    pub return_distances: Vec<f64>,
    /// `max_n ‖s_n − s̄‖ / S`, the spread of the section about its mean `s̄`.
    pub spread: f64,
}

/// Classifies a sequence of section points (states one forcing period apart): the
/// smallest `k ≤ max_subharmonic` whose return distance is at most `tolerance` gives
/// [`Classification::Periodic`] (`k = 1`) or [`Classification::Subharmonic`]; none gives
/// [`Classification::QuasiPeriodic`]. Needs at least `2 max_subharmonic + 1` points of one
/// length. A section of zero states is periodic.
pub fn classify_section(
    section: &[Vec<f64>],
    max_subharmonic: usize,
    tolerance: f64,
) -> Result<(Classification, PoincareEvidence), EngineError> {
    if max_subharmonic == 0 || section.len() < 2 * max_subharmonic + 1 {
        return Err(EngineError::InvalidInput(format!(
            "section: need max_subharmonic >= 1 and at least 2 max_subharmonic + 1 points, \
             got max_subharmonic = {max_subharmonic} and {} points",
            section.len()
        )));
    }
    let dim = section[0].len();
    if dim == 0 || section.iter().any(|s| s.len() != dim) {
        return Err(EngineError::InvalidInput(
            "section: the points must be non-empty and of one length".into(),
        ));
    }
    if section.iter().flatten().any(|v| !v.is_finite()) {
        return Err(EngineError::InvalidInput(
            "section: every coordinate must be finite".into(),
        ));
    }
    if !(tolerance > 0.0 && tolerance.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "tolerance: must be finite and positive, got {tolerance}"
        )));
    }
    let scale = section.iter().map(|s| norm(s)).fold(0.0, f64::max);
    let relative = |d: f64| if scale > 0.0 { d / scale } else { 0.0 };
    let return_distances: Vec<f64> = (1..=max_subharmonic)
        .map(|k| {
            let d = (k..section.len())
                .map(|n| distance(&section[n], &section[n - k]))
                .fold(0.0, f64::max);
            relative(d)
        })
        .collect();
    let mean: Vec<f64> = (0..dim)
        .map(|i| section.iter().map(|s| s[i]).sum::<f64>() / section.len() as f64)
        .collect();
    let spread = relative(
        section
            .iter()
            .map(|s| distance(s, &mean))
            .fold(0.0, f64::max),
    );
    let classification = match return_distances.iter().position(|&d| d <= tolerance) {
        Some(0) => Classification::Periodic,
        Some(i) => Classification::Subharmonic { k: i + 1 },
        None => Classification::QuasiPeriodic,
    };
    Ok((
        classification,
        PoincareEvidence {
            return_distances,
            spread,
        },
    ))
}

/// The drift of a section: `max_i max(|lo_i − lo'_i|, |hi_i − hi'_i|) / S`, where
/// `[lo, hi]` and `[lo', hi']` are the bounding boxes (per coordinate) of the first and the
/// second half of the points and `S = max_n ‖s_n‖`. It is near 0 for a section on its
/// attractor, a point or a closed curve alike (for a curve, up to how densely each half
/// fills it), and of the order of the remaining transient for a section still converging.
/// Needs at least 2 points of one length; 0 for a section of zero states.
pub fn section_drift(section: &[Vec<f64>]) -> Result<f64, EngineError> {
    if section.len() < 2 {
        return Err(EngineError::InvalidInput(format!(
            "section: need at least 2 points, got {}",
            section.len()
        )));
    }
    let dim = section[0].len();
    if dim == 0 || section.iter().any(|s| s.len() != dim) {
        return Err(EngineError::InvalidInput(
            "section: the points must be non-empty and of one length".into(),
        ));
    }
    if section.iter().flatten().any(|v| !v.is_finite()) {
        return Err(EngineError::InvalidInput(
            "section: every coordinate must be finite".into(),
        ));
    }
    let scale = section.iter().map(|s| norm(s)).fold(0.0, f64::max);
    if scale == 0.0 {
        return Ok(0.0);
    }
    let half = section.len() / 2;
    let bounds = |points: &[Vec<f64>], i: usize| {
        points
            .iter()
            .map(|s| s[i])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let drift = (0..dim)
        .map(|i| {
            let (lo1, hi1) = bounds(&section[..half], i);
            let (lo2, hi2) = bounds(&section[section.len() - half..], i);
            (lo1 - lo2).abs().max((hi1 - hi2).abs())
        })
        .fold(0.0, f64::max);
    Ok(drift / scale)
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// A steady state found by [`steady_state`].
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    pub omega: f64,
    pub classification: Classification,
    pub evidence: PoincareEvidence,
    /// Whether the settling test passed before `max_transient_periods`: the section came
    /// to a fixed point of the `k`-fold map. A quasi-periodic (or chaotic) response never
    /// does, however long the transient; [`SteadyState::stationary`] tells whether it has
    /// reached its attractor.
    pub converged: bool,
    /// Whether the recorded section is stationary: the bounding boxes of its first and
    /// second halves agree within [`SteadyStateOptions::stationary_tolerance`] (see
    /// [`section_drift`]). A section still drifting towards its attractor is not.
    pub stationary: bool,
    /// The drift of the recorded section, [`section_drift`].
    pub drift: f64,
    /// Forcing periods integrated before the recorded window.
    pub transient_periods: usize,
    /// The recorded section: the state `[q, q']` (`[q, q', z]` with hysteretic elements)
    /// at the start of each recorded period and at the end.
    pub section: Vec<Vec<f64>>,
    /// Dominant frequencies of the output DOF's recorded displacement (cycles per unit
    /// time; [`SpectralPeak::angular`] compares with Ω), largest first.
    pub dominant_frequencies: Vec<SpectralPeak>,
    /// Per DOF, `max |q_i|` over the recorded window ([`peak_abs`] of the samples).
    pub max_abs: Vec<f64>,
    /// Per DOF, `sqrt(a² + b²)` with `a, b = (2/M) Σ_j q_i(t_j) (cos, sin)(Ω t_j)` over the
    /// `M` samples of the recorded whole periods: the first-harmonic amplitude (exact for
    /// harmonics below `samples_per_period / 2`).
    pub amplitude_h1: Vec<f64>,
    /// Sample times of the recorded window (empty unless `keep_time_series`).
    pub time: Vec<f64>,
    /// `displacements[i][j] = q_i(time[j])` (empty unless `keep_time_series`).
    pub displacements: Vec<Vec<f64>>,
    /// The state `[q, q']` (`[q, q', z]` with hysteretic elements) at the end of the
    /// recorded window, a whole number of periods from `t = 0` (the start of a next run at
    /// the same forcing phase).
    pub final_state: Vec<f64>,
    /// Work of the integrator over the whole run.
    pub stats: Dop853Stats,
}

/// The steady state of `system` under `f cos(Ω t)` reached from `initial_state = [q, q']`
/// at `t = 0`, or `[q, q', z]` for a system with internal states (hysteretic elements; a
/// `[q, q']` start puts every slider at `z = 0`). The section points and `final_state`
/// are the full state `[q, q', z]`.
///
/// The transient is integrated in whole periods, with the section point at each `t = n T`
/// from the dense output, until the section settles ([`SteadyStateOptions::tolerance`]) or
/// `max_transient_periods` have passed. Then `record_periods` periods are recorded at
/// `samples_per_period` samples per period, and the recorded section is classified by
/// [`classify_section`]. A trajectory that grows beyond the integrator's divergence bound
/// stops the run with [`EngineError::Diverged`].
///
/// ```
/// use nalgebra::DMatrix;
/// use nppf_engine::system::MechanicalSystem;
/// use nppf_engine::time::{steady_state, Classification, SteadyStateOptions};
/// // q'' + 0.1 q' + q = cos(Ω t) at resonance: amplitude 1 / (0.1 Ω) = 10.
/// let one = |v| DMatrix::from_element(1, 1, v);
/// let sys = MechanicalSystem::new(one(1.0), one(0.1), one(1.0), vec![1.0], vec![]).unwrap();
/// let r = steady_state(&sys, 1.0, &[0.0, 0.0], &SteadyStateOptions::default()).unwrap();
/// assert_eq!(r.classification, Classification::Periodic);
/// assert!((r.amplitude_h1[0] - 10.0).abs() < 1e-6);
/// ```
pub fn steady_state(
    system: &MechanicalSystem,
    omega: f64,
    initial_state: &[f64],
    options: &SteadyStateOptions,
) -> Result<SteadyState, EngineError> {
    let n = system.dofs();
    let dim = 2 * n + system.internal_states();
    options.validate(n)?;
    if !(omega > 0.0 && omega.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "omega: must be finite and positive, got {omega}"
        )));
    }
    if !(initial_state.len() == dim || initial_state.len() == 2 * n)
        || initial_state.iter().any(|v| !v.is_finite())
    {
        let what = if dim > 2 * n {
            format!("{} or {dim} finite values [q, q'] or [q, q', z]", 2 * n)
        } else {
            format!("{dim} finite values [q, q']")
        };
        return Err(EngineError::InvalidInput(format!(
            "initial_state: expected {what}, got {}",
            initial_state.len()
        )));
    }
    let context = |e: EngineError| match e {
        EngineError::Diverged(m) => {
            EngineError::Diverged(format!("steady state at Ω = {omega}: {m}"))
        }
        other => other,
    };
    let period = TAU / omega;
    let t_last = (options.max_transient_periods + options.record_periods) as f64 * period;
    if !(t_last.is_finite() && period / options.samples_per_period as f64 > 0.0) {
        return Err(EngineError::InvalidInput(format!(
            "omega: the forcing period 2π/Ω over the run's periods is not representable, got Ω = {omega:e}"
        )));
    }
    let mut solver = Dop853::new(dim, options.integrator)?;
    let mut ode = HarmonicOde::new(system, Harmonic { omega });
    let mut stats = Dop853Stats::default();
    let mut y = initial_state.to_vec();
    y.resize(dim, 0.0);

    // Transient: the last max_subharmonic + 1 section points in a ring, and for each k the
    // number of consecutive periods whose k-return distance passed the tolerance.
    let k_max = options.max_subharmonic;
    let slots = k_max + 1;
    let mut ring = vec![0.0; slots * dim];
    ring[..dim].copy_from_slice(&y);
    let mut passed = vec![0usize; k_max + 1];
    let mut periods = 0;
    let mut converged = false;
    while periods < options.max_transient_periods && !converged {
        let chunk = (options.max_transient_periods - periods).min(TRANSIENT_CHUNK);
        let mut times = [0.0; TRANSIENT_CHUNK];
        for (i, t) in times[..chunk].iter_mut().enumerate() {
            *t = (periods + 1 + i) as f64 * period;
        }
        let mut m = periods;
        let s = solver
            .integrate_dense(
                &mut ode,
                periods as f64 * period,
                &mut y,
                times[chunk - 1],
                OutputTimes::At(&times[..chunk]),
                |_, state| {
                    m += 1;
                    if converged {
                        return;
                    }
                    ring[(m % slots) * dim..][..dim].copy_from_slice(state);
                    let current = &ring[(m % slots) * dim..][..dim];
                    for k in 1..=k_max.min(m) {
                        let earlier = &ring[((m - k) % slots) * dim..][..dim];
                        let scale = norm(current).max(norm(earlier));
                        let d = distance(current, earlier);
                        if d <= options.tolerance * scale {
                            passed[k] += 1;
                        } else {
                            passed[k] = 0;
                        }
                        converged |= passed[k] >= options.settle_periods;
                    }
                },
            )
            .map_err(context)?;
        add(&mut stats, s);
        periods += chunk;
    }

    // The recorded window.
    let p = options.samples_per_period;
    let total = options.record_periods * p;
    let t_rec = periods as f64 * period;
    let t_end = (periods + options.record_periods) as f64 * period;
    let mut time = Vec::with_capacity(total);
    let mut displacements: Vec<Vec<f64>> = (0..n).map(|_| Vec::with_capacity(total)).collect();
    let mut flat_section = Vec::with_capacity((options.record_periods + 1) * dim);
    let mut j = 0;
    let s = solver
        .integrate_dense(
            &mut ode,
            t_rec,
            &mut y,
            t_end,
            OutputTimes::Uniform {
                start: t_rec,
                step: period / p as f64,
            },
            |t, state| {
                if j < total {
                    time.push(t);
                    for (q, v) in displacements.iter_mut().zip(state) {
                        q.push(*v);
                    }
                    if j % p == 0 {
                        flat_section.extend_from_slice(state);
                    }
                }
                j += 1;
            },
        )
        .map_err(context)?;
    add(&mut stats, s);
    flat_section.extend_from_slice(&y);
    let section: Vec<Vec<f64>> = flat_section
        .chunks_exact(dim)
        .map(<[f64]>::to_vec)
        .collect();

    let (classification, evidence) = classify_section(&section, k_max, options.classify_tolerance)?;
    let drift = section_drift(&section)?;
    let stationary = converged || drift <= options.stationary_tolerance;
    let dominant_frequencies = dominant_frequencies(
        &displacements[options.output_dof],
        period / p as f64,
        &options.peaks,
    )?;
    let max_abs = displacements
        .iter()
        .map(|q| peak_abs(q))
        .collect::<Result<Vec<f64>, EngineError>>()?;
    let (cos, sin): (Vec<f64>, Vec<f64>) = (0..p)
        .map(|i| (TAU * i as f64 / p as f64).sin_cos())
        .map(|(s, c)| (c, s))
        .unzip();
    let amplitude_h1 = displacements
        .iter()
        .map(|q| {
            let (a, b) = q.iter().enumerate().fold((0.0, 0.0), |(a, b), (j, v)| {
                (a + v * cos[j % p], b + v * sin[j % p])
            });
            2.0 * a.hypot(b) / q.len() as f64
        })
        .collect();
    let (time, displacements) = if options.keep_time_series {
        (time, displacements)
    } else {
        (Vec::new(), Vec::new())
    };
    Ok(SteadyState {
        omega,
        classification,
        evidence,
        converged,
        stationary,
        drift,
        transient_periods: periods,
        section,
        dominant_frequencies,
        max_abs,
        amplitude_h1,
        time,
        displacements,
        final_state: y,
        stats,
    })
}

/// Adds the work of one integration to a total.
fn add(total: &mut Dop853Stats, s: Dop853Stats) {
    total.steps += s.steps;
    total.rejected += s.rejected;
    total.rhs_evaluations += s.rhs_evaluations;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A section that visits `k` points in turn, plus a small decaying perturbation.
    fn cycle(k: usize, points: usize, perturbation: f64) -> Vec<Vec<f64>> {
        (0..points)
            .map(|n| {
                let phase = TAU * (n % k) as f64 / k as f64;
                let decay = perturbation * 0.5f64.powi(n as i32);
                vec![phase.cos() + decay, phase.sin(), 0.3]
            })
            .collect()
    }

    #[test]
    fn classifies_synthetic_sections() {
        for k in 1..=8 {
            let (c, e) = classify_section(&cycle(k, 40, 0.0), 8, 1e-9).unwrap();
            let expected = if k == 1 {
                Classification::Periodic
            } else {
                Classification::Subharmonic { k }
            };
            assert_eq!(c, expected);
            // Multiples of k return too; other orders do not.
            for (i, d) in e.return_distances.iter().enumerate() {
                assert_eq!(*d < 1e-12, (i + 1) % k == 0, "k = {k}, order {}", i + 1);
            }
        }
        // A rotation by an irrational angle never returns: quasi-periodic.
        let rotation: Vec<Vec<f64>> = (0..40)
            .map(|n| {
                let phase = n as f64 * TAU * (5f64.sqrt() - 1.0) / 2.0;
                vec![phase.cos(), phase.sin()]
            })
            .collect();
        let (c, e) = classify_section(&rotation, 8, 1e-6).unwrap();
        assert_eq!(c, Classification::QuasiPeriodic);
        assert_eq!(c.label(), "quasi_periodic");
        assert!((e.spread - 1.0).abs() < 0.05, "{}", e.spread);
        // A perturbation above the tolerance hides the period.
        let (c, _) = classify_section(&cycle(3, 40, 1e-3), 8, 1e-6).unwrap();
        assert_eq!(c, Classification::QuasiPeriodic);
    }

    #[test]
    fn rejects_bad_sections() {
        let ok = cycle(2, 17, 0.0);
        assert!(classify_section(&ok[..16], 8, 1e-6).is_err());
        assert!(classify_section(&ok, 0, 1e-6).is_err());
        assert!(classify_section(&ok, 8, 0.0).is_err());
        let mut ragged = ok.clone();
        ragged[3].push(1.0);
        assert!(classify_section(&ragged, 8, 1e-6).is_err());
        let mut nan = ok;
        nan[5][0] = f64::NAN;
        assert!(classify_section(&nan, 8, 1e-6).is_err());
        let zeros = vec![vec![0.0; 2]; 17];
        assert_eq!(
            classify_section(&zeros, 8, 1e-6).unwrap().0,
            Classification::Periodic
        );
    }
}

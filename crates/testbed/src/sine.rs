//! Figure 13(c): fixed-frequency sine excitation, the time series and its frequency
//! content (more than one line is the sign of quasi-periodic motion).

use nppf_engine::signal::{dominant_frequencies, peak_abs, PeakOptions};
use serde::Serialize;

use crate::bed::{RunOptions, Signals, TestBed};
use crate::error::TestbedError;

/// Options of [`TestBed::sine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineOptions {
    /// Force amplitude F_d (N).
    pub force: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Length of the run (s).
    pub duration: f64,
    /// The first `settle` seconds are recorded but left out of the summary.
    pub settle: f64,
    /// Spectral lines below this fraction of the largest are not reported.
    pub relative_threshold: f64,
    /// At most this many lines are reported.
    pub max_frequencies: usize,
}

impl Default for SineOptions {
    /// 27 mN at 10 Hz for 100 s, the first 40 s left out (the primary's free response
    /// decays as `e^{-zeta omega_1 t}`, 1.9 s), lines above 2 % of the largest, at most 8.
    fn default() -> Self {
        Self {
            force: 27e-3,
            frequency_hz: 10.0,
            duration: 100.0,
            settle: 40.0,
            relative_threshold: 0.02,
            max_frequencies: 8,
        }
    }
}

/// The summary numbers of a sine test, over the record after `settle`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SineSummary {
    /// The largest `|x|` (m).
    pub max_displacement: f64,
    /// The same over the force amplitude (m/N).
    pub max_normalised: f64,
    /// The dominant frequencies of `x` (Hz), largest line first.
    pub frequencies_hz: Vec<f64>,
    /// Their amplitudes (m).
    pub amplitudes: Vec<f64>,
}

/// What [`TestBed::sine`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct SineResult {
    /// The recorded signals (the whole run, settling included).
    pub signals: Signals,
    /// The summary.
    pub summary: SineSummary,
    /// The first sample of the analysed part.
    pub settled_from: usize,
}

impl TestBed {
    /// The sine test of Figure 13(c): `F_d sin(2 pi f t)` from rest, all branches as
    /// configured; the largest displacement and the dominant frequencies after settling.
    /// `progress` gets the fraction done.
    pub fn sine<P: FnMut(f64)>(
        &self,
        options: &SineOptions,
        mut progress: P,
    ) -> Result<SineResult, TestbedError> {
        let fs = self.config().sample_rate;
        TestbedError::positive("force", options.force)?;
        TestbedError::check(
            "frequency_hz",
            options.frequency_hz,
            "positive, below Nyquist",
            |f| f > 0.0 && f < 0.5 * fs,
        )?;
        TestbedError::positive("duration", options.duration)?;
        TestbedError::check(
            "settle",
            options.settle,
            &format!(
                "non-negative and below the duration ({} s)",
                options.duration
            ),
            |s| s >= 0.0 && s < options.duration,
        )?;
        TestbedError::check(
            "relative_threshold",
            options.relative_threshold,
            "in [0, 1]",
            |t| (0.0..=1.0).contains(&t),
        )?;
        self.check_force("force", options.force)?;
        // At least 4 cycles in the analysed record, for its spectral lines to mean anything.
        let lowest = 4.0 / (options.duration - options.settle);
        TestbedError::check(
            "frequency_hz",
            options.frequency_hz,
            &format!("at least {lowest:.4e} Hz (4 cycles after settle)"),
            |f| f >= lowest,
        )?;
        if options.max_frequencies == 0 {
            return Err(TestbedError::OutOfRange {
                field: "max_frequencies".into(),
                requirement: "at least 1".into(),
                value: 0.0,
            });
        }
        let samples = (options.duration * fs).round() as usize;
        let settled_from = ((options.settle * fs).round() as usize).min(samples);
        let w = std::f64::consts::TAU * options.frequency_hz;
        let force = options.force;
        let signals = self.run(
            samples,
            |n| force * (w * n as f64 / fs).sin(),
            RunOptions { linear: false },
            |f| progress(0.95 * f),
        )?;
        let x = &signals.displacement[settled_from..];
        let max_displacement = peak_abs(x)?;
        let lines = dominant_frequencies(
            x,
            1.0 / fs,
            &PeakOptions {
                relative_threshold: options.relative_threshold,
                max_peaks: options.max_frequencies,
            },
        )?;
        progress(1.0);
        Ok(SineResult {
            summary: SineSummary {
                max_displacement,
                max_normalised: max_displacement / force,
                frequencies_hz: lines.iter().map(|l| l.frequency).collect(),
                amplitudes: lines.iter().map(|l| l.amplitude).collect(),
            },
            signals,
            settled_from,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ControllerKind;

    #[test]
    fn weak_sine_on_the_linear_bed_is_one_line_at_the_receptance() {
        // 1 mN at 6 Hz, LPPF: the response is one line of amplitude |x / F| F_d.
        let bed = TestBed::table1(ControllerKind::Lppf).unwrap();
        let o = SineOptions {
            force: 1e-3,
            frequency_hz: 6.0,
            duration: 30.0,
            settle: 10.0,
            ..Default::default()
        };
        let r = bed.sine(&o, |_| {}).unwrap();
        let expected = bed.linear_receptance(6.0).norm();
        assert_eq!(r.summary.frequencies_hz.len(), 1, "{:?}", r.summary);
        assert!((r.summary.frequencies_hz[0] - 6.0).abs() < 1e-6);
        assert!((r.summary.max_normalised / expected - 1.0).abs() < 0.01);
        assert!((r.summary.amplitudes[0] / 1e-3 / expected - 1.0).abs() < 0.01);
        assert_eq!(r.settled_from, 100_000);
    }

    #[test]
    fn invalid_options_name_the_field() {
        let bed = TestBed::table1(ControllerKind::Lppf).unwrap();
        let msg = |o: SineOptions| bed.sine(&o, |_| {}).unwrap_err().to_string();
        let d = SineOptions::default();
        assert!(msg(SineOptions { force: -1.0, ..d }).starts_with("force"));
        assert!(msg(SineOptions {
            frequency_hz: 0.0,
            ..d
        })
        .starts_with("frequency_hz"));
        assert!(msg(SineOptions { settle: 200.0, ..d }).starts_with("settle"));
        assert!(msg(SineOptions {
            max_frequencies: 0,
            ..d
        })
        .starts_with("max_frequencies"));
    }
}

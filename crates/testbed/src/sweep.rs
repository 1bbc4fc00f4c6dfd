//! Section 3.2, Figures 10-13(a, b): sine sweeps, the tip displacement normalised by the
//! force amplitude, its envelope (the experimental performance index) and jumps.

use nppf_engine::signal::{envelope, EnvelopeMethod};
use serde::Serialize;

use crate::bed::{RunOptions, Signals, TestBed};
use crate::error::TestbedError;
use crate::peaks::{peak_indices, Peak};

/// Options of [`TestBed::sweep`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOptions {
    /// Force amplitude F_d (N); Table 1's levels are 4 to 27 mN.
    pub force: f64,
    /// Start frequency (Hz).
    pub from_hz: f64,
    /// End frequency (Hz); below `from_hz` for a downward sweep.
    pub to_hz: f64,
    /// Sweep rate (Hz/s), positive.
    pub rate_hz_per_s: f64,
    /// How the envelope follows the response; `None` is peak hold with a hysteresis of
    /// four times the sensor's noise RMS plus one ADC step, so that noise at the zero
    /// crossings does not split a half-cycle.
    pub envelope: Option<EnvelopeMethod>,
    /// A jump is a change of the envelope by more than this fraction of its maximum ...
    pub jump_threshold: f64,
    /// ... within this span of the sweep (Hz).
    pub jump_window_hz: f64,
    /// Width of the frequency bins (Hz) over which the envelope's maximum is taken
    /// before its peaks are sought.
    pub bin_hz: f64,
    /// An envelope peak is the largest value within this distance (Hz) on either side.
    pub peak_separation_hz: f64,
    /// Envelope peaks below this fraction of the maximum are not reported.
    pub peak_threshold: f64,
}

impl Default for SweepOptions {
    /// Section 3.2: 4 to 15 Hz at 0.02 Hz/s (550 s) at 16.5 mN; peak-hold envelope; a
    /// jump is a change by half the maximum within 0.1 Hz of sweep (5 s); envelope
    /// peaks from 0.01 Hz bins, 0.5 Hz apart and above 20 % of the maximum.
    fn default() -> Self {
        Self {
            force: 16.5e-3,
            from_hz: 4.0,
            to_hz: 15.0,
            rate_hz_per_s: 0.02,
            envelope: None,
            jump_threshold: 0.5,
            jump_window_hz: 0.1,
            bin_hz: 0.01,
            peak_separation_hz: 0.5,
            peak_threshold: 0.2,
        }
    }
}

/// The summary numbers of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    /// The maximum of the envelope of `x / F_d` (m/N).
    pub envelope_max: f64,
    /// The sweep frequency at that maximum (Hz).
    pub envelope_max_frequency_hz: f64,
    /// Whether the envelope drops or rises abruptly (see [`SweepOptions::jump_threshold`]).
    /// This reads the envelope only: the fold of a Duffing response passes, and so does
    /// the narrow resonance of the lightly damped beam without control (1 %: half-power
    /// width 0.17 Hz); a downward sweep tells them apart (hysteresis).
    pub jump: bool,
    /// Where the largest such change is (Hz), if there is a jump.
    pub jump_frequency_hz: Option<f64>,
    /// The largest change of the envelope within the jump window, as a fraction of its
    /// maximum (the number the jump flag compares with the threshold).
    pub largest_change: f64,
    /// Resonance peaks of the envelope (m/N), by frequency.
    pub peaks: Vec<Peak>,
}

/// What [`TestBed::sweep`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// The recorded signals; `disturbance` is the swept sine.
    pub signals: Signals,
    /// The envelope of the normalised displacement `x / F_d` (m/N), one value per sample.
    pub envelope: Vec<f64>,
    /// The summary.
    pub summary: SweepSummary,
    force: f64,
    from_hz: f64,
    signed_rate: f64,
}

impl SweepResult {
    /// The instantaneous sweep frequency at sample `n` (Hz).
    pub fn frequency_hz(&self, n: usize) -> f64 {
        self.from_hz + self.signed_rate * self.signals.time(n)
    }

    /// The force amplitude F_d (N).
    pub fn force(&self) -> f64 {
        self.force
    }

    /// The normalised displacement `x / F_d` (m/N) at sample `n` (Figures 10-13(a)).
    pub fn normalised_displacement(&self, n: usize) -> f64 {
        self.signals.displacement[n] / self.force
    }
}

impl SweepOptions {
    fn validate(&self, fs: f64) -> Result<(), TestbedError> {
        TestbedError::positive("force", self.force)?;
        let nyquist = 0.5 * fs;
        let below = |f: f64| f > 0.0 && f < nyquist;
        TestbedError::check("from_hz", self.from_hz, "positive, below Nyquist", below)?;
        TestbedError::check("to_hz", self.to_hz, "positive, below Nyquist", below)?;
        if self.to_hz == self.from_hz {
            return Err(TestbedError::OutOfRange {
                field: "to_hz".into(),
                requirement: format!("different from from_hz = {}", self.from_hz),
                value: self.to_hz,
            });
        }
        TestbedError::positive("rate_hz_per_s", self.rate_hz_per_s)?;
        TestbedError::check("jump_threshold", self.jump_threshold, "in (0, 1]", |t| {
            t > 0.0 && t <= 1.0
        })?;
        TestbedError::positive("jump_window_hz", self.jump_window_hz)?;
        TestbedError::positive("bin_hz", self.bin_hz)?;
        TestbedError::non_negative("peak_separation_hz", self.peak_separation_hz)?;
        TestbedError::check("peak_threshold", self.peak_threshold, "in [0, 1]", |t| {
            (0.0..=1.0).contains(&t)
        })?;
        Ok(())
    }
}

impl TestBed {
    /// The sweep of section 3.2: `F_d sin(2 pi (f0 t + r t^2 / 2))` with the
    /// instantaneous frequency `f0 + r t` going linearly from `from_hz` to `to_hz`
    /// (`r = +-rate`), all branches as configured; the envelope of `x / F_d` and its
    /// summary. `progress` gets the fraction done.
    pub fn sweep<P: FnMut(f64)>(
        &self,
        options: &SweepOptions,
        mut progress: P,
    ) -> Result<SweepResult, TestbedError> {
        let fs = self.config().sample_rate;
        options.validate(fs)?;
        self.check_force("force", options.force)?;
        let span = options.to_hz - options.from_hz;
        let rate = options.rate_hz_per_s.copysign(span);
        let duration = span / rate;
        let samples = (duration * fs).round() as usize + 1;
        let (f0, force) = (options.from_hz, options.force);
        let tau = std::f64::consts::TAU;
        let signals = self.run(
            samples,
            |n| {
                let t = n as f64 / fs;
                force * (tau * t * (f0 + 0.5 * rate * t)).sin()
            },
            RunOptions { linear: false },
            |f| progress(0.95 * f),
        )?;
        let method = options.envelope.unwrap_or_else(|| {
            let sensor = &self.config().sensor;
            let lsb = sensor
                .adc
                .map_or(0.0, |a| a.full_scale / 2f64.powi(a.bits as i32 - 1));
            EnvelopeMethod::PeakHold {
                hysteresis: 4.0 * sensor.noise_rms + lsb,
            }
        });
        let mut env = envelope(&signals.displacement, method)?;
        env.iter_mut().for_each(|e| *e /= force);
        let summary = summarise(&env, fs, f0, rate, options);
        progress(1.0);
        Ok(SweepResult {
            signals,
            envelope: env,
            summary,
            force,
            from_hz: f0,
            signed_rate: rate,
        })
    }
}

fn summarise(env: &[f64], fs: f64, f0: f64, rate: f64, o: &SweepOptions) -> SweepSummary {
    let freq = |n: usize| f0 + rate * n as f64 / fs;
    let (imax, &emax) = env
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap_or((0, &0.0));
    // The largest change of the envelope within the window.
    let window =
        ((o.jump_window_hz / rate.abs() * fs).round() as usize).clamp(1, env.len().max(2) - 1);
    let (mut largest, mut at) = (0.0f64, 0usize);
    for n in window..env.len() {
        let change = (env[n] - env[n - window]).abs();
        if change > largest {
            largest = change;
            at = n - window / 2;
        }
    }
    let largest_change = if emax > 0.0 { largest / emax } else { 0.0 };
    let jump = largest_change > o.jump_threshold;
    // Envelope maxima per frequency bin, then their peaks. Each peak is the envelope's
    // own largest sample in its bin (no refinement between bins: a parabola through bin
    // maxima can overshoot), so no peak exceeds `envelope_max` and the highest one is it.
    let samples_per_bin = ((o.bin_hz / rate.abs() * fs).round() as usize).max(1);
    let (mut bin_freq, mut bin_max, mut bin_arg) = (Vec::new(), Vec::new(), Vec::new());
    for (b, chunk) in env.chunks(samples_per_bin).enumerate() {
        let (j, m) = chunk
            .iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |(j, m), (i, &v)| {
                    if v > m {
                        (i, v)
                    } else {
                        (j, m)
                    }
                },
            );
        bin_freq.push(freq(b * samples_per_bin + chunk.len() / 2));
        bin_max.push(m);
        bin_arg.push(b * samples_per_bin + j);
    }
    if rate < 0.0 {
        bin_freq.reverse();
        bin_max.reverse();
        bin_arg.reverse();
    }
    let peaks = peak_indices(
        &bin_freq,
        &bin_max,
        [f64::MIN, f64::MAX],
        o.peak_separation_hz,
        o.peak_threshold,
    )
    .into_iter()
    .map(|b| Peak {
        frequency_hz: freq(bin_arg[b]),
        magnitude: env[bin_arg[b]],
    })
    .collect();
    SweepSummary {
        envelope_max: emax,
        envelope_max_frequency_hz: freq(imax),
        jump,
        jump_frequency_hz: jump.then(|| freq(at)),
        largest_change,
        peaks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ControllerKind;

    #[test]
    fn summary_of_a_synthetic_envelope() {
        // 4 to 15 Hz at 0.02 Hz/s, sampled at 100 Hz: a resonance-like bump at 8 Hz and,
        // in a second record, a plateau that drops at 10 Hz.
        let (fs, f0, rate) = (100.0, 4.0, 0.02);
        let n = (11.0 / rate * fs) as usize + 1;
        let f = |i: usize| f0 + rate * i as f64 / fs;
        let smooth: Vec<f64> = (0..n)
            .map(|i| 0.02 / (1.0 + ((f(i) - 8.0) / 0.7).powi(2)))
            .collect();
        let o = SweepOptions::default();
        let s = summarise(&smooth, fs, f0, rate, &o);
        assert!(!s.jump && s.jump_frequency_hz.is_none());
        assert!((s.envelope_max_frequency_hz - 8.0).abs() < 1e-3);
        assert_eq!(s.peaks.len(), 1);
        assert!((s.peaks[0].frequency_hz - 8.0).abs() < 0.01);
        let dropped: Vec<f64> = (0..n)
            .map(|i| smooth[i] + if f(i) < 10.0 { 0.03 } else { 0.0 })
            .collect();
        let s = summarise(&dropped, fs, f0, rate, &o);
        assert!(s.jump && s.largest_change > 0.5);
        assert!((s.jump_frequency_hz.unwrap() - 10.0).abs() < 0.06);
        // Sweeping down reads the same curve backwards.
        let backwards: Vec<f64> = dropped.iter().rev().copied().collect();
        let s = summarise(&backwards, fs, 15.0, -rate, &o);
        assert!(s.jump && (s.jump_frequency_hz.unwrap() - 10.0).abs() < 0.06);
        assert!((s.peaks[0].frequency_hz - 8.0).abs() < 0.01);
    }

    #[test]
    fn peaks_never_exceed_the_envelope_maximum() {
        // Two bumps under a ragged envelope (sensor noise held by the peak detector): a
        // parabola through bin maxima would overshoot; the peaks are the envelope's own
        // samples, so none exceeds envelope_max and the highest is it, in either direction.
        let (fs, f0, rate) = (200.0, 4.0, 0.02);
        let n = (11.0 / rate * fs) as usize + 1;
        let f = |i: usize| f0 + rate * i as f64 / fs;
        let mut seed = 12345u64;
        for trial in 0..20 {
            let env: Vec<f64> = (0..n)
                .map(|i| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let noise = (seed >> 11) as f64 / (1u64 << 53) as f64;
                    let bump = |c: f64, h: f64| h / (1.0 + ((f(i) - c) / 0.3).powi(2));
                    bump(7.6, 0.03) + bump(9.8, 0.029 + 1e-4 * trial as f64) + 4e-4 * noise
                })
                .collect();
            for (e, start, r) in [
                (env.clone(), f0, rate),
                (env.iter().rev().copied().collect::<Vec<f64>>(), 15.0, -rate),
            ] {
                let s = summarise(&e, fs, start, r, &SweepOptions::default());
                assert_eq!(s.peaks.len(), 2, "{:?}", s.peaks);
                let highest = s.peaks.iter().map(|p| p.magnitude).fold(0.0, f64::max);
                assert!(
                    s.peaks.iter().all(|p| p.magnitude <= s.envelope_max),
                    "{:?} above {}",
                    s.peaks,
                    s.envelope_max
                );
                assert_eq!(highest, s.envelope_max);
                let top = s.peaks.iter().find(|p| p.magnitude == highest).unwrap();
                assert_eq!(top.frequency_hz, s.envelope_max_frequency_hz);
            }
        }
    }

    #[test]
    fn invalid_options_name_the_field() {
        let bed = TestBed::table1(ControllerKind::Lppf).unwrap();
        let msg = |o: SweepOptions| bed.sweep(&o, |_| {}).unwrap_err().to_string();
        let d = SweepOptions::default();
        assert!(msg(SweepOptions { force: 0.0, ..d }).starts_with("force"));
        assert!(msg(SweepOptions { to_hz: 4.0, ..d }).starts_with("to_hz: must be different"));
        assert!(msg(SweepOptions {
            from_hz: 6000.0,
            ..d
        })
        .starts_with("from_hz"));
        assert!(msg(SweepOptions {
            rate_hz_per_s: -1.0,
            ..d
        })
        .starts_with("rate_hz_per_s"));
        assert!(msg(SweepOptions {
            jump_threshold: 2.0,
            ..d
        })
        .starts_with("jump_threshold"));
        let e = msg(SweepOptions {
            rate_hz_per_s: 1e-12,
            ..d
        });
        assert!(e.starts_with("duration: "), "{e}");
    }
}

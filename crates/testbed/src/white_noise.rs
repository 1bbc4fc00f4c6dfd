//! Section 3.1, Figures 8-9: band-limited white-noise excitation around the first mode
//! and the receptance estimated from the disturbance and the measured displacement.

use nppf_engine::signal::{h1_estimate, FrfEstimate};
use serde::Serialize;

use crate::bed::{RunOptions, Signals, TestBed};
use crate::error::TestbedError;
use crate::filter::Biquad;
use crate::peaks::{find_peaks, Peak};
use crate::rng::Rng;

/// Options of [`TestBed::white_noise`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WhiteNoiseOptions {
    /// Length of the record (s); the paper's is 200 s.
    pub duration: f64,
    /// RMS of the disturbance force (N).
    pub force_rms: f64,
    /// The Gaussian white sequence goes through second-order Butterworth high- and
    /// low-pass filters at these corners (Hz), so that the noise excites the band around
    /// the first mode (8.6 Hz) and not the rest.
    pub band_hz: [f64; 2],
    /// Seed of the noise (runs are repeatable).
    pub seed: u64,
    /// Both cubic branches off, as in section 3.1 (the primary's spring and the NPPF's
    /// cubic): the loop is linear.
    pub linear: bool,
    /// Length of a Welch segment (s); the frequency resolution is its inverse.
    pub segment_duration: f64,
    /// Overlap of the Welch segments, in `[0, 1)`.
    pub overlap: f64,
    /// Band (Hz) in which resonance peaks are reported.
    pub peak_band_hz: [f64; 2],
    /// A peak is the largest value within this distance (Hz) on either side.
    pub peak_separation_hz: f64,
    /// Peaks below this fraction of the largest magnitude in the band are not reported.
    pub peak_threshold: f64,
}

impl Default for WhiteNoiseOptions {
    /// 200 s of 5 mN RMS noise in 2-20 Hz, linear loop, 20 s Hann segments overlapping by
    /// half (0.05 Hz resolution, 19 averages), peaks in 4-15 Hz at least 0.3 Hz apart
    /// and above 10 % of the largest.
    fn default() -> Self {
        Self {
            duration: 200.0,
            force_rms: 5e-3,
            band_hz: [2.0, 20.0],
            seed: 1,
            linear: true,
            segment_duration: 20.0,
            overlap: 0.5,
            peak_band_hz: [4.0, 15.0],
            peak_separation_hz: 0.3,
            peak_threshold: 0.1,
        }
    }
}

/// The summary numbers of a white-noise test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WhiteNoiseSummary {
    /// Resonance peaks of the receptance estimate `|x / F_d|` (m/N), by frequency.
    pub peaks: Vec<Peak>,
}

/// What [`TestBed::white_noise`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct WhiteNoiseResult {
    /// The recorded signals.
    pub signals: Signals,
    /// The H1 estimate of the receptance `x / F_d` (m/N) with its coherence; frequencies
    /// in Hz.
    pub frf: FrfEstimate,
    /// The peaks.
    pub summary: WhiteNoiseSummary,
}

/// Checks `0 <= band[0] < band[1] < max`, naming `field[0]` or `field[1]`.
pub(crate) fn check_band(field: &str, band: [f64; 2], max: f64) -> Result<(), TestbedError> {
    TestbedError::check(&format!("{field}[0]"), band[0], "non-negative", |f| {
        f >= 0.0
    })?;
    TestbedError::check(
        &format!("{field}[1]"),
        band[1],
        &format!("above {field}[0] = {} and below {max}", band[0]),
        |f| f > band[0] && f < max,
    )?;
    Ok(())
}

impl WhiteNoiseOptions {
    fn validate(&self, fs: f64) -> Result<(), TestbedError> {
        TestbedError::positive("duration", self.duration)?;
        TestbedError::positive("force_rms", self.force_rms)?;
        TestbedError::positive("band_hz[0]", self.band_hz[0])?;
        check_band("band_hz", self.band_hz, 0.5 * fs)?;
        TestbedError::check(
            "segment_duration",
            self.segment_duration,
            &format!("positive and at most the duration ({} s)", self.duration),
            |d| d > 0.0 && d <= self.duration,
        )?;
        let shortest = if self.peak_separation_hz > 0.0 {
            1.0 / self.peak_separation_hz
        } else {
            0.0
        };
        TestbedError::check(
            "segment_duration",
            self.segment_duration,
            &format!(
                "at least 1/peak_separation_hz = {shortest:.4} s (a resolution finer than \
                 the peaks' separation)"
            ),
            |d| d >= shortest,
        )?;
        TestbedError::check("overlap", self.overlap, "in [0, 1)", |o| {
            (0.0..1.0).contains(&o)
        })?;
        check_band("peak_band_hz", self.peak_band_hz, f64::MAX)?;
        TestbedError::non_negative("peak_separation_hz", self.peak_separation_hz)?;
        TestbedError::check("peak_threshold", self.peak_threshold, "in [0, 1]", |t| {
            (0.0..=1.0).contains(&t)
        })?;
        Ok(())
    }
}

impl TestBed {
    /// The white-noise test of section 3.1: the band-limited noise of `options` as the
    /// disturbance, the loop run for `options.duration`, and the Welch-averaged H1
    /// estimate of `x / F_d` from the recorded disturbance and measured displacement.
    /// `progress` gets the fraction done.
    pub fn white_noise<P: FnMut(f64)>(
        &self,
        options: &WhiteNoiseOptions,
        mut progress: P,
    ) -> Result<WhiteNoiseResult, TestbedError> {
        let fs = self.config().sample_rate;
        options.validate(fs)?;
        self.check_force("force_rms", options.force_rms)?;
        let samples = (options.duration * fs).round() as usize;
        let segment = (options.segment_duration * fs).round() as usize;
        let noise = band_limited_noise(samples, fs, options);
        let signals = self.run(
            samples,
            |n| noise[n],
            RunOptions {
                linear: options.linear,
            },
            |f| progress(0.95 * f),
        )?;
        drop(noise);
        let frf = h1_estimate(
            &signals.disturbance,
            &signals.displacement,
            fs,
            segment,
            options.overlap,
        )?;
        let magnitude: Vec<f64> = frf.h.iter().map(|h| h.norm()).collect();
        let peaks = find_peaks(
            &frf.frequencies,
            &magnitude,
            options.peak_band_hz,
            options.peak_separation_hz,
            options.peak_threshold,
        );
        progress(1.0);
        Ok(WhiteNoiseResult {
            signals,
            frf,
            summary: WhiteNoiseSummary { peaks },
        })
    }
}

/// Gaussian white noise through the band-pass of `options`, scaled to `force_rms` exactly.
fn band_limited_noise(samples: usize, fs: f64, options: &WhiteNoiseOptions) -> Vec<f64> {
    let mut rng = Rng::new(options.seed);
    let mut high = Biquad::butterworth(options.band_hz[0], fs, true);
    let mut low = Biquad::butterworth(options.band_hz[1], fs, false);
    let mut noise: Vec<f64> = (0..samples)
        .map(|_| low.step(high.step(rng.normal())))
        .collect();
    let rms = (noise.iter().map(|v| v * v).sum::<f64>() / samples.max(1) as f64).sqrt();
    if rms > 0.0 {
        let scale = options.force_rms / rms;
        noise.iter_mut().for_each(|v| *v *= scale);
    }
    noise
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ControllerKind;

    #[test]
    fn band_limited_noise_has_the_rms_and_the_band() {
        let fs = 10_000.0;
        let o = WhiteNoiseOptions::default();
        let noise = band_limited_noise(400_000, fs, &o);
        let rms = (noise.iter().map(|v| v * v).sum::<f64>() / noise.len() as f64).sqrt();
        assert!((rms / o.force_rms - 1.0).abs() < 1e-12);
        // Most of the power is in the band: the mean square of the first difference
        // (a high-pass) is small against the signal's.
        let diff = noise.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>();
        assert!(diff / noise.len() as f64 / (rms * rms) < 1e-3);
        assert_eq!(noise, band_limited_noise(400_000, fs, &o));
    }

    #[test]
    fn invalid_options_name_the_field() {
        let bed = TestBed::table1(ControllerKind::Lppf).unwrap();
        let msg = |o: WhiteNoiseOptions| bed.white_noise(&o, |_| {}).unwrap_err().to_string();
        let d = WhiteNoiseOptions::default();
        assert!(msg(WhiteNoiseOptions {
            duration: -1.0,
            ..d
        })
        .starts_with("duration"));
        assert!(msg(WhiteNoiseOptions {
            band_hz: [0.0, 20.0],
            ..d
        })
        .starts_with("band_hz[0]"));
        assert!(msg(WhiteNoiseOptions {
            band_hz: [2.0, 6e3],
            ..d
        })
        .starts_with("band_hz[1]"));
        let long = WhiteNoiseOptions {
            segment_duration: 300.0,
            ..d
        };
        assert!(msg(long).starts_with("segment_duration"));
        assert!(msg(WhiteNoiseOptions { overlap: 1.0, ..d }).starts_with("overlap"));
    }
}

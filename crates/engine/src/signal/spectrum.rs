//! Hann-windowed amplitude spectra and their dominant frequencies.

use std::f64::consts::{PI, TAU};

use realfft::RealFftPlanner;

use super::{check_positive, check_samples, fft_error, hann};
use crate::EngineError;

/// One-sided amplitude spectrum of a record: `amplitudes[k]` is the amplitude of a
/// sinusoid at `frequencies[k] = k / (n dt)`, `k = 0..=n/2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub frequencies: Vec<f64>,
    pub amplitudes: Vec<f64>,
}

/// The amplitude spectrum of `signal` sampled at step `dt`, through a periodic Hann
/// window and scaled so that a sinusoid `A cos(2π f t + φ)` with `f` on a bin reads `A`
/// there (`2 |X_k| / Σ w_j`; the bins at 0 and at the Nyquist frequency read `|X_k| / Σ w_j`).
/// Between bins the reading is lower, by up to 15 % (1.42 dB) halfway between two bins;
/// [`dominant_frequencies`] corrects for that. The mean is not removed.
pub fn amplitude_spectrum(signal: &[f64], dt: f64) -> Result<Spectrum, EngineError> {
    check_samples("signal", signal, 4)?;
    check_positive("dt", dt)?;
    let amplitudes = windowed_amplitudes(signal, 0.0)?;
    let n = signal.len() as f64;
    let frequencies = (0..amplitudes.len()).map(|k| k as f64 / (n * dt)).collect();
    Ok(Spectrum {
        frequencies,
        amplitudes,
    })
}

/// Amplitudes of the Hann-windowed `signal − offset`, scaled as in [`amplitude_spectrum`].
fn windowed_amplitudes(signal: &[f64], offset: f64) -> Result<Vec<f64>, EngineError> {
    let n = signal.len();
    let window = hann(n);
    let gain: f64 = window.iter().sum();
    let mut buffer: Vec<f64> = signal
        .iter()
        .zip(&window)
        .map(|(x, w)| (x - offset) * w)
        .collect();
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut spectrum = fft.make_output_vec();
    fft.process(&mut buffer, &mut spectrum).map_err(fft_error)?;
    let last = spectrum.len() - 1;
    Ok(spectrum
        .iter()
        .enumerate()
        .map(|(k, x)| {
            let single = k == 0 || (k == last && n % 2 == 0);
            x.norm() * if single { 1.0 } else { 2.0 } / gain
        })
        .collect())
}

/// A spectral line: frequency (cycles per unit time) and amplitude of a sinusoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralPeak {
    pub frequency: f64,
    pub amplitude: f64,
}

impl SpectralPeak {
    /// The angular frequency `2π f`, comparable with a forcing frequency Ω.
    pub fn angular(&self) -> f64 {
        TAU * self.frequency
    }
}

/// Options of [`dominant_frequencies`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakOptions {
    /// Peaks below this fraction of the largest bin amplitude are ignored, in `[0, 1]`.
    pub relative_threshold: f64,
    /// At most this many peaks are returned (the largest ones).
    pub max_peaks: usize,
}

impl Default for PeakOptions {
    /// A threshold of 1 % and at most 10 peaks.
    fn default() -> Self {
        Self {
            relative_threshold: 0.01,
            max_peaks: 10,
        }
    }
}

/// The distinct spectral lines of `signal` (sampled at step `dt`), largest first.
///
/// The mean is removed, the record goes through a periodic Hann window
/// ([`amplitude_spectrum`]), and every local maximum of the amplitude spectrum strictly
/// inside `(0, Nyquist)` that reaches `relative_threshold` times the largest bin is a
/// candidate. Each candidate is refined between bins by the exact two-bin interpolation
/// of the Hann window (Grandke, IEEE Trans. Instrum. Meas. 32 (1983) 350–355): with
/// `α = |X_{k±1}| / |X_k|` for the larger neighbour, the line lies at `k ± δ` bins with
/// `δ = (2α − 1) / (α + 1)`, and its amplitude is the bin amplitude divided by the window's
/// response `sinc(δ) / (1 − δ²)` at that offset. For an isolated sinusoid this is exact;
/// other lines and noise perturb it by their leakage into the two bins (a line of
/// amplitude `B` at `d > 1` bins leaks at most `B / (π d (d² − 1))`).
///
/// A candidate is dropped when it lies within the main lobe (2 bins) of a larger peak, or
/// is below twice the largest leakage a larger peak can produce at its distance, so that
/// sidelobes of a strong line (the first is at −31.5 dB) are not reported as lines.
pub fn dominant_frequencies(
    signal: &[f64],
    dt: f64,
    options: &PeakOptions,
) -> Result<Vec<SpectralPeak>, EngineError> {
    check_samples("signal", signal, 8)?;
    check_positive("dt", dt)?;
    let threshold = options.relative_threshold;
    if !(0.0..=1.0).contains(&threshold) {
        return Err(EngineError::InvalidInput(format!(
            "relative_threshold: must lie in [0, 1], got {threshold}"
        )));
    }
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let a = windowed_amplitudes(signal, mean)?;
    let nyquist = a.len() - 1;
    let largest = a[1..nyquist].iter().copied().fold(0.0, f64::max);
    if largest == 0.0 {
        return Ok(Vec::new());
    }
    let bin = 1.0 / (signal.len() as f64 * dt);
    let mut candidates: Vec<(f64, f64)> = (1..nyquist)
        .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && a[k] >= threshold * largest)
        .map(|k| refine(&a, k))
        .collect();
    candidates.sort_by(|x, y| y.1.total_cmp(&x.1));
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for (position, amplitude) in candidates {
        if peaks.len() == options.max_peaks {
            break;
        }
        let masked = peaks.iter().any(|&(p, big)| {
            let d = (position - p).abs();
            d < 2.0 || amplitude < 2.0 * big / (PI * d * (d * d - 1.0))
        });
        if !masked {
            peaks.push((position, amplitude));
        }
    }
    Ok(peaks
        .into_iter()
        .map(|(position, amplitude)| SpectralPeak {
            frequency: position * bin,
            amplitude,
        })
        .collect())
}

/// Position (in bins) and amplitude of the line under the local maximum `k`, by the Hann
/// two-bin interpolation.
fn refine(a: &[f64], k: usize) -> (f64, f64) {
    let (left, right) = (a[k - 1], a[k + 1]);
    let (neighbour, side) = if right >= left {
        (right, 1.0)
    } else {
        (left, -1.0)
    };
    let alpha = neighbour / a[k];
    // For a pure tone α lies in [1/2, 1]; clamp what noise or other lines may distort.
    let delta = ((2.0 * alpha - 1.0) / (alpha + 1.0)).clamp(0.0, 0.5);
    let response = if delta == 0.0 {
        1.0
    } else {
        (PI * delta).sin() / (PI * delta * (1.0 - delta * delta))
    };
    (k as f64 + side * delta, a[k] / response)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spectrum_reads_the_amplitude_of_a_bin_centred_sine() {
        // 3 cos(2π · 5 t) + 1 sampled at dt = 1/64 over 1 s: bin 5 reads 3, bin 0 reads 1.
        let dt = 1.0 / 64.0;
        let x: Vec<f64> = (0..64)
            .map(|j| 3.0 * (TAU * 5.0 * j as f64 * dt).cos() + 1.0)
            .collect();
        let s = amplitude_spectrum(&x, dt).unwrap();
        assert_eq!(s.frequencies.len(), 33);
        assert!((s.frequencies[5] - 5.0).abs() < 1e-12);
        assert!((s.amplitudes[5] - 3.0).abs() < 1e-12);
        assert!((s.amplitudes[0] - 1.0).abs() < 1e-12);
        // The periodic Hann window spreads a bin-centred line over bins k ± 1 only.
        assert!((s.amplitudes[4] - 1.5).abs() < 1e-12 && s.amplitudes[8].abs() < 1e-12);
    }

    #[test]
    fn interpolation_is_exact_for_one_tone_between_bins() {
        // A single tone far from DC and Nyquist, at fractional bin offsets 0 … 0.5:
        // only the negative-frequency image perturbs the two bins (by < 1e-6 at 100 bins).
        let n = 4096;
        let dt = 0.01;
        for offset in [0.0, 0.1, 0.25, 0.4, 0.5] {
            let f = (100.0 + offset) / (n as f64 * dt);
            let x: Vec<f64> = (0..n)
                .map(|j| 0.7 * (TAU * f * j as f64 * dt + 0.3).cos())
                .collect();
            let p = dominant_frequencies(&x, dt, &PeakOptions::default()).unwrap();
            assert_eq!(p.len(), 1, "offset {offset}: {p:?}");
            let bin_error = (p[0].frequency - f) * n as f64 * dt;
            assert!(bin_error.abs() < 1e-5, "offset {offset}: {bin_error}");
            assert!((p[0].amplitude / 0.7 - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn sum_of_sines_recovered() {
        // 0.3 + 1.0 cos(2π 3.1 t) + 0.5 cos(2π 7.37 t + 1) + 0.1 cos(2π 12.9 t + 2) over
        // 40 s at dt = 0.01 (bins of 0.025 Hz, none of the tones on a bin). The tones are
        // ≥ 170 bins apart, so each leaks into another's bins at most 1 / (π d (d² − 1)) ≈
        // 4e-8 of its amplitude, and the images at negative frequency are farther still:
        // frequencies to 1e-4 bins and amplitudes to 1e-5 are a margin of 100 on that.
        let tones = [(3.1, 1.0, 0.0), (7.37, 0.5, 1.0), (12.9, 0.1, 2.0)];
        let (n, dt) = (4000, 0.01);
        let x: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                0.3 + tones
                    .iter()
                    .map(|(f, a, p)| a * (TAU * f * t + p).cos())
                    .sum::<f64>()
            })
            .collect();
        let peaks = dominant_frequencies(&x, dt, &PeakOptions::default()).unwrap();
        println!("{peaks:?}");
        assert_eq!(peaks.len(), 3);
        let bin = 1.0 / (n as f64 * dt);
        for (p, (f, a, _)) in peaks.iter().zip(tones) {
            assert!((p.frequency - f).abs() < 1e-4 * bin, "{p:?} vs {f}");
            assert!((p.amplitude / a - 1.0).abs() < 1e-5, "{p:?} vs {a}");
            assert!((p.angular() - TAU * f).abs() < 1e-3 * bin);
        }
        // At most two peaks.
        let two = PeakOptions {
            max_peaks: 2,
            ..Default::default()
        };
        assert_eq!(dominant_frequencies(&x, dt, &two).unwrap().len(), 2);
    }

    #[test]
    fn rejects_bad_input() {
        let bad = |r: Result<Vec<SpectralPeak>, EngineError>| {
            matches!(r, Err(EngineError::InvalidInput(_)))
        };
        let ok = vec![0.0; 16];
        assert!(bad(dominant_frequencies(&[], 1.0, &PeakOptions::default())));
        assert!(bad(dominant_frequencies(
            &ok[..4],
            1.0,
            &PeakOptions::default()
        )));
        let mut nan = ok.clone();
        nan[3] = f64::NAN;
        assert!(bad(dominant_frequencies(
            &nan,
            1.0,
            &PeakOptions::default()
        )));
        assert!(bad(dominant_frequencies(&ok, 0.0, &PeakOptions::default())));
        let options = PeakOptions {
            relative_threshold: 1.5,
            ..Default::default()
        };
        assert!(bad(dominant_frequencies(&ok, 1.0, &options)));
        assert!(amplitude_spectrum(&ok, f64::INFINITY).is_err());
        // A constant has no line.
        assert!(
            dominant_frequencies(&[2.0; 16], 1.0, &PeakOptions::default())
                .unwrap()
                .is_empty()
        );
    }
}

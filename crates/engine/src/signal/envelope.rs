//! Amplitude envelopes of oscillating signals, and the largest `|x|` of a record.

use realfft::num_complex::Complex64;
use realfft::RealFftPlanner;

use super::{check_samples, fft_error};
use crate::EngineError;

/// How [`envelope`] follows the amplitude of an oscillation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnvelopeMethod {
    /// Peak hold: the signal is cut into half-cycles at its sign changes, the largest `|x|`
    /// of each half-cycle is located between samples by a parabola through the three
    /// samples around it, and the envelope interpolates these peaks linearly in time
    /// (holding the first and last peak towards the ends of the record).
    ///
    /// A sign change counts only once the signal has passed `−hysteresis` after a positive
    /// half-cycle (or `+hysteresis` after a negative one), so that noise of smaller
    /// amplitude around a zero crossing does not split a half-cycle. The method is local:
    /// it follows a jump of a sine-swept nonlinear oscillator within one half-cycle, has
    /// no end effects, and needs no FFT of the whole record; it is the default. It reads
    /// the peaks of `x` itself: remove an offset first if the oscillation is not about 0.
    PeakHold { hysteresis: f64 },
    /// `|x + i H{x}|`, the modulus of the analytic signal, with the Hilbert transform `H`
    /// computed by FFT over the whole record (Bracewell, *The Fourier Transform and its
    /// Applications*, ch. 12). Exact for a narrow-band signal whose record holds whole
    /// cycles of carrier and modulation; the FFT treats the record as periodic, so
    /// anything else rings near the ends and around abrupt changes such as jumps.
    Hilbert,
}

impl Default for EnvelopeMethod {
    /// Peak hold without hysteresis.
    fn default() -> Self {
        Self::PeakHold { hysteresis: 0.0 }
    }
}

/// The amplitude envelope of `signal`, one value per sample (see [`EnvelopeMethod`]).
/// A record without any interior peak (less than half a cycle) gets `|x|` as envelope.
pub fn envelope(signal: &[f64], method: EnvelopeMethod) -> Result<Vec<f64>, EngineError> {
    check_samples("signal", signal, 3)?;
    match method {
        EnvelopeMethod::PeakHold { hysteresis } => {
            if !(hysteresis >= 0.0 && hysteresis.is_finite()) {
                return Err(EngineError::InvalidInput(format!(
                    "hysteresis: must be finite and non-negative, got {hysteresis}"
                )));
            }
            Ok(peak_hold(signal, hysteresis))
        }
        EnvelopeMethod::Hilbert => hilbert_envelope(signal),
    }
}

/// The largest `|x|` of a record: the largest of the end samples and of the interior local
/// maxima of `|x|`, each refined between samples by the parabola through it and its two
/// neighbours. (Refining every local maximum, not only the largest sample, matters when a
/// maximum falls between samples: its samples can read lower than a sample elsewhere.)
pub fn peak_abs(signal: &[f64]) -> Result<f64, EngineError> {
    check_samples("signal", signal, 1)?;
    let ends = signal[0].abs().max(signal[signal.len() - 1].abs());
    Ok(signal.windows(3).fold(ends, |best, w| {
        let (a, b, c) = (w[0].abs(), w[1].abs(), w[2].abs());
        if b >= a && b >= c && b > 0.0 {
            let s = w[1].signum();
            best.max(vertex(s * w[0], s * w[1], s * w[2]).1)
        } else {
            best
        }
    }))
}

/// Offset in `[−1/2, 1/2]` samples and value of the vertex of the parabola through
/// `(−1, a), (0, b), (1, c)`, for `b` a local maximum; `(0, b)` if the samples are not
/// strictly concave.
fn vertex(a: f64, b: f64, c: f64) -> (f64, f64) {
    let curvature = a - 2.0 * b + c;
    if curvature >= 0.0 {
        return (0.0, b);
    }
    let p = (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
    (p, b - 0.25 * (a - c) * p)
}

fn peak_hold(x: &[f64], hysteresis: f64) -> Vec<f64> {
    let n = x.len();
    // Peaks as (position in samples, value).
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    let Some(start) = x.iter().position(|v| v.abs() > hysteresis) else {
        return x.iter().map(|v| v.abs()).collect();
    };
    let mut sign = x[start].signum();
    let mut best = start;
    let record = |best: usize, sign: f64, peaks: &mut Vec<(f64, f64)>| {
        // A half-cycle's largest sample at the record's edge is no peak: the record may
        // start or end while |x| is still rising.
        if best > 0 && best + 1 < n {
            let (p, v) = vertex(sign * x[best - 1], sign * x[best], sign * x[best + 1]);
            peaks.push((best as f64 + p, v));
        }
    };
    for (j, &v) in x.iter().enumerate().skip(start + 1) {
        if sign * v < -hysteresis {
            record(best, sign, &mut peaks);
            sign = -sign;
            best = j;
        } else if sign * v > sign * x[best] {
            best = j;
        }
    }
    record(best, sign, &mut peaks);
    if peaks.is_empty() {
        return x.iter().map(|v| v.abs()).collect();
    }
    let mut out = Vec::with_capacity(n);
    let mut next = 0;
    for j in 0..n {
        let t = j as f64;
        while next < peaks.len() && peaks[next].0 <= t {
            next += 1;
        }
        out.push(if next == 0 {
            peaks[0].1
        } else if next == peaks.len() {
            peaks[next - 1].1
        } else {
            let ((t0, v0), (t1, v1)) = (peaks[next - 1], peaks[next]);
            v0 + (v1 - v0) * (t - t0) / (t1 - t0)
        });
    }
    out
}

fn hilbert_envelope(x: &[f64]) -> Result<Vec<f64>, EngineError> {
    let n = x.len();
    let mut planner = RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(n);
    let inverse = planner.plan_fft_inverse(n);
    let mut buffer = x.to_vec();
    let mut spectrum = forward.make_output_vec();
    forward
        .process(&mut buffer, &mut spectrum)
        .map_err(fft_error)?;
    // H{x} has the spectrum −i sign(f) X(f): zero at DC and at the Nyquist bin.
    let last = spectrum.len() - 1;
    for (k, s) in spectrum.iter_mut().enumerate() {
        *s = if k == 0 || (k == last && n % 2 == 0) {
            Complex64::new(0.0, 0.0)
        } else {
            Complex64::new(s.im, -s.re) / n as f64
        };
    }
    let mut hilbert = inverse.make_output_vec();
    inverse
        .process(&mut spectrum, &mut hilbert)
        .map_err(fft_error)?;
    Ok(x.iter().zip(&hilbert).map(|(a, b)| a.hypot(*b)).collect())
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{PI, TAU};

    use super::*;

    /// `(1 + m cos(w_m t)) cos(w t)` with `m = 0.5`, a 10 Hz carrier and a 0.5 Hz modulation,
    /// over 20 s at 1 kHz (whole cycles of both), and its envelope `1 + m cos(w_m t)`.
    fn am_signal() -> (Vec<f64>, Vec<f64>) {
        let (m, wc, wm) = (0.5, TAU * 10.0, TAU * 0.5);
        (0..20_000)
            .map(|j| {
                let t = j as f64 * 1e-3;
                let a = 1.0 + m * (wm * t).cos();
                (a * (wc * t).cos(), a)
            })
            .unzip()
    }

    #[test]
    fn hilbert_envelope_of_an_am_signal() {
        // The record holds the three lines 9.5, 10, 10.5 Hz on bins: the analytic signal
        // is exact to rounding.
        let (x, a) = am_signal();
        let e = envelope(&x, EnvelopeMethod::Hilbert).unwrap();
        let worst = e
            .iter()
            .zip(&a)
            .fold(0.0f64, |w, (e, a)| w.max((e - a).abs()));
        println!("Hilbert envelope: worst error {worst:.2e}");
        assert!(worst < 1e-10);
    }

    #[test]
    fn peak_hold_envelope_of_an_am_signal() {
        // Peaks every half carrier period h = 0.05 s. Linear interpolation between exact
        // envelope values errs by at most h² max|a''| / 8 = h² m w_m² / 8 ≈ 1.5e-3; a peak
        // of a(t) cos(w t) sits off the envelope by O((a' / (a w))²) ≤ (m w_m / ((1 − m) w))²
        // / 2 ≈ 1.3e-3. The first and last samples are peaks on the record's edge, which
        // do not count, so the envelope holds the peak at h from either end: with a' = 0
        // there this costs ≤ h² m w_m² / 2 ≈ 6.2e-3.
        let (x, a) = am_signal();
        let e = envelope(&x, EnvelopeMethod::default()).unwrap();
        let error =
            |range: std::ops::Range<usize>| range.fold(0.0f64, |w, j| w.max((e[j] - a[j]).abs()));
        let (inner, all) = (error(50..x.len() - 50), error(0..x.len()));
        println!("peak-hold envelope: worst error {inner:.2e} inside, {all:.2e} with the ends");
        assert!(inner < 3e-3);
        assert!(all < 6.5e-3);
    }

    #[test]
    fn peak_abs_refines_a_sampled_cosine() {
        // cos sampled at 16 points per period, the maximum 0.3 samples off a sample:
        // the parabola's error is O(h⁴) ≈ (2π/16)⁴ / 24 ≈ 1e-3 at worst.
        let x: Vec<f64> = (0..40)
            .map(|j| -2.0 * (TAU * (j as f64 - 10.3) / 16.0).cos())
            .collect();
        let raw = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let refined = peak_abs(&x).unwrap();
        assert!((refined - 2.0).abs() < (raw - 2.0).abs());
        assert!((refined - 2.0).abs() < 2e-3);
        assert_eq!(peak_abs(&[3.0]).unwrap(), 3.0);
        // Two periods of cos sampled 8 times per period from its maximum, shifted by half a
        // sample: the first sample (an edge) reads cos(π/8) = 0.924, as do the two interior
        // samples around the maximum at 7.5, whose parabola through samples 6, 7, 8 gives 0.9915.
        let x: Vec<f64> = (0..16)
            .map(|j| (TAU * (j as f64 - 7.5) / 8.0).cos())
            .collect();
        let refined = peak_abs(&x).unwrap();
        assert!((x[0] - (PI / 8.0).cos()).abs() < 1e-12);
        assert!(refined > 0.99 && refined < 1.0, "{refined}");
        assert!(peak_abs(&[]).is_err());
    }

    #[test]
    fn hysteresis_ignores_noise_at_zero_crossings() {
        // A square-ish wave ±1 whose zero crossings chatter with ±0.05: with hysteresis
        // 0.1 every half-cycle is one peak of height 1.
        let mut x = Vec::new();
        for cycle in 0..6 {
            let s = if cycle % 2 == 0 { 1.0 } else { -1.0 };
            x.extend([
                0.03 * s,
                -0.04 * s,
                0.5 * s,
                s,
                0.5 * s,
                0.05 * s,
                -0.02 * s,
            ]);
        }
        let e = envelope(&x, EnvelopeMethod::PeakHold { hysteresis: 0.1 }).unwrap();
        assert!(e.iter().all(|v| (v - 1.0).abs() < 1e-12), "{e:?}");
        let chattering = envelope(&x, EnvelopeMethod::default()).unwrap();
        assert!(chattering.iter().any(|v| *v < 0.5));
    }

    #[test]
    fn rejects_bad_input() {
        assert!(envelope(&[1.0, 2.0], EnvelopeMethod::Hilbert).is_err());
        assert!(envelope(&[1.0, f64::NAN, 0.0], EnvelopeMethod::Hilbert).is_err());
        let negative = EnvelopeMethod::PeakHold { hysteresis: -1.0 };
        assert!(envelope(&[1.0, 0.0, 1.0], negative).is_err());
        // Less than half a cycle: |x|.
        let e = envelope(&[0.0, 0.5, 1.0], EnvelopeMethod::default()).unwrap();
        assert_eq!(e, vec![0.0, 0.5, 1.0]);
    }
}

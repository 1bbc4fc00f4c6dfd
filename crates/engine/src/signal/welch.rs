//! Welch-averaged H1 estimate of a frequency response function from measured input and
//! output records.

use num_complex::Complex64;
use realfft::RealFftPlanner;

use super::{check_positive, check_samples, fft_error, hann};
use crate::EngineError;

/// A frequency response function estimated from sampled records.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfEstimate {
    /// `k fs / segment_len`, `k = 0..=segment_len / 2`.
    pub frequencies: Vec<f64>,
    /// `H1 = S_xy / S_xx` (output over input); 0 where the input has no power.
    pub h: Vec<Complex64>,
    /// `γ² = |S_xy|² / (S_xx S_yy)`, in `[0, 1]`; 0 where either record has no power.
    pub coherence: Vec<f64>,
    /// Number of averaged segments.
    pub segments: usize,
}

/// The H1 estimate `S_xy / S_xx` of the frequency response from `input` (x) to `output`
/// (y), both sampled at `fs`, by Welch's method (Welch, IEEE Trans. Audio Electroacoust.
/// 15 (1967) 70–73; Bendat & Piersol, *Random Data*, 4th ed., section 9.2): the records are
/// cut into segments of `segment_len` samples overlapping by the fraction `overlap`
/// (0.5 is the usual choice for a Hann window), each segment has its mean removed and is
/// multiplied by a periodic Hann window, and the cross spectrum `S_xy = Σ conj(X) Y` and
/// the auto spectra `S_xx = Σ |X|²`, `S_yy = Σ |Y|²` are summed over the segments. The
/// common scale of the spectra cancels in `H1` and in the coherence. Output noise that is
/// uncorrelated with the input averages out of `H1`; noise on the input biases it low.
pub fn h1_estimate(
    input: &[f64],
    output: &[f64],
    fs: f64,
    segment_len: usize,
    overlap: f64,
) -> Result<FrfEstimate, EngineError> {
    check_samples("input", input, 4)?;
    check_samples("output", output, 4)?;
    check_positive("fs", fs)?;
    if input.len() != output.len() {
        return Err(EngineError::InvalidInput(format!(
            "output: expected as many samples as the input ({}), got {}",
            input.len(),
            output.len()
        )));
    }
    if segment_len < 4 || segment_len > input.len() {
        return Err(EngineError::InvalidInput(format!(
            "segment_len: must lie in [4, {}] (the record length), got {segment_len}",
            input.len()
        )));
    }
    if !(0.0..1.0).contains(&overlap) {
        return Err(EngineError::InvalidInput(format!(
            "overlap: must lie in [0, 1), got {overlap}"
        )));
    }
    let len = segment_len;
    let shift = len - ((overlap * len as f64).round() as usize).min(len - 1);
    let segments = 1 + (input.len() - len) / shift;

    let window = hann(len);
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(len);
    let (mut xs, mut ys) = (fft.make_output_vec(), fft.make_output_vec());
    let mut scratch = fft.make_scratch_vec();
    let mut buffer = vec![0.0; len];
    let bins = xs.len();
    let (mut sxx, mut syy) = (vec![0.0; bins], vec![0.0; bins]);
    let mut sxy = vec![Complex64::new(0.0, 0.0); bins];
    for s in 0..segments {
        let range = s * shift..s * shift + len;
        for (record, spectrum) in [(&input[range.clone()], &mut xs), (&output[range], &mut ys)] {
            let mean = record.iter().sum::<f64>() / len as f64;
            for ((b, v), w) in buffer.iter_mut().zip(record).zip(&window) {
                *b = (v - mean) * w;
            }
            fft.process_with_scratch(&mut buffer, spectrum, &mut scratch)
                .map_err(fft_error)?;
        }
        for k in 0..bins {
            sxx[k] += xs[k].norm_sqr();
            syy[k] += ys[k].norm_sqr();
            sxy[k] += xs[k].conj() * ys[k];
        }
    }
    let h = (0..bins)
        .map(|k| {
            if sxx[k] > 0.0 {
                sxy[k] / sxx[k]
            } else {
                Complex64::new(0.0, 0.0)
            }
        })
        .collect();
    let coherence = (0..bins)
        .map(|k| {
            let power = sxx[k] * syy[k];
            if power > 0.0 {
                (sxy[k].norm_sqr() / power).min(1.0)
            } else {
                0.0
            }
        })
        .collect();
    Ok(FrfEstimate {
        frequencies: (0..bins).map(|k| k as f64 * fs / len as f64).collect(),
        h,
        coherence,
        segments,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_and_frequencies() {
        // 1000 samples, segments of 200 with 50 % overlap: starts 0, 100, …, 800 → 9.
        let x: Vec<f64> = (0..1000).map(|j| ((j * 7919) % 101) as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.5 * v).collect();
        let e = h1_estimate(&x, &y, 50.0, 200, 0.5).unwrap();
        assert_eq!(e.segments, 9);
        assert_eq!(e.frequencies.len(), 101);
        assert!((e.frequencies[100] - 25.0).abs() < 1e-12);
        // A pure gain: H1 = 2.5 and coherence 1 wherever the input has power.
        for k in 1..101 {
            assert!((e.h[k] - Complex64::new(2.5, 0.0)).norm() < 1e-12);
            assert!((e.coherence[k] - 1.0).abs() < 1e-12);
        }
    }

    /// xorshift64* (Vigna 2016): uniform samples in `[−1, 1)`.
    struct Noise(u64);

    impl Noise {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            2.0 * bits as f64 / (1u64 << 53) as f64 - 1.0
        }
    }

    #[test]
    fn h1_of_a_resonant_iir_filter_driven_by_white_noise() {
        // y_n = x_n + 1.2 y_{n−1} − 0.81 y_{n−2}: poles 0.9 e^{±iθ}, cos θ = 2/3, a resonance
        // at 0.134 fs with a half-power width of about 2 (1 − 0.9) rad = 33 bins of a
        // 1024-sample segment. H(e^{iω}) = 1 / (1 − 1.2 e^{−iω} + 0.81 e^{−2iω}), ω = 2π f / fs.
        // 2^17 samples give 255 half-overlapping segments; the filter's memory (0.9^n)
        // reaches across segment starts, which lowers the coherence by about 1 % and leaves
        // a random error of sqrt((1 − γ²) / (2 K γ²)) ≈ 0.5 %; the window's smoothing of
        // the resonance is (1 bin / 33 bins)² ≈ 1e-3. Hence 3 % and γ² > 0.95.
        let fs = 1000.0;
        let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
        let x: Vec<f64> = (0..1 << 17).map(|_| noise.next()).collect();
        let mut y = vec![0.0; x.len()];
        for n in 0..x.len() {
            let y1 = if n >= 1 { y[n - 1] } else { 0.0 };
            let y2 = if n >= 2 { y[n - 2] } else { 0.0 };
            y[n] = x[n] + 1.2 * y1 - 0.81 * y2;
        }
        let e = h1_estimate(&x, &y, fs, 1024, 0.5).unwrap();
        assert_eq!(e.segments, 255);
        let (mut worst, mut worst_coherence) = (0.0f64, 1.0f64);
        for (k, f) in e.frequencies.iter().enumerate() {
            if !(0.02 * fs..=0.48 * fs).contains(f) {
                continue;
            }
            let z = Complex64::from_polar(1.0, -std::f64::consts::TAU * f / fs);
            let exact = 1.0 / (1.0 - 1.2 * z + 0.81 * z * z);
            worst = worst.max((e.h[k] - exact).norm() / exact.norm());
            worst_coherence = worst_coherence.min(e.coherence[k]);
        }
        println!("H1: worst relative error {worst:.2e}, lowest coherence {worst_coherence:.4}");
        assert!(worst < 0.03);
        assert!(worst_coherence > 0.95);
    }

    #[test]
    fn rejects_bad_input() {
        let x = vec![1.0; 64];
        let invalid =
            |r: Result<FrfEstimate, EngineError>| matches!(r, Err(EngineError::InvalidInput(_)));
        assert!(invalid(h1_estimate(&[], &[], 1.0, 4, 0.5)));
        assert!(invalid(h1_estimate(&x, &x[..63], 1.0, 16, 0.5)));
        assert!(invalid(h1_estimate(&x, &x, 1.0, 65, 0.5)));
        assert!(invalid(h1_estimate(&x, &x, 1.0, 2, 0.5)));
        assert!(invalid(h1_estimate(&x, &x, 1.0, 16, 1.0)));
        assert!(invalid(h1_estimate(&x, &x, -1.0, 16, 0.5)));
        let mut nan = x.clone();
        nan[10] = f64::INFINITY;
        assert!(invalid(h1_estimate(&x, &nan, 1.0, 16, 0.5)));
        // A constant input has no power after the mean is removed: H = 0, coherence 0.
        let e = h1_estimate(&x, &x, 1.0, 16, 0.5).unwrap();
        assert!(e.h.iter().all(|h| h.norm() == 0.0) && e.coherence.iter().all(|c| *c == 0.0));
    }
}

//! Signal processing of uniformly sampled responses: Hann-windowed amplitude spectra and
//! their dominant frequencies, amplitude envelopes, the largest `|x|` of a record,
//! Welch-averaged H1 estimates of frequency response functions, and modal fits of a
//! measured receptance ([`fit_receptance`]).
//!
//! Frequencies are in cycles per unit time of the sampling step (Hz when the step is in
//! seconds); multiply by 2π to compare them with an angular forcing frequency Ω.
//! Every function checks its input (empty or too short records, non-finite samples,
//! mismatched lengths, non-positive steps) and returns [`EngineError::InvalidInput`]
//! instead of panicking.

mod envelope;
mod modal_fit;
mod spectrum;
mod welch;

pub use envelope::{envelope, peak_abs, EnvelopeMethod};
pub use modal_fit::{fit_receptance, Estimate, FittedMode, ModalFit};
pub use spectrum::{amplitude_spectrum, dominant_frequencies, PeakOptions, SpectralPeak, Spectrum};
pub use welch::{h1_estimate, FrfEstimate};

use std::f64::consts::TAU;

use crate::EngineError;

/// Checks that `x` has at least `min_len` samples, all finite.
fn check_samples(name: &str, x: &[f64], min_len: usize) -> Result<(), EngineError> {
    if x.len() < min_len {
        return Err(EngineError::InvalidInput(format!(
            "{name}: need at least {min_len} samples, got {}",
            x.len()
        )));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "{name}: sample {i} is not finite ({})",
            x[i]
        )));
    }
    Ok(())
}

/// Checks that `value` is finite and positive.
fn check_positive(name: &str, value: f64) -> Result<(), EngineError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(EngineError::InvalidInput(format!(
            "{name}: must be finite and positive, got {value}"
        )))
    }
}

/// The periodic ("DFT-even") Hann window `w_j = (1 − cos(2π j / n)) / 2`, `j = 0..n`,
/// whose DFT has exactly three non-zero bins (`n/2` at 0, `−n/4` at ±1).
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| 0.5 * (1.0 - (TAU * j as f64 / n as f64).cos()))
        .collect()
}

/// An FFT error (buffer lengths that do not match a plan) as an engine error.
fn fft_error(e: realfft::FftError) -> EngineError {
    EngineError::InvalidInput(format!("FFT: {e}"))
}

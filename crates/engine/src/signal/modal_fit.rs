//! Modal fit of a measured receptance: `H(ω) = Σ_r 1 / (m_r (ω_r² − ω² + 2i ζ_r ω_r ω)) + R`
//! over a band (the definition of a mode's receptance that `nppf modes` refers to the
//! actuator), `R` the residual flexibility of the modes outside the band (a real
//! constant).
//!
//! Start: the `modes` largest local maxima of `|H|` (ω_r), their half-power bandwidths
//! (ζ_r) and heights (`1/m_r = 2 ζ_r ω_r² |H|max`). Then Levenberg-Marquardt on the real and
//! imaginary parts of the relative misfit `(H_fit − H) / |H|`, with the analytic Jacobian:
//! relative, as the error of a measured receptance is (an H1 estimate's scatter is
//! `|H| √((1 − γ²) / (2 n γ²))`), so the peak does not dominate and the intervals hold
//! where the noise grows with `|H|`. The 95 % intervals are `1.96 σ √diag((JᵀJ)⁻¹)` with
//! `σ² = SSR / (2M − P)` (`M` points, `P` parameters), the linearised least-squares
//! covariance from the fit's residuals; the modal mass's by the delta method from
//! `1/m_r`'s.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex;

use crate::EngineError;

/// An identified number with the half-width of its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub half_width_95: f64,
}

/// One identified mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedMode {
    /// `ω_r` (rad per unit time of the frequencies given).
    pub omega: Estimate,
    pub damping_ratio: Estimate,
    pub modal_mass: Estimate,
}

impl FittedMode {
    /// `k_r = m_r ω_r²`.
    pub fn modal_stiffness(&self) -> f64 {
        self.modal_mass.value * self.omega.value * self.omega.value
    }
}

/// The fit: its modes by increasing frequency, the residual flexibility, and its quality:
/// the RMS over the points of the relative misfit `|H_fit − H| / |H|`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalFit {
    pub modes: Vec<FittedMode>,
    pub residual_flexibility: Estimate,
    pub normalised_residual: f64,
}

/// Parameters per mode: `ω_r`, `ζ_r`, `a_r = 1/m_r`; then `R`.
const PER_MODE: usize = 3;

/// The model's receptance at `w` and, with `jacobian`, its derivatives by the parameters.
fn model(p: &[f64], w: f64, mut jacobian: Option<&mut [Complex<f64>]>) -> Complex<f64> {
    let modes = (p.len() - 1) / PER_MODE;
    let mut h = Complex::new(p[p.len() - 1], 0.0);
    for r in 0..modes {
        let (wr, z, a) = (p[PER_MODE * r], p[PER_MODE * r + 1], p[PER_MODE * r + 2]);
        let d = Complex::new(wr * wr - w * w, 2.0 * z * wr * w);
        let t = a / d;
        h += t;
        if let Some(j) = jacobian.as_deref_mut() {
            let t2 = t / d;
            j[PER_MODE * r] = -t2 * Complex::new(2.0 * wr, 2.0 * z * w);
            j[PER_MODE * r + 1] = -t2 * Complex::new(0.0, 2.0 * wr * w);
            j[PER_MODE * r + 2] = 1.0 / d;
        }
    }
    if let Some(j) = jacobian {
        j[p.len() - 1] = Complex::new(1.0, 0.0);
    }
    h
}

/// Fits `modes` modes and a residual flexibility to the receptance `h` measured at the
/// angular frequencies `omega` (strictly increasing, positive, finite; `h` finite).
pub fn fit_receptance(
    omega: &[f64],
    h: &[Complex<f64>],
    modes: usize,
) -> Result<ModalFit, EngineError> {
    let bad = |m: String| Err(EngineError::InvalidInput(m));
    if modes == 0 {
        return bad("modes: at least one mode to fit".into());
    }
    if omega.len() != h.len() {
        return bad(format!(
            "receptance: {} frequencies but {} values",
            omega.len(),
            h.len()
        ));
    }
    let count = PER_MODE * modes + 1;
    if omega.len() < 2 * count {
        return bad(format!(
            "receptance: {} points are too few for {modes} mode(s) (at least {})",
            omega.len(),
            2 * count
        ));
    }
    for (i, (&w, v)) in omega.iter().zip(h).enumerate() {
        if !(w.is_finite() && w > 0.0) {
            return bad(format!(
                "frequency {i}: must be finite and positive, got {w}"
            ));
        }
        if !(v.re.is_finite() && v.im.is_finite() && v.norm() > 0.0) {
            return bad(format!(
                "receptance {i}: must be finite and non-zero, got {v}"
            ));
        }
        if i > 0 && w <= omega[i - 1] {
            return bad(format!(
                "frequency {i}: frequencies must increase ({w} after {})",
                omega[i - 1]
            ));
        }
    }
    let mut p = start(omega, h, modes)?;
    let residuals = |p: &[f64]| -> f64 {
        (omega.iter().zip(h))
            .map(|(&w, v)| ((model(p, w, None) - v) / v.norm()).norm_sqr())
            .sum()
    };
    let (m, n) = (omega.len(), count);
    let mut jrow = vec![Complex::new(0.0, 0.0); n];
    let mut lambda = 1e-3;
    let mut ssr = residuals(&p);
    for _ in 0..500 {
        let (j, r) = linearise(omega, h, &p, &mut jrow);
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-300);
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f64> = p.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let s = residuals(&trial);
            if s.is_finite() && s < ssr {
                let change = step
                    .iter()
                    .zip(&p)
                    .map(|(d, v)| (d / v.abs().max(1e-300)).abs())
                    .fold(0.0f64, f64::max);
                p = trial;
                let done = (ssr - s) <= 1e-15 * ssr || change < 1e-13;
                ssr = s;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                if done {
                    return finish(omega, h, p, m, n, ssr, &mut jrow);
                }
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    finish(omega, h, p, m, n, ssr, &mut jrow)
}

/// The real Jacobian (`2M × P`: real parts, then imaginary parts) and the residual
/// vector `(H_fit − H) / |H|` at `p`.
fn linearise(
    omega: &[f64],
    h: &[Complex<f64>],
    p: &[f64],
    jrow: &mut [Complex<f64>],
) -> (DMatrix<f64>, DVector<f64>) {
    let (m, n) = (omega.len(), p.len());
    let mut j = DMatrix::zeros(2 * m, n);
    let mut r = DVector::zeros(2 * m);
    for (i, (&w, v)) in omega.iter().zip(h).enumerate() {
        let weight = 1.0 / v.norm();
        let e = (model(p, w, Some(jrow)) - v) * weight;
        r[i] = e.re;
        r[m + i] = e.im;
        for k in 0..n {
            j[(i, k)] = jrow[k].re * weight;
            j[(m + i, k)] = jrow[k].im * weight;
        }
    }
    (j, r)
}

/// The estimates and their intervals at the converged parameters.
fn finish(
    omega: &[f64],
    h: &[Complex<f64>],
    p: Vec<f64>,
    m: usize,
    n: usize,
    ssr: f64,
    jrow: &mut [Complex<f64>],
) -> Result<ModalFit, EngineError> {
    let (j, _) = linearise(omega, h, &p, jrow);
    let sigma2 = ssr / (2 * m - n) as f64;
    let covariance = (j.transpose() * &j).try_inverse().ok_or_else(|| {
        EngineError::Singular("receptance: the fit's parameters are not determined".into())
    })?;
    let half = |k: usize| 1.96 * (sigma2 * covariance[(k, k)]).max(0.0).sqrt();
    let mut modes: Vec<FittedMode> = (0..(n - 1) / PER_MODE)
        .map(|r| {
            let (a, ha) = (p[PER_MODE * r + 2], half(PER_MODE * r + 2));
            FittedMode {
                omega: Estimate {
                    value: p[PER_MODE * r].abs(),
                    half_width_95: half(PER_MODE * r),
                },
                damping_ratio: Estimate {
                    value: p[PER_MODE * r + 1],
                    half_width_95: half(PER_MODE * r + 1),
                },
                modal_mass: Estimate {
                    value: 1.0 / a,
                    half_width_95: ha / (a * a),
                },
            }
        })
        .collect();
    if let Some(bad) = modes
        .iter()
        .find(|f| !(f.damping_ratio.value > 0.0 && f.modal_mass.value > 0.0))
    {
        return Err(EngineError::Diverged(format!(
            "receptance: the fit gives a mode at {} with damping ratio {} and modal mass {} \
             (fewer modes, or a band around the resonances)",
            crate::text::num(bad.omega.value),
            crate::text::num(bad.damping_ratio.value),
            crate::text::num(bad.modal_mass.value)
        )));
    }
    modes.sort_by(|a, b| a.omega.value.total_cmp(&b.omega.value));
    Ok(ModalFit {
        modes,
        residual_flexibility: Estimate {
            value: p[n - 1],
            half_width_95: half(n - 1),
        },
        normalised_residual: (ssr / m as f64).sqrt(),
    })
}

/// Starting parameters: the largest local maxima of `|H|`, their half-power bandwidths
/// and heights.
fn start(omega: &[f64], h: &[Complex<f64>], modes: usize) -> Result<Vec<f64>, EngineError> {
    let mag: Vec<f64> = h.iter().map(|v| v.norm()).collect();
    let mut peaks: Vec<usize> = (1..mag.len() - 1)
        .filter(|&i| mag[i] > mag[i - 1] && mag[i] >= mag[i + 1])
        .collect();
    peaks.sort_by(|&a, &b| mag[b].total_cmp(&mag[a]));
    if peaks.len() < modes {
        return Err(EngineError::InvalidInput(format!(
            "receptance: {} resonance peak(s) in the band, {modes} mode(s) asked",
            peaks.len()
        )));
    }
    let mut p = Vec::with_capacity(PER_MODE * modes + 1);
    for &i in &peaks[..modes] {
        let level = mag[i] / std::f64::consts::SQRT_2;
        // Where |H| crosses the half-power level on either side (linear between points).
        let cross = |mut range: Box<dyn Iterator<Item = usize>>| {
            range.find(|&k| mag[k] < level).map(|k| {
                let (a, b) = if k < i { (k, k + 1) } else { (k - 1, k) };
                let t = (level - mag[a]) / (mag[b] - mag[a]);
                omega[a] + t * (omega[b] - omega[a])
            })
        };
        let w = omega[i];
        let (lo, hi) = (
            cross(Box::new((0..i).rev())),
            cross(Box::new(i + 1..mag.len())),
        );
        let zeta: f64 = match (lo, hi) {
            (Some(a), Some(b)) => (b - a) / (2.0 * w),
            (Some(a), None) => (w - a) / w,
            (None, Some(b)) => (b - w) / w,
            (None, None) => 0.05,
        }
        .max(1e-6);
        p.extend([w, zeta, 2.0 * zeta * w * w * mag[i]]);
    }
    p.push(0.0);
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn receptance(modes: &[(f64, f64, f64)], residual: f64, w: f64) -> Complex<f64> {
        modes
            .iter()
            .fold(Complex::new(residual, 0.0), |h, &(m, k, z)| {
                let wr = (k / m).sqrt();
                h + 1.0 / (m * Complex::new(wr * wr - w * w, 2.0 * z * wr * w))
            })
    }

    fn grid(lo_hz: f64, hi_hz: f64, step_hz: f64) -> Vec<f64> {
        let n = ((hi_hz - lo_hz) / step_hz).round() as usize;
        (0..=n)
            .map(|i| std::f64::consts::TAU * (lo_hz + i as f64 * step_hz))
            .collect()
    }

    #[test]
    fn table_1s_mode_is_recovered_exactly_from_an_exact_receptance() {
        // m1 = 0.093 kg, k_t = 270.27 N/m, ζ = 0.01 (Table 1), 5-13 Hz every 0.02 Hz: the
        // half-power band (0.17 Hz) holds 8 points.
        let (m, k, z, r) = (0.093, 270.27, 0.01, 2e-5);
        let omega = grid(5.0, 13.0, 0.02);
        let h: Vec<_> = omega
            .iter()
            .map(|&w| receptance(&[(m, k, z)], r, w))
            .collect();
        let fit = fit_receptance(&omega, &h, 1).unwrap();
        let f = &fit.modes[0];
        assert!(
            (f.omega.value / (k / m).sqrt() - 1.0).abs() < 1e-10,
            "{f:?}"
        );
        assert!((f.damping_ratio.value / z - 1.0).abs() < 1e-8, "{f:?}");
        assert!((f.modal_mass.value / m - 1.0).abs() < 1e-8, "{f:?}");
        assert!((f.modal_stiffness() / k - 1.0).abs() < 1e-8);
        assert!(
            (fit.residual_flexibility.value / r - 1.0).abs() < 1e-6,
            "{fit:?}"
        );
        assert!(fit.normalised_residual < 1e-10);
    }

    #[test]
    fn with_noise_the_intervals_hold_the_truth() {
        // 1 % complex noise proportional to |H| (a fixed LCG): the true values lie within
        // the 95 % intervals, and the intervals are narrow.
        let (m, k, z) = (0.093, 270.27, 0.01);
        let omega = grid(6.0, 12.0, 0.01);
        let mut state = 7u64;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let h: Vec<_> = omega
            .iter()
            .map(|&w| {
                let v = receptance(&[(m, k, z)], 0.0, w);
                v + v.norm() * 0.01 * Complex::new(uniform(), uniform()) * 3.4
            })
            .collect();
        let fit = fit_receptance(&omega, &h, 1).unwrap();
        let f = &fit.modes[0];
        let within = |e: Estimate, truth: f64| (e.value - truth).abs() <= e.half_width_95;
        assert!(within(f.omega, (k / m).sqrt()), "{f:?}");
        assert!(within(f.damping_ratio, z), "{f:?}");
        assert!(within(f.modal_mass, m), "{f:?}");
        assert!(f.damping_ratio.half_width_95 < 0.05 * z, "{f:?}");
        assert!(f.modal_mass.half_width_95 < 0.05 * m, "{f:?}");
        // The noise's RMS: 0.034 x sqrt(2 / 12) = 1.4 %.
        assert!(
            (fit.normalised_residual / 0.0139 - 1.0).abs() < 0.1,
            "{fit:?}"
        );
    }

    #[test]
    fn two_modes_of_a_beam_are_recovered() {
        // The test bed beam's first two modes at the actuator (8.58 and 61.9 Hz).
        let modes = [
            (0.093, 270.27, 0.01),
            (0.05, 0.05 * (61.9 * std::f64::consts::TAU).powi(2), 0.01),
        ];
        let omega = grid(4.0, 80.0, 0.02);
        let h: Vec<_> = omega.iter().map(|&w| receptance(&modes, 1e-6, w)).collect();
        let fit = fit_receptance(&omega, &h, 2).unwrap();
        for (f, &(m, k, z)) in fit.modes.iter().zip(&modes) {
            assert!((f.omega.value / (k / m).sqrt() - 1.0).abs() < 1e-9, "{f:?}");
            assert!((f.damping_ratio.value / z - 1.0).abs() < 1e-7, "{f:?}");
            assert!((f.modal_mass.value / m - 1.0).abs() < 1e-7, "{f:?}");
        }
    }

    #[test]
    fn bad_records_are_refused_naming_the_row() {
        let omega = grid(5.0, 13.0, 0.02);
        let h: Vec<_> = omega
            .iter()
            .map(|&w| receptance(&[(0.093, 270.27, 0.01)], 0.0, w))
            .collect();
        let message = |omega: &[f64], h: &[Complex<f64>], modes| {
            fit_receptance(omega, h, modes).unwrap_err().to_string()
        };
        let mut unsorted = omega.clone();
        unsorted.swap(10, 11);
        assert!(message(&unsorted, &h, 1).contains("frequency 11"));
        let mut nan = h.clone();
        nan[3] = Complex::new(f64::NAN, 0.0);
        assert!(message(&omega, &nan, 1).contains("receptance 3"));
        let mut zero = h.clone();
        zero[4] = Complex::new(0.0, 0.0);
        assert!(message(&omega, &zero, 1).contains("receptance 4"));
        assert!(message(&omega[..5], &h[..5], 1).contains("too few"));
        assert!(message(&omega, &h, 0).contains("modes"));
        assert!(message(&omega, &h, 3).contains("resonance peak"));
    }
}

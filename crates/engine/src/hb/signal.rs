//! Response measures of a harmonic-balance solution: first-harmonic amplitude and the
//! maximum of `|q(t)|` over a period from the reconstructed signal.

use super::{cos_slot, sin_slot};

/// `(sin kθ, cos kθ)` for `k = 1, 2, …` from one `sin_cos` by the angle-addition
/// recurrence (rounding grows like `k ε`, negligible for the harmonics a balance uses).
fn harmonics_of(theta: f64) -> impl Iterator<Item = (f64, f64)> {
    let (s1, c1) = theta.sin_cos();
    std::iter::successors(Some((s1, c1)), move |&(s, c)| {
        Some((s * c1 + c * s1, c * c1 - s * s1))
    })
}

/// `q_dof(θ)` at phase `θ = Ω t` from the coefficients `x` of an `n`-DOF system with
/// harmonics `1..=h` (layout of [`super::HarmonicBalance`]).
pub fn time_value(x: &[f64], n: usize, h: usize, dof: usize, theta: f64) -> f64 {
    (1..=h)
        .zip(harmonics_of(theta))
        .fold(x[dof], |acc, (k, (s, c))| {
            acc + x[cos_slot(k) * n + dof] * c + x[sin_slot(k) * n + dof] * s
        })
}

/// The harmonic-truncation estimate of a solution with harmonics `1..=h` of an `n`-DOF
/// system: the share of the response the first neglected harmonics would carry, each
/// extrapolated geometrically from the two highest of its parity,
/// `A_{p+2} ≈ A_p² / A_{p-2}` for `p = h, h - 1`, with `A_k = sqrt(Σ_dof a_k² + b_k²)`,
/// over `sqrt(Σ_k A_k²)`. For a smooth nonlinearity the harmonics decay geometrically
/// and this is the size of what the balance leaves out (the paper's NPPF at H = 3:
/// 1.4e-5 against H = 5's 1.3e-5); a non-smooth one (a gap, friction) decays slower and
/// is underestimated, so read it as an indicator. `None` for `h < 3` or no oscillation.
pub fn truncation(x: &[f64], n: usize, h: usize) -> Option<f64> {
    if h < 3 {
        return None;
    }
    let amplitude = |k: usize| {
        (0..n)
            .map(|d| x[cos_slot(k) * n + d].powi(2) + x[sin_slot(k) * n + d].powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let total = (1..=h).map(|k| amplitude(k).powi(2)).sum::<f64>().sqrt();
    let next = |p: usize| {
        let below = amplitude(p - 2);
        if p >= 3 && below > 0.0 {
            amplitude(p).powi(2) / below
        } else {
            0.0
        }
    };
    (total > 0.0).then(|| next(h).max(next(h - 1)) / total)
}

/// First and second derivatives of `q_dof` with respect to `θ`.
fn derivatives(x: &[f64], n: usize, h: usize, dof: usize, theta: f64) -> (f64, f64) {
    (1..=h)
        .zip(harmonics_of(theta))
        .fold((0.0, 0.0), |(d1, d2), (k, (s, c))| {
            let kf = k as f64;
            let (a, b) = (x[cos_slot(k) * n + dof], x[sin_slot(k) * n + dof]);
            (d1 + kf * (b * c - a * s), d2 - kf * kf * (a * c + b * s))
        })
}

/// Amplitude `sqrt(a1² + b1²)` of the first harmonic of DOF `dof`.
pub fn amplitude_h1(x: &[f64], n: usize, dof: usize) -> f64 {
    x[cos_slot(1) * n + dof].hypot(x[sin_slot(1) * n + dof])
}

/// `max_t |q_dof(t)|` over one period: the largest of `16 (2h + 1)` samples, refined by
/// Newton's method on `dq/dθ = 0` (the signal is a trigonometric polynomial, so this is
/// exact to rounding).
pub fn max_abs(x: &[f64], n: usize, h: usize, dof: usize) -> f64 {
    let samples = 16 * (2 * h + 1);
    let step = std::f64::consts::TAU / samples as f64;
    let (mut theta, mut best) = (0.0, 0.0f64);
    for j in 0..samples {
        let t = j as f64 * step;
        let v = time_value(x, n, h, dof, t).abs();
        if v > best {
            best = v;
            theta = t;
        }
    }
    let mut t = theta;
    for _ in 0..8 {
        let (d1, d2) = derivatives(x, n, h, dof, t);
        if d2 == 0.0 {
            break;
        }
        let dt = (d1 / d2).clamp(-step, step);
        t -= dt;
        if dt.abs() < 1e-15 {
            break;
        }
    }
    // Keep the refinement only if it stayed near the sample and improved it.
    let refined = time_value(x, n, h, dof, t).abs();
    if (t - theta).abs() <= step && refined >= best {
        refined
    } else {
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncation_extrapolates_the_first_neglected_harmonic() {
        // One DOF, h = 3: cos θ + 0.01 cos 3θ predicts 10⁻⁴ at 5θ, over sqrt(1 + 10⁻⁴).
        let mut x = vec![0.0; 7];
        x[cos_slot(1)] = 1.0;
        x[cos_slot(3)] = 0.01;
        let t = truncation(&x, 1, 3).unwrap();
        assert!((t - 1e-4 / (1.0f64 + 1e-4).sqrt()).abs() < 1e-18, "{t}");
        // h = 4 with every harmonic: 2θ at 0.1 and 4θ at 0.02 predict 0.004 at 6θ.
        let mut x = vec![0.0; 9];
        x[cos_slot(1)] = 1.0;
        x[sin_slot(2)] = 0.1;
        x[cos_slot(3)] = 0.01;
        x[cos_slot(4)] = 0.02;
        let t = truncation(&x, 1, 4).unwrap();
        let total = (1.0f64 + 0.01 + 1e-4 + 4e-4).sqrt();
        assert!((t - 0.004 / total).abs() < 1e-15, "{t}");
        assert_eq!(truncation(&x[..3], 1, 1), None);
        assert_eq!(truncation(&[0.0; 7], 1, 3), None);
    }

    #[test]
    fn max_of_a_two_harmonic_signal() {
        // q(θ) = cos θ + 0.3 cos 3θ has max |q| = 1.3 at θ = 0; shifted by a phase φ the
        // max is unchanged but no longer on a sample.
        let phase = 0.123_456;
        let h = 3;
        let mut x = vec![0.0; 2 * h + 1];
        for (k, amp) in [(1usize, 1.0), (3, 0.3)] {
            let (s, c) = (k as f64 * phase).sin_cos();
            // cos(k(θ − φ)) = cos kφ cos kθ + sin kφ sin kθ.
            x[cos_slot(k)] = amp * c;
            x[sin_slot(k)] = amp * s;
        }
        assert!((max_abs(&x, 1, h, 0) - 1.3).abs() < 1e-13);
        assert!((amplitude_h1(&x, 1, 0) - 1.0).abs() < 1e-15);
        assert!((time_value(&x, 1, h, 0, phase) - 1.3).abs() < 1e-14);
    }
}

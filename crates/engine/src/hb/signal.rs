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

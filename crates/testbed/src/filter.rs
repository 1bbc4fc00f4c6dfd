//! Second-order Butterworth sections, for band-limiting the white-noise disturbance.

use std::f64::consts::{PI, SQRT_2};

/// A biquad in transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// Butterworth low-pass (`high = false`) or high-pass at `fc` for sample rate `fs`
    /// (`0 < fc < fs / 2`), by the bilinear transform prewarped at `fc`.
    pub(crate) fn butterworth(fc: f64, fs: f64, high: bool) -> Self {
        let k = (PI * fc / fs).tan();
        let norm = 1.0 / (1.0 + SQRT_2 * k + k * k);
        let a = [
            2.0 * (k * k - 1.0) * norm,
            (1.0 - SQRT_2 * k + k * k) * norm,
        ];
        let b = if high {
            [norm, -2.0 * norm, norm]
        } else {
            let b0 = k * k * norm;
            [b0, 2.0 * b0, b0]
        };
        Self { b, a, z: [0.0; 2] }
    }

    /// One sample.
    #[inline]
    pub(crate) fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `|H(e^{j w T})|` of a biquad, from its coefficients.
    fn gain(q: &Biquad, f: f64, fs: f64) -> f64 {
        let w = 2.0 * PI * f / fs;
        let (c1, s1, c2, s2) = (w.cos(), w.sin(), (2.0 * w).cos(), (2.0 * w).sin());
        let num = (
            q.b[0] + q.b[1] * c1 + q.b[2] * c2,
            -q.b[1] * s1 - q.b[2] * s2,
        );
        let den = (1.0 + q.a[0] * c1 + q.a[1] * c2, -q.a[0] * s1 - q.a[1] * s2);
        num.0.hypot(num.1) / den.0.hypot(den.1)
    }

    #[test]
    fn half_power_at_the_corner_and_unit_passband() {
        let fs = 10_000.0;
        let lp = Biquad::butterworth(20.0, fs, false);
        let hp = Biquad::butterworth(2.0, fs, true);
        assert!((gain(&lp, 20.0, fs) - SQRT_2.recip()).abs() < 1e-12);
        // (1 + a1 cos w + a2 cos 2w nearly cancels at 2 Hz: 1e-16 / (pi 2 / fs)^2.)
        assert!((gain(&hp, 2.0, fs) - SQRT_2.recip()).abs() < 1e-8);
        assert!((gain(&lp, 0.0, fs) - 1.0).abs() < 1e-12);
        assert!((gain(&hp, fs / 2.0, fs) - 1.0).abs() < 1e-12);
        // The filter that runs is the one analysed: a constant through the low-pass.
        let mut q = lp;
        let y = (0..100_000).map(|_| q.step(1.0)).last().unwrap();
        assert!((y - 1.0).abs() < 1e-12);
    }
}

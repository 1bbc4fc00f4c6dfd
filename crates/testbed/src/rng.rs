//! A small deterministic random source: xoshiro256++ (Blackman and Vigna, ACM Trans. Math.
//! Softw. 47 (2021) 36) seeded through SplitMix64, with Gaussian samples by the
//! Box-Muller transform. Seeded runs are repeatable on every platform.

use std::f64::consts::TAU;

/// xoshiro256++ with a cached second Box-Muller sample.
#[derive(Debug, Clone)]
pub(crate) struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// The generator for `seed`; the state is filled by SplitMix64 so any seed works.
    pub(crate) fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Self {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = (s[0].wrapping_add(s[3])).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on `(0, 1]`: the top 53 bits, shifted off zero.
    fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal sample.
    pub(crate) fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let r = (-2.0 * self.uniform_open0().ln()).sqrt();
        let phi = TAU * self.uniform_open0();
        self.spare = Some(r * phi.sin());
        r * phi.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_sequence_of_xoshiro256pp() {
        // The reference implementation from state (1, 2, 3, 4) gives these first outputs.
        let mut r = Rng {
            s: [1, 2, 3, 4],
            spare: None,
        };
        let first: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(first, [41943041, 58720359, 3588806011781223]);
    }

    #[test]
    fn normal_moments() {
        let mut r = Rng::new(7);
        let n = 400_000;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            s1 += z;
            s2 += z * z;
            s4 += z.powi(4);
        }
        let (m, v, k) = (s1 / n as f64, s2 / n as f64, s4 / n as f64);
        // Standard errors: 1/sqrt(n) = 1.6e-3 for the mean, sqrt(2/n) = 2.2e-3 for the
        // variance, sqrt(96/n) = 1.5e-2 for the fourth moment (3).
        assert!(m.abs() < 8e-3 && (v - 1.0).abs() < 1.1e-2 && (k - 3.0).abs() < 0.08);
        let mut a = Rng::new(7);
        assert_eq!(a.normal(), Rng::new(7).normal());
        assert_ne!(Rng::new(1).normal(), Rng::new(2).normal());
    }
}

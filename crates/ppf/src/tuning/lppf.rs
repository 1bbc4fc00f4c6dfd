//! H-infinity tuning of the linear PPF controller by the fixed-point method (eq. 7-20),
//! for the undamped linear primary (`delta = 0`, `zeta = 0` in eq. 5-6).

use num_complex::Complex64;

use crate::error::PpfError;

/// The normalised linear closed loop: filter ratio `mu`, filter damping `alpha`, gain `g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lppf {
    /// `mu = omega_f / omega_1`.
    pub mu: f64,
    /// Filter damping ratio alpha.
    pub alpha: f64,
    /// Normalised gain g.
    pub g: f64,
}

/// The first of the Routh-Hurwitz conditions (17)-(19) that a closed loop violates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RouthHurwitzViolation {
    /// Eq. (17): coefficient `A_index` of eq. (16) is not positive.
    NonPositiveCoefficient { index: usize, value: f64 },
    /// Eq. (18): `A2 A3 - A1 A4 <= 0`.
    Condition18 { value: f64 },
    /// Eq. (19): `A1 A2 A3 - A1^2 A4 - A0 A3^2 <= 0`.
    Condition19 { value: f64 },
}

impl Lppf {
    /// `s^2 + 2 alpha mu s + mu^2`: the filter polynomial, numerator of eq. (7).
    fn filter(&self, s: Complex64) -> Complex64 {
        s * s + 2.0 * self.alpha * self.mu * s + self.mu * self.mu
    }

    /// `(s^2 + 1)(s^2 + 2 alpha mu s + mu^2) - g`: the denominator of eq. (7).
    fn characteristic(&self, s: Complex64) -> Complex64 {
        (s * s + 1.0) * self.filter(s) - self.g
    }

    /// Eq. (7): the normalised driving-point receptance `y1(j Omega)`.
    pub fn receptance(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        self.filter(s) / self.characteristic(s)
    }

    /// Eq. (7) differentiated: `(dy1/dOmega, dy1/dmu, dy1/dalpha)` at `j Omega`.
    ///
    /// With `C` the filter polynomial and `E = (s^2 + 1) C - g`, `y1 = C / E` gives
    /// `dy1/dp = -g (dC/dp) / E^2` for `p = mu, alpha`, and `dy1/dOmega = j dy1/ds`.
    pub fn receptance_derivatives(&self, omega: f64) -> [Complex64; 3] {
        let s = Complex64::new(0.0, omega);
        let (c, e) = (self.filter(s), self.characteristic(s));
        let dc_ds = 2.0 * s + 2.0 * self.alpha * self.mu;
        let de_ds = 2.0 * s * c + (s * s + 1.0) * dc_ds;
        let dy_ds = (dc_ds * e - c * de_ds) / (e * e);
        let dc_dmu = 2.0 * self.alpha * s + 2.0 * self.mu;
        let dc_dalpha = 2.0 * self.mu * s;
        let k = -self.g / (e * e);
        [Complex64::i() * dy_ds, k * dc_dmu, k * dc_dalpha]
    }

    /// Eq. (8) as printed: `|y1(Omega)|`.
    pub fn modulus(&self, omega: f64) -> f64 {
        let (w, a2, m2, g) = (omega * omega, self.alpha.powi(2), self.mu.powi(2), self.g);
        let num = w * w + (4.0 * a2 - 2.0) * m2 * w + m2 * m2;
        let den = (w - 1.0).powi(2) * m2 * m2
            + 2.0 * ((2.0 * a2 - 1.0) * w * w + (1.0 - 2.0 * a2) * w + g) * (w - 1.0) * m2
            + (-w * w + w + g).powi(2);
        (num / den).sqrt()
    }

    /// Eq. (16): `[A0, A1, A2, A3, A4]`, the coefficients of the denominator of eq. (7),
    /// `s^4 + 2 alpha mu s^3 + (mu^2 + 1) s^2 + 2 alpha mu s + mu^2 - g`.
    pub fn characteristic_coefficients(&self) -> [f64; 5] {
        let am = 2.0 * self.alpha * self.mu;
        let m2 = self.mu * self.mu;
        [m2 - self.g, am, m2 + 1.0, am, 1.0]
    }

    /// Eq. (17)-(19): the Routh-Hurwitz conditions on eq. (16), evaluated as such; `Ok`
    /// when the closed loop is asymptotically stable, else the first violated condition.
    pub fn routh_hurwitz(&self) -> Result<(), RouthHurwitzViolation> {
        let a = self.characteristic_coefficients();
        if let Some(index) = (0..5).find(|&i| !positive(a[i])) {
            return Err(RouthHurwitzViolation::NonPositiveCoefficient {
                index,
                value: a[index],
            });
        }
        let c18 = a[2] * a[3] - a[1] * a[4];
        if !positive(c18) {
            return Err(RouthHurwitzViolation::Condition18 { value: c18 });
        }
        let c19 = a[1] * a[2] * a[3] - a[1] * a[1] * a[4] - a[0] * a[3] * a[3];
        if !positive(c19) {
            return Err(RouthHurwitzViolation::Condition19 { value: c19 });
        }
        Ok(())
    }
}

/// `x > 0`, false for NaN: a Routh-Hurwitz condition holds only if it is a positive number.
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Eq. (9)-(10): the fixed-point frequencies `(Omega_f1, Omega_f2)`, where `|y1|` does
/// not depend on alpha; `Omega^2 = (mu^2 + 1 -/+ sqrt(mu^4 - 2 mu^2 + 2 g + 1)) / 2`.
/// Both are real and positive for `0 < g < 2 mu^2`.
pub fn fixed_points(mu: f64, g: f64) -> (f64, f64) {
    let m2 = mu * mu;
    let root = (m2 * m2 - 2.0 * m2 + 2.0 * g + 1.0).sqrt();
    (
        (2.0 * m2 + 2.0 - 2.0 * root).sqrt() / 2.0,
        (2.0 * m2 + 2.0 + 2.0 * root).sqrt() / 2.0,
    )
}

/// Eq. (11): the filter ratio that equalises `|y1|` at the two fixed points.
pub const MU_OPT: f64 = 1.0;

/// Eq. (12): the alpha for which `|y1|` passes horizontally through `Omega_f1` (mu = 1),
/// `sqrt(3 g / (4 sqrt 2 (sqrt 2 - sqrt g)))`; real for `0 < g < 2`.
pub fn alpha_1(g: f64) -> f64 {
    let r2 = std::f64::consts::SQRT_2;
    (3.0 * g / (4.0 * r2 * (r2 - g.sqrt()))).sqrt()
}

/// Eq. (13): the alpha for which `|y1|` passes horizontally through `Omega_f2` (mu = 1),
/// `sqrt(3 g / (4 sqrt 2 (sqrt 2 + sqrt g)))`.
pub fn alpha_2(g: f64) -> f64 {
    let r2 = std::f64::consts::SQRT_2;
    (3.0 * g / (4.0 * r2 * (r2 + g.sqrt()))).sqrt()
}

/// Eq. (14): `alpha_opt = sqrt(3 g / (4 (2 - g)))`, the quadratic mean of eq. (12)-(13).
pub fn alpha_opt(g: f64) -> f64 {
    (3.0 * g / (4.0 * (2.0 - g))).sqrt()
}

/// Eq. (15): `sqrt(2 / g)`, `|y1|` at the fixed points for `mu = mu_opt`: the minimal
/// maximum response the fixed-point method promises.
pub fn peak_bound(g: f64) -> f64 {
    (2.0 / g).sqrt()
}

/// Eq. (20): the largest stable gain, `g_max = mu^2`.
pub fn g_max(mu: f64) -> f64 {
    mu * mu
}

/// Checks a normalised gain for the fixed-point design: finite and in `(0, mu_opt^2)`,
/// the stable range of eq. (20) with `mu = mu_opt = 1`.
pub fn check_gain(g: f64) -> Result<f64, PpfError> {
    PpfError::check(
        "g",
        g,
        "in (0, mu^2) = (0, 1), the stable range of eq. (20) with mu = 1",
        |g| g > 0.0 && g < g_max(MU_OPT),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix4;

    const GAINS: [f64; 5] = [0.01, 0.05, 0.2, 0.5, 0.9];

    #[test]
    fn printed_modulus_is_the_modulus_of_the_receptance() {
        for &(mu, alpha, g) in &[(1.0, 0.1, 0.05), (0.8, 0.5, 0.3), (1.3, 0.02, 0.9)] {
            let l = Lppf { mu, alpha, g };
            for i in 0..200 {
                let omega = 0.01 * i as f64;
                let (a, b) = (l.modulus(omega), l.receptance(omega).norm());
                assert!((a - b).abs() <= 1e-10 * b, "Omega {omega}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn fixed_points_do_not_depend_on_alpha() {
        for &g in &GAINS {
            for &mu in &[0.8, 1.0, 1.2] {
                let (f1, f2) = fixed_points(mu, g);
                let reference = Lppf { mu, alpha: 0.0, g };
                for &alpha in &[0.01, 0.1, 0.3, 1.0, 10.0] {
                    let l = Lppf { mu, alpha, g };
                    for f in [f1, f2] {
                        let (a, b) = (l.modulus(f), reference.modulus(f));
                        assert!((a - b).abs() <= 1e-9 * b, "g {g} mu {mu} alpha {alpha}");
                    }
                }
                // Invariance also fails just off the fixed points.
                let (lo, hi) = (Lppf { mu, alpha: 0.01, g }, Lppf { mu, alpha: 1.0, g });
                assert!((lo.modulus(1.01 * f1) - hi.modulus(1.01 * f1)).abs() > 1e-6);
            }
        }
    }

    #[test]
    fn mu_opt_equalises_the_fixed_points_and_gives_the_peak_bound() {
        for &g in &GAINS {
            let (f1, f2) = fixed_points(MU_OPT, g);
            // alpha = 0 is eq. (15)'s setting; alpha does not matter at a fixed point.
            let l = Lppf {
                mu: MU_OPT,
                alpha: 0.0,
                g,
            };
            let (p1, p2) = (l.receptance(f1).norm(), l.receptance(f2).norm());
            assert!((p1 - p2).abs() <= 1e-10 * p1);
            assert!((p1 - peak_bound(g)).abs() <= 1e-10 * p1);
            // Other mu do not equalise them.
            let l = Lppf {
                mu: 1.1,
                alpha: 0.0,
                g,
            };
            let (f1, f2) = fixed_points(1.1, g);
            assert!((l.modulus(f1) - l.modulus(f2)).abs() > 1e-3);
        }
    }

    #[test]
    fn alpha_opt_is_the_quadratic_mean() {
        for &g in &GAINS {
            let qm = ((alpha_1(g).powi(2) + alpha_2(g).powi(2)) / 2.0).sqrt();
            assert!((qm - alpha_opt(g)).abs() <= 1e-14);
        }
    }

    #[test]
    fn alpha_1_and_alpha_2_pass_horizontally_through_their_fixed_points() {
        for &g in &GAINS {
            let (f1, f2) = fixed_points(MU_OPT, g);
            for (alpha, f) in [(alpha_1(g), f1), (alpha_2(g), f2)] {
                let l = Lppf {
                    mu: MU_OPT,
                    alpha,
                    g,
                };
                let [dy, _, _] = l.receptance_derivatives(f);
                let y = l.receptance(f);
                let slope = (y.conj() * dy).re / y.norm();
                assert!(slope.abs() <= 1e-9 * y.norm(), "g {g}: slope {slope}");
                // ...which the other alpha does not.
                let other = Lppf {
                    mu: MU_OPT,
                    alpha: 2.0 * alpha,
                    g,
                };
                let [dy, _, _] = other.receptance_derivatives(f);
                let y = other.receptance(f);
                assert!(((y.conj() * dy).re / y.norm()).abs() > 1e-4);
            }
        }
    }

    #[test]
    fn receptance_derivatives_match_finite_differences() {
        let l = Lppf {
            mu: 1.1,
            alpha: 0.2,
            g: 0.3,
        };
        let h = 1e-6;
        for &omega in &[0.3, 0.9, 1.05, 2.0] {
            let d = l.receptance_derivatives(omega);
            let fd = [
                (l.receptance(omega + h) - l.receptance(omega - h)) / (2.0 * h),
                (Lppf { mu: l.mu + h, ..l }.receptance(omega)
                    - Lppf { mu: l.mu - h, ..l }.receptance(omega))
                    / (2.0 * h),
                (Lppf {
                    alpha: l.alpha + h,
                    ..l
                }
                .receptance(omega)
                    - Lppf {
                        alpha: l.alpha - h,
                        ..l
                    }
                    .receptance(omega))
                    / (2.0 * h),
            ];
            for (a, b) in d.iter().zip(&fd) {
                assert!((a - b).norm() <= 1e-6 * (1.0 + b.norm()), "{a} vs {b}");
            }
        }
    }

    /// Closed-loop state matrix of eq. (5)-(6) with delta = 0, state (y1, y1', y2, y2').
    fn state_matrix(l: &Lppf) -> Matrix4<f64> {
        Matrix4::new(
            0.0,
            1.0,
            0.0,
            0.0, //
            -1.0,
            0.0,
            l.g,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            1.0,
            0.0,
            -l.mu * l.mu,
            -2.0 * l.alpha * l.mu,
        )
    }

    #[test]
    fn routh_hurwitz_agrees_with_the_eigenvalues() {
        let mut cases = 0;
        for &mu in &[0.5, 0.9, 1.0, 1.4] {
            for &alpha in &[0.05, 0.2, 1.0] {
                for &ratio in &[0.1, 0.5, 0.95, 1.05, 1.5, 3.0] {
                    let l = Lppf {
                        mu,
                        alpha,
                        g: ratio * mu * mu,
                    };
                    let stable_eig = state_matrix(&l)
                        .complex_eigenvalues()
                        .iter()
                        .all(|e| e.re < 0.0);
                    assert_eq!(l.routh_hurwitz().is_ok(), stable_eig, "{l:?}");
                    assert_eq!(stable_eig, l.g < g_max(mu), "{l:?}");
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 72);
        let unstable = Lppf {
            mu: 1.0,
            alpha: 0.1,
            g: 1.2,
        };
        assert!(matches!(
            unstable.routh_hurwitz(),
            Err(RouthHurwitzViolation::NonPositiveCoefficient { index: 0, .. })
        ));
        let undamped = Lppf {
            mu: 1.0,
            alpha: 0.0,
            g: 0.5,
        };
        assert!(matches!(
            undamped.routh_hurwitz(),
            Err(RouthHurwitzViolation::NonPositiveCoefficient { index: 1, .. })
        ));
        let negative_gain = Lppf {
            mu: 1.0,
            alpha: 0.1,
            g: -0.5,
        };
        assert!(matches!(
            negative_gain.routh_hurwitz(),
            Err(RouthHurwitzViolation::Condition19 { .. })
        ));
    }

    #[test]
    fn characteristic_coefficients_are_those_of_the_denominator() {
        let l = Lppf {
            mu: 1.2,
            alpha: 0.3,
            g: 0.4,
        };
        let a = l.characteristic_coefficients();
        for &(re, im) in &[(0.3, 0.7), (-1.0, 2.0), (0.0, 1.1)] {
            let s = Complex64::new(re, im);
            let poly = a
                .iter()
                .rev()
                .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * s + c);
            assert!((poly - l.characteristic(s)).norm() <= 1e-12 * poly.norm());
        }
    }

    #[test]
    fn gain_check_names_the_field() {
        assert!(check_gain(0.5).is_ok());
        for bad in [0.0, -0.1, 1.0, 1.5, f64::NAN, f64::INFINITY] {
            let e = check_gain(bad).unwrap_err().to_string();
            assert!(e.starts_with("g: must be"), "{e}");
        }
    }
}

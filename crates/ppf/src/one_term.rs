//! Every solution of the one-term harmonic balance of eq. (5)-(6) at one frequency.
//!
//! With phasors `y_i = Re(Y_i e^{iΩτ})` (`Y = A − iB` for `A cos + B sin`) and the primary's
//! damping ζ, the balance (23)-(26) (with NOTES.md's corrections) reads
//! `Q(u) Y1 − g Y2 = 1` and `P(v) Y2 = Y1`, where `u = |Y1|²`, `v = |Y2|²`,
//! `Q(u) = 1 − Ω² + 2iζΩ + (3/4) δ u` and `P(v) = μ² − Ω² + 2iαμΩ + (3/4) δβ v`.
//! Eliminating `Y1 = P(v) Y2` gives `u = |P(v)|² v` and `(Q(u(v)) P(v) − g) Y2 = 1`, so
//! `v |W(v)|² = 1` with `W = Q(u(v)) P(v) − g`: a real polynomial of degree 9 in `v` (3 for
//! the LPPF, where `P` is constant). Its positive real roots are all the solutions, found
//! by [`nppf_engine::poly`] (no random restarts); each gives `Y2 = 1/W(v)` and `Y1 = P Y2`.
//! Without a controller, `u |Q(u)|² = 1` (cubic) and `Y1 = 1/Q(u)`.

use nppf_engine::hb::{cos_slot, sin_slot};
use nppf_engine::poly::Polynomial;
use num_complex::Complex64;

use crate::model::Normalised;
use crate::system::Control;

/// A complex polynomial as real and imaginary parts.
struct ComplexPoly {
    re: Polynomial,
    im: Polynomial,
}

impl ComplexPoly {
    fn mul(&self, o: &ComplexPoly) -> ComplexPoly {
        ComplexPoly {
            re: &(&self.re * &o.re) - &(&self.im * &o.im),
            im: &(&self.re * &o.im) + &(&self.im * &o.re),
        }
    }
    fn norm_sqr(&self) -> Polynomial {
        &(&self.re * &self.re) + &(&self.im * &self.im)
    }
    fn eval(&self, x: f64) -> Complex64 {
        Complex64::new(self.re.eval(x), self.im.eval(x))
    }
}

/// `a + b x` with complex `a`, real `b`.
fn affine(a: Complex64, b: f64) -> ComplexPoly {
    ComplexPoly {
        re: Polynomial::new(vec![a.re, b]),
        im: Polynomial::new(vec![a.im]),
    }
}

/// The phasors `(Y1, Y2)` of every one-term solution at `Ω` (`Y2 = 0` without controller),
/// ascending in `|Y1|`.
pub fn all_solutions(p: &Normalised, control: Control, omega: f64) -> Vec<(Complex64, Complex64)> {
    let w2 = omega * omega;
    let q0 = Complex64::new(1.0 - w2, 2.0 * p.zeta * omega);
    let c1 = 0.75 * p.delta;
    let mut out: Vec<(Complex64, Complex64)> = if control == Control::None {
        let q = affine(q0, c1);
        let f = &(&Polynomial::new(vec![0.0, 1.0]) * &q.norm_sqr()) - &Polynomial::new(vec![1.0]);
        positive_roots(&f)
            .into_iter()
            .map(|u| (q.eval(u).inv(), Complex64::new(0.0, 0.0)))
            .collect()
    } else {
        let c2 = if control == Control::Nppf {
            0.75 * p.delta * p.beta
        } else {
            0.0
        };
        let pp = affine(
            Complex64::new(p.mu * p.mu - w2, 2.0 * p.alpha * p.mu * omega),
            c2,
        );
        let v = Polynomial::new(vec![0.0, 1.0]);
        let u = &v * &pp.norm_sqr();
        let q = ComplexPoly {
            re: &Polynomial::new(vec![q0.re]) + &(&Polynomial::new(vec![c1]) * &u),
            im: Polynomial::new(vec![q0.im]),
        };
        let qp = q.mul(&pp);
        let w = ComplexPoly {
            re: &qp.re - &Polynomial::new(vec![p.g]),
            im: qp.im,
        };
        let f = &(&v * &w.norm_sqr()) - &Polynomial::new(vec![1.0]);
        positive_roots(&f)
            .into_iter()
            .map(|v| {
                let y2 = w.eval(v).inv();
                (pp.eval(v) * y2, y2)
            })
            .collect()
    };
    out.sort_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
    out
}

fn positive_roots(f: &Polynomial) -> Vec<f64> {
    f.real_roots_in(0.0, f64::INFINITY)
        .into_iter()
        .filter(|&r| r > 0.0)
        .collect()
}

/// A one-term solution as harmonic-balance coefficients with `harmonics` harmonics (higher
/// harmonics zero), in the layout of [`nppf_engine::hb`].
pub fn to_coefficients(
    y1: Complex64,
    y2: Complex64,
    control: Control,
    harmonics: usize,
) -> Vec<f64> {
    let n = if control == Control::None { 1 } else { 2 };
    let mut x = vec![0.0; n * (2 * harmonics + 1)];
    for (i, y) in [y1, y2].into_iter().take(n).enumerate() {
        x[cos_slot(1) * n + i] = y.re;
        x[sin_slot(1) * n + i] = -y.im;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use nppf_engine::hb::{HarmonicBalance, HbOptions};

    fn params(delta: f64, beta: f64) -> Normalised {
        let g: f64 = 0.05;
        Normalised {
            omega_1: 1.0,
            mu: 1.0,
            g,
            delta,
            beta,
            alpha: (3.0 * g / (4.0 * (2.0 - g))).sqrt(),
            zeta: 0.01,
        }
    }

    /// Each solution must zero the one-term residual of the engine's harmonic balance
    /// (an independent assembly of the same equations).
    fn check(p: &Normalised, control: Control, omega: f64) -> usize {
        let sys = crate::system::normalised_system(p, control).unwrap();
        let mut hb = HarmonicBalance::new(
            &sys,
            HbOptions {
                harmonics: 1,
                time_samples: None,
            },
        )
        .unwrap();
        let sols = all_solutions(p, control, omega);
        for &(y1, y2) in &sols {
            let x = to_coefficients(y1, y2, control, 1);
            let mut r = vec![0.0; hb.len()];
            hb.residual(&x, omega, &mut r);
            let rn = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(rn < 1e-9, "Omega {omega}: residual {rn} for {y1}");
        }
        sols.len()
    }

    #[test]
    fn every_root_solves_the_balance() {
        for (control, beta) in [
            (Control::Lppf, 0.0),
            (Control::Nppf, 0.0986),
            (Control::Nppf, 0.4),
            (Control::None, 0.0),
        ] {
            for delta in [0.0, 0.003, 0.008] {
                for omega in [0.7, 0.95, 1.1, 1.2, 1.3, 1.45] {
                    assert!(check(&params(delta, beta), control, omega) >= 1);
                }
            }
        }
    }

    #[test]
    fn hardening_duffing_has_three_solutions_inside_its_fold() {
        // Without control, δ = 0.008 bends the resonance far right: at Ω = 1.5 there are
        // three solutions (two stable, one unstable), at Ω = 0.8 one.
        let p = params(0.008, 0.0);
        assert_eq!(check(&p, Control::None, 1.5), 3);
        assert_eq!(check(&p, Control::None, 0.8), 1);
        // The linear case has exactly the receptance.
        let lin = params(0.0, 0.0);
        let sols = all_solutions(&lin, Control::Lppf, 1.05);
        assert_eq!(sols.len(), 1);
        let s = Complex64::new(0.0, 1.05);
        let (a, m, g) = (lin.alpha, lin.mu, lin.g);
        let ctrl = 1.0 / (s * s + 2.0 * a * m * s + m * m);
        let exact = 1.0 / (s * s + 2.0 * lin.zeta * s + 1.0 - g * ctrl);
        assert!((sols[0].0 - exact).norm() < 1e-12 * exact.norm());
    }
}

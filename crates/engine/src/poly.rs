//! Real roots of real polynomials.
//!
//! Method: the real roots of `p` in `[lo, hi]` are isolated by the real roots of `p'`
//! (found recursively): between two consecutive critical points `p` is monotone, so it
//! has at most one root there, bracketed by a sign change and refined by Newton steps
//! safeguarded by bisection. A critical point where `|p|` is below the rounding-error
//! bound of its evaluation is a root of even multiplicity (or a numerically multiple
//! one) and is reported once. No complex arithmetic and no eigenvalues are involved, so
//! every root returned is real and inside the interval by construction.

use std::ops::{Add, Mul, Sub};

/// A real polynomial `c[0] + c[1] x + ... + c[n] x^n`, with `c[n] != 0` (or no
/// coefficients at all for the zero polynomial).
#[derive(Debug, Clone, PartialEq)]
pub struct Polynomial {
    coeffs: Vec<f64>,
}

impl Polynomial {
    /// The polynomial with coefficients `coeffs` in ascending powers; trailing (leading-power)
    /// exact zeros are dropped, so a degenerate leading coefficient lowers the degree.
    pub fn new(mut coeffs: Vec<f64>) -> Self {
        while coeffs.last() == Some(&0.0) {
            coeffs.pop();
        }
        Self { coeffs }
    }

    /// `lead * (x - r_1) (x - r_2) ... (x - r_k)`.
    pub fn from_roots(lead: f64, roots: &[f64]) -> Self {
        roots
            .iter()
            .fold(Self::new(vec![lead]), |p, &r| p * Self::new(vec![-r, 1.0]))
    }

    /// Coefficients in ascending powers (empty for the zero polynomial).
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// Degree; `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.coeffs.len().checked_sub(1)
    }

    /// Value at `x` (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// Value at `x` and a bound on its rounding error, `2 n eps sum |c_i| |x|^i`
    /// (the classical a-priori bound of Horner's rule, with a safety factor of 2).
    fn eval_with_error_bound(&self, x: f64) -> (f64, f64) {
        let abs_sum = self
            .coeffs
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * x.abs() + c.abs());
        let n = self.coeffs.len().max(1) as f64;
        (self.eval(x), 2.0 * n * f64::EPSILON * abs_sum)
    }

    /// The derivative `p'`.
    pub fn derivative(&self) -> Self {
        Self::new(
            self.coeffs
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, &c)| i as f64 * c)
                .collect(),
        )
    }

    /// Fujiwara's bound: every root satisfies `|x| <= 2 max_k |c_{n-k} / c_n|^{1/k}`
    /// (with `c_0 / (2 c_n)` for `k = n`); `None` for a constant (including zero) polynomial.
    /// Much tighter than Cauchy's `1 + max |c_i / c_n|` when the coefficients span many
    /// orders of magnitude.
    pub fn root_bound(&self) -> Option<f64> {
        let (&lead, rest) = self.coeffs.split_last()?;
        let n = rest.len();
        if n == 0 {
            return None;
        }
        let bound = rest
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let k = n - i;
                let ratio = (c / lead).abs() / if i == 0 { 2.0 } else { 1.0 };
                ratio.powf(1.0 / k as f64)
            })
            .fold(0.0, f64::max);
        Some(2.0 * bound)
    }

    /// All real roots, ascending (see [`Polynomial::real_roots_in`]).
    pub fn real_roots(&self) -> Vec<f64> {
        match self.root_bound() {
            Some(b) => self.real_roots_in(-b, b),
            None => Vec::new(),
        }
    }

    /// The real roots in the closed interval `[lo, hi]`, ascending, each multiple root once.
    ///
    /// Infinite ends are replaced by [`Polynomial::root_bound`]. A constant polynomial (the zero
    /// polynomial included, whose roots are not isolated) gives no roots, as does an empty
    /// or non-finite interval or a polynomial with non-finite coefficients.
    pub fn real_roots_in(&self, lo: f64, hi: f64) -> Vec<f64> {
        let Some(b) = self.root_bound() else {
            return Vec::new();
        };
        if !b.is_finite() || lo.is_nan() || hi.is_nan() {
            return Vec::new();
        }
        let (lo, hi) = (lo.max(-b), hi.min(b));
        if lo > hi {
            return Vec::new();
        }
        self.roots_recursive(lo, hi)
    }

    fn roots_recursive(&self, lo: f64, hi: f64) -> Vec<f64> {
        match self.degree() {
            None | Some(0) => return Vec::new(),
            Some(1) => {
                let x = -self.coeffs[0] / self.coeffs[1];
                return if (lo..=hi).contains(&x) {
                    vec![x]
                } else {
                    Vec::new()
                };
            }
            _ => {}
        }
        let mut breaks = vec![lo];
        breaks.extend(
            self.derivative()
                .roots_recursive(lo, hi)
                .into_iter()
                .filter(|&c| c > lo && c < hi),
        );
        breaks.push(hi);
        // Values at the break points, with "is zero to rounding" flags.
        let vals: Vec<(f64, bool)> = breaks
            .iter()
            .map(|&x| {
                let (v, err) = self.eval_with_error_bound(x);
                (v, v.abs() <= err)
            })
            .collect();
        let mut roots = Vec::new();
        for (i, (&x, &(_, zero))) in breaks.iter().zip(&vals).enumerate() {
            if zero {
                roots.push(x);
            }
            if let (Some(&b), Some(&(vb, zb))) = (breaks.get(i + 1), vals.get(i + 1)) {
                let va = vals[i].0;
                if !zero && !zb && (va < 0.0) != (vb < 0.0) {
                    roots.push(self.refine(x, b, va));
                }
            }
        }
        roots.dedup();
        roots
    }

    /// The root in `[a, b]` where `p` is monotone and changes sign (`p(a) = fa`):
    /// Newton steps, replaced by bisection whenever they leave the bracket.
    fn refine(&self, mut a: f64, mut b: f64, fa: f64) -> f64 {
        let dp = self.derivative();
        let neg_at_a = fa < 0.0;
        let mut x = 0.5 * (a + b);
        let mut width = b - a;
        for _ in 0..400 {
            let fx = self.eval(x);
            if fx == 0.0 {
                return x;
            }
            if (fx < 0.0) == neg_at_a {
                a = x;
            } else {
                b = x;
            }
            // Newton while it stays in the bracket and halves it at least every step;
            // bisection otherwise (Newton creeps from far away on high-degree polynomials).
            let newton = x - fx / dp.eval(x);
            let next = if newton > a && newton < b && b - a <= 0.5 * width {
                newton
            } else {
                0.5 * (a + b)
            };
            width = b - a;
            if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs() || b - a <= f64::EPSILON * x.abs() {
                return next;
            }
            x = next;
        }
        x
    }
}

impl Mul for Polynomial {
    type Output = Polynomial;

    fn mul(self, rhs: Polynomial) -> Polynomial {
        &self * &rhs
    }
}

impl Mul for &Polynomial {
    type Output = Polynomial;

    fn mul(self, rhs: &Polynomial) -> Polynomial {
        if self.coeffs.is_empty() || rhs.coeffs.is_empty() {
            return Polynomial::new(Vec::new());
        }
        let mut c = vec![0.0; self.coeffs.len() + rhs.coeffs.len() - 1];
        for (i, a) in self.coeffs.iter().enumerate() {
            for (j, b) in rhs.coeffs.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Polynomial::new(c)
    }
}

impl Polynomial {
    /// Coefficient-wise `op(self, rhs)` over the longer of the two.
    fn zip_with(&self, rhs: &Polynomial, op: impl Fn(f64, f64) -> f64) -> Polynomial {
        let n = self.coeffs.len().max(rhs.coeffs.len());
        let at = |p: &Polynomial, i: usize| p.coeffs.get(i).copied().unwrap_or(0.0);
        Polynomial::new((0..n).map(|i| op(at(self, i), at(rhs, i))).collect())
    }
}

impl Add for &Polynomial {
    type Output = Polynomial;

    fn add(self, rhs: &Polynomial) -> Polynomial {
        self.zip_with(rhs, |a, b| a + b)
    }
}

impl Sub for &Polynomial {
    type Output = Polynomial;

    fn sub(self, rhs: &Polynomial) -> Polynomial {
        self.zip_with(rhs, |a, b| a - b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_roots(found: &[f64], expected: &[f64], tol: f64) {
        assert_eq!(
            found.len(),
            expected.len(),
            "found {found:?}, expected {expected:?}"
        );
        for (f, e) in found.iter().zip(expected) {
            assert!(
                (f - e).abs() <= tol * (1.0 + e.abs()),
                "found {f}, expected {e}"
            );
        }
    }

    #[test]
    fn simple_roots_of_products() {
        let r = [-3.5, -1.0, 0.25, 2.0, 7.0];
        let p = Polynomial::from_roots(-2.0, &r);
        assert_eq!(p.degree(), Some(5));
        assert_roots(&p.real_roots(), &r, 1e-12);
        assert_roots(
            &p.real_roots_in(0.0, f64::INFINITY),
            &[0.25, 2.0, 7.0],
            1e-12,
        );
        assert_roots(&p.real_roots_in(-1.0, 2.0), &[-1.0, 0.25, 2.0], 1e-12);
        assert!(p.real_roots_in(3.0, 6.0).is_empty());
    }

    #[test]
    fn complex_pairs_are_not_roots() {
        // (x^2 + 1)(x^2 + 2x + 5)(x - 0.5): one real root.
        let p = &(&Polynomial::new(vec![1.0, 0.0, 1.0]) * &Polynomial::new(vec![5.0, 2.0, 1.0]))
            * &Polynomial::from_roots(1.0, &[0.5]);
        assert_roots(&p.real_roots(), &[0.5], 1e-13);
    }

    #[test]
    fn multiple_roots_reported_once() {
        let p = Polynomial::from_roots(1.0, &[1.0, 1.0, -2.0]);
        assert_roots(&p.real_roots(), &[-2.0, 1.0], 1e-7);
        let q = Polynomial::from_roots(3.0, &[0.5, 0.5, 0.5, 4.0]);
        assert_roots(&q.real_roots(), &[0.5, 4.0], 1e-5);
    }

    #[test]
    fn widely_scaled_roots() {
        let r = [1e-4, 1e-2, 1.0, 1e2];
        let p = Polynomial::from_roots(1.0, &r);
        for (f, e) in p.real_roots().iter().zip(&r) {
            assert!((f - e).abs() <= 1e-10 * e, "found {f}, expected {e}");
        }
    }

    #[test]
    fn degenerate_leading_coefficients_and_constants() {
        // 2 - x with explicit zero x^3 and x^2 terms.
        let p = Polynomial::new(vec![2.0, -1.0, 0.0, 0.0]);
        assert_eq!(p.degree(), Some(1));
        assert_roots(&p.real_roots(), &[2.0], 0.0);
        assert!(Polynomial::new(vec![0.0, 0.0]).real_roots().is_empty());
        assert!(Polynomial::new(vec![3.0]).real_roots().is_empty());
        assert!(Polynomial::new(vec![f64::NAN, 1.0]).real_roots().is_empty());
    }

    #[test]
    fn derivative_product_difference() {
        let p = Polynomial::new(vec![1.0, 2.0, 3.0]);
        assert_eq!(p.derivative().coeffs(), &[2.0, 6.0]);
        assert_eq!((&p * &p.derivative()).coeffs(), &[2.0, 10.0, 18.0, 18.0]);
        assert_eq!((&p - &p).degree(), None);
        assert_eq!(p.eval(2.0), 17.0);
    }

    #[test]
    fn coefficients_spanning_thirty_orders_of_magnitude() {
        // One sign change: exactly one positive root (Descartes), here near 18.4; the
        // Cauchy bound of this polynomial is 1.7e27, where plain Newton creeps.
        let p = Polynomial::new(vec![
            -1.0,
            0.054275949619227284,
            2.169367769493373e-4,
            4.149761657155851e-7,
            4.726183263770808e-10,
            3.4654041786777865e-13,
            1.6496100421847865e-16,
            4.923144151411637e-20,
            8.324988226181305e-24,
            6.0356164639814465e-28,
        ]);
        let roots = p.real_roots_in(0.0, f64::INFINITY);
        assert_eq!(roots.len(), 1, "{roots:?}");
        let r = roots[0];
        assert!(r > 1.0 && r < 20.0);
        let h = 1e-9 * r;
        assert!(p.eval(r - h) < 0.0 && p.eval(r + h) > 0.0);
        assert!(p.root_bound().unwrap() < 1e5);
    }
}

//! H-infinity tuning of the cubic coefficient beta of the NPPF controller (eq. 21-37).
//!
//! One-term harmonic balance (eq. 21-22), `y_i = A_i cos(Omega tau) + B_i sin(Omega tau)`,
//! of eq. (5)-(6) with `zeta = 0` gives eq. (23)-(26). Read with the corrections of
//! NOTES.md, each checked here against a direct balance of eq. (5)-(6):
//!
//! - the controller's cubic term `delta beta y2^3` acts on y2, so eq. (25)-(26) carry
//!   `(3/4) delta beta A2 (A2^2 + B2^2)` and `(3/4) delta beta B2 (A2^2 + B2^2)`, not
//!   `(A1^2 + B1^2)`;
//! - the first harmonic of `(A cos + B sin)^3` is `(3/4) A (A^2 + B^2)` on cos and
//!   `(3/4) B (A^2 + B^2)` on sin, which replaces `A21^3 + 3 A21 B21^2` in eq. (32), (34);
//! - the omega of eq. (28), (30), (32), (34) is Omega;
//! - the damping term: `2 alpha mu y2'` with `y2' = Omega (B2 cos - A2 sin)` puts
//!   `+2 alpha mu Omega B2` in the cos balance (eq. 25, 31, 32 agree) and
//!   `-2 alpha mu Omega A2` in the sin balance: eq. (26) and (33) have it, but printed
//!   eq. (34) has `+2 alpha mu A22 omega`, a sign error; here it is `-2 alpha mu Omega A22`.
//!
//! Expanding `A_i = A_i1 + delta A_i2` (and B alike), the zeroth order (eq. 27, 29, 31, 33)
//! and the first order (eq. 28, 30, 32, 34) are the same linear 4x4 system `L x = r` in
//! `x = (A1, B1, A2, B2)`, with `r = (1, 0, 0, 0)` at zeroth order (its solution is the
//! linear receptance, eq. 7) and, at first order,
//! `r = -(3/4) (A11 R1, B11 R1, beta A21 R2, beta B21 R2)`, `R_i = A_i1^2 + B_i1^2`,
//! which is affine in beta.

use nalgebra::{Matrix4, Vector4};

use super::lppf::{alpha_opt, fixed_points, Lppf, MU_OPT};
use crate::error::PpfError;

/// Eq. (37) as printed: `beta_opt = 2 g - 9/16 g^2`.
///
/// The paper calls it the series of the root of eq. (36). The root computed here
/// ([`beta_opt_exact`]) agrees on the leading term `2 g`, but its series has no `g^2`
/// term: it is `2 g - (9/256) g^3 + (9/8192) g^4 + O(g^5)`. Solving the two first-order
/// balances at the fixed points symbolically (sympy, for this project) gives the root in
/// closed form, `g (32 - g) (16 + g) / (4 (g^2 + 2 g + 64))`, which the numerical root
/// matches to rounding (tested). With the printed sign of
/// eq. (34) the root would be about `-28 g`, and with the printed cubic
/// `A21^3 + 3 A21 B21^2` about `1.14 g`: only the corrected balance gives `2 g`.
pub fn beta_opt_series(g: f64) -> f64 {
    2.0 * g - 9.0 / 16.0 * g * g
}

/// The gain below which [`beta_opt_exact`] is the asymptote `2 g` rather than the
/// computed root.
///
/// The root is the ratio `(a2 - a1) / (b1 - b2)` of differences of first-order
/// amplitude slopes at the two fixed points, each much larger than the difference: it
/// loses up to about `0.2 eps / g` (relative) to cancellation (measured against the
/// closed form: 3e-5 at `g = 1e-12`, NaN from `0 / 0` below `g ~ 2e-17`). The asymptote
/// `2 g` has the relative error `(9/512) g^2 + O(g^3)` (from the series of the closed
/// form, see [`beta_opt_series`]). The two errors are equal near
/// `g = (11 eps)^(1/3) ~ 1.4e-5`; switching at `1e-5` keeps the error of
/// [`beta_opt_exact`] within a few `1e-12` (relative) for every gain: at most `1.8e-12`
/// from the asymptote below the switch, about `0.2 eps / g <= 4.4e-12` above it.
pub const BETA_ASYMPTOTE_BELOW: f64 = 1e-5;

/// The first-order expansion in delta of the one-term harmonic balance at one frequency:
/// the solution of eq. (27)-(34) as corrected in the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrder {
    /// `(A11, B11, A21, B21)`: the linear response (eq. 27, 29, 31, 33).
    pub zeroth: [f64; 4],
    /// The beta-free part of `(A12, B12, A22, B22)` (the primary's cubic term).
    pub primary: [f64; 4],
    /// The part of `(A12, B12, A22, B22)` per unit beta (the controller's cubic term).
    pub controller: [f64; 4],
}

impl FirstOrder {
    /// Eq. (27)-(34) solved at frequency `omega` for the linear closed loop `l`.
    pub fn new(l: &Lppf, omega: f64) -> Result<Self, PpfError> {
        let (w2, c) = (omega * omega, 2.0 * l.alpha * l.mu * omega);
        let m2 = l.mu * l.mu;
        #[rustfmt::skip]
        let lhs = Matrix4::new(
            1.0 - w2, 0.0,      -l.g,     0.0,      // cos balance of (5): (27), (28)
            0.0,      1.0 - w2, 0.0,      -l.g,     // sin balance of (5): (29), (30)
            -1.0,     0.0,      m2 - w2,  c,        // cos balance of (6): (31), (32)
            0.0,      -1.0,     -c,       m2 - w2,  // sin balance of (6): (33), (34)
        );
        let lu = lhs.lu();
        let solve = |r: Vector4<f64>| {
            lu.solve(&r).ok_or_else(|| PpfError::NoConvergence {
                step: "first-order harmonic balance".into(),
                reason: format!("singular balance at Omega = {omega}"),
            })
        };
        let x0 = solve(Vector4::new(1.0, 0.0, 0.0, 0.0))?;
        let r1 = x0[0] * x0[0] + x0[1] * x0[1];
        let r2 = x0[2] * x0[2] + x0[3] * x0[3];
        let xp = solve(Vector4::new(
            -0.75 * x0[0] * r1,
            -0.75 * x0[1] * r1,
            0.0,
            0.0,
        ))?;
        let xc = solve(Vector4::new(
            0.0,
            0.0,
            -0.75 * x0[2] * r2,
            -0.75 * x0[3] * r2,
        ))?;
        Ok(Self {
            zeroth: x0.into(),
            primary: xp.into(),
            controller: xc.into(),
        })
    }

    /// `(A12, B12, A22, B22)` for a given beta.
    pub fn first(&self, beta: f64) -> [f64; 4] {
        std::array::from_fn(|i| self.primary[i] + beta * self.controller[i])
    }

    /// The delta-coefficient of `|Q|^2` in eq. (35), `2 (A11 A12 + B11 B12)`, as
    /// `(beta-free part, part per unit beta)`.
    pub fn amplitude_slope(&self) -> (f64, f64) {
        let z = &self.zeroth;
        let dot = |x: &[f64; 4]| 2.0 * (z[0] * x[0] + z[1] * x[1]);
        (dot(&self.primary), dot(&self.controller))
    }
}

/// The root of the equal-peak condition (36) at first order in delta, computed from
/// eq. (27)-(35): with `mu = 1`, `alpha = alpha_opt` (eq. 11, 14) and the undamped
/// primary, `|Q0|` is the same (`sqrt(2/g)`) at both fixed points `Omega_f1, Omega_f2`
/// (eq. 9-10), so `|Q(Omega_f1)| = |Q(Omega_f2)|` to first order in delta reads
/// `A11 A12 + B11 B12` equal at both, which is linear in beta and solved in closed form.
///
/// Reading of eq. (35)-(36): the delta^2 term of eq. (35) is dropped (it would make the
/// root depend on delta, whereas eq. 37 depends on g only): this is the condition as
/// `delta -> 0`. Defined for `0 < g < 2`, where the fixed points are real (a stable
/// design needs `g < 1`, eq. 20, but the root is reported up to `g = 1` like eq. 37).
///
/// Small gains: below [`BETA_ASYMPTOTE_BELOW`] the leading-order asymptote `2 g` is
/// returned instead of the computed root (see there).
pub fn beta_opt_exact(g: f64) -> Result<f64, PpfError> {
    let g = PpfError::check("g", g, "in (0, 2), where the fixed points exist", |g| {
        g > 0.0 && g < 2.0
    })?;
    if g < BETA_ASYMPTOTE_BELOW {
        return Ok(2.0 * g);
    }
    let l = Lppf {
        mu: MU_OPT,
        alpha: alpha_opt(g),
        g,
    };
    let (f1, f2) = fixed_points(MU_OPT, g);
    let (a1, b1) = FirstOrder::new(&l, f1)?.amplitude_slope();
    let (a2, b2) = FirstOrder::new(&l, f2)?.amplitude_slope();
    let beta = (a2 - a1) / (b1 - b2);
    PpfError::check("beta_opt_exact", beta, "finite", |_| true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// The one-term harmonic balance (23)-(26), corrected, solved by Newton's method from
    /// the linear response: independent of the first-order expansion.
    fn one_term_hb(l: &Lppf, beta: f64, delta: f64, omega: f64) -> [f64; 4] {
        let (w2, c, m2, g) = (
            omega * omega,
            2.0 * l.alpha * l.mu * omega,
            l.mu * l.mu,
            l.g,
        );
        let mut x = FirstOrder::new(l, omega).unwrap().zeroth;
        for _ in 0..50 {
            let [a1, b1, a2, b2] = x;
            let (r1, r2) = (a1 * a1 + b1 * b1, a2 * a2 + b2 * b2);
            let k = 0.75 * delta;
            let res = Vector4::new(
                -a1 * w2 + a1 - g * a2 + k * a1 * r1 - 1.0,
                -b1 * w2 + b1 - g * b2 + k * b1 * r1,
                -a2 * w2 + c * b2 - a1 + m2 * a2 + k * beta * a2 * r2,
                -b2 * w2 - c * a2 - b1 + m2 * b2 + k * beta * b2 * r2,
            );
            let kb = k * beta;
            #[rustfmt::skip]
            let jac = Matrix4::new(
                1.0 - w2 + k * (r1 + 2.0 * a1 * a1), 2.0 * k * a1 * b1, -g, 0.0,
                2.0 * k * a1 * b1, 1.0 - w2 + k * (r1 + 2.0 * b1 * b1), 0.0, -g,
                -1.0, 0.0, m2 - w2 + kb * (r2 + 2.0 * a2 * a2), c + 2.0 * kb * a2 * b2,
                0.0, -1.0, -c + 2.0 * kb * a2 * b2, m2 - w2 + kb * (r2 + 2.0 * b2 * b2),
            );
            let dx = jac.lu().solve(&res).unwrap();
            for i in 0..4 {
                x[i] -= dx[i];
            }
            if dx.norm() < 1e-15 {
                break;
            }
        }
        x
    }

    #[test]
    fn zeroth_order_is_the_linear_receptance() {
        let l = Lppf {
            mu: 1.1,
            alpha: 0.2,
            g: 0.3,
        };
        for &omega in &[0.2, 0.9, 1.3] {
            let z = FirstOrder::new(&l, omega).unwrap().zeroth;
            // y1 = Re(Y e^{j Omega tau}) = A cos + B sin with Y = A - j B.
            let y = l.receptance(omega);
            assert!((z[0] - y.re).abs() < 1e-12 && (z[1] + y.im).abs() < 1e-12);
        }
    }

    #[test]
    fn first_order_matches_the_derivative_of_the_exact_balance() {
        let l = Lppf {
            mu: 1.0,
            alpha: alpha_opt(0.2),
            g: 0.2,
        };
        let (f1, f2) = fixed_points(1.0, 0.2);
        for &omega in &[f1, f2, 0.5, 1.4] {
            for &beta in &[0.0, 0.4, 2.0] {
                let fo = FirstOrder::new(&l, omega).unwrap().first(beta);
                let h = 1e-6;
                let (xp, xm) = (
                    one_term_hb(&l, beta, h, omega),
                    one_term_hb(&l, beta, -h, omega),
                );
                for i in 0..4 {
                    let fd = (xp[i] - xm[i]) / (2.0 * h);
                    assert!(
                        (fd - fo[i]).abs() <= 1e-5 * (1.0 + fd.abs()),
                        "{i}: {fd} vs {}",
                        fo[i]
                    );
                }
            }
        }
    }

    #[test]
    fn first_order_matches_the_complex_closed_form() {
        // With Y = A - j B: (1 - W^2) Y1 - g Y2 = 1 - delta (3/4)|Y1|^2 Y1 and
        // C Y2 - Y1 = -delta beta (3/4)|Y2|^2 Y2, C = mu^2 - W^2 + 2 j alpha mu W, so
        // Y12 = -(C S1 + g S2) / ((1 - W^2) C - g).
        let l = Lppf {
            mu: 0.9,
            alpha: 0.3,
            g: 0.4,
        };
        let beta = 0.7;
        for &omega in &[0.4, 0.95, 1.2] {
            let fo = FirstOrder::new(&l, omega).unwrap();
            let y1 = l.receptance(omega);
            let c = Complex64::new(l.mu * l.mu - omega * omega, 2.0 * l.alpha * l.mu * omega);
            let y2 = y1 / c;
            let s1 = 0.75 * y1.norm_sqr() * y1;
            let s2 = 0.75 * beta * y2.norm_sqr() * y2;
            let e = (1.0 - omega * omega) * c - l.g;
            let y12 = -(c * s1 + l.g * s2) / e;
            let y22 = (y12 - s2) / c;
            let x = fo.first(beta);
            for (got, want) in [
                (x[0], y12.re),
                (x[1], -y12.im),
                (x[2], y22.re),
                (x[3], -y22.im),
            ] {
                assert!(
                    (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                    "{got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn exact_root_equalises_the_first_order_amplitudes() {
        for &g in &[0.01, 0.05, 0.2, 0.5, 0.9] {
            let beta = beta_opt_exact(g).unwrap();
            let l = Lppf {
                mu: 1.0,
                alpha: alpha_opt(g),
                g,
            };
            let (f1, f2) = fixed_points(1.0, g);
            // |Q|^2 from eq. (35) without the delta^2 term, at a small delta.
            let q2 = |omega: f64| {
                let fo = FirstOrder::new(&l, omega).unwrap();
                let z = fo.zeroth;
                let (a, b) = fo.amplitude_slope();
                z[0] * z[0] + z[1] * z[1] + 1e-3 * (a + beta * b)
            };
            assert!((q2(f1) - q2(f2)).abs() <= 1e-10 * q2(f1), "g {g}");
            // The exact one-term balance is equal-peaked to O(delta^2) with this beta
            // (the gap shrinks 4-fold when delta halves), to O(delta) with another.
            let gap = |beta: f64, d: f64| {
                let amp = |omega: f64| {
                    let x = one_term_hb(&l, beta, d, omega);
                    x[0].hypot(x[1])
                };
                (amp(f1) - amp(f2)).abs()
            };
            let d = 1e-4 * g;
            let order = |beta: f64| (gap(beta, d) / gap(beta, d / 2.0)).log2();
            println!("g {g}: orders {} {}", order(beta), order(0.5 * beta));
            assert!(
                (order(beta) - 2.0).abs() < 0.1,
                "g {g}: order {}",
                order(beta)
            );
            assert!((order(0.5 * beta) - 1.0).abs() < 0.1, "g {g}");
        }
    }

    #[test]
    fn exact_root_is_2g_at_small_g() {
        for &g in &[1e-3, 1e-4, 1e-5] {
            let ratio = beta_opt_exact(g).unwrap() / g;
            assert!((ratio - 2.0).abs() < 10.0 * g, "g {g}: beta/g = {ratio}");
        }
    }

    /// The closed form of the root (derived symbolically, see [`beta_opt_series`]).
    fn closed_form(g: f64) -> f64 {
        g * (32.0 - g) * (16.0 + g) / (4.0 * (g * g + 2.0 * g + 64.0))
    }

    #[test]
    fn exact_root_matches_the_closed_form_at_every_gain() {
        for k in 0..=120 {
            let g = 1.9 * 10f64.powf(-0.25 * k as f64);
            let beta = beta_opt_exact(g).unwrap();
            let want = closed_form(g);
            assert!(
                (beta / want - 1.0).abs() <= 3e-12,
                "g {g:e}: {beta:e} vs {want:e}"
            );
        }
        // Both sides of the switch to the asymptote: beta / g continuous to 4e-12.
        let (lo, hi) = (BETA_ASYMPTOTE_BELOW * (1.0 - 1e-9), BETA_ASYMPTOTE_BELOW);
        let (below, above) = (
            beta_opt_exact(lo).unwrap() / lo,
            beta_opt_exact(hi).unwrap() / hi,
        );
        assert!((above / below - 1.0).abs() <= 4e-12, "{below} vs {above}");
    }

    #[test]
    fn exact_root_is_2g_at_tiny_gains() {
        for g in [1e-12, 1e-20, 1e-300] {
            let ratio = beta_opt_exact(g).unwrap() / g;
            assert!((ratio - 2.0).abs() <= 1e-9, "g {g}: beta/g = {ratio}");
        }
    }

    #[test]
    fn exact_root_has_no_g_squared_term() {
        // Eq. (37) claims beta = 2 g - 9/16 g^2 + O(g^3) for the root of (36). The root of
        // the corrected first-order condition has (beta - 2 g) / g^2 -> 0 linearly in g:
        // no g^2 term at all, so -9/16 is not reproduced.
        let c2 = |g: f64| (beta_opt_exact(g).unwrap() - 2.0 * g) / (g * g);
        for &g in &[1e-2, 1e-3] {
            assert!(c2(g).abs() < 0.1 * g, "g {g}: {}", c2(g));
            assert!((c2(g) / c2(g / 10.0) - 10.0).abs() < 0.1);
        }
    }
}

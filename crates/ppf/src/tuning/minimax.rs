//! Exact minimax (H-infinity) tuning of the linear PPF controller: the `(mu, alpha)`
//! that minimise `max_Omega |y1(Omega)|` (eq. 8) for a given gain `0 < g < 1`, which the
//! paper leaves out (it uses the approximate fixed-point method, eq. 11-14).
//!
//! Scaled variables. With `s = sqrt(g)`, the loop is described by
//! `v = (Omega^2 - 1) / s`, `d = (1 - mu^2) / s` and `c = (2 alpha mu / s)^2`, in which
//! `|y1|^2 = N(v) / (s^2 D(v))` with
//! `N = v^2 + (2 d + s c) v + d^2 + c` and `D = (v^2 + d v - 1)^2 + c v^2 (1 + s v)`
//! (eq. 8 rewritten exactly, no approximation). Near the optimum `v`, `d`, `c` are of
//! order one for every gain (`c -> 3/2`, `d -> 0` as `g -> 0`), so the peak values and
//! their gradients keep full relative precision however small g is. In `Omega`, `mu`,
//! `alpha` they do not: `1 - Omega^2` is of order `sqrt(g)`, so evaluating eq. (7) at a
//! rounded Omega loses a factor `1/sqrt(g)` in the peak values and `1/g` in the angle
//! between the gradients, which made the equality test below unreachable for
//! `g < 1e-12`. The search runs in `(d, c)`; the result is reported as `(mu, alpha)` and
//! checked there.
//!
//! Method.
//! 1. The maximum over Omega is exact: [`peaks`] finds every local maximum from the real
//!    roots of a quintic in `v` (no frequency grid).
//! 2. Each peak value `P_i(d, c)` is smooth while the peak persists, and by the envelope
//!    theorem its gradient is the partial derivative of `ln |y1|` at the fixed peak
//!    frequency, computed analytically from `N` and `D` above.
//! 3. At the minimax with two active peaks, they are equal and their gradients are
//!    anti-parallel (0 lies in the convex hull of the active gradients; this does not
//!    depend on the parametrisation, `(mu, alpha)` or `(d, c)`):
//!    `G = [P2 - P1, det(grad P1, grad P2)] = 0` (both normalised: relative difference,
//!    sine of the angle). With three active peaks (for large g
//!    the static response `|y1(0)| = mu^2 / (mu^2 - g)` can join the two resonant peaks)
//!    the conditions are `P2 - P1 = P3 - P1 = 0`. Either system is solved by Newton's
//!    method (finite-difference Jacobian of the exact `G`), peaks being tracked by their
//!    frequency.
//! 4. Newton starts from the fixed-point design `(1, alpha_opt)` with its two highest
//!    peaks. If the result fails the optimality check, a derivative-free Nelder-Mead
//!    search on the maximum peak (with restarts) locates the optimum, and Newton is
//!    rerun from there with each candidate active set (pairs and the triple among the
//!    peaks near the maximum).
//! 5. A result is returned only if it passes the check on the reported `(mu, alpha)`:
//!    the active peaks are equal to [`EQUAL_PEAKS`] (relative), no other peak exceeds
//!    them, and 0 is in the convex hull of the active gradients (the first-order
//!    condition of a minimax, which for these peaks is also what a random perturbation
//!    test probes). The tolerance is reachable for every gain: rounding `mu` to a double
//!    moves `d` by at most `eps / s`, but `1 - mu` is below `eps` (so `mu` rounds to 1
//!    and `d` to 0, its optimum being `O(g^(3/2))`) whenever `eps / s` is large; the
//!    peaks then differ by less than `1e-12` relative.
//! 6. The fixed-point design is within `0.0124 g^(3/2)` (relative) of the minimax, below
//!    rounding for g below about `7e-10`: if the fixed-point design also passes the check and its
//!    computed maximum is not larger, it is returned, so the reported minimax peak never
//!    exceeds [`fixed_point_peak`].
//!
//! Findings: for `g >= 1/2` the fixed-point design's static response `1 / (1 - g)`
//! reaches its fixed-point value `sqrt(2/g)`, so its true maximum is at low frequency
//! (at `Omega = 0` for g near 1); the minimax then moves `mu` above 1 (about 1.26 at
//! g = 0.9). For every gain tried, from 1e-300 to 0.999999, two resonant peaks were
//! active. For small g an independent 80-digit solution of the conditions of step 3
//! gives `mu = 1 - (9/256) g^2`, `alpha = alpha_opt (1 - (5/64) g)` and the peak
//! `sqrt(2/g) (1 + (9/64) g)`, each to the next order in g, and the fixed-point design's
//! maximum `0.0124 g^(3/2)` (relative) above the minimax.

use nppf_engine::poly::Polynomial;

use super::lppf::{alpha_opt, Lppf, MU_OPT};
use crate::error::PpfError;

/// The relative tolerance to which the active peaks of a [`Minimax`] are equal.
pub const EQUAL_PEAKS: f64 = 1e-10;

/// A local maximum of `|y1(Omega)|` over `Omega >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Frequency Omega of the maximum (0 for the static response).
    pub omega: f64,
    /// `|y1|` there.
    pub value: f64,
}

/// The closed loop in the scaled variables of the module docs: `s = sqrt(g)`,
/// `d = (1 - mu^2) / s`, `c = (2 alpha mu / s)^2`, and `gamma = g / s^2` (1 to rounding;
/// for `g <= 0`, where there is nothing to scale, `s = 1` and `gamma = g`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scaled {
    s: f64,
    gamma: f64,
    d: f64,
    c: f64,
}

/// A peak in the scaled frequency `v = (Omega^2 - 1) / s`; `v = -1 / s` is `Omega = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ScaledPeak {
    v: f64,
    value: f64,
    is_static: bool,
}

impl Scaled {
    fn of(l: &Lppf) -> Self {
        let s = if l.g > 0.0 && l.g.is_finite() {
            l.g.sqrt()
        } else {
            1.0
        };
        Self {
            s,
            gamma: l.g / (s * s),
            d: (1.0 - l.mu) * (1.0 + l.mu) / s,
            c: (2.0 * l.alpha * l.mu / s).powi(2),
        }
    }

    fn with(&self, x: [f64; 2]) -> Self {
        Self {
            d: x[0],
            c: x[1],
            ..*self
        }
    }

    fn params(&self) -> [f64; 2] {
        [self.d, self.c]
    }

    /// Back to `(mu, alpha)` for gain `g`; `None` where `mu^2 = 1 - s d <= 0` or `c <= 0`.
    fn lppf(&self, g: f64) -> Option<Lppf> {
        let m2 = 1.0 - self.s * self.d;
        (m2 > 0.0 && self.c > 0.0 && m2.is_finite() && self.c.is_finite()).then(|| {
            let mu = m2.sqrt();
            Lppf {
                mu,
                alpha: self.s * self.c.sqrt() / (2.0 * mu),
                g,
            }
        })
    }

    fn numerator(&self) -> Polynomial {
        let (s, d, c) = (self.s, self.d, self.c);
        Polynomial::new(vec![d * d + c, 2.0 * d + s * c, 1.0])
    }

    fn denominator(&self) -> Polynomial {
        let (s, d, c) = (self.s, self.d, self.c);
        let r = Polynomial::new(vec![-self.gamma, d, 1.0]);
        &(&r * &r) + &Polynomial::new(vec![0.0, 0.0, c, s * c])
    }

    /// `|y1(0)| = mu^2 / (mu^2 - g)` with `mu^2 = 1 - s d`.
    fn static_value(&self) -> f64 {
        let m2 = 1.0 - self.s * self.d;
        (m2 / (m2 - self.gamma * self.s * self.s)).abs()
    }

    /// `|y1|` at a resonant peak `v`.
    fn value(&self, v: f64) -> f64 {
        (self.numerator().eval(v) / self.denominator().eval(v)).sqrt() / self.s
    }

    /// The gradient of `ln |y1|` in `(d, c)` at a peak's fixed frequency.
    fn gradient(&self, p: &ScaledPeak) -> [f64; 2] {
        let (s, d, v) = (self.s, self.d, p.v);
        if p.is_static {
            // ln |y1(0)| = ln m - ln (m - G), m = 1 - s d, G = gamma s^2.
            let m = 1.0 - s * d;
            let big_g = self.gamma * s * s;
            return [-s / m + s / (m - big_g), 0.0];
        }
        let (n, den) = (self.numerator().eval(v), self.denominator().eval(v));
        let r = v * v + d * v - self.gamma;
        let (n_d, n_c) = (2.0 * (v + d), 1.0 + s * v);
        let (den_d, den_c) = (2.0 * r * v, v * v * (1.0 + s * v));
        [0.5 * (n_d / n - den_d / den), 0.5 * (n_c / n - den_c / den)]
    }

    /// Every local maximum of `|y1|` over `Omega >= 0`, ascending (see [`peaks`]).
    fn peaks(&self) -> Vec<ScaledPeak> {
        let (n, den) = (self.numerator(), self.denominator());
        let q = &(&n.derivative() * &den) - &(&n * &den.derivative());
        let dq = q.derivative();
        let lowest = -1.0 / self.s;
        // The sign of q at v = -1/s (Omega = 0) as that of s^5 q(-1/s), a polynomial in
        // s that cannot overflow.
        let degree = q.coeffs().len().saturating_sub(1);
        let at_rest = Polynomial::new(
            (0..=degree)
                .map(|j| {
                    let k = degree - j;
                    q.coeffs()[k] * if k % 2 == 0 { 1.0 } else { -1.0 }
                })
                .collect(),
        )
        .eval(self.s);
        let mut out = Vec::new();
        if at_rest < 0.0 {
            out.push(ScaledPeak {
                v: lowest,
                value: self.static_value(),
                is_static: true,
            });
        }
        let mut roots = q.real_roots_in(lowest, f64::INFINITY);
        roots.retain(|&v| v > lowest && dq.eval(v) < 0.0);
        roots.dedup();
        out.extend(roots.into_iter().map(|v| ScaledPeak {
            v,
            value: self.value(v),
            is_static: false,
        }));
        out
    }

    fn omega(&self, p: &ScaledPeak) -> f64 {
        if p.is_static {
            0.0
        } else {
            (1.0 + self.s * p.v).max(0.0).sqrt()
        }
    }

    fn peak(&self, p: &ScaledPeak) -> Peak {
        Peak {
            omega: self.omega(p),
            value: p.value,
        }
    }
}

/// Every local maximum of `|y1(Omega)|` (eq. 8) over `Omega >= 0`, ascending in Omega,
/// found exactly: in the scaled variables of the module docs, the interior maxima are the
/// roots `v > -1/s` of the quintic `N' D - N D'` where it falls through zero;
/// `Omega = 0` (`v = -1/s`) is one when that quintic is negative there. The values are
/// `sqrt(N / D) / s`, accurate to rounding for every gain.
pub fn peaks(l: &Lppf) -> Vec<Peak> {
    let x = Scaled::of(l);
    x.peaks().iter().map(|p| x.peak(p)).collect()
}

/// `max_Omega |y1(Omega)|` over `Omega >= 0` (eq. 8), exactly: the largest of [`peaks`]
/// (the static value `|y1(0)|` when no peak exceeds it).
pub fn max_response(l: &Lppf) -> Peak {
    let static_response = Peak {
        omega: 0.0,
        value: Scaled::of(l).static_value(),
    };
    peaks(l).into_iter().fold(
        static_response,
        |a, b| if b.value > a.value { b } else { a },
    )
}

/// The true maximum of `|y1|` (eq. 8) for the fixed-point design `mu = mu_opt`,
/// `alpha = alpha_opt` (eq. 11, 14), which eq. (15) approximates by `sqrt(2 / g)`.
pub fn fixed_point_peak(g: f64) -> Peak {
    max_response(&Lppf {
        mu: MU_OPT,
        alpha: alpha_opt(g),
        g,
    })
}

/// The exact minimax tuning of the linear controller for one gain.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimax {
    /// Optimal filter ratio mu.
    pub mu: f64,
    /// Optimal filter damping alpha.
    pub alpha: f64,
    /// The minimal maximum of `|y1|`.
    pub peak: f64,
    /// The active (equal to [`EQUAL_PEAKS`]) peaks, ascending in frequency: two resonant
    /// peaks, or for large g possibly three with the static response (Omega = 0) among
    /// them.
    pub active: Vec<Peak>,
}

impl Scaled {
    /// Damped (`c > 0`) and stable: for `alpha > 0` the Routh-Hurwitz conditions (17)-(19)
    /// reduce to `0 < g < mu^2` (eq. 20, NOTES.md), here `1 - s d - g > 0`. Checked in
    /// that form because eq. (19) evaluated as printed, `A1^2 (A2 - 1 - A0)`, cancels to
    /// zero in double precision once `g` is below the rounding of `A0 = mu^2 - g`.
    fn is_stable(&self) -> bool {
        self.c > 0.0 && self.s > 0.0 && self.gamma > 0.0 && {
            let m2 = 1.0 - self.s * self.d;
            m2 - self.gamma * self.s * self.s > 0.0
        }
    }
}

/// The scaled loop at `x = (d, c)`, if it is stable (eq. 20) and damped.
fn closed_loop(base: &Scaled, g: f64, x: [f64; 2]) -> Option<Scaled> {
    let scaled = base.with(x);
    scaled.lppf(g)?;
    scaled.is_stable().then_some(scaled)
}

/// The peaks of `x` nearest in scaled frequency v to `reference`, one each and distinct.
fn tracked(x: &Scaled, reference: &[f64]) -> Option<Vec<ScaledPeak>> {
    let all = x.peaks();
    let mut chosen: Vec<usize> = Vec::new();
    for &r in reference {
        let (i, _) = all
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1.v - r).abs().total_cmp(&(b.1.v - r).abs()))?;
        if chosen.contains(&i) {
            return None;
        }
        chosen.push(i);
    }
    Some(chosen.into_iter().map(|i| all[i]).collect())
}

/// The optimality conditions for the tracked active peaks: `[P2 - P1, sin(angle between
/// grad P1 and grad P2)]` for two, `[P2 - P1, P3 - P1]` for three, relative to `P1`.
fn residual(
    base: &Scaled,
    g: f64,
    x: [f64; 2],
    reference: &[f64],
) -> Option<([f64; 2], Vec<ScaledPeak>)> {
    let scaled = closed_loop(base, g, x)?;
    let pk = tracked(&scaled, reference)?;
    let p1 = pk[0].value;
    let r = if pk.len() == 2 {
        let (a, b) = (scaled.gradient(&pk[0]), scaled.gradient(&pk[1]));
        let det = a[0] * b[1] - a[1] * b[0];
        [
            (pk[1].value - p1) / p1,
            det / (a[0].hypot(a[1]) * b[0].hypot(b[1])),
        ]
    } else {
        [(pk[1].value - p1) / p1, (pk[2].value - p1) / p1]
    };
    Some((r, pk))
}

/// Newton's method on [`residual`] in `x = (d, c)` with a central-difference Jacobian and
/// step halving, from `x` with active peaks near the scaled frequencies `reference`.
fn newton(base: &Scaled, g: f64, mut x: [f64; 2], reference: &[f64]) -> Option<[f64; 2]> {
    let mut reference = reference.to_vec();
    let norm = |r: [f64; 2]| r[0].hypot(r[1]);
    for _ in 0..60 {
        let (r, pk) = residual(base, g, x, &reference)?;
        reference = pk.iter().map(|q| q.v).collect();
        if norm(r) < 1e-15 {
            return Some(x);
        }
        let mut jac = [[0.0; 2]; 2];
        for j in 0..2 {
            // d is of order one (a shift of the fixed points by O(1) in v), c > 0.
            let h = 1e-7 * if j == 0 { x[0].abs().max(1.0) } else { x[1] };
            let (mut plus, mut minus) = (x, x);
            plus[j] += h;
            minus[j] -= h;
            let (rp, _) = residual(base, g, plus, &reference)?;
            let (rm, _) = residual(base, g, minus, &reference)?;
            for i in 0..2 {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let step = [
            -(jac[1][1] * r[0] - jac[0][1] * r[1]) / det,
            -(-jac[1][0] * r[0] + jac[0][0] * r[1]) / det,
        ];
        let mut t = 1.0;
        loop {
            let trial = [x[0] + t * step[0], x[1] + t * step[1]];
            if let Some((rt, _)) = residual(base, g, trial, &reference) {
                if norm(rt) < norm(r) || t < 1e-3 {
                    x = trial;
                    break;
                }
            }
            t *= 0.5;
            if t < 1e-6 {
                return None;
            }
        }
        if step[0].hypot(step[1]) * t < 1e-15 * x[0].hypot(x[1]) {
            return Some(x);
        }
    }
    None
}

/// The active peaks of `l` if it satisfies the first-order minimax condition: the peaks
/// within [`EQUAL_PEAKS`] (relative) of the maximum are the active set, and 0 must lie in
/// the convex hull of their gradients.
fn check_optimal(l: &Lppf) -> Option<Vec<Peak>> {
    let x = Scaled::of(l);
    if !(l.alpha > 0.0 && l.mu > 0.0 && x.is_stable()) {
        return None;
    }
    let mut active = x.peaks();
    let rest = x.static_value();
    let top = active.iter().map(|q| q.value).fold(rest, f64::max);
    if rest >= top * (1.0 - EQUAL_PEAKS) && !active.first()?.is_static {
        active.insert(
            0,
            ScaledPeak {
                v: -1.0 / x.s,
                value: rest,
                is_static: true,
            },
        );
    }
    active.retain(|q| q.value >= top * (1.0 - EQUAL_PEAKS));
    let grads: Vec<[f64; 2]> = active.iter().map(|q| x.gradient(q)).collect();
    let unit = |a: [f64; 2]| {
        let n = a[0].hypot(a[1]);
        [a[0] / n, a[1] / n]
    };
    let ok = match grads.as_slice() {
        [a] => a[0].hypot(a[1]) <= 1e-8,
        [a, b] => {
            let (a, b) = (unit(*a), unit(*b));
            a[0] * b[0] + a[1] * b[1] < 0.0 && (a[0] * b[1] - a[1] * b[0]).abs() <= 1e-7
        }
        [a, b, c] => {
            // lambda_a a + lambda_b b + lambda_c c = 0 with the lambdas summing to 1:
            // lambda_i proportional to the cross products of the other two (Cramer).
            let cross = |u: &[f64; 2], v: &[f64; 2]| u[0] * v[1] - u[1] * v[0];
            let l = [cross(b, c), cross(c, a), cross(a, b)];
            let s: f64 = l.iter().sum();
            s != 0.0 && l.iter().all(|&li| li / s >= -1e-9)
        }
        _ => false,
    };
    ok.then(|| active.iter().map(|q| x.peak(q)).collect())
}

/// A minimal Nelder-Mead search on `f` in the plane from `x0` with initial steps `step`.
fn nelder_mead(f: &impl Fn([f64; 2]) -> f64, x0: [f64; 2], step: [f64; 2]) -> [f64; 2] {
    let mut s: Vec<([f64; 2], f64)> = [x0, [x0[0] + step[0], x0[1]], [x0[0], x0[1] + step[1]]]
        .into_iter()
        .map(|x| (x, f(x)))
        .collect();
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for _ in 0..2000 {
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
        let size = (s[1].0[0] - s[0].0[0])
            .abs()
            .max((s[2].0[0] - s[0].0[0]).abs())
            + (s[1].0[1] - s[0].0[1])
                .abs()
                .max((s[2].0[1] - s[0].0[1]).abs());
        if size < 1e-13 {
            break;
        }
        let centroid = lerp(s[0].0, s[1].0, 0.5);
        let worst = s[2];
        let reflected = lerp(centroid, worst.0, -1.0);
        let fr = f(reflected);
        if fr < s[0].1 {
            let expanded = lerp(centroid, worst.0, -2.0);
            let fe = f(expanded);
            s[2] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < s[1].1 {
            s[2] = (reflected, fr);
        } else {
            let contracted = lerp(centroid, worst.0, 0.5);
            let fc = f(contracted);
            if fc < worst.1 {
                s[2] = (contracted, fc);
            } else {
                let best = s[0].0;
                for v in s.iter_mut().skip(1) {
                    v.0 = lerp(best, v.0, 0.5);
                    v.1 = f(v.0);
                }
            }
        }
    }
    s.sort_by(|a, b| a.1.total_cmp(&b.1));
    s[0].0
}

/// The exact minimax tuning `(mu, alpha)` of the linear controller for gain `g` (method
/// in the module docs); `g` must be in `(0, 1)`.
pub fn minimax(g: f64) -> Result<Minimax, PpfError> {
    let g = super::lppf::check_gain(g)?;
    let fixed_point = Lppf {
        mu: MU_OPT,
        alpha: alpha_opt(g),
        g,
    };
    let base = Scaled::of(&fixed_point);
    let result = |l: Lppf| {
        check_optimal(&l).map(|active| Minimax {
            mu: l.mu,
            alpha: l.alpha,
            peak: active.iter().map(|q| q.value).fold(0.0, f64::max),
            active,
        })
    };
    // Step 6: never report more than the fixed-point design, where it is optimal too.
    let at_most_fixed_point = |m: Minimax| match result(fixed_point) {
        Some(f) if f.peak <= m.peak => f,
        _ => m,
    };
    let done = |x: [f64; 2]| base.with(x).lppf(g).and_then(result);
    // Newton from the fixed-point design with its two highest peaks.
    let x0 = base.params();
    let mut start = base.peaks();
    start.sort_by(|a, b| b.value.total_cmp(&a.value));
    let mut reference: Vec<f64> = start.iter().take(2).map(|q| q.v).collect();
    if reference.len() < 2 {
        // Omega^2 = 1 -/+ sqrt(g / 2) (eq. 9-10 with mu = 1), that is v = -/+ 1 / sqrt 2.
        let v = std::f64::consts::FRAC_1_SQRT_2;
        reference = vec![-v, v];
    }
    reference.sort_by(f64::total_cmp);
    if let Some(m) = newton(&base, g, x0, &reference).and_then(done) {
        return Ok(at_most_fixed_point(m));
    }
    // Fallback: Nelder-Mead on the maximum peak, then Newton on each candidate active set.
    let objective = |x: [f64; 2]| {
        closed_loop(&base, g, x).map_or(f64::INFINITY, |s| {
            s.peaks()
                .iter()
                .map(|q| q.value)
                .fold(s.static_value(), f64::max)
        })
    };
    let mut x = x0;
    for _ in 0..4 {
        x = nelder_mead(&objective, x, [0.05 * x[0].abs().max(1.0), 0.2 * x[1]]);
    }
    let found = closed_loop(&base, g, x)
        .ok_or_else(|| no_convergence("Nelder-Mead left the stable region"))?;
    let top = objective(x);
    let mut near = found.peaks();
    near.push(ScaledPeak {
        v: -1.0 / found.s,
        value: found.static_value(),
        is_static: true,
    });
    near.retain(|q| q.value >= top * (1.0 - 1e-3));
    near.sort_by(|a, b| b.value.total_cmp(&a.value));
    near.dedup_by(|a, b| a.v == b.v);
    near.truncate(3);
    let freqs: Vec<f64> = near.iter().map(|q| q.v).collect();
    let mut sets: Vec<Vec<f64>> = Vec::new();
    for i in 0..freqs.len() {
        for j in i + 1..freqs.len() {
            sets.push(vec![freqs[i], freqs[j]]);
        }
    }
    if freqs.len() == 3 {
        sets.push(freqs.clone());
    }
    for mut set in sets {
        set.sort_by(f64::total_cmp);
        if let Some(m) = newton(&base, g, x, &set).and_then(done) {
            return Ok(at_most_fixed_point(m));
        }
    }
    Err(no_convergence(
        "no point satisfied the minimax optimality conditions",
    ))
}

fn no_convergence(reason: &str) -> PpfError {
    PpfError::NoConvergence {
        step: "minimax tuning".into(),
        reason: reason.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GAINS: [f64; 5] = [0.01, 0.05, 0.2, 0.5, 0.9];

    /// `max |y1|` over a fine frequency grid: an independent (if inexact) maximum.
    fn grid_max(l: &Lppf) -> f64 {
        (0..=200_000)
            .map(|i| l.modulus(i as f64 * 1e-5 * 3.0))
            .fold(0.0, f64::max)
    }

    #[test]
    fn peaks_agree_with_a_fine_grid() {
        for &(mu, alpha, g) in &[
            (1.0, 0.14, 0.05),
            (0.9, 0.05, 0.3),
            (1.2, 0.6, 0.9),
            (1.0, 0.01, 0.2),
        ] {
            let l = Lppf { mu, alpha, g };
            let exact = max_response(&l).value;
            let grid = grid_max(&l);
            assert!(
                grid <= exact * (1.0 + 1e-12),
                "{l:?}: grid {grid} > exact {exact}"
            );
            assert!(
                grid >= exact * (1.0 - 1e-4),
                "{l:?}: grid {grid} << exact {exact}"
            );
            for p in peaks(&l) {
                // Each reported interior peak is a stationary point of |y1|(Omega).
                if p.omega > 0.0 {
                    let [dy, _, _] = l.receptance_derivatives(p.omega);
                    let y = l.receptance(p.omega);
                    assert!((y.conj() * dy).re.abs() <= 1e-8 * y.norm_sqr());
                }
            }
        }
    }

    #[test]
    fn minimax_has_equal_peaks_below_the_fixed_point_design() {
        for &g in &GAINS {
            let m = minimax(g).unwrap();
            let fp = fixed_point_peak(g).value;
            assert!(m.peak <= fp, "g {g}: minimax {} > fixed-point {fp}", m.peak);
            assert!(m.active.len() >= 2);
            for q in &m.active {
                assert!(
                    (q.value - m.peak).abs() <= 1e-10 * m.peak,
                    "g {g}: {:?}",
                    m.active
                );
            }
            // No design beats sqrt(2/g) (eq. 15): |y1| at the fixed points does not depend
            // on alpha, and mu = 1 minimises the larger of the two (eq. 11).
            let bound = super::super::lppf::peak_bound(g);
            assert!(m.peak >= bound * (1.0 - 1e-12) && fp >= bound * (1.0 - 1e-12));
            let l = Lppf {
                mu: m.mu,
                alpha: m.alpha,
                g,
            };
            assert!((max_response(&l).value - m.peak).abs() <= 1e-12 * m.peak);
        }
    }

    #[test]
    fn no_random_perturbation_lowers_the_minimax_peak() {
        // A small deterministic pseudo-random sequence (xorshift), radii 1e-6 to 1e-2.
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for &g in &GAINS {
            let m = minimax(g).unwrap();
            for k in 0..400 {
                let radius = 10f64.powf(-6.0 + 4.0 * (k % 5) as f64 / 4.0);
                let angle = std::f64::consts::TAU * uniform();
                let p = [
                    m.mu * (1.0 + radius * angle.cos()),
                    m.alpha * (1.0 + radius * angle.sin()),
                ];
                let l = Lppf {
                    mu: p[0],
                    alpha: p[1],
                    g,
                };
                let peak = max_response(&l).value;
                assert!(
                    peak >= m.peak * (1.0 - 1e-13),
                    "g {g}: {p:?} gives {peak} < {}",
                    m.peak
                );
            }
        }
    }

    #[test]
    fn small_gain_minimax_tends_to_the_fixed_point_design() {
        // For g -> 0 the fixed-point method becomes exact (mu -> 1, alpha -> alpha_opt).
        let g = 1e-4;
        let m = minimax(g).unwrap();
        assert!((m.mu - 1.0).abs() < 1e-3 && (m.alpha / alpha_opt(g) - 1.0).abs() < 1e-2);
        assert!((m.peak / fixed_point_peak(g).value - 1.0).abs() < 1e-4);
    }

    /// Minimax designs from an independent 80-digit solution (mpmath) of the conditions
    /// of step 3 in the original variables, peaks from the roots of the quintic in
    /// `u = Omega^2 - 1` and derivatives by numerical differentiation: `(g, mu, alpha,
    /// peak)`.
    #[allow(clippy::excessive_precision)] // the digits as computed, rounded by the compiler
    const REFERENCE: [(f64, f64, f64, f64); 5] = [
        (
            0.05,
            0.999_911_771_110_388_17,
            0.138_192_287_504_866_89,
            6.370_994_820_872_086_3,
        ),
        (
            1e-3,
            0.999_999_964_839_384_19,
            0.019_368_249_598_806_045,
            44.727_653_754_251_400,
        ),
        (
            1e-6,
            0.999_999_999_999_964_84,
            6.123_725_409_474_497_6e-4,
            1_414.213_761_247_043_5,
        ),
        (1e-9, 1.0, 1.936_491_673_436_543e-5, 44_721.359_556_284_735),
        (
            1e-12,
            1.0,
            6.123_724_356_958_998e-7,
            1_414_213.562_373_293_9,
        ),
    ];

    #[test]
    fn minimax_matches_an_independent_high_precision_solution() {
        for (g, mu, alpha, peak) in REFERENCE {
            let m = minimax(g).unwrap();
            // alpha is (5/64) g from alpha_opt (relative): below g ~ 1e-10 the
            // fixed-point design is returned (module docs, 6), within 1e-9 of it.
            assert!((m.mu - mu).abs() <= 1e-15, "g {g}: mu {} vs {mu}", m.mu);
            assert!(
                (m.alpha / alpha - 1.0).abs() <= 1e-9,
                "g {g}: alpha {}",
                m.alpha
            );
            // Rounding mu to a double moves the peaks by up to ~1e-13 (module docs, 5).
            assert!(
                (m.peak / peak - 1.0).abs() <= 1e-12,
                "g {g}: peak {}",
                m.peak
            );
        }
    }

    #[test]
    fn small_gains_have_equal_peaks_at_most_the_fixed_point_design() {
        for g in [1e-6, 1e-9, 1e-12, 1e-13, 1e-20, 1e-300] {
            let m = minimax(g).unwrap_or_else(|e| panic!("g {g}: {e}"));
            let fp = fixed_point_peak(g).value;
            assert!(m.peak <= fp, "g {g}: minimax {} > fixed-point {fp}", m.peak);
            assert_eq!(m.active.len(), 2, "g {g}");
            for q in &m.active {
                assert!(
                    (q.value - m.peak).abs() <= EQUAL_PEAKS * m.peak,
                    "g {g}: {:?}",
                    m.active
                );
            }
            // The fixed-point design is 0.0124 g^(3/2) above the minimax (module docs),
            // plus the ~1e-13 of rounding mu.
            assert!(
                (fp - m.peak) / m.peak <= 0.013 * g.powf(1.5) + 2e-13,
                "g {g}"
            );
            // The peak is sqrt(2/g) (1 + 9 g / 64 + O(g^2)) (module docs).
            let series = (2.0 / g).sqrt() * (1.0 + 9.0 / 64.0 * g);
            assert!(
                (m.peak / series - 1.0).abs() <= 0.2 * g * g + 1e-14,
                "g {g}"
            );
            let l = Lppf {
                mu: m.mu,
                alpha: m.alpha,
                g,
            };
            assert_eq!(max_response(&l).value, m.peak);
        }
    }

    #[test]
    fn peaks_keep_their_precision_at_small_gains() {
        // With mu = 1 the fixed points Omega^2 = 1 -/+ sqrt(g/2) (eq. 9-10) carry
        // |y1| = sqrt(2/g) (eq. 15) for any alpha, and alpha_1 (eq. 12) puts the lower peak
        // exactly there (horizontal tangent): its value is sqrt(2/g) to rounding.
        for g in [1e-4, 1e-10, 1e-16, 1e-40] {
            let l = Lppf {
                mu: 1.0,
                alpha: super::super::lppf::alpha_1(g),
                g,
            };
            let lower = peaks(&l)[0];
            let want = (2.0 / g).sqrt();
            assert!(
                (lower.value / want - 1.0).abs() <= 1e-14,
                "g {g}: {lower:?}"
            );
        }
    }

    #[test]
    fn invalid_gains_are_refused() {
        for g in [0.0, 1.0, -1.0, f64::NAN] {
            assert!(minimax(g).is_err());
        }
    }
}

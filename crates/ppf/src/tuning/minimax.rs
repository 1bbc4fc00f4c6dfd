//! Exact minimax (H-infinity) tuning of the linear PPF controller: the `(mu, alpha)`
//! that minimise `max_Omega |y1(Omega)|` (eq. 8) for a given gain `0 < g < 1`, which the
//! paper leaves out (it uses the approximate fixed-point method, eq. 11-14).
//!
//! Method.
//! 1. The maximum over Omega is exact: [`peaks`] finds every local maximum from the real
//!    roots of a quintic (no frequency grid).
//! 2. Each peak value `P_i(mu, alpha)` is smooth while the peak persists, and by the
//!    envelope theorem its gradient is the partial derivative of `|y1|` at the fixed peak
//!    frequency, computed analytically from eq. (7) ([`Lppf::receptance_derivatives`]).
//! 3. At the minimax with two active peaks, they are equal and their gradients are
//!    anti-parallel (0 lies in the convex hull of the active gradients):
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
//! 5. A result is returned only if it passes the check: the active peaks are equal to
//!    `1e-10` relative, no other peak exceeds them, and 0 is in the convex hull of the
//!    active gradients (the first-order condition of a minimax, which for these peaks is
//!    also what a random perturbation test probes).
//!
//! Findings: for `g >= 1/2` the fixed-point design's static response `1 / (1 - g)`
//! reaches its fixed-point value `sqrt(2/g)`, so its true maximum is at low frequency
//! (at `Omega = 0` for g near 1); the minimax then moves `mu` above 1 (about 1.26 at
//! g = 0.9). For every gain tried, from 1e-9 to 0.999999, two resonant peaks were active.

use nppf_engine::poly::Polynomial;

use super::lppf::{alpha_opt, fixed_points, Lppf, MU_OPT};
use crate::error::PpfError;

/// A local maximum of `|y1(Omega)|` over `Omega >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Frequency Omega of the maximum (0 for the static response).
    pub omega: f64,
    /// `|y1|` there.
    pub value: f64,
}

/// Every local maximum of `|y1(Omega)|` (eq. 8) over `Omega >= 0`, ascending in Omega,
/// found exactly: with `u = Omega^2 - 1`, `|y1|^2 = N(u) / D(u)` where
/// `N = u^2 + (2 (1 - mu^2) + 4 alpha^2 mu^2) u + (1 - mu^2)^2 + 4 alpha^2 mu^2` and
/// `D = (u^2 + (1 - mu^2) u - g)^2 + 4 alpha^2 mu^2 u^2 (1 + u)` (eq. 8 in `w = Omega^2`,
/// shifted so that the coefficients stay well scaled near resonance for small g), so the
/// interior maxima are the roots `u > -1` of the quintic `N' D - N D'` where it falls
/// through zero; `Omega = 0` (`u = -1`) is one when that quintic is negative there.
pub fn peaks(l: &Lppf) -> Vec<Peak> {
    let (m2, a2) = (l.mu * l.mu, l.alpha * l.alpha);
    let detune = (1.0 - l.mu) * (1.0 + l.mu);
    let damp = 4.0 * a2 * m2;
    let n = Polynomial::new(vec![detune * detune + damp, 2.0 * detune + damp, 1.0]);
    let r = Polynomial::new(vec![-l.g, detune, 1.0]);
    let d = &(&r * &r) - &Polynomial::new(vec![0.0, 0.0, -damp, -damp]);
    let q = &(&n.derivative() * &d) - &(&n * &d.derivative());
    let dq = q.derivative();
    let mut out = Vec::new();
    if q.eval(-1.0) < 0.0 {
        out.push(-1.0);
    }
    out.extend(
        q.real_roots_in(-1.0, f64::INFINITY)
            .into_iter()
            .filter(|&u| dq.eval(u) < 0.0),
    );
    out.dedup();
    out.into_iter()
        .map(|u| {
            let omega = (1.0 + u).max(0.0).sqrt();
            Peak {
                omega,
                value: l.receptance(omega).norm(),
            }
        })
        .collect()
}

/// `max_Omega |y1(Omega)|` over `Omega >= 0` (eq. 8), exactly: the largest of [`peaks`]
/// (the static value `|y1(0)|` when no peak exceeds it).
pub fn max_response(l: &Lppf) -> Peak {
    let static_response = Peak {
        omega: 0.0,
        value: l.receptance(0.0).norm(),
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
    /// The active (equal) peaks, ascending in frequency: two resonant peaks, or for large
    /// g possibly three with the static response (Omega = 0) among them.
    pub active: Vec<Peak>,
}

/// `d|y1|/d(mu, alpha)` at fixed Omega: the gradient of a peak by the envelope theorem.
fn peak_gradient(l: &Lppf, omega: f64) -> [f64; 2] {
    let y = l.receptance(omega);
    let [_, d_mu, d_alpha] = l.receptance_derivatives(omega);
    let n = y.norm();
    [(y.conj() * d_mu).re / n, (y.conj() * d_alpha).re / n]
}

/// The closed loop at `p = (mu, alpha)`, if it is stable (eq. 20) and damped.
fn closed_loop(g: f64, p: [f64; 2]) -> Option<Lppf> {
    let l = Lppf {
        mu: p[0],
        alpha: p[1],
        g,
    };
    (p[1] > 0.0 && l.routh_hurwitz().is_ok()).then_some(l)
}

/// The peaks of `l` nearest in frequency to `reference`, one each and all distinct.
fn tracked(l: &Lppf, reference: &[f64]) -> Option<Vec<Peak>> {
    let all = peaks(l);
    let mut chosen: Vec<usize> = Vec::new();
    for &r in reference {
        let (i, _) = all
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1.omega - r).abs().total_cmp(&(b.1.omega - r).abs()))?;
        if chosen.contains(&i) {
            return None;
        }
        chosen.push(i);
    }
    Some(chosen.into_iter().map(|i| all[i]).collect())
}

/// The optimality conditions for the tracked active peaks: `[P2 - P1, sin(angle between
/// grad P1 and grad P2)]` for two, `[P2 - P1, P3 - P1]` for three, relative to `P1`.
fn residual(g: f64, p: [f64; 2], reference: &[f64]) -> Option<([f64; 2], Vec<Peak>)> {
    let l = closed_loop(g, p)?;
    let pk = tracked(&l, reference)?;
    let p1 = pk[0].value;
    let r = if pk.len() == 2 {
        let (a, b) = (
            peak_gradient(&l, pk[0].omega),
            peak_gradient(&l, pk[1].omega),
        );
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

/// Newton's method on [`residual`] with a central-difference Jacobian and step halving,
/// from `p` with active peaks near the frequencies `reference`.
fn newton(g: f64, mut p: [f64; 2], reference: &[f64]) -> Option<[f64; 2]> {
    let mut reference = reference.to_vec();
    let norm = |r: [f64; 2]| r[0].hypot(r[1]);
    for _ in 0..60 {
        let (r, pk) = residual(g, p, &reference)?;
        reference = pk.iter().map(|q| q.omega).collect();
        if norm(r) < 1e-15 {
            return Some(p);
        }
        let mut jac = [[0.0; 2]; 2];
        for j in 0..2 {
            let h = 1e-7 * p[j].abs().max(1e-3);
            let (mut plus, mut minus) = (p, p);
            plus[j] += h;
            minus[j] -= h;
            let (rp, _) = residual(g, plus, &reference)?;
            let (rm, _) = residual(g, minus, &reference)?;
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
            let trial = [p[0] + t * step[0], p[1] + t * step[1]];
            if let Some((rt, _)) = residual(g, trial, &reference) {
                if norm(rt) < norm(r) || t < 1e-3 {
                    p = trial;
                    break;
                }
            }
            t *= 0.5;
            if t < 1e-6 {
                return None;
            }
        }
        if step[0].hypot(step[1]) * t < 1e-15 * p[0].hypot(p[1]) {
            return Some(p);
        }
    }
    None
}

/// The active peaks at `p` if `p` satisfies the first-order minimax condition: the
/// peaks within `1e-10` (relative) of the maximum are the active set, and 0 must lie in
/// the convex hull of their gradients.
fn check_optimal(g: f64, p: [f64; 2]) -> Option<Vec<Peak>> {
    let l = closed_loop(g, p)?;
    let top = max_response(&l).value;
    let mut active = peaks(&l);
    if l.receptance(0.0).norm() >= top * (1.0 - 1e-10) && active.first()?.omega > 0.0 {
        active.insert(
            0,
            Peak {
                omega: 0.0,
                value: l.receptance(0.0).norm(),
            },
        );
    }
    active.retain(|q| q.value >= top * (1.0 - 1e-10));
    let grads: Vec<[f64; 2]> = active.iter().map(|q| peak_gradient(&l, q.omega)).collect();
    let unit = |a: [f64; 2]| {
        let n = a[0].hypot(a[1]);
        [a[0] / n, a[1] / n]
    };
    let ok = match grads.as_slice() {
        [a] => a[0].hypot(a[1]) <= 1e-8 * top,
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
    ok.then_some(active)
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
    let done = |p: [f64; 2]| {
        check_optimal(g, p).map(|active| Minimax {
            mu: p[0],
            alpha: p[1],
            peak: active.iter().map(|q| q.value).fold(0.0, f64::max),
            active,
        })
    };
    // Newton from the fixed-point design with its two highest peaks.
    let p0 = [MU_OPT, alpha_opt(g)];
    let l0 = Lppf {
        mu: p0[0],
        alpha: p0[1],
        g,
    };
    let mut start = peaks(&l0);
    start.sort_by(|a, b| b.value.total_cmp(&a.value));
    let mut reference: Vec<f64> = start.iter().take(2).map(|q| q.omega).collect();
    if reference.len() < 2 {
        reference = vec![fixed_points(MU_OPT, g).0, fixed_points(MU_OPT, g).1];
    }
    reference.sort_by(f64::total_cmp);
    if let Some(m) = newton(g, p0, &reference).and_then(done) {
        return Ok(m);
    }
    // Fallback: Nelder-Mead on the maximum peak, then Newton on each candidate active set.
    let objective =
        |p: [f64; 2]| closed_loop(g, p).map_or(f64::INFINITY, |l| max_response(&l).value);
    let mut x = p0;
    for _ in 0..4 {
        x = nelder_mead(&objective, x, [0.02 * x[0], 0.1 * x[1]]);
    }
    let l =
        closed_loop(g, x).ok_or_else(|| no_convergence("Nelder-Mead left the stable region"))?;
    let top = max_response(&l).value;
    let mut near: Vec<Peak> = peaks(&l);
    near.push(Peak {
        omega: 0.0,
        value: l.receptance(0.0).norm(),
    });
    near.retain(|q| q.value >= top * (1.0 - 1e-3));
    near.sort_by(|a, b| b.value.total_cmp(&a.value));
    near.dedup_by(|a, b| a.omega == b.omega);
    near.truncate(3);
    let freqs: Vec<f64> = near.iter().map(|q| q.omega).collect();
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
        if let Some(m) = newton(g, x, &set).and_then(done) {
            return Ok(m);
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

    #[test]
    fn invalid_gains_are_refused() {
        for g in [0.0, 1.0, -1.0, f64::NAN] {
            assert!(minimax(g).is_err());
        }
    }
}

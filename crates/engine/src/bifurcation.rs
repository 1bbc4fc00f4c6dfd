//! Detection and location of codimension-one bifurcations along a continued branch.
//!
//! - **Folds** (limit points) are the sign changes of `dΩ/ds`, the Ω-component of the
//!   unit tangent.
//! - **Neimark-Sacker** and **period-doubling** points are where the number of unstable
//!   Floquet exponents (real part above `STABILITY_TOLERANCE · Ω`) changes between two
//!   points. If `k` exponents are unstable on the more stable side, the test function is
//!   the `(k+1)`-th largest real part, which is continuous along the branch even where two
//!   exponents collide (a complex pair meeting on the axis `Im λ = Ω/2`, as on the way to
//!   a period doubling). At the located zero the critical multiplier `μ = e^{λT}` tells
//!   the kind, by its argument (which, unlike `Im λ`, does not depend on which copy
//!   `λ + ikΩ` the stability method returned): `arg μ = π` (through −1) is a period
//!   doubling, `0 < |arg μ| < π` (a complex pair through the unit circle) a Neimark-Sacker
//!   point; `μ = +1` belongs to a fold, reported by its tangent, or, where `dΩ/ds` keeps
//!   its sign, to a **branch point**: another branch crosses there (a symmetry-breaking
//!   pitchfork: the response of a symmetric system growing even harmonics), followed by
//!   [`crate::branching`]. A located bifurcation carries its critical multipliers (`μ`,
//!   and `μ̄` for a Neimark-Sacker pair), on the unit circle.
//!
//! Each sign change between two consecutive points is located by the Illinois variant of
//! regula falsi on the arclength `s` from the first point: each trial point is a
//! pseudo-arclength step of length `s` from it, corrected to the branch. Location stops
//! when the test function is below `1e-10` in scaled units or the bracket is below
//! `1e-9` of the step; a located point whose test function is not well below its values
//! at the ends (a jump, not a crossing) is reported as not located.

use num_complex::Complex;

use crate::continuation::{Balance, BranchPoint, Corrector};
use crate::stability::{Floquet, STABILITY_TOLERANCE};
use crate::EngineError;

/// Kind of a bifurcation of periodic solutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BifurcationKind {
    Fold,
    NeimarkSacker,
    PeriodDoubling,
    /// A real multiplier `+1` where the branch has no fold: another branch crosses.
    BranchPoint,
}

impl BifurcationKind {
    /// `fold`, `neimark_sacker`, `period_doubling` or `branch_point`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fold => "fold",
            Self::NeimarkSacker => "neimark_sacker",
            Self::PeriodDoubling => "period_doubling",
            Self::BranchPoint => "branch_point",
        }
    }
}

/// A located bifurcation.
#[derive(Debug, Clone, PartialEq)]
pub struct Bifurcation {
    pub kind: BifurcationKind,
    pub omega: f64,
    /// Harmonic coefficients at the bifurcation.
    pub x: Vec<f64>,
    /// Index of the branch point before it.
    pub after_point: usize,
    /// The multipliers closest to the unit circle (the critical ones) at the located point.
    pub critical_multipliers: Vec<Complex<f64>>,
    /// |test function| at the located point (scaled; small when located).
    pub residual: f64,
    /// False when location failed: the bifurcation is then reported at the bracketing
    /// branch point with the smaller test function.
    pub located: bool,
}

/// Width (radians) of the bands around `arg μ = 0` and `|arg μ| = π` within which a
/// critical multiplier counts as `+1` or `−1`: truncated Hill spectra place a real negative
/// multiplier's exponent at `Im λ = Ω/2` only to the truncation error.
const ANGLE_BAND: f64 = 1e-3;

/// Number of exponents with real part above `STABILITY_TOLERANCE · Ω`.
fn unstable_count(f: &Floquet, omega: f64) -> usize {
    f.exponents
        .iter()
        .filter(|l| l.re > STABILITY_TOLERANCE * omega)
        .count()
}

/// The critical multipliers of a stability change through exponent `k`: `μ_k`, and its
/// conjugate for a complex pair (Neimark-Sacker).
fn critical(f: &Floquet, k: usize) -> Vec<Complex<f64>> {
    let Some(&mu) = f.multipliers.get(k) else {
        return Vec::new();
    };
    let angle = mu.arg().abs();
    if angle < ANGLE_BAND || angle > std::f64::consts::PI - ANGLE_BAND {
        vec![mu]
    } else {
        vec![mu, mu.conj()]
    }
}

/// The multipliers closest to the unit circle (the critical ones of a fold).
fn nearest_circle(f: &Floquet) -> Vec<Complex<f64>> {
    let mut m = f.multipliers.clone();
    m.sort_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()));
    m.truncate(1.min(m.len()));
    m
}

/// What is located between two points.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Test {
    /// `dΩ/ds`.
    Fold,
    /// `Re λ_k / Ω` with the exponents sorted by decreasing real part.
    RealPart(usize),
}

/// Finds every fold and every change of stability by a complex pair, a multiplier −1 or,
/// away from a fold, a multiplier +1 (a branch point) between consecutive points of a
/// branch (`floquet[i]` belongs to `points[i]`), and
/// locates each, for any [`Balance`], with `stability(balance, x, Ω)` the Floquet
/// data of a solution of it (as `floquet` was computed).
pub fn detect_and_locate_with<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    points: &[BranchPoint],
    floquet: &[Floquet],
    mut stability: impl FnMut(&mut B, &[f64], f64) -> Result<Floquet, EngineError>,
) -> Vec<Bifurcation> {
    let stability = &mut stability;
    let mut found = Vec::new();
    let last = points.len().saturating_sub(1);
    let fold_in = |i: usize| points[i].omega_slope() * points[i + 1].omega_slope() < 0.0;
    // A multiplier +1 within an interval of a fold is the fold's (its stability change
    // can fall one interval off the tangent's sign change).
    let near_fold = |i: usize| (i.saturating_sub(1)..(i + 2).min(last)).any(fold_in);
    for i in 0..last {
        let (a, b) = (&points[i], &points[i + 1]);
        let (fa, fb) = (&floquet[i], &floquet[i + 1]);
        if fold_in(i) {
            found.push(locate_or_bracket(
                corrector,
                stability,
                i,
                (a, b),
                (fa, fb),
                Test::Fold,
                Some(BifurcationKind::Fold),
            ));
        }
        let (na, nb) = (unstable_count(fa, a.omega), unstable_count(fb, b.omega));
        if na != nb {
            let k = na.min(nb);
            if k < fa.exponents.len() {
                // The kind is read off the critical multiplier once located; +1 is a
                // fold's (reported above) or a branch point's.
                let mut bif = locate_or_bracket(
                    corrector,
                    stability,
                    i,
                    (a, b),
                    (fa, fb),
                    Test::RealPart(k),
                    None,
                );
                if bif.kind != BifurcationKind::Fold {
                    found.push(bif);
                } else if !near_fold(i) {
                    bif.kind = BifurcationKind::BranchPoint;
                    found.push(bif);
                }
            }
        }
    }
    found
}

fn value(test: Test, p_slope: f64, f: &Floquet, omega: f64) -> f64 {
    match test {
        Test::Fold => p_slope,
        Test::RealPart(k) => f.exponents.get(k).map_or(f64::NAN, |l| l.re / omega),
    }
}

/// The kind of a stability change from the argument of its critical multiplier `μ_k`.
fn classify(f: &Floquet, k: usize) -> BifurcationKind {
    let angle = f.multipliers.get(k).map_or(0.0, |m| m.arg().abs());
    if angle < ANGLE_BAND {
        BifurcationKind::Fold
    } else if angle > std::f64::consts::PI - ANGLE_BAND {
        BifurcationKind::PeriodDoubling
    } else {
        BifurcationKind::NeimarkSacker
    }
}

/// Test value and Floquet data at a converged point (for a fold only the tangent is
/// needed, so the stability method runs only for stability changes).
fn evaluate<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    stability: &mut impl FnMut(&mut B, &[f64], f64) -> Result<Floquet, EngineError>,
    x: &[f64],
    omega: f64,
    reference_tangent: &[f64],
    test: Test,
) -> Result<(f64, Option<Floquet>), EngineError> {
    if test == Test::Fold {
        let t = corrector.tangent(x, omega, reference_tangent)?;
        return Ok((*t.last().unwrap_or(&0.0), None));
    }
    let floquet = stability(corrector.hb(), x, omega)?;
    Ok((value(test, 0.0, &floquet, omega), Some(floquet)))
}

/// The located bifurcation, or, if location fails, the bracketing point nearer to it.
/// `kind` is given for folds; for stability changes it is read off the critical multiplier.
fn locate_or_bracket<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    stability: &mut impl FnMut(&mut B, &[f64], f64) -> Result<Floquet, EngineError>,
    index: usize,
    (a, b): (&BranchPoint, &BranchPoint),
    (fa, fb): (&Floquet, &Floquet),
    test: Test,
    kind: Option<BifurcationKind>,
) -> Bifurcation {
    let (ga, gb) = (
        value(test, a.omega_slope(), fa, a.omega),
        value(test, b.omega_slope(), fb, b.omega),
    );
    let kind_at = |f: &Floquet| match (kind, test) {
        (Some(k), _) => k,
        (None, Test::RealPart(k)) => classify(f, k),
        (None, Test::Fold) => BifurcationKind::Fold,
    };
    let critical_at = |f: &Floquet| match test {
        Test::RealPart(k) => critical(f, k),
        Test::Fold => nearest_circle(f),
    };
    match locate(corrector, stability, a, ga, gb, b.step, test) {
        Ok((x, omega, g, f)) => Bifurcation {
            kind: kind_at(&f),
            omega,
            x,
            after_point: index,
            critical_multipliers: critical_at(&f),
            residual: g.abs(),
            located: true,
        },
        Err(_) => {
            let (p, f, g) = if ga.abs() <= gb.abs() {
                (a, fa, ga)
            } else {
                (b, fb, gb)
            };
            // A fold the corrector cannot converge onto (a non-smooth element's contact
            // corner): the turning point of the cubic through both points' Ω and dΩ/ds,
            // not the nearer point, which lies on one side of the corner.
            let (omega, x) = match (test, fold_between(a, b)) {
                (Test::Fold, Some(t)) => (
                    hermite(a, b, t),
                    a.x.iter().zip(&b.x).map(|(u, v)| u + t * (v - u)).collect(),
                ),
                _ => (p.omega, p.x.clone()),
            };
            Bifurcation {
                kind: kind_at(f),
                omega,
                x,
                after_point: index,
                critical_multipliers: critical_at(f),
                residual: g.abs(),
                located: false,
            }
        }
    }
}

/// The arclength from `a` to `b` in the variables of their unit tangents `(X, Ω)`, as
/// the chord.
fn chord(a: &BranchPoint, b: &BranchPoint) -> f64 {
    let dx: f64 = a.x.iter().zip(&b.x).map(|(u, v)| (v - u).powi(2)).sum();
    (dx + (b.omega - a.omega).powi(2)).sqrt()
}

/// `Ω(t)`, `t ∈ [0, 1]` along the step from `a` to `b`: the cubic Hermite interpolant of
/// both points' Ω and `dΩ/ds` over the step's arclength ([`chord`]).
fn hermite(a: &BranchPoint, b: &BranchPoint, t: f64) -> f64 {
    let ds = chord(a, b);
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * a.omega
        + (t3 - 2.0 * t2 + t) * ds * a.omega_slope()
        + (-2.0 * t3 + 3.0 * t2) * b.omega
        + (t3 - t2) * ds * b.omega_slope()
}

/// Where in `(0, 1)` the Hermite interpolant [`hermite`] of Ω turns (`dΩ/dt = 0`), if
/// the slopes at the two points have opposite signs (a fold between them).
fn fold_between(a: &BranchPoint, b: &BranchPoint) -> Option<f64> {
    let (ds, sa, sb) = (chord(a, b), a.omega_slope(), b.omega_slope());
    if !(ds > 0.0) || sa * sb >= 0.0 {
        return None;
    }
    // dΩ/dt = c2 t² + c1 t + c0.
    let dw = b.omega - a.omega;
    let c2 = 6.0 * (-dw) + 3.0 * ds * (sa + sb);
    let c1 = 6.0 * dw - ds * (4.0 * sa + 2.0 * sb);
    let c0 = ds * sa;
    let roots: Vec<f64> = if c2.abs() < 1e-14 * (c1.abs() + c0.abs()) {
        vec![-c0 / c1]
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            return None;
        }
        let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
        vec![q / c2, c0 / q]
    };
    roots
        .into_iter()
        .find(|t| t.is_finite() && *t > 0.0 && *t < 1.0)
}

/// Illinois regula falsi on the arclength `s ∈ (0, ds)` from `a`, with test values
/// `g_a` at `a` and `g_b` at the end. Returns the point, its test value and Floquet data.
fn locate<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    stability: &mut impl FnMut(&mut B, &[f64], f64) -> Result<Floquet, EngineError>,
    a: &BranchPoint,
    g_a: f64,
    g_b: f64,
    ds: f64,
    test: Test,
) -> Result<(Vec<f64>, f64, f64, Floquet), EngineError> {
    let (mut s_lo, mut s_hi, mut g_lo, mut g_hi) = (0.0, ds, g_a, g_b);
    let mut best: Option<(Vec<f64>, f64, f64, Option<Floquet>)> = None;
    let mut side = 0i8;
    for _ in 0..60 {
        let s = (s_lo * g_hi - s_hi * g_lo) / (g_hi - g_lo);
        let s = if s.is_finite() && s > s_lo && s < s_hi {
            s
        } else {
            0.5 * (s_lo + s_hi)
        };
        let (x, omega, _) = corrector.step(&a.x, a.omega, &a.tangent, s)?;
        let (g, f) = evaluate(corrector, stability, &x, omega, &a.tangent, test)?;
        let done = g.abs() < 1e-10 || (s_hi - s_lo).abs() < 1e-9 * ds;
        if best.as_ref().map_or(true, |b| g.abs() < b.2.abs()) {
            best = Some((x, omega, g, f));
        }
        if done {
            break;
        }
        if g * g_lo > 0.0 {
            s_lo = s;
            g_lo = g;
            if side == -1 {
                g_hi *= 0.5;
            }
            side = -1;
        } else {
            s_hi = s;
            g_hi = g;
            if side == 1 {
                g_lo *= 0.5;
            }
            side = 1;
        }
    }
    let (x, omega, g, f) = best.ok_or_else(|| EngineError::Diverged("no trial point".into()))?;
    if !(g.abs() <= 1e-3 * g_a.abs().min(g_b.abs()).max(1e-7)) {
        return Err(EngineError::Diverged(
            "the test function did not vanish".into(),
        ));
    }
    let f = match f {
        Some(f) => f,
        None => stability(corrector.hb(), &x, omega)?,
    };
    Ok((x, omega, g, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The point at arclength `s` of the unit circle `(X, Ω) = (sin s, 1 + cos s)`, whose
    /// fold (largest Ω) is at `s = 0`.
    fn on_circle(s: f64) -> BranchPoint {
        BranchPoint {
            x: vec![s.sin()],
            omega: 1.0 + s.cos(),
            tangent: vec![s.cos(), -s.sin()],
            step: 0.0,
        }
    }

    #[test]
    fn an_unlocated_fold_is_the_turning_point_of_the_hermite_cubic() {
        // A branch turning in Ω at Ω = 2 (a circle of unit radius): from two points 0.2 and
        // 0.1 rad of arclength either side, the cubic's turning point is within 1e-4 of
        // Ω = 2, where the nearer point was 0.005 off.
        let (a, b) = (on_circle(-0.2), on_circle(0.1));
        let t = fold_between(&a, &b).unwrap();
        let omega = hermite(&a, &b, t);
        assert!((omega - 2.0).abs() < 1e-4, "{omega}");
        assert!((b.omega - 2.0).abs() > 4e-3);
        // No sign change of dΩ/ds, no fold.
        assert!(fold_between(&on_circle(0.1), &on_circle(0.3)).is_none());
    }

    fn floquet(exponents: &[(f64, f64)]) -> Floquet {
        let mut exponents: Vec<Complex<f64>> = exponents
            .iter()
            .map(|&(re, im)| Complex::new(re, im))
            .collect();
        exponents.sort_by(|p, q| q.re.total_cmp(&p.re));
        Floquet {
            multipliers: exponents
                .iter()
                .map(|l| (l * std::f64::consts::TAU).exp())
                .collect(),
            stable: exponents.iter().all(|l| l.re < 0.0),
            exponents,
        }
    }

    #[test]
    fn the_critical_exponent_tells_the_kind() {
        let omega = 1.0;
        // A complex pair on the circle: Neimark-Sacker.
        let ns = floquet(&[(0.0, 0.2), (0.0, -0.2), (-0.3, 0.0)]);
        assert_eq!(classify(&ns, 0), BifurcationKind::NeimarkSacker);
        assert_eq!(critical(&ns, 0).len(), 2);
        // The same pair returned as a copy shifted by iΩ (|Im λ| > Ω/2): still Neimark-Sacker.
        let shifted = floquet(&[(0.0, 1.2), (0.0, -1.2), (-0.3, 0.0)]);
        assert_eq!(classify(&shifted, 0), BifurcationKind::NeimarkSacker);
        // An exponent at Im = Ω/2 (multiplier −1): period doubling.
        let pd = floquet(&[(0.0, 0.5), (-0.2, 0.5)]);
        assert_eq!(classify(&pd, 0), BifurcationKind::PeriodDoubling);
        assert_eq!(critical(&pd, 0).len(), 1);
        assert!(pd.multipliers[0].re < -0.999);
        // A real exponent (multiplier +1): the fold's own.
        let fold = floquet(&[(0.0, 0.0), (-0.2, 0.0)]);
        assert_eq!(classify(&fold, 0), BifurcationKind::Fold);
        // Neutral exponents (rounding-level real parts) do not count as unstable.
        let neutral = floquet(&[(1e-16, 0.3), (1e-16, -0.3)]);
        assert_eq!(unstable_count(&neutral, omega), 0);
        assert_eq!(
            unstable_count(&floquet(&[(0.01, 0.3), (0.01, -0.3)]), omega),
            2
        );
        assert_eq!(nearest_circle(&fold).len(), 1);
    }
}

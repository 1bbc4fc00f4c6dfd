//! Detection and location of codimension-one bifurcations along a continued branch.
//!
//! - **Folds** (limit points) are the sign changes of `dΩ/ds`, the Ω-component of the
//!   unit tangent.
//! - **Neimark-Sacker** and **period-doubling** points are where the number of unstable
//!   Floquet exponents (real part above `STABILITY_TOLERANCE · Ω`) changes between two
//!   points. If `k` exponents are unstable on the more stable side, the test function is
//!   the `(k+1)`-th largest real part, which is continuous along the branch even where two
//!   exponents collide (a complex pair meeting on the axis `Im λ = Ω/2`, as on the way to
//!   a period doubling). At the located zero the critical exponent tells the kind:
//!   `|Im λ| = Ω/2` (a multiplier through −1) is a period doubling, `0 < |Im λ| < Ω/2` (a
//!   complex pair through the unit circle) a Neimark-Sacker point; a real exponent (a
//!   multiplier through +1) belongs to a fold, reported by its tangent, or to a branch
//!   point, which is not classified here.
//!
//! Each sign change between two consecutive points is located by the Illinois variant of
//! regula falsi on the arclength `s` from the first point: each trial point is a
//! pseudo-arclength step of length `s` from it, corrected to the branch. Location stops
//! when the test function is below `1e-10` in scaled units or the bracket is below
//! `1e-9` of the step; a located point whose test function is not well below its values
//! at the ends (a jump, not a crossing) is reported as not located.

use num_complex::Complex;

use crate::continuation::{BranchPoint, Corrector};
use crate::stability::{hill, Floquet, STABILITY_TOLERANCE};
use crate::EngineError;

/// Kind of a bifurcation of periodic solutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BifurcationKind {
    Fold,
    NeimarkSacker,
    PeriodDoubling,
}

impl BifurcationKind {
    /// `fold`, `neimark_sacker` or `period_doubling`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fold => "fold",
            Self::NeimarkSacker => "neimark_sacker",
            Self::PeriodDoubling => "period_doubling",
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

/// Width, as a fraction of Ω, of the band around `Im λ = 0` and `|Im λ| = Ω/2` within
/// which an exponent counts as real or as a period-doubling one.
const IMAG_BAND: f64 = 1e-6;

/// Number of exponents with real part above `STABILITY_TOLERANCE · Ω`.
fn unstable_count(f: &Floquet, omega: f64) -> usize {
    f.exponents
        .iter()
        .filter(|l| l.re > STABILITY_TOLERANCE * omega)
        .count()
}

/// The multipliers closest to the unit circle.
fn critical(f: &Floquet) -> Vec<Complex<f64>> {
    let mut m = f.multipliers.clone();
    m.sort_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()));
    m.truncate(2.min(m.len()));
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

/// Finds every fold and every change of stability by a complex pair or a multiplier −1
/// between consecutive points of a branch (`floquet[i]` belongs to `points[i]`), and
/// locates each.
pub fn detect_and_locate(
    corrector: &mut Corrector<'_, '_>,
    points: &[BranchPoint],
    floquet: &[Floquet],
) -> Vec<Bifurcation> {
    let mut found = Vec::new();
    for i in 0..points.len().saturating_sub(1) {
        let (a, b) = (&points[i], &points[i + 1]);
        let (fa, fb) = (&floquet[i], &floquet[i + 1]);
        if a.omega_slope() * b.omega_slope() < 0.0 {
            found.push(locate_or_bracket(
                corrector,
                i,
                a,
                b,
                fa,
                fb,
                Test::Fold,
                Some(BifurcationKind::Fold),
            ));
        }
        let (na, nb) = (unstable_count(fa, a.omega), unstable_count(fb, b.omega));
        if na != nb {
            let k = na.min(nb);
            if k < fa.exponents.len() {
                // The kind is read off the critical exponent once located; a real one is a
                // fold's (reported above) or a branch point's, and is left out.
                let bif = locate_or_bracket(corrector, i, a, b, fa, fb, Test::RealPart(k), None);
                if bif.kind != BifurcationKind::Fold {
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

/// The kind of a stability change from its critical exponent `λ_k`.
fn classify(f: &Floquet, k: usize, omega: f64) -> BifurcationKind {
    let im = f.exponents.get(k).map_or(0.0, |l| l.im.abs());
    if im < IMAG_BAND * omega {
        BifurcationKind::Fold
    } else if im > (0.5 - IMAG_BAND) * omega {
        BifurcationKind::PeriodDoubling
    } else {
        BifurcationKind::NeimarkSacker
    }
}

/// Test value and Floquet data at a converged point (for a fold only the tangent is
/// needed, so Hill's method runs only for stability changes).
fn evaluate(
    corrector: &mut Corrector<'_, '_>,
    x: &[f64],
    omega: f64,
    reference_tangent: &[f64],
    test: Test,
) -> Result<(f64, Option<Floquet>), EngineError> {
    if test == Test::Fold {
        let t = corrector.tangent(x, omega, reference_tangent)?;
        return Ok((*t.last().unwrap_or(&0.0), None));
    }
    let floquet = hill(corrector.hb(), x, omega)?;
    Ok((value(test, 0.0, &floquet, omega), Some(floquet)))
}

/// The located bifurcation, or, if location fails, the bracketing point nearer to it.
/// `kind` is given for folds; for stability changes it is read off the critical exponent.
#[allow(clippy::too_many_arguments)]
fn locate_or_bracket(
    corrector: &mut Corrector<'_, '_>,
    index: usize,
    a: &BranchPoint,
    b: &BranchPoint,
    fa: &Floquet,
    fb: &Floquet,
    test: Test,
    kind: Option<BifurcationKind>,
) -> Bifurcation {
    let (ga, gb) = (
        value(test, a.omega_slope(), fa, a.omega),
        value(test, b.omega_slope(), fb, b.omega),
    );
    let kind_at = |f: &Floquet, omega: f64| match (kind, test) {
        (Some(k), _) => k,
        (None, Test::RealPart(k)) => classify(f, k, omega),
        (None, Test::Fold) => BifurcationKind::Fold,
    };
    match locate(corrector, a, ga, gb, b.step, test) {
        Ok((x, omega, g, f)) => Bifurcation {
            kind: kind_at(&f, omega),
            omega,
            x,
            after_point: index,
            critical_multipliers: critical(&f),
            residual: g.abs(),
            located: true,
        },
        Err(_) => {
            let (p, f, g) = if ga.abs() <= gb.abs() {
                (a, fa, ga)
            } else {
                (b, fb, gb)
            };
            Bifurcation {
                kind: kind_at(f, p.omega),
                omega: p.omega,
                x: p.x.clone(),
                after_point: index,
                critical_multipliers: critical(f),
                residual: g.abs(),
                located: false,
            }
        }
    }
}

/// Illinois regula falsi on the arclength `s ∈ (0, ds)` from `a`, with test values
/// `g_a` at `a` and `g_b` at the end. Returns the point, its test value and Floquet data.
fn locate(
    corrector: &mut Corrector<'_, '_>,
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
        let (g, f) = evaluate(corrector, &x, omega, &a.tangent, test)?;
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
        None => hill(corrector.hb(), &x, omega)?,
    };
    Ok((x, omega, g, f))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(classify(&ns, 0, omega), BifurcationKind::NeimarkSacker);
        // An exponent at Im = Ω/2 (multiplier −1): period doubling.
        let pd = floquet(&[(0.0, 0.5), (-0.2, 0.5)]);
        assert_eq!(classify(&pd, 0, omega), BifurcationKind::PeriodDoubling);
        assert!(pd.multipliers[0].re < -0.999);
        // A real exponent (multiplier +1): the fold's own.
        let fold = floquet(&[(0.0, 0.0), (-0.2, 0.0)]);
        assert_eq!(classify(&fold, 0, omega), BifurcationKind::Fold);
        // Neutral exponents (rounding-level real parts) do not count as unstable.
        let neutral = floquet(&[(1e-16, 0.3), (1e-16, -0.3)]);
        assert_eq!(unstable_count(&neutral, omega), 0);
        assert_eq!(
            unstable_count(&floquet(&[(0.01, 0.3), (0.01, -0.3)]), omega),
            2
        );
        assert_eq!(critical(&fold).len(), 2);
    }
}

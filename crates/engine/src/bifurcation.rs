//! Detection and location of codimension-one bifurcations along a continued branch.
//!
//! Each kind has a test function that changes sign at the bifurcation:
//! - **fold** (limit point): `dΩ/ds`, the Ω-component of the unit tangent;
//! - **Neimark-Sacker**: the largest real part among Floquet exponents with
//!   `0 < |Im λ| < Ω/2` (a complex pair of multipliers crossing the unit circle);
//! - **period doubling**: the largest real part among exponents with `|Im λ| = Ω/2`
//!   (a real multiplier through −1).
//!
//! A sign change between two consecutive points is located by the Illinois variant of
//! regula falsi on the arclength `s` from the first point: each trial point is a
//! pseudo-arclength step of length `s` from it, corrected to the branch. Location stops
//! when the test function is below `1e-10` in scaled units or the bracket is below
//! `1e-9` of the step.

use num_complex::Complex;

use crate::continuation::{BranchPoint, Corrector};
use crate::stability::{hill, Floquet};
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

/// Width, as a fraction of Ω, of the band around `Im λ = 0` and `|Im λ| = Ω/2` that
/// separates real from complex exponents.
const IMAG_BAND: f64 = 1e-6;

fn complex_test(f: &Floquet, omega: f64) -> Option<f64> {
    f.exponents
        .iter()
        .filter(|l| l.im.abs() > IMAG_BAND * omega && l.im.abs() < (0.5 - IMAG_BAND) * omega)
        .map(|l| l.re / omega)
        .reduce(f64::max)
}

fn doubling_test(f: &Floquet, omega: f64) -> Option<f64> {
    f.exponents
        .iter()
        .filter(|l| l.im.abs() >= (0.5 - IMAG_BAND) * omega)
        .map(|l| l.re / omega)
        .reduce(f64::max)
}

fn critical(f: &Floquet) -> Vec<Complex<f64>> {
    let mut m = f.multipliers.clone();
    m.sort_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()));
    m.truncate(2.min(m.len()));
    m
}

/// Finds every sign change of the three test functions between consecutive points of a
/// branch (`floquet[i]` belongs to `points[i]`) and locates each.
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
                BifurcationKind::Fold,
            ));
        }
        for kind in [
            BifurcationKind::NeimarkSacker,
            BifurcationKind::PeriodDoubling,
        ] {
            let test = if kind == BifurcationKind::NeimarkSacker {
                complex_test
            } else {
                doubling_test
            };
            if let (Some(ga), Some(gb)) = (test(fa, a.omega), test(fb, b.omega)) {
                if ga * gb < 0.0 {
                    found.push(locate_or_bracket(corrector, i, a, b, fa, fb, kind));
                }
            }
        }
    }
    found
}

/// The located bifurcation, or, if location fails, the bracketing point nearer to it.
fn locate_or_bracket(
    corrector: &mut Corrector<'_, '_>,
    index: usize,
    a: &BranchPoint,
    b: &BranchPoint,
    fa: &Floquet,
    fb: &Floquet,
    kind: BifurcationKind,
) -> Bifurcation {
    locate(corrector, index, a, b, kind).unwrap_or_else(|_| {
        let value = |p: &BranchPoint, f: &Floquet| match kind {
            BifurcationKind::Fold => p.omega_slope(),
            BifurcationKind::NeimarkSacker => complex_test(f, p.omega).unwrap_or(f64::INFINITY),
            BifurcationKind::PeriodDoubling => doubling_test(f, p.omega).unwrap_or(f64::INFINITY),
        };
        let (ga, gb) = (value(a, fa), value(b, fb));
        let (p, f, g) = if ga.abs() <= gb.abs() {
            (a, fa, ga)
        } else {
            (b, fb, gb)
        };
        Bifurcation {
            kind,
            omega: p.omega,
            x: p.x.clone(),
            after_point: index,
            critical_multipliers: critical(f),
            residual: g.abs(),
            located: false,
        }
    })
}

/// Test function of `kind` at a converged point: `(value, Floquet)`.
fn evaluate(
    corrector: &mut Corrector<'_, '_>,
    x: &[f64],
    omega: f64,
    reference_tangent: &[f64],
    kind: BifurcationKind,
) -> Result<(f64, Floquet), EngineError> {
    let floquet = hill(corrector.hb(), x, omega)?;
    let value = match kind {
        BifurcationKind::Fold => *corrector
            .tangent(x, omega, reference_tangent)?
            .last()
            .unwrap_or(&0.0),
        BifurcationKind::NeimarkSacker => complex_test(&floquet, omega)
            .ok_or_else(|| EngineError::Diverged("complex pair lost while locating".into()))?,
        BifurcationKind::PeriodDoubling => doubling_test(&floquet, omega)
            .ok_or_else(|| EngineError::Diverged("multiplier -1 lost while locating".into()))?,
    };
    Ok((value, floquet))
}

fn locate(
    corrector: &mut Corrector<'_, '_>,
    index: usize,
    a: &BranchPoint,
    b: &BranchPoint,
    kind: BifurcationKind,
) -> Result<Bifurcation, EngineError> {
    let ds = b.step;
    let (mut s_lo, mut s_hi) = (0.0, ds);
    let (mut g_lo, _) = evaluate(corrector, &a.x, a.omega, &a.tangent, kind)?;
    let (mut g_hi, f_b) = evaluate(corrector, &b.x, b.omega, &a.tangent, kind)?;
    let mut best = (b.x.clone(), b.omega, g_hi, f_b);
    let mut side = 0i8;
    for _ in 0..60 {
        if (s_hi - s_lo).abs() < 1e-9 * ds || best.2.abs() < 1e-10 {
            break;
        }
        let s = (s_lo * g_hi - s_hi * g_lo) / (g_hi - g_lo);
        let s = if s.is_finite() && s > s_lo && s < s_hi {
            s
        } else {
            0.5 * (s_lo + s_hi)
        };
        let (x, omega, _) = corrector.step(&a.x, a.omega, &a.tangent, s)?;
        let (g, f) = evaluate(corrector, &x, omega, &a.tangent, kind)?;
        if g.abs() < best.2.abs() {
            best = (x, omega, g, f.clone());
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
    let (x, omega, g, f) = best;
    Ok(Bifurcation {
        kind,
        omega,
        x,
        after_point: index,
        critical_multipliers: critical(&f),
        residual: g.abs(),
        located: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floquet(exponents: &[(f64, f64)]) -> Floquet {
        let exponents: Vec<Complex<f64>> = exponents
            .iter()
            .map(|&(re, im)| Complex::new(re, im))
            .collect();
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
    fn test_functions_separate_the_three_kinds() {
        let omega = 1.0;
        // A complex pair crossing: Neimark-Sacker test changes sign, doubling test absent.
        let (a, b) = (
            floquet(&[(-0.01, 0.2), (-0.01, -0.2)]),
            floquet(&[(0.02, 0.21), (0.02, -0.21)]),
        );
        assert!(complex_test(&a, omega).unwrap() < 0.0 && complex_test(&b, omega).unwrap() > 0.0);
        assert!(doubling_test(&a, omega).is_none());
        // A pair at Im = Ω/2 (multiplier −1) crossing: doubling test changes sign.
        let (c, d) = (
            floquet(&[(-0.01, 0.5), (-0.3, 0.0)]),
            floquet(&[(0.01, -0.5), (-0.3, 0.0)]),
        );
        assert!(doubling_test(&c, omega).unwrap() < 0.0 && doubling_test(&d, omega).unwrap() > 0.0);
        assert!(complex_test(&c, omega).is_none());
        assert!(d.multipliers[0].re < -1.0);
        // Real exponents belong to neither: folds are found from the tangent.
        let e = floquet(&[(0.01, 0.0), (-0.2, 0.0)]);
        assert!(complex_test(&e, omega).is_none() && doubling_test(&e, omega).is_none());
        assert_eq!(critical(&e).len(), 2);
    }
}

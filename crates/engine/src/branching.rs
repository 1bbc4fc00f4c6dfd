//! Branch switching: the branch that crosses a continued one at a located branch point
//! (a real multiplier `+1` where `dΩ/ds` keeps its sign, [`crate::bifurcation`]).
//!
//! At a branch point `[∂R/∂X ∂R/∂Ω]` has a two-dimensional null space: the continued
//! branch's tangent and the crossing branch's ([`Corrector::null_direction`]). The
//! crossing branch is continued from the branch point along that direction. In a
//! symmetric system (an odd nonlinearity under `q(t) → −q(t + T/2)`) the crossing branch
//! is a symmetry-breaking pitchfork's: responses with even harmonics, whose two halves
//! are mirror images with the same amplitudes. A crossing branch that comes back to the
//! continued one at another of its branch points ends there
//! ([`Termination::Joined`]) and is traced once: its other half is the first half's
//! mirror image; otherwise both halves are traced and joined.

use crate::bifurcation::{Bifurcation, BifurcationKind};
use crate::continuation::{trace_from, Balance, Branch, BranchPoint, Corrector, Termination};
use crate::EngineError;

/// A branch crossing a continued branch at one of its branch points.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// Index of the branch point in the bifurcations it was traced from.
    pub from: usize,
    /// From the branch point (its first point) to where it ended; a
    /// [`Termination::Joined`] branch ends at the other branch point it reached.
    pub branch: Branch,
}

/// Scaled distance from a point of the continued branch within which the crossing
/// branch's first step counts as having stayed on it (no crossing branch found).
const ON_BRANCH: f64 = 1e-6;

/// The branches crossing `points` (a continued branch, `bifurcations` located on it with
/// `corrector`'s balance and options) at each located branch point, each traced with
/// `corrector`'s options; a branch point on a crossing branch already traced, or on one
/// of the `known` branches (found otherwise, e.g. by an isola search), is not traced
/// again. `on_point` sees every point traced.
pub fn crossing_branches<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    points: &[BranchPoint],
    bifurcations: &[Bifurcation],
    known: &[&[BranchPoint]],
    on_point: &mut impl FnMut(&BranchPoint),
) -> Result<Vec<Crossing>, EngineError> {
    let branch_points: Vec<usize> = (0..bifurcations.len())
        .filter(|&i| {
            bifurcations[i].kind == BifurcationKind::BranchPoint && bifurcations[i].located
        })
        .collect();
    let mut found: Vec<Crossing> = Vec::new();
    for &i in &branch_points {
        let b = &bifurcations[i];
        let traced =
            (found.iter().map(|c| c.branch.points.as_slice())).chain(known.iter().copied());
        if traced
            .into_iter()
            .any(|t| passes_through(corrector, t, &b.x, b.omega))
        {
            continue;
        }
        let Some(along) = points.get(b.after_point).map(|p| &p.tangent) else {
            continue;
        };
        let Ok(direction) = corrector.null_direction(&b.x, b.omega, along) else {
            continue;
        };
        let others: Vec<&Bifurcation> = (branch_points.iter())
            .filter(|&&j| j != i)
            .map(|&j| &bifurcations[j])
            .collect();
        let mut half = |corrector: &mut Corrector<'_, '_, B>, sign: f64| {
            let t: Vec<f64> = direction.iter().map(|v| sign * v).collect();
            let traced = trace_from(corrector, b.x.clone(), b.omega, t, on_point)?;
            Ok::<_, EngineError>(cut_at(corrector, traced, &others))
        };
        let forward = half(corrector, 1.0)?;
        if forward.points.len() < 2
            || passes_through(
                corrector,
                points,
                &forward.points[1].x,
                forward.points[1].omega,
            )
        {
            continue;
        }
        let branch = if matches!(
            forward.termination,
            Termination::Closed | Termination::Joined { .. }
        ) {
            forward
        } else {
            crate::isola::join(half(corrector, -1.0)?, forward)
        };
        found.push(Crossing { from: i, branch });
    }
    Ok(found)
}

/// `branch` ended at the first of `others` (branch points of the branch it crossed) that
/// it passes through, with that branch point as its last point; unchanged if none.
fn cut_at<B: Balance>(
    corrector: &Corrector<'_, '_, B>,
    mut branch: Branch,
    others: &[&Bifurcation],
) -> Branch {
    for j in 1..branch.points.len() {
        let segment = &branch.points[j - 1..=j];
        let Some(b) = others
            .iter()
            .find(|b| passes_through(corrector, segment, &b.x, b.omega))
        else {
            continue;
        };
        let last = &branch.points[j - 1];
        let end = BranchPoint {
            omega: b.omega,
            x: b.x.clone(),
            tangent: last.tangent.clone(),
            step: corrector.distance(&last.x, last.omega, &b.x, b.omega),
        };
        branch.points.truncate(j);
        branch.points.push(end);
        branch.termination = Termination::Joined { omega: b.omega };
        break;
    }
    branch
}

/// Whether the polyline through `points` passes through `(x, Ω)`: within a tenth of a
/// segment's length of it (and [`ON_BRANCH`]), in the scaled variables of the segment's
/// first point; the branch's curvature over one step is well below that.
fn passes_through<B: Balance>(
    corrector: &Corrector<'_, '_, B>,
    points: &[BranchPoint],
    x: &[f64],
    omega: f64,
) -> bool {
    points.windows(2).any(|w| {
        let (p, q) = (&w[0], &w[1]);
        let (sx, so) = corrector.scales(&p.x);
        let d = (p.x.iter().zip(&q.x).map(|(a, b)| (b - a) / sx))
            .chain(std::iter::once((q.omega - p.omega) / so));
        let u = (p.x.iter().zip(x).map(|(a, b)| (b - a) / sx))
            .chain(std::iter::once((omega - p.omega) / so));
        let (mut dd, mut ud, mut uu) = (0.0, 0.0, 0.0);
        for (d, u) in d.zip(u) {
            dd += d * d;
            ud += u * d;
            uu += u * u;
        }
        let t = if dd > 0.0 {
            (ud / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let distance = (uu - 2.0 * t * ud + t * t * dd).max(0.0).sqrt();
        distance <= 0.1 * dd.sqrt() + ON_BRANCH
    })
}

/// Whether a bifurcation located on a crossing branch is its own, not one of the crossed
/// branch's branch points it was traced from or ended at (reported there): those are the
/// branch points and folds (at a pitchfork the crossing branch turns in Ω) in its first
/// interval, or in its last when it [`Termination::Joined`] the crossed branch.
pub fn is_own(branch: &Branch, b: &Bifurcation) -> bool {
    let last = branch.points.len().saturating_sub(2);
    let joined = matches!(branch.termination, Termination::Joined { .. });
    let at_end = b.after_point == 0 || (joined && b.after_point == last);
    !(at_end && matches!(b.kind, BifurcationKind::BranchPoint | BifurcationKind::Fold))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bifurcation::detect_and_locate_with;
    use crate::continuation::{trace_branch, ContinuationOptions};
    use crate::stability::Floquet;
    use num_complex::Complex;

    /// `R(a, b, Ω) = (a − Ω, b (Ω − 1) − b³)`: the branch `b = 0` (with `a = Ω`) is
    /// crossed at `Ω = 1` by the pitchfork `b² = Ω − 1`; the "exponent" `∂R₁/∂b` is a
    /// real one through zero there.
    struct Pitchfork;

    impl Balance for Pitchfork {
        fn len(&self) -> usize {
            2
        }
        fn residual_scale(&self) -> f64 {
            1.0
        }
        fn residual(&mut self, x: &[f64], omega: f64, r: &mut [f64]) {
            r[0] = x[0] - omega;
            r[1] = x[1] * (omega - 1.0) - x[1].powi(3);
        }
        fn residual_jacobian(
            &mut self,
            x: &[f64],
            omega: f64,
            r: &mut [f64],
            jx: &mut [f64],
            jo: &mut [f64],
        ) {
            self.residual(x, omega, r);
            jx.copy_from_slice(&[1.0, 0.0, 0.0, omega - 1.0 - 3.0 * x[1] * x[1]]);
            jo.copy_from_slice(&[-1.0, x[1]]);
        }
        fn set_nonlinear_scale(&mut self, _: f64) {}
        fn linear_solution(&mut self, omega: f64) -> Result<Vec<f64>, EngineError> {
            Ok(vec![omega, 0.0])
        }
    }

    /// Floquet data with the one real exponent `∂R₁/∂b` (multiplier `e^{λT}`, `T = 2π/Ω`).
    fn floquet(x: &[f64], omega: f64) -> Floquet {
        let l = Complex::new(omega - 1.0 - 3.0 * x[1] * x[1], 0.0);
        Floquet {
            exponents: vec![l],
            multipliers: vec![(l * std::f64::consts::TAU / omega).exp()],
            stable: l.re < 0.0,
        }
    }

    #[test]
    fn the_pitchfork_is_located_and_its_crossing_branch_followed() {
        let options = ContinuationOptions {
            omega_start: 0.5,
            omega_end: 1.5,
            max_step: 0.05,
            ..Default::default()
        };
        let mut balance = Pitchfork;
        let main = trace_branch(&mut balance, options, |_| {}).unwrap();
        let f: Vec<Floquet> = main.points.iter().map(|p| floquet(&p.x, p.omega)).collect();
        let mut corrector = Corrector::new(&mut balance, options).unwrap();
        let found = detect_and_locate_with(&mut corrector, &main.points, &f, |_, x, w| {
            Ok(floquet(x, w))
        });
        assert_eq!(found.len(), 1, "{found:?}");
        let bp = &found[0];
        assert_eq!(bp.kind, BifurcationKind::BranchPoint);
        assert!(bp.located);
        assert!((bp.omega - 1.0).abs() < 1e-8, "{}", bp.omega);
        assert!((bp.critical_multipliers[0] - 1.0).norm() < 1e-6);
        let crossings =
            crossing_branches(&mut corrector, &main.points, &found, &[], &mut |_| {}).unwrap();
        assert_eq!(crossings.len(), 1);
        let branch = &crossings[0].branch;
        assert_eq!(branch.termination, Termination::Completed);
        // Known already (found by another search): not traced again.
        let again = crossing_branches(
            &mut corrector,
            &main.points,
            &found,
            &[&branch.points],
            &mut |_| {},
        )
        .unwrap();
        assert!(again.is_empty());
        // Both halves b = ±sqrt(Ω − 1), from Ω = 1.5 through the branch point and back.
        assert!(branch.points.len() > 10);
        assert!(branch.points.iter().any(|p| p.x[1] > 0.7));
        assert!(branch.points.iter().any(|p| p.x[1] < -0.7));
        for p in &branch.points {
            assert!((p.x[1] * p.x[1] - (p.omega - 1.0)).abs() < 1e-9, "{p:?}");
            assert!((p.x[0] - p.omega).abs() < 1e-9);
        }
    }

    #[test]
    fn a_crossing_branch_reaching_another_branch_point_ends_there() {
        // A crossing branch (drawn by hand) that reaches a second branch point at
        // Ω = 1.2 in its second segment: cut there, that point its last.
        let mut balance = Pitchfork;
        let corrector = Corrector::new(&mut balance, ContinuationOptions::default()).unwrap();
        let point = |omega: f64, b: f64| BranchPoint {
            omega,
            x: vec![omega, b],
            tangent: vec![0.0, 0.0, 1.0],
            step: 0.1,
        };
        let branch = Branch {
            points: vec![
                point(1.0, 0.0),
                point(1.1, 0.3),
                point(1.2, 0.0),
                point(1.3, -0.3),
            ],
            termination: Termination::Completed,
        };
        let other = Bifurcation {
            kind: BifurcationKind::BranchPoint,
            omega: 1.2,
            x: vec![1.2, 0.0],
            after_point: 5,
            critical_multipliers: vec![],
            residual: 0.0,
            located: true,
        };
        assert!(passes_through(
            &corrector,
            &branch.points,
            &other.x,
            other.omega
        ));
        assert!(!passes_through(
            &corrector,
            &branch.points,
            &[1.2, 0.1],
            1.2
        ));
        let cut = cut_at(&corrector, branch, &[&other]);
        assert_eq!(cut.termination, Termination::Joined { omega: 1.2 });
        assert_eq!(cut.points.len(), 3);
        assert_eq!(cut.points[2].x, other.x);
        let at = |after_point, kind| Bifurcation {
            after_point,
            kind,
            ..other.clone()
        };
        assert!(!is_own(&cut, &at(0, BifurcationKind::BranchPoint)));
        assert!(!is_own(&cut, &at(1, BifurcationKind::BranchPoint)));
        assert!(!is_own(&cut, &at(1, BifurcationKind::Fold)));
        assert!(is_own(&cut, &at(1, BifurcationKind::PeriodDoubling)));
        assert!(is_own(&cut, &at(0, BifurcationKind::NeimarkSacker)));
        // Inside the branch a branch point is its own.
        let longer = Branch {
            termination: Termination::Completed,
            ..cut.clone()
        };
        assert!(is_own(&longer, &at(1, BifurcationKind::BranchPoint)));
    }
}

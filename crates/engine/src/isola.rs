//! Detached branches: branches of periodic solutions that continuation from the main
//! branch never reaches. At each of a grid of probe frequencies a caller-supplied search
//! gives candidate solutions (every root of a polynomial balance, or deflated Newton,
//! [`crate::deflation`]); a candidate on no branch known so far (the main branch first,
//! then every branch traced from an earlier candidate) is continued in both directions.
//! A branch that closes on itself within the range is an isola ([`DetachedKind::Isola`]);
//! one that leaves the range at both of its ends (through either end of the range) is
//! the piece of a longer branch that lies inside it ([`DetachedKind::Open`]), joined
//! into one branch from its two halves. A detached branch whose Ω-extent lies between two
//! probes, or that no candidate reaches, is missed: the probe spacing and the search are
//! the resolution.

use crate::continuation::{trace_from, Branch, BranchPoint, Corrector, Termination};
use crate::frf::{analyse, FrequencyResponse, FrfOptions};
use crate::hb::HarmonicBalance;
use crate::system::MechanicalSystem;
use crate::EngineError;

/// Scaled distance below which a candidate is a known branch's solution.
const ON_BRANCH: f64 = 1e-5;

/// Newton iterations correcting an interpolated branch point onto a probe frequency.
const CORRECT_ITERATIONS: usize = 30;

/// Whether a detached branch is closed within the range or leaves it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetachedKind {
    /// Closed on itself within the range: an isola.
    Isola,
    /// Leaves the range (or stops) at its two ends: the part inside the range of a branch
    /// that goes on beyond it (an isola wider than the range, or a branch joining the main
    /// one outside it).
    Open,
}

/// A branch the main branch never reaches, with its stability and bifurcations.
#[derive(Debug, Clone)]
pub struct Detached {
    pub kind: DetachedKind,
    /// For [`DetachedKind::Open`]: the branch in order of its arclength, from one end to
    /// the other; `response.branch.termination` says how its last point ended.
    pub response: FrequencyResponse,
    /// How its first point ended: traced backwards from the candidate it was found from
    /// ([`Termination::Closed`] for an isola).
    pub start: Termination,
}

impl Detached {
    /// Whether the whole branch inside the range was traced: an isola, or an open branch
    /// whose two ends both reached an end of the range.
    pub fn is_complete(&self) -> bool {
        let at_range = |t: &Termination| {
            matches!(
                t,
                Termination::Completed | Termination::LeftRange { .. } | Termination::Closed
            )
        };
        at_range(&self.start) && at_range(&self.response.branch.termination)
    }
}

/// The isolas of `system` over the range of `options`: the closed branches of
/// [`detached_from`].
pub fn isolas_from(
    system: &MechanicalSystem,
    options: &FrfOptions,
    main: &FrequencyResponse,
    probes: usize,
    candidates: impl FnMut(
        &mut Corrector<'_, '_>,
        f64,
        &[Vec<f64>],
    ) -> Result<Vec<Vec<f64>>, EngineError>,
) -> Result<Vec<FrequencyResponse>, EngineError> {
    Ok(detached_from(system, options, main, probes, candidates)?
        .into_iter()
        .filter(|d| d.kind == DetachedKind::Isola)
        .map(|d| d.response)
        .collect())
}

/// The branches of `system` over the range of `options` that the main branch `main`
/// (computed with the same options) does not reach, with `probes` frequencies evenly
/// spaced inside the range: isolas and branches that leave the range (module docs).
/// `candidates(corrector, Ω, known)` returns converged solutions at `Ω`, given the known
/// branches' solutions there.
pub fn detached_from(
    system: &MechanicalSystem,
    options: &FrfOptions,
    main: &FrequencyResponse,
    probes: usize,
    mut candidates: impl FnMut(
        &mut Corrector<'_, '_>,
        f64,
        &[Vec<f64>],
    ) -> Result<Vec<Vec<f64>>, EngineError>,
) -> Result<Vec<Detached>, EngineError> {
    if probes == 0 {
        return Err(EngineError::InvalidInput(
            "probes: at least one probe frequency".into(),
        ));
    }
    let mut hb = HarmonicBalance::new(system, options.hb)?;
    if main.harmonics != options.hb.harmonics || main.points().iter().any(|p| p.x.len() != hb.len())
    {
        return Err(EngineError::InvalidInput(
            "main branch: not computed with these options for this system".into(),
        ));
    }
    let (a, b) = (
        options.continuation.omega_start,
        options.continuation.omega_end,
    );
    let mut known: Vec<Vec<BranchPoint>> = vec![main.points().to_vec()];
    let mut found_branches: Vec<(DetachedKind, Branch, Termination)> = Vec::new();
    {
        let mut corrector = Corrector::new(&mut hb, options.continuation)?;
        for k in 1..=probes {
            crate::interrupt::check()?;
            let omega = a + (b - a) * k as f64 / (probes + 1) as f64;
            let mut at_probe: Vec<Vec<f64>> = Vec::new();
            for branch in &known {
                crossings(&mut corrector, branch, omega, &mut at_probe);
            }
            let found = candidates(&mut corrector, omega, &at_probe)?;
            let traced_before = known.len();
            for x in found {
                // On a branch known before this probe, or traced from an earlier candidate
                // of it: not traced again.
                let mut here = at_probe.clone();
                for branch in &known[traced_before..] {
                    crossings(&mut corrector, branch, omega, &mut here);
                }
                if here
                    .iter()
                    .any(|y| corrector.distance(y, omega, &x, omega) < ON_BRANCH)
                {
                    continue;
                }
                let mut seed = vec![0.0; x.len() + 1];
                seed[x.len()] = 1.0;
                let Ok(t) = corrector.tangent(&x, omega, &seed) else {
                    continue;
                };
                let back: Vec<f64> = t.iter().map(|v| -v).collect();
                let forward = trace_from(&mut corrector, x.clone(), omega, t, &mut |_| {})?;
                let mut points = forward.points.clone();
                if forward.termination == Termination::Closed {
                    // The closing segment, back to the first point, is part of the curve.
                    points.push(points[0].clone());
                    known.push(points);
                    found_branches.push((DetachedKind::Isola, forward, Termination::Closed));
                    continue;
                }
                let backward = trace_from(&mut corrector, x, omega, back, &mut |_| {})?;
                let start = backward.termination.clone();
                let joined = join(backward, forward);
                known.push(joined.points.clone());
                found_branches.push((DetachedKind::Open, joined, start));
            }
        }
    }
    found_branches
        .into_iter()
        .map(|(kind, branch, start)| {
            Ok(Detached {
                kind,
                response: analyse(&mut hb, options, branch)?,
                start,
            })
        })
        .collect()
}

/// One branch from the two halves traced from the same first point in opposite
/// directions: `backward` reversed (its tangents turned round, each step moved to the
/// point it leads to), then `forward`, whose termination the branch keeps.
pub(crate) fn join(backward: Branch, forward: Branch) -> Branch {
    let back = backward.points;
    let mut points: Vec<BranchPoint> = Vec::with_capacity(back.len() + forward.points.len());
    for i in (1..back.len()).rev() {
        let q = &back[i];
        points.push(BranchPoint {
            omega: q.omega,
            x: q.x.clone(),
            tangent: q.tangent.iter().map(|v| -v).collect(),
            step: back.get(i + 1).map_or(0.0, |next| next.step),
        });
    }
    let mut rest = forward.points.into_iter();
    if let Some(mut first) = rest.next() {
        first.step = back.get(1).map_or(0.0, |next| next.step);
        points.push(first);
    }
    points.extend(rest);
    Branch {
        points,
        termination: forward.termination,
    }
}

/// Appends to `out` the solutions of `branch` at `omega`: each segment crossing `omega`,
/// interpolated and corrected there by Newton (segments whose correction fails, or lands
/// on a solution already in `out`, add nothing).
pub fn crossings(
    corrector: &mut Corrector<'_, '_>,
    branch: &[BranchPoint],
    omega: f64,
    out: &mut Vec<Vec<f64>>,
) {
    for w in branch.windows(2) {
        let (lo, hi) = (w[0].omega.min(w[1].omega), w[0].omega.max(w[1].omega));
        if !(lo <= omega && omega <= hi) || hi == lo {
            continue;
        }
        let f = (omega - w[0].omega) / (w[1].omega - w[0].omega);
        let mut y: Vec<f64> = w[0]
            .x
            .iter()
            .zip(&w[1].x)
            .map(|(a, b)| a + f * (b - a))
            .collect();
        if corrector
            .solve_fixed_omega(&mut y, omega, CORRECT_ITERATIONS)
            .is_ok()
            && !out
                .iter()
                .any(|z| corrector.distance(z, omega, &y, omega) < 1e-6)
        {
            out.push(y);
        }
    }
}

/// Whether `x` at `Ω` is one of the branch's solutions there, within the scaled
/// distance `same` ([`crossings`]).
pub fn on_branch(
    corrector: &mut Corrector<'_, '_>,
    branch: &[BranchPoint],
    x: &[f64],
    omega: f64,
    same: f64,
) -> bool {
    let mut at = Vec::new();
    crossings(corrector, branch, omega, &mut at);
    at.iter()
        .any(|y| corrector.distance(x, omega, y, omega) < same)
}

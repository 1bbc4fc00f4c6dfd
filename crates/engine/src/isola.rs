//! Isolas: closed branches of periodic solutions that continuation from the main branch
//! never reaches. At each of a grid of probe frequencies a caller-supplied search gives
//! candidate solutions (every root of a polynomial balance, or deflated Newton,
//! [`crate::deflation`]); a candidate on no branch known so far (the main branch first,
//! then every branch traced from an earlier candidate) is continued, and a branch that
//! closes on itself within the range is an isola. An isola whose Ω-extent lies between two
//! probes, or that no candidate reaches, is missed: the probe spacing and the search are
//! the resolution. Detached branches that leave the range are not isolas within it and
//! are not returned.

use crate::continuation::{trace_from, Branch, BranchPoint, Corrector, Termination};
use crate::frf::{analyse, FrequencyResponse, FrfOptions};
use crate::hb::HarmonicBalance;
use crate::system::MechanicalSystem;
use crate::EngineError;

/// Scaled distance below which a candidate is a known branch's solution.
const ON_BRANCH: f64 = 1e-5;

/// Newton iterations correcting an interpolated branch point onto a probe frequency.
const CORRECT_ITERATIONS: usize = 30;

/// The isolas of `system` over the range of `options`, with `probes` frequencies evenly
/// spaced inside it; `main` is the main branch computed with the same options.
/// `candidates(corrector, Ω, known)` returns converged solutions at `Ω`, given the known
/// branches' solutions there. Each isola comes with its stability and bifurcations.
pub fn isolas_from(
    system: &MechanicalSystem,
    options: &FrfOptions,
    main: &FrequencyResponse,
    probes: usize,
    mut candidates: impl FnMut(
        &mut Corrector<'_, '_>,
        f64,
        &[Vec<f64>],
    ) -> Result<Vec<Vec<f64>>, EngineError>,
) -> Result<Vec<FrequencyResponse>, EngineError> {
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
    let mut closed: Vec<Branch> = Vec::new();
    {
        let mut corrector = Corrector::new(&mut hb, options.continuation)?;
        for k in 1..=probes {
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
                let branch = trace_from(&mut corrector, x, omega, t, &mut |_| {})?;
                let mut points = branch.points.clone();
                if branch.termination == Termination::Closed {
                    // The closing segment, back to the first point, is part of the curve.
                    points.push(points[0].clone());
                    closed.push(branch);
                }
                known.push(points);
            }
        }
    }
    closed
        .into_iter()
        .map(|branch| analyse(&mut hb, options, branch))
        .collect()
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

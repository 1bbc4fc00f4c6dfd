//! Isolas of the PPF system: closed branches of periodic solutions that continuation from
//! the main branch never reaches (section 2.4 attributes the LPPF's sudden detuning to one).
//!
//! At each of a grid of probe frequencies every solution of the one-term balance is found
//! from its polynomial ([`crate::one_term`]), refined to the full H-harmonic solution by
//! Newton, and compared with the solutions of the branches already known at that
//! frequency (main branch first). A solution on none of them is continued; if the branch
//! closes on itself within the range it is an isola. An isola whose Ω-extent lies between
//! two probes is missed: the probe spacing is the resolution, and the one-term balance
//! must have a solution near the isola (true while higher harmonics stay small).

use nppf_engine::continuation::{trace_from, BranchPoint, Corrector, Termination};
use nppf_engine::frf::{analyse, FrequencyResponse, FrfOptions};
use nppf_engine::hb::HarmonicBalance;
use nppf_engine::EngineError;

use crate::model::Normalised;
use crate::one_term::{all_solutions, to_coefficients};
use crate::system::{normalised_system, Control};

/// Relative distance below which two harmonic-balance solutions are the same.
const SAME: f64 = 1e-6;

/// The isolas of `p` over the options' range, given the main branch `main` computed with
/// the same options; `probes` frequencies are tried, evenly spaced inside the range.
pub fn isolas(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    main: &FrequencyResponse,
    probes: usize,
) -> Result<Vec<FrequencyResponse>, EngineError> {
    let sys = normalised_system(p, control)?;
    let mut hb = HarmonicBalance::new(&sys, options.hb)?;
    let (a, b) = (
        options.continuation.omega_start,
        options.continuation.omega_end,
    );
    let mut known: Vec<Vec<BranchPoint>> = vec![main.points().to_vec()];
    let mut closed = Vec::new();
    for k in 1..=probes {
        let omega = a + (b - a) * k as f64 / (probes + 1) as f64;
        for (y1, y2) in all_solutions(p, control, omega) {
            let mut x = to_coefficients(y1, y2, control, options.hb.harmonics);
            let mut corrector = Corrector::new(&mut hb, options.continuation)?;
            if corrector.solve_fixed_omega(&mut x, omega, 30).is_err() {
                continue;
            }
            if known
                .iter()
                .any(|branch| on_branch(&mut corrector, branch, &x, omega, SAME))
            {
                continue;
            }
            let mut seed = vec![0.0; x.len() + 1];
            seed[x.len()] = 1.0;
            let Ok(t) = corrector.tangent(&x, omega, &seed) else {
                continue;
            };
            let branch = trace_from(&mut corrector, x, omega, t, &mut |_| {})?;
            known.push(branch.points.clone());
            if branch.termination == Termination::Closed {
                closed.push(branch);
            }
        }
    }
    closed
        .into_iter()
        .map(|branch| analyse(&mut hb, options, branch))
        .collect()
}

/// Whether `x` at `Ω` is one of the branch's solutions there (within the relative
/// distance `same`): each segment of the branch that crosses `Ω` is interpolated and
/// corrected at `Ω`, and compared with `x`.
pub(crate) fn on_branch(
    corrector: &mut Corrector<'_, '_>,
    branch: &[BranchPoint],
    x: &[f64],
    omega: f64,
    same: f64,
) -> bool {
    branch.windows(2).any(|w| {
        let (lo, hi) = (w[0].omega.min(w[1].omega), w[0].omega.max(w[1].omega));
        if !(lo <= omega && omega <= hi) || hi == lo {
            return false;
        }
        let f = (omega - w[0].omega) / (w[1].omega - w[0].omega);
        let mut y: Vec<f64> = w[0]
            .x
            .iter()
            .zip(&w[1].x)
            .map(|(a, b)| a + f * (b - a))
            .collect();
        corrector.solve_fixed_omega(&mut y, omega, 30).is_ok()
            && corrector.distance(x, omega, &y, omega) < same
    })
}

//! Isolas of the PPF system: closed branches of periodic solutions that continuation from
//! the main branch never reaches (section 2.4 attributes the LPPF's sudden detuning to one).
//!
//! At each of a grid of probe frequencies every solution of the one-term balance is found
//! from its polynomial ([`crate::one_term`]), refined to the full H-harmonic solution by
//! Newton, and compared with the solutions of the branches already known at that
//! frequency (main branch first). A solution on none of them is continued both ways; if the
//! branch closes on itself within the range it is an isola, otherwise it is the part
//! inside the range of a detached branch that goes on beyond it ([`detached`]: both
//! kinds). A branch whose Ω-extent lies between two probes is missed: the probe spacing is
//! the resolution, and the one-term balance must have a solution near the branch (true
//! while higher harmonics stay small).

use nppf_engine::frf::{FrequencyResponse, FrfOptions};
use nppf_engine::isola::{detached_from, Detached, DetachedKind};
use nppf_engine::EngineError;

use crate::model::Normalised;
use crate::one_term::{all_solutions, to_coefficients};
use crate::system::{normalised_system, Control};

/// Newton iterations refining a one-term solution to the H-harmonic one.
const REFINE_ITERATIONS: usize = 30;

/// The isolas of `p` over the options' range, given the main branch `main` computed with
/// the same options; `probes` frequencies are tried, evenly spaced inside the range: the
/// closed branches of [`detached`].
pub fn isolas(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    main: &FrequencyResponse,
    probes: usize,
) -> Result<Vec<FrequencyResponse>, EngineError> {
    Ok(detached(p, control, options, main, probes)?
        .into_iter()
        .filter(|d| d.kind == DetachedKind::Isola)
        .map(|d| d.response)
        .collect())
}

/// Every branch of `p` over the options' range that the main branch `main` (computed with
/// the same options) does not reach: isolas and branches that leave the range
/// ([`nppf_engine::isola::detached_from`] with every one-term solution as a candidate, at
/// `probes` frequencies evenly spaced inside the range).
pub fn detached(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    main: &FrequencyResponse,
    probes: usize,
) -> Result<Vec<Detached>, EngineError> {
    let sys = normalised_system(p, control)?;
    let h = options.hb.harmonics;
    detached_from(&sys, options, main, probes, |corrector, omega, _| {
        Ok(all_solutions(p, control, omega)
            .into_iter()
            .filter_map(|(y1, y2)| {
                let mut x = to_coefficients(y1, y2, control, h);
                corrector
                    .solve_fixed_omega(&mut x, omega, REFINE_ITERATIONS)
                    .is_ok()
                    .then_some(x)
            })
            .collect())
    })
}

//! A frequency response in one call: continuation, Hill stability at every point, and
//! located bifurcations.

use crate::bifurcation::{detect_and_locate, Bifurcation};
use crate::continuation::{trace_branch, Branch, BranchPoint, ContinuationOptions, Corrector};
use crate::hb::{HarmonicBalance, HbOptions};
use crate::stability::{hill, Floquet};
use crate::system::MechanicalSystem;
use crate::EngineError;

/// What to compute besides the branch itself.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrfOptions {
    pub hb: HbOptions,
    pub continuation: ContinuationOptions,
    /// Skip Hill's method (and so bifurcation detection) for a faster, bare branch.
    pub skip_stability: bool,
}

/// A continued branch with its stability and bifurcations.
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    pub harmonics: usize,
    pub branch: Branch,
    /// Floquet data per point (empty when stability was skipped).
    pub floquet: Vec<Floquet>,
    pub bifurcations: Vec<Bifurcation>,
}

impl FrequencyResponse {
    pub fn points(&self) -> &[BranchPoint] {
        &self.branch.points
    }
    /// Stability of point `i`, if computed.
    pub fn stable(&self, i: usize) -> Option<bool> {
        self.floquet.get(i).map(|f| f.stable)
    }
}

/// Continues the response of `system` over the frequency range, then (unless skipped)
/// computes Hill stability at every point and locates folds, Neimark-Sacker and
/// period-doubling bifurcations. `on_point` sees each branch point as it is accepted.
pub fn frequency_response(
    system: &MechanicalSystem,
    options: &FrfOptions,
    on_point: impl FnMut(&BranchPoint),
) -> Result<FrequencyResponse, EngineError> {
    let mut hb = HarmonicBalance::new(system, options.hb)?;
    let branch = trace_branch(&mut hb, options.continuation, on_point)?;
    if options.skip_stability {
        return Ok(FrequencyResponse {
            harmonics: options.hb.harmonics,
            branch,
            floquet: vec![],
            bifurcations: vec![],
        });
    }
    let floquet = branch
        .points
        .iter()
        .map(|p| hill(&mut hb, &p.x, p.omega))
        .collect::<Result<Vec<_>, _>>()?;
    let mut corrector = Corrector::new(&mut hb, options.continuation)?;
    let bifurcations = detect_and_locate(&mut corrector, &branch.points, &floquet);
    Ok(FrequencyResponse {
        harmonics: options.hb.harmonics,
        branch,
        floquet,
        bifurcations,
    })
}

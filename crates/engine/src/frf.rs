//! A frequency response in one call: continuation, stability at every point, and
//! located bifurcations.

use crate::bifurcation::{detect_and_locate_with, Bifurcation, BifurcationKind};
use crate::branching::{crossing_branches, is_own};
use crate::continuation::{
    trace_branch, Balance, Branch, BranchPoint, ContinuationOptions, Corrector,
};
use crate::hb::{HarmonicBalance, HbOptions};
use crate::stability::{Floquet, StabilityMethod};
use crate::system::MechanicalSystem;
use crate::EngineError;

/// What to compute besides the branch itself.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrfOptions {
    pub hb: HbOptions,
    pub continuation: ContinuationOptions,
    /// Skip the stability (and so bifurcation detection) for a faster, bare branch.
    pub skip_stability: bool,
    /// How the stability is computed (by default the monodromy matrix where it applies).
    pub stability: StabilityMethod,
}

impl FrfOptions {
    /// `harmonics` harmonics (the default time sampling), continued from `omega[0]` to
    /// `omega[1]` with the default steps, with the stability of every point by the default
    /// method.
    pub fn over(harmonics: usize, omega: [f64; 2]) -> Self {
        Self {
            hb: HbOptions {
                harmonics,
                time_samples: None,
            },
            continuation: ContinuationOptions {
                omega_start: omega[0],
                omega_end: omega[1],
                ..Default::default()
            },
            ..Default::default()
        }
    }
}

/// A continued branch with its stability and bifurcations.
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    pub harmonics: usize,
    pub branch: Branch,
    /// The method the stability was computed by ([`StabilityMethod::Hill`] or
    /// [`StabilityMethod::Monodromy`]; see [`analyse`]).
    pub stability: StabilityMethod,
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
/// computes the stability of every point (by `options.stability`) and locates folds,
/// Neimark-Sacker and period-doubling bifurcations. `on_point` sees each branch point as
/// it is accepted.
pub fn frequency_response(
    system: &MechanicalSystem,
    options: &FrfOptions,
    on_point: impl FnMut(&BranchPoint),
) -> Result<FrequencyResponse, EngineError> {
    let mut hb = HarmonicBalance::new(system, options.hb)?;
    let branch = trace_branch(&mut hb, options.continuation, on_point)?;
    analyse(&mut hb, options, branch)
}

/// The stability of every point of a continued branch (by `options.stability`, also at
/// the trial points that locate a bifurcation) and its located bifurcations, unless
/// `options.skip_stability`.
///
/// With [`StabilityMethod::Auto`] the monodromy matrix is used (where
/// [`StabilityMethod::resolve`] picks it, for the branch's lowest Ω) unless it fails at a
/// point or a located fold has no multiplier within [`FOLD_MULTIPLIER_TOLERANCE`] of `+1`;
/// then the whole branch is analysed again by Hill's method. At a fold of the balance the
/// exact solution has a multiplier `+1`; Hill's method finds it there by construction (its
/// matrix at `λ = 0` is the balance's singular Jacobian), the monodromy along the orbit
/// only when the balance resolves the orbit (enough harmonics). Otherwise the two disagree
/// on the stability of the points next to the fold, and Hill's agrees with the branch drawn.
pub fn analyse(
    hb: &mut HarmonicBalance<'_>,
    options: &FrfOptions,
    branch: Branch,
) -> Result<FrequencyResponse, EngineError> {
    let slowest = (branch.points.iter())
        .map(|p| p.omega)
        .fold(f64::INFINITY, f64::min);
    let method = options
        .stability
        .resolve(hb.system(), options.hb.harmonics, slowest);
    if options.skip_stability {
        return Ok(FrequencyResponse {
            harmonics: options.hb.harmonics,
            branch,
            stability: method,
            floquet: vec![],
            bifurcations: vec![],
        });
    }
    let may_fall_back =
        options.stability == StabilityMethod::Auto && method == StabilityMethod::Monodromy;
    let (method, (floquet, bifurcations)) = match stability_along(hb, options, &branch, method) {
        Ok((f, b)) if !may_fall_back || b.iter().all(fold_has_multiplier_one) => (method, (f, b)),
        Err(e) if !may_fall_back || e == EngineError::Interrupted => return Err(e),
        _ => (
            StabilityMethod::Hill,
            stability_along(hb, options, &branch, StabilityMethod::Hill)?,
        ),
    };
    Ok(FrequencyResponse {
        harmonics: options.hb.harmonics,
        branch,
        stability: method,
        floquet,
        bifurcations,
    })
}

/// The branches crossing `response` (computed for `system` with `options`) at its located
/// branch points ([`crate::branching`]), each with its stability and bifurcations (those
/// of the crossed branch's branch points left out), and the index of the branch point
/// in `response.bifurcations` it was traced from; a branch point on one of the `known`
/// branches is not traced again. `on_point` sees every point traced. The stability is computed by the method `response`'s was (the one that located the
/// branch point: the monodromy of a truncated balance's orbit puts the crossing branch's
/// multiplier `+1` a little off the branch point, Hill's method exactly on it).
pub fn crossing_responses(
    system: &MechanicalSystem,
    options: &FrfOptions,
    response: &FrequencyResponse,
    known: &[&[BranchPoint]],
    mut on_point: impl FnMut(&BranchPoint),
) -> Result<Vec<(usize, FrequencyResponse)>, EngineError> {
    if !(response.bifurcations.iter()).any(|b| b.kind == BifurcationKind::BranchPoint) {
        return Ok(Vec::new());
    }
    let options = &FrfOptions {
        stability: response.stability,
        ..*options
    };
    let mut hb = HarmonicBalance::new(system, options.hb)?;
    let crossings = {
        let mut corrector = Corrector::new(&mut hb, options.continuation)?;
        crossing_branches(
            &mut corrector,
            response.points(),
            &response.bifurcations,
            known,
            &mut on_point,
        )?
    };
    crossings
        .into_iter()
        .map(|c| {
            let mut r = analyse(&mut hb, options, c.branch)?;
            let branch = &r.branch;
            r.bifurcations.retain(|b| is_own(branch, b));
            Ok((c.from, r))
        })
        .collect()
}

/// `|μ − 1|` within which a located fold's critical multiplier counts as the fold's `+1`
/// (see [`analyse`]). On the paper's systems the monodromy's `|μ − 1|` at a fold is 1e-9
/// to 5e-4 at H = 5 (the largest at the high-amplitude folds near Ω = 2), 4e-8 at H = 9,
/// but 5e-3 to 6e-2 at H = 3 and 0.6 to 0.7 at H = 1. Within 1e-3 the stability of the
/// branch points can differ from Hill's only within about 1e-3 of the fold in arclength.
pub const FOLD_MULTIPLIER_TOLERANCE: f64 = 1e-3;

/// Whether `b`, if a located fold, has a critical multiplier within
/// [`FOLD_MULTIPLIER_TOLERANCE`] of `+1` (anything else: true).
pub fn fold_has_multiplier_one(b: &Bifurcation) -> bool {
    b.kind != BifurcationKind::Fold
        || !b.located
        || b.critical_multipliers
            .iter()
            .any(|m| (m - 1.0).norm() < FOLD_MULTIPLIER_TOLERANCE)
}

/// The Floquet data of every point of `branch` by `method` and the located bifurcations.
fn stability_along(
    hb: &mut HarmonicBalance<'_>,
    options: &FrfOptions,
    branch: &Branch,
    method: StabilityMethod,
) -> Result<(Vec<Floquet>, Vec<Bifurcation>), EngineError> {
    let floquet = branch
        .points
        .iter()
        .map(|p| {
            crate::interrupt::check()?;
            method.floquet(hb, &p.x, p.omega)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut corrector = Corrector::new(hb, options.continuation)?;
    let bifurcations =
        detect_and_locate_with(&mut corrector, &branch.points, &floquet, |hb, x, omega| {
            method.floquet(hb, x, omega)
        });
    Ok((floquet, bifurcations))
}

/// A local maximum of a response measure along a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Peak {
    pub omega: f64,
    pub amplitude: f64,
    pub x: Vec<f64>,
    /// Index of the branch point nearest the peak.
    pub near_point: usize,
}

/// The local maxima of `measure(x)` along the branch of `response`, each refined by a
/// golden-section search on the arclength between its two neighbouring points (every
/// trial point corrected to the branch), so a peak is not limited to the sampled points.
/// `system` and `options` must be those the response was computed with.
pub fn peaks(
    system: &MechanicalSystem,
    options: &FrfOptions,
    response: &FrequencyResponse,
    measure: impl Fn(&[f64]) -> f64,
) -> Result<Vec<Peak>, EngineError> {
    let pts = response.points();
    let values: Vec<f64> = pts.iter().map(|p| measure(&p.x)).collect();
    let mut hb = HarmonicBalance::new(system, options.hb)?;
    let mut corrector = Corrector::new(&mut hb, options.continuation)?;
    Ok(refine_peaks(&mut corrector, pts, &values, |_, x, _| {
        Some(measure(x))
    }))
}

/// The local maxima of `values` (a measure at each of `points`, a continued branch), each
/// refined by a golden-section search on the arclength between its two neighbouring
/// points, every trial point corrected to the branch by `corrector`;
/// `measure(balance, x, Ω)` is the measure of a trial point (`None`: not evaluable).
pub fn refine_peaks<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    points: &[BranchPoint],
    values: &[f64],
    mut measure: impl FnMut(&mut B, &[f64], f64) -> Option<f64>,
) -> Vec<Peak> {
    let pts = points;
    let mut found = Vec::new();
    for i in 1..pts.len().saturating_sub(1) {
        if !(values[i] > values[i - 1] && values[i] >= values[i + 1]) {
            continue;
        }
        let from = &pts[i - 1];
        let (mut lo, mut hi) = (0.0, pts[i].step + pts[i + 1].step);
        let mut best = Peak {
            omega: pts[i].omega,
            amplitude: values[i],
            x: pts[i].x.clone(),
            near_point: i,
        };
        let mut eval = |s: f64, best: &mut Peak| -> f64 {
            let Ok((x, omega, _)) = corrector.step(&from.x, from.omega, &from.tangent, s) else {
                return f64::NEG_INFINITY;
            };
            let Some(v) = measure(corrector.hb(), &x, omega) else {
                return f64::NEG_INFINITY;
            };
            if v > best.amplitude {
                *best = Peak {
                    omega,
                    amplitude: v,
                    x,
                    near_point: i,
                };
            }
            v
        };
        const GOLD: f64 = 0.618_033_988_749_894_8;
        let (mut a, mut b) = (hi - GOLD * (hi - lo), lo + GOLD * (hi - lo));
        let (mut fa, mut fb) = (eval(a, &mut best), eval(b, &mut best));
        for _ in 0..30 {
            if fa > fb {
                hi = b;
                (b, fb) = (a, fa);
                a = hi - GOLD * (hi - lo);
                fa = eval(a, &mut best);
            } else {
                lo = a;
                (a, fa) = (b, fb);
                b = lo + GOLD * (hi - lo);
                fb = eval(b, &mut best);
            }
        }
        found.push(best);
    }
    found
}

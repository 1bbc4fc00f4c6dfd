//! Where the isola of the PPF system is born and where it merges with the main branch, as
//! δ grows, and the folds of both in the (Ω, δ) plane.
//!
//! The fold locus is sampled: at each δ of a grid the main branch and its isolas
//! ([`crate::isola::isolas`]) are continued and their located folds collected (not a
//! continuation of the fold condition in two parameters). The isola's birth is the first δ
//! at which an isola is found, its merge the first δ after that at which it is gone while
//! the main branch's maximum jumps up to the isola's level; both are refined by bisection
//! on δ between the grid points (to `1e-6`). An isola narrower than the probe spacing of
//! [`crate::isola::isolas`] is found late, so the birth is an upper bound at that
//! resolution.

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::frf::{frequency_response, FrequencyResponse, FrfOptions};
use nppf_engine::hb::max_abs;
use nppf_engine::EngineError;

use crate::isola::isolas;
use crate::model::Normalised;
use crate::system::{normalised_system, Control};

/// One point of a bifurcation locus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldPoint {
    pub omega: f64,
    pub delta: f64,
    /// `max |y1|` at the fold.
    pub amplitude: f64,
}

/// The result of [`loci`].
#[derive(Debug, Clone, PartialEq)]
pub struct Loci {
    pub isola_birth_delta: Option<f64>,
    pub isola_merge_delta: Option<f64>,
    pub fold_locus: Vec<FoldPoint>,
    /// The Neimark-Sacker points found the same way.
    pub neimark_sacker_locus: Vec<FoldPoint>,
}

/// What one δ gives: the main branch's maximum, the isolas' largest response (0 if none)
/// and the folds.
struct AtDelta {
    main_max: f64,
    isola_max: f64,
    folds: Vec<FoldPoint>,
    neimark_sacker: Vec<FoldPoint>,
}

fn at_delta(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    delta: f64,
) -> Result<AtDelta, EngineError> {
    let q = Normalised { delta, ..*p };
    let sys = normalised_system(&q, control)?;
    let h = options.hb.harmonics;
    let y1 = |x: &[f64]| max_abs(x, sys.dofs(), h, 0);
    let main = frequency_response(&sys, options, |_| {})?;
    let detached = isolas(&q, control, options, &main, 60)?;
    let top = |r: &FrequencyResponse| r.points().iter().map(|pt| y1(&pt.x)).fold(0.0, f64::max);
    let points = |kind: BifurcationKind| -> Vec<FoldPoint> {
        std::iter::once(&main)
            .chain(&detached)
            .flat_map(|r| r.bifurcations.iter().filter(move |b| b.kind == kind))
            .map(|b| FoldPoint {
                omega: b.omega,
                delta,
                amplitude: y1(&b.x),
            })
            .collect()
    };
    Ok(AtDelta {
        main_max: top(&main),
        isola_max: detached.iter().map(top).fold(0.0, f64::max),
        folds: points(BifurcationKind::Fold),
        neimark_sacker: points(BifurcationKind::NeimarkSacker),
    })
}

/// Bisection on δ in `(lo, hi)` for the change of `test`, which is false at `lo` and
/// true at `hi`.
fn refine(
    mut lo: f64,
    mut hi: f64,
    mut test: impl FnMut(f64) -> Result<bool, EngineError>,
) -> Result<f64, EngineError> {
    while hi - lo > 1e-6 {
        let mid = 0.5 * (lo + hi);
        if test(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The loci of `p` (its δ is ignored) for δ on `deltas` (increasing).
pub fn loci(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    deltas: &[f64],
) -> Result<Loci, EngineError> {
    let mut fold_locus = Vec::new();
    let mut neimark_sacker_locus = Vec::new();
    let mut results = Vec::with_capacity(deltas.len());
    for &delta in deltas {
        let r = at_delta(p, control, options, delta)?;
        fold_locus.extend(r.folds.iter().copied());
        neimark_sacker_locus.extend(r.neimark_sacker.iter().copied());
        results.push(r);
    }
    let has_isola =
        |d: f64| Ok::<bool, EngineError>(at_delta(p, control, options, d)?.isola_max > 0.0);
    let born = (0..deltas.len()).find(|&i| results[i].isola_max > 0.0);
    let isola_birth_delta = match born {
        Some(0) => Some(deltas[0]),
        Some(i) => Some(refine(deltas[i - 1], deltas[i], has_isola)?),
        None => None,
    };
    let merged = born.and_then(|b| {
        (b + 1..deltas.len()).find(|&i| {
            let (before, after) = (&results[i - 1], &results[i]);
            after.isola_max == 0.0
                && after.main_max > 0.5 * before.isola_max
                && after.main_max > 1.5 * before.main_max
        })
    });
    let isola_merge_delta = match merged {
        Some(i) => Some(refine(deltas[i - 1], deltas[i], |d| Ok(!has_isola(d)?))?),
        None => None,
    };
    Ok(Loci {
        isola_birth_delta,
        isola_merge_delta,
        fold_locus,
        neimark_sacker_locus,
    })
}

/// Relative peak difference allowed by the equal-peak bandwidth (issue: 2 %).
pub const BANDWIDTH_TOLERANCE: f64 = 0.02;

/// Whether the main branch at `delta` has two peaks within [`BANDWIDTH_TOLERANCE`] and no
/// larger response anywhere in the range (a resonance beyond it counts as unequal).
fn equal_at(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    delta: f64,
) -> Result<bool, EngineError> {
    let q = Normalised { delta, ..*p };
    let sys = normalised_system(&q, control)?;
    let h = options.hb.harmonics;
    let y1 = |x: &[f64]| max_abs(x, sys.dofs(), h, 0);
    let main = frequency_response(&sys, options, |_| {})?;
    let mut pk: Vec<f64> = nppf_engine::frf::peaks(&sys, options, &main, y1)?
        .iter()
        .map(|p| p.amplitude)
        .collect();
    pk.sort_by(|a, b| b.total_cmp(a));
    let top = main.points().iter().map(|pt| y1(&pt.x)).fold(0.0, f64::max);
    Ok(pk.len() >= 2
        && (pk[0] - pk[1]) / pk[1] <= BANDWIDTH_TOLERANCE
        && top <= pk[0] * (1.0 + 1e-9))
}

/// The equal-peak bandwidth: the largest δ up to which the main branch keeps two peaks
/// within 2 % of each other, and below the isola's merge (`merge`, from [`loci`]): the last
/// grid δ that passes, refined by bisection towards the first that fails.
pub fn equal_peak_bandwidth(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    deltas: &[f64],
    merge: Option<f64>,
) -> Result<Option<f64>, EngineError> {
    let limit = merge.unwrap_or(f64::INFINITY);
    let mut last_ok: Option<f64> = None;
    for &delta in deltas.iter().filter(|&&d| d < limit) {
        if equal_at(p, control, options, delta)? {
            last_ok = Some(delta);
        } else {
            return match last_ok {
                Some(ok) => Ok(Some(refine(ok, delta, |d| {
                    Ok(!equal_at(p, control, options, d)?)
                })?)),
                None => Ok(None),
            };
        }
    }
    Ok(last_ok.map(|d| d.min(limit)))
}

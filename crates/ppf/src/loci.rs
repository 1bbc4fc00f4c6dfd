//! Where the isola of the PPF system is born and where it merges with the main branch:
//! the fold and Neimark-Sacker loci in the plane of Ω and a second parameter (δ by
//! default, or β or g), continued in two parameters.
//!
//! Eq. (5)-(6) are affine in δ, in β and in g (with μ and α held), so the systems between
//! the parameter's values 0 and 1 form a [`Family`] and
//! [`nppf_engine::locus::fold_locus`] continues each fold with the minimally augmented fold
//! condition. The loci are seeded by the located folds and Neimark-Sacker points of the main
//! branch and of the branches detached from it ([`crate::isola::detached`]: its isolas and
//! those that leave the range) on a grid of the parameter; a point
//! already on a continued locus seeds nothing ([`nppf_engine::locus::continue_seeds`]).
//!
//! The isola's birth and merge are extrema of the parameter along a fold locus (located to
//! the corrector's tolerance, not to a grid): an extremum that is not a cusp is a critical
//! point of the parameter on the solution surface, an isola's centre if it lies off the
//! main branch (a smallest value: the isola is born as the parameter grows; a largest: it
//! dies), a meeting of two branches if it lies on the main branch (a merge when an isola
//! born below it, or found by the probe search at the grid's first value, has not merged
//! or died yet, otherwise a split). Limits: an isola narrower than the probe spacing at
//! the grid's first value is not counted (its merge then reads as a split); the test for
//! lying on the main branch runs at the critical point itself, a singular point of the
//! branch, with a relative tolerance of `1e-3`.
//!
//! [`loci_until_gone`] widens the grid (doubling it, spacing kept) while an isola still
//! exists at its last value, so that its merge or death is found when it lies beyond.

use std::sync::Mutex;

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::Corrector;
use nppf_engine::frf::{frequency_response, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance};
use nppf_engine::interrupt;
use nppf_engine::isola::{on_branch, DetachedKind};
use nppf_engine::locus::{continue_seeds, Family, LocusOptions, LocusPoint, Seed};
use nppf_engine::EngineError;
use rayon::prelude::*;

use crate::isola::detached;
use crate::model::Normalised;
use crate::system::{normalised_system, Control};

/// The second parameter of the loci, beside Ω.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// The normalised nonlinearity δ (eq. 4).
    Delta,
    /// The NPPF's cubic coefficient β (eq. 6).
    Beta,
    /// The normalised gain g (eq. 4), with μ and α held.
    G,
}

impl Parameter {
    /// `delta`, `beta` or `g`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Delta => "delta",
            Self::Beta => "beta",
            Self::G => "g",
        }
    }

    /// `p` with this parameter set to `value`.
    pub fn set(self, p: &Normalised, value: f64) -> Normalised {
        match self {
            Self::Delta => Normalised { delta: value, ..*p },
            Self::Beta => Normalised { beta: value, ..*p },
            Self::G => Normalised { g: value, ..*p },
        }
    }
}

/// One point of a bifurcation locus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldPoint {
    pub omega: f64,
    /// The value of the [`Parameter`].
    pub parameter: f64,
    /// `max |y1|` at the point.
    pub amplitude: f64,
    /// Which continued curve it belongs to (numbered from 1).
    pub curve: usize,
}

/// What an extremum of the parameter along a fold locus is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CriticalKind {
    /// A pair of folds is born or dies on one branch.
    Cusp,
    IsolaBirth,
    IsolaDeath,
    /// An isola joins the main branch.
    Merge,
    /// A closed curve detaches from the main branch.
    Split,
}

impl CriticalKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Cusp => "cusp",
            Self::IsolaBirth => "isola_birth",
            Self::IsolaDeath => "isola_death",
            Self::Merge => "merge",
            Self::Split => "split",
        }
    }
}

/// A located extremum of the parameter along a fold locus.
#[derive(Debug, Clone, PartialEq)]
pub struct Critical {
    pub kind: CriticalKind,
    pub point: FoldPoint,
    /// Harmonic coefficients there.
    pub x: Vec<f64>,
}

/// The result of [`loci`].
#[derive(Debug, Clone, PartialEq)]
pub struct Loci {
    pub parameter: Parameter,
    /// The first birth of an isola off the main branch (the first value of the grid if one
    /// exists there already, see `isola_at_start`).
    pub isola_birth: Option<f64>,
    /// The first split of an isola from the main branch.
    pub isola_split: Option<f64>,
    /// The first merge with the main branch above the first birth or split, unless the
    /// isola dies first.
    pub isola_merge: Option<f64>,
    /// The first death above the first birth or split, unless the isola merges first.
    pub isola_death: Option<f64>,
    /// An isola exists at the grid's first value (found by the probe search there).
    pub isola_at_start: bool,
    /// An isola still exists at the grid's last value (found by the probe search there, or
    /// born or split off and neither merged nor dead): its end lies beyond the grid.
    pub isola_at_end: bool,
    /// The grid's last value.
    pub grid_end: f64,
    /// The grid's values.
    pub grid: Vec<f64>,
    /// The continued fold loci, curve after curve, each in order along it.
    pub fold_locus: Vec<FoldPoint>,
    pub critical: Vec<Critical>,
    /// The continued Neimark-Sacker loci, likewise (curves of both kinds are numbered
    /// by one counter, in the order they were seeded).
    pub neimark_sacker_locus: Vec<FoldPoint>,
    /// Seeds from which no locus could be continued and extrema that could not be
    /// located (left out above).
    pub skipped: usize,
}

/// The main branch of `p`, its isolas and its detached branches that leave the range.
struct Responses {
    main: FrequencyResponse,
    isolas: Vec<FrequencyResponse>,
    open: Vec<FrequencyResponse>,
}

fn responses(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
) -> Result<Responses, EngineError> {
    let sys = normalised_system(p, control)?;
    let main = frequency_response(&sys, options, |_| {})?;
    let (mut isolas, mut open) = (Vec::new(), Vec::new());
    for d in detached(p, control, options, &main, 60)? {
        match d.kind {
            DetachedKind::Isola => isolas.push(d.response),
            DetachedKind::Open => open.push(d.response),
        }
    }
    Ok(Responses { main, isolas, open })
}

/// The loci of `p` in Ω and `parameter` (its value in `p` is ignored) for the parameter
/// in `[grid[0], grid.last()]`, seeded on `grid` (increasing).
pub fn loci(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    parameter: Parameter,
    grid: &[f64],
) -> Result<Loci, EngineError> {
    loci_observed(p, control, options, parameter, grid, &mut |_, _| {})
}

/// [`loci`] on the grid of `points` values evenly spaced from `lo` to `hi`, doubled
/// (from `lo`, spacing kept, at most up to `limit`) while an isola still exists at its
/// last value ([`Loci::isola_at_end`]); `on_value(value, grid_index)` as for
/// [`loci_observed`].
pub fn loci_until_gone(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    parameter: Parameter,
    (lo, hi, points): (f64, f64, usize),
    limit: f64,
    on_value: &mut (dyn FnMut(f64, usize) + Send),
) -> Result<Loci, EngineError> {
    if !(points >= 2 && lo < hi && hi <= limit) {
        return Err(EngineError::InvalidInput(format!(
            "{}: need at least two grid values, MIN < MAX <= the limit {limit}",
            parameter.name()
        )));
    }
    let (mut hi, mut n) = (hi, points);
    loop {
        let grid: Vec<f64> = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect();
        let l = loci_observed(p, control, options, parameter, &grid, on_value)?;
        if !l.isola_at_end || hi >= limit {
            return Ok(l);
        }
        let wider = (lo + 2.0 * (hi - lo)).min(limit);
        n = 1 + ((n - 1) as f64 * (wider - lo) / (hi - lo)).ceil() as usize;
        hi = wider;
    }
}

/// [`loci`], calling `on_value(value, index)` before the responses at each grid value
/// are computed (for progress reports).
pub fn loci_observed(
    p: &Normalised,
    control: Control,
    options: &FrfOptions,
    parameter: Parameter,
    grid: &[f64],
    on_value: &mut (dyn FnMut(f64, usize) + Send),
) -> Result<Loci, EngineError> {
    let (Some(&lo), Some(&hi)) = (grid.first(), grid.last()) else {
        return Err(EngineError::InvalidInput("grid: empty".into()));
    };
    if !(lo >= 0.0 && lo < hi && grid.windows(2).all(|w| w[0] < w[1])) {
        return Err(EngineError::InvalidInput(format!(
            "{}: need at least two non-negative, increasing values",
            parameter.name()
        )));
    }
    if parameter == Parameter::Beta && control != Control::Nppf {
        return Err(EngineError::InvalidInput(
            "beta: only the NPPF has a cubic coefficient beta".into(),
        ));
    }
    let (w0, w1) = (
        options
            .continuation
            .omega_start
            .min(options.continuation.omega_end),
        options
            .continuation
            .omega_start
            .max(options.continuation.omega_end),
    );
    let h = options.hb.harmonics;
    let (at_0, at_1) = (
        normalised_system(&parameter.set(p, 0.0), control)?,
        normalised_system(&parameter.set(p, 1.0), control)?,
    );
    let mut family = Family::between(&at_0, &at_1, options.hb)?;
    let y1 = |x: &[f64]| max_abs(x, at_1.dofs(), h, 0);
    let mut seeds = Vec::new();
    let (mut isolas_at_first, mut isolas_at_last) = (0, 0);
    // The responses at the grid values are independent: in parallel (rayon), collected in
    // order, so the seeds and the loci are the serial ones bit for bit.
    let on_value = Mutex::new(on_value);
    let token = interrupt::current();
    let computed: Vec<Result<Responses, EngineError>> = grid
        .par_iter()
        .enumerate()
        .map(|(i, &value)| {
            (on_value.lock().unwrap_or_else(|e| e.into_inner()))(value, i);
            interrupt::within(&token, || {
                responses(&parameter.set(p, value), control, options)
            })
        })
        .collect();
    for (i, (&value, r)) in grid.iter().zip(computed).enumerate() {
        let r = r?;
        if i == 0 {
            isolas_at_first = r.isolas.len();
        }
        isolas_at_last = r.isolas.len();
        seeds.extend(
            std::iter::once(&r.main)
                .chain(&r.isolas)
                .chain(&r.open)
                .flat_map(|resp| &resp.bifurcations)
                .map(|b| Seed {
                    bifurcation: b.clone(),
                    parameter: value,
                }),
        );
    }
    let locus_options = LocusOptions {
        omega: (w0, w1),
        parameter: (lo, hi),
        ..Default::default()
    };
    let continued = continue_seeds(&mut family, &seeds, locus_options);
    let mut skipped = continued.skipped;
    let mut fold_locus: Vec<FoldPoint> = Vec::new();
    let mut neimark_sacker_locus = Vec::new();
    let mut extrema: Vec<(FoldPoint, Vec<f64>, bool, bool)> = Vec::new();
    for (i, (kind, l)) in continued.curves.iter().enumerate() {
        let to_point = |q: &LocusPoint| FoldPoint {
            omega: q.omega,
            parameter: q.parameter,
            amplitude: y1(&q.x),
            curve: i + 1,
        };
        if *kind == BifurcationKind::NeimarkSacker {
            neimark_sacker_locus.extend(l.points.iter().map(to_point));
            continue;
        }
        fold_locus.extend(l.points.iter().map(to_point));
        skipped += l.extrema.iter().filter(|e| !e.located).count();
        extrema.extend(
            l.extrema
                .iter()
                .filter(|e| e.located)
                .map(|e| (to_point(&e.point), e.point.x.clone(), e.cusp, e.maximum)),
        );
    }
    // In order of the parameter; an isola alive at a critical point on the main branch
    // merges there.
    extrema.sort_by(|a, b| a.0.parameter.total_cmp(&b.0.parameter));
    // A locus seeded twice (a seed its interpolation missed) reports its extrema twice.
    extrema.dedup_by(|b, a| {
        (a.0.parameter - b.0.parameter).abs() <= 1e-9 * a.0.parameter.abs()
            && (a.0.omega - b.0.omega).abs() <= 1e-6 * a.0.omega
    });
    let mut alive = isolas_at_first;
    let mut critical = Vec::new();
    for (point, x, cusp, maximum) in extrema {
        let kind = if cusp {
            CriticalKind::Cusp
        } else if on_main(
            &parameter.set(p, point.parameter),
            control,
            options,
            &point,
            &x,
        )? {
            if alive > 0 {
                CriticalKind::Merge
            } else {
                CriticalKind::Split
            }
        } else if maximum {
            CriticalKind::IsolaDeath
        } else {
            CriticalKind::IsolaBirth
        };
        match kind {
            CriticalKind::IsolaBirth | CriticalKind::Split => alive += 1,
            CriticalKind::IsolaDeath | CriticalKind::Merge => alive = alive.saturating_sub(1),
            CriticalKind::Cusp => {}
        }
        critical.push(Critical { kind, point, x });
    }
    let first = |kind: CriticalKind| {
        critical
            .iter()
            .find(|c| c.kind == kind)
            .map(|c| c.point.parameter)
    };
    let isola_birth = if isolas_at_first > 0 {
        Some(lo)
    } else {
        first(CriticalKind::IsolaBirth)
    };
    let isola_split = first(CriticalKind::Split);
    // The isola's end: the first merge or death after it first exists.
    let appears = match (isola_birth, isola_split) {
        (Some(b), Some(s)) => Some(b.min(s)),
        (b, s) => b.or(s),
    };
    let end = appears.and_then(|from| {
        critical
            .iter()
            .filter(|c| c.point.parameter > from)
            .find(|c| matches!(c.kind, CriticalKind::Merge | CriticalKind::IsolaDeath))
    });
    let end_of = |kind: CriticalKind| end.filter(|c| c.kind == kind).map(|c| c.point.parameter);
    Ok(Loci {
        parameter,
        isola_birth,
        isola_split,
        isola_merge: end_of(CriticalKind::Merge),
        isola_death: end_of(CriticalKind::IsolaDeath),
        isola_at_start: isolas_at_first > 0,
        isola_at_end: isolas_at_last > 0 || alive > 0,
        grid_end: hi,
        grid: grid.to_vec(),
        fold_locus,
        critical,
        neimark_sacker_locus,
        skipped,
    })
}

/// Relative distance within which a critical point counts as on the main branch.
const ON_MAIN: f64 = 1e-3;

/// Whether the critical point `point` (coefficients `x`) lies on the main branch of `q`.
fn on_main(
    q: &Normalised,
    control: Control,
    options: &FrfOptions,
    point: &FoldPoint,
    x: &[f64],
) -> Result<bool, EngineError> {
    let sys = normalised_system(q, control)?;
    let main = frequency_response(&sys, options, |_| {})?;
    let mut hb = HarmonicBalance::new(&sys, options.hb)?;
    let mut corrector = Corrector::new(&mut hb, options.continuation)?;
    Ok(on_branch(
        &mut corrector,
        main.points(),
        x,
        point.omega,
        ON_MAIN,
    ))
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

//! Forcing-dependent NPPF tuning, which the paper leaves for future work (end of section
//! 2.4): the cubic coefficient β that minimises the largest response `max |y1|` over the
//! frequency range at a given δ, computed with the full H-harmonic balance, isolas
//! included; and the one β that is best over a range of δ (a controller with fixed
//! coefficients).
//!
//! The objective is the maximum over the main branch, its isolas and the solutions at the
//! two ends of the range of `max_t |y1(t)|` (refined peaks; a range end where a resonance
//! lies beyond it, which [`BetaOptimum::at_range_end`] reports). It is not smooth
//! (the maximum switches between the two resonances) and, where δ is large enough for an
//! isola, not even continuous: the isola's resonance dominates until, as β grows, the isola
//! shrinks and vanishes, and the objective drops to the main branch's peak, which then
//! grows with β. The minimum is at that drop, on a cliff (slightly smaller β, or slightly
//! larger δ, brings the isola back).
//!
//! Two things make the drop hard to place, and both are handled here:
//!
//! - [`isolas`] seeds its search with the one-term balance, whose isola vanishes at a
//!   smaller β than the H-harmonic one (at δ = 0.005, g = 0.05: near 6.1 against 6.39
//!   times eq. 37), and it keeps only branches that the continuation reports closed. So
//!   between those two β the probes miss an isola that the H-harmonic balance still has
//!   (at δ = 0.005, H = 3, β from 6.0 to 6.39 times eq. 37: 13.8 to 14.3 from the probes
//!   alone, 23.4 to 24.0 with the isola). [`TrackedObjective`] therefore also continues
//!   in β every isola known at the β already evaluated (natural continuation: each step
//!   corrected at a fixed Ω near the isola's middle, then traced around), so an isola
//!   counts until it vanishes in the H-harmonic balance itself. An isola the probes find
//!   at no β evaluated is still missed.
//! - The drop may lie far beyond eq. (37) (6.4, 11.6 and 19.6 times it at δ = 0.005,
//!   0.007, 0.01, with g = 0.05). [`optimal_beta_search`] scans [`SCAN`] values on
//!   `[0, beta_max]` plus the rules of eq. (37) and (36); while the best value is the last
//!   one it doubles the range (at most [`MAX_DOUBLINGS`] times) and scans the new half;
//!   then a golden-section search in the bracket around the best value. If the best value
//!   still lies at the end of the range, [`BetaOptimum::at_bound`] says so: the result is a
//!   bound, not a minimum.

use nppf_engine::continuation::{trace_from, Branch, BranchPoint, Corrector, Termination};
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{max_abs, HarmonicBalance};
use nppf_engine::system::MechanicalSystem;
use nppf_engine::EngineError;

use crate::isola::isolas;
use crate::model::Normalised;
use crate::one_term::{all_solutions, to_coefficients};
use crate::system::{normalised_system, Control};

/// Values of β scanned on `[0, beta_max]` before the golden-section search (and again on
/// each doubled half of the range).
pub const SCAN: usize = 16;

/// Doublings of the range's upper end at most: the search reaches `32 × beta_max`.
pub const MAX_DOUBLINGS: u32 = 5;

/// Probe frequencies of the isola search.
const PROBES: usize = 40;

/// Golden-section steps in the final bracket.
const GOLDEN_STEPS: usize = 24;

/// The result of a search over β.
#[derive(Debug, Clone, PartialEq)]
pub struct BetaOptimum {
    /// The β found.
    pub beta: f64,
    /// The objective there (`max |y1|`, or its largest value over a range of δ).
    pub peak: f64,
    /// The frequency of that largest response.
    pub omega: f64,
    /// That frequency is an end of the frequency range: the resonance lies beyond it, and
    /// a wider range may change the answer.
    pub at_range_end: bool,
    /// Upper end of the range finally searched (`beta_max`, doubled while the best value
    /// lay at the end).
    pub beta_max: f64,
    /// The best scanned value lies at `beta_max` after [`MAX_DOUBLINGS`] doublings: the
    /// objective was still falling there, so `beta` is a bound, not a minimum.
    pub at_bound: bool,
    /// The objective at each of the rules given to the search (e.g. eq. 37 and 36),
    /// evaluated at the end with every isola the search met: never below `peak`.
    pub at_rules: Vec<f64>,
    /// Evaluations of the objective.
    pub evaluations: usize,
}

/// The largest response of one system over the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Worst {
    /// `max |y1|`.
    pub peak: f64,
    /// Where it is.
    pub omega: f64,
}

impl Worst {
    fn max(self, other: Worst) -> Worst {
        if other.peak > self.peak {
            other
        } else {
            self
        }
    }
}

/// `max |y1|` over the range of the NPPF with parameters `p`, over the main branch, its
/// isolas (found with 40 probe frequencies by [`isolas`]) and every solution at the two
/// ends of the range (the one-term solutions refined, so that a branch that leaves the
/// range without closing, which [`isolas`] does not keep, counts there).
pub fn worst_response(p: &Normalised, options: &FrfOptions) -> Result<f64, EngineError> {
    Ok(evaluate(p, options, &[])?.0.peak)
}

/// A point of an isola, from which it is continued to another β.
#[derive(Debug, Clone)]
struct Seed {
    omega: f64,
    x: Vec<f64>,
}

/// [`worst_response`] with the isolas continued from `seeds` (each with its β) as well;
/// with a seed on every isola.
fn evaluate(
    p: &Normalised,
    options: &FrfOptions,
    seeds: &[(f64, Seed)],
) -> Result<(Worst, Vec<Seed>), EngineError> {
    let sys = normalised_system(p, Control::Nppf)?;
    let h = options.hb.harmonics;
    let y1 = |x: &[f64]| max_abs(x, 2, h, 0);
    let main = frequency_response(&sys, options, |_| {})?;
    let mut branches = isolas(p, Control::Nppf, options, &main, PROBES)?;
    for (beta, seed) in seeds {
        if let Some(branch) = continue_isola(p, options, *beta, seed)? {
            branches.push(FrequencyResponse {
                harmonics: h,
                branch,
                floquet: vec![],
                bifurcations: vec![],
            });
        }
    }
    let mut found: Vec<Seed> = Vec::new();
    for r in &branches {
        let seed = middle(r.points(), h);
        if !found.iter().any(|s| same_isola(r.points(), s)) {
            found.push(seed);
        }
    }
    branches.push(main);
    let mut worst = range_ends(p, options, &sys)?;
    for r in &branches {
        for q in r.points() {
            worst = worst.max(Worst {
                peak: y1(&q.x),
                omega: q.omega,
            });
        }
        for pk in peaks(&sys, options, r, y1)? {
            worst = worst.max(Worst {
                peak: pk.amplitude,
                omega: pk.omega,
            });
        }
    }
    Ok((worst, found))
}

/// The largest `max |y1|` of the solutions at the two ends of the range: every one-term
/// solution there, refined by Newton.
fn range_ends(
    p: &Normalised,
    options: &FrfOptions,
    sys: &MechanicalSystem,
) -> Result<Worst, EngineError> {
    let h = options.hb.harmonics;
    let mut hb = HarmonicBalance::new(sys, options.hb)?;
    let mut corrector = Corrector::new(&mut hb, options.continuation)?;
    let mut worst = Worst {
        peak: 0.0,
        omega: options.continuation.omega_start,
    };
    for omega in [
        options.continuation.omega_start,
        options.continuation.omega_end,
    ] {
        for (y1, y2) in all_solutions(p, Control::Nppf, omega) {
            let mut x = to_coefficients(y1, y2, Control::Nppf, h);
            if corrector.solve_fixed_omega(&mut x, omega, 30).is_ok() {
                worst = worst.max(Worst {
                    peak: max_abs(&x, 2, h, 0),
                    omega,
                });
            }
        }
    }
    Ok(worst)
}

/// The point of a closed branch nearest the middle of its Ω-extent, on its upper half.
fn middle(points: &[BranchPoint], h: usize) -> Seed {
    let lo = points.iter().map(|q| q.omega).fold(f64::INFINITY, f64::min);
    let hi = points
        .iter()
        .map(|q| q.omega)
        .fold(f64::NEG_INFINITY, f64::max);
    let mid = 0.5 * (lo + hi);
    let near = |q: &&BranchPoint| (q.omega - mid).abs() <= 0.2 * (hi - lo);
    let q = points
        .iter()
        .filter(near)
        .max_by(|a, b| max_abs(&a.x, 2, h, 0).total_cmp(&max_abs(&b.x, 2, h, 0)))
        .unwrap_or(&points[0]);
    Seed {
        omega: q.omega,
        x: q.x.clone(),
    }
}

/// Whether `seed` is within 0.01 in Ω and 2 % (of its largest coefficient) in every
/// coefficient of one of `points`: the same isola, for removing duplicates.
fn same_isola(points: &[BranchPoint], seed: &Seed) -> bool {
    let scale = seed.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    points.iter().any(|q| {
        (q.omega - seed.omega).abs() < 0.01
            && q.x
                .iter()
                .zip(&seed.x)
                .all(|(a, b)| (a - b).abs() <= 0.02 * scale)
    })
}

/// The isola through `seed` (a point of it at cubic coefficient `from`) continued to the β
/// of `p`: steps in β, each corrected at fixed Ω from the previous point and the isola
/// traced round to re-centre the seed; halved on failure. `None` when the isola vanishes
/// (or joins a branch that reaches the ends of the range) before `p.beta`.
fn continue_isola(
    p: &Normalised,
    options: &FrfOptions,
    from: f64,
    seed: &Seed,
) -> Result<Option<Branch>, EngineError> {
    let to = p.beta;
    if from == to {
        return isola_at(p, options, seed);
    }
    // The β where the isola vanishes is placed to a thousandth of the distance to `from`.
    let min_step = 1e-3 * (to - from).abs();
    let (mut beta, mut seed) = (from, seed.clone());
    let mut step = to - from;
    let mut last = None;
    while beta != to {
        let next = if (to - beta).abs() <= step.abs() {
            to
        } else {
            beta + step
        };
        match isola_at(&Normalised { beta: next, ..*p }, options, &seed)? {
            Some(branch) => {
                seed = middle(&branch.points, options.hb.harmonics);
                beta = next;
                last = Some(branch);
                step *= 2.0;
            }
            None => {
                step *= 0.5;
                if step.abs() < min_step {
                    return Ok(None);
                }
            }
        }
    }
    Ok(last)
}

/// The closed branch of `p` through the solution corrected from `seed` at its Ω, if the
/// correction converges near the seed (within a quarter of its largest coefficient) and the
/// branch, traced with the options' continuation settings, comes back to its first point
/// without leaving the range ([`trace_from`] closes small isolas too).
fn isola_at(
    p: &Normalised,
    options: &FrfOptions,
    seed: &Seed,
) -> Result<Option<Branch>, EngineError> {
    let sys = normalised_system(p, Control::Nppf)?;
    let mut hb = HarmonicBalance::new(&sys, options.hb)?;
    let mut corrector = Corrector::new(&mut hb, options.continuation)?;
    let mut x = seed.x.clone();
    if corrector
        .solve_fixed_omega(&mut x, seed.omega, options.continuation.max_iterations)
        .is_err()
        || corrector.distance(&seed.x, seed.omega, &x, seed.omega) > 0.25
    {
        return Ok(None);
    }
    let mut direction = vec![0.0; x.len() + 1];
    direction[x.len()] = 1.0;
    let Ok(t) = corrector.tangent(&x, seed.omega, &direction) else {
        return Ok(None);
    };
    let branch = trace_from(&mut corrector, x, seed.omega, t, &mut |_| {})?;
    Ok((branch.termination == Termination::Closed).then_some(branch))
}

/// [`worst_response`] as a function of β, with every isola met at the β already evaluated
/// continued to the next one (from the nearest evaluated β at or below it and the nearest
/// above), so that an isola the probe search misses still counts as long as it exists. Its
/// value at a β depends on the β evaluated before (evaluating a β again never gives less, but
/// for rounding);
/// it is never below [`worst_response`].
pub struct TrackedObjective<'a> {
    p: Normalised,
    options: &'a FrfOptions,
    known: Vec<(f64, Vec<Seed>)>,
}

impl<'a> TrackedObjective<'a> {
    /// The objective for the parameters `p` (whose β is ignored).
    pub fn new(p: &Normalised, options: &'a FrfOptions) -> Self {
        Self {
            p: *p,
            options,
            known: Vec::new(),
        }
    }

    /// `max |y1|` with cubic coefficient `beta`, isolas included.
    pub fn eval(&mut self, beta: f64) -> Result<f64, EngineError> {
        Ok(self.worst(beta)?.peak)
    }

    /// [`Self::eval`] with the frequency of the largest response.
    pub fn worst(&mut self, beta: f64) -> Result<Worst, EngineError> {
        let below = self
            .known
            .iter()
            .filter(|k| k.0 <= beta)
            .max_by(|a, b| a.0.total_cmp(&b.0));
        let above = self
            .known
            .iter()
            .filter(|k| k.0 > beta)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let seeds: Vec<(f64, Seed)> = below
            .into_iter()
            .chain(above)
            .flat_map(|(b, s)| s.iter().map(move |s| (*b, s.clone())))
            .collect();
        let (worst, found) = evaluate(&Normalised { beta, ..self.p }, self.options, &seeds)?;
        self.known.push((beta, found));
        Ok(worst)
    }
}

/// The β in `[0, beta_max]` (the range doubled while the best scan value is its end)
/// minimising `objective(β)`, with `rules` added to the scan; then `objective` again at the
/// β found and at the rules, with all that was learnt, and the least of these kept.
fn minimise(
    beta_max: f64,
    rules: &[f64],
    range: (f64, f64),
    mut objective: impl FnMut(f64) -> Result<Worst, EngineError>,
) -> Result<BetaOptimum, EngineError> {
    let mut evaluations = 0;
    let mut f = |b: f64| {
        evaluations += 1;
        objective(b)
    };
    let grid = |from: f64, to: f64, first: usize| {
        (first..SCAN).map(move |i| from + (to - from) * i as f64 / (SCAN - 1) as f64)
    };
    let mut scan: Vec<(f64, Worst)> = Vec::new();
    for b in grid(0.0, beta_max, 0).chain(rules.iter().copied()) {
        scan.push((b, f(b)?));
    }
    let best = |scan: &mut Vec<(f64, Worst)>| {
        scan.sort_by(|a, b| a.0.total_cmp(&b.0));
        (0..scan.len())
            .min_by(|&i, &j| scan[i].1.peak.total_cmp(&scan[j].1.peak))
            .expect("a scan")
    };
    let (mut upper, mut doublings) = (beta_max, 0);
    let mut i = best(&mut scan);
    while i == scan.len() - 1 && doublings < MAX_DOUBLINGS {
        for b in grid(upper, 2.0 * upper, 1) {
            scan.push((b, f(b)?));
        }
        upper *= 2.0;
        doublings += 1;
        i = best(&mut scan);
    }
    let at_bound = i == scan.len() - 1;
    let (mut lo, mut hi) = (
        scan[i.saturating_sub(1)].0,
        scan[(i + 1).min(scan.len() - 1)].0,
    );
    let mut found = scan[i];
    const GOLD: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (hi - GOLD * (hi - lo), lo + GOLD * (hi - lo));
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    for _ in 0..GOLDEN_STEPS {
        if fa.peak < fb.peak {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - GOLD * (hi - lo);
            fa = f(a)?;
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + GOLD * (hi - lo);
            fb = f(b)?;
        }
        for (x, v) in [(a, fa), (b, fb)] {
            if v.peak < found.1.peak {
                found = (x, v);
            }
        }
    }
    found.1 = f(found.0)?;
    let at_rules = rules.iter().map(|&r| f(r)).collect::<Result<Vec<_>, _>>()?;
    for (&r, &v) in rules.iter().zip(&at_rules) {
        if v.peak < found.1.peak {
            found = (r, v);
        }
    }
    let omega = found.1.omega;
    Ok(BetaOptimum {
        beta: found.0,
        peak: found.1.peak,
        omega,
        at_range_end: omega == range.0 || omega == range.1,
        beta_max: upper,
        at_bound,
        at_rules: at_rules.iter().map(|w| w.peak).collect(),
        evaluations,
    })
}

fn range(options: &FrfOptions) -> (f64, f64) {
    (
        options.continuation.omega_start,
        options.continuation.omega_end,
    )
}

/// The β minimising `max |y1|` at the δ of `p` (other parameters as in `p`), searched
/// from `[0, beta_max]` (doubled while the best value is at its end) with `rules` (e.g. eq.
/// 37 and 36) among the candidates; isolas continued in β ([`TrackedObjective`]).
pub fn optimal_beta_search(
    p: &Normalised,
    options: &FrfOptions,
    beta_max: f64,
    rules: &[f64],
) -> Result<BetaOptimum, EngineError> {
    let mut objective = TrackedObjective::new(p, options);
    minimise(beta_max, rules, range(options), |beta| {
        objective.worst(beta)
    })
}

/// The one β minimising the largest `max |y1|` over `deltas`: what a controller with fixed
/// coefficients achieves over that range of forcing (search as [`optimal_beta_search`],
/// one [`TrackedObjective`] per δ).
pub fn robust_beta_search(
    p: &Normalised,
    deltas: &[f64],
    options: &FrfOptions,
    beta_max: f64,
    rules: &[f64],
) -> Result<BetaOptimum, EngineError> {
    let mut objectives: Vec<TrackedObjective> = deltas
        .iter()
        .map(|&delta| TrackedObjective::new(&Normalised { delta, ..*p }, options))
        .collect();
    let start = Worst {
        peak: 0.0,
        omega: options.continuation.omega_start,
    };
    minimise(beta_max, rules, range(options), |beta| {
        objectives
            .iter_mut()
            .try_fold(start, |m, o| Ok(m.max(o.worst(beta)?)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(peak: f64) -> Worst {
        Worst { peak, omega: 1.0 }
    }

    /// A minimum beyond the first range: the range is doubled until the minimum is inside
    /// it, and the golden-section search places it.
    #[test]
    fn the_range_grows_to_an_interior_minimum() {
        let o = minimise(1.0, &[0.5], (0.5, 2.0), |b| Ok(at((b - 5.3).powi(2) + 1.0))).unwrap();
        assert!(!o.at_bound, "{o:?}");
        assert_eq!(o.beta_max, 8.0);
        assert!(
            (o.beta - 5.3).abs() < 1e-6 && (o.peak - 1.0).abs() < 1e-12,
            "{o:?}"
        );
        assert_eq!(o.at_rules, vec![(0.5f64 - 5.3).powi(2) + 1.0]);
    }

    /// A cliff: the objective drops where an isola vanishes (here at 2.7) and grows after;
    /// the minimum is just past the drop.
    #[test]
    fn a_cliff_is_placed_from_the_right() {
        let f = |b: f64| {
            if b < 2.7 {
                10.0 - 0.1 * b
            } else {
                5.0 + b - 2.7
            }
        };
        let o = minimise(1.0, &[], (0.5, 2.0), |b| Ok(at(f(b)))).unwrap();
        assert!(!o.at_bound && o.beta >= 2.7 && o.beta - 2.7 < 1e-4, "{o:?}");
    }

    /// An objective still falling at the cap: reported as a bound, not a minimum.
    #[test]
    fn a_falling_objective_is_reported_at_the_bound() {
        let o = minimise(1.0, &[0.3], (0.5, 2.0), |b| Ok(at(1.0 / (1.0 + b)))).unwrap();
        assert!(o.at_bound, "{o:?}");
        assert_eq!(o.beta_max, 2f64.powi(MAX_DOUBLINGS as i32));
        assert!(o.beta > 0.99 * o.beta_max && !o.at_range_end, "{o:?}");
        let end = minimise(1.0, &[], (0.5, 2.0), |b| {
            Ok(Worst {
                peak: 1.0 + (b - 0.4).abs(),
                omega: 2.0,
            })
        })
        .unwrap();
        assert!(end.at_range_end && !end.at_bound, "{end:?}");
    }
}

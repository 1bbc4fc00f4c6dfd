//! Forcing-dependent NPPF tuning, which the paper leaves for future work (end of section
//! 2.4): the cubic coefficient β that minimises the largest response `max |y1|` over the
//! frequency range at a given δ, computed with the full H-harmonic balance, isolas
//! included; and the one β that is best over a range of δ (a controller with fixed
//! coefficients).
//!
//! Two objectives ([`Objective`]), both computed at every β evaluated so that a result
//! carries both figures ([`Largest`]):
//!
//! - [`Objective::Worst`] (the default): the maximum over the main branch, its isolas and
//!   the solutions at the two ends of the range of `max_t |y1(t)|` (refined peaks; a range
//!   end where a resonance lies beyond it, which [`BetaOptimum::at_range_end`] reports):
//!   the largest response a disturbance can bring.
//! - [`Objective::FromRest`]: the maximum over the main branch alone, the response reached
//!   from rest by continuation from the low end of the range, isolas ignored: what eq. (36)
//!   and (37) tune (equal peaks of that branch). Below the isola's split the main branch
//!   carries the isola's resonance too, so this one also jumps with β.
//!
//! The worst objective is not smooth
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
use nppf_engine::interrupt;
use nppf_engine::system::MechanicalSystem;
use nppf_engine::EngineError;
use rayon::prelude::*;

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

/// What a search over β minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objective {
    /// The largest response over the main branch, its isolas and the ends of the range.
    #[default]
    Worst,
    /// The largest response of the main branch alone (from rest, continued from the low end
    /// of the range; no isolas).
    FromRest,
}

impl Objective {
    /// Its name on the command line: `worst` or `from-rest`.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Worst => "worst",
            Objective::FromRest => "from-rest",
        }
    }
}

impl std::str::FromStr for Objective {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "worst" => Ok(Objective::Worst),
            "from-rest" => Ok(Objective::FromRest),
            _ => Err(format!("expected worst or from-rest, got {s:?}")),
        }
    }
}

/// The two figures of one β: the largest response over everything found, and over the
/// main branch alone (never above the first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Largest {
    /// Over the main branch, its isolas and the ends of the range ([`Objective::Worst`]).
    pub worst: Worst,
    /// Over the main branch alone ([`Objective::FromRest`]).
    pub from_rest: Worst,
}

impl Largest {
    /// The figure `objective` minimises.
    pub fn get(&self, objective: Objective) -> Worst {
        match objective {
            Objective::Worst => self.worst,
            Objective::FromRest => self.from_rest,
        }
    }

    /// Each figure the larger of the two (over several δ).
    fn max(self, other: Largest) -> Largest {
        Largest {
            worst: self.worst.max(other.worst),
            from_rest: self.from_rest.max(other.from_rest),
        }
    }
}

/// Progress of a search over β, reported after each evaluation of the objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Evaluations done.
    pub evaluations: usize,
    /// Evaluations the search plans so far (grows by `SCAN - 1` at each doubling of the
    /// range).
    pub planned: usize,
    /// The β just evaluated.
    pub beta: f64,
}

impl Step {
    /// `evaluations / planned`, in `[0, 1]`.
    pub fn fraction(&self) -> f64 {
        (self.evaluations as f64 / self.planned.max(1) as f64).min(1.0)
    }
}

/// The result of a search over β.
#[derive(Debug, Clone, PartialEq)]
pub struct BetaOptimum {
    /// What was minimised.
    pub objective: Objective,
    /// The β found.
    pub beta: f64,
    /// The objective there (`max |y1|`, or its largest value over a range of δ).
    pub peak: f64,
    /// Both figures at `beta` (each the largest over the range of δ for
    /// [`robust_beta_search`]); `peak` is one of them.
    pub largest: Largest,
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
    /// Both figures at each rule (as `at_rules`).
    pub rules_largest: Vec<Largest>,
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
    Ok(evaluate(p, options, &[])?.0.worst.peak)
}

/// A point of an isola, from which it is continued to another β.
#[derive(Debug, Clone)]
struct Seed {
    omega: f64,
    x: Vec<f64>,
}

/// The largest `max |y1|` over the points and the refined peaks of `r`, if it has points.
fn largest_on(
    sys: &MechanicalSystem,
    options: &FrfOptions,
    r: &FrequencyResponse,
    mut worst: Worst,
) -> Result<Worst, EngineError> {
    let h = options.hb.harmonics;
    let y1 = |x: &[f64]| max_abs(x, 2, h, 0);
    for q in r.points() {
        worst = worst.max(Worst {
            peak: y1(&q.x),
            omega: q.omega,
        });
    }
    for pk in peaks(sys, options, r, y1)? {
        worst = worst.max(Worst {
            peak: pk.amplitude,
            omega: pk.omega,
        });
    }
    Ok(worst)
}

/// Both figures of `p` ([`Largest`]), with the isolas continued from `seeds` (each with
/// its β) as well as those [`isolas`] finds; with a seed on every isola.
fn evaluate(
    p: &Normalised,
    options: &FrfOptions,
    seeds: &[(f64, Seed)],
) -> Result<(Largest, Vec<Seed>), EngineError> {
    let sys = normalised_system(p, Control::Nppf)?;
    let h = options.hb.harmonics;
    let main = frequency_response(&sys, options, |_| {})?;
    let from_rest = largest_on(
        &sys,
        options,
        &main,
        Worst {
            peak: 0.0,
            omega: options.continuation.omega_start,
        },
    )?;
    let mut branches = isolas(p, Control::Nppf, options, &main, PROBES)?;
    for (beta, seed) in seeds {
        if let Some(branch) = continue_isola(p, options, *beta, seed)? {
            branches.push(FrequencyResponse {
                harmonics: h,
                branch,
                stability: options.stability,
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
    let mut worst = from_rest.max(range_ends(p, options, &sys)?);
    for r in &branches {
        worst = largest_on(&sys, options, r, worst)?;
    }
    Ok((Largest { worst, from_rest }, found))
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
        Ok(self.largest(beta)?.worst)
    }

    /// Both figures with cubic coefficient `beta`: [`Self::worst`] and the main branch's
    /// largest response (which does not depend on the β evaluated before).
    pub fn largest(&mut self, beta: f64) -> Result<Largest, EngineError> {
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
        let (largest, found) = evaluate(&Normalised { beta, ..self.p }, self.options, &seeds)?;
        self.known.push((beta, found));
        Ok(largest)
    }
}

/// The β in `[0, beta_max]` (the range doubled while the best scan value is its end)
/// minimising `evaluate(β).get(objective)`, with `rules` added to the scan; then `evaluate`
/// again at the β found and at the rules, with all that was learnt, and the least of these
/// kept. `progress` after each evaluation.
fn minimise(
    beta_max: f64,
    rules: &[f64],
    range: (f64, f64),
    objective: Objective,
    mut evaluate: impl FnMut(f64) -> Result<Largest, EngineError>,
    mut progress: impl FnMut(Step),
) -> Result<BetaOptimum, EngineError> {
    // The scan and the rules, the two first golden points, the golden steps, the β found
    // and the rules again; each doubling adds `SCAN - 1`.
    let mut planned = SCAN + rules.len() + 2 + GOLDEN_STEPS + 1 + rules.len();
    let mut evaluations = 0;
    let mut f = |b: f64, planned: usize| {
        let v = evaluate(b)?;
        evaluations += 1;
        progress(Step {
            evaluations,
            planned,
            beta: b,
        });
        Ok::<_, EngineError>(v)
    };
    let value = |l: &Largest| l.get(objective).peak;
    let grid = |from: f64, to: f64, first: usize| {
        (first..SCAN).map(move |i| from + (to - from) * i as f64 / (SCAN - 1) as f64)
    };
    let mut scan: Vec<(f64, Largest)> = Vec::new();
    for b in grid(0.0, beta_max, 0).chain(rules.iter().copied()) {
        scan.push((b, f(b, planned)?));
    }
    let best = |scan: &mut Vec<(f64, Largest)>| {
        scan.sort_by(|a, b| a.0.total_cmp(&b.0));
        (0..scan.len())
            .min_by(|&i, &j| value(&scan[i].1).total_cmp(&value(&scan[j].1)))
            .expect("a scan")
    };
    let (mut upper, mut doublings) = (beta_max, 0);
    let mut i = best(&mut scan);
    while i == scan.len() - 1 && doublings < MAX_DOUBLINGS {
        planned += SCAN - 1;
        for b in grid(upper, 2.0 * upper, 1) {
            scan.push((b, f(b, planned)?));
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
    let (mut fa, mut fb) = (f(a, planned)?, f(b, planned)?);
    for _ in 0..GOLDEN_STEPS {
        if value(&fa) < value(&fb) {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - GOLD * (hi - lo);
            fa = f(a, planned)?;
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + GOLD * (hi - lo);
            fb = f(b, planned)?;
        }
        for (x, v) in [(a, fa), (b, fb)] {
            if value(&v) < value(&found.1) {
                found = (x, v);
            }
        }
    }
    found.1 = f(found.0, planned)?;
    let rules_largest = rules
        .iter()
        .map(|&r| f(r, planned))
        .collect::<Result<Vec<_>, _>>()?;
    for (&r, &v) in rules.iter().zip(&rules_largest) {
        if value(&v) < value(&found.1) {
            found = (r, v);
        }
    }
    let best = found.1.get(objective);
    Ok(BetaOptimum {
        objective,
        beta: found.0,
        peak: best.peak,
        largest: found.1,
        omega: best.omega,
        at_range_end: best.omega == range.0 || best.omega == range.1,
        beta_max: upper,
        at_bound,
        at_rules: rules_largest.iter().map(value).collect(),
        rules_largest,
        evaluations,
    })
}

fn range(options: &FrfOptions) -> (f64, f64) {
    (
        options.continuation.omega_start,
        options.continuation.omega_end,
    )
}

/// The β minimising `objective` at the δ of `p` (other parameters as in `p`), searched
/// from `[0, beta_max]` (doubled while the best value is at its end) with `rules` (e.g. eq.
/// 37 and 36) among the candidates; isolas continued in β ([`TrackedObjective`]) and both
/// figures kept ([`BetaOptimum::largest`]). `progress` is called after each evaluation.
pub fn optimal_beta_search(
    p: &Normalised,
    options: &FrfOptions,
    beta_max: f64,
    rules: &[f64],
    objective: Objective,
    progress: impl FnMut(Step),
) -> Result<BetaOptimum, EngineError> {
    let mut tracked = TrackedObjective::new(p, options);
    minimise(
        beta_max,
        rules,
        range(options),
        objective,
        |beta| tracked.largest(beta),
        progress,
    )
}

/// The one β minimising the largest value of `objective` over `deltas`: what a controller
/// with fixed coefficients achieves over that range of forcing (search as
/// [`optimal_beta_search`], one [`TrackedObjective`] per δ; each figure of
/// [`BetaOptimum::largest`] is its largest over `deltas`).
pub fn robust_beta_search(
    p: &Normalised,
    deltas: &[f64],
    options: &FrfOptions,
    beta_max: f64,
    rules: &[f64],
    objective: Objective,
    progress: impl FnMut(Step),
) -> Result<BetaOptimum, EngineError> {
    let mut tracked: Vec<TrackedObjective> = deltas
        .iter()
        .map(|&delta| TrackedObjective::new(&Normalised { delta, ..*p }, options))
        .collect();
    let none = Worst {
        peak: 0.0,
        omega: options.continuation.omega_start,
    };
    let start = Largest {
        worst: none,
        from_rest: none,
    };
    minimise(
        beta_max,
        rules,
        range(options),
        objective,
        |beta| {
            // The δ are independent: in parallel, folded in order (bit-identical).
            let token = interrupt::current();
            let each: Vec<Result<Largest, EngineError>> = tracked
                .par_iter_mut()
                .map(|o| interrupt::within(&token, || o.largest(beta)))
                .collect();
            each.into_iter().try_fold(start, |m, l| Ok(m.max(l?)))
        },
        progress,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(peak: f64) -> Largest {
        both(peak, 1.0)
    }

    fn both(peak: f64, omega: f64) -> Largest {
        Largest {
            worst: Worst { peak, omega },
            from_rest: Worst { peak, omega },
        }
    }

    fn minimise_worst(
        beta_max: f64,
        rules: &[f64],
        range: (f64, f64),
        evaluate: impl FnMut(f64) -> Result<Largest, EngineError>,
    ) -> Result<BetaOptimum, EngineError> {
        minimise(beta_max, rules, range, Objective::Worst, evaluate, |_| {})
    }

    /// A minimum beyond the first range: the range is doubled until the minimum is inside
    /// it, and the golden-section search places it.
    #[test]
    fn the_range_grows_to_an_interior_minimum() {
        let o =
            minimise_worst(1.0, &[0.5], (0.5, 2.0), |b| Ok(at((b - 5.3).powi(2) + 1.0))).unwrap();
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
        let o = minimise_worst(1.0, &[], (0.5, 2.0), |b| Ok(at(f(b)))).unwrap();
        assert!(!o.at_bound && o.beta >= 2.7 && o.beta - 2.7 < 1e-4, "{o:?}");
    }

    /// An objective still falling at the cap: reported as a bound, not a minimum.
    #[test]
    fn a_falling_objective_is_reported_at_the_bound() {
        let o = minimise_worst(1.0, &[0.3], (0.5, 2.0), |b| Ok(at(1.0 / (1.0 + b)))).unwrap();
        assert!(o.at_bound, "{o:?}");
        assert_eq!(o.beta_max, 2f64.powi(MAX_DOUBLINGS as i32));
        assert!(o.beta > 0.99 * o.beta_max && !o.at_range_end, "{o:?}");
        let end = minimise_worst(1.0, &[], (0.5, 2.0), |b| {
            Ok(both(1.0 + (b - 0.4).abs(), 2.0))
        })
        .unwrap();
        assert!(end.at_range_end && !end.at_bound, "{end:?}");
    }

    /// The objective chooses the figure minimised; the other is reported beside it, and the
    /// progress reaches the evaluations planned.
    #[test]
    fn the_objective_chooses_the_figure() {
        let f = |b: f64| {
            let from_rest = (b - 1.3).abs() + 1.0;
            Largest {
                worst: Worst {
                    peak: from_rest.max(3.0 - b),
                    omega: 1.0,
                },
                from_rest: Worst {
                    peak: from_rest,
                    omega: 1.0,
                },
            }
        };
        let mut steps = Vec::new();
        let rest = minimise(
            4.0,
            &[0.5],
            (0.5, 2.0),
            Objective::FromRest,
            |b| Ok(f(b)),
            |s| steps.push(s),
        )
        .unwrap();
        assert!((rest.beta - 1.3).abs() < 1e-4 && (rest.peak - 1.0).abs() < 1e-4);
        assert_eq!(rest.largest, f(rest.beta));
        assert_eq!(rest.rules_largest, vec![f(0.5)]);
        assert_eq!(rest.at_rules, vec![f(0.5).from_rest.peak]);
        let last = steps.last().unwrap();
        assert_eq!((last.evaluations, last.fraction()), (rest.evaluations, 1.0));
        assert!(steps
            .windows(2)
            .all(|w| w[1].evaluations == w[0].evaluations + 1));
        // The worst figure is least where 3 - β meets |β - 1.3| + 1: β = 1.65, 1.35.
        let worst = minimise_worst(4.0, &[0.5], (0.5, 2.0), |b| Ok(f(b))).unwrap();
        assert!((worst.beta - 1.65).abs() < 1e-4 && (worst.peak - 1.35).abs() < 1e-4);
        assert!(worst.largest.worst.peak <= rest.largest.worst.peak);
        assert!(rest.largest.from_rest.peak <= worst.largest.from_rest.peak);
    }
}

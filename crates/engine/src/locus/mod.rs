//! Bifurcation loci in two parameters: fold and Neimark-Sacker points continued in
//! `(Ω, p)`, where `p` is the parameter of a [`Family`] of systems affine in it: the factor
//! of every nonlinear force ([`Family::nonlinear_scale`], a parameter every system has;
//! for the Duffing oscillator its cubic coefficient) or the interpolation between two
//! systems of the same structure ([`Family::between`]: a gain, a damping, one cubic
//! coefficient).
//!
//! A locus is a curve in `y = (X, Ω, p)` defined by the harmonic balance `R(X, Ω, p) = 0`
//! and test functions that vanish on the bifurcation: the minimally augmented fold
//! condition of [`fold_locus`], or the complex Neimark-Sacker condition of
//! [`neimark_sacker_locus`] with the critical exponent's frequency as one more unknown
//! (Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000,
//! ch. 4). It is followed by pseudo-arclength continuation in scaled unknowns
//! (`X / σ_X`, `Ω / σ_Ω`, `p / σ_p`, with `σ_X` the largest coefficient at the start and
//! `σ_Ω`, `σ_p` the widths of the ranges), in both directions from the start until it
//! leaves the `(Ω, p)` box (the last point lands on its boundary), closes on itself, a step
//! below `min_step` fails, `max_points` are reached, or the bifurcation degenerates
//! ([`LocusEnd`]). Extrema of `p` along the locus (where `dp/dσ = 0`, `σ` the
//! arclength) are located by regula falsi: on a fold locus they are the values of `p` at
//! which a pair of folds is born or dies (a cusp, the birth of an isola, the merge of an
//! isola with another branch).

mod family;
mod fold;
mod neimark_sacker;
mod seeds;

pub use family::Family;
pub use fold::fold_locus;
pub use neimark_sacker::{critical_frequency, neimark_sacker_locus};
pub use seeds::{continue_seeds, Loci, Seed};

use crate::linalg::LuWorkspace;
use crate::EngineError;

/// Options of a locus continuation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocusOptions {
    /// Frequency range `(min, max)`; the locus ends where it leaves it.
    pub omega: (f64, f64),
    /// Range `(min, max)` of the family's parameter `p`.
    pub parameter: (f64, f64),
    /// Initial, smallest and largest step (scaled arclength).
    pub initial_step: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Bound on the points of each direction.
    pub max_points: usize,
    /// Newton stops at an iterate where every scaled equation is below `tolerance` and the
    /// scaled update from it below `tolerance.sqrt()` (that update applied).
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl Default for LocusOptions {
    fn default() -> Self {
        Self {
            omega: (0.5, 1.5),
            parameter: (0.1, 2.0),
            initial_step: 0.01,
            min_step: 1e-6,
            max_step: 0.05,
            max_points: 2000,
            tolerance: 1e-10,
            max_iterations: 10,
        }
    }
}

impl LocusOptions {
    fn validate(&self) -> Result<(), EngineError> {
        let bad = |m: &str| Err(EngineError::InvalidInput(m.into()));
        let (w0, w1) = self.omega;
        let (s0, s1) = self.parameter;
        if !(w0.is_finite() && w1.is_finite() && 0.0 < w0 && w0 < w1) {
            return bad("omega: need a finite range 0 < min < max");
        }
        if !(s0.is_finite() && s1.is_finite() && s0 < s1) {
            return bad("parameter: need a finite range min < max");
        }
        if !(self.min_step > 0.0
            && self.min_step <= self.initial_step
            && self.initial_step <= self.max_step)
        {
            return bad("step: need 0 < min_step <= initial_step <= max_step");
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1e-2) {
            return bad("tolerance: must be in (0, 0.01)");
        }
        if self.max_points < 2 || self.max_iterations == 0 {
            return bad("max_points >= 2 and max_iterations >= 1 required");
        }
        Ok(())
    }
}

/// One point of a locus, in the system's units.
#[derive(Debug, Clone, PartialEq)]
pub struct LocusPoint {
    pub omega: f64,
    /// The family's parameter `p`.
    pub parameter: f64,
    /// Harmonic coefficients (layout of [`crate::hb::HarmonicBalance`]).
    pub x: Vec<f64>,
    /// `dΩ/dσ` and `dp/dσ` along the locus (scaled units, `σ` the arclength in the
    /// direction of the points).
    pub omega_slope: f64,
    pub parameter_slope: f64,
}

/// Why one direction of a locus ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocusEnd {
    /// It left the `(Ω, p)` box (its last point is on the boundary).
    LeftRange,
    /// It came back to its start: a closed curve, complete.
    Closed,
    /// The corrector failed even at the smallest step.
    StepTooSmall,
    /// `max_points` points in this direction.
    MaxPoints,
    /// The bifurcation degenerated: on a Neimark-Sacker locus the critical pair of
    /// multipliers met at `+1` (the locus reached the fold locus).
    Degenerate,
    /// Stopped on request ([`crate::interrupt`]); the caller discards the locus.
    Interrupted,
}

/// `|dΩ/dσ|` below which an extremum of `p` is a cusp.
pub const CUSP_SLOPE: f64 = 1e-4;

/// An extremum of `p` along a fold locus. At a cusp the locus is tangent to the `X`
/// directions (`Ω` is stationary too) and one branch gains or loses a pair of folds; any
/// other extremum is a critical point of `p` on the solution surface `R(X, Ω, p) = 0`:
/// the centre where an isola is born or dies, or a simple bifurcation where two branches
/// meet (an isola merging with another branch).
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterExtremum {
    pub point: LocusPoint,
    /// A largest `p` (the pair of folds exists below it) rather than a smallest.
    pub maximum: bool,
    /// `|dΩ/dσ| < CUSP_SLOPE` at the located point.
    pub cusp: bool,
    /// False when regula falsi did not converge (then the point before the bracket).
    pub located: bool,
}

/// A continued locus: points in order along the curve, how each end was reached, and the
/// extrema of `p` on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Locus {
    pub points: Vec<LocusPoint>,
    /// The ends of the first and the last point (both [`LocusEnd::Closed`] for a closed
    /// curve).
    pub ends: [LocusEnd; 2],
    pub extrema: Vec<ParameterExtremum>,
}

/// A curve `F(y) = 0`, `F: R^{m} → R^{m−1}`, in scaled unknowns `y = (X, Ω, p, …)/σ`.
trait Augmented {
    /// Number of unknowns `m`.
    fn unknowns(&self) -> usize;
    /// `F(y)` into `f` (`m − 1`) and its Jacobian into `df` (row-major `(m − 1) × m`).
    fn evaluate(&mut self, y: &[f64], f: &mut [f64], df: &mut [f64]) -> Result<(), EngineError>;
    /// Called at every accepted point (to adapt the bordering vectors).
    fn accept(&mut self, y: &[f64]) -> Result<(), EngineError>;
    /// `(Ω, p, X)` in original units.
    fn unscale(&self, y: &[f64]) -> (f64, f64, Vec<f64>);
    /// Index of `p / σ_p` in `y` (`Ω / σ_Ω` is the one before).
    fn parameter_index(&self) -> usize;
    /// `(σ_Ω, σ_p)`.
    fn scales(&self) -> (f64, f64);
    /// Whether the curve has reached a point where its bifurcation degenerates.
    fn degenerate(&self, _y: &[f64]) -> bool {
        false
    }

    /// The point `y` with tangent `t` in original units.
    fn point(&self, y: &[f64], t: &[f64]) -> LocusPoint {
        let k = self.parameter_index();
        let (omega, parameter, x) = self.unscale(y);
        LocusPoint {
            omega,
            parameter,
            x,
            omega_slope: t[k - 1],
            parameter_slope: t[k],
        }
    }
}

/// Pseudo-arclength continuation of an [`Augmented`] curve, with its scratch memory.
struct Tracer<A: Augmented> {
    system: A,
    options: LocusOptions,
    m: usize,
    f: Vec<f64>,
    df: Vec<f64>,
    lu: LuWorkspace,
    rhs: Vec<f64>,
    dy: Vec<f64>,
}

/// A converged point with its unit tangent (scaled unknowns).
#[derive(Clone)]
struct State {
    y: Vec<f64>,
    t: Vec<f64>,
}

impl<A: Augmented> Tracer<A> {
    fn new(system: A, options: LocusOptions) -> Self {
        let m = system.unknowns();
        Self {
            system,
            options,
            m,
            f: vec![0.0; m - 1],
            df: vec![0.0; (m - 1) * m],
            lu: LuWorkspace::new(m),
            rhs: vec![0.0; m],
            dy: vec![0.0; m],
        }
    }

    /// Evaluates at `y` and factors `[DF; row]`.
    fn factor(&mut self, y: &[f64], row: &[f64]) -> Result<(), EngineError> {
        self.system.evaluate(y, &mut self.f, &mut self.df)?;
        let m = self.m;
        let a = self.lu.matrix_mut();
        a[..(m - 1) * m].copy_from_slice(&self.df);
        a[(m - 1) * m..].copy_from_slice(row);
        self.lu.factor()
    }

    /// Unit tangent at `y`, oriented along `hint`.
    fn tangent(&mut self, y: &[f64], hint: &[f64]) -> Result<Vec<f64>, EngineError> {
        self.factor(y, hint)?;
        self.rhs.fill(0.0);
        self.rhs[self.m - 1] = 1.0;
        self.lu.solve(&self.rhs, &mut self.dy);
        let norm = self.dy.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(EngineError::Singular("no tangent to the locus".into()));
        }
        let dot: f64 = self.dy.iter().zip(hint).map(|(a, b)| a * b).sum();
        let sign = if dot < 0.0 { -norm } else { norm };
        Ok(self.dy.iter().map(|v| v / sign).collect())
    }

    /// Newton on `[F(y); row·y − target] = 0` from `y`, in place. Returns the iterations.
    fn newton(&mut self, y: &mut [f64], row: &[f64], target: f64) -> Result<usize, EngineError> {
        let m = self.m;
        let tol = self.options.tolerance;
        for it in 1..=self.options.max_iterations {
            self.factor(y, row)?;
            for i in 0..m - 1 {
                self.rhs[i] = -self.f[i];
            }
            self.rhs[m - 1] = target - (0..m).map(|i| row[i] * y[i]).sum::<f64>();
            self.lu.solve(&self.rhs, &mut self.dy);
            if !self.f.iter().all(|v| v.is_finite()) {
                break;
            }
            let fmax = self.f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let step = self.dy.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..m {
                y[i] += self.dy[i];
            }
            if !y.iter().all(|v| v.is_finite()) {
                break;
            }
            if fmax <= tol && step <= tol.sqrt() {
                return Ok(it);
            }
        }
        Err(EngineError::Diverged(
            "locus corrector did not converge".into(),
        ))
    }

    /// A pseudo-arclength step: Newton on `[F(y); t·(y − y0) − ds] = 0` from the predictor
    /// `y0 + ds t`. A point farther from the predictor than `ds` (a jump to another part
    /// of the curve) is refused. Returns the point and the iterations.
    fn correct(
        &mut self,
        y0: &[f64],
        t: &[f64],
        ds: f64,
    ) -> Result<(Vec<f64>, usize), EngineError> {
        let m = self.m;
        let mut y: Vec<f64> = (0..m).map(|i| y0[i] + ds * t[i]).collect();
        let target = (0..m).map(|i| t[i] * y0[i]).sum::<f64>() + ds;
        let it = self.newton(&mut y, t, target)?;
        let off: f64 = (0..m)
            .map(|i| (y[i] - y0[i] - ds * t[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if ds > 0.0 && off > ds {
            return Err(EngineError::Diverged("locus corrector jumped".into()));
        }
        Ok((y, it))
    }

    /// The point where the segment from `a` (inside) to `b` (outside) crosses the box's
    /// boundary, corrected onto the curve with that coordinate fixed.
    fn on_boundary(&mut self, a: &State, b: &[f64]) -> Option<State> {
        let k = self.system.parameter_index();
        let (so, sp) = self.system.scales();
        let ((w0, w1), (s0, s1)) = (self.options.omega, self.options.parameter);
        let bounds = [(k - 1, w0 / so, w1 / so), (k, s0 / sp, s1 / sp)];
        let (index, bound, f) = bounds
            .iter()
            .filter_map(|&(i, lo, hi)| {
                let bound = if b[i] > hi {
                    hi
                } else if b[i] < lo {
                    lo
                } else {
                    return None;
                };
                Some((i, bound, (bound - a.y[i]) / (b[i] - a.y[i])))
            })
            .min_by(|p, q| p.2.total_cmp(&q.2))?;
        let mut y: Vec<f64> = (0..self.m).map(|i| a.y[i] + f * (b[i] - a.y[i])).collect();
        let mut row = vec![0.0; self.m];
        row[index] = 1.0;
        self.newton(&mut y, &row, bound).ok()?;
        let t = self.tangent(&y, &a.t).ok()?;
        Some(State { y, t })
    }

    fn inside(&self, y: &[f64]) -> bool {
        let k = self.system.parameter_index();
        let (so, sp) = self.system.scales();
        let (omega, p) = (so * y[k - 1], sp * y[k]);
        let ((w0, w1), (p0, p1)) = (self.options.omega, self.options.parameter);
        omega >= w0 && omega <= w1 && p >= p0 && p <= p1
    }

    /// Follows the curve from `start` along its tangent; returns the states after `start`,
    /// the end, and the extrema of `p` met.
    fn trace(&mut self, start: &State) -> (Vec<State>, LocusEnd, Vec<ParameterExtremum>) {
        let o = self.options;
        let k = self.system.parameter_index();
        let mut states: Vec<State> = Vec::new();
        let mut extrema = Vec::new();
        let mut ds = o.initial_step;
        let mut away = false;
        let end = loop {
            if crate::interrupt::requested() {
                break LocusEnd::Interrupted;
            }
            if states.len() >= o.max_points {
                break LocusEnd::MaxPoints;
            }
            let last = states.last().unwrap_or(start).clone();
            let next = self.correct(&last.y, &last.t, ds).and_then(|(y, it)| {
                let t = self.tangent(&y, &last.t)?;
                Ok((y, t, it))
            });
            let (y, t, iterations) = match next {
                Ok(n) => n,
                Err(_) => {
                    ds *= 0.5;
                    if ds < o.min_step {
                        break LocusEnd::StepTooSmall;
                    }
                    continue;
                }
            };
            let cos: f64 = t.iter().zip(&last.t).map(|(a, b)| a * b).sum();
            if cos < 0.9 && ds > 2.0 * o.min_step {
                ds = (0.5 * ds).max(o.min_step);
                continue;
            }
            if self.system.accept(&y).is_err() {
                break LocusEnd::StepTooSmall;
            }
            if self.system.degenerate(&y) {
                break LocusEnd::Degenerate;
            }
            if !self.inside(&y) {
                if let Some(edge) = self.on_boundary(&last, &y) {
                    if last.t[k] * edge.t[k] < 0.0 {
                        let arc: f64 = (0..self.m)
                            .map(|i| last.t[i] * (edge.y[i] - last.y[i]))
                            .sum();
                        extrema.push(self.locate_extremum(&last, edge.t[k], arc));
                    }
                    states.push(edge);
                }
                break LocusEnd::LeftRange;
            }
            if last.t[k] * t[k] < 0.0 {
                extrema.push(self.locate_extremum(&last, t[k], ds));
            }
            let back = y
                .iter()
                .zip(&start.y)
                .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
            states.push(State { y, t });
            // Closed when back within a step of the start, in the start's direction, after
            // having been more than four steps away from it.
            let along: f64 = states
                .last()
                .map_or(0.0, |s| s.t.iter().zip(&start.t).map(|(a, b)| a * b).sum());
            if away && back < 1.5 * ds && along > 0.0 {
                break LocusEnd::Closed;
            }
            away |= back > 4.0 * ds;
            ds = if iterations < 3 {
                ds * 1.5
            } else if iterations > 4 {
                ds * 0.7
            } else {
                ds
            }
            .clamp(o.min_step, o.max_step);
        };
        (states, end, extrema)
    }

    /// The extremum of `p` between `a` and the point a step `ds` further on, whose
    /// tangent has `p`-component `slope_b`: Illinois regula falsi on the arclength.
    fn locate_extremum(&mut self, a: &State, slope_b: f64, ds: f64) -> ParameterExtremum {
        let k = self.system.parameter_index();
        let maximum = a.t[k] > 0.0;
        let (mut lo, mut hi, mut g_lo, mut g_hi) = (0.0, ds, a.t[k], slope_b);
        let mut best: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut side = 0i8;
        for _ in 0..60 {
            let s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
            let s = if s.is_finite() && s > lo && s < hi {
                s
            } else {
                0.5 * (lo + hi)
            };
            let Ok((y, _)) = self.correct(&a.y, &a.t, s) else {
                break;
            };
            let Ok(t) = self.tangent(&y, &a.t) else {
                break;
            };
            let g = t[k];
            if best.as_ref().map_or(true, |b| g.abs() < b.1[k].abs()) {
                best = Some((y, t));
            }
            if g.abs() < 1e-12 || hi - lo < 1e-12 * ds {
                break;
            }
            if g * g_lo > 0.0 {
                (lo, g_lo) = (s, g);
                if side == -1 {
                    g_hi *= 0.5;
                }
                side = -1;
            } else {
                (hi, g_hi) = (s, g);
                if side == 1 {
                    g_lo *= 0.5;
                }
                side = 1;
            }
        }
        let (point, located) = match best {
            Some((y, t)) if t[k].abs() < 1e-8 => (self.system.point(&y, &t), true),
            _ => (self.system.point(&a.y, &a.t), false),
        };
        ParameterExtremum {
            cusp: point.omega_slope.abs() < CUSP_SLOPE,
            point,
            maximum,
            located,
        }
    }

    /// The whole locus from the guess `y` at the start's parameter: the bordering vectors
    /// refined by inverse iteration (each bordered solve is one step of it), `y` corrected
    /// onto the curve with `p` fixed, then both directions. `what` names the bifurcation in
    /// the error.
    fn from_guess(&mut self, y: &[f64], what: &str) -> Result<Locus, EngineError> {
        for _ in 0..3 {
            self.system.accept(y)?;
        }
        let mut fix_p = vec![0.0; self.m];
        fix_p[self.system.parameter_index()] = 1.0;
        let (y0, _) = self.correct(y, &fix_p, 0.0).map_err(|_| {
            EngineError::Diverged(format!(
                "no {what} near the start at Omega = {:e} (is it a located {what}?)",
                self.system.unscale(y).0
            ))
        })?;
        self.system.accept(&y0)?;
        self.run(y0, &fix_p)
    }

    /// The whole locus through `y0` (on the curve): both directions from it, the first
    /// along `hint`.
    fn run(&mut self, y0: Vec<f64>, hint: &[f64]) -> Result<Locus, EngineError> {
        let t = self.tangent(&y0, hint)?;
        let start = State { y: y0, t };
        let (forward, end_f, mut extrema) = self.trace(&start);
        let point = |sys: &A, s: &State| sys.point(&s.y, &s.t);
        if end_f == LocusEnd::Closed {
            let points = std::iter::once(&start)
                .chain(&forward)
                .map(|s| point(&self.system, s))
                .collect();
            return Ok(Locus {
                points,
                ends: [LocusEnd::Closed; 2],
                extrema,
            });
        }
        self.system.accept(&start.y)?;
        let back_start = State {
            t: start.t.iter().map(|v| -v).collect(),
            y: start.y.clone(),
        };
        let (backward, end_b, extrema_b) = self.trace(&back_start);
        // Traced backwards, the slopes' signs are reversed.
        let reverse = |mut p: LocusPoint| {
            p.omega_slope = -p.omega_slope;
            p.parameter_slope = -p.parameter_slope;
            p
        };
        extrema.extend(extrema_b.into_iter().map(|mut e| {
            e.point = reverse(e.point);
            e
        }));
        let points = backward
            .iter()
            .rev()
            .map(|s| reverse(point(&self.system, s)))
            .chain(
                std::iter::once(&start)
                    .chain(&forward)
                    .map(|s| point(&self.system, s)),
            )
            .collect();
        Ok(Locus {
            points,
            ends: [end_b, end_f],
            extrema,
        })
    }
}

/// Checks a locus start: coefficients of the family's layout, `Ω > 0`, `p` inside the
/// range, valid options.
fn check_start(
    family: &Family<'_>,
    x: &[f64],
    omega: f64,
    p: f64,
    options: &LocusOptions,
) -> Result<(), EngineError> {
    options.validate()?;
    let len = family.len();
    if x.len() != len || !x.iter().all(|v| v.is_finite()) || !(omega > 0.0) {
        return Err(EngineError::InvalidInput(format!(
            "locus start: need {len} finite coefficients and Omega > 0"
        )));
    }
    if !(options.parameter.0 <= p && p <= options.parameter.1) {
        return Err(EngineError::InvalidInput(format!(
            "parameter: the range must contain the start's value {p}"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The analytic Jacobians of both augmented systems against central differences of
    //! their own equations, at points off the locus (the equations are smooth functions of
    //! `y` once the bordering vectors are fixed).

    use std::sync::Arc;

    use nalgebra::DMatrix;

    use super::fold::Fold;
    use super::neimark_sacker::NeimarkSacker;
    use super::*;
    use crate::hb::HbOptions;
    use crate::system::{MechanicalSystem, NonlinearElement, NonlinearForce};

    /// A 2-DOF chain with a cubic spring, and optionally a velocity-dependent custom law
    /// `c q0² q0'` (Van der Pol-like), so that `Δ1` depends on `X`.
    fn system(cubic: f64, custom: bool) -> MechanicalSystem {
        struct Quadratic(f64);
        impl NonlinearForce for Quadratic {
            fn eval(&self, q: &[f64], qd: &[f64], force: &mut [f64]) {
                force[0] += self.0 * q[0] * q[0] * qd[0];
            }
            fn jacobian(&self, q: &[f64], qd: &[f64], dq: &mut [f64], dqd: &mut [f64]) {
                dq[0] += 2.0 * self.0 * q[0] * qd[0];
                dqd[0] += self.0 * q[0] * q[0];
            }
        }
        let mut elements = vec![NonlinearElement::cubic(0, None, cubic)];
        if custom {
            elements.push(NonlinearElement::Custom(Arc::new(Quadratic(0.3))));
        }
        MechanicalSystem::new(
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]),
            DMatrix::from_row_slice(2, 2, &[0.05, -0.01, -0.01, 0.04]),
            DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.5]),
            vec![0.4, 0.1],
            elements,
        )
        .unwrap()
    }

    /// Largest `|analytic − central difference|` of `∂F/∂y` relative to the column's size.
    fn derivative_error<A: Augmented>(sys: &mut A, y: &[f64]) -> f64 {
        let m = sys.unknowns();
        let (mut f, mut df) = (vec![0.0; m - 1], vec![0.0; (m - 1) * m]);
        sys.accept(y).unwrap();
        sys.evaluate(y, &mut f, &mut df).unwrap();
        let (mut fp, mut fm, mut scratch) = (vec![0.0; m - 1], vec![0.0; m - 1], df.clone());
        let mut worst = 0.0f64;
        for j in 0..m {
            let h = 1e-6 * y[j].abs().max(1e-2);
            let mut yp = y.to_vec();
            yp[j] += h;
            sys.evaluate(&yp, &mut fp, &mut scratch).unwrap();
            yp[j] -= 2.0 * h;
            sys.evaluate(&yp, &mut fm, &mut scratch).unwrap();
            let size = (0..m - 1).map(|i| df[i * m + j].abs()).fold(1e-8, f64::max);
            for i in 0..m - 1 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                worst = worst.max((fd - df[i * m + j]).abs() / size);
            }
        }
        worst
    }

    /// A point of the harmonic balance (the linear solution, perturbed) to test at.
    fn start(at_1: &MechanicalSystem, harmonics: usize, omega: f64) -> Vec<f64> {
        let hb = crate::hb::HarmonicBalance::new(
            at_1,
            HbOptions {
                harmonics,
                time_samples: None,
            },
        )
        .unwrap();
        let mut x = hb.linear_solution(omega).unwrap();
        for (i, v) in x.iter_mut().enumerate() {
            *v = 1.3 * *v + 0.05 * ((i as f64) * 0.7).sin();
        }
        x
    }

    #[test]
    fn fold_and_neimark_sacker_jacobians_match_central_differences() {
        let options = LocusOptions {
            omega: (0.5, 2.0),
            parameter: (0.0, 2.0),
            ..Default::default()
        };
        let hb = HbOptions {
            harmonics: 3,
            time_samples: None,
        };
        for custom in [false, true] {
            let (a, b) = (system(0.2, custom), system(1.1, custom));
            let x = start(&b, 3, 1.1);
            // Between two systems, and by nonlinear scale.
            let mut between = Family::between(&a, &b, hb).unwrap();
            let mut scale = Family::nonlinear_scale(&b, hb).unwrap();
            for family in [&mut between, &mut scale] {
                let (mut fold, y) = Fold::new(family, &x, 1.1, 0.7, &options);
                let e = derivative_error(&mut fold, &y);
                assert!(e < 1e-6, "fold, custom {custom}: {e:e}");
                let (mut ns, y) = NeimarkSacker::new(family, &x, 1.1, 0.7, 0.31, &options);
                let e = derivative_error(&mut ns, &y);
                assert!(e < 1e-6, "Neimark-Sacker, custom {custom}: {e:e}");
            }
        }
    }
}

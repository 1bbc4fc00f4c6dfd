//! Several periodic solutions at one frequency by deflated Newton, and the isolas of a
//! general system found from them.
//!
//! **Deflation** (Farrell, Birkisson & Funke, *Deflation techniques for finding distinct
//! solutions of nonlinear partial differential equations*, SIAM J. Sci. Comput. 37, 2015):
//! once roots `r_1 … r_m` of the harmonic-balance residual `R(X) = R(X, Ω)` at a fixed
//! `Ω` are known, Newton is run on the deflated residual
//! `G(X) = M(X) R(X)`, `M(X) = Π_i (1 / ‖X − r_i‖^p + σ)`, which has the same roots as `R`
//! except the `r_i` (near them `G` grows without bound instead of vanishing), so Newton
//! converges to another root or fails. Norms are in the scaled variables `X / s`, `s` the
//! largest harmonic coefficient of the linear solution and of the known roots, so that
//! `σ = 1` means "undeflated far from every known root" whatever the units; `p = 2` and
//! `σ = 1` by default ([`DeflationOptions`]).
//!
//! The Jacobian of `G` is the rank-one update `M J + R ∇Mᵀ`; by Sherman–Morrison its
//! Newton step is the undeflated step `δ = −J⁻¹ R` scaled by `1 / (1 − ∇(ln M) · δ)`, so
//! each iteration factors only `J` (with [`crate::linalg::LuWorkspace`], no allocation in
//! the loop). Steps are damped by backtracking on `M ‖R‖∞`. A start is converged when
//! `‖R‖∞ ≤ tolerance · ‖f‖∞` and the scaled update is below `√tolerance`, the same test as
//! the continuation's corrector.
//!
//! **Starts** are deterministic: the linear solution at `Ω` multiplied by each of a
//! geometric range of amplitude factors and shifted in phase (harmonic `k` rotated by
//! `k φ`, a time shift) by each of `phases` angles evenly spaced over a period; then every
//! root, known or found, scaled by 0.8 and 1.25 and shifted by ±0.3 rad. After every new
//! root the same start is tried again with the root deflated (Farrell et al.'s strategy),
//! until it fails; then the next start. The cost is about
//! `(amplitudes · phases + 4 · roots) · max_iterations` residual-and-Jacobian evaluations
//! per frequency at most (a few milliseconds for 2 DOFs and 5 harmonics).
//!
//! **What is guaranteed:** every solution returned satisfies the convergence test above
//! and is distinct (scaled distance above `1e-6`) from every other one and from the known
//! roots. **What is not:** that every solution is found. Deflation finds the roots whose
//! basins of attraction (of the damped, deflated Newton map) contain one of the starts:
//! a solution whose shape is far from every scaled and shifted linear solution (e.g. one
//! localised on a DOF the linear response hardly moves, or an amplitude beyond the largest
//! factor) can be missed, and so, often, can a root within a few per cent of a known one
//! (the two solutions near a fold), which sits inside the known root's pole of `M`.
//! There is no count of how many solutions exist (unlike a one-term balance reduced to a
//! polynomial, whose roots are all found).
//!
//! **Isolas** ([`isolas`]): at each of `probes` frequencies evenly spaced inside the range,
//! the solutions of the main branch and of the branches already found are located there
//! (each branch segment that crosses the probe, interpolated and corrected) and deflated;
//! every further solution is continued with [`crate::continuation::trace_from`], and a branch
//! that closes on itself ([`crate::continuation::Termination::Closed`]) inside the range is an
//! isola, analysed with [`crate::frf::analyse`] (Hill stability and bifurcations) like the
//! main branch ([`crate::isola::isolas_from`]); [`detached`] keeps the branches that leave
//! the range as well ([`crate::isola::detached_from`]). A branch lying entirely between two
//! probe frequencies, or whose solutions no start reaches, is missed: the probe spacing and
//! the amplitude range are the resolution of the search.

use std::f64::consts::PI;

use crate::frf::{FrequencyResponse, FrfOptions};
use crate::hb::{cos_slot, sin_slot, HarmonicBalance};
use crate::isola::{detached_from, isolas_from, Detached};
use crate::linalg::LuWorkspace;
use crate::system::MechanicalSystem;
use crate::EngineError;

/// Scaled distance (`‖x − y‖∞ / s`) below which two solutions are the same.
const SAME: f64 = 1e-6;

/// An iterate farther than this many times the largest start amplitude has diverged.
const BLOW_UP: f64 = 1e3;

/// (amplitude factor, phase shift) applied to every root, known or found, for the last
/// starts.
const ROOT_PERTURBATIONS: [(f64, f64); 4] = [(0.8, 0.0), (1.25, 0.0), (1.0, 0.3), (1.0, -0.3)];

/// Options of the deflated Newton search at one frequency (typed, with defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeflationOptions {
    /// Smallest and largest factor multiplying the linear solution in the starts.
    pub amplitude_range: [f64; 2],
    /// Number of amplitude factors, geometrically spaced over `amplitude_range`.
    pub amplitudes: usize,
    /// Number of phase shifts per amplitude, evenly spaced over a period.
    pub phases: usize,
    /// The exponent `p` of the deflation operator.
    pub power: f64,
    /// The shift `σ` of the deflation operator (`0` deflates everywhere, which can stall
    /// Newton far from the known roots).
    pub shift: f64,
    /// Newton iterations per start.
    pub max_iterations: usize,
    /// Converged when `‖R‖∞ ≤ tolerance · ‖f‖∞` and the scaled update is below
    /// `√tolerance`.
    pub tolerance: f64,
    /// Bound on the number of new solutions per frequency.
    pub max_solutions: usize,
}

impl Default for DeflationOptions {
    fn default() -> Self {
        Self {
            amplitude_range: [0.1, 30.0],
            amplitudes: 8,
            phases: 4,
            power: 2.0,
            shift: 1.0,
            max_iterations: 40,
            tolerance: 1e-10,
            max_solutions: 32,
        }
    }
}

impl DeflationOptions {
    fn validate(&self) -> Result<(), EngineError> {
        let bad = |m: &str| Err(EngineError::InvalidInput(m.into()));
        let [lo, hi] = self.amplitude_range;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return bad("amplitude_range: need 0 < min <= max, both finite");
        }
        if self.amplitudes == 0 || self.phases == 0 {
            return bad("amplitudes and phases: at least 1 each");
        }
        if self.amplitudes > 1 && lo == hi {
            return bad("amplitude_range: several amplitudes need min < max");
        }
        if !(self.power.is_finite() && self.power > 0.0) {
            return bad("power: the deflation exponent must be positive and finite");
        }
        if !(self.shift.is_finite() && self.shift >= 0.0) {
            return bad("shift: the deflation shift must be non-negative and finite");
        }
        if self.max_iterations == 0 || self.max_solutions == 0 {
            return bad("max_iterations and max_solutions: at least 1 each");
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1e-2) {
            return bad("tolerance: must be in (0, 0.01)");
        }
        Ok(())
    }

    /// The amplitude factors of the starts, smallest first.
    fn factors(&self) -> impl Iterator<Item = f64> + '_ {
        let [lo, hi] = self.amplitude_range;
        let n = self.amplitudes;
        (0..n).map(move |i| {
            if n == 1 {
                lo
            } else {
                lo * (hi / lo).powf(i as f64 / (n - 1) as f64)
            }
        })
    }
}

/// Scratch memory of deflated Newton for one harmonic-balance layout, allocated once and
/// reused for every start and frequency.
pub struct DeflatedNewton {
    options: DeflationOptions,
    len: usize,
    harmonics: usize,
    dofs: usize,
    residual_scale: f64,
    r: Vec<f64>,
    jx: Vec<f64>,
    jo: Vec<f64>,
    lu: LuWorkspace,
    rhs: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    x: Vec<f64>,
    start: Vec<f64>,
}

impl DeflatedNewton {
    /// Workspace for the layout of `hb` (checks the options).
    pub fn new(hb: &HarmonicBalance<'_>, options: DeflationOptions) -> Result<Self, EngineError> {
        options.validate()?;
        let len = hb.len();
        let force = hb
            .system()
            .forcing()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        Ok(Self {
            options,
            len,
            harmonics: hb.harmonics(),
            dofs: hb.system().dofs(),
            residual_scale: if force > 0.0 { force } else { 1.0 },
            r: vec![0.0; len],
            jx: vec![0.0; len * len],
            jo: vec![0.0; len],
            lu: LuWorkspace::new(len),
            rhs: vec![0.0; len],
            step: vec![0.0; len],
            trial: vec![0.0; len],
            x: vec![0.0; len],
            start: vec![0.0; len],
        })
    }

    /// Every solution at `omega` reachable from the starts (module docs) other than the
    /// `known` ones, which are deflated from the outset. `hb` must have the layout this
    /// workspace was made for.
    pub fn search(
        &mut self,
        hb: &mut HarmonicBalance<'_>,
        omega: f64,
        known: &[Vec<f64>],
    ) -> Result<Vec<Vec<f64>>, EngineError> {
        if hb.len() != self.len || hb.harmonics() != self.harmonics {
            return Err(EngineError::InvalidInput(
                "harmonic balance: not the layout the deflation workspace was made for".into(),
            ));
        }
        if !(omega.is_finite() && omega > 0.0) {
            return Err(EngineError::InvalidInput(format!(
                "omega: must be positive and finite, got {omega}"
            )));
        }
        if let Some(k) = known
            .iter()
            .find(|k| k.len() != self.len || !k.iter().all(|v| v.is_finite()))
        {
            return Err(EngineError::InvalidInput(format!(
                "known solutions: each needs {} finite coefficients, got {} values",
                self.len,
                k.len()
            )));
        }
        let linear = hb.linear_solution(omega)?;
        let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let linear_size = inf(&linear);
        let scale = known.iter().fold(linear_size, |m, k| m.max(inf(k)));
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(EngineError::InvalidInput(
                "forcing: the starts scale the linear response, which is zero (no forcing)".into(),
            ));
        }
        let opts = self.options;
        let bound = BLOW_UP * scale.max(opts.amplitude_range[1] * linear_size);
        let mut roots: Vec<Vec<f64>> = known.to_vec();
        let mut found = Vec::new();
        let (n, h) = (self.dofs, self.harmonics);
        for factor in opts.factors() {
            for j in 0..opts.phases {
                let phi = 2.0 * PI * j as f64 / opts.phases as f64;
                rotate(&linear, factor, phi, n, h, &mut self.start);
                if self.run_start(hb, omega, &mut roots, &mut found, scale, bound) {
                    return Ok(found);
                }
            }
        }
        // Then every root, known or found (including those found on the way), scaled and
        // shifted a little in phase.
        let mut i = 0;
        while i < roots.len() {
            for (f, phi) in ROOT_PERTURBATIONS {
                rotate(&roots[i], f, phi, n, h, &mut self.start);
                if self.run_start(hb, omega, &mut roots, &mut found, scale, bound) {
                    return Ok(found);
                }
            }
            i += 1;
        }
        Ok(found)
    }

    /// Deflated Newton from `self.start`, restarted from it after every new root (pushed
    /// to `roots` and `found`) with that root deflated, until it fails. True when
    /// `max_solutions` are found.
    fn run_start(
        &mut self,
        hb: &mut HarmonicBalance<'_>,
        omega: f64,
        roots: &mut Vec<Vec<f64>>,
        found: &mut Vec<Vec<f64>>,
        scale: f64,
        bound: f64,
    ) -> bool {
        loop {
            if found.len() >= self.options.max_solutions {
                return true;
            }
            self.x.copy_from_slice(&self.start);
            if !self.solve(hb, omega, roots, scale, bound)
                || roots.iter().any(|r| distance(&self.x, r, scale) < SAME)
            {
                return false;
            }
            roots.push(self.x.clone());
            found.push(self.x.clone());
        }
    }

    /// `ln M(x)` for the roots, or `None` at a root (infinite deflation).
    fn log_deflation(&self, x: &[f64], roots: &[Vec<f64>], scale: f64) -> Option<f64> {
        let (p, sigma) = (self.options.power, self.options.shift);
        let mut log_m = 0.0;
        for r in roots {
            let d2 = squared_distance(x, r, scale);
            if d2 == 0.0 {
                return None;
            }
            log_m += (d2.powf(-0.5 * p) + sigma).ln();
        }
        Some(log_m)
    }

    /// Damped deflated Newton from `self.x` in place; true when converged.
    fn solve(
        &mut self,
        hb: &mut HarmonicBalance<'_>,
        omega: f64,
        roots: &[Vec<f64>],
        scale: f64,
        bound: f64,
    ) -> bool {
        let (len, p, sigma) = (self.len, self.options.power, self.options.shift);
        let tolerance = self.options.tolerance;
        let rho = self.residual_scale;
        let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        for _ in 0..self.options.max_iterations {
            hb.residual_jacobian(&self.x, omega, &mut self.r, &mut self.jx, &mut self.jo);
            let r0 = inf(&self.r);
            let Some(log_m0) = self.log_deflation(&self.x, roots, scale) else {
                return false;
            };
            if !r0.is_finite() {
                return false;
            }
            self.lu.matrix_mut().copy_from_slice(&self.jx);
            if self.lu.factor().is_err() {
                return false;
            }
            for i in 0..len {
                self.rhs[i] = -self.r[i];
            }
            self.lu.solve(&self.rhs, &mut self.step);
            // Sherman–Morrison: the deflated step is the Newton step times 1 / (1 − u),
            // u = ∇(ln M) · δ, ∇ ln m_i = −p d_i^(−p−2) (x − r_i) / (s² m_i).
            let mut u = 0.0;
            for r in roots {
                let d2 = squared_distance(&self.x, r, scale);
                let m_i = d2.powf(-0.5 * p) + sigma;
                let dot: f64 = (0..len)
                    .map(|k| (self.x[k] - r[k]) * self.step[k])
                    .sum::<f64>()
                    / (scale * scale);
                u += -p * d2.powf(-0.5 * p - 1.0) * dot / m_i;
            }
            let tau = 1.0 / (1.0 - u);
            if !tau.is_finite() {
                return false;
            }
            let log_g0 = log_m0 + r0.ln();
            let mut lambda = 1.0;
            loop {
                for k in 0..len {
                    self.trial[k] = self.x[k] + lambda * tau * self.step[k];
                }
                hb.residual(&self.trial, omega, &mut self.r);
                let r1 = inf(&self.r);
                let log_g1 = self
                    .log_deflation(&self.trial, roots, scale)
                    .map_or(f64::INFINITY, |l| l + r1.ln());
                if (log_g1.is_finite() && log_g1 < log_g0) || r1 == 0.0 || lambda < 1e-3 {
                    break;
                }
                lambda *= 0.5;
            }
            if !self.trial.iter().all(|v| v.is_finite()) || inf(&self.trial) > bound {
                return false;
            }
            let update = lambda * tau.abs() * inf(&self.step) / scale;
            self.x.copy_from_slice(&self.trial);
            // `self.r` holds R at the accepted iterate.
            if update <= tolerance.sqrt() && inf(&self.r) <= tolerance * rho {
                return true;
            }
        }
        false
    }
}

/// `out` = `x` times `factor`, harmonic `k` rotated by `k φ` (a shift in time by `φ / Ω`).
fn rotate(x: &[f64], factor: f64, phi: f64, n: usize, h: usize, out: &mut [f64]) {
    for i in 0..n {
        out[i] = factor * x[i];
        for k in 1..=h {
            let (s, c) = (k as f64 * phi).sin_cos();
            let (a, b) = (x[cos_slot(k) * n + i], x[sin_slot(k) * n + i]);
            out[cos_slot(k) * n + i] = factor * (a * c + b * s);
            out[sin_slot(k) * n + i] = factor * (b * c - a * s);
        }
    }
}

fn squared_distance(x: &[f64], r: &[f64], scale: f64) -> f64 {
    x.iter()
        .zip(r)
        .map(|(a, b)| ((a - b) / scale).powi(2))
        .sum()
}

/// `‖x − y‖∞ / s`.
fn distance(x: &[f64], y: &[f64], scale: f64) -> f64 {
    x.iter()
        .zip(y)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / scale))
}

/// Every solution of the harmonic balance of `hb` at `omega` reachable from the starts of
/// `options` (module docs), other than the `known` ones (deflated from the outset): a
/// one-call form of [`DeflatedNewton::search`].
pub fn solutions(
    hb: &mut HarmonicBalance<'_>,
    omega: f64,
    known: &[Vec<f64>],
    options: &DeflationOptions,
) -> Result<Vec<Vec<f64>>, EngineError> {
    let mut newton = DeflatedNewton::new(hb, *options)?;
    newton.search(hb, omega, known)
}

/// Options of the isola search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsolaSearchOptions {
    /// Probe frequencies, evenly spaced strictly inside the range: range / (probes + 1)
    /// is the resolution in Ω.
    pub probes: usize,
    pub deflation: DeflationOptions,
}

impl Default for IsolaSearchOptions {
    fn default() -> Self {
        Self {
            probes: 40,
            deflation: DeflationOptions::default(),
        }
    }
}

/// The isolas of `system` over the range of `options`: closed branches of periodic
/// solutions that the main branch `main` (computed with the same `options`) does not
/// reach, each with its stability and bifurcations, with the solutions at each probe
/// found by deflated Newton ([`crate::isola::isolas_from`]; module docs: what is found
/// and what can be missed).
pub fn isolas(
    system: &MechanicalSystem,
    options: &FrfOptions,
    main: &FrequencyResponse,
    search: &IsolaSearchOptions,
) -> Result<Vec<FrequencyResponse>, EngineError> {
    let hb = HarmonicBalance::new(system, options.hb)?;
    let mut newton = DeflatedNewton::new(&hb, search.deflation)?;
    isolas_from(
        system,
        options,
        main,
        search.probes,
        |corrector, omega, known| newton.search(corrector.hb(), omega, known),
    )
}

/// Every branch of `system` over the range of `options` that the main branch `main` does
/// not reach, isolas and branches leaving the range alike ([`crate::isola::detached_from`]),
/// with the solutions at each probe found by deflated Newton as for [`isolas`].
pub fn detached(
    system: &MechanicalSystem,
    options: &FrfOptions,
    main: &FrequencyResponse,
    search: &IsolaSearchOptions,
) -> Result<Vec<Detached>, EngineError> {
    let hb = HarmonicBalance::new(system, options.hb)?;
    let mut newton = DeflatedNewton::new(&hb, search.deflation)?;
    detached_from(
        system,
        options,
        main,
        search.probes,
        |corrector, omega, known| newton.search(corrector.hb(), omega, known),
    )
}

//! Pseudo-arclength continuation of harmonic-balance solutions in the forcing frequency Ω.
//!
//! The path `y(s) = (X(s), Ω(s))` of `R(X, Ω) = 0` is followed in scaled variables
//! `z = y / σ` (`σ_X` = the current largest coefficient, `σ_Ω` = the width of the range),
//! so a step of length `ds` is a relative change of the response or of Ω. Each step is a
//! tangent predictor and a Newton corrector on the bordered system
//! `[∂R/∂X σ ; τᵀ] Δz = −[R; τ·(z − z_prev) − ds]` (solved in scaled unknowns, see
//! [`Corrector`]); a corrected point farther from the predictor than `ds` is refused. The step grows when the
//! corrector converges in few iterations and halves when it fails, within
//! `[min_step, max_step]`; a step below `min_step` or more than `max_points` points ends
//! the branch with a report, never a loop. Folds are passed in both directions because
//! the constraint fixes the arclength, not Ω.

use std::marker::PhantomData;

use crate::hb::HarmonicBalance;
use crate::linalg::LuWorkspace;
use crate::EngineError;

/// A residual `R(X, Ω) = 0` that can be continued in Ω: the full harmonic balance
/// ([`HarmonicBalance`]) or the condensed one ([`crate::condensed::CondensedBalance`]),
/// whose unknowns are the harmonics of the DOFs with a nonlinear element only.
pub trait Balance {
    /// Number of unknowns.
    fn len(&self) -> usize;
    /// The residual's natural scale (the largest forcing amplitude; 1 without forcing):
    /// Newton converges when `‖R‖∞ ≤ tolerance · scale`.
    fn residual_scale(&self) -> f64;
    /// `R(X, Ω)` into `r`.
    fn residual(&mut self, x: &[f64], omega: f64, r: &mut [f64]);
    /// `R`, `∂R/∂X` (row-major `len × len`) and `∂R/∂Ω`.
    fn residual_jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jx: &mut [f64],
        jo: &mut [f64],
    );
    /// Multiplies every nonlinear force by `scale` (the homotopy of the first point).
    fn set_nonlinear_scale(&mut self, scale: f64);
    /// The solution without nonlinear forces at `Ω` (the start of a branch).
    fn linear_solution(&mut self, omega: f64) -> Result<Vec<f64>, EngineError>;

    /// Largest relative difference between the analytic Jacobian and central finite
    /// differences at `(X, Ω)` (the check mode): `max |J − J_fd| / max(1, max |J|)`.
    fn check_jacobian(&mut self, x: &[f64], omega: f64) -> f64 {
        let len = self.len();
        let (mut r, mut jx, mut jo) = (vec![0.0; len], vec![0.0; len * len], vec![0.0; len]);
        self.residual_jacobian(x, omega, &mut r, &mut jx, &mut jo);
        let scale = jx.iter().chain(&jo).fold(1.0f64, |m, v| m.max(v.abs()));
        let (mut rp, mut rm) = (vec![0.0; len], vec![0.0; len]);
        let mut xp = x.to_vec();
        let mut worst = 0.0f64;
        for col in 0..=len {
            let h;
            if col < len {
                h = 1e-6 * x[col].abs().max(1e-3);
                xp[col] = x[col] + h;
                self.residual(&xp, omega, &mut rp);
                xp[col] = x[col] - h;
                self.residual(&xp, omega, &mut rm);
                xp[col] = x[col];
            } else {
                h = 1e-6 * omega.abs().max(1e-3);
                self.residual(x, omega + h, &mut rp);
                self.residual(x, omega - h, &mut rm);
            }
            for row in 0..len {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                let an = if col < len {
                    jx[row * len + col]
                } else {
                    jo[row]
                };
                worst = worst.max((fd - an).abs() / scale);
            }
        }
        worst
    }
}

/// [`Balance::residual_scale`] of a system forced by `forcing`: its largest amplitude, or 1
/// without forcing.
pub fn forcing_scale(forcing: &[f64]) -> f64 {
    let force = forcing.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if force > 0.0 {
        force
    } else {
        1.0
    }
}

impl Balance for HarmonicBalance<'_> {
    fn len(&self) -> usize {
        HarmonicBalance::len(self)
    }
    fn residual_scale(&self) -> f64 {
        forcing_scale(self.system().forcing())
    }
    fn residual(&mut self, x: &[f64], omega: f64, r: &mut [f64]) {
        HarmonicBalance::residual(self, x, omega, r)
    }
    fn residual_jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jx: &mut [f64],
        jo: &mut [f64],
    ) {
        HarmonicBalance::residual_jacobian(self, x, omega, r, jx, jo)
    }
    fn set_nonlinear_scale(&mut self, scale: f64) {
        HarmonicBalance::set_nonlinear_scale(self, scale)
    }
    fn linear_solution(&mut self, omega: f64) -> Result<Vec<f64>, EngineError> {
        HarmonicBalance::linear_solution(self, omega)
    }
}

/// Options of a continuation run (typed, with defaults suited to normalised systems).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationOptions {
    /// First frequency of the range; the branch starts here from the linear solution.
    pub omega_start: f64,
    /// Last frequency of the range (may be below `omega_start` to sweep downwards).
    pub omega_end: f64,
    /// Initial step (scaled arclength).
    pub initial_step: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Bound on the number of points of a branch.
    pub max_points: usize,
    /// Newton converges when `‖R‖∞ ≤ tolerance · ‖f‖∞` (the largest forcing amplitude) and
    /// the scaled update is below `tolerance.sqrt()`.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Corrector iterations at which the step is kept; fewer grow it, more shrink it.
    pub target_iterations: usize,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            omega_start: 0.5,
            omega_end: 1.5,
            initial_step: 0.02,
            min_step: 1e-7,
            max_step: 0.1,
            max_points: 5000,
            tolerance: 1e-10,
            max_iterations: 12,
            target_iterations: 4,
        }
    }
}

impl ContinuationOptions {
    fn validate(&self) -> Result<(), EngineError> {
        let bad = |m: &str| Err(EngineError::InvalidInput(m.into()));
        if !(self.omega_start.is_finite() && self.omega_end.is_finite()) {
            return bad("omega: the range must be finite");
        }
        if self.omega_start <= 0.0 || self.omega_end <= 0.0 {
            return bad("omega: frequencies must be positive");
        }
        if self.omega_start == self.omega_end {
            return bad("omega: the frequency range is empty");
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
        if self.max_points < 2 || self.max_iterations == 0 || self.target_iterations == 0 {
            return bad("max_points >= 2, max_iterations >= 1 and target_iterations >= 1 required");
        }
        Ok(())
    }
}

/// One converged point of a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    pub omega: f64,
    /// Harmonic coefficients (layout of [`HarmonicBalance`]).
    pub x: Vec<f64>,
    /// Unit tangent `dy/ds` in original variables `(X, Ω)`, oriented along the branch.
    pub tangent: Vec<f64>,
    /// Scaled arclength step that led to this point (0 for the first).
    pub step: f64,
}

impl BranchPoint {
    /// `dΩ/ds`: changes sign at a fold.
    pub fn omega_slope(&self) -> f64 {
        *self.tangent.last().unwrap_or(&0.0)
    }
}

/// Why a branch ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Termination {
    /// The branch reached the end of the frequency range.
    Completed,
    /// The branch left the range through its start (it turned back).
    LeftRange { omega: f64 },
    /// The corrector failed even at the minimum step.
    StepTooSmall { omega: f64 },
    /// `max_points` points were computed before the end of the range.
    MaxPoints { omega: f64 },
    /// The branch came back to its first point: a closed curve (an isola), complete.
    Closed,
    /// A crossing branch reached another branch point of the branch it crossed
    /// ([`crate::branching`]): complete from one branch point to the other.
    Joined { omega: f64 },
}

impl Termination {
    /// [`Termination::Completed`] covers the whole range and [`Termination::Closed`] the
    /// whole closed curve; a branch that turned back and left through its start has not
    /// reached the far end.
    pub fn is_complete(&self) -> bool {
        matches!(self, Self::Completed | Self::Closed | Self::Joined { .. })
    }
}

/// A continued branch: its points and why it ended. A branch that ends early keeps every
/// point it computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub points: Vec<BranchPoint>,
    pub termination: Termination,
}

/// Scratch memory and state of the corrector, reused for every step (no allocation per
/// Newton iteration).
///
/// Every linear solve is done in scaled unknowns `z = y / σ` with the residual rows divided
/// by `ρ` (the largest forcing amplitude): the bordered matrix is
/// `[∂R/∂X σ_X/ρ  ∂R/∂Ω σ_Ω/ρ; τ]` with `τ` a unit vector of the scaled space, so its
/// entries are of order one whatever the units of the system (a response of 1e-8 m is
/// treated like one of 1).
///
/// Generic over the [`Balance`] it corrects; `Corrector<'_, '_>` is the full harmonic
/// balance's.
pub struct Corrector<'h, 'a, B: Balance = HarmonicBalance<'a>> {
    hb: &'h mut B,
    _system: PhantomData<&'a ()>,
    options: ContinuationOptions,
    len: usize,
    r: Vec<f64>,
    jx: Vec<f64>,
    jo: Vec<f64>,
    lu: LuWorkspace,
    row: Vec<f64>,
    rhs: Vec<f64>,
    dz: Vec<f64>,
    residual_scale: f64,
    omega_scale: f64,
}

impl<'h, 'a, B: Balance> Corrector<'h, 'a, B> {
    pub fn new(hb: &'h mut B, options: ContinuationOptions) -> Result<Self, EngineError> {
        options.validate()?;
        let len = hb.len();
        let residual_scale = hb.residual_scale();
        Ok(Self {
            hb,
            _system: PhantomData,
            options,
            len,
            r: vec![0.0; len],
            jx: vec![0.0; len * len],
            jo: vec![0.0; len],
            lu: LuWorkspace::new(len + 1),
            row: vec![0.0; len + 1],
            rhs: vec![0.0; len + 1],
            dz: vec![0.0; len + 1],
            residual_scale,
            omega_scale: (options.omega_end - options.omega_start).abs(),
        })
    }

    pub fn hb(&mut self) -> &mut B {
        self.hb
    }

    pub fn options(&self) -> &ContinuationOptions {
        &self.options
    }

    /// `(σ_X, σ_Ω)` at `x`: the largest |coefficient| (1 for the zero vector) and the width
    /// of the frequency range.
    pub fn scales(&self, x: &[f64]) -> (f64, f64) {
        let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (
            if m > 0.0 && m.is_finite() { m } else { 1.0 },
            self.omega_scale,
        )
    }

    /// `v / σ` (a direction in original variables, scaled) normalised to unit length.
    fn scaled_unit(&self, v: &[f64], sx: f64, so: f64, out: &mut [f64]) -> Result<(), EngineError> {
        let len = self.len;
        for i in 0..len {
            out[i] = v[i] / sx;
        }
        out[len] = v[len] / so;
        let norm = out.iter().map(|c| c * c).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(EngineError::Singular("zero or non-finite direction".into()));
        }
        out.iter_mut().for_each(|c| *c /= norm);
        Ok(())
    }

    /// Evaluates `R`, `∂R/∂X`, `∂R/∂Ω` at `(x, Ω)`, fills the scaled bordered matrix with
    /// `self.row` as last row and factors it.
    fn factor_at(&mut self, x: &[f64], omega: f64, sx: f64, so: f64) -> Result<(), EngineError> {
        self.hb
            .residual_jacobian(x, omega, &mut self.r, &mut self.jx, &mut self.jo);
        let (len, m) = (self.len, self.len + 1);
        let (cx, co) = (sx / self.residual_scale, so / self.residual_scale);
        let a = self.lu.matrix_mut();
        for i in 0..len {
            for j in 0..len {
                a[i * m + j] = self.jx[i * len + j] * cx;
            }
            a[i * m + len] = self.jo[i] * co;
        }
        a[len * m..].copy_from_slice(&self.row);
        self.lu.factor()
    }

    /// Factors the scaled bordered matrix at `(x, Ω)` with `direction` (original
    /// variables, scaled to a unit vector) as its last row; returns the scales `(σ_X, σ_Ω)`.
    fn factor_bordered(
        &mut self,
        x: &[f64],
        omega: f64,
        direction: &[f64],
    ) -> Result<(f64, f64), EngineError> {
        let (sx, so) = self.scales(x);
        self.set_row(direction, sx, so)?;
        self.factor_at(x, omega, sx, so)?;
        Ok((sx, so))
    }

    /// The bordered matrix's last row: `direction / σ`, normalised (an error when the
    /// direction is zero or not finite).
    fn set_row(&mut self, direction: &[f64], sx: f64, so: f64) -> Result<(), EngineError> {
        let mut row = std::mem::take(&mut self.row);
        let scaled = self.scaled_unit(direction, sx, so, &mut row);
        self.row = row;
        scaled
    }

    /// Newton at fixed Ω, damped by backtracking on `‖R‖∞` (so that a start far from the
    /// solution, e.g. the linear response of a strongly nonlinear system, still converges):
    /// solves `R(X, Ω) = 0` from `x` in place within `max_iterations`.
    pub fn solve_fixed_omega(
        &mut self,
        x: &mut [f64],
        omega: f64,
        max_iterations: usize,
    ) -> Result<usize, EngineError> {
        let len = self.len;
        let mut trial = vec![0.0; len];
        self.row.fill(0.0);
        self.row[len] = 1.0;
        for it in 1..=max_iterations {
            let (sx, so) = self.scales(x);
            self.factor_at(x, omega, sx, so)?;
            let r0 = self.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..len {
                self.rhs[i] = -self.r[i] / self.residual_scale;
            }
            self.rhs[len] = 0.0;
            self.lu.solve(&self.rhs, &mut self.dz);
            let mut lambda = 1.0;
            loop {
                for i in 0..len {
                    trial[i] = x[i] + lambda * sx * self.dz[i];
                }
                self.hb.residual(&trial, omega, &mut self.r);
                let r1 = self.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if (r1.is_finite() && r1 < r0) || lambda < 1e-3 {
                    break;
                }
                lambda *= 0.5;
            }
            if !trial.iter().all(|v| v.is_finite()) {
                break;
            }
            x.copy_from_slice(&trial);
            self.dz.iter_mut().for_each(|d| *d *= lambda);
            if self.converged(x, omega)? {
                return Ok(it);
            }
        }
        Err(EngineError::Diverged(format!(
            "Newton did not converge at Omega = {omega:e}"
        )))
    }

    /// Converged when the last scaled update is below `sqrt(tolerance)` and
    /// `‖R‖∞ ≤ tolerance · ρ`.
    fn converged(&mut self, x: &[f64], omega: f64) -> Result<bool, EngineError> {
        let step = self.dz.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if step > self.options.tolerance.sqrt() {
            return Ok(false);
        }
        self.hb.residual(x, omega, &mut self.r);
        let rn = self.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        Ok(rn <= self.options.tolerance * self.residual_scale)
    }

    /// Unit tangent at a converged `(x, Ω)` (original variables; unit length in the scaled
    /// variables of `x`), oriented to have a positive scaled product with `previous`.
    pub fn tangent(
        &mut self,
        x: &[f64],
        omega: f64,
        previous: &[f64],
    ) -> Result<Vec<f64>, EngineError> {
        let len = self.len;
        let (sx, so) = self.factor_bordered(x, omega, previous)?;
        self.rhs.fill(0.0);
        self.rhs[len] = 1.0;
        self.lu.solve(&self.rhs, &mut self.dz);
        let norm = self.dz.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(EngineError::Singular(format!(
                "no tangent at Omega = {omega:e}"
            )));
        }
        let dot: f64 = self.dz.iter().zip(&self.row).map(|(a, b)| a * b).sum();
        let sign = if dot < 0.0 { -1.0 } else { 1.0 };
        let mut t = vec![0.0; len + 1];
        for i in 0..len {
            t[i] = sign * self.dz[i] / norm * sx;
        }
        t[len] = sign * self.dz[len] / norm * so;
        Ok(t)
    }

    /// At a branch point `(x, Ω)` of a branch whose unit tangent there is close to
    /// `along`: the unit direction (original variables, unit length in the scaled ones)
    /// of the other branch through it. There `[∂R/∂X ∂R/∂Ω]` has a two-dimensional null
    /// space, so the bordered matrix `[∂R/∂X σ ∂R/∂Ω σ; τᵀ]` with `τ` = `along` is
    /// singular, and its null vector (found by inverse iteration) is the null direction
    /// orthogonal to `along`: the crossing branch's tangent.
    pub fn null_direction(
        &mut self,
        x: &[f64],
        omega: f64,
        along: &[f64],
    ) -> Result<Vec<f64>, EngineError> {
        let len = self.len;
        let (sx, so) = self.factor_bordered(x, omega, along)?;
        // A start with a component along every direction (no symmetry of the system can
        // make it orthogonal to the null vector).
        let mut v: Vec<f64> = (0..=len).map(|i| (0.7 * i as f64 + 0.3).sin()).collect();
        for _ in 0..4 {
            self.lu.solve(&v, &mut self.dz);
            let norm = self.dz.iter().map(|c| c * c).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(EngineError::Singular(format!(
                    "no null direction at Omega = {omega:e}"
                )));
            }
            v.iter_mut().zip(&self.dz).for_each(|(a, b)| *a = b / norm);
        }
        // Exactly orthogonal to `along` in the scaled variables.
        let dot: f64 = v.iter().zip(&self.row).map(|(a, b)| a * b).sum();
        v.iter_mut().zip(&self.row).for_each(|(a, b)| *a -= dot * b);
        let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
        Ok((0..=len)
            .map(|i| v[i] / norm * if i < len { sx } else { so })
            .collect())
    }

    /// Largest scaled difference between two points (scales of the first).
    pub fn distance(&self, x: &[f64], omega: f64, y: &[f64], w: f64) -> f64 {
        let (sx, so) = self.scales(x);
        x.iter().zip(y).fold((omega - w).abs() / so, |m, (a, b)| {
            m.max((a - b).abs() / sx)
        })
    }

    /// Cosine of the angle between two directions (original variables), both measured in
    /// the scaled variables of `x`.
    pub fn cosine(&self, x: &[f64], a: &[f64], b: &[f64]) -> f64 {
        let (sx, so) = self.scales(x);
        let len = self.len;
        let w = |i: usize| if i < len { sx } else { so };
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for i in 0..=len {
            let (p, q) = (a[i] / w(i), b[i] / w(i));
            ab += p * q;
            aa += p * p;
            bb += q * q;
        }
        ab / (aa * bb).sqrt()
    }

    /// One pseudo-arclength step of scaled length `ds` from the point `(x, Ω)` with unit
    /// tangent `t` (from [`Self::tangent`] at that point). Returns the corrected point and
    /// the corrector iterations.
    pub fn step(
        &mut self,
        x: &[f64],
        omega: f64,
        t: &[f64],
        ds: f64,
    ) -> Result<(Vec<f64>, f64, usize), EngineError> {
        let len = self.len;
        let (sx, so) = self.scales(x);
        self.set_row(t, sx, so)?;
        let mut y: Vec<f64> = (0..len).map(|i| x[i] + ds * t[i]).collect();
        let mut w = omega + ds * t[len];
        for it in 1..=self.options.max_iterations {
            self.factor_at(&y, w, sx, so)?;
            let arc: f64 = (0..len)
                .map(|i| self.row[i] * (y[i] - x[i]) / sx)
                .sum::<f64>()
                + self.row[len] * (w - omega) / so
                - ds;
            for i in 0..len {
                self.rhs[i] = -self.r[i] / self.residual_scale;
            }
            self.rhs[len] = -arc;
            self.lu.solve(&self.rhs, &mut self.dz);
            for i in 0..len {
                y[i] += sx * self.dz[i];
            }
            w += so * self.dz[len];
            if !(w.is_finite() && w > 0.0 && y.iter().all(|v| v.is_finite())) {
                break;
            }
            if self.converged(&y, w)? {
                // The arclength hyperplane can cut the branch more than once; a corrector
                // that lands farther from the predictor than the step itself has jumped to
                // another part of the branch (e.g. across a fold tip), so the step is
                // refused and retried shorter.
                let off: f64 = (0..len)
                    .map(|i| ((y[i] - x[i] - ds * t[i]) / sx).powi(2))
                    .sum::<f64>()
                    + ((w - omega - ds * t[len]) / so).powi(2);
                if off.sqrt() > ds {
                    break;
                }
                return Ok((y, w, it));
            }
        }
        Err(EngineError::Diverged(format!(
            "corrector did not converge near Omega = {omega:e}"
        )))
    }
}

/// Newton iterations allowed for the first point from the linear response.
const START_ITERATIONS: usize = 50;

/// The periodic solution at `omega` from the linear one in `x`: damped Newton, and if that
/// fails a homotopy that scales the nonlinear forces from 0 to 1 in adaptive increments,
/// each stage corrected by Newton from the previous one.
fn start<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    x: &mut [f64],
    omega: f64,
) -> Result<(), EngineError> {
    let linear = x.to_vec();
    if corrector
        .solve_fixed_omega(x, omega, START_ITERATIONS)
        .is_ok()
    {
        return Ok(());
    }
    x.copy_from_slice(&linear);
    let iterations = corrector.options().max_iterations;
    let (mut lambda, mut increment) = (0.0f64, 0.1f64);
    let mut last = linear;
    let result = loop {
        let next = (lambda + increment).min(1.0);
        corrector.hb().set_nonlinear_scale(next);
        if corrector.solve_fixed_omega(x, omega, iterations).is_ok() {
            lambda = next;
            last.copy_from_slice(x);
            if lambda >= 1.0 {
                break Ok(());
            }
            increment *= 1.5;
        } else {
            x.copy_from_slice(&last);
            increment *= 0.5;
            if increment < 1e-4 {
                break Err(EngineError::Diverged(format!(
                    "no periodic solution found at the start Omega = {omega:e}: the homotopy from \
                     the linear response stalled at {:.0} % of the nonlinear forces (start the \
                     range where the response is weaker)",
                    100.0 * lambda
                )));
            }
        }
    };
    corrector.hb().set_nonlinear_scale(1.0);
    result
}

/// Follows the branch that starts from the linear solution at `omega_start` (corrected by
/// Newton) to `omega_end`. `on_point` sees each accepted point (for progress reports).
pub fn trace_branch<B: Balance>(
    hb: &mut B,
    options: ContinuationOptions,
    mut on_point: impl FnMut(&BranchPoint),
) -> Result<Branch, EngineError> {
    options.validate()?;
    let mut x = hb.linear_solution(options.omega_start)?;
    let mut corrector = Corrector::new(hb, options)?;
    start(&mut corrector, &mut x, options.omega_start)?;
    let len = x.len();
    let direction = (options.omega_end - options.omega_start).signum();
    let mut seed = vec![0.0; len + 1];
    seed[len] = direction;
    let t = corrector.tangent(&x, options.omega_start, &seed)?;
    trace_from(&mut corrector, x, options.omega_start, t, &mut on_point)
}

/// Follows a branch from a converged point `(x, Ω)` with unit tangent `t` until it leaves
/// the frequency range, fails, or reaches `max_points`.
pub fn trace_from<B: Balance>(
    corrector: &mut Corrector<'_, '_, B>,
    x: Vec<f64>,
    omega: f64,
    t: Vec<f64>,
    on_point: &mut impl FnMut(&BranchPoint),
) -> Result<Branch, EngineError> {
    let options = *corrector.options();
    let (lo, hi) = if options.omega_start < options.omega_end {
        (options.omega_start, options.omega_end)
    } else {
        (options.omega_end, options.omega_start)
    };
    let first = BranchPoint {
        omega,
        x,
        tangent: t,
        step: 0.0,
    };
    on_point(&first);
    let mut points = vec![first];
    let mut ds = options.initial_step;
    // Set once the branch is far from its first point (scaled distance above 0.5 or four
    // steps, so that a small isola counts too), so that coming back within a step of it,
    // in its first direction, closes the curve.
    let mut away = false;
    let termination = loop {
        crate::interrupt::check()?;
        let last = points.last().expect("branch has a first point");
        if points.len() >= options.max_points {
            break Termination::MaxPoints { omega: last.omega };
        }
        let attempt = corrector.step(&last.x, last.omega, &last.tangent, ds);
        let (y, w, iterations) = match attempt {
            Ok(ok) => ok,
            Err(_) => {
                ds *= 0.5;
                if ds < options.min_step {
                    break Termination::StepTooSmall { omega: last.omega };
                }
                continue;
            }
        };
        let tangent = match corrector.tangent(&y, w, &last.tangent) {
            Ok(t) => t,
            Err(_) => {
                ds *= 0.5;
                if ds < options.min_step {
                    break Termination::StepTooSmall { omega: last.omega };
                }
                continue;
            }
        };
        // Reject steps that turn too sharply (cosine of the scaled angle below 0.9).
        let cos = corrector.cosine(&y, &tangent, &last.tangent);
        if cos < 0.9 && ds > options.min_step * 2.0 {
            ds = (ds * 0.5).max(options.min_step);
            continue;
        }
        let leaves_end =
            (w - options.omega_end) * (options.omega_end - options.omega_start).signum() > 0.0;
        let leaves_start =
            (w - options.omega_start) * (options.omega_end - options.omega_start).signum() < 0.0;
        if leaves_end || leaves_start {
            // Land exactly on the boundary by a Newton solve at fixed Ω from the
            // interpolated point.
            let edge = if leaves_end {
                options.omega_end
            } else {
                options.omega_start
            };
            let f = (edge - last.omega) / (w - last.omega);
            let mut xe: Vec<f64> = (0..y.len())
                .map(|i| last.x[i] + f * (y[i] - last.x[i]))
                .collect();
            if corrector
                .solve_fixed_omega(&mut xe, edge, options.max_iterations)
                .is_ok()
            {
                let te = corrector
                    .tangent(&xe, edge, &tangent)
                    .unwrap_or(tangent.clone());
                let p = BranchPoint {
                    omega: edge,
                    x: xe,
                    tangent: te,
                    step: ds * f,
                };
                on_point(&p);
                points.push(p);
            }
            break if leaves_end {
                Termination::Completed
            } else {
                Termination::LeftRange {
                    omega: options.omega_start,
                }
            };
        }
        debug_assert!(w >= lo * 0.5 && w <= hi * 2.0);
        let p = BranchPoint {
            omega: w,
            x: y,
            tangent,
            step: ds,
        };
        on_point(&p);
        let back = corrector.distance(&points[0].x, points[0].omega, &p.x, p.omega);
        let along = corrector.cosine(&p.x, &p.tangent, &points[0].tangent);
        points.push(p);
        if away && back < 1.5 * ds && along > 0.0 {
            break Termination::Closed;
        }
        away |= back > 0.5f64.min(4.0 * ds);
        let target = options.target_iterations;
        ds = if iterations < target {
            ds * 1.5
        } else if iterations > target {
            ds * 0.7
        } else {
            ds
        }
        .clamp(options.min_step, options.max_step);
    };
    Ok(Branch {
        points,
        termination,
    })
}

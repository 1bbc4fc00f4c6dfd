//! The N-DOF second-order system `M q'' + C q' + K q + f_nl(q, q') = f cos(Ω t)`,
//! one description shared by the harmonic-balance engine and the time integrator.
//!
//! The nonlinear forces are a list of [`NonlinearElement`]s, each a law of the
//! [`crate::elements`] families (or a polynomial spring, or a user law) placed between a
//! DOF and the ground or between two DOFs. Hysteretic elements ([`NonlinearElement::Jenkins`])
//! carry an internal state, the slider position `z`: one per such element, in list order
//! ([`MechanicalSystem::internal_states`]).

use std::fmt;
use std::sync::Arc;

use nalgebra::DMatrix;

use crate::elements::{Damper, DamperLaw, Friction, Gap, Jenkins, Saturation};
use crate::EngineError;

/// A nonlinear force given as a function of displacement and velocity, with its derivatives.
///
/// `eval` adds `f_nl(q, q')` into `force`; `jacobian` adds `∂f_nl/∂q` into `dq` and
/// `∂f_nl/∂q'` into `dqd` (both `n × n`, row-major: `dq[i * n + j] = ∂f_i/∂q_j`).
pub trait NonlinearForce: Send + Sync {
    /// Adds the force at one instant into `force`.
    fn eval(&self, q: &[f64], qd: &[f64], force: &mut [f64]);
    /// Adds the derivatives at one instant into `dq` and `dqd`.
    fn jacobian(&self, q: &[f64], qd: &[f64], dq: &mut [f64], dqd: &mut [f64]);
}

/// Largest exponent of a polynomial element (the AFT needs `(exponent + 1) H` samples).
pub const MAX_EXPONENT: u32 = 15;

/// One nonlinear element of a system. Every variant but `Custom` acts along
/// `r = q[dof]` (grounded, `to = None`) or `r = q[dof] − q[to]`, with the velocity `r'`:
/// its force `f(r, r')` acts on `dof` and, with opposite sign, on `to`.
#[derive(Clone)]
pub enum NonlinearElement {
    /// A polynomial spring `coefficient * r^exponent`. A cubic spring is `exponent = 3`;
    /// a general polynomial stiffness is a sum of these.
    Polynomial {
        dof: usize,
        to: Option<usize>,
        coefficient: f64,
        exponent: u32,
    },
    /// Actuator force saturation ([`crate::elements::saturation`]).
    Saturation {
        dof: usize,
        to: Option<usize>,
        law: Saturation,
    },
    /// A spring behind a clearance ([`crate::elements::gap`]).
    Gap {
        dof: usize,
        to: Option<usize>,
        law: Gap,
    },
    /// Regularised Coulomb friction ([`crate::elements::friction`]).
    Friction {
        dof: usize,
        to: Option<usize>,
        law: Friction,
    },
    /// A quadratic or cubic damper ([`crate::elements::damper`]).
    Damper {
        dof: usize,
        to: Option<usize>,
        law: Damper,
    },
    /// Elastic dry friction with a slider state ([`crate::elements::jenkins`]).
    Jenkins {
        dof: usize,
        to: Option<usize>,
        law: Jenkins,
    },
    /// A user-supplied force law (library API). The AFT samples it as if it were cubic
    /// (`4H + 1` samples per period at least); set `HbOptions::time_samples` for a law
    /// with higher powers or kinks.
    Custom(Arc<dyn NonlinearForce>),
}

impl fmt::Debug for NonlinearElement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let placed = |f: &mut fmt::Formatter<'_>, name: &str, dof, to, law: &dyn fmt::Debug| {
            f.debug_struct(name)
                .field("dof", dof)
                .field("to", to)
                .field("law", law)
                .finish()
        };
        match self {
            Self::Polynomial {
                dof,
                to,
                coefficient,
                exponent,
            } => f
                .debug_struct("Polynomial")
                .field("dof", dof)
                .field("to", to)
                .field("coefficient", coefficient)
                .field("exponent", exponent)
                .finish(),
            Self::Saturation { dof, to, law } => placed(f, "Saturation", dof, to, law),
            Self::Gap { dof, to, law } => placed(f, "Gap", dof, to, law),
            Self::Friction { dof, to, law } => placed(f, "Friction", dof, to, law),
            Self::Damper { dof, to, law } => placed(f, "Damper", dof, to, law),
            Self::Jenkins { dof, to, law } => placed(f, "Jenkins", dof, to, law),
            Self::Custom(_) => f.write_str("Custom(..)"),
        }
    }
}

/// `r = q[dof] − q[to]` (or `q[dof]`).
fn relative(v: &[f64], dof: usize, to: Option<usize>) -> f64 {
    v[dof] - to.map_or(0.0, |j| v[j])
}

/// Adds `f` on `dof` and `−f` on `to`.
fn add_force(force: &mut [f64], dof: usize, to: Option<usize>, f: f64) {
    force[dof] += f;
    if let Some(j) = to {
        force[j] -= f;
    }
}

/// Adds `d (e_dof − e_to)(e_dof − e_to)ᵀ` into the row-major `n × n` matrix `m`.
fn add_slope(m: &mut [f64], n: usize, dof: usize, to: Option<usize>, d: f64) {
    if d == 0.0 {
        return;
    }
    m[dof * n + dof] += d;
    if let Some(j) = to {
        m[dof * n + j] -= d;
        m[j * n + dof] -= d;
        m[j * n + j] += d;
    }
}

impl NonlinearElement {
    /// A cubic spring `k r^3`, grounded (`to = None`) or between two DOFs.
    pub fn cubic(dof: usize, to: Option<usize>, k: f64) -> Self {
        Self::Polynomial {
            dof,
            to,
            coefficient: k,
            exponent: 3,
        }
    }

    /// The element's kind, for messages: `polynomial`, `saturation`, `gap`, `friction`,
    /// `damper`, `jenkins` or `custom`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Polynomial { .. } => "polynomial",
            Self::Saturation { .. } => "saturation",
            Self::Gap { .. } => "gap",
            Self::Friction { .. } => "friction",
            Self::Damper { .. } => "damper",
            Self::Jenkins { .. } => "jenkins",
            Self::Custom(_) => "custom",
        }
    }

    /// `(dof, to)` of a placed element; `None` for a custom law (which may act on every DOF).
    pub fn dofs(&self) -> Option<(usize, Option<usize>)> {
        match self {
            Self::Polynomial { dof, to, .. }
            | Self::Saturation { dof, to, .. }
            | Self::Gap { dof, to, .. }
            | Self::Friction { dof, to, .. }
            | Self::Damper { dof, to, .. }
            | Self::Jenkins { dof, to, .. } => Some((*dof, *to)),
            Self::Custom(_) => None,
        }
    }

    /// The same element with its DOFs mapped by `map` (the condensed balance's numbering
    /// of the nonlinear DOFs); `None` for a custom law.
    pub fn renumbered(&self, map: impl Fn(usize) -> usize) -> Option<Self> {
        let mut e = self.clone();
        match &mut e {
            Self::Polynomial { dof, to, .. }
            | Self::Saturation { dof, to, .. }
            | Self::Gap { dof, to, .. }
            | Self::Friction { dof, to, .. }
            | Self::Damper { dof, to, .. }
            | Self::Jenkins { dof, to, .. } => {
                *dof = map(*dof);
                *to = to.map(&map);
            }
            Self::Custom(_) => return None,
        }
        Some(e)
    }

    /// Whether the force may depend on the velocity (friction, dampers, custom laws).
    pub fn velocity_dependent(&self) -> bool {
        matches!(
            self,
            Self::Friction { .. } | Self::Damper { .. } | Self::Custom(_)
        )
    }

    /// Whether the element has memory (an internal state): the Jenkins element.
    pub fn is_hysteretic(&self) -> bool {
        matches!(self, Self::Jenkins { .. })
    }

    /// The polynomial degree of the force in `(q, q')`, which fixes the AFT samples that
    /// leave it unaliased: the exponent, 3 for a cubic damper and (by assumption) for a
    /// custom law; `None` for the non-polynomial laws (saturation, gap, friction,
    /// quadratic damper, Jenkins), which need the non-smooth default of
    /// [`crate::hb::HbOptions::time_samples`].
    pub fn polynomial_degree(&self) -> Option<u32> {
        match self {
            Self::Polynomial { exponent, .. } => Some(*exponent),
            Self::Damper { law, .. } if law.law == DamperLaw::Cubic => Some(3),
            Self::Custom(_) => Some(3),
            _ => None,
        }
    }

    /// Checks DOFs against `n` and the law's parameters; the message names the field.
    fn check(&self, n: usize) -> Result<(), String> {
        let Some((dof, to)) = self.dofs() else {
            return Ok(());
        };
        if dof >= n || to.is_some_and(|j| j >= n) {
            return Err(format!(
                "DOF index out of range (the system has {n} DOFs, counted from 0)"
            ));
        }
        if to == Some(dof) {
            return Err("`to` must differ from `dof`".into());
        }
        match self {
            Self::Polynomial {
                coefficient,
                exponent,
                ..
            } => {
                if *exponent > MAX_EXPONENT {
                    return Err(format!(
                        "exponent {exponent} is above the supported {MAX_EXPONENT}"
                    ));
                }
                if !coefficient.is_finite() {
                    return Err("coefficient must be finite".into());
                }
                Ok(())
            }
            Self::Saturation { law, .. } => law.check(),
            Self::Gap { law, .. } => law.check(),
            Self::Friction { law, .. } => law.check(),
            Self::Damper { law, .. } => law.check(),
            Self::Jenkins { law, .. } => law.check(),
            Self::Custom(_) => Ok(()),
        }
    }

    /// Adds the force into `force`; `z` is the slider of a Jenkins element (ignored by
    /// the others).
    fn eval(&self, q: &[f64], qd: &[f64], z: f64, force: &mut [f64]) {
        let (dof, to) = match self {
            Self::Custom(law) => return law.eval(q, qd, force),
            e => e.dofs().expect("placed element"),
        };
        let r = relative(q, dof, to);
        let f = match self {
            Self::Polynomial {
                coefficient,
                exponent,
                ..
            } => coefficient * r.powi(*exponent as i32),
            Self::Saturation { law, .. } => law.force(r),
            Self::Gap { law, .. } => law.force(r),
            Self::Friction { law, .. } => law.force(relative(qd, dof, to)),
            Self::Damper { law, .. } => law.force(relative(qd, dof, to)),
            Self::Jenkins { law, .. } => law.force(r, z),
            Self::Custom(_) => unreachable!("returned above"),
        };
        add_force(force, dof, to, f);
    }

    /// Adds `∂f/∂q` into `dq` and `∂f/∂q'` into `dqd`; `z` as in [`Self::eval`].
    fn jacobian(&self, q: &[f64], qd: &[f64], z: f64, dq: &mut [f64], dqd: &mut [f64]) {
        let n = q.len();
        let (dof, to) = match self {
            Self::Custom(law) => return law.jacobian(q, qd, dq, dqd),
            e => e.dofs().expect("placed element"),
        };
        let r = relative(q, dof, to);
        let rd = relative(qd, dof, to);
        let (dr, drd) = match self {
            Self::Polynomial {
                coefficient,
                exponent,
                ..
            } => {
                if *exponent == 0 {
                    (0.0, 0.0)
                } else {
                    (
                        coefficient * f64::from(*exponent) * r.powi(*exponent as i32 - 1),
                        0.0,
                    )
                }
            }
            Self::Saturation { law, .. } => (law.slope(r), 0.0),
            Self::Gap { law, .. } => (law.slope(r), 0.0),
            Self::Friction { law, .. } => (0.0, law.slope(rd)),
            Self::Damper { law, .. } => (0.0, law.slope(rd)),
            Self::Jenkins { law, .. } => (law.slope(r, z), 0.0),
            Self::Custom(_) => unreachable!("returned above"),
        };
        add_slope(dq, n, dof, to, dr);
        add_slope(dqd, n, dof, to, drd);
    }
}

/// `M q'' + C q' + K q + f_nl(q, q') = f cos(Ω t)` with `N` degrees of freedom.
#[derive(Debug, Clone)]
pub struct MechanicalSystem {
    mass: DMatrix<f64>,
    mass_inverse: DMatrix<f64>,
    damping: DMatrix<f64>,
    stiffness: DMatrix<f64>,
    forcing: Vec<f64>,
    nonlinear: Vec<NonlinearElement>,
    internal_states: usize,
}

impl MechanicalSystem {
    /// Checks and builds a system. Matrices must be `N × N`, the forcing of length `N`,
    /// every entry finite, the mass matrix invertible, element DOFs in range and element
    /// parameters valid (finite, positive where the law says so).
    pub fn new(
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        forcing: Vec<f64>,
        nonlinear: Vec<NonlinearElement>,
    ) -> Result<Self, EngineError> {
        let n = mass.nrows();
        if n == 0 {
            return Err(EngineError::InvalidInput(
                "mass: the system needs at least one degree of freedom".into(),
            ));
        }
        for (name, m) in [
            ("mass", &mass),
            ("damping", &damping),
            ("stiffness", &stiffness),
        ] {
            if m.nrows() != n || m.ncols() != n {
                return Err(EngineError::InvalidInput(format!(
                    "{name}: expected a {n} x {n} matrix, got {} x {}",
                    m.nrows(),
                    m.ncols()
                )));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(EngineError::InvalidInput(format!(
                    "{name}: every entry must be finite"
                )));
            }
        }
        if forcing.len() != n {
            return Err(EngineError::InvalidInput(format!(
                "force: expected {n} amplitudes, got {}",
                forcing.len()
            )));
        }
        if forcing.iter().any(|v| !v.is_finite()) {
            return Err(EngineError::InvalidInput(
                "force: every amplitude must be finite".into(),
            ));
        }
        for (i, e) in nonlinear.iter().enumerate() {
            e.check(n).map_err(|m| {
                EngineError::InvalidInput(format!("nonlinear element {i} ({}): {m}", e.kind()))
            })?;
        }
        let mass_inverse = mass
            .clone()
            .try_inverse()
            .ok_or_else(|| EngineError::Singular("mass: the mass matrix is singular".into()))?;
        if mass_inverse.iter().any(|v| !v.is_finite()) {
            return Err(EngineError::Singular(
                "mass: the mass matrix is singular".into(),
            ));
        }
        let internal_states = nonlinear.iter().filter(|e| e.is_hysteretic()).count();
        Ok(Self {
            mass,
            mass_inverse,
            damping,
            stiffness,
            forcing,
            nonlinear,
            internal_states,
        })
    }

    /// Number of degrees of freedom `N`.
    pub fn dofs(&self) -> usize {
        self.mass.nrows()
    }
    pub fn mass(&self) -> &DMatrix<f64> {
        &self.mass
    }
    /// `M⁻¹`, computed once at construction.
    pub fn mass_inverse(&self) -> &DMatrix<f64> {
        &self.mass_inverse
    }
    pub fn damping(&self) -> &DMatrix<f64> {
        &self.damping
    }
    pub fn stiffness(&self) -> &DMatrix<f64> {
        &self.stiffness
    }
    /// Amplitudes `f` of the `cos(Ω t)` forcing, one per DOF.
    pub fn forcing(&self) -> &[f64] {
        &self.forcing
    }
    pub fn nonlinear(&self) -> &[NonlinearElement] {
        &self.nonlinear
    }
    /// True when the system has no nonlinear element.
    pub fn is_linear(&self) -> bool {
        self.nonlinear.is_empty()
    }
    /// Number of internal states `z` (one slider position per Jenkins element, in the
    /// order of [`Self::nonlinear`]); the time integrator's state is `[q, q', z]`.
    pub fn internal_states(&self) -> usize {
        self.internal_states
    }

    /// Sets `force = f_nl(q, q')` at one instant, every Jenkins slider at rest at `z = 0`
    /// (the virgin element: `clamp(k r, −μN, μN)`). With hysteretic elements use
    /// [`Self::nonlinear_force_with_state`].
    pub fn nonlinear_force(&self, q: &[f64], qd: &[f64], force: &mut [f64]) {
        force.fill(0.0);
        for e in &self.nonlinear {
            e.eval(q, qd, 0.0, force);
        }
    }

    /// Sets `force = f_nl(q, q', z)` with the internal states `z`
    /// ([`Self::internal_states`] values).
    pub fn nonlinear_force_with_state(&self, q: &[f64], qd: &[f64], z: &[f64], force: &mut [f64]) {
        force.fill(0.0);
        let mut next = 0;
        for e in &self.nonlinear {
            let zi = if e.is_hysteretic() {
                next += 1;
                z[next - 1]
            } else {
                0.0
            };
            e.eval(q, qd, zi, force);
        }
    }

    /// Sets `dz = z'`, the rates of the internal states ([`crate::elements::Jenkins::slider_rate`]).
    pub fn internal_rates(&self, q: &[f64], qd: &[f64], z: &[f64], dz: &mut [f64]) {
        let mut next = 0;
        for e in &self.nonlinear {
            if let NonlinearElement::Jenkins { dof, to, law } = e {
                dz[next] =
                    law.slider_rate(relative(q, *dof, *to), relative(qd, *dof, *to), z[next]);
                next += 1;
            }
        }
    }

    /// Sets `dq = ∂f_nl/∂q` and `dqd = ∂f_nl/∂q'` (row-major `N × N`) at one instant, every
    /// Jenkins slider held at `z = 0`.
    pub fn nonlinear_jacobian(&self, q: &[f64], qd: &[f64], dq: &mut [f64], dqd: &mut [f64]) {
        dq.fill(0.0);
        dqd.fill(0.0);
        for e in &self.nonlinear {
            e.jacobian(q, qd, 0.0, dq, dqd);
        }
    }

    /// Sets `force` to the forces of the memoryless elements alone (every element but
    /// Jenkins): what the AFT evaluates sample by sample.
    pub(crate) fn memoryless_force(&self, q: &[f64], qd: &[f64], force: &mut [f64]) {
        force.fill(0.0);
        for e in self.nonlinear.iter().filter(|e| !e.is_hysteretic()) {
            e.eval(q, qd, 0.0, force);
        }
    }

    /// The derivatives of [`Self::memoryless_force`].
    pub(crate) fn memoryless_jacobian(
        &self,
        q: &[f64],
        qd: &[f64],
        dq: &mut [f64],
        dqd: &mut [f64],
    ) {
        dq.fill(0.0);
        dqd.fill(0.0);
        for e in self.nonlinear.iter().filter(|e| !e.is_hysteretic()) {
            e.jacobian(q, qd, 0.0, dq, dqd);
        }
    }

    /// Acceleration `q'' = M⁻¹ (s f − C q' − K q − f_nl(q, q'))` for a forcing scale `s`
    /// (`s = cos(Ω t)` for harmonic forcing), Jenkins sliders at `z = 0`. `work` holds `N`
    /// scratch values.
    pub fn acceleration(&self, q: &[f64], qd: &[f64], s: f64, work: &mut [f64], qdd: &mut [f64]) {
        self.nonlinear_force(q, qd, work);
        self.finish_acceleration(q, qd, s, work, qdd);
    }

    /// [`Self::acceleration`] with the internal states `z`.
    pub fn acceleration_with_state(
        &self,
        q: &[f64],
        qd: &[f64],
        z: &[f64],
        s: f64,
        work: &mut [f64],
        qdd: &mut [f64],
    ) {
        self.nonlinear_force_with_state(q, qd, z, work);
        self.finish_acceleration(q, qd, s, work, qdd);
    }

    /// `qdd = M⁻¹ (s f − C q' − K q − work)`, `work` holding `f_nl` on entry.
    fn finish_acceleration(
        &self,
        q: &[f64],
        qd: &[f64],
        s: f64,
        work: &mut [f64],
        qdd: &mut [f64],
    ) {
        let n = self.dofs();
        for i in 0..n {
            let mut r = s * self.forcing[i] - work[i];
            for j in 0..n {
                r -= self.damping[(i, j)] * qd[j] + self.stiffness[(i, j)] * q[j];
            }
            work[i] = r;
        }
        for i in 0..n {
            qdd[i] = (0..n).map(|j| self.mass_inverse[(i, j)] * work[j]).sum();
        }
    }
}

/// Relative asymmetry `|a_ij − a_ji| / max |a|` above which a matrix counts as
/// non-symmetric in [`MechanicalSystem::check_passive`].
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// Relative size `|λ| / max |λ|` below which a negative eigenvalue counts as zero (a
/// semi-definite matrix), and below which a positive one of the mass counts as singular.
pub const DEFINITENESS_TOLERANCE: f64 = 1e-12;

use crate::text::num as short;

/// The eigenvalues of the symmetric matrix `a`, ascending (scaled to unit largest entry
/// for the bounded Jacobi-free QL iteration of `nalgebra`, scaled back).
fn symmetric_eigenvalues(name: &str, a: &DMatrix<f64>) -> Result<Vec<f64>, EngineError> {
    let scale = a.amax();
    if scale == 0.0 {
        return Ok(vec![0.0; a.nrows()]);
    }
    let eig =
        nalgebra::SymmetricEigen::try_new(a / scale, f64::EPSILON, 1000).ok_or_else(|| {
            EngineError::Diverged(format!("{name}: the eigenvalues did not converge"))
        })?;
    let mut v: Vec<f64> = eig.eigenvalues.iter().map(|l| l * scale).collect();
    v.sort_by(f64::total_cmp);
    Ok(v)
}

impl MechanicalSystem {
    /// Checks that the system is a passive mechanical one: the mass symmetric positive
    /// definite, damping and stiffness symmetric positive semi-definite (no energy
    /// source, no negative spring). With `allow_non_symmetric`, damping and stiffness may
    /// carry skew-symmetric parts (gyroscopic and circulatory forces, or a feedback loop
    /// such as the PPF's), and only their symmetric parts must be semi-definite. Errors
    /// name the matrix (`mass`, `damping`, `stiffness`) and the offending entry or
    /// eigenvalue. Not called by [`MechanicalSystem::new`]: a controlled system is in
    /// general not passive.
    pub fn check_passive(&self, allow_non_symmetric: bool) -> Result<(), EngineError> {
        let n = self.dofs();
        let invalid = |m: String| Err(EngineError::InvalidInput(m));
        for (name, m, may_skew) in [
            ("mass", &self.mass, false),
            // Before the damping, which may be derived from it (Rayleigh, modal).
            ("stiffness", &self.stiffness, allow_non_symmetric),
            ("damping", &self.damping, allow_non_symmetric),
        ] {
            let scale = m.amax();
            if !may_skew {
                for i in 0..n {
                    for j in i + 1..n {
                        if (m[(i, j)] - m[(j, i)]).abs() > SYMMETRY_TOLERANCE * scale {
                            let hint = if name == "mass" {
                                ""
                            } else {
                                " (set allow_non_symmetric = true for gyroscopic or circulatory terms)"
                            };
                            return invalid(format!(
                                "{name}: must be symmetric, but [{i}][{j}] = {} and [{j}][{i}] = {}{hint}",
                                short(m[(i, j)]),
                                short(m[(j, i)])
                            ));
                        }
                    }
                }
            }
            let sym = (m + m.transpose()) * 0.5;
            let eig = symmetric_eigenvalues(name, &sym)?;
            let (lo, hi) = (eig[0], eig[n - 1]);
            let largest = lo.abs().max(hi.abs());
            let part = if may_skew { "its symmetric part " } else { "" };
            if name == "mass" {
                if !(lo > DEFINITENESS_TOLERANCE * largest) {
                    return invalid(format!(
                        "mass: must be positive definite, but {part}has the eigenvalue {} (largest {})",
                        short(lo),
                        short(hi)
                    ));
                }
            } else if lo < -DEFINITENESS_TOLERANCE * largest {
                let what = if name == "damping" {
                    "an energy source"
                } else {
                    "a negative spring"
                };
                return invalid(format!(
                    "{name}: {part}must be positive semi-definite, but has the eigenvalue {} ({what})",
                    short(lo)
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_dof(elements: Vec<NonlinearElement>) -> Result<MechanicalSystem, EngineError> {
        MechanicalSystem::new(
            DMatrix::identity(2, 2),
            DMatrix::zeros(2, 2),
            DMatrix::identity(2, 2),
            vec![1.0, 0.0],
            elements,
        )
    }

    #[test]
    fn polynomial_jacobian_matches_finite_differences() {
        let sys = two_dof(vec![
            NonlinearElement::cubic(0, Some(1), 2.5),
            NonlinearElement::Polynomial {
                dof: 1,
                to: None,
                coefficient: -0.7,
                exponent: 2,
            },
        ])
        .unwrap();
        let q = [0.3, -0.45];
        let qd = [0.0, 0.0];
        let mut dq = [0.0; 4];
        let mut dqd = [0.0; 4];
        sys.nonlinear_jacobian(&q, &qd, &mut dq, &mut dqd);
        let h = 1e-6;
        for j in 0..2 {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let (mut fp, mut fm) = ([0.0; 2], [0.0; 2]);
            sys.nonlinear_force(&qp, &qd, &mut fp);
            sys.nonlinear_force(&qm, &qd, &mut fm);
            for i in 0..2 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!((fd - dq[i * 2 + j]).abs() < 1e-8, "d f{i}/d q{j}");
            }
        }
        // The relative cubic spring pulls the DOFs together: equal and opposite forces.
        let mut f = [0.0; 2];
        sys.nonlinear_force(&[0.2, 0.0], &qd, &mut f);
        assert!((f[0] - 2.5 * 0.008).abs() < 1e-15);
        assert!((f[1] + 2.5 * 0.008 - 0.0).abs() < 1e-15);
    }

    #[test]
    fn placed_elements_have_their_jacobians_and_act_between_dofs() {
        use crate::elements::*;
        let three = |elements| {
            MechanicalSystem::new(
                DMatrix::identity(3, 3),
                DMatrix::zeros(3, 3),
                DMatrix::identity(3, 3),
                vec![1.0, 0.0, 0.0],
                elements,
            )
            .unwrap()
        };
        let sys = three(vec![
            NonlinearElement::Saturation {
                dof: 0,
                to: Some(2),
                law: Saturation {
                    stiffness: 2.0,
                    limit: 0.3,
                    shape: SaturationShape::Smooth,
                },
            },
            NonlinearElement::Gap {
                dof: 1,
                to: None,
                law: Gap {
                    stiffness: 3.0,
                    gap: 0.1,
                    sides: GapSides::Both,
                },
            },
            NonlinearElement::Friction {
                dof: 2,
                to: Some(1),
                law: Friction {
                    limit: 0.2,
                    regularisation: 0.5,
                },
            },
            NonlinearElement::Damper {
                dof: 1,
                to: Some(0),
                law: Damper {
                    coefficient: 0.4,
                    law: DamperLaw::Quadratic,
                },
            },
            NonlinearElement::Jenkins {
                dof: 0,
                to: None,
                law: Jenkins {
                    stiffness: 1.0,
                    limit: 0.5,
                },
            },
        ]);
        assert_eq!(sys.internal_states(), 1);
        let q = [0.3, -0.45, 0.1];
        let qd = [0.2, -0.1, 0.35];
        let (mut dq, mut dqd) = ([0.0; 9], [0.0; 9]);
        sys.nonlinear_jacobian(&q, &qd, &mut dq, &mut dqd);
        let h = 1e-7;
        for j in 0..3 {
            for (v, jac) in [(0, &dq), (1, &dqd)] {
                let (mut p, mut m) = ([q, qd], [q, qd]);
                p[v][j] += h;
                m[v][j] -= h;
                let (mut fp, mut fm) = ([0.0; 3], [0.0; 3]);
                sys.nonlinear_force(&p[0], &p[1], &mut fp);
                sys.nonlinear_force(&m[0], &m[1], &mut fm);
                for i in 0..3 {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    assert!((fd - jac[i * 3 + j]).abs() < 1e-6, "d f{i} / d {v}{j}");
                }
            }
        }
        // Every placed element is internal: the forces sum to zero except the grounded ones
        // (gap on DOF 1: 3 (0.45 − 0.1) pushing back; Jenkins on DOF 0 at rest: k r = 0.3).
        let mut f = [0.0; 3];
        sys.nonlinear_force(&q, &qd, &mut f);
        assert!(
            (f.iter().sum::<f64>() - (-1.05 + 0.3)).abs() < 1e-14,
            "{f:?}"
        );
        // With the slider at z = 0.1 the Jenkins force is 1.0 (0.3 − 0.1) = 0.2.
        let mut g = [0.0; 3];
        sys.nonlinear_force_with_state(&q, &qd, &[0.1], &mut g);
        assert!((g[0] - f[0] + 0.1).abs() < 1e-14);
        // Parameters are checked, naming the element and the field.
        let bad = MechanicalSystem::new(
            DMatrix::identity(1, 1),
            DMatrix::zeros(1, 1),
            DMatrix::identity(1, 1),
            vec![1.0],
            vec![NonlinearElement::Jenkins {
                dof: 0,
                to: None,
                law: Jenkins {
                    stiffness: 1.0,
                    limit: -0.5,
                },
            }],
        );
        assert!(
            matches!(&bad, Err(EngineError::InvalidInput(m)) if m == "nonlinear element 0 (jenkins): limit: must be finite and positive, got -0.5"),
            "{bad:?}"
        );
    }

    #[test]
    fn rejects_bad_systems() {
        assert!(two_dof(vec![NonlinearElement::cubic(2, None, 1.0)]).is_err());
        let huge = NonlinearElement::Polynomial {
            dof: 0,
            to: None,
            coefficient: 1.0,
            exponent: 4_000_000_000,
        };
        assert!(
            matches!(two_dof(vec![huge]), Err(EngineError::InvalidInput(m)) if m.contains("exponent"))
        );
        assert!(two_dof(vec![NonlinearElement::cubic(1, Some(1), 1.0)]).is_err());
        let singular = MechanicalSystem::new(
            DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]),
            DMatrix::zeros(2, 2),
            DMatrix::identity(2, 2),
            vec![1.0, 0.0],
            vec![],
        );
        assert!(matches!(singular, Err(EngineError::Singular(_))));
        let mismatched = MechanicalSystem::new(
            DMatrix::identity(2, 2),
            DMatrix::zeros(3, 3),
            DMatrix::identity(2, 2),
            vec![1.0, 0.0],
            vec![],
        );
        assert!(
            matches!(mismatched, Err(EngineError::InvalidInput(m)) if m.starts_with("damping"))
        );
        let nan = MechanicalSystem::new(
            DMatrix::identity(1, 1),
            DMatrix::zeros(1, 1),
            DMatrix::from_element(1, 1, f64::NAN),
            vec![1.0],
            vec![],
        );
        assert!(nan.is_err());
    }

    fn passive(m: &[f64], c: &[f64], k: &[f64], skew: bool) -> Result<(), EngineError> {
        let n = (m.len() as f64).sqrt() as usize;
        MechanicalSystem::new(
            DMatrix::from_row_slice(n, n, m),
            DMatrix::from_row_slice(n, n, c),
            DMatrix::from_row_slice(n, n, k),
            vec![1.0; n],
            vec![],
        )?
        .check_passive(skew)
    }

    #[test]
    fn passivity_names_the_matrix_and_the_eigenvalue() {
        let eye = [1.0, 0.0, 0.0, 1.0];
        let msg = |r: Result<(), EngineError>| match r {
            Err(EngineError::InvalidInput(m)) => m,
            other => panic!("{other:?}"),
        };
        assert!(passive(&eye, &[0.1, 0.0, 0.0, 0.0], &[2.0, -1.0, -1.0, 1.0], false).is_ok());
        // [[1, 2], [2, 1]] has the eigenvalues 3 and -1: indefinite.
        let indefinite = [1.0, 2.0, 2.0, 1.0];
        let e = msg(passive(&indefinite, &eye, &eye, false));
        assert!(
            e.starts_with("mass: must be positive definite") && e.contains("eigenvalue -1 "),
            "{e}"
        );
        let e = msg(passive(&eye, &indefinite, &eye, false));
        assert!(
            e.starts_with("damping: must be positive semi-definite, but has the eigenvalue -1 "),
            "{e}"
        );
        let e = msg(passive(&eye, &eye, &[-2.0, 0.0, 0.0, -3.0], false));
        assert!(
            e.starts_with("stiffness: must be positive semi-definite, but has the eigenvalue -3 "),
            "{e}"
        );
        let e = msg(passive(&[1.0, 0.5, 0.2, 1.0], &eye, &eye, false));
        assert_eq!(
            e,
            "mass: must be symmetric, but [0][1] = 0.5 and [1][0] = 0.2"
        );
        // The PPF's coupling: K = [[1, -g], [-1, mu^2]] is not symmetric; allowed on
        // request, its symmetric part [[1, -0.525], [-0.525, 1]] being definite.
        let ppf = [1.0, -0.05, -1.0, 1.0];
        let e = msg(passive(&eye, &eye, &ppf, false));
        assert!(
            e.starts_with("stiffness: must be symmetric") && e.contains("allow_non_symmetric"),
            "{e}"
        );
        assert!(passive(&eye, &eye, &ppf, true).is_ok());
        // A gyroscopic damping: skew part allowed, symmetric part still checked.
        assert!(passive(&eye, &[0.0, 3.0, -3.0, 0.0], &eye, true).is_ok());
        let e = msg(passive(&eye, &[-0.1, 3.0, -3.0, 0.0], &eye, true));
        assert!(e.starts_with("damping: its symmetric part must be positive semi-definite, but has the eigenvalue -0.1 "), "{e}");
        // The mass is never allowed a skew part; a numerically singular one is refused.
        assert!(msg(passive(&[1.0, 0.5, 0.2, 1.0], &eye, &eye, true))
            .starts_with("mass: must be symmetric"));
        let e = msg(passive(&[1.0, 0.0, 0.0, 1e-300], &eye, &eye, false));
        assert!(e.contains("eigenvalue 1.00000e-300 (largest 1)"), "{e}");
        // Semi-definite is enough for damping and stiffness (a free body, no damping).
        assert!(passive(&eye, &[0.0; 4], &[1.0, -1.0, -1.0, 1.0], false).is_ok());
        // Extreme but valid scales.
        assert!(passive(
            &[1e300, 0.0, 0.0, 1e300],
            &[1e9, 0.0, 0.0, 1e9],
            &[1e-300, 0.0, 0.0, 1e-300],
            false
        )
        .is_ok());
    }

    #[test]
    fn acceleration_of_a_linear_oscillator() {
        // 2 q'' + 0.4 q' + 8 q = 3 s  →  q'' = (3 s − 0.4 q' − 8 q) / 2.
        let sys = MechanicalSystem::new(
            DMatrix::from_element(1, 1, 2.0),
            DMatrix::from_element(1, 1, 0.4),
            DMatrix::from_element(1, 1, 8.0),
            vec![3.0],
            vec![],
        )
        .unwrap();
        let mut work = [0.0];
        let mut qdd = [0.0];
        sys.acceleration(&[0.5], &[-1.0], 0.25, &mut work, &mut qdd);
        assert!((qdd[0] - (0.75 + 0.4 - 4.0) / 2.0).abs() < 1e-15);
    }
}

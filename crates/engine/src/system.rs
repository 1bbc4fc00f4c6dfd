//! The N-DOF second-order system `M q'' + C q' + K q + f_nl(q, q') = f cos(Ω t)`,
//! one description shared by the harmonic-balance engine and the time integrator.

use std::fmt;
use std::sync::Arc;

use nalgebra::DMatrix;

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

/// One nonlinear element of a system.
#[derive(Clone)]
pub enum NonlinearElement {
    /// A polynomial spring `coefficient * r^exponent` with `r = q[dof]` (grounded) or
    /// `r = q[dof] - q[to]`; the force acts on `dof` and, with opposite sign, on `to`.
    /// A cubic spring is `exponent = 3`; a general polynomial stiffness is a sum of these.
    Polynomial {
        dof: usize,
        to: Option<usize>,
        coefficient: f64,
        exponent: u32,
    },
    /// A user-supplied force law (library API). The AFT samples it as if it were cubic
    /// (`4H + 1` samples per period at least); set `HbOptions::time_samples` for a law
    /// with higher powers.
    Custom(Arc<dyn NonlinearForce>),
}

impl fmt::Debug for NonlinearElement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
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
            Self::Custom(_) => f.write_str("Custom(..)"),
        }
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

    fn eval(&self, q: &[f64], qd: &[f64], force: &mut [f64]) {
        match self {
            Self::Polynomial {
                dof,
                to,
                coefficient,
                exponent,
            } => {
                let r = q[*dof] - to.map_or(0.0, |j| q[j]);
                let fr = coefficient * r.powi(*exponent as i32);
                force[*dof] += fr;
                if let Some(j) = to {
                    force[*j] -= fr;
                }
            }
            Self::Custom(law) => law.eval(q, qd, force),
        }
    }

    fn jacobian(&self, q: &[f64], qd: &[f64], dq: &mut [f64], dqd: &mut [f64]) {
        let n = q.len();
        match self {
            Self::Polynomial {
                dof,
                to,
                coefficient,
                exponent,
            } => {
                if *exponent == 0 {
                    return;
                }
                let r = q[*dof] - to.map_or(0.0, |j| q[j]);
                let dfr = coefficient * f64::from(*exponent) * r.powi(*exponent as i32 - 1);
                dq[dof * n + dof] += dfr;
                if let Some(j) = *to {
                    dq[dof * n + j] -= dfr;
                    dq[j * n + dof] -= dfr;
                    dq[j * n + j] += dfr;
                }
            }
            Self::Custom(law) => law.jacobian(q, qd, dq, dqd),
        }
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
}

impl MechanicalSystem {
    /// Checks and builds a system. Matrices must be `N × N`, the forcing of length `N`,
    /// every entry finite, the mass matrix invertible, and element DOFs in range.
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
            if let NonlinearElement::Polynomial {
                dof,
                to,
                coefficient,
                exponent,
            } = e
            {
                if *dof >= n || to.is_some_and(|j| j >= n) {
                    return Err(EngineError::InvalidInput(format!(
                        "nonlinear element {i}: DOF index out of range (the system has {n} DOFs, counted from 0)"
                    )));
                }
                if *to == Some(*dof) {
                    return Err(EngineError::InvalidInput(format!(
                        "nonlinear element {i}: `to` must differ from `dof`"
                    )));
                }
                if *exponent > MAX_EXPONENT {
                    return Err(EngineError::InvalidInput(format!(
                        "nonlinear element {i}: exponent {exponent} is above the supported {MAX_EXPONENT}"
                    )));
                }
                if !coefficient.is_finite() {
                    return Err(EngineError::InvalidInput(format!(
                        "nonlinear element {i}: coefficient must be finite"
                    )));
                }
            }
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
        Ok(Self {
            mass,
            mass_inverse,
            damping,
            stiffness,
            forcing,
            nonlinear,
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

    /// Sets `force = f_nl(q, q')` at one instant.
    pub fn nonlinear_force(&self, q: &[f64], qd: &[f64], force: &mut [f64]) {
        force.fill(0.0);
        for e in &self.nonlinear {
            e.eval(q, qd, force);
        }
    }

    /// Sets `dq = ∂f_nl/∂q` and `dqd = ∂f_nl/∂q'` (row-major `N × N`) at one instant.
    pub fn nonlinear_jacobian(&self, q: &[f64], qd: &[f64], dq: &mut [f64], dqd: &mut [f64]) {
        dq.fill(0.0);
        dqd.fill(0.0);
        for e in &self.nonlinear {
            e.jacobian(q, qd, dq, dqd);
        }
    }

    /// Acceleration `q'' = M⁻¹ (s f − C q' − K q − f_nl(q, q'))` for a forcing scale `s`
    /// (`s = cos(Ω t)` for harmonic forcing). `work` holds `N` scratch values.
    pub fn acceleration(&self, q: &[f64], qd: &[f64], s: f64, work: &mut [f64], qdd: &mut [f64]) {
        let n = self.dofs();
        self.nonlinear_force(q, qd, work);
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

/// A number in six significant digits, for messages.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    } else {
        format!("{x:.5e}")
    }
}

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
            ("damping", &self.damping, allow_non_symmetric),
            ("stiffness", &self.stiffness, allow_non_symmetric),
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

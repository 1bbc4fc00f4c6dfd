//! Natural frequencies and mass-normalised mode shapes of a small dense structure, and
//! each mode's modal mass and stiffness referred to a point.
//!
//! `K φ = ω² M φ` is reduced with the Cholesky factor `M = L Lᵀ` to the symmetric
//! standard problem `(L⁻¹ K L⁻ᵀ) v = ω² v`, `φ = L⁻ᵀ v` (Golub & Van Loan, *Matrix
//! Computations*, 4th ed., §8.7.2), so that `Φᵀ M Φ = I` and `Φᵀ K Φ = diag(ω²)`.
//!
//! Referred to a point `b` (`w = bᵀ q`): the shape scaled to a unit displacement there is
//! `φ_r / (bᵀ φ_r)`, whose modal mass is `m_r = 1 / (bᵀ φ_r)²` and modal stiffness
//! `k_r = ω_r² m_r`: the single-DOF oscillator that a measurement at that point
//! identifies for mode r (section 3 of the paper).

use nppf_engine::nalgebra::{DMatrix, DVector};

use crate::error::StructureError;

/// Relative asymmetry above which a matrix is refused.
const SYMMETRY: f64 = 1e-10;

/// Every mode of a structure, ω ascending.
#[derive(Debug, Clone)]
pub struct Modes {
    /// Natural frequencies ω_r (rad/s), ascending.
    pub omega: Vec<f64>,
    /// Mass-normalised shapes, one column per mode (`Φᵀ M Φ = I`).
    pub shapes: DMatrix<f64>,
}

/// A mode referred to one point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PointModal {
    /// `bᵀ φ_r`, the mass-normalised shape's displacement at the point.
    pub participation: f64,
    /// `1 / (bᵀ φ_r)²` (kg); `None` when the point is a node of the mode.
    pub modal_mass: Option<f64>,
    /// `ω_r² m_r` (N/m); `None` at a node.
    pub modal_stiffness: Option<f64>,
}

/// Checks that `a` is square `n × n`, finite and symmetric; `name` in errors.
pub(crate) fn check_symmetric(
    name: &str,
    a: &DMatrix<f64>,
    n: usize,
) -> Result<(), StructureError> {
    if a.nrows() != n || a.ncols() != n {
        return Err(StructureError::invalid(format!(
            "{name}: expected a {n} x {n} matrix, got {} x {}",
            a.nrows(),
            a.ncols()
        )));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(StructureError::invalid(format!(
            "{name}: every entry must be finite"
        )));
    }
    let scale = a.amax();
    for i in 0..n {
        for j in i + 1..n {
            if (a[(i, j)] - a[(j, i)]).abs() > SYMMETRY * scale {
                return Err(StructureError::invalid(format!(
                    "{name}: must be symmetric, but [{i}][{j}] = {} and [{j}][{i}] = {}",
                    a[(i, j)],
                    a[(j, i)]
                )));
            }
        }
    }
    Ok(())
}

/// Every mode of `K φ = ω² M φ` (module docs). `M` must be symmetric positive definite,
/// `K` symmetric positive semi-definite; errors name `mass` or `stiffness`.
pub fn modes(mass: &DMatrix<f64>, stiffness: &DMatrix<f64>) -> Result<Modes, StructureError> {
    let n = mass.nrows();
    if n == 0 {
        return Err(StructureError::invalid(
            "mass: the structure needs at least one degree of freedom",
        ));
    }
    check_symmetric("mass", mass, n)?;
    check_symmetric("stiffness", stiffness, n)?;
    let chol = mass.clone().cholesky().ok_or_else(|| {
        StructureError::invalid("mass: must be positive definite (its Cholesky factor failed)")
    })?;
    let l = chol.l();
    // A = L⁻¹ K L⁻ᵀ: solve L X = K, then L Aᵀ = Xᵀ.
    let x = l
        .solve_lower_triangular(stiffness)
        .ok_or_else(|| StructureError::invalid("mass: singular Cholesky factor"))?;
    let a = l
        .solve_lower_triangular(&x.transpose())
        .ok_or_else(|| StructureError::invalid("mass: singular Cholesky factor"))?;
    let a = (&a + a.transpose()) * 0.5;
    let scale = a.amax();
    if scale == 0.0 {
        return Err(StructureError::invalid(
            "stiffness: is zero (no elastic mode)",
        ));
    }
    let eig = nppf_engine::nalgebra::SymmetricEigen::try_new(a / scale, f64::EPSILON, 10_000)
        .ok_or_else(|| StructureError::invalid("modes: the eigenvalues did not converge"))?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lowest = eig.eigenvalues[order[0]];
    if lowest < -1e-10 {
        return Err(StructureError::invalid(format!(
            "stiffness: must be positive semi-definite, but has the eigenvalue {:.6e} (a negative spring)",
            lowest * scale
        )));
    }
    let lt = l.transpose();
    let mut shapes = DMatrix::zeros(n, n);
    let mut omega = Vec::with_capacity(n);
    for (c, &i) in order.iter().enumerate() {
        omega.push((eig.eigenvalues[i].max(0.0) * scale).sqrt());
        let v = eig.eigenvectors.column(i).into_owned();
        let phi = lt
            .solve_upper_triangular(&v)
            .ok_or_else(|| StructureError::invalid("mass: singular Cholesky factor"))?;
        // A sign convention: the largest entry positive.
        let big = phi
            .iter()
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
        shapes.set_column(c, &(phi * big.signum()));
    }
    Ok(Modes { omega, shapes })
}

impl Modes {
    /// Number of modes.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Mode `r` (from 0) referred to the point `b` (module docs). Displacements smaller
    /// than `1e-9` of the largest entry of the shape count as a node.
    pub fn at_point(&self, r: usize, b: &[f64]) -> PointModal {
        let phi = self.shapes.column(r);
        let p: f64 = phi.iter().zip(b).map(|(a, c)| a * c).sum();
        let node = p.abs() <= 1e-9 * phi.amax() * b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let m = (!node).then(|| 1.0 / (p * p));
        PointModal {
            participation: p,
            modal_mass: m,
            modal_stiffness: m.map(|m| self.omega[r] * self.omega[r] * m),
        }
    }

    /// The modal damping ratio `φ_rᵀ C φ_r / (2 ω_r)` of mode `r` (exact for a modally
    /// damped structure; the diagonal part otherwise).
    pub fn damping_ratio(&self, r: usize, damping: &DMatrix<f64>) -> f64 {
        let phi = self.shapes.column(r);
        let c = (phi.transpose() * damping * phi)[(0, 0)];
        if self.omega[r] > 0.0 {
            c / (2.0 * self.omega[r])
        } else {
            0.0
        }
    }

    /// The damping matrix with the ratio `zeta` in every mode:
    /// `C = M Φ diag(2 ζ ω_r) Φᵀ M`.
    pub fn modal_damping(&self, mass: &DMatrix<f64>, zeta: f64) -> DMatrix<f64> {
        let mp = mass * &self.shapes;
        let d = DVector::from_iterator(self.len(), self.omega.iter().map(|w| 2.0 * zeta * w));
        let c = &mp * DMatrix::from_diagonal(&d) * mp.transpose();
        (&c + c.transpose()) * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_dof_chain_by_hand() {
        // M = diag(1, 1), K = [[2, -1], [-1, 1]]: ω² = (3 ∓ √5) / 2.
        let m = DMatrix::identity(2, 2);
        let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.0]);
        let md = modes(&m, &k).unwrap();
        let s5 = 5f64.sqrt();
        assert!((md.omega[0].powi(2) - (3.0 - s5) / 2.0).abs() < 1e-14);
        assert!((md.omega[1].powi(2) - (3.0 + s5) / 2.0).abs() < 1e-14);
        // Residuals K φ − ω² M φ and orthonormality.
        for r in 0..2 {
            let phi = md.shapes.column(r);
            let res = &k * phi - &m * phi * md.omega[r].powi(2);
            assert!(res.amax() < 1e-14);
        }
        let g = md.shapes.transpose() * &m * &md.shapes;
        assert!((g - DMatrix::identity(2, 2)).amax() < 1e-14);
        // Modal mass at DOF 1 of mode 0 and the sum rule Σ 1/k_r = static flexibility.
        let b = [0.0, 1.0];
        let flex: f64 = (0..2)
            .map(|r| 1.0 / md.at_point(r, &b).modal_stiffness.unwrap())
            .sum();
        let kinv = k.try_inverse().unwrap();
        assert!((flex - kinv[(1, 1)]).abs() < 1e-13);
    }

    #[test]
    fn refuses_bad_matrices_naming_them() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let k = DMatrix::identity(2, 2);
        assert!(modes(&m, &k).unwrap_err().to_string().starts_with("mass:"));
        let m = DMatrix::identity(2, 2);
        let k = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        assert!(modes(&m, &k)
            .unwrap_err()
            .to_string()
            .starts_with("stiffness: must be symmetric"));
        let k = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 1.0]);
        assert!(modes(&m, &k)
            .unwrap_err()
            .to_string()
            .contains("negative spring"));
    }
}

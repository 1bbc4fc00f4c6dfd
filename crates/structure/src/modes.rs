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

use nppf_engine::nalgebra::DMatrix;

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
    if stiffness.amax() == 0.0 {
        return Err(StructureError::invalid(
            "stiffness: is zero (no elastic mode)",
        ));
    }
    use nppf_engine::linalg::symmetric_definite_eigen;
    // The eigenvalues come out accurate to ε max|λ|: a fine mesh's highest λ is 10¹⁵ times
    // its lowest, whose digits would be lost. A supported structure's (K positive
    // definite) are therefore found as the largest μ = 1/λ of M φ = μ K φ, each then
    // normalised to Φᵀ M Φ = I; only with a rigid-body mode is K φ = λ M φ solved as is.
    let (values, mut shapes) = match symmetric_definite_eigen(mass, stiffness) {
        Ok((mu, phi)) if mu.first().is_some_and(|m| *m > 0.0) => {
            let order: Vec<usize> = (0..n).rev().collect();
            let mut shapes = phi.select_columns(&order);
            let values = order.iter().map(|&i| 1.0 / mu[i]).collect::<Vec<f64>>();
            let m_phi = mass * &shapes;
            for (mut column, m_column) in shapes.column_iter_mut().zip(m_phi.column_iter()) {
                let norm = column.dot(&m_column).sqrt();
                column /= norm;
            }
            (values, shapes)
        }
        _ => symmetric_definite_eigen(stiffness, mass).map_err(|e| match e {
            nppf_engine::EngineError::InvalidInput(_) => StructureError::invalid(
                "mass: must be positive definite (its Cholesky factor failed)",
            ),
            _ => StructureError::invalid("modes: the eigenvalues did not converge"),
        })?,
    };
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let lowest = values[0];
    if lowest < -1e-10 * scale {
        return Err(StructureError::invalid(format!(
            "stiffness: must be positive semi-definite, but has the eigenvalue {lowest:.6e} (a negative spring)"
        )));
    }
    let omega = values.iter().map(|l| l.max(0.0).sqrt()).collect();
    for mut phi in shapes.column_iter_mut() {
        // A sign convention: the largest entry positive.
        let big = phi
            .iter()
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
        phi *= big.signum();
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

    /// Whether the lowest frequency is zero to the eigen-solve's precision (below 10⁻⁸
    /// times the highest: `ω²` at the rounding of the largest eigenvalue).
    pub fn has_rigid_body_mode(&self) -> bool {
        let top = self.omega.last().copied().unwrap_or(0.0);
        !(self.omega.first().copied().unwrap_or(0.0) > 1e-8 * top)
    }

    /// The modal damping ratio `φ_rᵀ C φ_r / (2 ω_r)` of mode `r` (exact for a modally
    /// damped structure; the diagonal part otherwise).
    pub fn damping_ratio(&self, r: usize, damping: &DMatrix<f64>) -> f64 {
        let phi = self.shapes.column(r);
        ratio(phi.dot(&(damping * phi)), self.omega[r])
    }

    /// [`Modes::damping_ratio`] of every mode (exact for a modally
    /// damped structure; the diagonal part otherwise); one product `C Φ` for them all.
    pub fn damping_ratios(&self, damping: &DMatrix<f64>) -> Vec<f64> {
        let c_phi = damping * &self.shapes;
        (0..self.len())
            .map(|r| ratio(self.shapes.column(r).dot(&c_phi.column(r)), self.omega[r]))
            .collect()
    }

    /// The damping matrix with the ratio `zeta` in every mode:
    /// `C = M Φ diag(2 ζ ω_r) Φᵀ M`.
    pub fn modal_damping(&self, mass: &DMatrix<f64>, zeta: f64) -> DMatrix<f64> {
        let mp = mass * &self.shapes;
        let mut scaled = mp.clone();
        for (mut column, w) in scaled.column_iter_mut().zip(&self.omega) {
            column *= 2.0 * zeta * w;
        }
        let c = scaled * mp.transpose();
        (&c + c.transpose()) * 0.5
    }
}

/// `φᵀ C φ / (2 ω)`, zero for a rigid-body mode.
fn ratio(modal_damping: f64, omega: f64) -> f64 {
    if omega > 0.0 {
        modal_damping / (2.0 * omega)
    } else {
        0.0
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

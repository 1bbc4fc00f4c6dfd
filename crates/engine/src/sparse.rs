//! Sparse square matrices (compressed sparse columns) and the sparse N-DOF system
//! `M q'' + C q' + K q + f_nl(q) = f cos(Ω t)` whose nonlinear elements sit at a few DOFs:
//! the input of the condensed harmonic balance ([`crate::condensed`]).

use nalgebra::DMatrix;

use crate::system::{MechanicalSystem, NonlinearElement};
use crate::EngineError;

/// A square sparse matrix in compressed sparse columns: column `j` holds the rows
/// `row_idx[col_ptr[j]..col_ptr[j + 1]]` (sorted, unique) with their `values`.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMatrix {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
}

impl SparseMatrix {
    /// Builds an `n × n` matrix from `(row, column, value)` entries; repeated entries are
    /// summed. Indices must be below `n` and values finite.
    pub fn from_triplets(n: usize, entries: &[(usize, usize, f64)]) -> Result<Self, EngineError> {
        if let Some(&(i, j, _)) = entries.iter().find(|(i, j, _)| *i >= n || *j >= n) {
            return Err(EngineError::InvalidInput(format!(
                "entry ({i}, {j}) is outside the {n} x {n} matrix (counted from 0)"
            )));
        }
        if entries.iter().any(|e| !e.2.is_finite()) {
            return Err(EngineError::InvalidInput(
                "every entry must be finite".into(),
            ));
        }
        let mut sorted: Vec<(usize, usize, f64)> = entries.to_vec();
        sorted.sort_by_key(|&(i, j, _)| (j, i));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(sorted.len());
        let mut values: Vec<f64> = Vec::with_capacity(sorted.len());
        let mut last: Option<(usize, usize)> = None;
        for (i, j, v) in sorted {
            if last == Some((i, j)) {
                *values.last_mut().expect("an entry was pushed") += v;
            } else {
                row_idx.push(i);
                values.push(v);
                col_ptr[j + 1] += 1;
                last = Some((i, j));
            }
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(EngineError::InvalidInput(
                "the sum of repeated entries overflows".into(),
            ));
        }
        Ok(Self {
            n,
            col_ptr,
            row_idx,
            values,
        })
    }

    /// The non-zero entries of a dense square matrix.
    pub fn from_dense(m: &DMatrix<f64>) -> Result<Self, EngineError> {
        if m.nrows() != m.ncols() {
            return Err(EngineError::InvalidInput(format!(
                "expected a square matrix, got {} x {}",
                m.nrows(),
                m.ncols()
            )));
        }
        let mut t = Vec::new();
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                if m[(i, j)] != 0.0 {
                    t.push((i, j, m[(i, j)]));
                }
            }
        }
        Self::from_triplets(m.nrows(), &t)
    }

    /// The `n × n` identity.
    pub fn identity(n: usize) -> Self {
        Self {
            n,
            col_ptr: (0..=n).collect(),
            row_idx: (0..n).collect(),
            values: vec![1.0; n],
        }
    }

    /// `a A + b B` (the union of both patterns).
    pub fn combination(a: f64, ma: &Self, b: f64, mb: &Self) -> Result<Self, EngineError> {
        if ma.n != mb.n {
            return Err(EngineError::InvalidInput(format!(
                "cannot add a {0} x {0} and a {1} x {1} matrix",
                ma.n, mb.n
            )));
        }
        let t: Vec<(usize, usize, f64)> = ma
            .triplets()
            .map(|(i, j, v)| (i, j, a * v))
            .chain(mb.triplets().map(|(i, j, v)| (i, j, b * v)))
            .collect();
        Self::from_triplets(ma.n, &t)
    }

    /// Dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Every stored entry as `(row, column, value)`, column by column.
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.n).flat_map(move |j| {
            (self.col_ptr[j]..self.col_ptr[j + 1])
                .map(move |p| (self.row_idx[p], j, self.values[p]))
        })
    }

    /// Entry `(i, j)` (0 when not stored).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let rows = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
        rows.binary_search(&i)
            .map_or(0.0, |p| self.values[self.col_ptr[j] + p])
    }

    /// True when `A = Aᵀ` exactly.
    pub fn is_symmetric(&self) -> bool {
        self.triplets().all(|(i, j, v)| self.get(j, i) == v)
    }

    /// Whether the symmetric part of `self + shift · other` is positive definite: its
    /// sparse Cholesky factor (faer, fill-reducing ordering) exists. With `shift = 0` the
    /// test of definiteness; with a small `shift` times a positive definite `other` (the
    /// mass), of semi-definiteness to that tolerance: an eigenvalue of `(self, other)`
    /// below `−shift` fails it. `O(fill-in)`, so it scales to systems whose dense
    /// eigenvalues are out of reach.
    pub fn cholesky_exists(&self, shift: f64, other: &SparseMatrix) -> bool {
        use faer::sparse::{SparseColMat, Triplet};
        let lower = |(i, j, v): (usize, usize, f64)| {
            let v = if i == j { v } else { 0.5 * v };
            Triplet::new(i.max(j), i.min(j), v)
        };
        let mut entries: Vec<Triplet<usize, usize, f64>> = self.triplets().map(lower).collect();
        if shift != 0.0 {
            entries.extend(other.triplets().map(|(i, j, v)| lower((i, j, shift * v))));
        }
        let Ok(matrix) =
            SparseColMat::<usize, f64>::try_new_from_triplets(self.n, self.n, &entries)
        else {
            return false;
        };
        matrix.sp_cholesky(faer::Side::Lower).is_ok()
    }

    /// The dense matrix.
    pub fn to_dense(&self) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for (i, j, v) in self.triplets() {
            m[(i, j)] = v;
        }
        m
    }

    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                y[self.row_idx[p]] += self.values[p] * x[j];
            }
        }
    }
}

/// Largest system for which `{ modal = ζ }` damping is built (a dense generalised
/// eigenproblem, `O(N³)`, and a dense damping matrix).
pub const MAX_MODAL_DOFS: usize = 3000;

/// The damping matrix with modal damping ratios `ζ_r`: `C = M Φ diag(2 ζ_r ω_r) Φᵀ M`
/// with `K Φ = M Φ Ω²`, `Φᵀ M Φ = I` (mass-normalised modes, ω_r ascending). `zetas` holds
/// one ratio for every mode, or one per mode. `M` must be symmetric positive definite and
/// `K` symmetric; the result is dense in general, so `N ≤ MAX_MODAL_DOFS`.
pub fn modal_damping(
    mass: &SparseMatrix,
    stiffness: &SparseMatrix,
    zetas: &[f64],
) -> Result<SparseMatrix, EngineError> {
    let n = mass.dim();
    let bad = |m: String| Err(EngineError::InvalidInput(m));
    if stiffness.dim() != n {
        return bad(format!(
            "stiffness: expected {n} x {n} like the mass, got {0} x {0}",
            stiffness.dim()
        ));
    }
    if n > MAX_MODAL_DOFS {
        return bad(format!(
            "modal damping needs every mode (a dense eigenproblem): at most {MAX_MODAL_DOFS} DOFs, \
             the system has {n}; use rayleigh = [a, b] or a damping matrix"
        ));
    }
    if !(zetas.len() == 1 || zetas.len() == n) {
        return bad(format!(
            "modal: expected one damping ratio or one per mode ({n}), got {}",
            zetas.len()
        ));
    }
    if zetas.iter().any(|z| !(z.is_finite() && *z >= 0.0)) {
        return bad("modal: damping ratios must be finite and non-negative".into());
    }
    if !mass.is_symmetric() || !stiffness.is_symmetric() {
        return bad("modal damping needs symmetric mass and stiffness matrices".into());
    }
    let m = mass.to_dense();
    let chol = m.clone().cholesky().ok_or_else(|| {
        EngineError::InvalidInput(
            "modal damping needs a positive definite mass matrix (its Cholesky factor failed)"
                .into(),
        )
    })?;
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or_else(|| EngineError::Singular("mass: singular Cholesky factor".into()))?;
    // A = L⁻¹ K L⁻ᵀ: symmetric, eigenvalues ω², modes Φ = L⁻ᵀ V.
    let a = &linv * stiffness.to_dense() * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    if eig
        .eigenvalues
        .iter()
        .any(|w2| *w2 < -1e-9 * eig.eigenvalues.amax().max(1.0))
    {
        return bad("modal damping needs a positive semi-definite stiffness matrix".into());
    }
    // M Φ = L V, so C = L V diag(2ζω) Vᵀ Lᵀ.
    let lv = &l * &eig.eigenvectors;
    let mut scaled = lv.clone();
    for (rank, &r) in order.iter().enumerate() {
        let omega = eig.eigenvalues[r].max(0.0).sqrt();
        let zeta = if zetas.len() == 1 {
            zetas[0]
        } else {
            zetas[rank]
        };
        scaled.column_mut(r).scale_mut(2.0 * zeta * omega);
    }
    let c = scaled * lv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let scale = c.amax();
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            if c[(i, j)].abs() > 1e-15 * scale {
                t.push((i, j, c[(i, j)]));
            }
        }
    }
    SparseMatrix::from_triplets(n, &t)
}

/// `M q'' + C q' + K q + f_nl(q, q') = f cos(Ω t)` with sparse `M`, `C`, `K` and placed
/// nonlinear elements (grounded or between two DOFs), which act on a few DOFs only.
#[derive(Debug, Clone)]
pub struct SparseSystem {
    mass: SparseMatrix,
    damping: SparseMatrix,
    stiffness: SparseMatrix,
    forcing: Vec<f64>,
    nonlinear: Vec<NonlinearElement>,
    nonlinear_dofs: Vec<usize>,
    /// The nonlinear elements on the nonlinear DOFs alone (renumbered `0..m`), with unit
    /// mass and no linear part: the AFT of the condensed balance.
    nonlinear_part: MechanicalSystem,
}

impl SparseSystem {
    /// Checks and builds a system: matrices of one size `N`, forcing of length `N`, every
    /// value finite, placed elements (every kind but custom) with DOFs in range (custom force laws need the
    /// full [`MechanicalSystem`]).
    pub fn new(
        mass: SparseMatrix,
        damping: SparseMatrix,
        stiffness: SparseMatrix,
        forcing: Vec<f64>,
        nonlinear: Vec<NonlinearElement>,
    ) -> Result<Self, EngineError> {
        let n = mass.dim();
        if n == 0 {
            return Err(EngineError::InvalidInput(
                "mass: the system needs at least one degree of freedom".into(),
            ));
        }
        for (name, m) in [("damping", &damping), ("stiffness", &stiffness)] {
            if m.dim() != n {
                return Err(EngineError::InvalidInput(format!(
                    "{name}: expected a {n} x {n} matrix like the mass, got {0} x {0}",
                    m.dim()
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
        let mut dofs = Vec::new();
        for (i, e) in nonlinear.iter().enumerate() {
            let Some((dof, to)) = e.dofs() else {
                return Err(EngineError::InvalidInput(format!(
                    "nonlinear element {i}: a custom force law acts on every DOF; the sparse \
                     system takes placed elements only (use MechanicalSystem)"
                )));
            };
            if dof >= n || to.is_some_and(|j| j >= n) {
                return Err(EngineError::InvalidInput(format!(
                    "nonlinear element {i}: DOF index out of range (the system has {n} DOFs, counted from 0)"
                )));
            }
            dofs.push(dof);
            dofs.extend(to);
        }
        dofs.sort_unstable();
        dofs.dedup();
        let local = |d: usize| dofs.binary_search(&d).expect("collected above");
        // The remaining checks (distinct DOFs, parameters) are MechanicalSystem::new's.
        let renumbered: Vec<NonlinearElement> = nonlinear
            .iter()
            .map(|e| e.renumbered(local).expect("custom laws refused above"))
            .collect();
        let m = dofs.len().max(1);
        let nonlinear_part = MechanicalSystem::new(
            DMatrix::identity(m, m),
            DMatrix::zeros(m, m),
            DMatrix::zeros(m, m),
            vec![0.0; m],
            renumbered,
        )?;
        Ok(Self {
            mass,
            damping,
            stiffness,
            forcing,
            nonlinear,
            nonlinear_dofs: dofs,
            nonlinear_part,
        })
    }

    /// The same system with sparse matrices.
    pub fn from_dense(system: &MechanicalSystem) -> Result<Self, EngineError> {
        Self::new(
            SparseMatrix::from_dense(system.mass())?,
            SparseMatrix::from_dense(system.damping())?,
            SparseMatrix::from_dense(system.stiffness())?,
            system.forcing().to_vec(),
            system.nonlinear().to_vec(),
        )
    }

    /// The same system with dense matrices (for the full balance and Hill's method at
    /// small N; checks that the mass matrix is invertible).
    pub fn to_dense(&self) -> Result<MechanicalSystem, EngineError> {
        MechanicalSystem::new(
            self.mass.to_dense(),
            self.damping.to_dense(),
            self.stiffness.to_dense(),
            self.forcing.clone(),
            self.nonlinear.clone(),
        )
    }

    /// Number of degrees of freedom `N`.
    pub fn dofs(&self) -> usize {
        self.mass.dim()
    }
    pub fn mass(&self) -> &SparseMatrix {
        &self.mass
    }
    pub fn damping(&self) -> &SparseMatrix {
        &self.damping
    }
    pub fn stiffness(&self) -> &SparseMatrix {
        &self.stiffness
    }
    /// Amplitudes of the `cos(Ω t)` forcing, one per DOF.
    pub fn forcing(&self) -> &[f64] {
        &self.forcing
    }
    pub fn nonlinear(&self) -> &[NonlinearElement] {
        &self.nonlinear
    }
    /// The DOFs that carry a nonlinear element, ascending.
    pub fn nonlinear_dofs(&self) -> &[usize] {
        &self.nonlinear_dofs
    }
    /// The nonlinear elements renumbered onto [`Self::nonlinear_dofs`] (unit mass, no
    /// linear part).
    pub fn nonlinear_part(&self) -> &MechanicalSystem {
        &self.nonlinear_part
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_tells_definite_semi_definite_and_indefinite_apart() {
        // tridiag(-1, d, -1) of order n has the eigenvalues d - 2 cos(k π / (n + 1)):
        // d = 2 definite, d = 1.9 indefinite with a positive diagonal; the free-free
        // chain (d = 1 at both ends) singular semi-definite.
        let n = 300;
        let chain = |d: f64, ends: f64| {
            let mut t = Vec::new();
            for i in 0..n {
                t.push((i, i, if i == 0 || i == n - 1 { ends } else { d }));
                if i + 1 < n {
                    t.push((i, i + 1, -1.0));
                    t.push((i + 1, i, -1.0));
                }
            }
            SparseMatrix::from_triplets(n, &t).unwrap()
        };
        let identity =
            SparseMatrix::from_triplets(n, &(0..n).map(|i| (i, i, 1.0)).collect::<Vec<_>>())
                .unwrap();
        assert!(chain(2.0, 2.0).cholesky_exists(0.0, &identity));
        assert!(!chain(1.9, 1.9).cholesky_exists(0.0, &identity));
        assert!(!chain(1.9, 1.9).cholesky_exists(1e-8, &identity));
        let free = chain(2.0, 1.0);
        assert!(free.cholesky_exists(1e-8, &identity));
        // Only the symmetric part counts: a skew part adds nothing.
        let mut skewed: Vec<_> = chain(2.0, 2.0).triplets().collect();
        skewed.extend([(0, 5, 3.0), (5, 0, -3.0)]);
        let skewed = SparseMatrix::from_triplets(n, &skewed).unwrap();
        assert!(skewed.cholesky_exists(0.0, &identity));
    }

    #[test]
    fn triplets_are_summed_and_sorted() {
        let m =
            SparseMatrix::from_triplets(3, &[(2, 0, 1.0), (0, 0, 2.0), (2, 0, 0.5), (1, 2, -3.0)])
                .unwrap();
        assert_eq!(m.nnz(), 3);
        assert_eq!(m.get(2, 0), 1.5);
        assert_eq!(m.get(1, 2), -3.0);
        assert_eq!(m.get(1, 1), 0.0);
        let mut y = [0.0; 3];
        m.mul_vec(&[1.0, 2.0, 3.0], &mut y);
        assert_eq!(y, [2.0, -9.0, 1.5]);
        assert!(!m.is_symmetric());
        assert!(SparseMatrix::from_triplets(2, &[(2, 0, 1.0)]).is_err());
        assert!(SparseMatrix::from_triplets(2, &[(0, 0, f64::NAN)]).is_err());
        let d = m.to_dense();
        assert_eq!(SparseMatrix::from_dense(&d).unwrap(), m);
    }

    #[test]
    fn modal_damping_gives_the_ratios_in_modal_coordinates() {
        // Two masses (1 and 2) in a chain of unit springs.
        let m = SparseMatrix::from_triplets(2, &[(0, 0, 1.0), (1, 1, 2.0)]).unwrap();
        let k =
            SparseMatrix::from_triplets(2, &[(0, 0, 2.0), (0, 1, -1.0), (1, 0, -1.0), (1, 1, 1.0)])
                .unwrap();
        let zetas = [0.01, 0.05];
        let c = modal_damping(&m, &k, &zetas).unwrap().to_dense();
        // Closed form: det(K − ω² M) = 2ω⁴ − 5ω² + 1 = 0.
        let disc = (25.0f64 - 8.0).sqrt();
        let w2 = [(5.0 - disc) / 4.0, (5.0 + disc) / 4.0];
        for (r, &w2r) in w2.iter().enumerate() {
            // Mode: (2 − ω²) φ0 = φ1, mass-normalised.
            let phi = nalgebra::DVector::from_vec(vec![1.0, 2.0 - w2r]);
            let mm = phi[0] * phi[0] + 2.0 * phi[1] * phi[1];
            let phi = phi / mm.sqrt();
            let modal = (phi.transpose() * &c * &phi)[(0, 0)];
            assert!(
                (modal - 2.0 * zetas[r] * w2r.sqrt()).abs() < 1e-13,
                "mode {r}: {modal}"
            );
        }
        assert!(modal_damping(&m, &k, &[0.1, 0.2, 0.3]).is_err());
        assert!(modal_damping(&m, &k, &[-0.1]).is_err());
    }

    #[test]
    fn nonlinear_dofs_are_renumbered() {
        let n = 5;
        let s = SparseSystem::new(
            SparseMatrix::identity(n),
            SparseMatrix::identity(n),
            SparseMatrix::identity(n),
            vec![1.0; n],
            vec![
                NonlinearElement::cubic(3, Some(1), 2.0),
                NonlinearElement::cubic(1, None, 1.0),
            ],
        )
        .unwrap();
        assert_eq!(s.nonlinear_dofs(), &[1, 3]);
        let part = s.nonlinear_part();
        let mut f = [0.0; 2];
        // q1 = 0.5, q3 = 1: 2 (1 − 0.5)³ on q3, minus that and 0.5³ on q1.
        part.nonlinear_force(&[0.5, 1.0], &[0.0; 2], &mut f);
        assert!((f[1] - 0.25).abs() < 1e-15 && (f[0] - (0.125 - 0.25)).abs() < 1e-15);
        let bad = SparseSystem::new(
            SparseMatrix::identity(n),
            SparseMatrix::identity(n + 1),
            SparseMatrix::identity(n),
            vec![1.0; n],
            vec![],
        );
        assert!(matches!(bad, Err(EngineError::InvalidInput(m)) if m.starts_with("damping")));
    }
}

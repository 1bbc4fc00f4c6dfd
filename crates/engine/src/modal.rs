//! Modal analysis of large sparse structures: the lowest modes of `K φ = ω² M φ`.
//!
//! [`lowest_modes`] runs the shift-invert Lanczos iteration (Ericsson & Ruhe 1980, "The
//! spectral transformation Lanczos method", Math. Comp. 35, 1251-1268; Golub & Van Loan,
//! *Matrix Computations*, 4th ed., §10.1) on `A = K⁻¹ M`, which is self-adjoint in the
//! `M` inner product and whose largest eigenvalues `θ = 1/ω²` are the lowest modes. One
//! sparse LU of `K` (`faer`) serves every step; every Lanczos vector is kept and the new
//! one is orthogonalised against all of them twice ("twice is enough", Parlett), so no
//! spurious copies appear. A Ritz pair `(θ, y = Q s)` of the tridiagonal `T_j` has the
//! residual `‖A y − θ y‖_M = β_j |s_j|` (Parlett, *The Symmetric Eigenvalue Problem*,
//! §13.2), the convergence test used here.
//!
//! One start vector finds one copy of a repeated eigenvalue only (a structure with exact
//! symmetries has such pairs); the returned count below a frequency is then short by
//! the multiplicity minus one.

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut};
use nalgebra::{DMatrix, SymmetricEigen};

use crate::sparse::SparseMatrix;
use crate::EngineError;

/// Which modes [`lowest_modes`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeRequest {
    /// Every mode with `ω ≤` this frequency (rad per unit time).
    Below(f64),
    /// The lowest `count` modes.
    Lowest(usize),
}

/// Lowest modes of `K φ = ω² M φ`, ascending.
#[derive(Debug, Clone)]
pub struct Modes {
    /// Natural frequencies `ω_r`.
    pub frequencies: Vec<f64>,
    /// Mass-normalised shapes (`φ_rᵀ M φ_s = δ_rs`), one column per mode.
    pub shapes: DMatrix<f64>,
    /// Relative residual bounds `‖K⁻¹M φ − ω⁻² φ‖_M ω²` of each mode.
    pub residuals: Vec<f64>,
    /// Lanczos steps taken.
    pub steps: usize,
}

/// Relative residual below which a Ritz pair counts as converged.
pub const MODE_TOLERANCE: f64 = 1e-10;

/// A real sparse LU with its pattern (for repeated solves).
pub(crate) struct RealLu {
    lu: Lu<usize, f64>,
    n: usize,
}

impl RealLu {
    /// Factors `a` (`what` names it in the error).
    pub(crate) fn new(a: &SparseMatrix, what: &str) -> Result<Self, EngineError> {
        let n = a.dim();
        let pattern = SymbolicSparseColMat::<usize>::new_checked(
            n,
            n,
            a.col_ptr().to_vec(),
            None,
            a.row_idx().to_vec(),
        );
        let symbolic = SymbolicLu::try_new(pattern.as_ref())
            .map_err(|e| EngineError::InvalidInput(format!("sparse LU analysis failed: {e:?}")))?;
        let lu =
            Lu::try_new_with_symbolic(symbolic, SparseColMatRef::new(pattern.as_ref(), a.values()))
                .map_err(|_| EngineError::Singular(format!("{what} is singular")))?;
        Ok(Self { lu, n })
    }

    /// Solves `A X = B` in place for the `cols` columns of `b` (column-major); fails on a
    /// non-finite result (a singular matrix the factorisation did not detect).
    pub(crate) fn solve(&self, b: &mut [f64], cols: usize, what: &str) -> Result<(), EngineError> {
        self.lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, self.n, cols),
        );
        if b.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(EngineError::Singular(format!("{what} is singular")))
        }
    }
}

/// The lowest modes of `K φ = ω² M φ` for sparse symmetric `K` (nonsingular: a supported
/// structure) and `M` (positive definite), by shift-invert Lanczos (module doc).
pub fn lowest_modes(
    k: &SparseMatrix,
    m: &SparseMatrix,
    request: ModeRequest,
) -> Result<Modes, EngineError> {
    let n = k.dim();
    if m.dim() != n {
        return Err(EngineError::InvalidInput(format!(
            "mass: expected a {n} x {n} matrix like the stiffness, got {0} x {0}",
            m.dim()
        )));
    }
    if !(k.is_symmetric() && m.is_symmetric()) {
        return Err(EngineError::InvalidInput(
            "modal analysis needs symmetric stiffness and mass matrices".into(),
        ));
    }
    match request {
        ModeRequest::Below(w) if !(w.is_finite() && w > 0.0) => {
            return Err(EngineError::InvalidInput(format!(
                "modes below {w}: the frequency must be finite and positive"
            )))
        }
        _ => {}
    }
    if n == 0 || request == ModeRequest::Lowest(0) {
        return Ok(Modes {
            frequencies: vec![],
            shapes: DMatrix::zeros(n, 0),
            residuals: vec![],
            steps: 0,
        });
    }
    let lu = RealLu::new(k, "the stiffness matrix (a free structure?)")?;
    // Deterministic start vector with every component non-zero.
    let mut q: Vec<f64> = (0..n)
        .map(|i| 1.0 + 0.5 * ((i as f64 * 0.618_033_988_75).fract() - 0.5))
        .collect();
    let mut mq = vec![0.0; n];
    m.mul_vec(&q, &mut mq);
    let norm = dot(&q, &mq).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(EngineError::InvalidInput(
            "the mass matrix is not positive definite".into(),
        ));
    }
    q.iter_mut().for_each(|v| *v /= norm);
    mq.iter_mut().for_each(|v| *v /= norm);
    let mut basis: Vec<Vec<f64>> = vec![q];
    let mut mbasis: Vec<Vec<f64>> = vec![mq];
    let (mut alpha, mut beta): (Vec<f64>, Vec<f64>) = (vec![], vec![]);
    let mut w = vec![0.0; n];
    let mut mw = vec![0.0; n];
    loop {
        let j = basis.len() - 1;
        w.copy_from_slice(&mbasis[j]);
        lu.solve(&mut w, 1, "the stiffness matrix")?;
        let a = dot(&mbasis[j], &w);
        alpha.push(a);
        for (wi, qi) in w.iter_mut().zip(&basis[j]) {
            *wi -= a * qi;
        }
        if j > 0 {
            let b = beta[j - 1];
            for (wi, qi) in w.iter_mut().zip(&basis[j - 1]) {
                *wi -= b * qi;
            }
        }
        for _ in 0..2 {
            for (qi, mqi) in basis.iter().zip(&mbasis) {
                let c = dot(mqi, &w);
                for (wv, qv) in w.iter_mut().zip(qi) {
                    *wv -= c * qv;
                }
            }
        }
        m.mul_vec(&w, &mut mw);
        let b = dot(&w, &mw).max(0.0).sqrt();
        let steps = alpha.len();
        let exhausted = steps == n || !(b > 1e-14 * a.abs().max(f64::MIN_POSITIVE));
        // The Ritz values every few steps (cheap: a small tridiagonal eigenproblem).
        if exhausted || steps % 4 == 0 {
            let t = DMatrix::from_fn(steps, steps, |r, c| {
                if r == c {
                    alpha[r]
                } else if r + 1 == c || c + 1 == r {
                    beta[r.min(c)]
                } else {
                    0.0
                }
            });
            let eig = SymmetricEigen::new(t);
            let mut order: Vec<usize> = (0..steps).collect();
            order.sort_by(|&p, &q| eig.eigenvalues[q].total_cmp(&eig.eigenvalues[p]));
            let theta_max = eig.eigenvalues[order[0]].abs().max(f64::MIN_POSITIVE);
            let residual = |r: usize| {
                if exhausted {
                    0.0
                } else {
                    b * eig.eigenvectors[(steps - 1, r)].abs() / theta_max
                }
            };
            let converged = |r: usize| residual(r) <= MODE_TOLERANCE;
            // Wanted: the leading Ritz values (largest θ); done when all are converged
            // and, below a frequency, a converged one lies beyond it.
            let wanted: Vec<usize> = match request {
                ModeRequest::Below(wc) => {
                    let tc = 1.0 / (wc * wc);
                    let inside: Vec<usize> = order
                        .iter()
                        .copied()
                        .filter(|&r| eig.eigenvalues[r] >= tc)
                        .collect();
                    let beyond = order
                        .iter()
                        .any(|&r| eig.eigenvalues[r] < tc && converged(r));
                    if exhausted || (beyond && inside.iter().all(|&r| converged(r))) {
                        inside
                    } else {
                        vec![usize::MAX]
                    }
                }
                ModeRequest::Lowest(c) => {
                    let lead: Vec<usize> = order.iter().copied().take(c).collect();
                    if exhausted || (lead.len() == c && lead.iter().all(|&r| converged(r))) {
                        lead
                    } else {
                        vec![usize::MAX]
                    }
                }
            };
            if wanted.first() != Some(&usize::MAX) {
                let mut shapes = DMatrix::zeros(n, wanted.len());
                let mut frequencies = Vec::with_capacity(wanted.len());
                let mut residuals = Vec::with_capacity(wanted.len());
                for (c, &r) in wanted.iter().enumerate() {
                    let theta = eig.eigenvalues[r];
                    if !(theta > 0.0) {
                        return Err(EngineError::InvalidInput(
                            "the stiffness matrix is not positive definite".into(),
                        ));
                    }
                    frequencies.push(1.0 / theta.sqrt());
                    residuals.push(residual(r) * theta_max / theta);
                    for (qi, &s) in basis.iter().zip(eig.eigenvectors.column(r).iter()) {
                        for (row, v) in qi.iter().enumerate() {
                            shapes[(row, c)] += s * v;
                        }
                    }
                }
                return Ok(Modes {
                    frequencies,
                    shapes,
                    residuals,
                    steps,
                });
            }
        }
        if exhausted {
            return Err(EngineError::Diverged(
                "Lanczos: the Krylov space is exhausted before the modes converged".into(),
            ));
        }
        beta.push(b);
        basis.push(w.iter().map(|v| v / b).collect());
        mbasis.push(mw.iter().map(|v| v / b).collect());
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fixed-free chain of `n` unit masses and springs `k`: `ω_r = 2 √k sin((2r − 1) π /
    /// (2 (2n + 1)))` (the lumped rod's closed form).
    fn chain(n: usize, k: f64) -> (SparseMatrix, SparseMatrix) {
        let mut e = Vec::new();
        for i in 0..n {
            e.push((i, i, if i == 0 { k } else { 2.0 * k }));
            if i + 1 < n {
                e.push((i, i + 1, -k));
                e.push((i + 1, i, -k));
            }
        }
        (
            SparseMatrix::from_triplets(n, &e).unwrap(),
            SparseMatrix::identity(n),
        )
    }

    fn exact(n: usize, k: f64, r: usize) -> f64 {
        2.0 * k.sqrt()
            * ((2 * r - 1) as f64 * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin()
    }

    #[test]
    fn chain_frequencies_match_the_closed_form() {
        let (n, k) = (2000, 4.0e4);
        let (kk, mm) = chain(n, k);
        let modes = lowest_modes(&kk, &mm, ModeRequest::Below(exact(n, k, 8) * 1.01)).unwrap();
        assert_eq!(modes.frequencies.len(), 8);
        for (r, w) in modes.frequencies.iter().enumerate() {
            let e = exact(n, k, r + 1);
            assert!((w - e).abs() < 1e-9 * e, "mode {}: {w} vs {e}", r + 1);
        }
        // Mass-normalised, orthogonal, and eigenvectors: K φ = ω² M φ.
        let phi = &modes.shapes;
        let g = phi.transpose() * mm.to_dense() * phi;
        assert!((g - DMatrix::identity(8, 8)).abs().max() < 1e-10);
        let mut kp = vec![0.0; n];
        for (r, w) in modes.frequencies.iter().enumerate() {
            let col: Vec<f64> = phi.column(r).iter().copied().collect();
            kk.mul_vec(&col, &mut kp);
            let err = kp
                .iter()
                .zip(&col)
                .map(|(a, b)| (a - w * w * b).abs())
                .fold(0.0, f64::max);
            // Backward error: against ‖K‖∞ ‖φ‖∞ (= 4k ‖φ‖∞ for the chain).
            let scale = 4.0 * k * col.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(err < 1e-10 * scale, "mode {r}: {err} vs {scale}");
        }
    }

    #[test]
    fn lowest_count_and_small_problems() {
        let (kk, mm) = chain(5, 1.0);
        // Every mode of a 5-DOF chain: the Krylov space is exhausted exactly.
        let all = lowest_modes(&kk, &mm, ModeRequest::Lowest(5)).unwrap();
        for r in 0..5 {
            assert!((all.frequencies[r] - exact(5, 1.0, r + 1)).abs() < 1e-12);
        }
        let two = lowest_modes(&kk, &mm, ModeRequest::Lowest(2)).unwrap();
        assert_eq!(two.frequencies.len(), 2);
        assert!(lowest_modes(&kk, &mm, ModeRequest::Below(-1.0)).is_err());
        // A free structure (singular K) is refused with a message, not a panic.
        let free =
            SparseMatrix::from_triplets(2, &[(0, 0, 1.0), (0, 1, -1.0), (1, 0, -1.0), (1, 1, 1.0)])
                .unwrap();
        assert!(lowest_modes(&free, &SparseMatrix::identity(2), ModeRequest::Lowest(1)).is_err());
    }
}

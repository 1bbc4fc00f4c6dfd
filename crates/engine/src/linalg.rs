//! Small dense linear algebra for hot loops.
//!
//! `nalgebra`'s LU takes its matrix by value, so a Newton loop using it would allocate a
//! copy per iteration. [`LuWorkspace`] factors in place in storage allocated once.
//! Eigenvalues (Hill's method) come from `nalgebra`.

use crate::EngineError;

/// In-place LU factorisation with partial pivoting of an `n × n` row-major matrix,
/// with storage allocated once and reused.
#[derive(Debug, Clone)]
pub struct LuWorkspace {
    n: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
    work: Vec<f64>,
}

impl LuWorkspace {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            lu: vec![0.0; n * n],
            perm: (0..n).collect(),
            work: vec![0.0; n],
        }
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    /// The matrix to factor, row-major, to be filled before [`Self::factor`].
    pub fn matrix_mut(&mut self) -> &mut [f64] {
        &mut self.lu
    }

    /// Factors the matrix in place (`P A = L U`). Fails on a zero or non-finite pivot.
    pub fn factor(&mut self) -> Result<(), EngineError> {
        let n = self.n;
        let a = &mut self.lu;
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..n {
            let (mut piv, mut best) = (k, a[k * n + k].abs());
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            if !(best > scale * f64::EPSILON * n as f64) || !best.is_finite() {
                return Err(EngineError::Singular(format!(
                    "zero pivot in column {k} of a {n} x {n} system"
                )));
            }
            if piv != k {
                for j in 0..n {
                    a.swap(k * n + j, piv * n + j);
                }
                self.perm.swap(k, piv);
            }
            let d = 1.0 / a[k * n + k];
            for i in k + 1..n {
                let l = a[i * n + k] * d;
                a[i * n + k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        a[i * n + j] -= l * a[k * n + j];
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A x = b` with the factors; `x` must not alias `b`.
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        let a = &self.lu;
        for i in 0..n {
            let mut s = b[self.perm[i]];
            for j in 0..i {
                s -= a[i * n + j] * x[j];
            }
            x[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for j in i + 1..n {
                s -= a[i * n + j] * x[j];
            }
            x[i] = s / a[i * n + i];
        }
    }

    /// Solves `Aᵀ x = b` with the same factors (`Uᵀ Lᵀ P x = b`); `x` must not alias `b`.
    pub fn solve_transposed(&mut self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        let (a, z) = (&self.lu, &mut self.work);
        for i in 0..n {
            let mut s = b[i];
            for j in 0..i {
                s -= a[j * n + i] * z[j];
            }
            z[i] = s / a[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = z[i];
            for j in i + 1..n {
                s -= a[j * n + i] * z[j];
            }
            z[i] = s;
        }
        for i in 0..n {
            x[self.perm[i]] = z[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system_to_residual_precision() {
        // A needs row exchanges (zero leading entry).
        let a = [0.0, 2.0, 1.0, 1.0, -1.0, 3.0, 4.0, 1.0, -2.0];
        let b = [1.0, 2.0, 3.0];
        let mut lu = LuWorkspace::new(3);
        lu.matrix_mut().copy_from_slice(&a);
        lu.factor().unwrap();
        let mut x = [0.0; 3];
        lu.solve(&b, &mut x);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i * 3 + j] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-14);
        }
        lu.solve_transposed(&b, &mut x);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[j * 3 + i] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-14, "transposed row {i}: {r}");
        }
    }

    #[test]
    fn reports_singular_matrices() {
        let mut lu = LuWorkspace::new(2);
        lu.matrix_mut().copy_from_slice(&[1.0, 2.0, 2.0, 4.0]);
        assert!(lu.factor().is_err());
        lu.matrix_mut().copy_from_slice(&[f64::NAN, 0.0, 0.0, 1.0]);
        assert!(lu.factor().is_err());
    }
}

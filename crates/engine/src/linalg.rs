//! Small dense linear algebra for hot loops.
//!
//! `nalgebra`'s LU takes its matrix by value, so a Newton loop using it would allocate a
//! copy per iteration. [`LuWorkspace`] factors in place in storage allocated once.
//! Eigenvalues (the structure's closed-loop poles) come from [`eigenvalues`]: `nalgebra`'s
//! Hessenberg reduction followed by a Francis double-shift QR iteration with a bounded
//! number of iterations (`nalgebra`'s own eigenvalue routine iterates without a limit and
//! never returns on some badly scaled matrices).

use nalgebra::DMatrix;
use num_complex::Complex;

use crate::EngineError;

/// The generalised symmetric-definite eigenproblem `K φ = λ M φ` (`M` symmetric positive
/// definite, `K` symmetric; their lower triangles read): the eigenvalues ascending and
/// the eigenvectors as the columns of `Φ` in the same order, `Φᵀ M Φ = I`.
///
/// `M = L Lᵀ` (Cholesky), the standard problem `L⁻¹ K L⁻ᵀ v = λ v` (scaled to a unit
/// largest entry) by faer's blocked tridiagonal reduction and divide and conquer, then
/// `Φ = L⁻ᵀ V`; `O(N³)`, about ten times faster than `nalgebra`'s unblocked routines at
/// `N = 2000`. Each eigenvalue is accurate to about `ε max|λ|` in absolute terms: the
/// largest are the accurate ones (solve `M φ = μ K φ` for accurate lowest modes).
/// Errors: [`EngineError::InvalidInput`] when `M`'s Cholesky factor fails (not positive
/// definite), [`EngineError::Diverged`] when the eigen-iteration does not converge.
pub fn symmetric_definite_eigen(
    stiffness: &DMatrix<f64>,
    mass: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), EngineError> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    use faer::{Mat, Par, Side};
    let n = mass.nrows();
    assert!(
        mass.is_square() && stiffness.shape() == (n, n),
        "symmetric_definite_eigen: the matrices must be square and of one size"
    );
    let llt = Mat::from_fn(n, n, |i, j| mass[(i, j)])
        .llt(Side::Lower)
        .map_err(|_| {
            EngineError::InvalidInput("not positive definite (its Cholesky factor failed)".into())
        })?;
    let l = llt.L();
    // X = L⁻¹ K, then (L⁻¹ Xᵀ) = L⁻¹ K L⁻ᵀ.
    let mut x = Mat::from_fn(n, n, |i, j| stiffness[(i, j)]);
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut a = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, a.as_mut(), Par::Seq);
    let mut scale = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            scale = scale.max(a[(i, j)].abs());
        }
    }
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]) / scale);
    let eig = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EngineError::Diverged(format!("symmetric eigenproblem: {e:?}")))?;
    let s = eig.S().column_vector();
    let mut phi = eig.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), Par::Seq);
    let values = (0..n).map(|i| s[i] * scale).collect();
    Ok((values, DMatrix::from_fn(n, n, |i, j| phi[(i, j)])))
}

/// Francis QR iterations allowed per eigenvalue (or pair) before [`eigenvalues`] gives up;
/// LAPACK's `dhseqr` allows 30, with exceptional shifts every 10.
pub const QR_ITERATIONS_PER_EIGENVALUE: usize = 60;

/// The eigenvalues of a real square matrix, in no particular order.
///
/// Hessenberg reduction (Householder, `nalgebra`), then the Francis implicit double-shift
/// QR iteration on the Hessenberg matrix without accumulating the transformations
/// (Golub & Van Loan, *Matrix Computations*, 4th ed., §7.5, Algorithms 7.5.1 and 7.5.2),
/// with an exceptional shift every 10 iterations without deflation (the idea of LAPACK's
/// `dlahqr`) and at most [`QR_ITERATIONS_PER_EIGENVALUE`] iterations per eigenvalue (or
/// pair). Fails with [`EngineError::Diverged`] on a non-finite entry or when the limit is
/// reached.
pub fn eigenvalues(a: DMatrix<f64>) -> Result<Vec<Complex<f64>>, EngineError> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "eigenvalues of a non-square matrix");
    if a.iter().any(|v| !v.is_finite()) {
        return Err(EngineError::Diverged(
            "eigenvalues: the matrix has a non-finite entry".into(),
        ));
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    // Scale to unit largest entry so that neither the Householder reflections nor the
    // shifts overflow; the eigenvalues scale back linearly.
    let amax = a.amax();
    let scale = if amax > 0.0 { amax } else { 1.0 };
    let mut h = if n > 2 {
        nalgebra::linalg::Hessenberg::new(a / scale).unpack_h()
    } else {
        a / scale
    };
    let mut values = vec![Complex::new(0.0, 0.0); n];
    hessenberg_eigenvalues(&mut h, &mut values)?;
    Ok(values.into_iter().map(|l| l * scale).collect())
}

/// Iterations without deflation after which an exceptional shift replaces the Francis
/// shifts (as in LAPACK's `dlahqr`).
const EXCEPTIONAL_SHIFT_PERIOD: usize = 10;

/// Eigenvalues of the upper Hessenberg matrix `h` (overwritten; entries below the
/// subdiagonal are taken as zero and set so) into `values`, by the deflation loop of
/// Golub & Van Loan §7.5 (Algorithm 7.5.2) around Francis double-shift steps
/// (Algorithm 7.5.1).
///
/// The active window is the unreduced block `h[lo..=hi, lo..=hi]`: everything below
/// `hi` has deflated into 1 × 1 and 2 × 2 blocks whose eigenvalues are already in
/// `values`. As only eigenvalues are wanted, the steps transform the window alone.
fn hessenberg_eigenvalues(
    h: &mut DMatrix<f64>,
    values: &mut [Complex<f64>],
) -> Result<(), EngineError> {
    let n = h.nrows();
    // Fallback scale of the deflation test where both neighbouring diagonal entries vanish.
    let mut norm = 0.0f64;
    for col in 0..n {
        for row in 0..n {
            if row <= col + 1 {
                norm = norm.max(h[(row, col)].abs());
            } else {
                h[(row, col)] = 0.0;
            }
        }
    }
    if norm == 0.0 {
        values.iter_mut().for_each(|v| *v = Complex::new(0.0, 0.0));
        return Ok(());
    }
    // `end` is one past the last row of the window (`hi = end - 1`); 0 when all is done.
    let mut end = n;
    let mut iterations = 0;
    while end > 0 {
        let hi = end - 1;
        let lo = window_start(h, hi, norm);
        match hi - lo {
            0 => {
                values[hi] = Complex::new(h[(hi, hi)], 0.0);
                end -= 1;
                iterations = 0;
            }
            1 => {
                let (first, second) =
                    block_eigenvalues(h[(lo, lo)], h[(lo, hi)], h[(hi, lo)], h[(hi, hi)]);
                values[lo] = first;
                values[hi] = second;
                end -= 2;
                iterations = 0;
            }
            _ => {
                if iterations == QR_ITERATIONS_PER_EIGENVALUE {
                    return Err(EngineError::Diverged(format!(
                        "eigenvalues: the QR iteration did not converge in \
                         {QR_ITERATIONS_PER_EIGENVALUE} iterations ({end} of {n} \
                         eigenvalues left)"
                    )));
                }
                iterations += 1;
                let (sum, product) = if iterations % EXCEPTIONAL_SHIFT_PERIOD == 0 {
                    exceptional_shifts(h, lo, hi, iterations / EXCEPTIONAL_SHIFT_PERIOD)
                } else {
                    // Francis shifts: the eigenvalues of the window's trailing 2 × 2 block,
                    // through their sum and product (real even for a complex pair).
                    let (a, b, c, d) = (
                        h[(hi - 1, hi - 1)],
                        h[(hi - 1, hi)],
                        h[(hi, hi - 1)],
                        h[(hi, hi)],
                    );
                    (a + d, a * d - b * c)
                };
                if !(sum.is_finite() && product.is_finite()) {
                    return Err(EngineError::Diverged(
                        "eigenvalues: the QR shifts are not finite".into(),
                    ));
                }
                francis_step(h, lo, hi, sum, product);
            }
        }
    }
    Ok(())
}

/// The first row `lo <= hi` of the active window ending at `hi`: the last `k <= hi` whose
/// subdiagonal entry is negligible, `|h[k][k-1]| <= eps (|h[k-1][k-1]| + |h[k][k]|)`
/// (Golub & Van Loan §7.5), with `norm` for the sum when both diagonal entries are zero.
/// The negligible entry is set to zero, decoupling the window from the rows above.
fn window_start(h: &mut DMatrix<f64>, hi: usize, norm: f64) -> usize {
    let mut lo = hi;
    while lo > 0 {
        let mut diagonal = h[(lo - 1, lo - 1)].abs() + h[(lo, lo)].abs();
        if diagonal == 0.0 {
            diagonal = norm;
        }
        if h[(lo, lo - 1)].abs() <= f64::EPSILON * diagonal {
            h[(lo, lo - 1)] = 0.0;
            break;
        }
        lo -= 1;
    }
    lo
}

/// Sum and product of an exceptional pair of shifts, used after every
/// [`EXCEPTIONAL_SHIFT_PERIOD`] iterations without deflation to break cycles the Francis
/// shifts can fall into. The rule follows the idea of LAPACK's `dlahqr`: from the size
/// `s` of the two subdiagonal entries at one end of the window and the diagonal entry `w`
/// there, a made-up block `[[w + 0.75 s, -0.4375 s], [s, w + 0.75 s]]`, whose eigenvalues
/// `w + 0.75 s ± i sqrt(0.4375) s` sit near the end's scale but off the current
/// iterates. Odd rounds take the top of the window, even rounds the bottom.
fn exceptional_shifts(h: &DMatrix<f64>, lo: usize, hi: usize, round: usize) -> (f64, f64) {
    let (s, w) = if round % 2 == 1 {
        (
            h[(lo + 1, lo)].abs() + h[(lo + 2, lo + 1)].abs(),
            h[(lo, lo)],
        )
    } else {
        (
            h[(hi, hi - 1)].abs() + h[(hi - 1, hi - 2)].abs(),
            h[(hi, hi)],
        )
    };
    let centre = w + 0.75 * s;
    (2.0 * centre, centre * centre + 0.4375 * s * s)
}

/// One Francis double-shift step on the window `h[lo..=hi, lo..=hi]` (at least 3 × 3),
/// with the shifts given by their `sum` and `product` (Golub & Van Loan Algorithm 7.5.1):
/// the first column of `(H - σ₁)(H - σ₂)` fixes a 3-element Householder reflector whose
/// similarity creates a bulge below the subdiagonal, chased down and off the window by
/// further 3-element reflectors and a final 2-element one.
fn francis_step(h: &mut DMatrix<f64>, lo: usize, hi: usize, sum: f64, product: f64) {
    // First column of (H - σ₁)(H - σ₂) = H² - sum H + product I: three non-zeros.
    let (h11, h12, h21, h22, h32) = (
        h[(lo, lo)],
        h[(lo, lo + 1)],
        h[(lo + 1, lo)],
        h[(lo + 1, lo + 1)],
        h[(lo + 2, lo + 1)],
    );
    let mut x = h11 * (h11 - sum) + h12 * h21 + product;
    let mut y = h21 * (h11 + h22 - sum);
    let mut z = h21 * h32;
    for top in lo..hi - 1 {
        // The reflector acts on rows and columns top, top + 1, top + 2: from the left on
        // the columns from the bulge's on, then from the right on the rows down to the
        // new bulge (one row lower).
        if let Some(reflector) = Reflector::new([x, y, z]) {
            let first_column = if top > lo { top - 1 } else { lo };
            reflector.apply_from_left(h, top, first_column, hi);
            if top > lo {
                // The reflector was built to zero these: make it exact.
                h[(top + 1, top - 1)] = 0.0;
                h[(top + 2, top - 1)] = 0.0;
            }
            reflector.apply_from_right(h, top, lo, (top + 3).min(hi));
        }
        x = h[(top + 1, top)];
        y = h[(top + 2, top)];
        z = if top + 3 <= hi {
            h[(top + 3, top)]
        } else {
            0.0
        };
    }
    // The last bulge entry, h[hi][hi - 2], goes with a 2-element reflector (z = 0 above).
    if let Some(reflector) = Reflector::new([x, y, 0.0]) {
        reflector.apply_from_left(h, hi - 1, hi - 2, hi);
        h[(hi, hi - 2)] = 0.0;
        reflector.apply_from_right(h, hi - 1, lo, hi);
    }
}

/// A Householder reflector `P = I - τ w wᵀ` of order 3 (a 2-element one when the third
/// component of its vector is zero), with `w = (1, w₁, w₂)`, mapping a given vector onto
/// a multiple of the first unit vector (Golub & Van Loan §5.1). Symmetric and
/// orthogonal, so it is its own transpose and inverse.
struct Reflector {
    tau: f64,
    w1: f64,
    w2: f64,
    /// 2 or 3: the rows or columns it acts on.
    order: usize,
}

impl Reflector {
    /// The reflector taking `u` to `∓‖u‖ e₁`, the sign opposite to `u[0]`'s so that
    /// forming `w` cancels nothing; `None` when `u` is zero (nothing to do). `u` is first
    /// divided by its 1-norm, so that squaring its components neither overflows nor
    /// underflows to a meaningless norm.
    fn new(u: [f64; 3]) -> Option<Self> {
        let size = u[0].abs() + u[1].abs() + u[2].abs();
        if size == 0.0 || !size.is_finite() {
            return None;
        }
        if u[1] == 0.0 && u[2] == 0.0 {
            // Already a multiple of e₁.
            return None;
        }
        let [a, b, c] = u.map(|v| v / size);
        let length = (a * a + b * b + c * c).sqrt();
        // v = u + sign(u₀) ‖u‖ e₁, |v₀| >= ‖u‖; then P = I - 2 v vᵀ / (vᵀ v) with
        // vᵀ v = 2 ‖u‖ |v₀|, that is τ = |v₀| / ‖u‖ (in [1, 2]) and w = v / v₀.
        let head = a + length.copysign(a);
        Some(Reflector {
            tau: head.abs() / length,
            w1: b / head,
            w2: c / head,
            order: if c == 0.0 { 2 } else { 3 },
        })
    }

    /// `h ← P h` on rows `top..top + order`, columns `first..=last`. Column-major
    /// storage: each column's affected entries are contiguous.
    fn apply_from_left(&self, h: &mut DMatrix<f64>, top: usize, first: usize, last: usize) {
        let n = h.nrows();
        let (tau, w1, w2) = (self.tau, self.w1, self.w2);
        for column in h.as_mut_slice()[first * n..(last + 1) * n].chunks_exact_mut(n) {
            if self.order == 3 {
                let v = &mut column[top..top + 3];
                let along = tau * (v[0] + w1 * v[1] + w2 * v[2]);
                v[0] -= along;
                v[1] -= along * w1;
                v[2] -= along * w2;
            } else {
                let v = &mut column[top..top + 2];
                let along = tau * (v[0] + w1 * v[1]);
                v[0] -= along;
                v[1] -= along * w1;
            }
        }
    }

    /// `h ← h P` on columns `top..top + order`, rows `first..=last`.
    fn apply_from_right(&self, h: &mut DMatrix<f64>, top: usize, first: usize, last: usize) {
        let n = h.nrows();
        let (tau, w1, w2) = (self.tau, self.w1, self.w2);
        let columns = &mut h.as_mut_slice()[top * n..(top + self.order) * n];
        let (c0, rest) = columns.split_at_mut(n);
        let rows = first..last + 1;
        if self.order == 3 {
            let (c1, c2) = rest.split_at_mut(n);
            for ((a, b), c) in c0[rows.clone()]
                .iter_mut()
                .zip(&mut c1[rows.clone()])
                .zip(&mut c2[rows])
            {
                let along = tau * (*a + w1 * *b + w2 * *c);
                *a -= along;
                *b -= along * w1;
                *c -= along * w2;
            }
        } else {
            for (a, b) in c0[rows.clone()].iter_mut().zip(&mut rest[rows]) {
                let along = tau * (*a + w1 * *b);
                *a -= along;
                *b -= along * w1;
            }
        }
    }
}

/// The eigenvalues of the real 2 × 2 block `[[a, b], [c, d]]`: `d + p ± sqrt(p² + bc)` with
/// `p = (a - d)/2`, a real pair or a complex-conjugate pair (positive imaginary part
/// first). For a real pair the root with no cancellation comes first and the other from
/// the product of the two roots relative to `d`, `p² - (p² + bc) = -bc`, so that neither
/// loses digits to cancellation.
fn block_eigenvalues(a: f64, b: f64, c: f64, d: f64) -> (Complex<f64>, Complex<f64>) {
    let p = 0.5 * (a - d);
    // p² + bc, scaled to avoid overflow and underflow in the squares.
    let size = p.abs().max(b.abs()).max(c.abs());
    if size == 0.0 {
        return (Complex::new(d, 0.0), Complex::new(d, 0.0));
    }
    let (ps, bs, cs) = (p / size, b / size, c / size);
    let discriminant = ps * ps + bs * cs;
    if discriminant >= 0.0 {
        // Real pair: z = p + sign(p) sqrt(p² + bc), |z| >= |p|; the other root is
        // d + p - sign(p) sqrt(..) = d + (p² - (p² + bc)) / z = d - bc / z.
        let z = p + (size * discriminant.sqrt()).copysign(p);
        let other = if z == 0.0 { d } else { d - (b / z) * c };
        (Complex::new(d + z, 0.0), Complex::new(other, 0.0))
    } else {
        let im = size * (-discriminant).sqrt();
        let re = d + p;
        (Complex::new(re, im), Complex::new(re, -im))
    }
}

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
    fn the_fixed_free_chain_by_its_closed_form() {
        // Masses m, springs k, fixed at one end: K = k tridiag(-1, 2, -1) with K[n-1][n-1] = k,
        // λ_r = (4 k / m) sin²((2r - 1) π / (2 (2n + 1))), r = 1..n.
        let (n, m, k) = (40, 2.0, 3.0);
        let stiffness = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 if i == n - 1 => k,
            0 => 2.0 * k,
            1 => -k,
            _ => 0.0,
        });
        let mass = DMatrix::identity(n, n) * m;
        let (values, phi) = symmetric_definite_eigen(&stiffness, &mass).unwrap();
        for (r, l) in values.iter().enumerate() {
            let angle = (2 * r + 1) as f64 * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64);
            let exact = 4.0 * k / m * angle.sin().powi(2);
            assert!(
                (l - exact).abs() < 1e-13 * exact.max(1.0),
                "{r}: {l} vs {exact}"
            );
        }
        let residual = &stiffness * &phi - &mass * &phi * DMatrix::from_diagonal(&values.into());
        assert!(residual.amax() < 1e-12);
        let orthonormal = phi.transpose() * &mass * &phi - DMatrix::identity(n, n);
        assert!(orthonormal.amax() < 1e-13);
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(matches!(
            symmetric_definite_eigen(&stiffness.view((0, 0), (2, 2)).into_owned(), &indefinite),
            Err(EngineError::InvalidInput(m)) if m.starts_with("not positive definite")
        ));
    }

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

    fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn eigenvalues_of_a_companion_matrix_are_the_roots() {
        // (x - 1)(x + 2)(x - 3)(x^2 + 2x + 5): roots 1, -2, 3, -1 ± 2i.
        let roots = [
            Complex::new(-2.0, 0.0),
            Complex::new(-1.0, -2.0),
            Complex::new(-1.0, 2.0),
            Complex::new(1.0, 0.0),
            Complex::new(3.0, 0.0),
        ];
        // Monic coefficients c[0] + c[1] x + ... + x^5 from the roots.
        let mut c = vec![Complex::new(1.0f64, 0.0)];
        for r in roots {
            let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
            for (i, ci) in c.iter().enumerate() {
                next[i + 1] += ci;
                next[i] -= ci * r;
            }
            c = next;
        }
        let n = roots.len();
        let mut a = DMatrix::zeros(n, n);
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        for i in 0..n {
            assert!(c[i].im.abs() < 1e-12);
            a[(i, n - 1)] = -c[i].re;
        }
        let got = sorted(eigenvalues(a).unwrap());
        for (g, r) in got.iter().zip(roots) {
            assert!((g - r).norm() < 1e-10, "{g} vs {r}");
        }
    }

    #[test]
    fn eigenvalues_agree_with_nalgebra_on_random_matrices() {
        // A small linear congruential generator: reproducible, no dependency.
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for n in [1, 2, 3, 4, 7, 12, 30] {
            let a = DMatrix::from_fn(n, n, |_, _| rand());
            let ours = sorted(eigenvalues(a.clone()).unwrap());
            let theirs = sorted(a.complex_eigenvalues().iter().copied().collect());
            for (o, t) in ours.iter().zip(&theirs) {
                assert!((o - t).norm() < 1e-9, "n = {n}: {o} vs {t}");
            }
            // Trace and determinant as a check independent of both routines' order.
            let trace: Complex<f64> = ours.iter().sum();
            assert!((trace.re - a.trace()).abs() < 1e-9 && trace.im.abs() < 1e-9);
            let det: Complex<f64> = ours.iter().product();
            assert!((det.re - a.determinant()).abs() < 1e-8 * (1.0 + det.norm()));
        }
    }

    #[test]
    fn eigenvalues_of_extreme_and_non_finite_matrices_end() {
        let mut a = DMatrix::<f64>::identity(3, 3);
        a[(0, 1)] = f64::NAN;
        assert!(matches!(eigenvalues(a), Err(EngineError::Diverged(_))));
        // Entries from 1e-300 to 1e300: scaled, finite answers or an error, never a hang.
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[1e300, 1.0, 0.0, 1e-300, -1e300, 1.0, 0.0, 1.0, 1e-300],
        );
        if let Ok(v) = eigenvalues(a) {
            assert!(v.iter().all(|l| l.re.is_finite() && l.im.is_finite()));
        }
        assert!(eigenvalues(DMatrix::zeros(4, 4))
            .unwrap()
            .iter()
            .all(|l| l.norm() == 0.0));
        assert!(eigenvalues(DMatrix::zeros(0, 0)).unwrap().is_empty());
    }

    /// A reproducible generator of numbers in [-1, 1) (linear congruential, no dependency).
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// A random orthogonal matrix: the Q factor of a random matrix.
    fn random_orthogonal(n: usize, rand: &mut impl FnMut() -> f64) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |_, _| rand()).qr().q()
    }

    /// Each expected eigenvalue matched to a distinct computed one within `tol`.
    fn assert_spectrum(got: &[Complex<f64>], expected: &[Complex<f64>], tol: f64) {
        assert_eq!(got.len(), expected.len());
        let mut used = vec![false; got.len()];
        for e in expected {
            let best = (0..got.len())
                .filter(|&i| !used[i])
                .min_by(|&i, &j| (got[i] - e).norm().total_cmp(&(got[j] - e).norm()))
                .unwrap();
            assert!(
                (got[best] - e).norm() <= tol,
                "expected {e}, nearest {} (error {:e}); all: {got:?}",
                got[best],
                (got[best] - e).norm()
            );
            used[best] = true;
        }
    }

    /// Backward stability: each λ is an exact eigenvalue of a nearby matrix, so the
    /// smallest singular value of A - λI (nalgebra's complex SVD) is below `tol` ‖A‖;
    /// complex eigenvalues of a real matrix come in conjugate pairs.
    fn assert_small_residuals(a: &DMatrix<f64>, values: &[Complex<f64>], tol: f64) {
        let n = a.nrows();
        let norm = a.norm();
        let ac = a.map(|v| Complex::new(v, 0.0));
        for &l in values {
            let shifted = &ac - DMatrix::from_diagonal_element(n, n, l);
            let smallest = shifted.singular_values().min();
            assert!(
                smallest < tol * norm,
                "λ = {l}: σ_min = {smallest:e}, ‖A‖ = {norm:e}"
            );
            if l.im != 0.0 {
                assert!(values.iter().any(|m| (m - l.conj()).norm() <= 1e-14 * norm));
            }
        }
    }

    #[test]
    fn eigenvalues_of_random_44_by_44_matrices_have_small_residuals() {
        // Small residuals for each eigenvalue; trace identities check that none is
        // missing or repeated: Σλ = tr A, Σλ² = tr A².
        let mut rand = uniform(2024);
        for scale in [1.0, 1e-3, 1e4] {
            let n = 44;
            let a = DMatrix::from_fn(n, n, |_, _| scale * rand());
            let norm = a.norm();
            let values = eigenvalues(a.clone()).unwrap();
            assert_eq!(values.len(), n);
            assert_small_residuals(&a, &values, 1e-10);
            let sum: Complex<f64> = values.iter().sum();
            let sum_sq: Complex<f64> = values.iter().map(|l| l * l).sum();
            assert!((sum.re - a.trace()).abs() < 1e-11 * norm && sum.im.abs() < 1e-11 * norm);
            let tr_a2 = (&a * &a).trace();
            assert!((sum_sq.re - tr_a2).abs() < 1e-11 * norm * norm);
            assert!(sum_sq.im.abs() < 1e-11 * norm * norm);
        }
    }

    #[test]
    fn eigenvalues_of_a_conjugated_rotation_scaling_matrix_are_its_pairs() {
        // Block diagonal: r (cos θ, -sin θ; sin θ, cos θ) has eigenvalues r e^{±iθ}; plus
        // real diagonal entries. Q D Qᵀ with Q orthogonal is normal: eigenvalues perfectly
        // conditioned, so accurate to a few eps ‖A‖.
        let pairs = [(1.0, 0.3), (2.5, 2.0), (0.5, 1.2), (1.0, 0.31), (3.0, 3.1)];
        let reals = [-1.5, 0.0, 0.7, 4.0];
        let n = 2 * pairs.len() + reals.len();
        let mut d = DMatrix::zeros(n, n);
        let mut expected = Vec::new();
        for (k, &(r, theta)) in pairs.iter().enumerate() {
            let (s, c) = f64::sin_cos(theta);
            let i = 2 * k;
            d[(i, i)] = r * c;
            d[(i, i + 1)] = -r * s;
            d[(i + 1, i)] = r * s;
            d[(i + 1, i + 1)] = r * c;
            expected.push(Complex::from_polar(r, theta));
            expected.push(Complex::from_polar(r, -theta));
        }
        for (k, &v) in reals.iter().enumerate() {
            let i = 2 * pairs.len() + k;
            d[(i, i)] = v;
            expected.push(Complex::new(v, 0.0));
        }
        let mut rand = uniform(7);
        let q = random_orthogonal(n, &mut rand);
        let a = &q * d * q.transpose();
        assert_spectrum(&eigenvalues(a).unwrap(), &expected, 1e-13 * 4.0 * n as f64);
    }

    #[test]
    fn eigenvalues_of_a_defective_matrix_are_accurate_to_root_eps() {
        // A 2 × 2 Jordan block at λ = 2 (perturbations of size ε move its eigenvalues by
        // about sqrt(ε)) next to well separated simple eigenvalues, conjugated by a
        // random orthogonal matrix. The mean of the split pair is well conditioned.
        let n = 6;
        let mut j = DMatrix::zeros(n, n);
        let diagonal = [2.0, 2.0, -1.0, 0.5, 5.0, -3.0];
        for (i, &v) in diagonal.iter().enumerate() {
            j[(i, i)] = v;
        }
        j[(0, 1)] = 1.0;
        let mut rand = uniform(99);
        let q = random_orthogonal(n, &mut rand);
        let a = &q * j * q.transpose();
        let values = eigenvalues(a).unwrap();
        let expected: Vec<_> = diagonal.iter().map(|&v| Complex::new(v, 0.0)).collect();
        assert_spectrum(&values, &expected, 1e-6);
        let near_two: Vec<_> = values.iter().filter(|l| (*l - 2.0).norm() < 1e-3).collect();
        assert_eq!(near_two.len(), 2);
        let mean = (near_two[0] + near_two[1]) / 2.0;
        assert!((mean - 2.0).norm() < 1e-12, "mean of the pair {mean}");
        for l in values.iter().filter(|l| (*l - 2.0).norm() >= 1e-3) {
            let nearest = diagonal[2..]
                .iter()
                .map(|&v| (l - v).norm())
                .fold(f64::MAX, f64::min);
            assert!(nearest < 1e-12, "simple eigenvalue {l}");
        }
    }

    #[test]
    fn eigenvalues_of_already_deflated_and_triangular_matrices_are_exact_blocks() {
        // Upper Hessenberg with zero subdiagonal entries between 2 × 2 blocks and a
        // 1 × 1 block: the eigenvalues are the blocks' (closed forms), whatever the
        // coupling above the diagonal.
        // (1, -2; 2, 1): 1 ± 2i. (4, 1; 2, 3): trace 7, det 10, so 5 and 2. (0, 1; -1, 0): ±i.
        let n = 7;
        let mut rand = uniform(3);
        let mut a = DMatrix::from_fn(n, n, |i, j| if j > i + 1 { rand() } else { 0.0 });
        for (k, block) in [
            [1.0, -2.0, 2.0, 1.0],
            [4.0, 1.0, 2.0, 3.0],
            [0.0, 1.0, -1.0, 0.0],
        ]
        .iter()
        .enumerate()
        {
            let i = 2 * k;
            a[(i, i)] = block[0];
            a[(i, i + 1)] = block[1];
            a[(i + 1, i)] = block[2];
            a[(i + 1, i + 1)] = block[3];
        }
        a[(6, 6)] = -0.25;
        a[(5, 6)] = 3.0;
        let expected = [
            Complex::new(1.0, 2.0),
            Complex::new(1.0, -2.0),
            Complex::new(5.0, 0.0),
            Complex::new(2.0, 0.0),
            Complex::new(0.0, 1.0),
            Complex::new(0.0, -1.0),
            Complex::new(-0.25, 0.0),
        ];
        assert_spectrum(&eigenvalues(a).unwrap(), &expected, 1e-14);
        // Triangular matrices: the diagonal. Upper triangular is already Hessenberg and
        // deflated; lower triangular goes through the reduction and the iteration.
        let n = 10;
        let diagonal: Vec<f64> = (0..n).map(|i| i as f64 - 3.5).collect();
        let expected: Vec<_> = diagonal.iter().map(|&v| Complex::new(v, 0.0)).collect();
        let upper = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                diagonal[i]
            } else if j > i {
                rand()
            } else {
                0.0
            }
        });
        assert_spectrum(&eigenvalues(upper.clone()).unwrap(), &expected, 1e-14);
        assert_spectrum(&eigenvalues(upper.transpose()).unwrap(), &expected, 1e-11);
    }

    #[test]
    fn eigenvalues_of_small_matrices_have_their_closed_forms() {
        let c = |re, im| Complex::new(re, im);
        // n = 1.
        assert_eq!(
            eigenvalues(DMatrix::from_element(1, 1, -3.5)).unwrap(),
            vec![c(-3.5, 0.0)]
        );
        // n = 2: λ² - 5λ - 2 = 0, λ = (5 ± sqrt 33)/2; a rotation, ±i; a real pair
        // with a tiny root (λ² - (1 + 1e-12)λ + 1e-12: roots 1 and 1e-12, the small one
        // lost to cancellation by the textbook formula); a Jordan block.
        let two = |v: [f64; 4]| DMatrix::from_row_slice(2, 2, &v);
        let s33 = 33f64.sqrt();
        let cases: [(DMatrix<f64>, [Complex<f64>; 2], f64); 4] = [
            (
                two([1.0, 2.0, 3.0, 4.0]),
                [c((5.0 + s33) / 2.0, 0.0), c((5.0 - s33) / 2.0, 0.0)],
                1e-15,
            ),
            (
                two([0.0, -1.0, 1.0, 0.0]),
                [c(0.0, 1.0), c(0.0, -1.0)],
                1e-16,
            ),
            (
                two([1.0, 1.0, 0.0, 1e-12]),
                [c(1.0, 0.0), c(1e-12, 0.0)],
                1e-27,
            ),
            (two([1.0, 1.0, 0.0, 1.0]), [c(1.0, 0.0), c(1.0, 0.0)], 1e-15),
        ];
        for (a, expected, tol) in cases {
            assert_spectrum(&eigenvalues(a).unwrap(), &expected, tol);
        }
        // A small root of a non-triangular 2 × 2: (1, 1; 1e-12, 2e-12) has det 1e-12 and
        // trace 1 + 2e-12, so roots ≈ 1 + 1e-12 and ≈ 1e-12 (to 1e-24).
        let v = eigenvalues(two([1.0, 1.0, 1e-12, 2e-12])).unwrap();
        let small = v.iter().map(|l| l.re).fold(f64::MAX, f64::min);
        assert!((small - 1e-12).abs() < 1e-20, "{small:e}");
        // n = 3: a symmetric block diag(2, (3, 4; 4, 9)) has 2, 1, 11; the companion
        // matrix of (x - 1)(x - 2)(x - 3) = x³ - 6x² + 11x - 6; a rotation about an axis
        // by θ: 1, e^{±iθ}.
        let three = |v: [f64; 9]| DMatrix::from_row_slice(3, 3, &v);
        let (s, co) = f64::sin_cos(0.4);
        let cases: [(DMatrix<f64>, [Complex<f64>; 3]); 3] = [
            (
                three([2.0, 0.0, 0.0, 0.0, 3.0, 4.0, 0.0, 4.0, 9.0]),
                [c(2.0, 0.0), c(1.0, 0.0), c(11.0, 0.0)],
            ),
            (
                three([0.0, 0.0, 6.0, 1.0, 0.0, -11.0, 0.0, 1.0, 6.0]),
                [c(1.0, 0.0), c(2.0, 0.0), c(3.0, 0.0)],
            ),
            (
                three([co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0]),
                [c(1.0, 0.0), c(co, s), c(co, -s)],
            ),
        ];
        for (a, expected) in cases {
            assert_spectrum(&eigenvalues(a).unwrap(), &expected, 1e-12);
        }
    }

    #[test]
    fn eigenvalues_of_cyclic_permutations_need_and_get_exceptional_shifts() {
        // The cyclic shift e_i -> e_{i+1 mod n} is Hessenberg and orthogonal, and the
        // Francis shifts (both zero) make the QR step map it to itself: only the
        // exceptional shifts move it. Eigenvalues: the n-th roots of unity.
        for n in [3, 4, 5, 8, 13] {
            let mut a = DMatrix::zeros(n, n);
            for i in 0..n {
                a[((i + 1) % n, i)] = 1.0;
            }
            let expected: Vec<_> = (0..n)
                .map(|k| Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * k as f64 / n as f64))
                .collect();
            assert_spectrum(&eigenvalues(a).unwrap(), &expected, 1e-12);
        }
    }

    #[test]
    fn eigenvalues_of_badly_scaled_hill_like_matrices_end_within_the_bound() {
        // D B D⁻¹ with D spanning 10^-4.5..10^4.5: entries from about 1e-9 to 1e9, the same
        // spectrum as B. The iteration must end within its bound with a backward-stable
        // answer (balancing, which would undo D, is not part of `eigenvalues`).
        let n = 44;
        let mut rand = uniform(11);
        let b = DMatrix::from_fn(n, n, |_, _| rand());
        let exponent = |i: usize| -4.5 + 9.0 * i as f64 / (n - 1) as f64;
        let a = DMatrix::from_fn(n, n, |i, j| {
            b[(i, j)] * 10f64.powf(exponent(i)) / 10f64.powf(exponent(j))
        });
        let values = eigenvalues(a.clone()).unwrap();
        assert!(values.iter().all(|l| l.re.is_finite() && l.im.is_finite()));
        let sum: Complex<f64> = values.iter().sum();
        assert!((sum.re - b.trace()).abs() < 1e-6 && sum.im.abs() < 1e-6);
        // Individual eigenvalues of such a matrix are ill-conditioned (the scaling makes
        // left and right eigenvectors nearly orthogonal), so they are checked by their
        // backward error: A - λI singular to within a few eps ‖A‖.
        assert_small_residuals(&a, &values, 1e-10);
        // A Hill-like structure: a block with diagonal frequencies k Ω (k = -5..5, large
        // and growing), tiny couplings between harmonics and entries 1e-9..1e9.
        let harmonics = 11;
        let n = 4 * harmonics;
        let mut hill = DMatrix::zeros(n, n);
        for k in 0..harmonics {
            let omega = 1e4 * (k as f64 - 5.0);
            let i = 4 * k;
            // d/dt (x, v) with stiffness 1e8, damping 1e-3, rotated by ±kΩ.
            hill[(i, i + 1)] = 1.0;
            hill[(i + 1, i)] = -1e8;
            hill[(i + 1, i + 1)] = -1e-3;
            hill[(i + 2, i + 3)] = 1.0;
            hill[(i + 3, i + 2)] = -1e8;
            hill[(i + 3, i + 3)] = -1e-3;
            hill[(i, i + 2)] = omega;
            hill[(i + 2, i)] = -omega;
            hill[(i + 1, i + 3)] = omega;
            hill[(i + 3, i + 1)] = -omega;
        }
        for i in 0..n {
            for j in 0..n {
                if hill[(i, j)] == 0.0 {
                    hill[(i, j)] = 1e-9 * rand();
                }
            }
        }
        let values = eigenvalues(hill.clone()).unwrap();
        assert!(values.iter().all(|l| l.re.is_finite() && l.im.is_finite()));
        assert_small_residuals(&hill, &values, 1e-10);
        let sum: Complex<f64> = values.iter().sum();
        assert!((sum.re - hill.trace()).abs() < 1e-3 && sum.im.abs() < 1e-3);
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

//! Condensed harmonic balance: the linear DOFs of a [`SparseSystem`] are eliminated
//! exactly, harmonic by harmonic, so the Newton unknowns are the harmonics of the `m`
//! DOFs that carry a nonlinear element only.
//!
//! Harmonic `k` of the linear part is the dynamic stiffness
//! `D_k(Ω) = K − (kΩ)² M + i kΩ C` acting on the complex amplitude `a_k − i b_k` (the
//! layout of [`crate::hb`]); `H_k = D_k⁻¹` is the receptance. With `n` the nonlinear DOFs,
//! `S_k = (H_k)_nn⁻¹` (the Schur complement of the linear DOFs in `D_k`) and
//! `L = (H_1 f)_n` the linear response there, the residual is
//!
//! `R_k(X_n, Ω) = S_k (X_{n,k} − L δ_{k1}) + F_nl,k(X_n)`,
//!
//! exactly the full balance's rows at the nonlinear DOFs once every linear DOF satisfies
//! its own rows, in force units like the full residual. The Ω-derivative is analytic:
//! `∂H_nn/∂Ω = −(H D' H)_nn` with `D'_k = −2k²Ω M + i k C`, so `∂S/∂Ω = −S ∂H_nn S`, and
//! `∂L/∂Ω = −(H D' H f)_n`. Each Ω needs one sparse complex LU of `D_k` per harmonic
//! (`faer`, its symbolic analysis done once for the union pattern of `M`, `C`, `K`), `m`
//! solves for the columns of `H` (and `m` transposed ones when a matrix is not
//! symmetric) and one for the forcing; they are cached for the last Ω, so the residuals
//! of a Newton solve at fixed Ω cost only the AFT. The response of any other DOF is
//! recovered from `X_n` by one solve per harmonic ([`CondensedBalance::recover`]).

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut};
use nalgebra::DMatrix;
use num_complex::Complex;

use crate::bifurcation::{detect_and_locate_with, Bifurcation, BifurcationKind};
use crate::branching::{crossing_branches, is_own};
use crate::continuation::{
    trace_branch, Balance, Branch, BranchPoint, ContinuationOptions, Corrector,
};
use crate::frf::{refine_peaks, FrfOptions, Peak};
use crate::hb::{cos_slot, max_abs, sin_slot, HarmonicBalance, HbOptions};
use crate::sparse::{SparseMatrix, SparseSystem};
use crate::stability::reduced::{CraigBampton, ReducedOptions, ReducedStability, CHECK_EVERY};
use crate::stability::{Floquet, StabilityMethod as FloquetMethod};
use crate::EngineError;

type C64 = Complex<f64>;

/// The receptance data of one harmonic at the cached Ω.
struct Harmonic {
    /// `S_k = (H_k)_nn⁻¹`.
    s: DMatrix<C64>,
    /// `∂S_k/∂Ω`.
    ds: DMatrix<C64>,
    lu: Lu<usize, C64>,
    /// `D_k`'s values on the union pattern.
    values: Vec<C64>,
}

/// Everything that depends on Ω alone.
struct Receptance {
    omega: f64,
    harmonics: Vec<Harmonic>,
    /// Linear response `L` at the nonlinear DOFs (harmonic 1) and `∂L/∂Ω`.
    l: Vec<C64>,
    dl: Vec<C64>,
}

/// The condensed harmonic-balance residual of a [`SparseSystem`] (see the module doc),
/// with its analytic Jacobian. Unknowns: harmonic-major like [`HarmonicBalance`], over the
/// nonlinear DOFs only: slot `c` of nonlinear DOF `a` (the `a`-th of
/// [`SparseSystem::nonlinear_dofs`]) at `c m + a`.
pub struct CondensedBalance<'a> {
    system: &'a SparseSystem,
    aft: HarmonicBalance<'a>,
    h: usize,
    m: usize,
    pattern: SymbolicSparseColMat<usize>,
    lu_symbolic: SymbolicLu<usize>,
    /// `K`, `M`, `C` on the union pattern.
    kv: Vec<f64>,
    mv: Vec<f64>,
    cv: Vec<f64>,
    symmetric: bool,
    cache: Option<Receptance>,
    values: Vec<C64>,
}

/// Positions of `a`'s entries in the union `pattern` (same dimension, sorted columns).
fn scatter(a: &SparseMatrix, pattern: &SparseMatrix) -> Vec<f64> {
    let mut v = vec![0.0; pattern.nnz()];
    let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
    for (i, j, x) in a.triplets() {
        let col = &ri[cp[j]..cp[j + 1]];
        let p = col.binary_search(&i).expect("the union holds every entry");
        v[cp[j] + p] += x;
    }
    v
}

impl<'a> CondensedBalance<'a> {
    /// Prepares the condensed balance of `system` (at least one nonlinear element) with
    /// `options.harmonics` harmonics; the AFT uses as many samples as the full balance.
    pub fn new(system: &'a SparseSystem, options: HbOptions) -> Result<Self, EngineError> {
        let m = system.nonlinear_dofs().len();
        if m == 0 {
            return Err(EngineError::InvalidInput(
                "the condensed balance needs at least one nonlinear element (the system is linear)"
                    .into(),
            ));
        }
        let aft = HarmonicBalance::new(system.nonlinear_part(), options)?;
        let n = system.dofs();
        let entries: Vec<(usize, usize, f64)> =
            [system.mass(), system.damping(), system.stiffness()]
                .iter()
                .flat_map(|a| a.triplets().map(|(i, j, _)| (i, j, 0.0)))
                .chain((0..n).map(|i| (i, i, 0.0)))
                .collect();
        let union = SparseMatrix::from_triplets(n, &entries)?;
        let pattern = SymbolicSparseColMat::<usize>::new_checked(
            n,
            n,
            union.col_ptr().to_vec(),
            None,
            union.row_idx().to_vec(),
        );
        let lu_symbolic = SymbolicLu::try_new(pattern.as_ref())
            .map_err(|e| EngineError::InvalidInput(format!("sparse LU analysis failed: {e:?}")))?;
        let symmetric = system.mass().is_symmetric()
            && system.damping().is_symmetric()
            && system.stiffness().is_symmetric();
        Ok(Self {
            system,
            aft,
            h: options.harmonics,
            m,
            kv: scatter(system.stiffness(), &union),
            mv: scatter(system.mass(), &union),
            cv: scatter(system.damping(), &union),
            values: vec![C64::new(0.0, 0.0); union.nnz()],
            pattern,
            lu_symbolic,
            symmetric,
            cache: None,
        })
    }

    pub fn system(&self) -> &SparseSystem {
        self.system
    }
    /// Highest harmonic `H`.
    pub fn harmonics(&self) -> usize {
        self.h
    }
    /// Number of nonlinear DOFs `m`.
    pub fn nonlinear_dofs(&self) -> usize {
        self.m
    }

    /// `y = A x` for a matrix with values `vals` on the union pattern.
    fn pattern_mul(&self, vals: &[C64], x: &[C64], y: &mut [C64]) {
        let (cp, ri) = (self.pattern.col_ptr(), self.pattern.row_idx());
        y.fill(C64::new(0.0, 0.0));
        for j in 0..self.system.dofs() {
            let xj = x[j];
            if xj == C64::new(0.0, 0.0) {
                continue;
            }
            for p in cp[j]..cp[j + 1] {
                y[ri[p]] += vals[p] * xj;
            }
        }
    }

    /// Solves `D x = b` in place for the `cols` columns of `b` (column-major, `N` rows)
    /// with `D`'s values `vals` and LU `lu`, plus one step of iterative refinement
    /// (`x += D⁻¹ (b − D x)`): the forward error of the plain solve grows with the
    /// condition number of `D` (about `N²` for a rod), which would otherwise put noise of
    /// the order of the Newton tolerance into `S` and `L` at `N` ~ 1000.
    fn solve_refined(
        &self,
        lu: &Lu<usize, C64>,
        vals: &[C64],
        b: &mut [C64],
        cols: usize,
        transpose: bool,
    ) {
        let n = self.system.dofs();
        let rhs = b.to_vec();
        let solve = |v: &mut [C64]| {
            let mat = MatMut::from_column_major_slice_mut(v, n, cols);
            if transpose {
                lu.solve_transpose_in_place_with_conj(Conj::No, mat);
            } else {
                lu.solve_in_place_with_conj(Conj::No, mat);
            }
        };
        solve(b);
        let mut r = vec![C64::new(0.0, 0.0); n * cols];
        let (cp, ri) = (self.pattern.col_ptr(), self.pattern.row_idx());
        for c in 0..cols {
            let (x, res) = (&b[c * n..(c + 1) * n], &mut r[c * n..(c + 1) * n]);
            res.copy_from_slice(&rhs[c * n..(c + 1) * n]);
            for j in 0..n {
                for p in cp[j]..cp[j + 1] {
                    if transpose {
                        res[j] -= vals[p] * x[ri[p]];
                    } else {
                        res[ri[p]] -= vals[p] * x[j];
                    }
                }
            }
        }
        solve(&mut r);
        for (x, d) in b.iter_mut().zip(&r) {
            *x += d;
        }
    }

    /// Factors `D_k(Ω)` for every harmonic and computes `S_k`, `∂S_k/∂Ω`, `L`, `∂L/∂Ω`
    /// (skipped when Ω is the cached one).
    fn prepare(&mut self, omega: f64) -> Result<(), EngineError> {
        if self.cache.as_ref().is_some_and(|c| c.omega == omega) {
            return Ok(());
        }
        self.cache = None;
        let n = self.system.dofs();
        let m = self.m;
        let nl = self.system.nonlinear_dofs().to_vec();
        let zero = C64::new(0.0, 0.0);
        let mut harmonics = Vec::with_capacity(self.h + 1);
        let (mut l, mut dl) = (vec![zero; m], vec![zero; m]);
        let singular = |k: usize| {
            EngineError::Singular(format!(
                "the dynamic stiffness K - (k Omega)^2 M + i k Omega C is singular at Omega = \
                 {omega:e}, harmonic k = {k} (an undamped resonance, or a free structure at k = 0)"
            ))
        };
        let mut dvals = vec![zero; self.values.len()];
        for k in 0..=self.h {
            let kf = k as f64;
            let w = kf * omega;
            for p in 0..self.values.len() {
                self.values[p] = C64::new(self.kv[p] - w * w * self.mv[p], w * self.cv[p]);
                dvals[p] = C64::new(-2.0 * kf * w * self.mv[p], kf * self.cv[p]);
            }
            let lu = Lu::try_new_with_symbolic(
                self.lu_symbolic.clone(),
                SparseColMatRef::new(self.pattern.as_ref(), &self.values),
            )
            .map_err(|_| singular(k))?;
            // U = H E_n, and the forced response u_f = H f for k = 1, in one solve.
            let cols = m + usize::from(k == 1);
            let mut u = vec![zero; n * cols];
            for (a, &d) in nl.iter().enumerate() {
                u[a * n + d] = C64::new(1.0, 0.0);
            }
            if k == 1 {
                for (i, f) in self.system.forcing().iter().enumerate() {
                    u[m * n + i] = C64::new(*f, 0.0);
                }
            }
            lu.solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(&mut u, n, cols),
            );
            if u.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
                return Err(singular(k));
            }
            // V = H^T E_n (rows of H): U itself when D_k is (complex) symmetric.
            let v = if self.symmetric {
                u[..n * m].to_vec()
            } else {
                let mut v = vec![zero; n * m];
                for (a, &d) in nl.iter().enumerate() {
                    v[a * n + d] = C64::new(1.0, 0.0);
                }
                self.solve_refined(&lu, &self.values, &mut v, m, true);
                v
            };
            let hnn = DMatrix::from_fn(m, m, |a, b| u[b * n + nl[a]]);
            let s = hnn.try_inverse().ok_or_else(|| {
                EngineError::Singular(format!(
                    "the receptance at the nonlinear DOFs is singular at Omega = {omega:e}, \
                     harmonic k = {k}"
                ))
            })?;
            if s.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
                return Err(singular(k));
            }
            let mut wcol = vec![zero; n];
            let vt_times =
                |vec: &[C64], a: usize| -> C64 { (0..n).map(|i| v[a * n + i] * vec[i]).sum() };
            // ∂H_nn/∂Ω = −Vᵀ D' U.
            let mut dh = DMatrix::from_element(m, m, zero);
            if k > 0 {
                for b in 0..m {
                    self.pattern_mul(&dvals, &u[b * n..(b + 1) * n], &mut wcol);
                    for a in 0..m {
                        dh[(a, b)] = -vt_times(&wcol, a);
                    }
                }
            }
            let ds = -(&s * dh * &s);
            if k == 1 {
                let uf = &u[m * n..(m + 1) * n];
                self.pattern_mul(&dvals, uf, &mut wcol);
                for a in 0..m {
                    l[a] = uf[nl[a]];
                    dl[a] = -vt_times(&wcol, a);
                }
            }
            harmonics.push(Harmonic {
                s,
                ds,
                lu,
                values: self.values.clone(),
            });
        }
        self.cache = Some(Receptance {
            omega,
            harmonics,
            l,
            dl,
        });
        Ok(())
    }

    /// Adds the linear part `S_k (X_k − L δ_k1)` into `r` and, when given, its
    /// derivatives into `jx` (overwritten) and `jo` (overwritten).
    fn linear_part(&self, x: &[f64], r: &mut [f64], mut jac: Option<(&mut [f64], &mut [f64])>) {
        let m = self.m;
        let len = Balance::len(self);
        let rec = self.cache.as_ref().expect("prepared");
        if let Some((jx, jo)) = jac.as_mut() {
            jx.fill(0.0);
            jo.fill(0.0);
        }
        let s0 = &rec.harmonics[0].s;
        for a in 0..m {
            for b in 0..m {
                r[a] += s0[(a, b)].re * x[b];
            }
            if let Some((jx, _)) = jac.as_mut() {
                for b in 0..m {
                    jx[a * len + b] = s0[(a, b)].re;
                }
            }
        }
        let mut y = vec![C64::new(0.0, 0.0); m];
        for k in 1..=self.h {
            let hk = &rec.harmonics[k];
            let (ca, sb) = (cos_slot(k) * m, sin_slot(k) * m);
            for b in 0..m {
                y[b] = C64::new(x[ca + b], -x[sb + b]);
                if k == 1 {
                    y[b] -= rec.l[b];
                }
            }
            for a in 0..m {
                let mut z = C64::new(0.0, 0.0);
                for b in 0..m {
                    z += hk.s[(a, b)] * y[b];
                }
                r[ca + a] += z.re;
                r[sb + a] -= z.im;
                if let Some((jx, jo)) = jac.as_mut() {
                    let mut dz = C64::new(0.0, 0.0);
                    for b in 0..m {
                        let sab = hk.s[(a, b)];
                        dz += hk.ds[(a, b)] * y[b];
                        if k == 1 {
                            dz -= sab * rec.dl[b];
                        }
                        jx[(ca + a) * len + ca + b] = sab.re;
                        jx[(ca + a) * len + sb + b] = sab.im;
                        jx[(sb + a) * len + sb + b] = sab.re;
                        jx[(sb + a) * len + ca + b] = -sab.im;
                    }
                    jo[ca + a] += dz.re;
                    jo[sb + a] -= dz.im;
                }
            }
        }
    }

    /// The harmonic coefficients of the DOFs `dofs` (any of the system's, in the order
    /// given; harmonic-major over `dofs.len()` DOFs) at `(X_n, Ω)`: every linear DOF
    /// solved from its own rows, `X_k = H_k (f δ_k1 + E_n S_k (X_{n,k} − L δ_k1))`
    /// (at a solution `S_k (X_{n,k} − L δ_k1) = −F_nl,k`); the nonlinear DOFs keep `X_n`.
    pub fn recover(
        &mut self,
        x: &[f64],
        omega: f64,
        dofs: &[usize],
    ) -> Result<Vec<f64>, EngineError> {
        let n = self.system.dofs();
        if let Some(&d) = dofs.iter().find(|&&d| d >= n) {
            return Err(EngineError::InvalidInput(format!(
                "output DOF {d} is out of range (the system has {n} DOFs, counted from 0)"
            )));
        }
        self.prepare(omega)?;
        let m = self.m;
        let nd = dofs.len();
        let mut out = vec![0.0; nd * (2 * self.h + 1)];
        let nl = self.system.nonlinear_dofs();
        let rec = self.cache.as_ref().expect("prepared");
        let zero = C64::new(0.0, 0.0);
        let mut rhs = vec![zero; n];
        let mut y = vec![zero; m];
        for k in 0..=self.h {
            rhs.fill(zero);
            if k == 1 {
                for (i, f) in self.system.forcing().iter().enumerate() {
                    rhs[i] = C64::new(*f, 0.0);
                }
            }
            for (b, yb) in y.iter_mut().enumerate() {
                *yb = if k == 0 {
                    C64::new(x[b], 0.0)
                } else {
                    C64::new(x[cos_slot(k) * m + b], -x[sin_slot(k) * m + b])
                };
                if k == 1 {
                    *yb -= rec.l[b];
                }
            }
            let s = &rec.harmonics[k].s;
            for a in 0..m {
                rhs[nl[a]] += (0..m).map(|b| s[(a, b)] * y[b]).sum::<C64>();
            }
            let hk = &rec.harmonics[k];
            self.solve_refined(&hk.lu, &hk.values, &mut rhs, 1, false);
            for (t, &d) in dofs.iter().enumerate() {
                if k == 0 {
                    out[t] = rhs[d].re;
                } else {
                    out[cos_slot(k) * nd + t] = rhs[d].re;
                    out[sin_slot(k) * nd + t] = -rhs[d].im;
                }
            }
        }
        // The nonlinear DOFs exactly as given (the solve reproduces them to rounding).
        for (t, &d) in dofs.iter().enumerate() {
            if let Ok(a) = nl.binary_search(&d) {
                for c in 0..2 * self.h + 1 {
                    out[c * nd + t] = x[c * m + a];
                }
            }
        }
        Ok(out)
    }
}

impl crate::stability::reduced::ExactBoundary for CondensedBalance<'_> {
    fn harmonics(&self) -> usize {
        self.harmonics()
    }

    fn boundary_dofs(&self) -> usize {
        self.nonlinear_dofs()
    }

    fn boundary_stiffness(&mut self, omega: f64) -> Result<Vec<DMatrix<C64>>, EngineError> {
        CondensedBalance::boundary_stiffness(self, omega)
    }
}

impl CondensedBalance<'_> {
    /// The boundary dynamic stiffness `S_k(Ω) = (H_k)_nn⁻¹`, `k = 0..H` (complex `m × m`;
    /// the linear part of the condensed residual, module doc).
    pub fn boundary_stiffness(&mut self, omega: f64) -> Result<Vec<DMatrix<C64>>, EngineError> {
        self.prepare(omega)?;
        let rec = self.cache.as_ref().expect("prepared");
        Ok(rec.harmonics.iter().map(|h| h.s.clone()).collect())
    }

    /// An estimate of the condition number of the linear part: `‖K‖∞ / min M_ii` over the
    /// smallest eigenvalue of `K q = λ M q` (30 steps of inverse iteration with the
    /// factor of `D_0 = K`). The condensed solution is determined by the rounded matrices
    /// only to a relative `ε κ` (so is the full one, whose residual does not show it), so
    /// [`frequency_response`] never asks for a Newton tolerance below `10 ε κ`.
    pub fn condition_estimate(&mut self) -> Result<f64, EngineError> {
        let n = self.system.dofs();
        let omega = self.cache.as_ref().map_or(1.0, |c| c.omega);
        self.prepare(omega)?;
        let rec = self.cache.as_ref().expect("prepared");
        let (m, k) = (self.system.mass(), self.system.stiffness());
        let mut x = vec![C64::new(1.0, 0.0); n];
        let mut mx = vec![0.0; n];
        let mut kx = vec![0.0; n];
        let mut lambda = f64::INFINITY;
        let h0 = &rec.harmonics[0];
        for _ in 0..30 {
            let re: Vec<f64> = x.iter().map(|v| v.re).collect();
            m.mul_vec(&re, &mut mx);
            let mut y: Vec<C64> = mx.iter().map(|&v| C64::new(v, 0.0)).collect();
            self.solve_refined(&h0.lu, &h0.values, &mut y, 1, false);
            let norm = y.iter().map(|v| v.re * v.re).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                break;
            }
            x = y.iter().map(|v| C64::new(v.re / norm, 0.0)).collect();
            let re: Vec<f64> = x.iter().map(|v| v.re).collect();
            k.mul_vec(&re, &mut kx);
            m.mul_vec(&re, &mut mx);
            let (a, b): (f64, f64) = re
                .iter()
                .zip(kx.iter().zip(&mx))
                .fold((0.0, 0.0), |(a, b), (r, (kv, mv))| (a + r * kv, b + r * mv));
            lambda = a / b;
        }
        let row_sum = |a: &SparseMatrix| {
            let mut s = vec![0.0f64; n];
            for (i, _, v) in a.triplets() {
                s[i] += v.abs();
            }
            s.into_iter().fold(0.0f64, f64::max)
        };
        let min_mass = (0..n)
            .map(|i| m.get(i, i).abs())
            .fold(f64::INFINITY, f64::min);
        Ok(row_sum(k) / min_mass.max(f64::MIN_POSITIVE) / lambda.abs().max(f64::MIN_POSITIVE))
    }
}

impl Balance for CondensedBalance<'_> {
    fn len(&self) -> usize {
        self.m * (2 * self.h + 1)
    }
    fn residual_scale(&self) -> f64 {
        crate::continuation::forcing_scale(self.system.forcing())
    }
    /// A singular dynamic stiffness at Ω gives a residual of NaN (Newton then fails).
    fn residual(&mut self, x: &[f64], omega: f64, r: &mut [f64]) {
        r.fill(0.0);
        if self.prepare(omega).is_err() {
            r.fill(f64::NAN);
            return;
        }
        self.linear_part(x, r, None);
        self.aft.add_nonlinear(x, omega, r);
    }
    fn residual_jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jx: &mut [f64],
        jo: &mut [f64],
    ) {
        r.fill(0.0);
        if self.prepare(omega).is_err() {
            r.fill(f64::NAN);
            jx.fill(f64::NAN);
            jo.fill(f64::NAN);
            return;
        }
        self.linear_part(x, r, Some((&mut *jx, &mut *jo)));
        self.aft.add_nonlinear_jacobian(x, omega, r, jx, jo);
    }
    fn set_nonlinear_scale(&mut self, scale: f64) {
        self.aft.set_nonlinear_scale(scale);
    }
    fn linear_solution(&mut self, omega: f64) -> Result<Vec<f64>, EngineError> {
        self.prepare(omega)?;
        let m = self.m;
        let mut x = vec![0.0; Balance::len(self)];
        let rec = self.cache.as_ref().expect("prepared");
        for a in 0..m {
            x[cos_slot(1) * m + a] = rec.l[a].re;
            x[sin_slot(1) * m + a] = -rec.l[a].im;
        }
        Ok(x)
    }
}

/// How the stability of a condensed response was computed.
#[derive(Debug, Clone, PartialEq)]
pub enum StabilityModel {
    /// A Craig-Bampton model ([`crate::stability::reduced`]).
    Reduced {
        /// Hill's method (the default) or the monodromy matrix on the model.
        floquet: FloquetMethod,
        /// Fixed-interface modes kept, and the cut-off frequency.
        modes: usize,
        cutoff: f64,
        /// The check model of the error estimate.
        check_modes: usize,
        check_cutoff: f64,
    },
    /// Hill's method or the monodromy matrix on the full system ([`full_stability`]).
    Full { floquet: FloquetMethod },
}

/// Stability of a condensed response.
#[derive(Debug, Clone)]
pub struct Stability {
    pub method: StabilityModel,
    /// Floquet data per branch point.
    pub floquet: Vec<Floquet>,
    /// Located bifurcations. Their `x` holds the nonlinear DOFs' coefficients (the full
    /// coefficients, all `N` DOFs, for [`StabilityModel::Full`]).
    pub bifurcations: Vec<Bifurcation>,
    /// Error estimate of the reduction: the largest difference of the largest real part
    /// of the exponents between the model and the check model, divided by Ω, over every
    /// [`CHECK_EVERY`]-th point and the points around each change of stability (0 for the
    /// full method).
    pub exponent_error: f64,
    /// Checked points whose stability flag differs between the model and the check model.
    pub flag_disagreements: usize,
    /// Per bifurcation: `|ΔΩ|` to the same kind located with the check model (`None`
    /// when the check model has no such bifurcation in the same interval).
    pub omega_errors: Vec<Option<f64>>,
}

/// A condensed frequency response.
#[derive(Debug, Clone)]
pub struct CondensedResponse {
    pub harmonics: usize,
    /// The branch; each point's `x` holds the nonlinear DOFs' coefficients.
    pub branch: Branch,
    /// `None` when skipped.
    pub stability: Option<Stability>,
    /// The Newton tolerance used: the requested one, or `10 ε κ` when larger
    /// ([`CondensedBalance::condition_estimate`]).
    pub tolerance: f64,
}

impl CondensedResponse {
    pub fn points(&self) -> &[BranchPoint] {
        &self.branch.points
    }
    /// Stability of point `i`, if computed.
    pub fn stable(&self, i: usize) -> Option<bool> {
        self.stability
            .as_ref()
            .and_then(|s| s.floquet.get(i))
            .map(|f| f.stable)
    }
}

/// What [`frequency_response_observed`] reports while it runs.
#[derive(Debug, Clone, Copy)]
pub enum Event<'p> {
    /// A branch point was accepted (its index and the point).
    Point(usize, &'p BranchPoint),
    /// Stability of `done` points out of `total` computed.
    Stability { done: usize, total: usize },
    /// Locating the bifurcations.
    Bifurcations,
}

/// The frequency response of `system` by the condensed balance and pseudo-arclength
/// continuation; unless `options.skip_stability`, stability (by `options.stability`) on a
/// Craig-Bampton model ([`crate::stability::reduced`], default cut-offs) and located
/// bifurcations.
pub fn frequency_response(
    system: &SparseSystem,
    options: &FrfOptions,
    mut on_point: impl FnMut(&BranchPoint),
) -> Result<CondensedResponse, EngineError> {
    frequency_response_observed(system, options, ReducedOptions::default(), |e| {
        if let Event::Point(_, p) = e {
            on_point(p)
        }
    })
}

/// [`frequency_response`] with the reduced models' cut-offs given, and every
/// [`Event`] reported to `observe` (progress).
pub fn frequency_response_observed(
    system: &SparseSystem,
    options: &FrfOptions,
    reduced: ReducedOptions,
    mut observe: impl FnMut(Event<'_>),
) -> Result<CondensedResponse, EngineError> {
    let mut balance = CondensedBalance::new(system, options.hb)?;
    let continuation = attainable(&mut balance, options.continuation);
    let mut count = 0;
    let branch = trace_branch(&mut balance, continuation, |p| {
        observe(Event::Point(count, p));
        count += 1;
    })?;
    let stability = if options.skip_stability {
        None
    } else {
        Some(reduced_stability(
            &mut balance,
            options,
            continuation,
            reduced,
            &branch,
            &mut observe,
        )?)
    };
    Ok(CondensedResponse {
        harmonics: options.hb.harmonics,
        branch,
        stability,
        tolerance: continuation.tolerance,
    })
}

/// The branches crossing `response` (of `system`, computed with `options` and
/// `reduced`) at its located branch points ([`crate::branching`]), each with its reduced
/// stability (as [`frequency_response_observed`]'s; the crossed branch's branch points
/// left out, by the Floquet method the response's was), and the index of the branch
/// point in the response's bifurcations it was traced from. Every [`Event`] is reported
/// to `observe`.
pub fn crossing_responses(
    system: &SparseSystem,
    options: &FrfOptions,
    reduced: ReducedOptions,
    response: &CondensedResponse,
    mut observe: impl FnMut(Event<'_>),
) -> Result<Vec<(usize, CondensedResponse)>, EngineError> {
    let Some(stability) = &response.stability else {
        return Ok(Vec::new());
    };
    if !(stability.bifurcations.iter()).any(|b| b.kind == BifurcationKind::BranchPoint) {
        return Ok(Vec::new());
    }
    let options = &FrfOptions {
        stability: match stability.method {
            StabilityModel::Reduced { floquet, .. } | StabilityModel::Full { floquet } => floquet,
        },
        ..*options
    };
    let mut balance = CondensedBalance::new(system, options.hb)?;
    let continuation = ContinuationOptions {
        tolerance: response.tolerance,
        ..options.continuation
    };
    let crossings = {
        let mut corrector = Corrector::new(&mut balance, continuation)?;
        let mut count = 0;
        crossing_branches(
            &mut corrector,
            response.points(),
            &stability.bifurcations,
            &[],
            &mut |p| {
                observe(Event::Point(count, p));
                count += 1;
            },
        )?
    };
    crossings
        .into_iter()
        .map(|c| {
            let mut s = reduced_stability(
                &mut balance,
                options,
                continuation,
                reduced,
                &c.branch,
                &mut observe,
            )?;
            let own: Vec<bool> = (s.bifurcations.iter())
                .map(|b| is_own(&c.branch, b))
                .collect();
            let mut keep = own.iter().copied();
            s.bifurcations.retain(|_| keep.next().unwrap_or(true));
            let mut keep = own.iter().copied();
            s.omega_errors.retain(|_| keep.next().unwrap_or(true));
            Ok((
                c.from,
                CondensedResponse {
                    harmonics: options.hb.harmonics,
                    branch: c.branch,
                    stability: Some(s),
                    tolerance: continuation.tolerance,
                },
            ))
        })
        .collect()
}

/// Stability on two Craig-Bampton models (the model and the check model of the error
/// estimate) along a condensed branch, and the bifurcations located with each.
fn reduced_stability(
    balance: &mut CondensedBalance<'_>,
    options: &FrfOptions,
    continuation: ContinuationOptions,
    reduced: ReducedOptions,
    branch: &Branch,
    observe: &mut impl FnMut(Event<'_>),
) -> Result<Stability, EngineError> {
    if !(reduced.check_safety > 0.0 && reduced.check_safety <= reduced.safety) {
        return Err(EngineError::InvalidInput(format!(
            "reduced stability: need 0 < check_safety <= safety, got {} and {}",
            reduced.check_safety, reduced.safety
        )));
    }
    let system = balance.system();
    let top = options
        .continuation
        .omega_start
        .max(options.continuation.omega_end)
        * (options.hb.harmonics + 1) as f64;
    let fine = CraigBampton::new(system, reduced.safety * top)?;
    let coarse = CraigBampton::new(system, reduced.check_safety * top)?;
    let mut on_fine = ReducedStability::new(&fine, options.hb, options.stability)?;
    let mut on_coarse = ReducedStability::new(&coarse, options.hb, options.stability)?;
    let total = branch.points.len();
    let all: Vec<&BranchPoint> = branch.points.iter().collect();
    let floquet = floquet_in_parallel(system, options, &fine, &all, |done| {
        observe(Event::Stability { done, total })
    })?;
    // The check model at every CHECK_EVERY-th point and on both sides of every change.
    let changes: Vec<usize> = (1..total)
        .filter(|&i| floquet[i].stable != floquet[i - 1].stable)
        .collect();
    let checked: Vec<usize> = (0..total)
        .filter(|&i| i % CHECK_EVERY == 0 || changes.iter().any(|&c| i + 1 == c || i == c))
        .collect();
    let at: Vec<&BranchPoint> = checked.iter().map(|&i| &branch.points[i]).collect();
    let coarse_floquet = floquet_in_parallel(system, options, &coarse, &at, |_| {})?;
    let (mut exponent_error, mut flag_disagreements) = (0.0f64, 0);
    for (&i, c) in checked.iter().zip(&coarse_floquet) {
        let (f, omega) = (&floquet[i], branch.points[i].omega);
        exponent_error = exponent_error.max((f.max_real() - c.max_real()).abs() / omega);
        flag_disagreements += usize::from(f.stable != c.stable);
    }
    observe(Event::Bifurcations);
    let mut corrector = Corrector::new(&mut *balance, continuation)?;
    let bifurcations =
        detect_and_locate_with(&mut corrector, &branch.points, &floquet, |b, x, w| {
            on_fine.floquet(b, x, w)
        });
    // The check model's bifurcations, each located from the same brackets.
    let mut checked = Vec::new();
    for b in &bifurcations {
        let i = b.after_point;
        let pair = &branch.points[i..i + 2];
        let fl = [
            on_coarse.floquet(corrector.hb(), &pair[0].x, pair[0].omega)?,
            on_coarse.floquet(corrector.hb(), &pair[1].x, pair[1].omega)?,
        ];
        for mut c in detect_and_locate_with(&mut corrector, pair, &fl, |b, x, w| {
            on_coarse.floquet(b, x, w)
        }) {
            c.after_point += i;
            checked.push(c);
        }
    }
    let omega_errors = bifurcations
        .iter()
        .map(|b| {
            checked
                .iter()
                .filter(|c| c.kind == b.kind && c.after_point == b.after_point)
                .map(|c| (c.omega - b.omega).abs())
                .min_by(f64::total_cmp)
        })
        .collect();
    Ok(Stability {
        method: StabilityModel::Reduced {
            floquet: on_fine.method(),
            modes: fine.modes(),
            cutoff: fine.cutoff(),
            check_modes: coarse.modes(),
            check_cutoff: coarse.cutoff(),
        },
        floquet,
        bifurcations,
        exponent_error,
        flag_disagreements,
        omega_errors,
    })
}

/// The Floquet data of `points` on `model` (by `options.stability`), on as many threads
/// as rayon's pool has, each with its own condensed balance and scratch; `done(k)` is
/// told each time a point is finished, `k` of them so far. Each point's result depends on
/// that point only, so the results are bit-identical to one thread's.
fn floquet_in_parallel(
    system: &SparseSystem,
    options: &FrfOptions,
    model: &CraigBampton,
    points: &[&BranchPoint],
    mut done: impl FnMut(usize),
) -> Result<Vec<Floquet>, EngineError> {
    let threads = rayon::current_num_threads().clamp(1, points.len().max(1));
    let (tx, rx) = std::sync::mpsc::channel();
    let mut results: Vec<Option<Floquet>> = vec![None; points.len()];
    let mut failure = None;
    let token = crate::interrupt::current();
    std::thread::scope(|scope| {
        for first in 0..threads {
            let tx = tx.clone();
            let token = &token;
            scope.spawn(move || {
                crate::interrupt::within(token, || {
                    let worker = CondensedBalance::new(system, options.hb).and_then(|balance| {
                        Ok((
                            balance,
                            ReducedStability::new(model, options.hb, options.stability)?,
                        ))
                    });
                    let (mut balance, mut on_model) = match worker {
                        Ok(w) => w,
                        Err(e) => return drop(tx.send((first, Err(e)))),
                    };
                    for i in (first..points.len()).step_by(threads) {
                        let p = points[i];
                        let result = crate::interrupt::check()
                            .and_then(|()| on_model.floquet(&mut balance, &p.x, p.omega));
                        let failed = result.is_err();
                        if tx.send((i, result)).is_err() || failed {
                            return;
                        }
                    }
                })
            });
        }
        drop(tx);
        let mut count = 0;
        for (i, result) in rx {
            match result {
                Ok(f) => {
                    results[i] = Some(f);
                    count += 1;
                    done(count);
                }
                Err(e) => {
                    failure.get_or_insert(e);
                }
            }
        }
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(results
            .into_iter()
            .map(|f| f.expect("every point sent"))
            .collect()),
    }
}

/// `options` with the tolerance raised to `10 ε κ` when that is larger (at most 1e-6).
fn attainable(
    balance: &mut CondensedBalance<'_>,
    mut options: ContinuationOptions,
) -> ContinuationOptions {
    let kappa = balance.condition_estimate().unwrap_or(1.0);
    options.tolerance = options
        .tolerance
        .max((10.0 * f64::EPSILON * kappa).min(1e-6));
    options
}

/// The stability (by `options.stability`, resolved for the dense system) and bifurcation
/// location on the full (dense) system at the recovered coefficients along a condensed
/// branch: `O((N(2H+1))³)` a point by Hill's method, the reference that
/// [`frequency_response`]'s reduced stability is checked against at small `N`.
pub fn full_stability(
    system: &SparseSystem,
    options: &FrfOptions,
    branch: &Branch,
) -> Result<Stability, EngineError> {
    let mut balance = CondensedBalance::new(system, options.hb)?;
    full_stability_of(&mut balance, options, branch)
}

fn full_stability_of(
    balance: &mut CondensedBalance<'_>,
    options: &FrfOptions,
    branch: &Branch,
) -> Result<Stability, EngineError> {
    let system = balance.system();
    let n = system.dofs();
    let all: Vec<usize> = (0..n).collect();
    let nl = system.nonlinear_dofs().to_vec();
    let m = nl.len();
    let full = system.to_dense()?;
    let mut hb = HarmonicBalance::new(&full, options.hb)?;
    let slots = 2 * options.hb.harmonics + 1;
    let xs = branch
        .points
        .iter()
        .map(|p| balance.recover(&p.x, p.omega, &all))
        .collect::<Result<Vec<_>, _>>()?;
    let slowest = (branch.points.iter())
        .map(|p| p.omega)
        .fold(f64::INFINITY, f64::min);
    let method = options
        .stability
        .resolve(&full, options.hb.harmonics, slowest);
    let floquet = branch
        .points
        .iter()
        .zip(&xs)
        .map(|(p, x)| method.floquet(&mut hb, x, p.omega))
        .collect::<Result<Vec<_>, _>>()?;
    let mut corrector = Corrector::new(&mut hb, options.continuation)?;
    let mut points = Vec::with_capacity(xs.len());
    for (p, x) in branch.points.iter().zip(xs) {
        // The full tangent projects onto the condensed one, so the condensed tangent
        // embedded (linear DOFs zero) orients it.
        let mut seed = vec![0.0; n * slots + 1];
        for c in 0..slots {
            for a in 0..m {
                seed[c * n + nl[a]] = p.tangent[c * m + a];
            }
        }
        seed[n * slots] = p.omega_slope();
        let tangent = corrector.tangent(&x, p.omega, &seed)?;
        // The pseudo-arclength step from the previous point in the full balance's scaled
        // variables (bifurcation location brackets by it): the scaled change projected
        // on the previous unit tangent.
        let step = points.last().map_or(0.0, |q: &BranchPoint| {
            let (sx, so) = corrector.scales(&q.x);
            let dx: f64 =
                q.x.iter()
                    .zip(&x)
                    .zip(&q.tangent)
                    .map(|((a, b), t)| t * (b - a) / (sx * sx))
                    .sum();
            dx + q.omega_slope() * (p.omega - q.omega) / (so * so)
        });
        points.push(BranchPoint {
            omega: p.omega,
            x,
            tangent,
            step,
        });
    }
    let bifurcations = detect_and_locate_with(&mut corrector, &points, &floquet, |hb, x, w| {
        method.floquet(hb, x, w)
    });
    Ok(Stability {
        method: StabilityModel::Full { floquet: method },
        omega_errors: vec![Some(0.0); bifurcations.len()],
        floquet,
        bifurcations,
        exponent_error: 0.0,
        flag_disagreements: 0,
    })
}

/// `max_t |q_dof(t)|` at a condensed solution (recovered when `dof` carries no nonlinear
/// element).
pub fn dof_amplitude(
    balance: &mut CondensedBalance<'_>,
    x: &[f64],
    omega: f64,
    dof: usize,
) -> Result<f64, EngineError> {
    let h = balance.harmonics();
    match balance.system().nonlinear_dofs().binary_search(&dof) {
        Ok(a) => Ok(max_abs(x, balance.nonlinear_dofs(), h, a)),
        Err(_) => Ok(max_abs(&balance.recover(x, omega, &[dof])?, 1, h, 0)),
    }
}

/// The local maxima of `max |q_dof|` along a condensed branch, each refined by a
/// golden-section search on the arclength between its neighbouring points (as
/// [`crate::frf::peaks`]); `x` of a peak holds the nonlinear DOFs' coefficients.
pub fn peaks(
    system: &SparseSystem,
    options: &FrfOptions,
    branch: &Branch,
    dof: usize,
) -> Result<Vec<Peak>, EngineError> {
    let mut balance = CondensedBalance::new(system, options.hb)?;
    let pts = &branch.points;
    let values = pts
        .iter()
        .map(|p| dof_amplitude(&mut balance, &p.x, p.omega, dof))
        .collect::<Result<Vec<_>, _>>()?;
    let continuation = attainable(&mut balance, options.continuation);
    let mut corrector = Corrector::new(&mut balance, continuation)?;
    Ok(refine_peaks(&mut corrector, pts, &values, |b, x, omega| {
        dof_amplitude(b, x, omega, dof).ok()
    }))
}

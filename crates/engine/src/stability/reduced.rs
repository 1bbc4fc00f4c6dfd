//! Stability at large `N` on a Craig-Bampton model built for stability only: Hill's method
//! corrected to be exact at `λ = 0` (the condensed balance's default), or the model's
//! monodromy matrix (faster, coarser).
//!
//! **Reduction** (Craig & Bampton 1968, AIAA J. 6, 1313-1319). The DOFs that carry a
//! nonlinear element are kept physical as boundary DOFs `b`; the others (`i`) are
//! `q_i = Ψ q_b + Φ η` with the static constraint modes `Ψ = −K_ii⁻¹ K_ib` and the
//! fixed-interface normal modes `K_ii φ = ω² M_ii φ` (mass-normalised, by
//! [`crate::modal::lowest_modes`]) up to a cut-off `ω_c`. With `T = [I 0; Ψ Φ]` the reduced
//! matrices are `Tᵀ M T`, `Tᵀ C T`, `Tᵀ K T`, forcing `Tᵀ f`; the nonlinear elements act on
//! the boundary DOFs unchanged, so along the orbit (its boundary coefficients `X_n` from
//! the condensed balance) their Jacobian is exactly the condensed balance's.
//!
//! **Monodromy** ([`StabilityMethod::Monodromy`]). The model is an ODE of `2(m + r)`
//! states; [`super::monodromy()`] integrates its variational equation along the boundary
//! orbit. No exponent has to be picked among copies, and the cost per point is an
//! integration over one period of `4(m + r)²` ODEs instead of the dense eigendecomposition
//! of Hill's `2(m + r)(2H + 1)` matrix (3x faster on issue 13's rod). But the model is
//! exact statically only: its error at the exponents is the whole modal truncation above
//! `ω_c` (about 1e-3 of Ω on that rod with 6 modes, against 1e-5 for the corrected Hill),
//! estimated as below, and a fold of the balance is one of the model only to that error.
//!
//! **Hill, exact at λ = 0** ([`StabilityMethod::Hill`]). Hill's matrix at exponent `λ`
//! has, per harmonic `k`, the linear part `D(λ + ikΩ)`; condensed onto the boundary it is `S(λ + ikΩ)`, the boundary dynamic
//! stiffness. The reduced model gives `S_CB(s)`, exact at `s = 0` only. The boundary
//! block of harmonic `k` of the reduced Jacobian is corrected by the constant
//! `S(ikΩ) − S_CB(ikΩ)` (the exact `S` from [`ExactBoundary::boundary_stiffness`]), so
//! the corrected Hill problem condensed onto the boundary is exact at `λ = 0` (the
//! singular Jacobian of a fold or a branch point is the condensed balance's own), and off
//! it the error is `S(λ + ikΩ) − S_CB(λ + ikΩ) − (S(ikΩ) − S_CB(ikΩ)) = O(|λ| ∂_s(S − S_CB))`,
//! governed by the truncated modes above `ω_c`.
//!
//! **Cut-off and error estimate.** `ω_c = safety · (H + 1) · Ω_max` ([`ReducedOptions`]):
//! every harmonic that Hill's matrix holds lies below the truncated modes. The error is
//! estimated by a second model with a lower cut-off (`check_safety`): the difference of
//! the largest real parts of the exponents (at every [`CHECK_EVERY`]-th point and at both
//! ends of every stability change), and of located bifurcation frequencies, between the
//! two models bounds, in practice, the error of the coarser one and so that of the finer
//! (truncation errors fall with the cut-off).

/// The check model runs at every `CHECK_EVERY`-th branch point (and around every change
/// of stability): its Hill matrix is smaller but not free.
pub const CHECK_EVERY: usize = 4;

use nalgebra::DMatrix;
use num_complex::Complex;

use super::hill::hill_with_jacobian;
use super::monodromy::monodromy;
use super::{Floquet, StabilityMethod};
use crate::hb::{cos_slot, sin_slot, HarmonicBalance, HbOptions};
use crate::modal::{lowest_modes, ModeRequest, RealLu};
use crate::sparse::{SparseMatrix, SparseSystem};
use crate::system::MechanicalSystem;
use crate::EngineError;

type C64 = Complex<f64>;

/// The exact side of the reduced model's correction: a balance condensed onto the
/// boundary (nonlinear) DOFs that gives their exact dynamic stiffness per harmonic
/// (`crate::condensed::CondensedBalance` implements it). Defined here so that this module
/// does not depend on the condensed balance, which depends on it.
pub trait ExactBoundary {
    /// Number of harmonics H.
    fn harmonics(&self) -> usize;
    /// Number of boundary DOFs `m`.
    fn boundary_dofs(&self) -> usize;
    /// The boundary dynamic stiffness `S_k(Ω)`, `k = 0..H` (complex `m × m`).
    fn boundary_stiffness(&mut self, omega: f64)
        -> Result<Vec<DMatrix<Complex<f64>>>, EngineError>;
}

/// Cut-offs of the reduced models, as multiples of `(H + 1) Ω_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedOptions {
    /// The model used: fixed-interface modes up to `safety (H + 1) Ω_max`.
    pub safety: f64,
    /// The check model of the error estimate (below `safety`).
    pub check_safety: f64,
}

impl Default for ReducedOptions {
    fn default() -> Self {
        Self {
            safety: 1.5,
            check_safety: 1.0,
        }
    }
}

/// A Craig-Bampton model of a [`SparseSystem`]: DOFs `0..m` are its nonlinear DOFs (in
/// the order of [`SparseSystem::nonlinear_dofs`]), DOFs `m..m + r` the modal coordinates
/// of the fixed-interface modes kept.
#[derive(Debug, Clone)]
pub struct CraigBampton {
    system: MechanicalSystem,
    frequencies: Vec<f64>,
    cutoff: f64,
}

/// `Tᵀ A T` for a sparse `A` and a dense `T` (`N × c`).
fn project(a: &SparseMatrix, t: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, c) = (t.nrows(), t.ncols());
    let mut at = DMatrix::zeros(n, c);
    let mut y = vec![0.0; n];
    for j in 0..c {
        let col: Vec<f64> = t.column(j).iter().copied().collect();
        a.mul_vec(&col, &mut y);
        at.column_mut(j).copy_from_slice(&y);
    }
    let mut r = t.transpose() * at;
    if a.is_symmetric() {
        r = (&r + r.transpose()) * 0.5;
    }
    r
}

impl CraigBampton {
    /// The model of `system` with every fixed-interface mode below `cutoff`. `K` and `M`
    /// must be symmetric, and `K_ii` (the structure with its nonlinear DOFs held)
    /// nonsingular.
    pub fn new(system: &SparseSystem, cutoff: f64) -> Result<Self, EngineError> {
        if !(cutoff.is_finite() && cutoff > 0.0) {
            return Err(EngineError::InvalidInput(format!(
                "reduced stability: the cut-off frequency must be finite and positive, got {cutoff}"
            )));
        }
        let n = system.dofs();
        let b = system.nonlinear_dofs();
        let m = b.len();
        if m == 0 {
            return Err(EngineError::InvalidInput(
                "reduced stability needs at least one nonlinear element".into(),
            ));
        }
        // Position of each DOF in the interior numbering (None on the boundary).
        let mut interior = vec![None; n];
        let mut ni = 0;
        for (d, slot) in interior.iter_mut().enumerate() {
            if b.binary_search(&d).is_err() {
                *slot = Some(ni);
                ni += 1;
            }
        }
        let sub = |a: &SparseMatrix| -> Result<SparseMatrix, EngineError> {
            let t: Vec<(usize, usize, f64)> = a
                .triplets()
                .filter_map(|(i, j, v)| Some((interior[i]?, interior[j]?, v)))
                .collect();
            SparseMatrix::from_triplets(ni, &t)
        };
        let (k, mass) = (system.stiffness(), system.mass());
        let mut t = DMatrix::zeros(n, m);
        let mut frequencies = vec![];
        if ni > 0 {
            let kii = sub(k)?;
            let mii = sub(mass)?;
            // Ψ = −K_ii⁻¹ K_ib, column by column of the boundary.
            let mut psi = vec![0.0; ni * m];
            for (i, j, v) in k.triplets() {
                if let (Some(r), Ok(a)) = (interior[i], b.binary_search(&j)) {
                    psi[a * ni + r] = -v;
                }
            }
            let held = "the stiffness with the nonlinear DOFs held (K_ii)";
            RealLu::new(&kii, held)?.solve(&mut psi, m, held)?;
            let modes = lowest_modes(&kii, &mii, ModeRequest::Below(cutoff))?;
            let r = modes.frequencies.len();
            t = DMatrix::zeros(n, m + r);
            for d in 0..n {
                match interior[d] {
                    Some(row) => {
                        for a in 0..m {
                            t[(d, a)] = psi[a * ni + row];
                        }
                        for c in 0..r {
                            t[(d, m + c)] = modes.shapes[(row, c)];
                        }
                    }
                    None => {}
                }
            }
            frequencies = modes.frequencies;
        }
        for (a, &d) in b.iter().enumerate() {
            t[(d, a)] = 1.0;
        }
        let f = DMatrix::from_column_slice(n, 1, system.forcing());
        let reduced = MechanicalSystem::new(
            project(mass, &t),
            project(system.damping(), &t),
            project(k, &t),
            (t.transpose() * f).iter().copied().collect(),
            system.nonlinear_part().nonlinear().to_vec(),
        )?;
        Ok(Self {
            system: reduced,
            frequencies,
            cutoff,
        })
    }

    /// The reduced system (boundary DOFs first).
    pub fn system(&self) -> &MechanicalSystem {
        &self.system
    }
    /// Frequencies of the fixed-interface modes kept.
    pub fn frequencies(&self) -> &[f64] {
        &self.frequencies
    }
    /// Number of fixed-interface modes kept.
    pub fn modes(&self) -> usize {
        self.frequencies.len()
    }
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }
    /// Number of boundary (nonlinear) DOFs.
    pub fn boundary(&self) -> usize {
        self.system.dofs() - self.frequencies.len()
    }

    /// `S_CB,k(Ω)`: the reduced model's dynamic stiffness at harmonic `k` condensed onto
    /// the boundary, `D_bb − D_bη D_ηη⁻¹ D_ηb`.
    fn boundary_stiffness(&self, omega: f64, k: usize) -> Result<DMatrix<C64>, EngineError> {
        let s = &self.system;
        let (m, nr) = (self.boundary(), s.dofs());
        let w = k as f64 * omega;
        let d = DMatrix::from_fn(nr, nr, |i, j| {
            C64::new(
                s.stiffness()[(i, j)] - w * w * s.mass()[(i, j)],
                w * s.damping()[(i, j)],
            )
        });
        let dbb = d.view((0, 0), (m, m)).into_owned();
        if nr == m {
            return Ok(dbb);
        }
        let dee = d.view((m, m), (nr - m, nr - m)).into_owned();
        let deb = d.view((m, 0), (nr - m, m)).into_owned();
        let dbe = d.view((0, m), (m, nr - m)).into_owned();
        let x = dee.lu().solve(&deb).ok_or_else(|| {
            EngineError::Singular(format!(
                "the reduced model's modal dynamic stiffness is singular at Omega = {omega:e}, k = {k}"
            ))
        })?;
        Ok(dbb - dbe * x)
    }
}

/// The stability of solutions of the condensed balance on a [`CraigBampton`] model (module
/// doc): its monodromy matrix, or Hill's method corrected to be exact at `λ = 0`, with
/// scratch memory reused from point to point.
pub struct ReducedStability<'m> {
    model: &'m CraigBampton,
    method: StabilityMethod,
    hb: HarmonicBalance<'m>,
    h: usize,
    x: Vec<f64>,
    r: Vec<f64>,
    jx: Vec<f64>,
    jo: Vec<f64>,
}

impl<'m> ReducedStability<'m> {
    /// [`StabilityMethod::Auto`] is Hill's method here: corrected, the model is exact at
    /// `λ = 0` (the balance's folds are its own), with errors of about 1e-5 of Ω on issue
    /// 13's rod, while its monodromy carries the whole modal truncation (about 1e-3).
    pub fn new(
        model: &'m CraigBampton,
        options: HbOptions,
        method: StabilityMethod,
    ) -> Result<Self, EngineError> {
        let hb = HarmonicBalance::new(&model.system, options)?;
        let len = hb.len();
        Ok(Self {
            model,
            method: match method {
                StabilityMethod::Auto => StabilityMethod::Hill,
                other => other,
            },
            hb,
            h: options.harmonics,
            x: vec![0.0; len],
            r: vec![0.0; len],
            jx: vec![0.0; len * len],
            jo: vec![0.0; len],
        })
    }

    pub fn model(&self) -> &CraigBampton {
        self.model
    }

    /// [`StabilityMethod::Hill`] or [`StabilityMethod::Monodromy`].
    pub fn method(&self) -> StabilityMethod {
        self.method
    }

    /// The model's coefficients at the condensed solution `x` (the nonlinear DOFs'
    /// coefficients, layout of the [`ExactBoundary`]): the boundary DOFs' are `x`'s, the
    /// modal coordinates' are zero (no element acts on them, so neither the Jacobian nor
    /// the variational equation depends on them).
    fn lift(&mut self, balance: &dyn ExactBoundary, x: &[f64]) -> Result<(), EngineError> {
        let m = self.model.boundary();
        let nr = self.model.system.dofs();
        let slots = 2 * self.h + 1;
        if balance.harmonics() != self.h || balance.boundary_dofs() != m || x.len() != m * slots {
            return Err(EngineError::InvalidInput(format!(
                "reduced stability: the condensed balance ({} nonlinear DOFs, H = {}) and its \
                 solution ({} values) do not match the model ({m} boundary DOFs, H = {})",
                balance.boundary_dofs(),
                balance.harmonics(),
                x.len(),
                self.h
            )));
        }
        self.x.fill(0.0);
        for c in 0..slots {
            self.x[c * nr..c * nr + m].copy_from_slice(&x[c * m..(c + 1) * m]);
        }
        Ok(())
    }

    /// The corrected reduced Jacobian `∂R/∂X` (row-major) of Hill's method at the
    /// condensed solution `x` and `Ω`.
    pub fn jacobian(
        &mut self,
        balance: &mut dyn ExactBoundary,
        x: &[f64],
        omega: f64,
    ) -> Result<&[f64], EngineError> {
        self.lift(balance, x)?;
        let m = self.model.boundary();
        let nr = self.model.system.dofs();
        let slots = 2 * self.h + 1;
        self.hb
            .residual_jacobian(&self.x, omega, &mut self.r, &mut self.jx, &mut self.jo);
        let exact = balance.boundary_stiffness(omega)?;
        let len = nr * slots;
        for (k, s_exact) in exact.iter().enumerate() {
            let ds = s_exact - self.model.boundary_stiffness(omega, k)?;
            for a in 0..m {
                for b in 0..m {
                    let z = ds[(a, b)];
                    if k == 0 {
                        self.jx[a * len + b] += z.re;
                    } else {
                        let (ca, sb) = (cos_slot(k) * nr, sin_slot(k) * nr);
                        self.jx[(ca + a) * len + ca + b] += z.re;
                        self.jx[(ca + a) * len + sb + b] += z.im;
                        self.jx[(sb + a) * len + sb + b] += z.re;
                        self.jx[(sb + a) * len + ca + b] -= z.im;
                    }
                }
            }
        }
        Ok(&self.jx)
    }

    /// Floquet exponents and multipliers at the condensed solution `(x, Ω)`.
    pub fn floquet(
        &mut self,
        balance: &mut dyn ExactBoundary,
        x: &[f64],
        omega: f64,
    ) -> Result<Floquet, EngineError> {
        if self.method == StabilityMethod::Hill {
            self.jacobian(balance, x, omega)?;
            hill_with_jacobian(&mut self.hb, &self.jx, omega)
        } else {
            self.lift(balance, x)?;
            monodromy(&self.hb, &self.x, omega)
        }
    }
}

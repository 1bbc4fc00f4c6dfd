//! Floquet multipliers from the monodromy matrix of the variational equation integrated
//! along the harmonic-balance orbit: exact in time to the integrator's tolerance, and for
//! small `N` much cheaper than Hill's `2N(2H+1)` eigenproblem.
//!
//! With `q(t)` the periodic solution synthesised from its coefficients `X`, a perturbation
//! obeys `z' = A(t) z`, `A = [[0, I], [−M⁻¹(K + s ∂f_nl/∂q), −M⁻¹(C + s ∂f_nl/∂q')]]`
//! (`s` the balance's nonlinear scale). `Φ' = A Φ`, `Φ(0) = I` is integrated over one
//! period `T = 2π/Ω` by [`Dop853`] (rtol [`RTOL`]); the eigenvalues of `Φ(T)` are the
//! multipliers `μ`, and the exponents `λ = ln(μ)/T` (principal logarithm, so
//! `Im λ ∈ (−Ω/2, Ω/2]`, the window Hill's selection rule keeps). Unlike the
//! time-domain monodromy of [`crate::time::monodromy()`], the orbit is not integrated:
//! it is the balance's own solution, so the multipliers belong to exactly the point the
//! continuation found (Peletan, Baguet, Torkhani and Jacquet-Richardet 2013 compare the
//! two approaches).

use std::f64::consts::TAU;

use nalgebra::DMatrix;
use num_complex::Complex;

use super::Floquet;
use crate::hb::{cos_slot, sin_slot, HarmonicBalance};
use crate::system::MechanicalSystem;
use crate::time::{Dop853, Dop853Options, OdeSystem};
use crate::EngineError;

/// Relative tolerance of the integration of `Φ` (its entries start at 0 or 1).
pub const RTOL: f64 = 1e-9;

/// `|μ| − 1` below this counts as stable: the integration resolves `|μ|` to about
/// [`RTOL`] times the growth of `Φ`, so an exactly neutral multiplier (an undamped mode)
/// must not flicker.
pub const MULTIPLIER_TOLERANCE: f64 = 1e-6;

/// Steps DOP853 takes over one period at [`RTOL`] on a slow orbit (25 on the paper's
/// systems at Ω = 0.6).
pub const ACCURACY_STEPS: f64 = 25.0;

/// Whether the monodromy is expected to cost less than Hill's method for `system` with
/// `harmonics` at `omega`: [`steps_estimate`] steps below `(2H + 1)³ / 6`. Measured
/// (callgrind, the paper's NPPF): a step costs about 500 `(2N)³` instructions, Hill's
/// eigendecomposition with eigenvectors about 80 `(2N(2H + 1))³`. A stiff or fast linear
/// part (a heavily damped DOF, a residual-flexibility mode far above the range) makes the
/// explicit integrator crawl, while Hill's eigenproblem does not care.
pub fn cheaper_than_hill(system: &MechanicalSystem, harmonics: usize, omega: f64) -> bool {
    steps_estimate(system, omega) < ((2 * harmonics + 1) as f64).powi(3) / 6.0
}

/// The steps DOP853 needs over one period `T = 2π/ω` on the linear part of `system`: at
/// least [`ACCURACY_STEPS`], else about `ρ T`, with `ρ` the bound
/// `(‖B‖ + sqrt(‖B‖² + 4‖A‖)) / 2` of the rates `|λ|` of `[[0, I], [−A, −B]]`
/// (`A = M⁻¹K`, `B = M⁻¹C`, ∞-norms; from `|λ|² ≤ |λ| ‖B‖ + ‖A‖`). Measured at rtol 1e-9:
/// 185 steps for `ρ T` = 192 (issue 13's rod on its Craig-Bampton model), 1665 for 1480
/// (the test-bed beam's closed loop).
pub fn steps_estimate(system: &MechanicalSystem, omega: f64) -> f64 {
    let minv = system.mass_inverse();
    let norm = |m: DMatrix<f64>| {
        m.row_iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let (a, b) = (
        norm(minv * system.stiffness()),
        norm(minv * system.damping()),
    );
    let rate = 0.5 * (b + (b * b + 4.0 * a).sqrt());
    (rate * TAU / omega).max(ACCURACY_STEPS)
}

/// Floquet exponents of the periodic solution `x` of `hb` at `omega` from the monodromy
/// matrix along the orbit (see the module doc). The `2N` exponents are sorted by
/// decreasing real part, like [`super::hill()`]'s.
pub fn monodromy(hb: &HarmonicBalance<'_>, x: &[f64], omega: f64) -> Result<Floquet, EngineError> {
    let sys = hb.system();
    let n = sys.dofs();
    if x.len() != hb.len() || !(omega > 0.0 && omega.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "monodromy: expected {} coefficients and a positive Omega, got {} and {omega}",
            hb.len(),
            x.len()
        )));
    }
    if sys.internal_states() > 0 {
        return Err(EngineError::InvalidInput(
            "monodromy stability: a system with hysteretic (jenkins) elements has no smooth \
             variational equation along the orbit; use Hill's method"
                .into(),
        ));
    }
    let mut ode = AlongOrbit::new(sys, x, hb.harmonics(), omega, hb.nonlinear_scale());
    let mut phi = vec![0.0; 4 * n * n];
    for c in 0..2 * n {
        phi[c * 2 * n + c] = 1.0;
    }
    let options = Dop853Options::default().with_tolerances(RTOL, RTOL);
    let mut solver = Dop853::new(ode.dim(), options)?;
    let period = TAU / omega;
    solver
        .integrate(&mut ode, 0.0, &mut phi, period)
        .map_err(|e| match e {
            EngineError::Diverged(m) => EngineError::Diverged(format!(
                "monodromy along the orbit at Omega = {omega:.6e}: {m}"
            )),
            other => other,
        })?;
    // faer's eigenvalues: Φ(T) of a structure with strongly damped fast modes holds
    // multipliers from 1 down to e^{−ζωT} (1e-30 and below), which the bounded QR of
    // `linalg::eigenvalues` can fail to converge on.
    let multipliers: Vec<Complex<f64>> = faer::MatRef::from_column_major_slice(&phi, 2 * n, 2 * n)
        .eigenvalues()
        .map_err(|e| {
            EngineError::Diverged(format!(
                "monodromy along the orbit at Omega = {omega:.6e}: the multipliers did not converge ({e:?})"
            ))
        })?
        .into_iter()
        .map(|z| Complex::new(z.re, z.im))
        .collect();
    let mut pairs: Vec<_> = multipliers
        .into_iter()
        .map(|mu| (mu.ln() / period, mu))
        .collect();
    pairs.sort_by(|p, q| q.0.re.total_cmp(&p.0.re));
    let stable = pairs
        .iter()
        .all(|(_, mu)| mu.norm() < 1.0 + MULTIPLIER_TOLERANCE);
    let (exponents, multipliers) = pairs.into_iter().unzip();
    Ok(Floquet {
        exponents,
        multipliers,
        stable,
    })
}

/// `Φ' = A(t) Φ` with `A` from the orbit of the coefficients `x` (`Φ` by columns).
struct AlongOrbit<'a> {
    system: &'a MechanicalSystem,
    x: &'a [f64],
    harmonics: usize,
    omega: f64,
    scale: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    /// `M⁻¹K`, `M⁻¹C`, `∂f_nl/∂q`, `∂f_nl/∂q'`, then `M⁻¹(K + s ∂f_nl/∂q)`,
    /// `M⁻¹(C + s ∂f_nl/∂q')` (row-major `N × N`).
    minv_k: Vec<f64>,
    minv_c: Vec<f64>,
    dfdq: Vec<f64>,
    dfdqd: Vec<f64>,
    gq: Vec<f64>,
    gqd: Vec<f64>,
}

impl<'a> AlongOrbit<'a> {
    fn new(
        system: &'a MechanicalSystem,
        x: &'a [f64],
        harmonics: usize,
        omega: f64,
        scale: f64,
    ) -> Self {
        let n = system.dofs();
        let (minv, k, c) = (system.mass_inverse(), system.stiffness(), system.damping());
        let (minv_k, minv_c) = (minv * k, minv * c);
        let row_major = |a: &DMatrix<f64>| (0..n * n).map(|p| a[(p / n, p % n)]).collect();
        Self {
            system,
            minv_k: row_major(&minv_k),
            minv_c: row_major(&minv_c),
            x,
            harmonics,
            omega,
            scale,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            dfdq: vec![0.0; n * n],
            dfdqd: vec![0.0; n * n],
            gq: vec![0.0; n * n],
            gqd: vec![0.0; n * n],
        }
    }

    /// `q(t)`, `q'(t)` from the coefficients (`cos kθ`, `sin kθ` by the angle-addition
    /// recurrence).
    fn orbit(&mut self, t: f64) {
        let n = self.system.dofs();
        let theta = self.omega * t;
        let (s1, c1) = theta.sin_cos();
        self.q.copy_from_slice(&self.x[..n]);
        self.qd.fill(0.0);
        let (mut s, mut c) = (0.0, 1.0);
        for k in 1..=self.harmonics {
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
            let w = k as f64 * self.omega;
            let (a, b) = (&self.x[cos_slot(k) * n..], &self.x[sin_slot(k) * n..]);
            for i in 0..n {
                self.q[i] += a[i] * c + b[i] * s;
                self.qd[i] += w * (b[i] * c - a[i] * s);
            }
        }
    }
}

impl OdeSystem for AlongOrbit<'_> {
    fn dim(&self) -> usize {
        4 * self.system.dofs().pow(2)
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let sys = self.system;
        let n = sys.dofs();
        self.orbit(t);
        sys.nonlinear_jacobian(&self.q, &self.qd, &mut self.dfdq, &mut self.dfdqd);
        let minv = sys.mass_inverse();
        for i in 0..n {
            for j in 0..n {
                let (mut gq, mut gqd) = (0.0, 0.0);
                for l in 0..n {
                    gq += minv[(i, l)] * self.dfdq[l * n + j];
                    gqd += minv[(i, l)] * self.dfdqd[l * n + j];
                }
                self.gq[i * n + j] = self.minv_k[i * n + j] + self.scale * gq;
                self.gqd[i * n + j] = self.minv_c[i * n + j] + self.scale * gqd;
            }
        }
        // Column by column: [φq, φq']' = [φq', −gq φq − gqd φq'].
        for (phi, dphi) in y.chunks_exact(2 * n).zip(dydt.chunks_exact_mut(2 * n)) {
            let (phi_q, phi_qd) = phi.split_at(n);
            dphi[..n].copy_from_slice(phi_qd);
            for i in 0..n {
                let (gq, gqd) = (&self.gq[i * n..(i + 1) * n], &self.gqd[i * n..(i + 1) * n]);
                dphi[n + i] = -(0..n)
                    .map(|j| gq[j] * phi_q[j] + gqd[j] * phi_qd[j])
                    .sum::<f64>();
            }
        }
    }
}

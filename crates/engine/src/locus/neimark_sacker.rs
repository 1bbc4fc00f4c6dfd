//! The Neimark-Sacker locus: `R(X, Ω, p) = 0` with a complex pair of Floquet exponents
//! `±iκ` on the imaginary axis. In Hill's formulation the perturbation `e^{iκt} p(t)` exists
//! when the quadratic pencil `Q(κ) = ∂R/∂X − κ² Δ2 + iκ Δ1`
//! ([`HarmonicBalance::hill_matrices`]) is singular, so with `κ` as an extra unknown the
//! minimally augmented condition is the complex `g` of
//!
//! ```text
//! [ Q̂   b ] [v]   [0]
//! [ cᴴ  0 ] [g] = [1],      Q̂ = Q σ_X / ρ,
//! ```
//!
//! two real equations (`Re g = Im g = 0`) for the two extra unknowns `p` and `κ`, which
//! leaves a curve. The bordered system is solved in its real form (`[[A, −B], [B, A]]` for
//! `A + iB`). Derivatives are `∂g/∂z = −wᵀ (∂Q̂/∂z) v`, with `w` from `Q̂ᵀ`: the `X`-row
//! uses the symmetry of the second derivatives of `R` as for folds
//! ([`super::fold_locus`]), a derivative of `∂R/∂X` along `Re v` and along `Im v`; `Δ1`
//! depends on `X` only through velocity-dependent forces, whose contribution is taken by
//! central differences column by column (only when the system has custom force laws,
//! which may depend on `q'`); `∂/∂Ω` by central differences, `∂/∂p` exactly (all affine in
//! `p`), `∂/∂κ` exactly. The locus ends where `κ` reaches 0: the two multipliers meet at
//! `+1` (a point of the fold locus).

use num_complex::Complex;

use super::family::{Family, Matrices};
use super::{check_start, Augmented, Locus, LocusOptions, Tracer};
use crate::bifurcation::Bifurcation;
use crate::linalg::LuWorkspace;
use crate::EngineError;

type C = Complex<f64>;

/// Relative step of the central differences.
const FD_STEP: f64 = 1e-4;

/// `κ / Ω` below which the locus has reached the fold locus.
const KAPPA_END: f64 = 1e-3;

pub(super) struct NeimarkSacker<'f, 'a> {
    family: &'f mut Family<'a>,
    len: usize,
    sx: f64,
    so: f64,
    sp: f64,
    rho: f64,
    /// Whether `Δ1` may depend on `X` (custom force laws).
    velocity: bool,
    b: Vec<C>,
    c: Vec<C>,
    border: LuWorkspace,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    v: Vec<C>,
    w: Vec<C>,
    /// `∂g/∂z_X` being accumulated.
    row: Vec<C>,
    x: Vec<f64>,
    xp: Vec<f64>,
    end0: Matrices,
    end1: Matrices,
    plus: Matrices,
    minus: Matrices,
}

impl NeimarkSacker<'_, '_> {
    fn unpack(&mut self, y: &[f64]) -> (f64, f64, f64) {
        for i in 0..self.len {
            self.x[i] = self.sx * y[i];
        }
        let n = self.len;
        (self.so * y[n], self.sp * y[n + 1], self.so * y[n + 2])
    }

    /// Both ends of the family at `(x, Ω)`, with Hill's matrices.
    fn ends(&mut self, omega: f64) {
        self.family
            .evaluate(&self.x, omega, 0.0, &mut self.end0, true);
        self.family
            .evaluate(&self.x, omega, 1.0, &mut self.end1, true);
    }

    /// Entry `k` of `J`, `Δ1`, `Δ2` at `p`.
    fn at(&self, k: usize, p: f64) -> (f64, f64, f64) {
        let (a, b) = (&self.end0, &self.end1);
        (
            a.j[k] + p * (b.j[k] - a.j[k]),
            a.d1[k] + p * (b.d1[k] - a.d1[k]),
            a.d2[k] + p * (b.d2[k] - a.d2[k]),
        )
    }

    /// Factors the real form of the bordered matrix of `Q̂(κ)` at `p` and solves for `v`
    /// and `w`; returns `g`.
    fn bordered(&mut self, p: f64, kappa: f64) -> Result<C, EngineError> {
        let n = self.len;
        let big = n + 1;
        let dim = 2 * big;
        let cx = self.sx / self.rho;
        let put = |a: &mut [f64], i: usize, j: usize, z: C| {
            a[i * dim + j] = z.re;
            a[i * dim + big + j] = -z.im;
            a[(big + i) * dim + j] = z.im;
            a[(big + i) * dim + big + j] = z.re;
        };
        for i in 0..n {
            for j in 0..n {
                let (jv, d1, d2) = self.at(i * n + j, p);
                let z = C::new(jv - kappa * kappa * d2, kappa * d1) * cx;
                put(self.border.matrix_mut(), i, j, z);
            }
        }
        let a = self.border.matrix_mut();
        for i in 0..n {
            put(a, i, n, self.b[i]);
            put(a, n, i, self.c[i].conj());
        }
        put(a, n, n, C::new(0.0, 0.0));
        self.border.factor()?;
        self.rhs.fill(0.0);
        self.rhs[n] = 1.0;
        self.border.solve(&self.rhs, &mut self.sol);
        for j in 0..big {
            self.v[j] = C::new(self.sol[j], self.sol[big + j]);
        }
        // The real transpose is the conjugate transpose: it gives conj(w) for Q̂ᵀ w = e.
        self.border.solve_transposed(&self.rhs, &mut self.sol);
        for j in 0..big {
            self.w[j] = C::new(self.sol[j], -self.sol[big + j]);
        }
        Ok(self.v[n])
    }

    /// `wᵀ (P − M) v` for real matrices `P`, `M` (row-major `len × len`).
    fn form(&self, p: &[f64], m: &[f64]) -> C {
        let n = self.len;
        let mut q = C::new(0.0, 0.0);
        for i in 0..n {
            let mut row = C::new(0.0, 0.0);
            for l in 0..n {
                row += self.v[l] * (p[i * n + l] - m[i * n + l]);
            }
            q += self.w[i] * row;
        }
        q
    }

    /// `wᵀ (∂Q/∂z) v` from the central differences in `plus` and `minus` (step `2h`).
    fn difference(&self, kappa: f64, h: f64) -> C {
        (self.form(&self.plus.j, &self.minus.j)
            - kappa * kappa * self.form(&self.plus.d2, &self.minus.d2)
            + C::i() * kappa * self.form(&self.plus.d1, &self.minus.d1))
            / (2.0 * h)
    }
}

impl<'f, 'a> NeimarkSacker<'f, 'a> {
    /// The Neimark-Sacker system with generic bordering vectors, and the start
    /// `(x, Ω, p, κ)` in its scaled unknowns.
    pub(super) fn new(
        family: &'f mut Family<'a>,
        x: &[f64],
        omega: f64,
        p: f64,
        kappa: f64,
        options: &LocusOptions,
    ) -> (Self, Vec<f64>) {
        let n = family.len();
        let sx = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let sx = if sx > 0.0 { sx } else { 1.0 };
        let rho = family.residual_scale();
        let velocity = family.velocity_dependent();
        let start: Vec<C> = (0..n)
            .map(|i| {
                C::new(
                    1.0 + i as f64 / n as f64,
                    if i % 2 == 0 { 0.5 } else { -0.5 },
                )
            })
            .collect();
        let norm = start.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let unit: Vec<C> = start.iter().map(|z| z / norm).collect();
        let ns = NeimarkSacker {
            family,
            len: n,
            sx,
            so: options.omega.1 - options.omega.0,
            sp: options.parameter.1 - options.parameter.0,
            rho,
            velocity,
            b: unit.clone(),
            c: unit,
            border: LuWorkspace::new(2 * (n + 1)),
            rhs: vec![0.0; 2 * (n + 1)],
            sol: vec![0.0; 2 * (n + 1)],
            v: vec![C::new(0.0, 0.0); n + 1],
            w: vec![C::new(0.0, 0.0); n + 1],
            row: vec![C::new(0.0, 0.0); n],
            x: vec![0.0; n],
            xp: vec![0.0; n],
            end0: Matrices::new(n),
            end1: Matrices::new(n),
            plus: Matrices::new(n),
            minus: Matrices::new(n),
        };
        let mut y: Vec<f64> = x.iter().map(|v| v / sx).collect();
        y.push(omega / ns.so);
        y.push(p / ns.sp);
        y.push(kappa / ns.so);
        (ns, y)
    }
}

impl Augmented for NeimarkSacker<'_, '_> {
    fn unknowns(&self) -> usize {
        self.len + 3
    }

    fn evaluate(&mut self, y: &[f64], f: &mut [f64], df: &mut [f64]) -> Result<(), EngineError> {
        let (n, m) = (self.len, self.len + 3);
        let (omega, p, kappa) = self.unpack(y);
        if !(omega > 0.0 && p.is_finite() && kappa.is_finite()) {
            return Err(EngineError::Diverged("locus left Omega > 0".into()));
        }
        self.ends(omega);
        let g = self.bordered(p, kappa)?;
        let (cx, co, cp) = (self.sx / self.rho, self.so / self.rho, self.sp / self.rho);
        df.fill(0.0);
        for i in 0..n {
            let (a, b) = (&self.end0, &self.end1);
            f[i] = (a.r[i] + p * (b.r[i] - a.r[i])) / self.rho;
            for j in 0..n {
                df[i * m + j] = self.at(i * n + j, p).0 * cx;
            }
            df[i * m + n] = (a.jo[i] + p * (b.jo[i] - a.jo[i])) * co;
            df[i * m + n + 1] = (b.r[i] - a.r[i]) * cp;
        }
        f[n] = g.re;
        f[n + 1] = g.im;
        let put = |df: &mut [f64], col: usize, z: C| {
            df[n * m + col] = z.re;
            df[(n + 1) * m + col] = z.im;
        };
        // ∂/∂p: everything is affine in p.
        let (e0, e1) = (&self.end0, &self.end1);
        let dp = self.form(&e1.j, &e0.j) - kappa * kappa * self.form(&e1.d2, &e0.d2)
            + C::i() * kappa * self.form(&e1.d1, &e0.d1);
        put(df, n + 1, -dp * cx * self.sp);
        // ∂/∂κ: −2κ Δ2 + i Δ1.
        let mut dk = C::new(0.0, 0.0);
        for i in 0..n {
            let mut row = C::new(0.0, 0.0);
            for l in 0..n {
                let (_, d1, d2) = self.at(i * n + l, p);
                row += self.v[l] * C::new(-2.0 * kappa * d2, d1);
            }
            dk += self.w[i] * row;
        }
        put(df, n + 2, -dk * cx * self.so);
        // ∂/∂Ω by central differences of J, Δ1 and Δ2.
        let h = FD_STEP * omega;
        self.family
            .evaluate(&self.x, omega + h, p, &mut self.plus, true);
        self.family
            .evaluate(&self.x, omega - h, p, &mut self.minus, true);
        put(df, n, -self.difference(kappa, h) * cx * self.so);
        // ∂/∂z_X, J part: Σ_i w_i (D_v J)_ik with D_v J = D_{Re v} J + i D_{Im v} J.
        let mut row = std::mem::take(&mut self.row);
        row.fill(C::new(0.0, 0.0));
        for part in 0..2 {
            for sign in [1.0, -1.0] {
                for i in 0..n {
                    let d = if part == 0 {
                        self.v[i].re
                    } else {
                        self.v[i].im
                    };
                    self.xp[i] = self.x[i] + sign * FD_STEP * self.sx * d;
                }
                let out = if sign > 0.0 {
                    &mut self.plus
                } else {
                    &mut self.minus
                };
                self.family.evaluate(&self.xp, omega, p, out, false);
            }
            let unit = if part == 0 { C::new(1.0, 0.0) } else { C::i() };
            for (k, r) in row.iter_mut().enumerate() {
                let mut q = C::new(0.0, 0.0);
                for i in 0..n {
                    q += self.w[i] * (self.plus.j[i * n + k] - self.minus.j[i * n + k]);
                }
                *r += unit * q / (2.0 * FD_STEP);
            }
        }
        // Δ1 part, iκ wᵀ (∂Δ1/∂z_k) v, for force laws that may depend on q'.
        if self.velocity {
            for (k, r) in row.iter_mut().enumerate() {
                for sign in [1.0, -1.0] {
                    self.xp.copy_from_slice(&self.x);
                    self.xp[k] += sign * FD_STEP * self.sx;
                    let out = if sign > 0.0 {
                        &mut self.plus
                    } else {
                        &mut self.minus
                    };
                    self.family.evaluate(&self.xp, omega, p, out, true);
                }
                *r += C::i() * kappa * self.form(&self.plus.d1, &self.minus.d1) / (2.0 * FD_STEP);
            }
        }
        for (k, r) in row.iter().enumerate() {
            df[n * m + k] = -r.re * cx;
            df[(n + 1) * m + k] = -r.im * cx;
        }
        self.row = row;
        Ok(())
    }

    fn accept(&mut self, y: &[f64]) -> Result<(), EngineError> {
        let (omega, p, kappa) = self.unpack(y);
        self.ends(omega);
        self.bordered(p, kappa)?;
        let n = self.len;
        let nv = self.v[..n].iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let nw = self.w[..n].iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        if !(nv.is_finite() && nv > 0.0 && nw.is_finite() && nw > 0.0) {
            return Err(EngineError::Singular(
                "no null vector at the Neimark-Sacker point".into(),
            ));
        }
        for i in 0..n {
            self.c[i] = self.v[i] / nv;
            self.b[i] = self.w[i].conj() / nw;
        }
        Ok(())
    }

    fn unscale(&self, y: &[f64]) -> (f64, f64, Vec<f64>) {
        (
            self.so * y[self.len],
            self.sp * y[self.len + 1],
            y[..self.len].iter().map(|v| v * self.sx).collect(),
        )
    }

    fn parameter_index(&self) -> usize {
        self.len + 1
    }

    fn scales(&self) -> (f64, f64) {
        (self.so, self.sp)
    }

    fn degenerate(&self, y: &[f64]) -> bool {
        let n = self.len;
        y[n + 2] <= KAPPA_END * y[n]
    }
}

/// `κ` of a located Neimark-Sacker point: the angle of its critical multiplier
/// `e^{iκT}` with positive imaginary part, times `Ω / 2π`.
pub fn critical_frequency(b: &Bifurcation) -> Option<f64> {
    b.critical_multipliers
        .iter()
        .filter(|m| m.im > 0.0)
        .map(|m| m.arg() * b.omega / std::f64::consts::TAU)
        .find(|&k| k > KAPPA_END * b.omega)
}

/// The Neimark-Sacker locus of `family` through the Neimark-Sacker point `(x, Ω)` at
/// parameter `p` whose critical Floquet exponents are `±iκ` (`κ` from
/// [`critical_frequency`]), continued in `(Ω, p)` within `options`' ranges.
pub fn neimark_sacker_locus(
    family: &mut Family<'_>,
    x: &[f64],
    omega: f64,
    p: f64,
    kappa: f64,
    options: LocusOptions,
) -> Result<Locus, EngineError> {
    check_start(family, x, omega, p, &options)?;
    if !(kappa > KAPPA_END * omega && kappa.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "kappa: a Neimark-Sacker point needs 0 < kappa, got {kappa:e}"
        )));
    }
    let (ns, y) = NeimarkSacker::new(family, x, omega, p, kappa, &options);
    let mut tracer = Tracer::new(ns, options);
    tracer.from_guess(&y, "Neimark-Sacker point")
}

//! The Neimark-Sacker locus: `R(X, Ω, s) = 0` with a complex pair of Floquet exponents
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
//! two real equations (`Re g = Im g = 0`) for the two extra unknowns `s` and `κ`, which
//! leaves a curve. The bordered system is solved in its real form (`[[A, −B], [B, A]]` for
//! `A + iB`). Derivatives are `∂g/∂z = −wᵀ (∂Q̂/∂z) v`, with `w` from `Q̂ᵀ`: the `X`-row
//! uses the symmetry of the second derivatives of `R` as for folds
//! ([`super::fold_locus`]), a derivative of `∂R/∂X` along `Re v` and along `Im v`; `Δ1`
//! depends on `X` only through velocity-dependent forces, whose contribution is taken by
//! central differences column by column (only when the system has custom force laws,
//! which may depend on `q'`); `∂/∂Ω` by central differences, `∂/∂s` exactly (all affine in
//! `s`), `∂/∂κ` exactly. The locus ends where `κ` reaches 0: the two multipliers meet at
//! `+1` (a point of the fold locus).

use num_complex::Complex;

use super::{residual_scale, Augmented, Locus, LocusOptions, Tracer};
use crate::hb::HarmonicBalance;
use crate::linalg::LuWorkspace;
use crate::stability::hill;
use crate::system::NonlinearElement;
use crate::EngineError;

type C = Complex<f64>;

/// Relative step of the central differences.
const FD_STEP: f64 = 1e-4;

/// `κ / Ω` below which the locus has reached the fold locus.
const KAPPA_END: f64 = 1e-3;

/// Real `len × len` matrices of one evaluation point.
struct Matrices {
    r: Vec<f64>,
    jo: Vec<f64>,
    j: Vec<f64>,
    d1: Vec<f64>,
}

impl Matrices {
    fn new(n: usize) -> Self {
        Self {
            r: vec![0.0; n],
            jo: vec![0.0; n],
            j: vec![0.0; n * n],
            d1: vec![0.0; n * n],
        }
    }
}

struct NeimarkSacker<'h, 'a> {
    hb: &'h mut HarmonicBalance<'a>,
    len: usize,
    sx: f64,
    so: f64,
    ss: f64,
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
    d2: Vec<f64>,
    scale0: Matrices,
    scale1: Matrices,
    plus: Matrices,
    minus: Matrices,
}

impl NeimarkSacker<'_, '_> {
    fn unpack(&mut self, y: &[f64]) -> (f64, f64, f64) {
        for i in 0..self.len {
            self.x[i] = self.sx * y[i];
        }
        let n = self.len;
        (self.so * y[n], self.ss * y[n + 1], self.so * y[n + 2])
    }

    /// Residual, Jacobian and `Δ1` at `(x, Ω)` and the current scale into `m`.
    fn matrices_at(
        hb: &mut HarmonicBalance<'_>,
        x: &[f64],
        omega: f64,
        m: &mut Matrices,
        d2: &mut [f64],
    ) {
        hb.residual_jacobian(x, omega, &mut m.r, &mut m.j, &mut m.jo);
        hb.hill_matrices(omega, &mut m.d1, d2);
    }

    /// The parts at scale 0 and 1 (everything is affine in `s`).
    fn affine_parts(&mut self, omega: f64) {
        self.hb.set_nonlinear_scale(0.0);
        Self::matrices_at(self.hb, &self.x, omega, &mut self.scale0, &mut self.d2);
        self.hb.set_nonlinear_scale(1.0);
        Self::matrices_at(self.hb, &self.x, omega, &mut self.scale1, &mut self.d2);
    }

    /// Entry `k` of `J` and `Δ1` at scale `s`.
    fn at_scale(&self, k: usize, s: f64) -> (f64, f64) {
        let (a, b) = (&self.scale0, &self.scale1);
        (
            a.j[k] + s * (b.j[k] - a.j[k]),
            a.d1[k] + s * (b.d1[k] - a.d1[k]),
        )
    }

    /// Factors the real form of the bordered matrix of `Q̂(κ)` at scale `s` and solves for
    /// `v` and `w`; returns `g`.
    fn bordered(&mut self, s: f64, kappa: f64) -> Result<C, EngineError> {
        let n = self.len;
        let big = n + 1;
        let dim = 2 * big;
        let cx = self.sx / self.rho;
        {
            let a = self.border.matrix_mut();
            a.fill(0.0);
            let mut put = |i: usize, j: usize, z: C| {
                a[i * dim + j] = z.re;
                a[i * dim + big + j] = -z.im;
                a[(big + i) * dim + j] = z.im;
                a[(big + i) * dim + big + j] = z.re;
            };
            for i in 0..n {
                for j in 0..n {
                    let k = i * n + j;
                    let (p, q) = (&self.scale0, &self.scale1);
                    let jv = p.j[k] + s * (q.j[k] - p.j[k]);
                    let d1 = p.d1[k] + s * (q.d1[k] - p.d1[k]);
                    put(
                        i,
                        j,
                        C::new(jv - kappa * kappa * self.d2[k], kappa * d1) * cx,
                    );
                }
                put(i, n, self.b[i]);
                put(n, i, self.c[i].conj());
            }
        }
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
}

impl Augmented for NeimarkSacker<'_, '_> {
    fn unknowns(&self) -> usize {
        self.len + 3
    }

    fn evaluate(&mut self, y: &[f64], f: &mut [f64], df: &mut [f64]) -> Result<(), EngineError> {
        let (n, m) = (self.len, self.len + 3);
        let (omega, s, kappa) = self.unpack(y);
        if !(omega > 0.0 && s.is_finite() && kappa.is_finite()) {
            return Err(EngineError::Diverged("locus left Omega > 0".into()));
        }
        self.affine_parts(omega);
        let g = self.bordered(s, kappa)?;
        let (cx, co, cs) = (self.sx / self.rho, self.so / self.rho, self.ss / self.rho);
        df.fill(0.0);
        for i in 0..n {
            let (a, b) = (&self.scale0, &self.scale1);
            let nl = b.r[i] - a.r[i];
            f[i] = (a.r[i] + s * nl) / self.rho;
            for j in 0..n {
                df[i * m + j] = self.at_scale(i * n + j, s).0 * cx;
            }
            df[i * m + n] = (a.jo[i] + s * (b.jo[i] - a.jo[i])) * co;
            df[i * m + n + 1] = nl * cs;
        }
        f[n] = g.re;
        f[n + 1] = g.im;
        let mut put = |col: usize, z: C| {
            df[n * m + col] = z.re;
            df[(n + 1) * m + col] = z.im;
        };
        // ∂/∂s: (J1 − J0) + iκ (Δ1,1 − Δ1,0).
        let ds = self.form(&self.scale1.j, &self.scale0.j)
            + C::i() * kappa * self.form(&self.scale1.d1, &self.scale0.d1);
        put(n + 1, -ds * cx * self.ss);
        // ∂/∂κ: −2κ Δ2 + i Δ1.
        let mut dk = C::new(0.0, 0.0);
        for i in 0..n {
            let mut row = C::new(0.0, 0.0);
            for l in 0..n {
                let (_, d1) = self.at_scale(i * n + l, s);
                row += self.v[l] * C::new(-2.0 * kappa * self.d2[i * n + l], d1);
            }
            dk += self.w[i] * row;
        }
        put(n + 2, -dk * cx * self.so);
        self.hb.set_nonlinear_scale(s);
        // ∂/∂Ω by central differences of J and Δ1.
        let h = FD_STEP * omega;
        Self::matrices_at(self.hb, &self.x, omega + h, &mut self.plus, &mut self.d2);
        Self::matrices_at(self.hb, &self.x, omega - h, &mut self.minus, &mut self.d2);
        let dw = (self.form(&self.plus.j, &self.minus.j)
            + C::i() * kappa * self.form(&self.plus.d1, &self.minus.d1))
            / (2.0 * h);
        put(n, -dw * cx * self.so);
        // ∂/∂z_X, J part: Σ_i w_i (D_v J)_ik with D_v J = D_{Re v} J + i D_{Im v} J.
        let mut row = std::mem::take(&mut self.row);
        row.fill(C::new(0.0, 0.0));
        for part in 0..2 {
            for (sign, plus) in [(1.0, true), (-1.0, false)] {
                for i in 0..n {
                    let d = if part == 0 {
                        self.v[i].re
                    } else {
                        self.v[i].im
                    };
                    self.xp[i] = self.x[i] + sign * FD_STEP * self.sx * d;
                }
                let target = if plus {
                    &mut self.plus
                } else {
                    &mut self.minus
                };
                Self::matrices_at(self.hb, &self.xp, omega, target, &mut self.d2);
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
                for (sign, plus) in [(1.0, true), (-1.0, false)] {
                    self.xp.copy_from_slice(&self.x);
                    self.xp[k] += sign * FD_STEP * self.sx;
                    let target = if plus {
                        &mut self.plus
                    } else {
                        &mut self.minus
                    };
                    Self::matrices_at(self.hb, &self.xp, omega, target, &mut self.d2);
                }
                *r += C::i() * kappa * self.form(&self.plus.d1, &self.minus.d1) / (2.0 * FD_STEP);
            }
        }
        for (k, r) in row.iter().enumerate() {
            df[n * m + k] = -r.re * cx;
            df[(n + 1) * m + k] = -r.im * cx;
        }
        self.row = row;
        self.hb.set_nonlinear_scale(1.0);
        Ok(())
    }

    fn accept(&mut self, y: &[f64]) -> Result<(), EngineError> {
        let (omega, s, kappa) = self.unpack(y);
        self.affine_parts(omega);
        self.bordered(s, kappa)?;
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
            self.ss * y[self.len + 1],
            y[..self.len].iter().map(|v| v * self.sx).collect(),
        )
    }

    fn scale_index(&self) -> usize {
        self.len + 1
    }

    fn scales(&self) -> (f64, f64) {
        (self.so, self.ss)
    }

    fn degenerate(&self, y: &[f64]) -> bool {
        let n = self.len;
        y[n + 2] <= KAPPA_END * y[n]
    }
}

/// The Neimark-Sacker locus through the Neimark-Sacker point `(x, Ω)` of `hb`'s system at
/// nonlinear scale `s = 1` (e.g. a located [`crate::bifurcation::Bifurcation`] of that
/// kind), continued in `(Ω, s)` within `options`' ranges. `κ` starts from the Hill
/// exponent nearest the imaginary axis with `0 < Im λ < Ω/2`. Leaves `hb` at scale 1.
/// [`super::LocusPoint::x`] holds the coefficients; the exponent's `κ` is not reported.
pub fn neimark_sacker_locus(
    hb: &mut HarmonicBalance<'_>,
    x: &[f64],
    omega: f64,
    options: LocusOptions,
) -> Result<Locus, EngineError> {
    options.validate()?;
    let len = hb.len();
    if x.len() != len || !x.iter().all(|v| v.is_finite()) || !(omega > 0.0) {
        return Err(EngineError::InvalidInput(format!(
            "Neimark-Sacker start: need {len} finite coefficients and Omega > 0"
        )));
    }
    if !(options.scale.0 <= 1.0 && 1.0 <= options.scale.1) {
        return Err(EngineError::InvalidInput(
            "scale: the range must contain the start's scale 1".into(),
        ));
    }
    hb.set_nonlinear_scale(1.0);
    let floquet = hill(hb, x, omega)?;
    let kappa = floquet
        .exponents
        .iter()
        .filter(|l| l.im > KAPPA_END * omega && l.im < 0.5 * omega * (1.0 - KAPPA_END))
        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
        .map(|l| l.im)
        .ok_or_else(|| {
            EngineError::InvalidInput(format!(
                "no complex Floquet pair at Omega = {omega:e} (is it a Neimark-Sacker point?)"
            ))
        })?;
    let sx = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sx = if sx > 0.0 { sx } else { 1.0 };
    let rho = residual_scale(hb);
    let velocity = hb
        .system()
        .nonlinear()
        .iter()
        .any(|e| matches!(e, NonlinearElement::Custom(_)));
    let n = len;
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
        hb,
        len,
        sx,
        so: options.omega.1 - options.omega.0,
        ss: options.scale.1 - options.scale.0,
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
        d2: vec![0.0; n * n],
        scale0: Matrices::new(n),
        scale1: Matrices::new(n),
        plus: Matrices::new(n),
        minus: Matrices::new(n),
    };
    let mut y: Vec<f64> = x.iter().map(|v| v / sx).collect();
    y.push(omega / ns.so);
    y.push(1.0 / ns.ss);
    y.push(kappa / ns.so);
    let mut tracer = Tracer::new(ns, options);
    let result = (|| {
        for _ in 0..3 {
            tracer.system.accept(&y)?;
        }
        let mut fix_s = vec![0.0; n + 3];
        fix_s[n + 1] = 1.0;
        let (y0, _) = tracer.correct(&y, &fix_s, 0.0).map_err(|_| {
            EngineError::Diverged(format!(
                "no Neimark-Sacker point near the start at Omega = {omega:e}"
            ))
        })?;
        tracer.system.accept(&y0)?;
        tracer.run(y0, &fix_s)
    })();
    tracer.system.hb.set_nonlinear_scale(1.0);
    result
}

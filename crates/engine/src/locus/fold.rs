//! The fold locus: `R(X, Ω, s) = 0` with the minimally augmented fold condition
//! `g(X, Ω, s) = 0`, where `g` is the last component of the solution of the bordered system
//!
//! ```text
//! [ Ĵ   b ] [v]   [0]
//! [ cᵀ  0 ] [g] = [1],      Ĵ = ∂R/∂X · σ_X / ρ,
//! ```
//!
//! which vanishes exactly where `∂R/∂X` is singular (Govaerts 2000, §4.3). Its derivatives
//! are `∂g/∂z = −wᵀ (∂Ĵ/∂z) v` with `w` from the transposed system. The second derivatives
//! of `R` enter only through directional derivatives of the Jacobian: since
//! `∂J_il/∂X_k = ∂J_ik/∂X_l`, the row `wᵀ (∂J/∂X_k) v` over all `k` is `wᵀ D_v J`, one
//! derivative of `J` along `v`, taken by central differences (exact up to rounding for
//! cubic forces, whose Jacobian is quadratic in `X`); `∂J/∂Ω` likewise; `∂R/∂s` and
//! `∂J/∂s` are exact (`R` is affine in `s`). `b` and `c` are the left and right null
//! vectors at the previous point.

use super::{residual_scale, Augmented, Locus, LocusOptions, Tracer};
use crate::hb::HarmonicBalance;
use crate::linalg::LuWorkspace;
use crate::EngineError;

/// Relative step of the central differences of the Jacobian.
const FD_STEP: f64 = 1e-4;

struct Fold<'h, 'a> {
    hb: &'h mut HarmonicBalance<'a>,
    len: usize,
    /// `σ_X, σ_Ω, σ_s, ρ`.
    sx: f64,
    so: f64,
    ss: f64,
    rho: f64,
    b: Vec<f64>,
    c: Vec<f64>,
    border: LuWorkspace,
    v: Vec<f64>,
    w: Vec<f64>,
    unit: Vec<f64>,
    x: Vec<f64>,
    xp: Vec<f64>,
    r0: Vec<f64>,
    r1: Vec<f64>,
    rt: Vec<f64>,
    jo0: Vec<f64>,
    jo1: Vec<f64>,
    jot: Vec<f64>,
    j0: Vec<f64>,
    j1: Vec<f64>,
    jp: Vec<f64>,
    jm: Vec<f64>,
}

impl Fold<'_, '_> {
    /// Splits scaled `y` into `x` (original units), `Ω`, `s`.
    fn unpack(&mut self, y: &[f64]) -> (f64, f64) {
        for i in 0..self.len {
            self.x[i] = self.sx * y[i];
        }
        (self.so * y[self.len], self.ss * y[self.len + 1])
    }

    /// Factors the bordered matrix of `Ĵ = (j0 + s (j1 − j0)) σ_X / ρ` and solves for `v`,
    /// `w`; returns `g`.
    fn bordered(&mut self, s: f64) -> Result<f64, EngineError> {
        let (n, m) = (self.len, self.len + 1);
        let cx = self.sx / self.rho;
        let a = self.border.matrix_mut();
        for i in 0..n {
            for j in 0..n {
                let k = i * n + j;
                a[i * m + j] = (self.j0[k] + s * (self.j1[k] - self.j0[k])) * cx;
            }
            a[i * m + n] = self.b[i];
            a[n * m + i] = self.c[i];
        }
        a[n * m + n] = 0.0;
        self.border.factor()?;
        self.unit.fill(0.0);
        self.unit[n] = 1.0;
        self.border.solve(&self.unit, &mut self.v);
        self.border.solve_transposed(&self.unit, &mut self.w);
        Ok(self.v[n])
    }

    /// Residual and Jacobian at scale 0 and 1 (`R` and `J` are affine in `s`).
    fn affine_parts(&mut self, omega: f64) {
        self.hb.set_nonlinear_scale(0.0);
        self.hb
            .residual_jacobian(&self.x, omega, &mut self.r0, &mut self.j0, &mut self.jo0);
        self.hb.set_nonlinear_scale(1.0);
        self.hb
            .residual_jacobian(&self.x, omega, &mut self.r1, &mut self.j1, &mut self.jo1);
    }

    /// `wᵀ (jp − jm) v / (2 h)` for Jacobians in `jp`, `jm`.
    fn quadratic_form(&self, h: f64) -> f64 {
        let n = self.len;
        let mut q = 0.0;
        for i in 0..n {
            let mut row = 0.0;
            for l in 0..n {
                row += (self.jp[i * n + l] - self.jm[i * n + l]) * self.v[l];
            }
            q += self.w[i] * row;
        }
        q / (2.0 * h)
    }

    /// Jacobians at `x ± h d` (or at `Ω ± h` when `d` is `None`) into `jp`, `jm`, at the
    /// current scale.
    fn jacobians_around(&mut self, omega: f64, h: f64, along_v: bool) {
        for (sign, plus) in [(1.0, true), (-1.0, false)] {
            let mut w = omega;
            if along_v {
                for i in 0..self.len {
                    self.xp[i] = self.x[i] + sign * h * self.sx * self.v[i];
                }
            } else {
                self.xp.copy_from_slice(&self.x);
                w += sign * h;
            }
            let j = if plus { &mut self.jp } else { &mut self.jm };
            self.hb
                .residual_jacobian(&self.xp, w, &mut self.rt, j, &mut self.jot);
        }
    }
}

impl Augmented for Fold<'_, '_> {
    fn unknowns(&self) -> usize {
        self.len + 2
    }

    fn evaluate(&mut self, y: &[f64], f: &mut [f64], df: &mut [f64]) -> Result<(), EngineError> {
        let (n, m) = (self.len, self.len + 2);
        let (omega, s) = self.unpack(y);
        if !(omega > 0.0 && s.is_finite()) {
            return Err(EngineError::Diverged("locus left Omega > 0".into()));
        }
        self.affine_parts(omega);
        let g = self.bordered(s)?;
        let (cx, co, cs) = (self.sx / self.rho, self.so / self.rho, self.ss / self.rho);
        for i in 0..n {
            let nl = self.r1[i] - self.r0[i];
            f[i] = (self.r0[i] + s * nl) / self.rho;
            for j in 0..n {
                let k = i * n + j;
                df[i * m + j] = (self.j0[k] + s * (self.j1[k] - self.j0[k])) * cx;
            }
            df[i * m + n] = (self.jo0[i] + s * (self.jo1[i] - self.jo0[i])) * co;
            df[i * m + n + 1] = nl * cs;
        }
        f[n] = g;
        let row = &mut df[n * m..];
        // ∂g/∂s: J is affine in s, ∂J/∂s = j1 − j0.
        let mut qs = 0.0;
        for i in 0..n {
            let mut r = 0.0;
            for l in 0..n {
                r += (self.j1[i * n + l] - self.j0[i * n + l]) * self.v[l];
            }
            qs += self.w[i] * r;
        }
        row[n + 1] = -cx * cs * self.rho * qs;
        self.hb.set_nonlinear_scale(s);
        // ∂g/∂z_X = −(σ_X/ρ) wᵀ D_v J (derivative of J along σ_X v per unit of z).
        self.jacobians_around(omega, FD_STEP, true);
        for k in 0..n {
            let mut q = 0.0;
            for i in 0..n {
                q += self.w[i] * (self.jp[i * n + k] - self.jm[i * n + k]);
            }
            df[n * m + k] = -cx * q / (2.0 * FD_STEP);
        }
        // ∂g/∂z_Ω = −(σ_X/ρ) σ_Ω wᵀ (∂J/∂Ω) v.
        let h = FD_STEP * omega;
        self.jacobians_around(omega, h, false);
        df[n * m + n] = -cx * self.so * self.quadratic_form(h);
        self.hb.set_nonlinear_scale(1.0);
        Ok(())
    }

    fn accept(&mut self, y: &[f64]) -> Result<(), EngineError> {
        let (omega, s) = self.unpack(y);
        self.affine_parts(omega);
        self.bordered(s)?;
        let n = self.len;
        for (dst, src) in [(&mut self.c, &self.v), (&mut self.b, &self.w)] {
            let norm = src[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(EngineError::Singular("no null vector at the fold".into()));
            }
            for i in 0..n {
                dst[i] = src[i] / norm;
            }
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
}

/// The fold locus through the fold point `(x, Ω)` of `hb`'s system at nonlinear scale `s =
/// 1` (e.g. a located [`crate::bifurcation::Bifurcation`] of kind fold), continued in
/// `(Ω, s)` within `options`' ranges. The start is first corrected onto the fold at `s =
/// 1`. Leaves `hb` at scale 1.
pub fn fold_locus(
    hb: &mut HarmonicBalance<'_>,
    x: &[f64],
    omega: f64,
    options: LocusOptions,
) -> Result<Locus, EngineError> {
    options.validate()?;
    let len = hb.len();
    if x.len() != len || !x.iter().all(|v| v.is_finite()) || !(omega > 0.0) {
        return Err(EngineError::InvalidInput(format!(
            "fold start: need {len} finite coefficients and Omega > 0"
        )));
    }
    if !(options.scale.0 <= 1.0 && 1.0 <= options.scale.1) {
        return Err(EngineError::InvalidInput(
            "scale: the range must contain the start's scale 1".into(),
        ));
    }
    let sx = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sx = if sx > 0.0 { sx } else { 1.0 };
    let rho = residual_scale(hb);
    let n = len;
    // Alternating-sign start for the bordering vectors, refined below by inverse iteration
    // (each bordered solve is one step of it).
    let start_vector: Vec<f64> = (0..n)
        .map(|i| (1.0 + i as f64 / n as f64) * if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let norm = start_vector.iter().map(|v| v * v).sum::<f64>().sqrt();
    let unit: Vec<f64> = start_vector.iter().map(|v| v / norm).collect();
    let fold = Fold {
        hb,
        len,
        sx,
        so: options.omega.1 - options.omega.0,
        ss: options.scale.1 - options.scale.0,
        rho,
        b: unit.clone(),
        c: unit,
        border: LuWorkspace::new(n + 1),
        v: vec![0.0; n + 1],
        w: vec![0.0; n + 1],
        unit: vec![0.0; n + 1],
        x: vec![0.0; n],
        xp: vec![0.0; n],
        r0: vec![0.0; n],
        r1: vec![0.0; n],
        rt: vec![0.0; n],
        jo0: vec![0.0; n],
        jo1: vec![0.0; n],
        jot: vec![0.0; n],
        j0: vec![0.0; n * n],
        j1: vec![0.0; n * n],
        jp: vec![0.0; n * n],
        jm: vec![0.0; n * n],
    };
    let mut y: Vec<f64> = x.iter().map(|v| v / sx).collect();
    y.push(omega / fold.so);
    y.push(1.0 / fold.ss);
    let mut tracer = Tracer::new(fold, options);
    let result = (|| {
        for _ in 0..3 {
            tracer.system.accept(&y)?;
        }
        // Onto the fold at s = 1: the arclength row fixes s.
        let mut fix_s = vec![0.0; n + 2];
        fix_s[n + 1] = 1.0;
        let (y0, _) = tracer.correct(&y, &fix_s, 0.0).map_err(|_| {
            EngineError::Diverged(format!(
                "no fold near the start at Omega = {omega:e} (is it a located fold?)"
            ))
        })?;
        tracer.system.accept(&y0)?;
        tracer.run(y0, &fix_s)
    })();
    tracer.system.hb.set_nonlinear_scale(1.0);
    result
}

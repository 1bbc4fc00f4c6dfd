//! The fold locus: `R(X, Ω, p) = 0` with the minimally augmented fold condition
//! `g(X, Ω, p) = 0`, where `g` is the last component of the solution of the bordered system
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
//! cubic forces, whose Jacobian is quadratic in `X`); `∂J/∂Ω` likewise; `∂R/∂p` and
//! `∂J/∂p` are exact (the [`Family`] is affine in `p`). `b` and `c` are the left and right
//! null vectors at the previous point.

use super::family::{Family, Matrices};
use super::{check_start, Augmented, Locus, LocusOptions, Tracer};
use crate::linalg::LuWorkspace;
use crate::EngineError;

/// Relative step of the central differences of the Jacobian.
const FD_STEP: f64 = 1e-4;

pub(super) struct Fold<'f, 'a> {
    family: &'f mut Family<'a>,
    len: usize,
    /// `σ_X, σ_Ω, σ_p, ρ`.
    sx: f64,
    so: f64,
    sp: f64,
    rho: f64,
    b: Vec<f64>,
    c: Vec<f64>,
    border: LuWorkspace,
    v: Vec<f64>,
    w: Vec<f64>,
    unit: Vec<f64>,
    x: Vec<f64>,
    xp: Vec<f64>,
    /// The family at `p = 0` and `p = 1`, and central-difference points.
    end0: Matrices,
    end1: Matrices,
    plus: Matrices,
    minus: Matrices,
}

impl Fold<'_, '_> {
    /// Splits scaled `y` into `x` (original units), `Ω`, `p`.
    fn unpack(&mut self, y: &[f64]) -> (f64, f64) {
        for i in 0..self.len {
            self.x[i] = self.sx * y[i];
        }
        (self.so * y[self.len], self.sp * y[self.len + 1])
    }

    /// Both ends of the family at `(x, Ω)`.
    fn ends(&mut self, omega: f64) {
        self.family
            .evaluate(&self.x, omega, 0.0, &mut self.end0, false);
        self.family
            .evaluate(&self.x, omega, 1.0, &mut self.end1, false);
    }

    /// Entry `k` of `J` at `p`.
    fn j_at(&self, k: usize, p: f64) -> f64 {
        self.end0.j[k] + p * (self.end1.j[k] - self.end0.j[k])
    }

    /// Factors the bordered matrix of `Ĵ(p)` and solves for `v`, `w`; returns `g`.
    fn bordered(&mut self, p: f64) -> Result<f64, EngineError> {
        let (n, m) = (self.len, self.len + 1);
        let cx = self.sx / self.rho;
        for i in 0..n {
            for j in 0..n {
                let e = self.j_at(i * n + j, p) * cx;
                self.border.matrix_mut()[i * m + j] = e;
            }
        }
        let a = self.border.matrix_mut();
        for i in 0..n {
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

    /// `wᵀ (P − M) v` for the Jacobians of `plus` and `minus`.
    fn form(&self) -> f64 {
        let n = self.len;
        let mut q = 0.0;
        for i in 0..n {
            let mut row = 0.0;
            for l in 0..n {
                row += (self.plus.j[i * n + l] - self.minus.j[i * n + l]) * self.v[l];
            }
            q += self.w[i] * row;
        }
        q
    }

    /// The family at `x ± h σ_X v` (`along_v`) or at `Ω ± h`, parameter `p`, into `plus`
    /// and `minus`.
    fn around(&mut self, omega: f64, p: f64, h: f64, along_v: bool) {
        for sign in [1.0, -1.0] {
            let mut w = omega;
            if along_v {
                for i in 0..self.len {
                    self.xp[i] = self.x[i] + sign * h * self.sx * self.v[i];
                }
            } else {
                self.xp.copy_from_slice(&self.x);
                w += sign * h;
            }
            let out = if sign > 0.0 {
                &mut self.plus
            } else {
                &mut self.minus
            };
            self.family.evaluate(&self.xp, w, p, out, false);
        }
    }
}

impl<'f, 'a> Fold<'f, 'a> {
    /// The fold system with generic bordering vectors, and the start `(x, Ω, p)` in its
    /// scaled unknowns.
    pub(super) fn new(
        family: &'f mut Family<'a>,
        x: &[f64],
        omega: f64,
        p: f64,
        options: &LocusOptions,
    ) -> (Self, Vec<f64>) {
        let n = family.len();
        let sx = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let sx = if sx > 0.0 { sx } else { 1.0 };
        let rho = family.residual_scale();
        // Alternating-sign start for the bordering vectors, refined by inverse iteration
        // (each bordered solve is one step of it).
        let start_vector: Vec<f64> = (0..n)
            .map(|i| (1.0 + i as f64 / n as f64) * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let norm = start_vector.iter().map(|v| v * v).sum::<f64>().sqrt();
        let unit: Vec<f64> = start_vector.iter().map(|v| v / norm).collect();
        let fold = Fold {
            family,
            len: n,
            sx,
            so: options.omega.1 - options.omega.0,
            sp: options.parameter.1 - options.parameter.0,
            rho,
            b: unit.clone(),
            c: unit,
            border: LuWorkspace::new(n + 1),
            v: vec![0.0; n + 1],
            w: vec![0.0; n + 1],
            unit: vec![0.0; n + 1],
            x: vec![0.0; n],
            xp: vec![0.0; n],
            end0: Matrices::new(n),
            end1: Matrices::new(n),
            plus: Matrices::new(n),
            minus: Matrices::new(n),
        };
        let mut y: Vec<f64> = x.iter().map(|v| v / sx).collect();
        y.push(omega / fold.so);
        y.push(p / fold.sp);
        (fold, y)
    }
}

impl Augmented for Fold<'_, '_> {
    fn unknowns(&self) -> usize {
        self.len + 2
    }

    fn evaluate(&mut self, y: &[f64], f: &mut [f64], df: &mut [f64]) -> Result<(), EngineError> {
        let (n, m) = (self.len, self.len + 2);
        let (omega, p) = self.unpack(y);
        if !(omega > 0.0 && p.is_finite()) {
            return Err(EngineError::Diverged("locus left Omega > 0".into()));
        }
        self.ends(omega);
        let g = self.bordered(p)?;
        let (cx, co, cp) = (self.sx / self.rho, self.so / self.rho, self.sp / self.rho);
        for i in 0..n {
            let (a, b) = (&self.end0, &self.end1);
            f[i] = (a.r[i] + p * (b.r[i] - a.r[i])) / self.rho;
            for j in 0..n {
                df[i * m + j] = self.j_at(i * n + j, p) * cx;
            }
            df[i * m + n] = (a.jo[i] + p * (b.jo[i] - a.jo[i])) * co;
            df[i * m + n + 1] = (b.r[i] - a.r[i]) * cp;
        }
        f[n] = g;
        // ∂g/∂p: J is affine in p, ∂J/∂p = J₁ − J₀.
        let mut qp = 0.0;
        for i in 0..n {
            let mut r = 0.0;
            for l in 0..n {
                r += (self.end1.j[i * n + l] - self.end0.j[i * n + l]) * self.v[l];
            }
            qp += self.w[i] * r;
        }
        df[n * m + n + 1] = -cx * self.sp * qp;
        // ∂g/∂z_X = −(σ_X/ρ) wᵀ D_v J (derivative of J along σ_X v per unit of z).
        self.around(omega, p, FD_STEP, true);
        for k in 0..n {
            let mut q = 0.0;
            for i in 0..n {
                q += self.w[i] * (self.plus.j[i * n + k] - self.minus.j[i * n + k]);
            }
            df[n * m + k] = -cx * q / (2.0 * FD_STEP);
        }
        // ∂g/∂z_Ω = −(σ_X/ρ) σ_Ω wᵀ (∂J/∂Ω) v.
        let h = FD_STEP * omega;
        self.around(omega, p, h, false);
        df[n * m + n] = -cx * self.so * self.form() / (2.0 * h);
        Ok(())
    }

    fn accept(&mut self, y: &[f64]) -> Result<(), EngineError> {
        let (omega, p) = self.unpack(y);
        self.ends(omega);
        self.bordered(p)?;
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
}

/// The fold locus of `family` through the fold point `(x, Ω)` at parameter `p` (e.g. a
/// located [`crate::bifurcation::Bifurcation`] of kind fold of the system at `p`),
/// continued in `(Ω, p)` within `options`' ranges. The start is first corrected onto the
/// fold at that `p`.
pub fn fold_locus(
    family: &mut Family<'_>,
    x: &[f64],
    omega: f64,
    p: f64,
    options: LocusOptions,
) -> Result<Locus, EngineError> {
    check_start(family, x, omega, p, &options)?;
    let (fold, y) = Fold::new(family, x, omega, p, &options);
    let mut tracer = Tracer::new(fold, options);
    tracer.from_guess(&y, "fold")
}

//! Stability of periodic solutions by Hill's method.
//!
//! A perturbation `e^{λt} p(t)` with `p` periodic turns the linearised equations into the
//! quadratic eigenvalue problem `(λ² Δ2 + λ Δ1 + ∂R/∂X) P = 0` on the harmonic coefficients
//! (see [`HarmonicBalance::hill_matrices`]), solved here in its first-order form
//! `[0 I; −Δ2⁻¹ J  −Δ2⁻¹ Δ1]` of size `2N(2H+1)`.
//!
//! **Selection rule.** The Hill spectrum holds each Floquet exponent `λ` of the `2N`-dim
//! first-order system together with its copies `λ + i k Ω`, `k = −H..H`; the copy shifted
//! by `k` has an eigenvector whose harmonic content is shifted by `k` harmonics, and the
//! truncation disturbs the copies with large `|k|` most. The `2N` eigenvalues whose
//! eigenvectors are the most central are kept: those with the smallest `|Σ_j j w_j| /
//! Σ_j w_j`, `w_j` the squared norm of the eigenvector's displacement coefficients of the
//! exponential harmonic `e^{ijΩt}`, `j = −H..H` (the criterion of Lazarus & Thomas 2010,
//! C. R. Mécanique 338, 510-517; the real cos/sin pair of the complex eigenvector is split
//! into `j = ±k`, so shifts `+k` and `−k` are told apart). A rule on `|Im λ|` alone (Detroux et al. 2015,
//! the paper's ref. \[37\]) fails when a mode of the linear structure lies above the
//! harmonic window (`ω_j > (H + ½) Ω`): none of its copies falls in `|Im λ| ≤ Ω/2`, and a
//! badly resolved copy of a low mode is kept in its place. One refinement: an eigenvalue
//! that is a copy `λ + ijΩ` (`j ≠ 0`) of one already kept is skipped, so each exponent
//! counts once: the real layout cannot tell the shifts `+j` and `−j` apart, and at
//! `|Im λ| = Ω/2` (a negative real multiplier) both copies are equally central.
//! The kept exponents are then shifted by multiples of `iΩ` into `[−Ω/2, Ω/2]` (the
//! multipliers `e^{λT}`, `T = 2π/Ω`, do not change).

use nalgebra::DMatrix;
use num_complex::Complex;

use super::{Floquet, STABILITY_TOLERANCE};
use crate::hb::{cos_slot, sin_slot, HarmonicBalance};
use crate::EngineError;

/// Floquet exponents of the periodic solution `X` at `Ω` by Hill's method.
pub fn hill(hb: &mut HarmonicBalance<'_>, x: &[f64], omega: f64) -> Result<Floquet, EngineError> {
    let len = hb.len();
    let mut r = vec![0.0; len];
    let mut jx = vec![0.0; len * len];
    let mut jo = vec![0.0; len];
    hb.residual_jacobian(x, omega, &mut r, &mut jx, &mut jo);
    hill_with_jacobian(hb, &jx, omega)
}

/// Hill's method with the Jacobian `∂R/∂X` given (row-major, `len × len`) instead of
/// computed by `hb` at a solution: `Δ1` and `Δ2` come from `hb` (its nonlinear damping
/// terms at the solution of the last [`HarmonicBalance::residual_jacobian`] call).
pub fn hill_with_jacobian(
    hb: &mut HarmonicBalance<'_>,
    jx: &[f64],
    omega: f64,
) -> Result<Floquet, EngineError> {
    let len = hb.len();
    let n = hb.system().dofs();
    let mut d1 = vec![0.0; len * len];
    let mut d2 = vec![0.0; len * len];
    hb.hill_matrices(omega, &mut d1, &mut d2);
    // Δ2 = I ⊗ M, so Δ2⁻¹ = I ⊗ M⁻¹ applied block by block.
    let minv = hb.system().mass_inverse();
    let slots = len / n;
    let apply_minv = |a: &[f64], out: &mut DMatrix<f64>, col0: usize| {
        for s in 0..slots {
            for i in 0..n {
                for c in 0..len {
                    let v: f64 = (0..n)
                        .map(|l| minv[(i, l)] * a[(s * n + l) * len + c])
                        .sum();
                    out[(len + s * n + i, col0 + c)] = -v;
                }
            }
        }
    };
    let mut a = DMatrix::<f64>::zeros(2 * len, 2 * len);
    for i in 0..len {
        a[(i, len + i)] = 1.0;
    }
    apply_minv(jx, &mut a, 0);
    apply_minv(&d1, &mut a, len);
    if a.iter().any(|v| !v.is_finite()) {
        return Err(EngineError::Diverged(format!(
            "non-finite Hill matrix at Omega = {omega:.6e}"
        )));
    }
    let scale = balance(&mut a);
    let diverged = |m: String| {
        EngineError::Diverged(format!(
            "Hill's stability at Omega = {omega:.6e}: {m}; skip the stability analysis or rescale the system"
        ))
    };
    let eigen = faer::linalg::solvers::Eigen::new_from_real(faer::MatRef::from_column_major_slice(
        a.as_slice(),
        2 * len,
        2 * len,
    ))
    .map_err(|e| diverged(format!("the eigenvalue iteration failed ({e:?})")))?;
    let (values, vectors) = (eigen.S().column_vector(), eigen.U());
    let mut candidates = Vec::with_capacity(2 * len);
    for e in 0..2 * len {
        let v = values[e];
        let l = Complex::new(v.re, v.im);
        if !(l.re.is_finite() && l.im.is_finite()) {
            return Err(diverged("a non-finite eigenvalue".into()));
        }
        // Weights of the displacement part's exponential harmonics `c_j`, `j = −H..H`
        // (the balancing undone, v = D v'): a cos + b sin = (a − ib)/2 e^{iθ} + (a + ib)/2 e^{−iθ}.
        let at = |slot: usize, i: usize| {
            let z = vectors[(slot * n + i, e)];
            Complex::new(z.re, z.im) * scale[slot * n + i]
        };
        let (mut total, mut moment) = (0.0, 0.0);
        for i in 0..n {
            total += at(0, i).norm_sqr();
        }
        for k in 1..slots.div_ceil(2) {
            let (mut plus, mut minus) = (0.0, 0.0);
            for i in 0..n {
                let (a, b) = (at(cos_slot(k), i), at(sin_slot(k), i));
                let ib = Complex::new(-b.im, b.re);
                plus += (a - ib).norm_sqr() / 4.0;
                minus += (a + ib).norm_sqr() / 4.0;
            }
            total += plus + minus;
            moment += k as f64 * (plus - minus);
        }
        let centre = if total > 0.0 {
            (moment / total).abs()
        } else {
            f64::MAX
        };
        candidates.push((l, centre));
    }
    let mut exponents = select(candidates, 2 * n, omega);
    for l in &mut exponents {
        l.im -= omega * (l.im / omega).round();
    }
    exponents.sort_by(|p, q| q.re.total_cmp(&p.re).then(q.im.total_cmp(&p.im)));
    let period = std::f64::consts::TAU / omega;
    let multipliers = exponents.iter().map(|l| (l * period).exp()).collect();
    let stable = exponents.iter().all(|l| l.re < STABILITY_TOLERANCE * omega);
    Ok(Floquet {
        exponents,
        multipliers,
        stable,
    })
}

/// Relative tolerance (of Ω, and of `Ω + |Re λ|` for the real parts) within which two
/// eigenvalues are copies `λ + ijΩ`, `j ≠ 0`, of one exponent (copies at different `j`
/// are disturbed differently by the truncation).
const COPY_TOLERANCE: f64 = 1e-4;

/// The `count` exponents of the Hill spectrum (eigenvalue, mean harmonic index of its
/// eigenvector) that belong to the solution: by increasing mean harmonic index (ties by
/// `|Im λ|`), skipping any eigenvalue that is a copy `λ + ijΩ` (`j ≠ 0`) of one already
/// kept (the real-form copies `λ ± ijΩ` of one exponent are equally central). At
/// `|Im λ| = Ω/2` (a real negative multiplier) the spectrum holds `σ + iΩ/2` and
/// `σ − iΩ/2`, one exponent twice; without the copy test a second such exponent could be
/// crowded out. If fewer than `count` survive (coincident exponents), the nearest copies
/// fill up.
fn select(mut all: Vec<(Complex<f64>, f64)>, count: usize, omega: f64) -> Vec<Complex<f64>> {
    all.sort_by(|p, q| {
        p.1.total_cmp(&q.1)
            .then(p.0.im.abs().total_cmp(&q.0.im.abs()))
    });
    let tol = COPY_TOLERANCE * omega;
    let is_copy = |l: &Complex<f64>, kept: &[Complex<f64>]| {
        kept.iter().any(|k| {
            let shift = ((l.im - k.im) / omega).round();
            shift != 0.0
                && (l.re - k.re).abs() < tol * (1.0 + k.re.abs() / omega)
                && (l.im - k.im - shift * omega).abs() < tol
        })
    };
    let mut kept: Vec<Complex<f64>> = Vec::with_capacity(count);
    let mut skipped = Vec::new();
    for (l, _) in all {
        if kept.len() == count {
            break;
        }
        if is_copy(&l, &kept) {
            skipped.push(l);
        } else {
            kept.push(l);
        }
    }
    let missing = count - kept.len();
    kept.extend(skipped.into_iter().take(missing));
    kept
}

/// Sweeps of [`balance`] at most (it usually settles in a few).
const BALANCE_SWEEPS: usize = 100;

/// Largest power of two by which [`balance`] scales one row and column in one step, so
/// that no scaling overflows (LAPACK `dgebal` bounds its factors likewise).
const BALANCE_MAX_FACTOR: f64 = 1.0e100;

/// Diagonal similarity scaling by powers of two that equalises row and column norms
/// (Parlett and Reinsch 1969): eigenvalues unchanged, the QR iteration better conditioned.
/// Bounded: at most [`BALANCE_SWEEPS`] sweeps, each factor within
/// `[1 / BALANCE_MAX_FACTOR, BALANCE_MAX_FACTOR]`. Returns the diagonal `D` of the
/// scaling `A ← D⁻¹ A D` (an eigenvector `v'` of the result is `D⁻¹ v`).
fn balance(a: &mut DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0; n];
    let mut converged = false;
    let mut sweeps = 0;
    while !converged && sweeps < BALANCE_SWEEPS {
        sweeps += 1;
        converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            // The power of two f that brings c f close to r / f.
            let mut f = 1.0;
            let mut cf = c;
            while cf < r / 2.0 && f < BALANCE_MAX_FACTOR {
                f *= 2.0;
                cf *= 4.0;
            }
            while cf >= r * 2.0 && f > 1.0 / BALANCE_MAX_FACTOR {
                f /= 2.0;
                cf /= 4.0;
            }
            if (c * f + r / f) < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hb::HbOptions;
    use crate::system::MechanicalSystem;

    #[test]
    fn linear_oscillator_exponents_are_the_eigenvalues() {
        // q'' + 2ζ q' + q = cos Ωt: λ = −ζ ± i sqrt(1 − ζ²), whatever the periodic solution.
        let zeta = 0.05;
        let sys = MechanicalSystem::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 2.0 * zeta),
            DMatrix::from_element(1, 1, 1.0),
            vec![1.0],
            vec![],
        )
        .unwrap();
        let mut hb = HarmonicBalance::new(&sys, HbOptions::default()).unwrap();
        for omega in [0.7, 1.9, 3.1] {
            let x = hb.linear_solution(omega).unwrap();
            let f = hill(&mut hb, &x, omega).unwrap();
            assert!(f.stable);
            // The selected pair is λ shifted by the k Ω that brings Im λ into [−Ω/2, Ω/2].
            let wd = (1.0 - zeta * zeta).sqrt();
            let shifted = (wd / omega + 0.5).floor();
            let im = wd - shifted * omega;
            for l in &f.exponents {
                assert!((l.re + zeta).abs() < 1e-12, "{l}");
                assert!((l.im.abs() - im.abs()).abs() < 1e-10, "{l} vs {im}");
            }
            // Multipliers do not depend on the shift: e^{λT} with the unshifted λ.
            let period = std::f64::consts::TAU / omega;
            let mu = (Complex::new(-zeta, wd) * period).exp();
            assert!(f
                .multipliers
                .iter()
                .all(|m| (m - mu).norm() < 1e-9 || (m - mu.conj()).norm() < 1e-9));
        }
    }
}

//! The controller coupled to the whole structure, in modal coordinates with a static
//! correction, as a general [`MechanicalSystem`] for the engine's harmonic balance, Hill
//! stability and detached-branch searches; and the closed-loop linear eigenvalues.
//!
//! **Modal model.** The structure `M q'' + C q' + K q = b F` is projected on the
//! mass-normalised modes `φ_r` with `ω_r ≤ ω_max` (those in and somewhat above the
//! frequency range) and on the *static correction* vector
//! `ψ = K⁻¹ b − Σ_kept φ_r (φ_rᵀ b) / ω_r²` (the residual flexibility of the truncated
//! modes at the actuator: Dickens, Nakagawa & Wittbrodt, *A critique of mode acceleration
//! and modal truncation augmentation methods for modal response analysis*, Computers &
//! Structures 62, 1997), scaled to `ψᵀ M ψ = 1`. `ψ` is M- and K-orthogonal to the kept
//! modes, so the reduced mass and stiffness stay diagonal, and the static response to a
//! force at the actuator, seen at any point, is exact: `cᵀ V K_r⁻¹ Vᵀ b = cᵀ K⁻¹ b`.
//! What is lost is the dynamics of the truncated modes above `ω_max`: their inertia is
//! lumped into one pseudo-mode at `√(ψᵀ K ψ)` (above the kept modes). The damping is
//! projected, `Vᵀ C V` (modal damping stays diagonal, the pseudo-mode gets the truncated
//! modes' share). How much that loses is measured, not assumed: with the design's default
//! (modes up to 3 × the highest frequency analysed), the test bed beam's NPPF response at
//! 16.5 mN differs from the one with all 80 modes by less than 1e-6 (measured 4e-13;
//! 2e-5 without the correction), test
//! `adding_modes_changes_the_testbed_response_by_less_than_1e_6`.
//!
//! **Coupled system** (eq. 1-3 on the structure): `b k3 (bᵀ q)³` at the actuator, the
//! control force `b g1 u_a`, the disturbance `b F_d cos ω t`, and the filter
//! `u_a'' + 2 α ω_f u_a' + ω_f² u_a + κ u_a³ = cᵀ q` driven by the sensor. It is
//! normalised as eq. (4) does with the targeted mode R's modal parameters at the actuator
//! (`ω_R`, `k_R = ω_R² / (bᵀ φ_R)²`): time `τ = ω_R t`, displacements in units of
//! `F_d / k_R`, the filter state `y2 = k_R ω_R² u_a / F_d`. The structure's coordinates
//! are then changed so that DOF 0 *is* the normalised actuator displacement `y1 = bᵀ q k_R
//! / F_d` (the modal coordinate of mode R eliminated for it), the other kept modes and the
//! pseudo-mode follow, and the filter `y2` is the last DOF. The cubic stiffness and the
//! forcing then act on DOF 0 alone, with the paper's `δ = k3 F_d² / k_R³` and unit
//! amplitude; the control force is `g y2` on DOF 0 with `g = g1 / (k_R ω_R²)`; the
//! filter's cubic is `δ β y2³`. With mode R alone (no other mode, no correction) this is
//! eq. (5)-(6) exactly; the other modes enter as linear couplings through `M`, `C`, `K`.

use nppf_engine::nalgebra::{DMatrix, DVector};
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
use num_complex::Complex64;

use crate::error::StructureError;
use crate::structure::Structure;

/// A correction vector with `ψᵀ M ψ` below this fraction of the flexibility's square is
/// dropped (every mode kept: nothing to correct).
const CORRECTION_NEGLIGIBLE: f64 = 1e-14;

/// The reduced structure: kept modes and the static correction.
#[derive(Debug, Clone)]
pub struct ModalModel {
    /// The targeted mode R (from 0).
    pub target: usize,
    /// The kept modes (from 0, ascending), the target among them.
    pub kept: Vec<usize>,
    /// The pseudo-frequency `√(ψᵀ K ψ)` (rad/s) of the static correction, if there is one.
    pub correction_omega: Option<f64>,
    /// `ω_R` (rad/s).
    pub omega_r: f64,
    /// The highest kept mode's frequency (rad/s).
    pub kept_max_omega: f64,
    /// `k_R`, the modal stiffness of mode R at the actuator (N/m).
    pub k_r: f64,
    /// `bᵀ φ_R`.
    pub phi_b: f64,
    /// Reduced (normalised, structure-only) matrices in the coordinates of the module
    /// docs: DOF 0 the actuator displacement, then the other kept modes, then ψ.
    m: DMatrix<f64>,
    c: DMatrix<f64>,
    k: DMatrix<f64>,
    /// The filter's input `cᵀ q` in these coordinates (normalised).
    sensor: DVector<f64>,
}

/// The controller of the coupled system, dimensional (eq. 2-3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopController {
    pub g1: f64,
    /// Filter frequency (rad/s).
    pub omega_f: f64,
    pub alpha: f64,
    /// Filter cubic coefficient (eq. 3); 0 for the LPPF.
    pub kappa: f64,
}

/// A closed-loop pole.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pole {
    /// `|λ| / 2π` (Hz).
    pub frequency_hz: f64,
    /// `−Re λ / |λ|`.
    pub damping_ratio: f64,
}

/// The linear closed loop's poles and their smallest damping ratio.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinearLoop {
    /// Every pole with `Im λ ≥ 0`, by frequency.
    pub poles: Vec<Pole>,
    /// The smallest damping ratio among them, the static correction's pseudo-mode left
    /// out (negative: unstable).
    pub min_damping_ratio: f64,
    /// Every pole in the open left half-plane.
    pub stable: bool,
}

impl ModalModel {
    /// The model of `structure` for target mode `target` (from 0), keeping every mode
    /// with `ω ≤ omega_max` (rad/s; the target always) and, with `correction`, the static
    /// correction (module docs).
    pub fn new(
        structure: &Structure,
        target: usize,
        omega_max: f64,
        correction: bool,
    ) -> Result<Self, StructureError> {
        let md = &structure.modes;
        if target >= md.len() {
            return Err(StructureError::invalid(format!(
                "mode: {} is beyond the structure's {} modes",
                target + 1,
                md.len()
            )));
        }
        let at = structure.at_actuator(target);
        let Some(k_r) = at.modal_stiffness else {
            return Err(StructureError::invalid(format!(
                "mode: mode {} has a node at the actuator: it cannot be controlled from there",
                target + 1
            )));
        };
        let omega_r = md.omega[target];
        if !(omega_r > 0.0) {
            return Err(StructureError::invalid(format!(
                "mode: mode {} is a rigid-body mode (zero frequency): nothing to tune",
                target + 1
            )));
        }
        let kept: Vec<usize> = (0..md.len())
            .filter(|&r| r == target || md.omega[r] <= omega_max)
            .collect();
        let n = structure.dofs();
        let b = DVector::from_column_slice(&structure.actuator);
        let mut cols: Vec<DVector<f64>> = kept
            .iter()
            .map(|&r| md.shapes.column(r).into_owned())
            .collect();
        let mut correction_omega = None;
        if correction {
            if let Some(x) = structure.stiffness.clone().lu().solve(&b) {
                let mut psi = x;
                for &r in &kept {
                    let phi = md.shapes.column(r);
                    psi -= phi * (phi.dot(&b) / (md.omega[r] * md.omega[r]));
                }
                // Re-orthogonalise against the kept modes in M (rounding).
                for &r in &kept {
                    let phi = md.shapes.column(r);
                    let c = phi.dot(&(&structure.mass * &psi));
                    psi -= phi * c;
                }
                let mass = psi.dot(&(&structure.mass * &psi));
                let flex = b.dot(&x_norm(&structure.stiffness, &b));
                if mass > CORRECTION_NEGLIGIBLE * flex * flex && mass.is_finite() {
                    psi /= mass.sqrt();
                    correction_omega =
                        Some(psi.dot(&(&structure.stiffness * &psi)).max(0.0).sqrt());
                    cols.push(psi);
                }
            }
        }
        let v = DMatrix::from_columns(&cols);
        let mut m_r = v.transpose() * &structure.mass * &v;
        let mut c_r = v.transpose() * &structure.damping * &v / omega_r;
        let mut k_r_mat = v.transpose() * &structure.stiffness * &v / (omega_r * omega_r);
        // Exactly symmetric.
        for a in [&mut m_r, &mut c_r, &mut k_r_mat] {
            *a = (&*a + a.transpose()) * 0.5;
        }
        let p = v.transpose() * &b;
        let s = v.transpose() * DVector::from_column_slice(&structure.sensor);
        let phi_b = at.participation;
        // ζ = T z: ζ_R = z_0 − Σ_{i≠R} o_i z_i with o = p / φ_b; the other ζ_i = z_i, in
        // the order of ζ without R.
        let nr = cols.len();
        let ir = kept.iter().position(|&r| r == target).expect("target kept");
        let o = &p / phi_b;
        let mut t = DMatrix::zeros(nr, nr);
        let others: Vec<usize> = (0..nr).filter(|&i| i != ir).collect();
        t[(ir, 0)] = 1.0;
        for (j, &i) in others.iter().enumerate() {
            t[(i, j + 1)] = 1.0;
            t[(ir, j + 1)] = -o[i];
        }
        let _ = n;
        let sensor = t.transpose() * &s / phi_b;
        let kept_max_omega = kept.iter().map(|&r| md.omega[r]).fold(0.0, f64::max);
        Ok(Self {
            target,
            kept_max_omega,
            kept,
            correction_omega,
            omega_r,
            k_r,
            phi_b,
            m: t.transpose() * m_r * &t,
            c: t.transpose() * c_r * &t,
            k: t.transpose() * k_r_mat * &t,
            sensor,
        })
    }

    /// Number of structural DOFs of the reduced model (kept modes and correction).
    pub fn structure_dofs(&self) -> usize {
        self.m.nrows()
    }

    /// The normalised coupled system (module docs) at force level `force` (N) with cubic
    /// stiffness `k3` at the actuator, under `controllers` (none: the structure alone;
    /// several: one filter each, all driven by the sensor and acting at the actuator).
    /// DOF 0 is `y1`; the filters' states follow the structure's DOFs, in order.
    pub fn system(
        &self,
        k3: f64,
        force: f64,
        controllers: &[LoopController],
    ) -> Result<MechanicalSystem, StructureError> {
        let ns = self.structure_dofs();
        let x_ref = force / self.k_r;
        let delta = k3 * x_ref * x_ref / self.k_r;
        let w = self.omega_r;
        let mut elements = Vec::new();
        if delta != 0.0 {
            elements.push(NonlinearElement::cubic(0, None, delta));
        }
        let n = ns + controllers.len();
        let mut m = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        m.view_mut((0, 0), (ns, ns)).copy_from(&self.m);
        c.view_mut((0, 0), (ns, ns)).copy_from(&self.c);
        k.view_mut((0, 0), (ns, ns)).copy_from(&self.k);
        for (j, ctl) in controllers.iter().enumerate() {
            let y2 = ns + j;
            let mu = ctl.omega_f / w;
            let g = ctl.g1 / (self.k_r * w * w);
            m[(y2, y2)] = 1.0;
            c[(y2, y2)] = 2.0 * ctl.alpha * mu;
            k[(y2, y2)] = mu * mu;
            k[(0, y2)] = -g;
            for i in 0..ns {
                k[(y2, i)] = -self.sensor[i];
            }
            // δ β y2³ with β = κ k_R / (k3 ω_R⁶) (eq. 4): κ x_ref² / ω_R⁶.
            let filter_cubic = ctl.kappa * x_ref * x_ref / w.powi(6);
            if filter_cubic != 0.0 {
                elements.push(NonlinearElement::cubic(y2, None, filter_cubic));
            }
        }
        let mut f = vec![0.0; n];
        f[0] = 1.0;
        Ok(MechanicalSystem::new(m, c, k, f, elements)?)
    }

    /// Receptance (m/N) per unit of normalised `|y1|`: `1 / k_R`.
    pub fn receptance_scale(&self) -> f64 {
        1.0 / self.k_r
    }

    /// Hz per unit of normalised Ω: `ω_R / 2π`.
    pub fn hz_scale(&self) -> f64 {
        self.omega_r / std::f64::consts::TAU
    }

    /// The poles of the linearised closed loop (the cubic terms vanish at rest; the NPPF's
    /// linearisation is the LPPF's) under `controllers` (none: the structure alone).
    pub fn linear_loop(
        &self,
        controllers: &[LoopController],
    ) -> Result<LinearLoop, StructureError> {
        let sys = self.system(0.0, 1.0, controllers)?;
        let n = sys.dofs();
        let minv = sys.mass_inverse();
        let mk = minv * sys.stiffness();
        let mc = minv * sys.damping();
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -mk[(i, j)];
                a[(n + i, n + j)] = -mc[(i, j)];
            }
        }
        let lambdas: Vec<Complex64> = nppf_engine::linalg::eigenvalues(a)?;
        let mut poles: Vec<Pole> = lambdas
            .iter()
            .filter(|l| l.im >= 0.0)
            .map(|l| {
                let l = l * self.omega_r;
                let r = l.norm();
                Pole {
                    frequency_hz: r / std::f64::consts::TAU,
                    damping_ratio: if r > 0.0 { -l.re / r } else { 0.0 },
                }
            })
            .collect();
        poles.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        let stable = lambdas.iter().all(|l| l.re < 0.0);
        // The static correction's pseudo-mode is a model artefact (its damping a blend
        // of the truncated modes'): poles above the geometric mean of the highest kept
        // mode and the pseudo-mode are left out of the smallest damping ratio.
        let limit_hz = self.correction_omega.map_or(f64::INFINITY, |ws| {
            (ws * self.kept_max_omega).sqrt() / std::f64::consts::TAU
        });
        let min_damping_ratio = poles
            .iter()
            .filter(|p| p.frequency_hz <= limit_hz)
            .map(|p| p.damping_ratio)
            .fold(f64::INFINITY, f64::min);
        Ok(LinearLoop {
            poles,
            min_damping_ratio,
            stable,
        })
    }

    /// The smallest gain `g1` of `controllers[0]` (its `ω_f` and `α`, the other filters
    /// as given) at which the linear closed loop is unstable, by doubling then bisection
    /// to a relative `1e-10`; `None` when still stable at `2⁴⁰` times the given gain, 0
    /// when unstable already at `1e-9` times it (the other filters destabilise the loop).
    pub fn g1_limit(&self, controllers: &[LoopController]) -> Result<Option<f64>, StructureError> {
        let Some(controller) = controllers.first() else {
            return Err(StructureError::invalid("g1_limit: needs a controller"));
        };
        let mut trial = controllers.to_vec();
        let mut stable = |g1: f64| -> Result<bool, StructureError> {
            trial[0].g1 = g1;
            Ok(self.linear_loop(&trial)?.stable)
        };
        let (mut lo, mut hi) = (0.0, controller.g1);
        if !stable(1e-9 * hi)? {
            // Unstable whatever this filter's gain: the others destabilise the loop.
            return Ok(Some(0.0));
        }
        let mut doublings = 0;
        while stable(hi)? {
            lo = hi;
            hi *= 2.0;
            doublings += 1;
            if doublings > 40 {
                return Ok(None);
            }
        }
        while hi - lo > 1e-10 * hi {
            let mid = 0.5 * (lo + hi);
            if stable(mid)? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(Some(0.5 * (lo + hi)))
    }
}

/// `K⁻¹ b` (zeros if singular), for a scale.
fn x_norm(k: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    k.clone()
        .lu()
        .solve(b)
        .unwrap_or_else(|| DVector::zeros(b.len()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::Gain;

    /// Two masses on springs: ground–k1–m1–k2–m2, actuator at `dof`.
    fn chain(dof: usize) -> Structure {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]);
        let k = DMatrix::from_row_slice(2, 2, &[3.0, -1.0, -1.0, 1.0]);
        let c = k.clone() * 0.01;
        let mut b = vec![0.0; 2];
        b[dof] = 1.0;
        Structure::new(
            m,
            c,
            k,
            b.clone(),
            b,
            10.0,
            Some(Gain::G1(0.05)),
            vec![0.1],
            None,
        )
        .unwrap()
    }

    #[test]
    fn static_flexibility_is_exact_with_the_correction() {
        let s = chain(1);
        let exact = s.static_flexibility().unwrap();
        for correction in [true, false] {
            let model = ModalModel::new(&s, 0, 0.0, correction).unwrap();
            let sys = model.system(0.0, 1.0, &[]).unwrap();
            // Static normalised response to the unit force, at DOF 0 (y1), times 1/k_R.
            let y = sys
                .stiffness()
                .clone()
                .lu()
                .solve(&DVector::from_column_slice(sys.forcing()))
                .unwrap();
            let flex = y[0] * model.receptance_scale();
            if correction {
                assert!((flex / exact - 1.0).abs() < 1e-12, "{flex} vs {exact}");
            } else {
                // Mode 1 alone: 1 / k_1, below the exact flexibility.
                assert!(flex < exact * 0.999);
            }
        }
    }

    #[test]
    fn every_mode_kept_reproduces_the_full_receptance() {
        // The linear receptance at the actuator by the full matrices, against the model.
        let s = chain(0);
        let model = ModalModel::new(&s, 0, f64::INFINITY, true).unwrap();
        assert!(model.correction_omega.is_none());
        let sys = model.system(0.0, 1.0, &[]).unwrap();
        for w in [0.3, 0.9, 1.7] {
            let full = (&s.stiffness.map(Complex64::from)
                - s.mass.map(|v| Complex64::from(v * w * w))
                + s.damping.map(|v| Complex64::new(0.0, v * w)))
            .try_inverse()
            .unwrap()[(0, 0)];
            let wn = w / model.omega_r;
            let red = (&sys.stiffness().map(Complex64::from)
                - sys.mass().map(|v| Complex64::from(v * wn * wn))
                + sys.damping().map(|v| Complex64::new(0.0, v * wn)))
            .try_inverse()
            .unwrap();
            let f = DVector::from_iterator(2, sys.forcing().iter().map(|v| Complex64::from(*v)));
            let y = (red * f)[0] * model.receptance_scale();
            assert!((y - full).norm() < 1e-12 * full.norm(), "{y} vs {full}");
        }
    }

    #[test]
    fn collocated_ppf_instability_is_at_the_static_flexibility_limit() {
        // Fanson & Caughey (AIAA J. 28, 1990): a collocated PPF on an undamped-or-damped
        // structure is stable iff g1 / ω_f² < 1 / (bᵀ K⁻¹ b).
        let s = chain(1);
        let model = ModalModel::new(&s, 0, 0.0, true).unwrap();
        let ctl = LoopController {
            g1: 0.01,
            omega_f: model.omega_r,
            alpha: 0.1,
            kappa: 0.0,
        };
        let limit = model.g1_limit(&[ctl]).unwrap().unwrap();
        let exact = ctl.omega_f * ctl.omega_f / s.static_flexibility().unwrap();
        assert!((limit / exact - 1.0).abs() < 1e-6, "{limit} vs {exact}");
        assert!(model.linear_loop(&[ctl]).unwrap().stable);
    }
}

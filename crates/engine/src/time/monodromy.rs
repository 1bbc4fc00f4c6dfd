//! Monodromy matrix and Floquet multipliers of a response to harmonic forcing, from the
//! variational equations integrated over one forcing period together with the state.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::{Dop853, Dop853Options, Dop853Stats, OdeSystem};
use crate::system::MechanicalSystem;
use crate::EngineError;

/// The result of [`monodromy()`].
#[derive(Debug, Clone)]
pub struct Monodromy {
    /// `Φ(T)`, `2N × 2N`, in the state ordering `[q, q']`.
    pub matrix: DMatrix<f64>,
    /// The eigenvalues of `Φ(T)`: the Floquet multipliers.
    pub multipliers: DVector<Complex64>,
    /// `[q(T), q'(T)]`; equal to the start when it lies on a `T`-periodic solution.
    pub end_state: Vec<f64>,
    pub stats: Dop853Stats,
}

/// Integrates `y = [q, q']` from `(q0, qd0)` at `t = 0` under the forcing `f cos(Ω t)` over
/// one period `T = 2π/Ω`, together with `Φ' = A(t) Φ`, `Φ(0) = I`, where
/// `A = [[0, I], [−M⁻¹(K + ∂f_nl/∂q), −M⁻¹(C + ∂f_nl/∂q')]]` along the trajectory.
/// All `2N + 4N²` components are under the error control of `options`.
pub fn monodromy(
    system: &MechanicalSystem,
    omega: f64,
    q0: &[f64],
    qd0: &[f64],
    options: &Dop853Options,
) -> Result<Monodromy, EngineError> {
    let n = system.dofs();
    if !(omega > 0.0 && omega.is_finite()) {
        return Err(EngineError::InvalidInput(format!(
            "omega: must be finite and positive, got {omega}"
        )));
    }
    if system.internal_states() > 0 {
        return Err(EngineError::InvalidInput(
            "monodromy: a system with hysteretic (jenkins) elements has no smooth variational \
             equations"
                .into(),
        ));
    }
    if q0.len() != n || qd0.len() != n {
        return Err(EngineError::InvalidInput(format!(
            "q0, qd0: expected {n} values each, got {} and {}",
            q0.len(),
            qd0.len()
        )));
    }
    let mut ode = Variational::new(system, omega);
    let mut y = vec![0.0; ode.dim()];
    y[..n].copy_from_slice(q0);
    y[n..2 * n].copy_from_slice(qd0);
    for c in 0..2 * n {
        y[2 * n + c * 2 * n + c] = 1.0;
    }
    let mut solver = Dop853::new(ode.dim(), *options)?;
    let stats = solver.integrate(&mut ode, 0.0, &mut y, 2.0 * PI / omega)?;
    let matrix = DMatrix::from_column_slice(2 * n, 2 * n, &y[2 * n..]);
    let multipliers = matrix.complex_eigenvalues();
    y.truncate(2 * n);
    Ok(Monodromy {
        matrix,
        multipliers,
        end_state: y,
        stats,
    })
}

/// `[q, q', Φ]` with `Φ` stored by columns.
struct Variational<'a> {
    system: &'a MechanicalSystem,
    omega: f64,
    work: Vec<f64>,
    /// `∂f_nl/∂q`, `∂f_nl/∂q'` (row-major `N × N`).
    dfdq: Vec<f64>,
    dfdqd: Vec<f64>,
    /// `M⁻¹(K + ∂f_nl/∂q)` and `M⁻¹(C + ∂f_nl/∂q')` (row-major `N × N`).
    gq: Vec<f64>,
    gqd: Vec<f64>,
}

impl<'a> Variational<'a> {
    fn new(system: &'a MechanicalSystem, omega: f64) -> Self {
        let n = system.dofs();
        Self {
            system,
            omega,
            work: vec![0.0; n],
            dfdq: vec![0.0; n * n],
            dfdqd: vec![0.0; n * n],
            gq: vec![0.0; n * n],
            gqd: vec![0.0; n * n],
        }
    }
}

impl OdeSystem for Variational<'_> {
    fn dim(&self) -> usize {
        let n = self.system.dofs();
        2 * n + 4 * n * n
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let sys = self.system;
        let n = sys.dofs();
        let (q, qd) = (&y[..n], &y[n..2 * n]);
        dydt[..n].copy_from_slice(qd);
        let s = (self.omega * t).cos();
        sys.acceleration(q, qd, s, &mut self.work, &mut dydt[n..2 * n]);

        sys.nonlinear_jacobian(q, qd, &mut self.dfdq, &mut self.dfdqd);
        let (minv, k, c) = (sys.mass_inverse(), sys.stiffness(), sys.damping());
        for i in 0..n {
            for j in 0..n {
                let (mut gq, mut gqd) = (0.0, 0.0);
                for l in 0..n {
                    gq += minv[(i, l)] * (k[(l, j)] + self.dfdq[l * n + j]);
                    gqd += minv[(i, l)] * (c[(l, j)] + self.dfdqd[l * n + j]);
                }
                self.gq[i * n + j] = gq;
                self.gqd[i * n + j] = gqd;
            }
        }

        // Column by column: [φq, φq']' = [φq', −gq φq − gqd φq'].
        let columns = y[2 * n..].chunks_exact(2 * n);
        for (phi, dphi) in columns.zip(dydt[2 * n..].chunks_exact_mut(2 * n)) {
            let (phi_q, phi_qd) = phi.split_at(n);
            dphi[..n].copy_from_slice(phi_qd);
            for i in 0..n {
                let row = i * n..(i + 1) * n;
                let gq = &self.gq[row.clone()];
                let gqd = &self.gqd[row];
                dphi[n + i] = -(0..n)
                    .map(|j| gq[j] * phi_q[j] + gqd[j] * phi_qd[j])
                    .sum::<f64>();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::system::{NonlinearElement, NonlinearForce};
    use crate::time::{Harmonic, HarmonicOde};

    fn tight() -> Dop853Options {
        Dop853Options::default().with_tolerances(1e-11, 1e-11)
    }

    #[test]
    fn multipliers_of_a_damped_linear_oscillator() {
        // q'' + 2ζ q' + q = cos(Ω t): eigenvalues λ = −ζ ± i sqrt(1 − ζ²), multipliers e^{λT}.
        let (zeta, omega) = (0.05, 1.3);
        let one = |v| DMatrix::from_element(1, 1, v);
        let sys =
            MechanicalSystem::new(one(1.0), one(2.0 * zeta), one(1.0), vec![1.0], vec![]).unwrap();
        let period = 2.0 * PI / omega;
        let expected: Vec<Complex64> = [1.0, -1.0]
            .iter()
            .map(|s| (Complex64::new(-zeta, s * (1.0 - zeta * zeta).sqrt()) * period).exp())
            .collect();
        // Any trajectory: here an arbitrary start, then the periodic steady state
        // q = ((1 − Ω²) cos Ωt + 2ζΩ sin Ωt) / D, D = (1 − Ω²)² + (2ζΩ)².
        let d = (1.0 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2);
        let periodic = [(1.0 - omega * omega) / d, 2.0 * zeta * omega * omega / d];
        for start in [[0.3, -0.2], periodic] {
            let m = monodromy(&sys, omega, &start[..1], &start[1..], &tight()).unwrap();
            for mu in m.multipliers.iter() {
                let dist = expected
                    .iter()
                    .map(|e| (mu - e).norm())
                    .fold(f64::INFINITY, f64::min);
                println!("multiplier {mu:.12}: distance to closed form {dist:.2e}");
                assert!(dist < 1e-9);
            }
            assert_eq!(m.matrix.shape(), (2, 2));
        }
        let m = monodromy(&sys, omega, &periodic[..1], &periodic[1..], &tight()).unwrap();
        let gap = (m.end_state[0] - periodic[0]).hypot(m.end_state[1] - periodic[1]);
        println!("periodic start: |y(T) − y(0)| = {gap:.2e}");
        assert!(gap < 1e-9);
    }

    #[test]
    fn determinant_follows_liouville() {
        // det Φ(T) = exp(∫ trace A) = exp(−trace(M⁻¹C) T) with M⁻¹ = diag(1, 1/2):
        // trace(M⁻¹C) = 0.3 + 0.2 / 2 = 0.4. A spring force depends on q only, so the
        // same holds with a cubic spring.
        let omega = 0.9;
        let build = |nonlinear| {
            MechanicalSystem::new(
                DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]),
                DMatrix::from_row_slice(2, 2, &[0.3, -0.1, -0.1, 0.2]),
                DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.5]),
                vec![1.0, 0.0],
                nonlinear,
            )
            .unwrap()
        };
        let expected = (-0.4 * 2.0 * PI / omega).exp();
        for sys in [
            build(vec![]),
            build(vec![NonlinearElement::cubic(0, Some(1), 2.0)]),
        ] {
            let m = monodromy(&sys, omega, &[0.2, -0.1], &[0.0, 0.3], &tight()).unwrap();
            let det = m.matrix.determinant();
            println!("det Φ = {det:.12e}, exp(−0.4 T) = {expected:.12e}");
            assert!((det / expected - 1.0).abs() < 1e-8);
            let product: Complex64 = m.multipliers.iter().product();
            assert!((product.re / expected - 1.0).abs() < 1e-8 && product.im.abs() < 1e-9);
        }
    }

    /// Cubic damping `0.2 q'³`, a force that depends on the velocity.
    struct CubicDamping;

    impl NonlinearForce for CubicDamping {
        fn eval(&self, _: &[f64], qd: &[f64], force: &mut [f64]) {
            force[0] += 0.2 * qd[0].powi(3);
        }
        fn jacobian(&self, _: &[f64], qd: &[f64], _: &mut [f64], dqd: &mut [f64]) {
            dqd[0] += 0.6 * qd[0] * qd[0];
        }
    }

    #[test]
    fn monodromy_matches_finite_differences_of_the_flow() {
        // Duffing with cubic damping: q'' + 0.1 q' + q + 0.5 q³ + 0.2 q'³ = 0.3 cos(1.2 t).
        let one = |v| DMatrix::from_element(1, 1, v);
        let elements = vec![
            NonlinearElement::cubic(0, None, 0.5),
            NonlinearElement::Custom(Arc::new(CubicDamping)),
        ];
        let sys = MechanicalSystem::new(one(1.0), one(0.1), one(1.0), vec![0.3], elements).unwrap();
        let omega = 1.2;
        let y0 = [0.8, -0.4];
        let m = monodromy(&sys, omega, &y0[..1], &y0[1..], &tight()).unwrap();

        let options = Dop853Options::default().with_tolerances(1e-13, 1e-13);
        let mut solver = Dop853::new(2, options).unwrap();
        let mut flow = |y: [f64; 2]| {
            let mut y = y;
            let mut ode = HarmonicOde::new(&sys, Harmonic { omega });
            solver
                .integrate(&mut ode, 0.0, &mut y, 2.0 * PI / omega)
                .unwrap();
            y
        };
        let end = flow(y0);
        assert!((end[0] - m.end_state[0]).abs() < 1e-9 && (end[1] - m.end_state[1]).abs() < 1e-9);
        let eps = 1e-4;
        let mut worst = 0.0f64;
        for j in 0..2 {
            let (mut plus, mut minus) = (y0, y0);
            plus[j] += eps;
            minus[j] -= eps;
            let (fp, fm) = (flow(plus), flow(minus));
            for i in 0..2 {
                let fd = (fp[i] - fm[i]) / (2.0 * eps);
                worst = worst.max((fd - m.matrix[(i, j)]).abs());
            }
        }
        println!(
            "Φ(T) = {:.6}, worst difference to central differences {worst:.2e}",
            m.matrix
        );
        assert!(worst < 1e-6);
    }

    #[test]
    fn rejects_bad_input() {
        let sys = MechanicalSystem::new(
            DMatrix::identity(1, 1),
            DMatrix::zeros(1, 1),
            DMatrix::identity(1, 1),
            vec![1.0],
            vec![],
        )
        .unwrap();
        let invalid =
            |r: Result<Monodromy, EngineError>| matches!(r, Err(EngineError::InvalidInput(_)));
        assert!(invalid(monodromy(&sys, 0.0, &[0.0], &[0.0], &tight())));
        assert!(invalid(monodromy(&sys, 1.0, &[0.0, 1.0], &[0.0], &tight())));
    }
}

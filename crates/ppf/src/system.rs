//! The normalised PPF system (eq. 5-6) as a general [`MechanicalSystem`], so the engine's
//! harmonic balance and time integration solve it like any other system.

use nppf_engine::nalgebra::DMatrix;
use nppf_engine::system::{MechanicalSystem, NonlinearElement};
use nppf_engine::EngineError;

use crate::model::Normalised;

/// Which controller acts on the Duffing oscillator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// No controller: the bare Duffing oscillator `y1'' + 2ζ y1' + y1 + δ y1³ = cos Ωτ`.
    None,
    /// Linear PPF: eq. (6) with `β = 0`.
    Lppf,
    /// Nonlinear PPF: eq. (6) with its cubic term `δ β y2³`.
    Nppf,
}

/// Eq. (5)-(6) with the primary's modal damping `ζ` of section 2.4 (NOTES.md: the 1 %
/// is `2 ζ y1'` in eq. 5). DOF 0 is `y1`, DOF 1 is `y2`:
/// `M = I`, `C = diag(2ζ, 2αμ)`, `K = [[1, −g], [−1, μ²]]`, a cubic spring `δ` on `y1`
/// and `δβ` on `y2`, forcing `(1, 0) cos Ωτ`. Zero cubic coefficients add no element.
pub fn normalised_system(
    p: &Normalised,
    control: Control,
) -> Result<MechanicalSystem, EngineError> {
    let cubic = |dof, k: f64| (k != 0.0).then(|| NonlinearElement::cubic(dof, None, k));
    if control == Control::None {
        return MechanicalSystem::new(
            DMatrix::identity(1, 1),
            DMatrix::from_element(1, 1, 2.0 * p.zeta),
            DMatrix::identity(1, 1),
            vec![1.0],
            cubic(0, p.delta).into_iter().collect(),
        );
    }
    let beta = if control == Control::Nppf {
        p.beta
    } else {
        0.0
    };
    MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(2, 2, &[2.0 * p.zeta, 0.0, 0.0, 2.0 * p.alpha * p.mu]),
        DMatrix::from_row_slice(2, 2, &[1.0, -p.g, -1.0, p.mu * p.mu]),
        vec![1.0, 0.0],
        cubic(0, p.delta)
            .into_iter()
            .chain(cubic(1, p.delta * beta))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Normalised {
        Normalised {
            omega_1: 1.0,
            mu: 1.1,
            g: 0.05,
            delta: 0.003,
            beta: 0.1,
            alpha: 0.14,
            zeta: 0.01,
        }
    }

    #[test]
    fn acceleration_is_eq_5_and_6() {
        let p = params();
        let sys = normalised_system(&p, Control::Nppf).unwrap();
        let (q, qd, s) = ([0.7, -1.3], [0.2, 0.4], 0.3);
        let mut work = [0.0; 2];
        let mut qdd = [0.0; 2];
        sys.acceleration(&q, &qd, s, &mut work, &mut qdd);
        let y1dd = s - 2.0 * p.zeta * qd[0] - q[0] - p.delta * q[0].powi(3) + p.g * q[1];
        let y2dd =
            -2.0 * p.alpha * p.mu * qd[1] - p.mu * p.mu * q[1] - p.delta * p.beta * q[1].powi(3)
                + q[0];
        assert!((qdd[0] - y1dd).abs() < 1e-15 && (qdd[1] - y2dd).abs() < 1e-15);

        let lin = normalised_system(&p, Control::Lppf).unwrap();
        assert_eq!(lin.nonlinear().len(), 1);
        let bare = normalised_system(&p, Control::None).unwrap();
        assert_eq!(bare.dofs(), 1);
    }
}

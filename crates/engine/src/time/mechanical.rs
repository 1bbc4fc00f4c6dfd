//! First-order form `y = [q, q', z]` of a forced [`MechanicalSystem`], `z` the internal
//! states of its hysteretic elements (none for most systems: then `y = [q, q']`).

use super::OdeSystem;
use crate::system::MechanicalSystem;

/// The scale `s(t)` multiplying the forcing amplitudes `f` of a system.
pub trait Forcing {
    fn scale(&self, t: f64) -> f64;
}

/// Harmonic forcing `s(t) = cos(Ω t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    pub omega: f64,
}

impl Forcing for Harmonic {
    fn scale(&self, t: f64) -> f64 {
        (self.omega * t).cos()
    }
}

/// Any function of time, e.g. `|t| phase(t).cos()` for a sine sweep.
impl<F: Fn(f64) -> f64> Forcing for F {
    fn scale(&self, t: f64) -> f64 {
        self(t)
    }
}

/// `M q'' + C q' + K q + f_nl(q, q', z) = s(t) f` as
/// `y' = [q', M⁻¹(s(t) f − C q' − K q − f_nl), z']` with `y = [q, q', z]` of length
/// `2N + J`: `z` holds the slider positions of the `J` Jenkins elements
/// ([`MechanicalSystem::internal_states`], in element order), advanced by
/// [`MechanicalSystem::internal_rates`] (`z' = r'` while slipping, else 0), so the
/// integrator carries the hysteresis as an ordinary augmented state. `z = 0` is the
/// elements' virgin state.
pub struct ForcedOde<'a, F> {
    system: &'a MechanicalSystem,
    forcing: F,
    work: Vec<f64>,
}

/// A system under harmonic forcing `f cos(Ω t)`.
pub type HarmonicOde<'a> = ForcedOde<'a, Harmonic>;

impl<'a, F: Forcing> ForcedOde<'a, F> {
    pub fn new(system: &'a MechanicalSystem, forcing: F) -> Self {
        Self {
            system,
            forcing,
            work: vec![0.0; system.dofs()],
        }
    }

    pub fn system(&self) -> &MechanicalSystem {
        self.system
    }

    pub fn forcing(&self) -> &F {
        &self.forcing
    }
}

impl<F: Forcing> OdeSystem for ForcedOde<'_, F> {
    fn dim(&self) -> usize {
        2 * self.system.dofs() + self.system.internal_states()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.system.dofs();
        let (q, rest) = y.split_at(n);
        let (qd, z) = rest.split_at(n);
        let (dq, rest) = dydt.split_at_mut(n);
        let (dqd, dz) = rest.split_at_mut(n);
        dq.copy_from_slice(qd);
        let s = self.forcing.scale(t);
        if z.is_empty() {
            self.system.acceleration(q, qd, s, &mut self.work, dqd);
        } else {
            self.system
                .acceleration_with_state(q, qd, z, s, &mut self.work, dqd);
            self.system.internal_rates(q, qd, z, dz);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::DMatrix;

    use super::*;
    use crate::system::NonlinearElement;
    use crate::time::{Dop853, Dop853Options, OutputTimes};

    fn sdof(m: f64, c: f64, k: f64, f: f64, nonlinear: Vec<NonlinearElement>) -> MechanicalSystem {
        let one = |v| DMatrix::from_element(1, 1, v);
        MechanicalSystem::new(one(m), one(c), one(k), vec![f], nonlinear).unwrap()
    }

    #[test]
    fn general_forcing_scale() {
        // 2 q'' + 0.4 q' + 8 q + 0.5 q³ = 3 cos(t²/2), at t = 1.2, q = 0.5, q' = −1.
        let sys = sdof(
            2.0,
            0.4,
            8.0,
            3.0,
            vec![NonlinearElement::cubic(0, None, 0.5)],
        );
        let mut ode = ForcedOde::new(&sys, |t: f64| (0.5 * t * t).cos());
        let mut dydt = [0.0; 2];
        ode.rhs(1.2, &[0.5, -1.0], &mut dydt);
        let expected = (3.0 * 0.72f64.cos() + 0.4 - 4.0 - 0.0625) / 2.0;
        assert_eq!(dydt[0], -1.0);
        assert!((dydt[1] - expected).abs() < 1e-14);
        assert_eq!(ode.dim(), 2);
    }

    #[test]
    fn forced_damped_oscillator_reaches_the_closed_form_amplitude() {
        // q'' + 2ζ q' + q = cos(Ω t): the steady state is Re(e^{iΩt} / (1 − Ω² + 2iζΩ)),
        // amplitude 1 / sqrt((1 − Ω²)² + (2ζΩ)²), phase lag atan2(2ζΩ, 1 − Ω²).
        let zeta = 0.1;
        let sys = sdof(1.0, 2.0 * zeta, 1.0, 1.0, vec![]);
        let tol = 1e-10;
        let mut solver =
            Dop853::new(2, Dop853Options::default().with_tolerances(tol, tol)).unwrap();
        for omega in [0.5, 1.0, 1.5] {
            let period = 2.0 * PI / omega;
            // The transient decays like e^{−ζ t}: e^{−31} or less after 50 periods.
            let t_steady = 50.0 * period;
            let samples = 64;
            let (mut a, mut b) = (0.0, 0.0);
            let mut y = [0.0, 0.0];
            let uniform = OutputTimes::Uniform {
                start: t_steady,
                step: period / samples as f64,
            };
            let t_end = t_steady + period * (1.0 - 0.5 / samples as f64);
            let mut ode = HarmonicOde::new(&sys, Harmonic { omega });
            solver
                .integrate_dense(&mut ode, 0.0, &mut y, t_end, uniform, |t, y| {
                    a += 2.0 / samples as f64 * y[0] * (omega * t).cos();
                    b += 2.0 / samples as f64 * y[0] * (omega * t).sin();
                })
                .unwrap();
            let amplitude = a.hypot(b);
            let exact = 1.0 / ((1.0 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2)).sqrt();
            let lag = b.atan2(a);
            let exact_lag = (2.0 * zeta * omega).atan2(1.0 - omega * omega);
            println!(
                "Ω = {omega}: amplitude {amplitude:.12} (exact {exact:.12}), rel. error {:.2e}, lag error {:.2e}",
                (amplitude / exact - 1.0).abs(),
                (lag - exact_lag).abs()
            );
            assert!((amplitude / exact - 1.0).abs() < 1e-8);
            assert!((lag - exact_lag).abs() < 1e-8);
        }
    }
}

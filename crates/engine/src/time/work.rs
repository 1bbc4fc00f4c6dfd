//! What a time integration will cost, estimated before it starts, so that a caller can
//! refuse a run that would take hours and state the estimate.
//!
//! An explicit integrator of order 8 ([`Dop853`](super::Dop853)) takes a roughly fixed
//! number of steps per cycle of the fastest motion it must resolve: the forcing, or the
//! linear part's fastest natural frequency or decay rate (a free transient, or a stiff
//! mode the explicit method must follow for stability). Measured on the PPF system of
//! the paper: about 22 accepted steps per cycle at `rtol = 1e-9`, and the step length
//! scales as `rtol^(1/8)`. A nonlinear stiffening raises the frequency with the
//! amplitude; the estimate is that of the linear part.

use std::f64::consts::TAU;

use crate::system::MechanicalSystem;

/// Accepted DOP853 steps per cycle of the fastest motion at `rtol = 1e-9` (measured).
pub const STEPS_PER_CYCLE_AT_1E_9: f64 = 22.0;

/// The fastest rate of the linear part, in radians per unit time: the larger of
/// `sqrt(‖M⁻¹K‖∞)` (an upper bound on the highest undamped natural frequency, since the
/// spectral radius is at most any induced norm) and `‖M⁻¹C‖∞` (an upper bound on the
/// fastest decay rate of an overdamped mode). Zero for a system with no linear stiffness
/// or damping.
pub fn fastest_rate(system: &MechanicalSystem) -> f64 {
    let minv = system.mass_inverse();
    let norm = |m: &nalgebra::DMatrix<f64>| {
        let p = minv * m;
        p.row_iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    norm(system.stiffness()).sqrt().max(norm(system.damping()))
}

/// The highest undamped natural frequency's upper bound `sqrt(‖M⁻¹K‖∞)` alone (rad per
/// unit time): the system's frequency scale, around which its dynamics lie.
pub fn frequency_scale(system: &MechanicalSystem) -> f64 {
    let p = system.mass_inverse() * system.stiffness();
    p.row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
        .sqrt()
}

/// Accepted DOP853 steps per cycle of the fastest motion at relative tolerance `rtol`:
/// [`STEPS_PER_CYCLE_AT_1E_9`] scaled by `(1e-9 / rtol)^(1/8)`, at least 8.
pub fn steps_per_cycle(rtol: f64) -> f64 {
    let rtol = if rtol > 0.0 { rtol } else { 1e-16 };
    (STEPS_PER_CYCLE_AT_1E_9 * (1e-9 / rtol).powf(0.125)).max(8.0)
}

/// The estimated number of accepted DOP853 steps to integrate `system` over `duration`
/// time units under forcing of angular frequency at most `omega_max`, at tolerance `rtol`.
pub fn estimated_steps(system: &MechanicalSystem, duration: f64, omega_max: f64, rtol: f64) -> f64 {
    let rate = fastest_rate(system).max(omega_max);
    steps_per_cycle(rtol) * duration * rate / TAU
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::{Dop853, Dop853Options, Harmonic, HarmonicOde};
    use nalgebra::DMatrix;

    fn oscillator(k: f64, c: f64) -> MechanicalSystem {
        let one = |v| DMatrix::from_element(1, 1, v);
        MechanicalSystem::new(one(2.0), one(c), one(k), vec![1.0], vec![]).unwrap()
    }

    #[test]
    fn the_rates_of_a_single_oscillator_are_its_own() {
        // m = 2, k = 8: omega_n = 2 exactly; c = 0.4: decay scale c/m = 0.2.
        let s = oscillator(8.0, 0.4);
        assert!((frequency_scale(&s) - 2.0).abs() < 1e-12);
        assert!((fastest_rate(&s) - 2.0).abs() < 1e-12);
        assert!((fastest_rate(&oscillator(8.0, 10.0)) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_estimate_is_within_a_factor_two_of_the_steps_taken() {
        // A lightly damped oscillator forced at its resonance, integrated over 200 cycles.
        let s = oscillator(8.0, 0.04);
        for rtol in [1e-8, 1e-9, 1e-10] {
            let options = Dop853Options::default().with_tolerances(rtol, 1e-12);
            let mut solver = Dop853::new(2, options).unwrap();
            let mut ode = HarmonicOde::new(&s, Harmonic { omega: 2.0 });
            let duration = 200.0 * TAU / 2.0;
            let mut y = vec![0.0, 0.0];
            let stats = solver.integrate(&mut ode, 0.0, &mut y, duration).unwrap();
            let estimate = estimated_steps(&s, duration, 2.0, rtol);
            let ratio = estimate / stats.steps as f64;
            assert!(
                (0.5..2.0).contains(&ratio),
                "rtol {rtol}: {estimate} vs {}",
                stats.steps
            );
        }
    }
}

//! Direct time integration: the adaptive explicit integrator [`Dop853`] with dense output,
//! the first-order form of a forced [`MechanicalSystem`](crate::system::MechanicalSystem)
//! ([`ForcedOde`], [`HarmonicOde`]; the sliders of hysteretic elements are extra states), and the monodromy matrix and Floquet multipliers of a
//! periodic response ([`monodromy()`]); on top of these, steady states with their
//! classification ([`steady_state`]) and frequency sweeps ([`stepped_sweep`],
//! [`linear_sweep`]), and what an integration will cost ([`estimated_steps`]).

mod dop853;
mod mechanical;
mod monodromy;
mod steady;
mod sweep;
mod work;

pub use dop853::{Dop853, Dop853Options, Dop853Stats, OutputTimes};
pub use mechanical::{ForcedOde, Forcing, Harmonic, HarmonicOde};
pub use monodromy::{monodromy, Monodromy};
pub use steady::{
    classify_section, section_drift, steady_state, Classification, PoincareEvidence, SteadyState,
    SteadyStateOptions,
};
pub use sweep::{linear_sweep, omega_steps, stepped_sweep, LinearSweepOptions, SweepRecord};
pub use work::{
    estimated_steps, fastest_rate, frequency_scale, steps_per_cycle, STEPS_PER_CYCLE_AT_1E_9,
};

/// A first-order system `y' = f(t, y)`.
pub trait OdeSystem {
    /// The dimension of `y`.
    fn dim(&self) -> usize;
    /// Sets `dydt = f(t, y)`.
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]);
}

//! Direct time integration: the adaptive explicit integrator [`Dop853`] with dense output,
//! the first-order form of a forced [`MechanicalSystem`](crate::system::MechanicalSystem)
//! ([`ForcedOde`], [`HarmonicOde`]), and the monodromy matrix and Floquet multipliers of a
//! periodic response ([`monodromy()`]).

mod dop853;
mod mechanical;
mod monodromy;

pub use dop853::{Dop853, Dop853Options, Dop853Stats, OutputTimes};
pub use mechanical::{ForcedOde, Forcing, Harmonic, HarmonicOde};
pub use monodromy::{monodromy, Monodromy};

/// A first-order system `y' = f(t, y)`.
pub trait OdeSystem {
    /// The dimension of `y`.
    fn dim(&self) -> usize;
    /// Sets `dydt = f(t, y)`.
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]);
}

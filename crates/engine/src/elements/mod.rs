//! The nonlinear element laws a structure has, one family per file, each a scalar law of
//! the relative displacement `r = q[dof] − q[to]` (or `r = q[dof]` for a grounded element)
//! and its velocity `r'`. The force `f(r, r')` acts on `dof` and, with opposite sign, on
//! `to`; [`crate::system::NonlinearElement`] places a law between DOFs.
//!
//! | family | file | law | smooth? |
//! |---|---|---|---|
//! | actuator saturation | [`saturation`] | `F tanh(k r / F)` or `clamp(k r, −F, F)` | tanh: yes; hard: kinks |
//! | clearance / contact | [`gap`] | `k (|r| − g) sign(r)` beyond the gap `g`, one- or two-sided | kinks |
//! | Coulomb friction | [`friction`] | `μN tanh(r' / ε)` | yes (steep) |
//! | dampers | [`damper`] | `c |r'| r'` or `c r'³` | quadratic: `C¹`; cubic: polynomial |
//! | elastic dry friction | [`jenkins`] | spring `k` in series with a slider of limit `μN` | hysteretic |
//!
//! The memoryless laws give `f(r, r')` and its two partial derivatives pointwise. The
//! Jenkins element has memory (the slider position): the harmonic balance evaluates it
//! along the sampled period in order ([`Jenkins::periodic_loop`]) and the time integrator
//! carries its slider as an extra state ([`Jenkins::slider_rate`]).

pub mod damper;
pub mod friction;
pub mod gap;
pub mod jenkins;
pub mod saturation;

pub use damper::{Damper, DamperLaw};
pub use friction::Friction;
pub use gap::{Gap, GapSides};
pub use jenkins::{Jenkins, SLIPPING, UNANCHORED};
pub use saturation::{Saturation, SaturationShape};

/// Checks that a parameter is finite and positive (`> 0`), naming it.
pub(crate) fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{name}: must be finite and positive, got {v}"))
    }
}

/// Checks that a parameter is finite and non-negative (`≥ 0`), naming it.
pub(crate) fn non_negative(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{name}: must be finite and non-negative, got {v}"))
    }
}

#[cfg(test)]
pub(crate) mod testing {
    /// Central difference of `f` at `x`, step `h`.
    pub fn derivative(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
        (f(x + h) - f(x - h)) / (2.0 * h)
    }
}

//! Stability of periodic solutions: their Floquet exponents and multipliers.
//!
//! | module | method |
//! |---|---|
//! | [`hill`](mod@hill) | Hill's method on the harmonic-balance Jacobian (the paper's, sec. 2) |
//! | [`monodromy`](mod@monodromy) | the monodromy matrix of the variational equation along the orbit |
//! | [`reduced`] | Hill's method at large `N`: a Craig-Bampton model, exact at `λ = 0`, at condensed solutions |

pub mod hill;
pub mod monodromy;
pub mod reduced;

pub use hill::{hill, hill_with_jacobian};
pub use monodromy::monodromy;

use num_complex::Complex;

use crate::hb::HarmonicBalance;
use crate::EngineError;

/// How the stability of a solution of the full balance is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StabilityMethod {
    /// Hill's method ([`hill()`]), the paper's: a `2N(2H+1)` eigenproblem.
    #[default]
    Hill,
    /// The monodromy matrix along the orbit ([`monodromy()`]): `4N²` ODEs over a period,
    /// cheaper for small `N` and free of Hill's truncation of the perturbation.
    Monodromy,
}

impl StabilityMethod {
    /// The Floquet data of the solution `x` of `hb` at `omega` by this method.
    pub fn floquet(
        self,
        hb: &mut HarmonicBalance<'_>,
        x: &[f64],
        omega: f64,
    ) -> Result<Floquet, EngineError> {
        match self {
            Self::Hill => hill(hb, x, omega),
            Self::Monodromy => monodromy(hb, x, omega),
        }
    }
}

/// Floquet exponents and multipliers of one periodic solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Floquet {
    /// The `2N` selected exponents, sorted by decreasing real part.
    pub exponents: Vec<Complex<f64>>,
    /// `e^{λT}` for each exponent, same order.
    pub multipliers: Vec<Complex<f64>>,
    /// All exponents have a real part below `tolerance · Ω`.
    pub stable: bool,
}

impl Floquet {
    /// The largest real part of the exponents (positive when unstable).
    pub fn max_real(&self) -> f64 {
        self.exponents.first().map_or(f64::NEG_INFINITY, |l| l.re)
    }
}

/// Real parts below `STABILITY_TOLERANCE · Ω` count as stable: Hill exponents are accurate
/// to roughly the truncation error, and exactly neutral modes (undamped systems) should not
/// flicker between stable and unstable.
pub const STABILITY_TOLERANCE: f64 = 1e-9;

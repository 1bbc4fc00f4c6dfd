//! Stability of periodic solutions: their Floquet exponents and multipliers.
//!
//! | module | method |
//! |---|---|
//! | [`hill`](mod@hill) | Hill's method on the harmonic-balance Jacobian (the paper's, sec. 2) |
//! | [`monodromy`](mod@monodromy) | the monodromy matrix of the variational equation along the orbit |
//! | [`reduced`] | either on a Craig-Bampton model at large `N`, at condensed solutions (Hill's corrected to be exact at `λ = 0`) |
//!
//! [`StabilityMethod::Auto`], the default, is the monodromy matrix wherever it applies:
//! the same stability as Hill's method (tested point by point), several times cheaper, and
//! free of Hill's selection of exponents among truncated copies.

pub mod hill;
pub mod monodromy;
pub mod reduced;

pub use hill::{hill, hill_with_jacobian};
pub use monodromy::monodromy;

use num_complex::Complex;

use crate::hb::HarmonicBalance;
use crate::system::MechanicalSystem;
use crate::EngineError;

/// How the stability of a solution of the balance is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StabilityMethod {
    /// [`Self::Monodromy`] where the system is smooth and not stiff, [`Self::Hill`] with
    /// hysteretic elements (they have no smooth variational equation along the orbit) or
    /// stiff linear parts ([`Self::resolve`]); [`crate::frf::analyse`] also falls back to
    /// Hill's method where a fold has no multiplier `+1`, and the condensed balance's
    /// reduced model takes Hill's method ([`reduced::ReducedStability::new`]).
    #[default]
    Auto,
    /// Hill's method ([`hill()`]), the paper's: a `2N(2H+1)` eigenproblem.
    Hill,
    /// The monodromy matrix along the orbit ([`monodromy()`]): `4N²` ODEs over a period,
    /// cheaper for small `N` and free of Hill's truncation of the perturbation.
    Monodromy,
}

impl StabilityMethod {
    /// The method used for `system` with `harmonics` at frequencies from `omega` up:
    /// [`Self::Auto`] made concrete, Hill's method for a hysteretic system or where the
    /// monodromy would cost more ([`monodromy::cheaper_than_hill`]: a stiff linear part).
    pub fn resolve(self, system: &MechanicalSystem, harmonics: usize, omega: f64) -> Self {
        match self {
            Self::Auto
                if system.internal_states() > 0
                    || !monodromy::cheaper_than_hill(system, harmonics, omega) =>
            {
                Self::Hill
            }
            Self::Auto => Self::Monodromy,
            other => other,
        }
    }

    /// `auto`, `hill` or `monodromy`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Hill => "hill",
            Self::Monodromy => "monodromy",
        }
    }

    /// The Floquet data of the solution `x` of `hb` at `omega` by this method.
    pub fn floquet(
        self,
        hb: &mut HarmonicBalance<'_>,
        x: &[f64],
        omega: f64,
    ) -> Result<Floquet, EngineError> {
        match self.resolve(hb.system(), hb.harmonics(), omega) {
            Self::Hill => hill(hb, x, omega),
            _ => monodromy(hb, x, omega),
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

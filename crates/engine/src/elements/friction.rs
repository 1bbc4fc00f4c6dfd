//! Coulomb friction regularised by a hyperbolic tangent, `μN tanh(r' / ε)`: the sign of
//! the sliding velocity smoothed over a velocity scale `ε` (a viscous slope `μN / ε` near
//! rest). It never sticks; the [`super::Jenkins`] element models sticking.

use super::positive;

/// Regularised Coulomb friction of limit force `μN` and velocity scale `ε`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// `μN`, the sliding force.
    pub limit: f64,
    /// `ε`, the regularising velocity.
    pub regularisation: f64,
}

impl Friction {
    /// Checks `limit` and `regularisation` (finite, positive).
    pub fn check(&self) -> Result<(), String> {
        positive("limit", self.limit)?;
        positive("regularisation", self.regularisation)
    }

    /// The force at the relative velocity `rd`.
    pub fn force(&self, rd: f64) -> f64 {
        self.limit * (rd / self.regularisation).tanh()
    }

    /// `df/dr'` at `rd`: `μN / ε · (1 − tanh²(r'/ε))`.
    pub fn slope(&self, rd: f64) -> f64 {
        let t = (rd / self.regularisation).tanh();
        self.limit / self.regularisation * (1.0 - t * t)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::derivative;
    use super::*;

    #[test]
    fn slope_matches_finite_differences() {
        let f = Friction {
            limit: 0.4,
            regularisation: 0.01,
        };
        for rd in [-0.5, -0.012, -0.001, 0.0, 0.003, 0.02, 1.0] {
            let fd = derivative(|v| f.force(v), rd, 1e-9);
            assert!((fd - f.slope(rd)).abs() < 1e-5 * f.slope(0.0), "rd = {rd}");
        }
        assert!((f.force(1.0) - 0.4).abs() < 1e-12);
        assert!((f.slope(0.0) - 40.0).abs() < 1e-12);
        assert!(Friction {
            regularisation: 0.0,
            ..f
        }
        .check()
        .is_err());
    }
}

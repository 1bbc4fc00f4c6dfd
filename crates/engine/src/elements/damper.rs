//! Nonlinear viscous dampers: quadratic (`c |r'| r'`, the drag of a fluid at high Reynolds
//! number, or an orifice damper) and cubic (`c r'³`).

use super::positive;

/// The damping law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DamperLaw {
    /// `c |r'| r'`.
    Quadratic,
    /// `c r'³`.
    Cubic,
}

/// A nonlinear damper of coefficient `c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damper {
    pub coefficient: f64,
    pub law: DamperLaw,
}

impl Damper {
    /// Checks `coefficient` (finite, positive).
    pub fn check(&self) -> Result<(), String> {
        positive("coefficient", self.coefficient)
    }

    /// The force at the relative velocity `rd`.
    pub fn force(&self, rd: f64) -> f64 {
        let c = self.coefficient;
        match self.law {
            DamperLaw::Quadratic => c * rd.abs() * rd,
            DamperLaw::Cubic => c * rd * rd * rd,
        }
    }

    /// `df/dr'`: `2 c |r'|` or `3 c r'²`.
    pub fn slope(&self, rd: f64) -> f64 {
        let c = self.coefficient;
        match self.law {
            DamperLaw::Quadratic => 2.0 * c * rd.abs(),
            DamperLaw::Cubic => 3.0 * c * rd * rd,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::derivative;
    use super::*;

    #[test]
    fn slopes_match_finite_differences() {
        for law in [DamperLaw::Quadratic, DamperLaw::Cubic] {
            let d = Damper {
                coefficient: 0.7,
                law,
            };
            for rd in [-2.0, -0.3, 0.0, 0.01, 1.5] {
                let fd = derivative(|v| d.force(v), rd, 1e-6);
                assert!((fd - d.slope(rd)).abs() < 1e-6, "{law:?} rd = {rd}");
            }
            // Odd in the velocity: a damper dissipates.
            assert_eq!(d.force(-0.4), -d.force(0.4));
            assert!(d.force(0.4) > 0.0);
        }
        assert!(Damper {
            coefficient: -1.0,
            law: DamperLaw::Cubic
        }
        .check()
        .is_err());
    }
}

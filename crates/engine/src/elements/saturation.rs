//! Force saturation of an actuator: a spring `k r` whose force cannot exceed `F_max`
//! (e.g. an amplifier's current limit on a stiffness-feedback actuator).

use super::positive;

/// Shape of the saturation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaturationShape {
    /// `F_max tanh(k r / F_max)`: smooth, slope `k` at 0.
    Smooth,
    /// `clamp(k r, −F_max, F_max)`: linear up to the limit, then constant (kinks at
    /// `|r| = F_max / k`).
    Hard,
}

/// A saturated spring of initial stiffness `k` and limit force `F_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    pub stiffness: f64,
    pub limit: f64,
    pub shape: SaturationShape,
}

impl Saturation {
    /// Checks `stiffness` and `limit` (finite, positive).
    pub fn check(&self) -> Result<(), String> {
        positive("stiffness", self.stiffness)?;
        positive("limit", self.limit)
    }

    /// The force at `r`.
    pub fn force(&self, r: f64) -> f64 {
        let (k, f) = (self.stiffness, self.limit);
        match self.shape {
            SaturationShape::Smooth => f * (k * r / f).tanh(),
            SaturationShape::Hard => (k * r).clamp(-f, f),
        }
    }

    /// `df/dr` at `r` (for the hard shape, `k` strictly inside the limits, 0 outside and
    /// at them: the one-sided derivative towards the saturated side).
    pub fn slope(&self, r: f64) -> f64 {
        let (k, f) = (self.stiffness, self.limit);
        match self.shape {
            SaturationShape::Smooth => {
                let t = (k * r / f).tanh();
                k * (1.0 - t * t)
            }
            SaturationShape::Hard => {
                if (k * r).abs() < f {
                    k
                } else {
                    0.0
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::derivative;
    use super::*;

    #[test]
    fn slopes_match_finite_differences_and_limits_hold() {
        for shape in [SaturationShape::Smooth, SaturationShape::Hard] {
            let s = Saturation {
                stiffness: 3.0,
                limit: 0.6,
                shape,
            };
            for r in [-1.3, -0.3, -0.05, 0.0, 0.07, 0.19, 0.21, 2.0] {
                let fd = derivative(|x| s.force(x), r, 1e-7);
                assert!((fd - s.slope(r)).abs() < 1e-6, "{shape:?} r = {r}");
                assert!(s.force(r).abs() <= 0.6);
            }
            // Odd, slope k at 0, and the limit far out.
            assert!((s.force(0.01) + s.force(-0.01)).abs() < 1e-15);
            assert_eq!(s.slope(0.0), 3.0);
            assert!((s.force(100.0) - 0.6).abs() < 1e-12);
        }
        let hard = Saturation {
            stiffness: 3.0,
            limit: 0.6,
            shape: SaturationShape::Hard,
        };
        assert!((hard.force(0.1) - 0.3).abs() < 1e-15);
        assert_eq!(hard.force(0.5), 0.6);
        assert!(Saturation { limit: 0.0, ..hard }.check().is_err());
        assert!(Saturation {
            stiffness: f64::NAN,
            ..hard
        }
        .check()
        .is_err());
    }
}

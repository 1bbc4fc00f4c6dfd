//! A piecewise-linear spring with a clearance: no force while `|r|` is inside the gap,
//! a contact stiffness `k` beyond it. Two-sided (a rattling mass between two stops) or
//! one-sided (a single stop, e.g. a beam touching a support).

use super::{non_negative, positive};

/// Which sides have a stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GapSides {
    /// Stops at `r = ±g`: `f = k (|r| − g) sign(r)` for `|r| > g`.
    Both,
    /// One stop at `r = +g`: `f = k (r − g)` for `r > g`.
    Positive,
    /// One stop at `r = −g`: `f = k (r + g)` for `r < −g`.
    Negative,
}

/// A contact spring of stiffness `k` behind a clearance `g ≥ 0` (`g = 0` with one side is a
/// bilinear spring).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    pub stiffness: f64,
    pub gap: f64,
    pub sides: GapSides,
}

impl Gap {
    /// Checks `stiffness` (finite, positive) and `gap` (finite, non-negative).
    pub fn check(&self) -> Result<(), String> {
        positive("stiffness", self.stiffness)?;
        non_negative("gap", self.gap)
    }

    /// The force at `r`.
    pub fn force(&self, r: f64) -> f64 {
        let (k, g) = (self.stiffness, self.gap);
        match self.sides {
            GapSides::Both if r > g => k * (r - g),
            GapSides::Both if r < -g => k * (r + g),
            GapSides::Positive if r > g => k * (r - g),
            GapSides::Negative if r < -g => k * (r + g),
            _ => 0.0,
        }
    }

    /// `df/dr` at `r`: `k` in contact, 0 in the gap (and exactly at a stop).
    pub fn slope(&self, r: f64) -> f64 {
        let g = self.gap;
        let contact = match self.sides {
            GapSides::Both => r.abs() > g,
            GapSides::Positive => r > g,
            GapSides::Negative => r < -g,
        };
        if contact {
            self.stiffness
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::derivative;
    use super::*;

    #[test]
    fn force_and_slope_of_each_side() {
        for sides in [GapSides::Both, GapSides::Positive, GapSides::Negative] {
            let g = Gap {
                stiffness: 5.0,
                gap: 0.2,
                sides,
            };
            for r in [-1.0, -0.25, -0.1, 0.0, 0.15, 0.3, 2.0] {
                let fd = derivative(|x| g.force(x), r, 1e-7);
                assert!((fd - g.slope(r)).abs() < 1e-6, "{sides:?} r = {r}");
            }
        }
        let both = Gap {
            stiffness: 5.0,
            gap: 0.2,
            sides: GapSides::Both,
        };
        assert!((both.force(0.3) - 0.5).abs() < 1e-15);
        assert!((both.force(-0.3) + 0.5).abs() < 1e-15);
        assert_eq!(both.force(0.19), 0.0);
        let up = Gap {
            sides: GapSides::Positive,
            ..both
        };
        assert_eq!(up.force(-0.3), 0.0);
        assert!((up.force(0.3) - 0.5).abs() < 1e-15);
        let down = Gap {
            sides: GapSides::Negative,
            ..both
        };
        assert_eq!(down.force(0.3), 0.0);
        assert!(Gap { gap: -0.1, ..both }.check().is_err());
        assert!(Gap { gap: 0.0, ..both }.check().is_ok());
        assert!(Gap {
            stiffness: 0.0,
            ..both
        }
        .check()
        .is_err());
    }
}

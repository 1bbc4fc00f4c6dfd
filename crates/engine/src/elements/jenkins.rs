//! Elastic dry friction, the Jenkins element: a spring `k` in series with a Coulomb slider
//! of limit force `μN`. With the slider at `z`, the force is `f = k (r − z)`; the slider
//! sticks while `|f| < μN` and slips (moving with `r`, `f = ±μN`) otherwise. In discrete
//! form it is the play operator of half-width `δ = μN / k`:
//! `z_j = clamp(z_{j−1}, r_j − δ, r_j + δ)`, `f_j = k (r_j − z_j)`
//! (Krack & Gross, *Harmonic Balance for Nonlinear Vibration Problems*, Springer 2019,
//! §3.2 and the elastic dry friction element of their NLvib code; Brokate & Sprekels,
//! *Hysteresis and Phase Transitions*, 1996, ch. 2, for the play operator).
//!
//! For `r = a cos θ` with `a > δ` the loop in the `(r, f)` plane is a parallelogram of
//! width `2 (a − δ)` at height `±μN`: it dissipates [`Jenkins::dissipated_per_cycle`]
//! `= 4 μN (a − δ)` per cycle.
//!
//! **In the harmonic balance** ([`Jenkins::periodic_loop`]) the sampled period is run
//! twice from the slider at rest at `z = 0`: once the input has passed its maximum and its
//! minimum the state no longer depends on where it started, so the second pass is the
//! periodic loop. Its derivative follows the stick/slip sequence: a slipping sample has
//! `∂f_j/∂r = 0`; a sticking one has `f_j = k (r_j − r_s) ± μN` with `s` the last slip (its
//! *anchor*), so `∂f_j/∂r_j = k`, `∂f_j/∂r_s = −k`; one that never slipped has
//! `∂f_j/∂r_j = k` (the slider stays at 0).
//!
//! **In time integration** the slider position `z` is an extra state of the ODE
//! (`y = [q, q', z]`, see [`crate::time::ForcedOde`]) with the rate
//! [`Jenkins::slider_rate`]: `z' = r'` while slipping outwards, else 0.

use super::positive;

/// `anchor` value of a slipping sample in [`Jenkins::periodic_loop`].
pub const SLIPPING: usize = usize::MAX;
/// `anchor` value of a sticking sample whose slider never slipped (`z = 0`).
pub const UNANCHORED: usize = usize::MAX - 1;

/// A Jenkins element: spring `k` in series with a slider of limit force `μN`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jenkins {
    pub stiffness: f64,
    /// `μN`, the slip force.
    pub limit: f64,
}

impl Jenkins {
    /// Checks `stiffness` and `limit` (finite, positive).
    pub fn check(&self) -> Result<(), String> {
        positive("stiffness", self.stiffness)?;
        positive("limit", self.limit)
    }

    /// `δ = μN / k`, the spring's stretch at slip.
    pub fn slip_distance(&self) -> f64 {
        self.limit / self.stiffness
    }

    /// The force `clamp(k (r − z), −μN, μN)` with the slider at `z` (the clamp removes the
    /// integrator's overshoot at a slip onset).
    pub fn force(&self, r: f64, z: f64) -> f64 {
        (self.stiffness * (r - z)).clamp(-self.limit, self.limit)
    }

    /// `∂f/∂r` with the slider held at `z`: `k` while sticking, 0 at the limit.
    pub fn slope(&self, r: f64, z: f64) -> f64 {
        if (self.stiffness * (r - z)).abs() < self.limit {
            self.stiffness
        } else {
            0.0
        }
    }

    /// `z'` for the time integrator: `r'` when the spring is at the limit and `r` moves
    /// outwards (slip), 0 otherwise (stick, or unloading at the limit).
    pub fn slider_rate(&self, r: f64, rd: f64, z: f64) -> f64 {
        let f = self.stiffness * (r - z);
        if (f >= self.limit && rd > 0.0) || (f <= -self.limit && rd < 0.0) {
            rd
        } else {
            0.0
        }
    }

    /// The periodic hysteresis loop along the samples `r` of one period, in order: the
    /// forces into `force` and, per sample, its `anchor` ([`SLIPPING`], [`UNANCHORED`] or
    /// the index of the last slip sample), which gives the derivatives (module doc).
    /// `r`, `force` and `anchor` have one length.
    pub fn periodic_loop(&self, r: &[f64], force: &mut [f64], anchor: &mut [usize]) {
        let delta = self.slip_distance();
        let mut z = 0.0;
        let mut last = UNANCHORED;
        for pass in 0..2 {
            for (j, &rj) in r.iter().enumerate() {
                let slip = if z < rj - delta {
                    z = rj - delta;
                    Some(self.limit)
                } else if z > rj + delta {
                    z = rj + delta;
                    Some(-self.limit)
                } else {
                    None
                };
                if slip.is_some() {
                    last = j;
                }
                if pass == 1 {
                    force[j] = slip.unwrap_or(self.stiffness * (rj - z));
                    anchor[j] = if slip.is_some() { SLIPPING } else { last };
                }
            }
        }
    }

    /// Energy dissipated per cycle of `r = a cos θ` (any phase): `4 μN (a − δ)` for
    /// `a > δ`, 0 otherwise (the parallelogram loop of the module doc).
    pub fn dissipated_per_cycle(&self, amplitude: f64) -> f64 {
        let a = amplitude.abs();
        let delta = self.slip_distance();
        if a > delta {
            4.0 * self.limit * (a - delta)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn samples(ns: usize, f: impl Fn(f64) -> f64) -> Vec<f64> {
        (0..ns).map(|j| f(TAU * j as f64 / ns as f64)).collect()
    }

    fn run(e: &Jenkins, r: &[f64]) -> (Vec<f64>, Vec<usize>) {
        let mut f = vec![0.0; r.len()];
        let mut a = vec![0; r.len()];
        e.periodic_loop(r, &mut f, &mut a);
        (f, a)
    }

    #[test]
    fn dissipated_energy_is_the_parallelogram_area() {
        // ∮ f dr over the sampled loop (trapezoids) against 4 μN (a − μN/k).
        let e = Jenkins {
            stiffness: 2.0,
            limit: 0.3,
        };
        for (a, phase, offset) in [(0.5, 0.0, 0.0), (0.2, 1.1, 0.4), (3.0, -0.7, -1.0)] {
            let ns = 8192;
            let r = samples(ns, |t| offset + a * (t + phase).cos());
            let (f, _) = run(&e, &r);
            let w: f64 = (0..ns)
                .map(|j| {
                    let n = (j + 1) % ns;
                    0.5 * (f[j] + f[n]) * (r[n] - r[j])
                })
                .sum();
            let exact = e.dissipated_per_cycle(a);
            assert!((w - exact).abs() < 1e-5 * exact, "a = {a}: {w} vs {exact}");
        }
        // Below the slip amplitude the loop closes: no dissipation.
        let r = samples(512, |t| 0.1 * t.cos());
        let (f, anchors) = run(&e, &r);
        assert!(anchors.iter().all(|&s| s == UNANCHORED));
        assert!(f.iter().zip(&r).all(|(f, r)| (f - 2.0 * r).abs() < 1e-15));
        assert_eq!(e.dissipated_per_cycle(0.1), 0.0);
    }

    #[test]
    fn the_loop_is_periodic_whatever_sample_starts_the_period() {
        // Rotating the samples rotates the forces: the loop is the periodic one, not a
        // transient from the starting state.
        let e = Jenkins {
            stiffness: 1.5,
            limit: 0.2,
        };
        let ns = 200;
        let r = samples(ns, |t| 0.3 + 0.4 * t.cos() + 0.15 * (3.0 * t + 0.4).sin());
        let (f, _) = run(&e, &r);
        for shift in [1, 37, 150] {
            let rotated: Vec<f64> = (0..ns).map(|j| r[(j + shift) % ns]).collect();
            let (g, _) = run(&e, &rotated);
            for j in 0..ns {
                assert!((g[j] - f[(j + shift) % ns]).abs() < 1e-14, "shift {shift}");
            }
        }
        assert!(f.iter().all(|v| v.abs() <= 0.2 + 1e-15));
    }

    #[test]
    fn anchors_give_the_derivatives_of_the_loop() {
        let e = Jenkins {
            stiffness: 1.5,
            limit: 0.2,
        };
        let ns = 64;
        let r = samples(ns, |t| 0.4 * (t + 0.05).cos() + 0.1 * (2.0 * t).sin());
        let (f, anchors) = run(&e, &r);
        assert!(anchors.iter().any(|&s| s == SLIPPING));
        assert!(anchors.iter().any(|&s| s < ns));
        let h = 1e-7;
        for m in 0..ns {
            let (mut rp, mut rm) = (r.clone(), r.clone());
            rp[m] += h;
            rm[m] -= h;
            let (fp, _) = run(&e, &rp);
            let (fm, _) = run(&e, &rm);
            for j in 0..ns {
                let fd = (fp[j] - fm[j]) / (2.0 * h);
                let analytic = match anchors[j] {
                    SLIPPING => 0.0,
                    UNANCHORED => {
                        if j == m {
                            1.5
                        } else {
                            0.0
                        }
                    }
                    s => (if j == m { 1.5 } else { 0.0 }) - if s == m { 1.5 } else { 0.0 },
                };
                assert!(
                    (fd - analytic).abs() < 1e-6,
                    "df{j}/dr{m}: {fd} vs {analytic}"
                );
            }
        }
        let _ = f;
    }

    #[test]
    fn slider_rate_follows_stick_and_slip() {
        let e = Jenkins {
            stiffness: 2.0,
            limit: 0.3,
        };
        assert_eq!(e.slider_rate(0.1, 1.0, 0.0), 0.0); // sticking
        assert_eq!(e.slider_rate(0.15, 1.0, 0.0), 1.0); // at +μN, loading: slip
        assert_eq!(e.slider_rate(0.15, -1.0, 0.0), 0.0); // at +μN, unloading: stick
        assert_eq!(e.slider_rate(-0.2, -0.5, 0.0), -0.5);
        assert_eq!(e.force(0.2, 0.0), 0.3);
        assert_eq!(e.slope(0.2, 0.0), 0.0);
        assert_eq!(e.slope(0.1, 0.0), 2.0);
        assert!(Jenkins { limit: -1.0, ..e }.check().is_err());
    }
}

//! The complete H-infinity design for one gain: every quantity of eq. (9)-(20) and
//! (36)-(37), the exact minimax, and (for a dimensional plant) eq. (4) back to physical
//! units. This is what `nppf tune` reports.

use serde::Serialize;

use super::lppf::{
    alpha_1, alpha_2, alpha_opt, check_gain, fixed_points, g_max, peak_bound, MU_OPT,
};
use super::minimax::{fixed_point_peak, minimax};
use super::nppf::{beta_opt_exact, beta_opt_series};
use crate::error::PpfError;
use crate::model::Setup;

/// The design, normalised and (when a plant is given) dimensional.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// The normalised design (depends on g only).
    pub normalised: NormalisedDesign,
    /// The design in physical units; `None` without a plant.
    pub dimensional: Option<DimensionalDesign>,
    /// `delta` (eq. 4) for each excitation level; `None` without a plant.
    pub excitation_levels: Option<Vec<Level>>,
}

/// The normalised design for gain g.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NormalisedDesign {
    /// Normalised gain g (eq. 4).
    pub g: f64,
    /// Eq. (11).
    pub mu_opt: f64,
    /// Eq. (12).
    pub alpha_1: f64,
    /// Eq. (13).
    pub alpha_2: f64,
    /// Eq. (14).
    pub alpha_opt: f64,
    /// Eq. (9)-(10) at `mu = mu_opt`.
    pub fixed_points: [f64; 2],
    /// Eq. (15), `sqrt(2 / g)`.
    pub peak_bound: f64,
    /// Eq. (20) at `mu = mu_opt`.
    pub g_max: f64,
    /// Eq. (37) as printed.
    pub beta_opt_series: f64,
    /// The root of eq. (36) from the corrected first-order balance.
    pub beta_opt_exact: f64,
    /// The exact minimax tuning of the linear controller.
    pub minimax: MinimaxDesign,
    /// The true `max |y1|` of the fixed-point design (mu_opt, alpha_opt).
    pub fixed_point_peak: f64,
    /// The frequency Omega where that maximum is.
    pub fixed_point_peak_frequency: f64,
}

/// The exact minimax tuning.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimaxDesign {
    /// Optimal mu.
    pub mu: f64,
    /// Optimal alpha.
    pub alpha: f64,
    /// The minimal `max |y1|`.
    pub peak: f64,
    /// Frequencies Omega of the equal active peaks.
    pub peak_frequencies: Vec<f64>,
}

/// The fixed-point design in physical units (eq. 4 inverted).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimensionalDesign {
    /// `omega_1 = sqrt(k_t / m1)` (rad/s).
    pub omega_1: f64,
    /// `omega_f = mu_opt omega_1` (rad/s).
    pub omega_f: f64,
    /// `alpha_opt` (dimensionless, as in eq. 3).
    pub alpha: f64,
    /// `kappa` from `beta_opt_series` (eq. 4, 37).
    pub kappa_series: f64,
    /// `kappa` from `beta_opt_exact` (eq. 4, 36).
    pub kappa_exact: f64,
}

/// One excitation level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Level {
    /// F_d (N).
    pub force: f64,
    /// `delta = k3 F_d^2 / k_t^3` (eq. 4).
    pub delta: f64,
}

impl Design {
    /// The normalised design for gain `g` in `(0, 1)`, without a plant.
    pub fn from_gain(g: f64) -> Result<Self, PpfError> {
        Ok(Self {
            normalised: NormalisedDesign::new(g)?,
            dimensional: None,
            excitation_levels: None,
        })
    }

    /// The design for a plant, gain g1 and excitation levels; `g = g1 / (k_t omega_1^2)`
    /// must be in `(0, 1)`.
    pub fn from_setup(setup: &Setup) -> Result<Self, PpfError> {
        let plant = &setup.plant;
        let g = plant.normalised_gain(setup.controller.g1);
        PpfError::check(
            "controller.g1",
            setup.controller.g1,
            &format!(
                "such that g = g1 / (k_t omega_1^2) is in (0, 1), the stable range of \
                 eq. (20) with mu = 1: below k_t omega_1^2 = {:.6e} (here g = {g:.6})",
                plant.k_t() * plant.omega_1().powi(2)
            ),
            |_| g > 0.0 && g < 1.0,
        )?;
        let normalised = NormalisedDesign::new(g)?;
        let omega_1 = plant.omega_1();
        let dimensional = DimensionalDesign {
            omega_1,
            omega_f: normalised.mu_opt * omega_1,
            alpha: normalised.alpha_opt,
            kappa_series: plant.kappa(normalised.beta_opt_series),
            kappa_exact: plant.kappa(normalised.beta_opt_exact),
        };
        let levels = setup
            .excitation
            .levels
            .iter()
            .map(|&force| Level {
                force,
                delta: plant.delta(force),
            })
            .collect();
        Ok(Self {
            normalised,
            dimensional: Some(dimensional),
            excitation_levels: Some(levels),
        })
    }
}

impl NormalisedDesign {
    /// Every normalised quantity for gain `g` in `(0, 1)`.
    pub fn new(g: f64) -> Result<Self, PpfError> {
        let g = check_gain(g)?;
        let (f1, f2) = fixed_points(MU_OPT, g);
        let m = minimax(g)?;
        let fp = fixed_point_peak(g);
        Ok(Self {
            g,
            mu_opt: MU_OPT,
            alpha_1: alpha_1(g),
            alpha_2: alpha_2(g),
            alpha_opt: alpha_opt(g),
            fixed_points: [f1, f2],
            peak_bound: peak_bound(g),
            g_max: g_max(MU_OPT),
            beta_opt_series: beta_opt_series(g),
            beta_opt_exact: beta_opt_exact(g)?,
            minimax: MinimaxDesign {
                mu: m.mu,
                alpha: m.alpha,
                peak: m.peak,
                peak_frequencies: m.active.iter().map(|p| p.omega).collect(),
            },
            fixed_point_peak: fp.value,
            fixed_point_peak_frequency: fp.omega,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_design_is_consistent_with_eq_4() {
        let s = Setup::table1();
        let d = Design::from_setup(&s).unwrap();
        let dim = d.dimensional.unwrap();
        let p = &s.plant;
        // kappa back to beta through eq. (4) as printed there.
        let beta = dim.kappa_series * p.k_t() / (p.k3 * dim.omega_1.powi(6));
        assert!((beta / d.normalised.beta_opt_series - 1.0).abs() < 1e-12);
        assert!((dim.omega_1 - (270.27f64 / 0.093).sqrt()).abs() < 1e-12);
        assert_eq!(d.excitation_levels.unwrap().len(), 7);
    }

    #[test]
    fn too_large_a_gain_is_refused_naming_g1() {
        let mut s = Setup::table1();
        s.controller.g1 *= 30.0;
        let e = Design::from_setup(&s).unwrap_err().to_string();
        assert!(e.starts_with("controller.g1: must be such that g"), "{e}");
    }
}

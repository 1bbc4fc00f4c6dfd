//! The dimensional model (eq. 1-3), its normalisation (eq. 4), and the paper's test bed
//! (Table 1).
//!
//! Dimensional model:
//! `m1 x'' + c1 x' + (k1 + k2) x + k3 x^3 = F_d cos(omega t) + g1 u_a` (eq. 1-2) and
//! `u_a'' + 2 alpha omega_f u_a' + omega_f^2 u_a + kappa u_a^3 = x` (eq. 3), where the
//! primary's modal damping `c1 = 2 zeta sqrt(k_t m1)` is the 1 % that section 2.4 adds.
//! Normalised (eq. 4-6): `y1'' + 2 zeta y1' + y1 + delta y1^3 - g y2 = cos(Omega tau)`,
//! `y2'' + 2 alpha mu y2' + mu^2 y2 + delta beta y2^3 - y1 = 0`.

use serde::Deserialize;

use crate::error::PpfError;

/// The primary Duffing oscillator with its actuator stiffness (eq. 1).
///
/// Only `k_t = k1 + k2` enters the model (eq. 4). In a configuration file either `k1`
/// (with optional `k2`, default 0) or `k_t` is given; `k_t` alone is stored as
/// `k1 = k_t, k2 = 0`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "PlantFields")]
pub struct Plant {
    /// Modal mass m1 (kg).
    pub m1: f64,
    /// Linear stiffness of the mount k1 (N/m).
    pub k1: f64,
    /// Stiffness of the actuator k2 (N/m).
    pub k2: f64,
    /// Cubic stiffness k3 (N/m^3).
    pub k3: f64,
    /// Modal damping ratio of the primary (section 2.4); 0 for the undamped model.
    pub zeta: f64,
}

/// The keys a configuration file may give for a [`Plant`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlantFields {
    m1: f64,
    k1: Option<f64>,
    k2: Option<f64>,
    k_t: Option<f64>,
    k3: f64,
    #[serde(default)]
    zeta: f64,
}

impl TryFrom<PlantFields> for Plant {
    type Error = PpfError;

    fn try_from(f: PlantFields) -> Result<Self, PpfError> {
        let (k1, k2) = match (f.k1, f.k2, f.k_t) {
            (Some(k1), k2, None) => (k1, k2.unwrap_or(0.0)),
            (None, None, Some(k_t)) => (PpfError::positive("plant.k_t", k_t)?, 0.0),
            (None, _, None) => {
                return Err(PpfError::Config(
                    "plant: give either k1 (and optionally k2) or k_t".into(),
                ))
            }
            _ => {
                return Err(PpfError::Config(
                    "plant.k_t: give either k1 (and optionally k2) or k_t, not both".into(),
                ))
            }
        };
        Plant::new(f.m1, k1, k2, f.k3, f.zeta)
    }
}

impl Plant {
    /// A validated plant: `m1, k1, k3 > 0`, `k2 >= 0`, `0 <= zeta < 1`, all finite.
    pub fn new(m1: f64, k1: f64, k2: f64, k3: f64, zeta: f64) -> Result<Self, PpfError> {
        Ok(Self {
            m1: PpfError::positive("plant.m1", m1)?,
            k1: PpfError::positive("plant.k1", k1)?,
            k2: PpfError::check("plant.k2", k2, "non-negative", |v| v >= 0.0)?,
            k3: PpfError::positive("plant.k3", k3)?,
            zeta: PpfError::check("plant.zeta", zeta, "in [0, 1)", |v| (0.0..1.0).contains(&v))?,
        })
    }

    /// Total linear stiffness `k_t = k1 + k2` (eq. 4).
    pub fn k_t(&self) -> f64 {
        self.k1 + self.k2
    }

    /// Natural frequency `omega_1 = sqrt(k_t / m1)` (rad/s, eq. 4).
    pub fn omega_1(&self) -> f64 {
        (self.k_t() / self.m1).sqrt()
    }

    /// Normalised gain `g = g1 / (k_t omega_1^2)` (eq. 4).
    pub fn normalised_gain(&self, g1: f64) -> f64 {
        g1 / (self.k_t() * self.omega_1().powi(2))
    }

    /// Normalised nonlinearity of the primary `delta = k3 F_d^2 / k_t^3` (eq. 4).
    pub fn delta(&self, force: f64) -> f64 {
        self.k3 * force * force / self.k_t().powi(3)
    }

    /// Normalised controller nonlinearity `beta = kappa k_t / (k3 omega_1^6)` (eq. 4).
    pub fn beta(&self, kappa: f64) -> f64 {
        kappa * self.k_t() / (self.k3 * self.omega_1().powi(6))
    }

    /// Dimensional controller cubic coefficient `kappa = beta k3 omega_1^6 / k_t`, the
    /// inverse of eq. (4).
    pub fn kappa(&self, beta: f64) -> f64 {
        beta * self.k3 * self.omega_1().powi(6) / self.k_t()
    }
}

/// The NPPF controller (eq. 2-3); the LPPF controller is `kappa = 0`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// Feedback gain g1 (N per unit of u_a).
    pub g1: f64,
    /// Filter frequency omega_f (rad/s).
    pub omega_f: f64,
    /// Filter damping ratio alpha.
    pub alpha: f64,
    /// Cubic coefficient kappa of the compensator.
    #[serde(default)]
    pub kappa: f64,
}

impl Controller {
    /// A validated controller: `g1, omega_f > 0`, `alpha, kappa >= 0`, all finite.
    pub fn new(g1: f64, omega_f: f64, alpha: f64, kappa: f64) -> Result<Self, PpfError> {
        let non_negative = |v: f64| v >= 0.0;
        Ok(Self {
            g1: PpfError::positive("controller.g1", g1)?,
            omega_f: PpfError::positive("controller.omega_f", omega_f)?,
            alpha: PpfError::check("controller.alpha", alpha, "non-negative", non_negative)?,
            kappa: PpfError::check("controller.kappa", kappa, "non-negative", non_negative)?,
        })
    }
}

/// Only the gain of the controller: what a design starts from (the rest is tuned).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, try_from = "GainFields")]
pub struct ControllerGain {
    /// Feedback gain g1 (eq. 2).
    pub g1: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GainFields {
    g1: f64,
}

impl TryFrom<GainFields> for ControllerGain {
    type Error = PpfError;

    fn try_from(f: GainFields) -> Result<Self, PpfError> {
        Ok(Self {
            g1: PpfError::positive("controller.g1", f.g1)?,
        })
    }
}

/// Harmonic excitation levels F_d (N) of `F_d cos(omega t)` (eq. 1).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, try_from = "ExcitationFields")]
pub struct Excitation {
    /// Force amplitudes F_d (N), each positive.
    pub levels: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ExcitationFields {
    levels: Vec<f64>,
}

impl TryFrom<ExcitationFields> for Excitation {
    type Error = PpfError;

    fn try_from(f: ExcitationFields) -> Result<Self, PpfError> {
        Excitation::new(f.levels)
    }
}

/// Most excitation levels a design takes: each costs three responses (none, LPPF, NPPF)
/// and a structure design three more per spillover mode; 100 levels is the beam's design
/// about 30 times over (several minutes), a curve of levels drawn finer than any plot.
pub const MAX_LEVELS: usize = 100;

impl Excitation {
    /// Validated levels: at most [`MAX_LEVELS`], every F_d finite and positive.
    pub fn new(levels: Vec<f64>) -> Result<Self, PpfError> {
        if levels.len() > MAX_LEVELS {
            return Err(PpfError::Config(format!(
                "excitation.levels: at most {MAX_LEVELS} levels, got {}",
                levels.len()
            )));
        }
        for (i, &f) in levels.iter().enumerate() {
            PpfError::positive(&format!("excitation.levels[{i}]"), f)?;
        }
        Ok(Self { levels })
    }
}

/// The normalised parameters of eq. (4), with the two that normalisation leaves as they
/// are (alpha, and the primary's damping ratio zeta).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalised {
    /// `omega_1 = sqrt(k_t / m1)` (rad/s): the time scale `tau = omega_1 t`.
    pub omega_1: f64,
    /// `mu = omega_f / omega_1`.
    pub mu: f64,
    /// `g = g1 / (k_t omega_1^2)`.
    pub g: f64,
    /// `delta = k3 F_d^2 / k_t^3`.
    pub delta: f64,
    /// `beta = kappa k_t / (k3 omega_1^6)`.
    pub beta: f64,
    /// Controller damping ratio alpha (unchanged by eq. 4).
    pub alpha: f64,
    /// Primary damping ratio zeta (unchanged by eq. 4).
    pub zeta: f64,
}

impl Normalised {
    /// Eq. (4): the normalised parameters of `plant` with `controller` at force level `force`.
    pub fn from_dimensional(
        plant: &Plant,
        controller: &Controller,
        force: f64,
    ) -> Result<Self, PpfError> {
        let omega_1 = plant.omega_1();
        Ok(Self {
            omega_1,
            mu: controller.omega_f / omega_1,
            g: plant.normalised_gain(controller.g1),
            delta: plant.delta(PpfError::positive("force", force)?),
            beta: plant.beta(controller.kappa),
            alpha: controller.alpha,
            zeta: plant.zeta,
        })
    }

    /// Inverse of eq. (4): the plant (as `k1 = k_t, k2 = 0`) and controller with these
    /// normalised parameters, total stiffness `k_t` and force level `force`:
    /// `m1 = k_t / omega_1^2`, `k3 = delta k_t^3 / F_d^2`, `g1 = g k_t omega_1^2`,
    /// `omega_f = mu omega_1`, `kappa = beta k3 omega_1^6 / k_t`.
    pub fn to_dimensional(&self, k_t: f64, force: f64) -> Result<(Plant, Controller), PpfError> {
        let k_t = PpfError::positive("k_t", k_t)?;
        let force = PpfError::positive("force", force)?;
        let w2 = self.omega_1 * self.omega_1;
        let plant = Plant::new(
            k_t / w2,
            k_t,
            0.0,
            self.delta * k_t.powi(3) / (force * force),
            self.zeta,
        )?;
        let controller = Controller::new(
            self.g * k_t * w2,
            self.mu * self.omega_1,
            self.alpha,
            plant.kappa(self.beta),
        )?;
        Ok((plant, controller))
    }
}

/// The experimental test bed of section 3 (Table 1): the built-in default design input.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setup {
    /// The primary system.
    pub plant: Plant,
    /// The controller gain the design starts from.
    pub controller: ControllerGain,
    /// The excitation levels to report delta for.
    #[serde(default = "no_excitation")]
    pub excitation: Excitation,
}

fn no_excitation() -> Excitation {
    Excitation { levels: Vec::new() }
}

impl Setup {
    /// Table 1: `m1 = 0.093 kg`, `k_t = 270.27 N/m`, `k3 = 2e8 N/m^3`, 1 % modal damping,
    /// `g1 = 39000`, `F_d = 4, 8, 12, 16.5, 20, 23, 27 mN`.
    pub fn table1() -> Self {
        Self {
            plant: Plant {
                m1: 0.093,
                k1: 270.27,
                k2: 0.0,
                k3: 2e8,
                zeta: 0.01,
            },
            controller: ControllerGain { g1: 39000.0 },
            excitation: Excitation {
                levels: vec![4e-3, 8e-3, 12e-3, 16.5e-3, 20e-3, 23e-3, 27e-3],
            },
        }
    }
}

/// The values Table 1 prints, kept as data to show beside the computed ones (NOTES.md:
/// they are rounded, or a few percent off what eq. (4), (14) and (37) give).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table1Printed {
    /// Normalised gain, printed "(g = 0.05)".
    pub g: f64,
    /// Printed alpha_opt.
    pub alpha_opt: f64,
    /// Printed kappa_opt.
    pub kappa_opt: f64,
    /// Printed beta_opt.
    pub beta_opt: f64,
    /// Printed delta for each excitation level of [`Setup::table1`], in order.
    pub deltas: [f64; 7],
}

/// Table 1 as printed.
pub const TABLE1_PRINTED: Table1Printed = Table1Printed {
    g: 0.05,
    alpha_opt: 0.1391,
    kappa_opt: 1.8283e15,
    beta_opt: 0.099,
    deltas: [0.00017, 0.00067, 0.0015, 0.003, 0.0042, 0.0056, 0.0077],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn more_levels_than_the_budget_are_refused_naming_the_key() {
        assert!(Excitation::new(vec![0.01; MAX_LEVELS]).is_ok());
        let e = Excitation::new(vec![0.01; 500]).unwrap_err().to_string();
        assert_eq!(e, "excitation.levels: at most 100 levels, got 500");
    }

    #[test]
    fn round_trip_dimensional_normalised() {
        let plant = Plant::new(0.2, 300.0, 50.0, 3e7, 0.02).unwrap();
        let controller = Controller::new(5e4, 40.0, 0.12, 2e14).unwrap();
        let n = Normalised::from_dimensional(&plant, &controller, 0.01).unwrap();
        let (p2, c2) = n.to_dimensional(plant.k_t(), 0.01).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
        assert!(close(p2.m1, plant.m1) && close(p2.k_t(), plant.k_t()));
        assert!(close(p2.k3, plant.k3) && p2.zeta == plant.zeta);
        assert!(close(c2.g1, controller.g1) && close(c2.omega_f, controller.omega_f));
        assert!(close(c2.kappa, controller.kappa) && c2.alpha == controller.alpha);
        let n2 = Normalised::from_dimensional(&p2, &c2, 0.01).unwrap();
        for (a, b) in [
            (n.omega_1, n2.omega_1),
            (n.mu, n2.mu),
            (n.g, n2.g),
            (n.delta, n2.delta),
            (n.beta, n2.beta),
        ] {
            assert!(close(a, b), "{a} vs {b}");
        }
    }

    #[test]
    fn normalisation_by_hand() {
        // m1 = 1, k_t = 4: omega_1 = 2; g = g1 / 16; delta = k3 F^2 / 64;
        // beta = kappa * 4 / (k3 * 64).
        let plant = Plant::new(1.0, 3.0, 1.0, 2.0, 0.0).unwrap();
        let c = Controller::new(8.0, 3.0, 0.1, 32.0).unwrap();
        let n = Normalised::from_dimensional(&plant, &c, 0.5).unwrap();
        assert_eq!((n.omega_1, n.mu, n.g), (2.0, 1.5, 0.5));
        assert_eq!((n.delta, n.beta), (2.0 * 0.25 / 64.0, 1.0));
    }

    #[test]
    fn table1_normalised_values_are_near_the_printed_ones() {
        let s = Setup::table1();
        let g = s.plant.normalised_gain(s.controller.g1);
        assert!((g - TABLE1_PRINTED.g).abs() < 0.001, "g = {g}");
        for (f, printed) in s.excitation.levels.iter().zip(TABLE1_PRINTED.deltas) {
            let d = s.plant.delta(*f);
            assert!(
                (d / printed - 1.0).abs() < 0.1,
                "delta {d} vs printed {printed}"
            );
        }
    }

    #[test]
    fn invalid_values_name_the_field() {
        let e = Plant::new(0.0, 1.0, 0.0, 1.0, 0.0).unwrap_err();
        assert!(
            e.to_string().starts_with("plant.m1: must be positive"),
            "{e}"
        );
        let e = Plant::new(1.0, f64::NAN, 0.0, 1.0, 0.0).unwrap_err();
        assert!(
            e.to_string().starts_with("plant.k1: must be a finite"),
            "{e}"
        );
        let e = Plant::new(1.0, 1.0, -1.0, 1.0, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("plant.k2"), "{e}");
        let e = Controller::new(1.0, 1.0, -0.1, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("controller.alpha"), "{e}");
        let e = Excitation::new(vec![0.01, -0.02]).unwrap_err();
        assert!(e.to_string().starts_with("excitation.levels[1]"), "{e}");
    }
}

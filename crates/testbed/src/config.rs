//! What the test bed is made of (section 3, Table 1, Figure 7): the beam's first mode,
//! the four contributions to the actuator command and their switches, the sensor, and
//! the controller tuned by the code of section 2.

use nppf_controller::Params;
use nppf_ppf::model::{ControllerGain, Setup};
use nppf_ppf::tuning::design::Design;
use nppf_ppf::PpfError;

use crate::error::TestbedError;

/// Table 1's negative-damping gain `g_neg = 0.6`, read as N s/m (the paper gives no unit):
/// the loop feeds `g_neg x'` back positively.
pub const G_NEG_TABLE1: f64 = 0.6;

/// Which compensator closes the loop (contribution iv of Figure 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ControllerKind {
    /// No control force.
    None,
    /// The linear PPF: eq. (3) with `kappa = 0`.
    #[default]
    Lppf,
    /// The nonlinear PPF: eq. (3) with its cubic branch.
    Nppf,
}

/// Which value of the NPPF's normalised cubic coefficient beta the tuning uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BetaRule {
    /// Eq. (37) as printed, `beta = 2 g - 9/16 g^2` (Table 1's `beta_opt = 0.099`).
    #[default]
    Series,
    /// The root of eq. (36) from the corrected first-order balance (NOTES.md).
    Exact,
}

/// How the controller is derived from the design of section 2: the optimum
/// (`mu = 1`, eq. 11; `alpha_opt`, eq. 14; `beta_opt`, eq. 37 or 36, turned into kappa by
/// eq. 4), with multipliers for the parameter studies of Figures 8, 9 and 11.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// The compensator.
    pub kind: ControllerKind,
    /// Feedback gain g1 (eq. 2); `None` takes the setup's (Table 1: 39000). The tuning is
    /// redone for this gain (alpha_opt and beta_opt depend on `g = g1 / (k_t omega_1^2)`).
    pub g1: Option<f64>,
    /// `alpha = alpha_ratio * alpha_opt` (Figure 8: 1/100 to 100).
    pub alpha_ratio: f64,
    /// `kappa = kappa_ratio * kappa_opt` (Figure 11: 1/4 to 4); NPPF only.
    pub kappa_ratio: f64,
    /// Which beta_opt.
    pub beta: BetaRule,
}

impl Default for Tuning {
    /// The optimal LPPF at the setup's gain, beta from eq. (37).
    fn default() -> Self {
        Self {
            kind: ControllerKind::Lppf,
            g1: None,
            alpha_ratio: 1.0,
            kappa_ratio: 1.0,
            beta: BetaRule::Series,
        }
    }
}

impl Tuning {
    /// The optimal controller of this kind.
    pub fn optimal(kind: ControllerKind) -> Self {
        Self {
            kind,
            ..Self::default()
        }
    }
}

/// The compensator of the loop and its parameters (eq. 2-3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Which compensator; with [`ControllerKind::None`] the parameters are not used, and
    /// with [`ControllerKind::Lppf`] `kappa` is not used.
    pub kind: ControllerKind,
    /// `g1`, `omega_f` (rad/s), `alpha`, `kappa`.
    pub params: Params,
}

impl ControllerConfig {
    /// The controller that `tuning` derives from the design of `setup` (section 2).
    pub fn tuned(setup: &Setup, tuning: &Tuning) -> Result<Self, TestbedError> {
        let omega_1 = setup.plant.omega_1();
        if tuning.kind == ControllerKind::None {
            return Ok(Self {
                kind: ControllerKind::None,
                params: Params {
                    g1: 0.0,
                    omega_f: omega_1,
                    alpha: 0.0,
                    kappa: 0.0,
                },
            });
        }
        let alpha_ratio = TestbedError::positive("tuning.alpha_ratio", tuning.alpha_ratio)?;
        let kappa_ratio = TestbedError::non_negative("tuning.kappa_ratio", tuning.kappa_ratio)?;
        let mut setup = setup.clone();
        if let Some(g1) = tuning.g1 {
            setup.controller = ControllerGain {
                g1: TestbedError::positive("tuning.g1", g1)?,
            };
        }
        let dim = Design::from_setup(&setup)?
            .dimensional
            .ok_or_else(|| PpfError::Config("tuning: the design has no dimensional part".into()))?;
        let kappa_opt = match tuning.beta {
            BetaRule::Series => dim.kappa_series,
            BetaRule::Exact => dim.kappa_exact,
        };
        Ok(Self {
            kind: tuning.kind,
            params: Params {
                g1: setup.controller.g1,
                omega_f: dim.omega_f,
                alpha: alpha_ratio * dim.alpha,
                kappa: match tuning.kind {
                    ControllerKind::Nppf => kappa_ratio * kappa_opt,
                    _ => 0.0,
                },
            },
        })
    }
}

/// The switches of Figure 7: each contribution to the actuator command can be turned off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Branches {
    /// (i) the disturbance force.
    pub disturbance: bool,
    /// (ii) the artificial cubic spring `-k3 x^3` of the Duffing oscillator.
    pub cubic_spring: bool,
    /// (iii) the negative-damping loop `+g_neg x'`.
    pub negative_damping: bool,
    /// (iv) the control force `g1 h(x)`.
    pub control: bool,
}

impl Default for Branches {
    /// All four on, as in section 3.2.
    fn default() -> Self {
        Self {
            disturbance: true,
            cubic_spring: true,
            negative_damping: true,
            control: true,
        }
    }
}

/// An analogue-to-digital converter: `bits` bits over `[-full_scale, full_scale)`,
/// rounding to the nearest level and saturating at the ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// Half the input range (m).
    pub full_scale: f64,
    /// Resolution, 1 to 52 bits.
    pub bits: u32,
}

/// The eddy-current sensor as the loop sees it: the tip displacement at each sample,
/// plus optional Gaussian noise, then an optional ADC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Standard deviation of white Gaussian measurement noise (m); 0 for none.
    pub noise_rms: f64,
    /// Quantisation; `None` for an ideal converter.
    pub adc: Option<Adc>,
    /// Seed of the noise generator (runs are repeatable).
    pub seed: u64,
}

impl Default for Sensor {
    /// An ideal sensor: no noise, no quantisation.
    fn default() -> Self {
        Self {
            noise_rms: 0.0,
            adc: None,
            seed: 0x5EED,
        }
    }
}

/// One mode of a multi-mode plant in mass-normalised modal coordinates:
/// `q'' + (2 zeta omega + g_neg input^2) q' + omega^2 q = input F`, read by the sensor as
/// `output q`. `input` and `output` are the mass-normalised shape's values at the actuator
/// and the sensor (`b^T phi_r`, `c^T phi_r`; equal when collocated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantMode {
    /// Natural frequency omega_r (rad/s).
    pub omega: f64,
    /// Net modal damping ratio with the negative-damping loop on (see [`PlantModel`]).
    pub zeta: f64,
    /// `b^T phi_r` (1/sqrt(kg)).
    pub input: f64,
    /// `c^T phi_r` (1/sqrt(kg)).
    pub output: f64,
}

/// The modes a multi-mode plant keeps and the quasi-static rest.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalPlant {
    /// The kept modes, at least one.
    pub modes: Vec<PlantMode>,
    /// Residual flexibility `c^T K^-1 b - sum_kept output_r input_r / omega_r^2` (m/N) of
    /// the modes left out, seen at the sensor as the quasi-static response to the held
    /// force (the static correction of mode acceleration: Dickens, Nakagawa & Wittbrodt,
    /// Computers & Structures 62, 1997); 0 for plain truncation.
    pub residual_flexibility: f64,
}

/// The structure under the actuator.
///
/// The inherent (eddy-current) damping that the negative-damping loop cancels, `g_neg`, is
/// a dashpot at the actuator; in modal coordinates only its diagonal `g_neg input_r^2` is
/// kept, so that each mode stays its own exact 2-state block. With one mode this is
/// exactly [`PlantModel::SingleMode`] (`input = output = 1 / sqrt(m1)`); with several,
/// the loop's `g_neg x'` also couples the modes by `g_neg input_r output_s` (r != s),
/// a second-order effect on each mode when the modes are well separated (the test bed
/// beam's sweep envelope at 16.5 mN is within 0.5 % of the single-mode bed's).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum PlantModel {
    /// The beam's first mode, `m1 x'' + c x' + k_t x = F` (section 3, Table 1).
    #[default]
    SingleMode,
    /// A multi-mode structure in modal coordinates; `m1`, `k_t` and `zeta` of
    /// [`BedConfig`] are then only the tuning's (and the summary's) single-mode model.
    Modes(ModalPlant),
}

/// The complete test bed of section 3 (Figure 7).
///
/// The plant is the beam's first mode, `m1 x'' + c x' + k_t x = F` with the inherent
/// damping `c = g_neg + 2 zeta sqrt(k_t m1)` (eddy currents and air, section 3), so that
/// the negative-damping loop leaves the net modal damping ratio `zeta` identified with it
/// on (Table 1: 1 %). `F` is the actuator command, held over each sample, the sum of the
/// four contributions of [`Branches`].
#[derive(Debug, Clone, PartialEq)]
pub struct BedConfig {
    /// Modal mass m1 (kg), Table 1: 0.093.
    pub m1: f64,
    /// Modal stiffness k_t (N/m), Table 1: 270.27.
    pub k_t: f64,
    /// Cubic stiffness k3 of the artificial spring (N/m^3), Table 1: 2e8.
    pub k3: f64,
    /// Net modal damping ratio with the negative-damping loop on, Table 1: 0.01.
    pub zeta: f64,
    /// Negative-damping gain g_neg (N s/m), Table 1: 0.6.
    pub g_neg: f64,
    /// Corner frequency (Hz) of a first-order low-pass after the backward difference
    /// that estimates `x'` for the negative-damping loop; `None` for the bare difference.
    pub derivative_cutoff_hz: Option<f64>,
    /// The controller.
    pub controller: ControllerConfig,
    /// Loop rate (Hz), 10 kHz as the paper's dSpace loop.
    pub sample_rate: f64,
    /// The sensor.
    pub sensor: Sensor,
    /// The switches of Figure 7.
    pub branches: Branches,
    /// A run stops with [`TestbedError::Unstable`] when `|x|` exceeds this (m).
    pub max_displacement: f64,
    /// The plant: the first mode (default) or several modes.
    pub plant: PlantModel,
}

impl BedConfig {
    /// The bed for a design input (`nppf_ppf` setup: Table 1 or a configuration file),
    /// with the controller derived by `tuning`, `g_neg` of Table 1 and an ideal sensor at
    /// 10 kHz; the setup's `zeta` is the net damping.
    pub fn from_setup(setup: &Setup, tuning: &Tuning) -> Result<Self, TestbedError> {
        let p = &setup.plant;
        Ok(Self {
            m1: p.m1,
            k_t: p.k_t(),
            k3: p.k3,
            zeta: p.zeta,
            g_neg: G_NEG_TABLE1,
            derivative_cutoff_hz: None,
            controller: ControllerConfig::tuned(setup, tuning)?,
            sample_rate: 10_000.0,
            sensor: Sensor::default(),
            branches: Branches::default(),
            max_displacement: 0.1,
            plant: PlantModel::SingleMode,
        })
    }

    /// The test bed of Table 1 with the controller of `tuning`.
    pub fn table1(tuning: &Tuning) -> Result<Self, TestbedError> {
        Self::from_setup(&Setup::table1(), tuning)
    }

    /// `omega_1 = sqrt(k_t / m1)` (rad/s, eq. 4).
    pub fn omega_1(&self) -> f64 {
        (self.k_t / self.m1).sqrt()
    }

    /// The inherent damping of the beam, `c = g_neg + 2 zeta sqrt(k_t m1)` (N s/m).
    pub fn inherent_damping(&self) -> f64 {
        self.g_neg + 2.0 * self.zeta * (self.k_t * self.m1).sqrt()
    }
}

impl Default for BedConfig {
    /// Table 1 with the optimal LPPF.
    fn default() -> Self {
        Self::table1(&Tuning::default()).expect("Table 1 is a valid design")
    }
}

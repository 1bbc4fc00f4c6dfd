//! What `frf` and `simulate` share: the PPF system's flags (eq. 4-6 with the tuning of
//! eq. 11, 14, 36-37), or a general system file, and frequency ranges.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use nppf_engine::system::MechanicalSystem;
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::{json, Value};

use crate::system_file;

/// Which controller acts on the Duffing oscillator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    Lppf,
    Nppf,
    None,
}

/// How β is chosen when `--beta` is not given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BetaRule {
    /// Eq. (37) as printed: β = 2g − 9/16 g².
    Series,
    /// The root of the equal-peak condition (36) at first order in δ.
    Exact,
}

/// The PPF system's parameters, shared by `frf` and `simulate`.
#[derive(Args, Debug, Clone)]
pub struct PpfArgs {
    /// Controller on the Duffing oscillator.
    #[arg(long, value_enum, default_value = "nppf")]
    pub controller: ControllerArg,
    /// Normalised gain g (eq. 4), in (0, mu^2).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub g: f64,
    /// Normalised nonlinearity delta = k3 F_d^2 / k_t^3 (eq. 4).
    #[arg(long, default_value_t = 0.003, allow_negative_numbers = true)]
    pub delta: f64,
    /// Cubic coefficient beta of the NPPF (eq. 6); default from --beta-rule.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "beta_rule")]
    pub beta: Option<f64>,
    /// Rule for beta when --beta is not given.
    #[arg(long, value_enum, default_value = "series")]
    pub beta_rule: BetaRule,
    /// Frequency ratio mu; default eq. (11): 1.
    #[arg(long, allow_negative_numbers = true)]
    pub mu: Option<f64>,
    /// Controller damping alpha; default eq. (14).
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: Option<f64>,
    /// Modal damping ratio of the primary (section 2.4: 1 %).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub zeta: f64,
}

impl PpfArgs {
    /// The normalised parameters, tuned by eq. (11), (14) and (37)/(36) unless overridden.
    pub fn normalised(&self) -> Result<Normalised> {
        let finite = |name: &str, v: f64| -> Result<f64> {
            if v.is_finite() {
                Ok(v)
            } else {
                bail!("--{name}: must be a finite number, got {v}")
            }
        };
        let g = finite("g", self.g)?;
        let mu = finite("mu", self.mu.unwrap_or(1.0))?;
        if mu <= 0.0 {
            bail!("--mu: must be positive, got {mu}");
        }
        if self.controller != ControllerArg::None && !(g > 0.0 && g < mu * mu) {
            bail!(
                "--g: must be in (0, mu^2) = (0, {}) for a stable loop (eq. 20), got {g}",
                mu * mu
            );
        }
        let delta = finite("delta", self.delta)?;
        if delta < 0.0 {
            bail!("--delta: must be non-negative, got {delta}");
        }
        let zeta = finite("zeta", self.zeta)?;
        if zeta < 0.0 {
            bail!("--zeta: must be non-negative, got {zeta}");
        }
        let alpha = match self.alpha {
            Some(a) => finite("alpha", a)?,
            None if g > 0.0 && g < 1.0 => lppf::alpha_opt(g),
            None => bail!("--alpha: eq. (14) needs 0 < g < 1; give --alpha"),
        };
        if alpha <= 0.0 {
            bail!("--alpha: must be positive, got {alpha}");
        }
        let beta = match (self.beta, self.beta_rule) {
            (Some(b), _) => finite("beta", b)?,
            (None, BetaRule::Series) => nppf::beta_opt_series(g),
            (None, BetaRule::Exact) => nppf::beta_opt_exact(g)?,
        };
        Ok(Normalised {
            omega_1: 1.0,
            mu,
            g,
            delta,
            beta,
            alpha,
            zeta,
        })
    }

    pub fn control(&self) -> Control {
        match self.controller {
            ControllerArg::Lppf => Control::Lppf,
            ControllerArg::Nppf => Control::Nppf,
            ControllerArg::None => Control::None,
        }
    }
}

/// Parses `MIN:MAX`.
pub fn parse_range(flag: &str, text: &str) -> Result<[f64; 2]> {
    let (a, b) = text
        .split_once(':')
        .with_context(|| format!("{flag}: expected MIN:MAX, got {text:?}"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<f64>()
            .with_context(|| format!("{flag}: {s:?} is not a number"))
    };
    let (lo, hi) = (parse(a)?, parse(b)?);
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > 0.0) {
        bail!("{flag}: both ends must be positive and finite, got {text}");
    }
    if lo == hi {
        bail!("{flag}: the range {text} is empty");
    }
    Ok([lo, hi])
}

/// The system to solve: the PPF system or a general system file, with DOF names, the
/// file's analysis settings and a JSON description of the parameters.
pub struct SystemChoice {
    pub system: MechanicalSystem,
    pub dof_names: Vec<String>,
    pub analysis: system_file::Analysis,
    pub description: Value,
}

impl SystemChoice {
    pub fn from_args(ppf: &PpfArgs, system: Option<&PathBuf>) -> Result<Self> {
        Ok(match system {
            Some(path) => {
                let loaded = system_file::load(path)?;
                Self {
                    dof_names: (0..loaded.system.dofs()).map(|i| format!("q{i}")).collect(),
                    description: json!({ "system_file": path.display().to_string() }),
                    system: loaded.system,
                    analysis: loaded.analysis,
                }
            }
            None => {
                let p = ppf.normalised()?;
                let control = ppf.control();
                Self {
                    system: normalised_system(&p, control)?,
                    dof_names: if control == Control::None {
                        vec!["y1".into()]
                    } else {
                        vec!["y1".into(), "y2".into()]
                    },
                    analysis: system_file::Analysis::default(),
                    description: json!({
                        "controller": format!("{:?}", ppf.controller).to_lowercase(),
                        "g": p.g, "mu": p.mu, "alpha": p.alpha, "delta": p.delta,
                        "beta": if control == Control::Nppf { p.beta } else { 0.0 }, "zeta": p.zeta,
                    }),
                }
            }
        })
    }

    /// The output DOF: the flag, else the file's `analysis.output_dof`, else 0; checked.
    pub fn output_dof(&self, flag: Option<usize>) -> Result<usize> {
        let d = flag.or(self.analysis.output_dof).unwrap_or(0);
        if d >= self.system.dofs() {
            bail!(
                "--output-dof: {d} is out of range (the system has {} DOFs, counted from 0)",
                self.system.dofs()
            );
        }
        Ok(d)
    }
}

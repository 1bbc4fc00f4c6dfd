//! `nppf frf`: frequency responses by harmonic balance and pseudo-arclength continuation,
//! with Hill stability and located bifurcations (section 2.4), for the PPF system of
//! eq. (5)-(6) or a general system file.
//!
//! Output: CSV (one row per point: branch, Ω, stability, max |q| and first-harmonic
//! amplitude per DOF) on stdout or `--out FILE`; or `--json`, one object with `branches`,
//! `bifurcations` and `peaks`.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use nppf_engine::continuation::{ContinuationOptions, Termination};
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions};
use nppf_engine::hb::{amplitude_h1, max_abs, HbOptions};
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

/// Arguments of `nppf frf`.
#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub ppf: PpfArgs,
    /// A general system file (TOML) instead of the PPF system.
    #[arg(long, value_name = "FILE.toml")]
    pub system: Option<PathBuf>,
    /// Number of harmonics H (default 5, or the file's analysis.harmonics).
    #[arg(long)]
    pub harmonics: Option<usize>,
    /// Frequency range MIN:MAX (default 0.6:1.5, or the file's analysis.omega).
    #[arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// DOF whose amplitude is the response (default 0: y1).
    #[arg(long)]
    pub output_dof: Option<usize>,
    /// Largest continuation step (scaled arclength).
    #[arg(long, default_value_t = 0.1)]
    pub max_step: f64,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of CSV.
    #[arg(long)]
    pub json: bool,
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

/// A system to analyse, with names for its DOFs and the analysis settings.
pub struct Problem {
    pub system: MechanicalSystem,
    pub dof_names: Vec<String>,
    pub harmonics: usize,
    pub omega: [f64; 2],
    pub output_dof: usize,
    pub description: Value,
}

impl Problem {
    /// The PPF system or a general system file, with command-line overrides.
    pub fn from_args(
        ppf: &PpfArgs,
        system: Option<&PathBuf>,
        harmonics: Option<usize>,
        omega: Option<&str>,
        output_dof: Option<usize>,
    ) -> Result<Self> {
        let omega_flag = omega.map(|o| parse_range("--omega", o)).transpose()?;
        let (system, dof_names, analysis, description) = match system {
            Some(path) => {
                let loaded = system_file::load(path)?;
                let names = (0..loaded.system.dofs()).map(|i| format!("q{i}")).collect();
                let desc = json!({ "system_file": path.display().to_string() });
                (loaded.system, names, loaded.analysis, desc)
            }
            None => {
                let p = ppf.normalised()?;
                let control = ppf.control();
                let system = normalised_system(&p, control)?;
                let names = if control == Control::None {
                    vec!["y1".into()]
                } else {
                    vec!["y1".into(), "y2".into()]
                };
                let desc = json!({
                    "controller": format!("{:?}", ppf.controller).to_lowercase(),
                    "g": p.g, "mu": p.mu, "alpha": p.alpha, "delta": p.delta,
                    "beta": if control == Control::Nppf { p.beta } else { 0.0 }, "zeta": p.zeta,
                });
                (system, names, system_file::Analysis::default(), desc)
            }
        };
        let harmonics = harmonics.or(analysis.harmonics).unwrap_or(5);
        if harmonics == 0 {
            bail!("--harmonics: must be at least 1");
        }
        let omega = omega_flag.or(analysis.omega).unwrap_or([0.6, 1.5]);
        let output_dof = output_dof.or(analysis.output_dof).unwrap_or(0);
        if output_dof >= system.dofs() {
            bail!("--output-dof: {output_dof} is out of range (the system has {} DOFs, counted from 0)", system.dofs());
        }
        Ok(Self {
            system,
            dof_names,
            harmonics,
            omega,
            output_dof,
            description,
        })
    }

    pub fn frf_options(&self, max_step: f64) -> Result<FrfOptions> {
        if !(max_step > 0.0 && max_step <= 1.0) {
            bail!("--max-step: must be in (0, 1], got {max_step}");
        }
        let defaults = ContinuationOptions::default();
        Ok(FrfOptions {
            hb: HbOptions {
                harmonics: self.harmonics,
                time_samples: None,
            },
            continuation: ContinuationOptions {
                omega_start: self.omega[0],
                omega_end: self.omega[1],
                max_step,
                initial_step: defaults.initial_step.min(max_step),
                ..defaults
            },
            skip_stability: false,
        })
    }
}

/// A computed frequency response with the problem it belongs to.
pub struct Computed {
    pub response: FrequencyResponse,
    pub peaks: Vec<nppf_engine::frf::Peak>,
}

/// Runs the analysis of a problem, with a spinner on stderr.
pub fn compute(problem: &Problem, options: &FrfOptions) -> Result<Computed> {
    let bar = crate::progress::spinner("continuation");
    let response = frequency_response(&problem.system, options, |p| {
        bar.set_message(format!("Omega = {:.4}", p.omega));
        bar.tick();
    })?;
    bar.finish_and_clear();
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let peaks = peaks(&problem.system, options, &response, |x| max_abs(x, n, h, d))?;
    Ok(Computed { response, peaks })
}

fn termination(t: &Termination) -> String {
    match t {
        Termination::Completed => "completed".into(),
        Termination::LeftRange { omega } => format!("left the range at Omega = {omega}"),
        Termination::StepTooSmall { omega } => format!("step below the minimum at Omega = {omega}"),
        Termination::MaxPoints { omega } => format!("too many points, stopped at Omega = {omega}"),
    }
}

/// The JSON object of `nppf frf --json`.
pub fn to_json(problem: &Problem, c: &Computed) -> Value {
    let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
    let r = &c.response;
    let points: Vec<Value> = r
        .points()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            json!({
                "omega": p.omega,
                "amplitude": max_abs(&p.x, n, h, d),
                "amplitude_h1": amplitude_h1(&p.x, n, d),
                "amplitudes": (0..n).map(|k| max_abs(&p.x, n, h, k)).collect::<Vec<_>>(),
                "stable": r.stable(i),
            })
        })
        .collect();
    json!({
        "parameters": problem.description,
        "harmonics": h,
        "output_dof": problem.dof_names[d],
        "branches": [{
            "id": 0,
            "complete": r.branch.termination.is_complete(),
            "termination": termination(&r.branch.termination),
            "points": points,
        }],
        "bifurcations": r.bifurcations.iter().map(|b| json!({
            "kind": b.kind.name(),
            "branch": 0,
            "omega": b.omega,
            "amplitude": max_abs(&b.x, n, h, d),
            "critical_multipliers": b.critical_multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "peaks": c.peaks.iter().map(|p| json!({ "branch": 0, "omega": p.omega, "amplitude": p.amplitude })).collect::<Vec<_>>(),
    })
}

/// The CSV of `nppf frf`: `branch,omega,stable,max_<dof>...,h1_<dof>...`.
pub fn write_csv(mut w: impl Write, problem: &Problem, c: &Computed) -> Result<()> {
    let (n, h) = (problem.system.dofs(), problem.harmonics);
    let names = &problem.dof_names;
    let header: Vec<String> = ["branch".into(), "omega".into(), "stable".into()]
        .into_iter()
        .chain(names.iter().map(|s| format!("max_{s}")))
        .chain(names.iter().map(|s| format!("h1_{s}")))
        .collect();
    writeln!(w, "{}", header.join(","))?;
    let r = &c.response;
    for (i, p) in r.points().iter().enumerate() {
        let stable = r.stable(i).map_or("", |s| if s { "1" } else { "0" });
        let maxes = (0..n).map(|k| format!("{:.10e}", max_abs(&p.x, n, h, k)));
        let h1s = (0..n).map(|k| format!("{:.10e}", amplitude_h1(&p.x, n, k)));
        let row: Vec<String> = ["0".into(), format!("{:.10}", p.omega), stable.into()]
            .into_iter()
            .chain(maxes)
            .chain(h1s)
            .collect();
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}

/// Runs `nppf frf`.
pub fn run(args: &FrfArgs) -> Result<()> {
    let problem = Problem::from_args(
        &args.ppf,
        args.system.as_ref(),
        args.harmonics,
        args.omega.as_deref(),
        args.output_dof,
    )?;
    let options = problem.frf_options(args.max_step)?;
    let computed = compute(&problem, &options)?;
    if !computed.response.branch.termination.is_complete() {
        eprintln!(
            "warning: the branch is incomplete ({}); the output holds what was computed",
            termination(&computed.response.branch.termination)
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&to_json(&problem, &computed))?
        );
    } else if let Some(path) = &args.out {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        write_csv(std::io::BufWriter::new(file), &problem, &computed)?;
    } else {
        write_csv(std::io::stdout().lock(), &problem, &computed)?;
    }
    Ok(())
}

//! `loci`: where the isola of the LPPF or NPPF system is born and merges with the main
//! branch as δ grows, and the folds in the (Ω, δ) plane ([`nppf_ppf::loci`], section 2.4,
//! Figures 5-6); or, for a general system file, the loci in (Ω, s) of its folds and
//! Neimark-Sacker points, s the factor of every nonlinear force.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::max_abs;
use nppf_engine::hb::HbOptions;
use nppf_engine::locus::{continue_seeds, Family, LocusOptions, Seed};
use nppf_ppf::loci::{FoldPoint, Loci, Parameter};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::Control;
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::{json, Value};

use crate::check::{refuse_ignored, warn_isola_resolution};
use crate::json::ensure_finite;
use crate::params::{parse_interval, parse_range, MAX_CONTROLLER_PARAMETER, MAX_DELTA, MIN_GAIN};
use crate::progress::{Progress, Stage};
use crate::text::num;

/// The most `grid_points`: each grid value costs a response and an isola search, about
/// [`SECONDS_PER_GRID_POINT`] (measured: 40 values in 5.9 s, 10 in 1.9 s).
pub const MAX_GRID_POINTS: usize = 400;
/// Seconds a grid value costs (measured on the 2-core reference machine).
pub const SECONDS_PER_GRID_POINT: f64 = 0.15;
/// The largest `scale` end: a nonlinear force 1000 times the file's.
pub const MAX_SCALE: f64 = 1000.0;

/// The flags of `flags` that were given.
fn given(flags: &[(&'static str, bool)]) -> Vec<&'static str> {
    flags
        .iter()
        .filter_map(|(f, given)| given.then_some(*f))
        .collect()
}

/// A number for a message: short, `NaN` and `inf` as themselves.
fn shown(v: f64) -> String {
    if v.is_finite() {
        num(v)
    } else {
        v.to_string()
    }
}

/// The controllers with an isola story.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum LociController {
    Lppf,
    Nppf,
}

impl LociController {
    /// `LPPF` or `NPPF`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lppf => "LPPF",
            Self::Nppf => "NPPF",
        }
    }
}

/// How the NPPF's β is chosen (`loci` always uses μ = 1 and α_opt of eq. 11 and 14): the
/// PPF parameters' rule (one definition for every command).
pub use crate::params::BetaRule as LociBetaRule;

/// The parameter continued with Ω.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum LociParameter {
    Delta,
    Beta,
    G,
}

/// What `loci` computes. Its defaults differ from `frf`'s on purpose: the LPPF, whose
/// isola section 2.4 describes; Ω up to 2.4, where the isola and the detuned resonance lie
/// for δ up to 0.01; and δ = 0.008 for `parameter = beta|g`, where eq. (37)'s NPPF has
/// merged with its isola, so that raising β splits it off again and kills it.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct LociRequest {
    /// The controller (default the LPPF, whose isola section 2.4 describes; `frf`'s
    /// default is the NPPF of Figure 4(b)).
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub controller: Option<LociController>,
    /// Normalised gain g in [1e-6, 1) [default: 0.05]; μ, α and β from eq. (11), (14)
    /// and (37).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub g: Option<f64>,
    /// Modal damping ratio of the primary, in [0, 1) [default: 0.01].
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub zeta: Option<f64>,
    /// Frequency range MIN:MAX of each response (default 0.6:2.4, wider than `frf`'s
    /// 0.6:1.5 so as to hold the isola and the detuned resonance for δ up to 0.01; with
    /// `--system`, the file's `[analysis] omega`).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    #[serde(deserialize_with = "crate::params::range_text")]
    pub omega: Option<String>,
    /// The second parameter of the loci, beside Ω (β: NPPF only; g: μ and α of the
    /// `--g` design held) [default: delta].
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub parameter: Option<LociParameter>,
    /// δ in (0, 1] when the parameter is β or g (default 0.008: eq. (37)'s NPPF has
    /// merged with its isola there, so the isola's split and death in β both show);
    /// refused with `--parameter delta`.
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub delta: Option<f64>,
    /// Range MIN:MAX of the parameter whose grid values seed the loci (default
    /// 0.0005:0.01 for δ, 0.01:0.4 for β, 0.01:0.2 for g, each doubled, spacing kept, while
    /// an isola still exists at its end, up to δ = 0.04, β = 3.2, g = 0.8; a range given
    /// here is kept as it is). Allowed: δ in (0, 1], β in (0, 100], g in (0, 1).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)
    )]
    #[serde(deserialize_with = "crate::params::range_text")]
    pub grid: Option<String>,
    /// Number of evenly spaced grid values, 2 to 400 (each costs about 0.15 s; over the
    /// default range before it is widened) [default: 20].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub grid_points: Option<usize>,
    /// Rule for the NPPF's β: eq. (37) or the root of eq. (36) [default: series]; refused
    /// with the LPPF and with `--parameter beta`.
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub beta_rule: Option<LociBetaRule>,
    /// A general system file (TOML, as `nppf frf --system`): the loci in (Ω, s), s the
    /// factor of every nonlinear force, through the folds and Neimark-Sacker points of its
    /// response at s = 1 (the PPF flags are then not used).
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub system: Option<PathBuf>,
    /// With `--system` only: range MIN:MAX of the nonlinear scale s, 0 < MIN < 1 < MAX
    /// <= 1000 [default: 0.1:2].
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    #[serde(deserialize_with = "crate::params::range_text")]
    pub scale: Option<String>,
}

/// The loci of the PPF system in (Ω, parameter).
#[derive(Debug, Clone, PartialEq)]
pub struct PpfLoci {
    pub controller: LociController,
    /// The PPF system at the grid's values: μ = 1, α_opt (eq. 11, 14), β by the rule (0
    /// for the LPPF), the fixed δ (or the first grid value's place holder).
    pub system: Normalised,
    /// The grid as run: its start and its end after any widening.
    pub grid: [f64; 2],
    /// The loci, isola events and critical points ([`nppf_ppf::loci::loci_until_gone`]).
    pub loci: Loci,
    /// The largest δ up to which the equal peaks stay within 2 % (`parameter = delta`).
    pub equal_peak_bandwidth: Option<f64>,
    /// The bandwidth reached the grid's end: only a lower bound.
    pub equal_peak_bandwidth_at_grid_end: bool,
}

/// A fold's extremum in s on a general system's locus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleExtremum {
    /// A cusp (`|dΩ/ds|` small there) rather than a plain extremum.
    pub cusp: bool,
    /// A largest s rather than a smallest.
    pub maximum: bool,
    /// False when the extremum's search did not converge.
    pub located: bool,
    pub omega: f64,
    pub scale: f64,
    /// max |q| of the output DOF there.
    pub amplitude: f64,
}

/// The loci of a general system file in (Ω, s).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemLoci {
    pub system: PathBuf,
    pub output_dof: usize,
    /// The frequency range, lower end first.
    pub omega: [f64; 2],
    /// The range of s.
    pub scale: [f64; 2],
    /// Points of the fold loci (`parameter` is s), numbered by curve.
    pub fold_locus: Vec<FoldPoint>,
    pub neimark_sacker_locus: Vec<FoldPoint>,
    pub critical_points: Vec<ScaleExtremum>,
    /// Seeds not continued (already on a locus, or failing).
    pub skipped: usize,
}

/// What `loci` found.
#[derive(Debug, Clone, PartialEq)]
pub enum Found {
    Ppf(PpfLoci),
    System(SystemLoci),
}

/// The result of `loci`: the loci, notes (`note: ...`, what the run chose: a widened
/// grid) and warnings.
#[derive(Debug, Clone, PartialEq)]
pub struct LociResult {
    pub found: Found,
    pub notes: Vec<String>,
    pub warnings: Vec<String>,
}

/// Runs `loci`: the fold and Neimark-Sacker loci of the LPPF or NPPF system (eq. 5-6
/// tuned by eq. 11, 14, 37 or 36) in (Ω, δ), (Ω, β) or (Ω, g), with the isola's birth,
/// split, merge and death (section 2.4) and, in δ, the equal-peak bandwidth; or of a
/// system file in (Ω, s).
pub fn loci(request: &LociRequest, progress: &dyn Progress) -> crate::Result<LociResult> {
    let ((found, notes), warnings) = crate::progress::run(progress, || {
        let mut notes = Vec::new();
        let found = match &request.system {
            Some(path) => Found::System(system_loci(request, path)?),
            None => Found::Ppf(ppf_loci(request, progress, &mut notes)?),
        };
        Ok((found, notes))
    })?;
    Ok(LociResult {
        found,
        notes,
        warnings,
    })
}

fn ppf_loci(
    request: &LociRequest,
    progress: &dyn Progress,
    notes: &mut Vec<String>,
) -> Result<PpfLoci> {
    refuse_ignored(
        &given(&[("--scale", request.scale.is_some())]),
        "without --system (the nonlinear scale is a system file's parameter)",
    )?;
    let controller = request.controller.unwrap_or(LociController::Lppf);
    let parameter = request.parameter.unwrap_or(LociParameter::Delta);
    if parameter == LociParameter::Delta {
        refuse_ignored(
            &given(&[("--delta", request.delta.is_some())]),
            "with --parameter delta (delta is then the parameter; give its range with --grid)",
        )?;
    }
    if request.beta_rule.is_some() {
        if controller == LociController::Lppf {
            refuse_ignored(&["--beta-rule"], "with --controller lppf (it has no beta)")?;
        }
        if parameter == LociParameter::Beta {
            refuse_ignored(
                &["--beta-rule"],
                "with --parameter beta (beta is then the parameter; give its range with --grid)",
            )?;
        }
    }
    let g = request.g.unwrap_or(0.05);
    if !(MIN_GAIN..1.0).contains(&g) {
        bail!(
            "--g: must be in [{}, 1) (eq. 14 needs g < 1; below {0} the controller barely acts), got {}",
            num(MIN_GAIN),
            shown(g)
        );
    }
    let zeta = request.zeta.unwrap_or(0.01);
    if !(0.0..1.0).contains(&zeta) {
        bail!(
            "--zeta: the primary's damping ratio must be in [0, 1), got {}",
            shown(zeta)
        );
    }
    let grid_points = request.grid_points.unwrap_or(20);
    if !(2..=MAX_GRID_POINTS).contains(&grid_points) {
        bail!(
            "--grid-points: must be from 2 to {MAX_GRID_POINTS} (each value costs about {} s, \
             {MAX_GRID_POINTS} about {} s, more when the default grid is widened), got {grid_points}",
            num(SECONDS_PER_GRID_POINT),
            num((SECONDS_PER_GRID_POINT * MAX_GRID_POINTS as f64).round())
        );
    }
    let delta = request.delta.unwrap_or(0.008);
    if !(delta > 0.0 && delta <= MAX_DELTA) {
        bail!(
            "--delta: must be in (0, {}] (the paper's cases are below 0.02), got {}",
            num(MAX_DELTA),
            shown(delta)
        );
    }
    let parameter = match parameter {
        LociParameter::Delta => Parameter::Delta,
        LociParameter::Beta => Parameter::Beta,
        LociParameter::G => Parameter::G,
    };
    // The default grid and how far it may be widened.
    let ([default_lo, default_hi], limit) = match parameter {
        Parameter::Delta => ([0.0005, 0.01], 0.04),
        Parameter::Beta => ([0.01, 0.4], 3.2),
        Parameter::G => ([0.01, 0.2], 0.8),
    };
    let (lo, hi, limit) = match &request.grid {
        Some(text) => {
            let (allowed, what) = match parameter {
                Parameter::Delta => (
                    [0.0, MAX_DELTA],
                    "delta, as --delta; the paper's cases are below 0.02",
                ),
                Parameter::Beta => ([0.0, MAX_CONTROLLER_PARAMETER], "beta, as frf's --beta"),
                Parameter::G => (
                    [0.0, 0.999999],
                    "g below 1: above, the closed loop is statically unstable, eq. 20",
                ),
            };
            let [lo, hi] = parse_interval("--grid", text, allowed, true, what)?;
            (lo, hi, hi)
        }
        None => (default_lo, default_hi, limit),
    };
    let omega = parse_range("--omega", request.omega.as_deref().unwrap_or("0.6:2.4"))?;
    warn_isola_resolution(omega, 60);
    let control = match controller {
        LociController::Lppf => Control::Lppf,
        LociController::Nppf => Control::Nppf,
    };
    let p = Normalised {
        omega_1: 1.0,
        mu: lppf::MU_OPT,
        g,
        delta,
        beta: match (control, request.beta_rule.unwrap_or(LociBetaRule::Series)) {
            (Control::Nppf, LociBetaRule::Series) => nppf::beta_opt_series(g),
            (Control::Nppf, LociBetaRule::Exact) => nppf::beta_opt_exact(g)?,
            _ => 0.0,
        },
        alpha: lppf::alpha_opt(g),
        zeta,
    };
    let options = FrfOptions::over(HbOptions::default().harmonics, omega);
    let name = parameter.name();
    let mut stage = Stage::spinner(progress, "loci");
    let l = nppf_ppf::loci::loci_until_gone(
        &p,
        control,
        &options,
        parameter,
        (lo, hi, grid_points),
        limit,
        &mut |value, i| {
            stage.set_message(format!(
                "responses and isola search at {name} = {} (grid value {})",
                num(value),
                i + 1
            ))
        },
    )?;
    let end = l.grid_end;
    if parameter == Parameter::Delta {
        stage.set_message("equal-peak bandwidth".into());
    }
    let bandwidth = match parameter {
        Parameter::Delta => {
            nppf_ppf::loci::equal_peak_bandwidth(&p, control, &options, &l.grid, l.isola_merge)?
        }
        _ => None,
    };
    stage.finish();
    // Still equal at the grid's last value: only a lower bound.
    let bandwidth_at_end = bandwidth.is_some_and(|b| b >= end * (1.0 - 1e-12));
    if end > hi {
        notes.push(format!(
            "note: an isola still existed at {name} = {}, the default grid's end: the grid was widened to {}:{}",
            num(hi),
            num(lo),
            num(end)
        ));
    }
    if l.isola_at_end {
        crate::warn!(
            "warning: an isola still exists at the grid's end, {name} = {}: its merge or death lies beyond{}",
            num(end),
            if request.grid.is_some() {
                " (widen --grid)"
            } else {
                " the widest default grid (give a wider --grid)"
            }
        );
    }
    check_points(&l.fold_locus, "fold_locus")?;
    check_points(&l.neimark_sacker_locus, "neimark_sacker_locus")?;
    check_points(
        &l.critical.iter().map(|c| c.point).collect::<Vec<_>>(),
        "critical_points",
    )?;
    ensure_finite(
        [
            ("isola_birth", l.isola_birth),
            ("isola_split", l.isola_split),
            ("isola_merge", l.isola_merge),
            ("isola_death", l.isola_death),
            ("equal_peak_bandwidth", bandwidth),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v))),
    )?;
    Ok(PpfLoci {
        controller,
        system: p,
        grid: [lo, end],
        loci: l,
        equal_peak_bandwidth: bandwidth,
        equal_peak_bandwidth_at_grid_end: bandwidth_at_end,
    })
}

/// Refuses a non-finite number among `points` (of the output's `key`) before it would
/// be printed as `null`.
fn check_points(points: &[FoldPoint], key: &str) -> Result<()> {
    for f in points {
        ensure_finite(
            [
                (format!("{key} omega"), f.omega),
                (format!("{key} parameter"), f.parameter),
                (format!("{key} amplitude"), f.amplitude),
            ]
            .iter()
            .map(|(k, v)| (k.as_str(), *v)),
        )?;
    }
    Ok(())
}

/// `loci` with `system`: the loci of a general system in (Ω, nonlinear scale).
fn system_loci(request: &LociRequest, path: &Path) -> Result<SystemLoci> {
    refuse_ignored(
        &given(&[
            ("--controller", request.controller.is_some()),
            ("--g", request.g.is_some()),
            ("--zeta", request.zeta.is_some()),
            ("--parameter", request.parameter.is_some()),
            ("--delta", request.delta.is_some()),
            ("--grid", request.grid.is_some()),
            ("--grid-points", request.grid_points.is_some()),
            ("--beta-rule", request.beta_rule.is_some()),
        ]),
        "with --system (the file defines the system; its parameter is the nonlinear scale, --scale)",
    )?;
    let [s0, s1] = parse_interval(
        "--scale",
        request.scale.as_deref().unwrap_or("0.1:2"),
        [0.0, MAX_SCALE],
        true,
        "the factor of every nonlinear force",
    )?;
    if !(s0 < 1.0 && s1 > 1.0) {
        bail!(
            "--scale: need MIN < 1 < MAX (the loci are continued from the file's system, s = 1), got {}:{}",
            num(s0),
            num(s1)
        );
    }
    let loaded = crate::system_file::load(path)?;
    let sys = &loaded.system;
    let omega = match (&request.omega, loaded.analysis.omega) {
        (Some(text), _) => parse_range("--omega", text)?,
        (None, Some(w)) => w,
        (None, None) => parse_range("--omega", "0.6:2.4")?,
    };
    let (w0, w1) = (omega[0].min(omega[1]), omega[0].max(omega[1]));
    let h = loaded.analysis.harmonics.unwrap_or(5);
    let dof = loaded.analysis.output_dof.unwrap_or(0);
    let options = FrfOptions::over(h, omega);
    let response = nppf_engine::frf::frequency_response(sys, &options, |_| {})?;
    let seeds: Vec<Seed> = response
        .bifurcations
        .iter()
        .map(|b| Seed {
            bifurcation: b.clone(),
            parameter: 1.0,
        })
        .collect();
    let mut family = Family::nonlinear_scale(sys, options.hb)?;
    let locus_options = LocusOptions {
        omega: (w0, w1),
        parameter: (s0, s1),
        ..Default::default()
    };
    let loci = continue_seeds(&mut family, &seeds, locus_options);
    let amplitude = |x: &[f64]| max_abs(x, sys.dofs(), h, dof);
    let of_kind = |kind: BifurcationKind| -> Vec<FoldPoint> {
        loci.curves
            .iter()
            .enumerate()
            .filter(|(_, (k, _))| *k == kind)
            .flat_map(|(i, (_, l))| {
                l.points.iter().map(move |q| FoldPoint {
                    omega: q.omega,
                    parameter: q.parameter,
                    amplitude: amplitude(&q.x),
                    curve: i + 1,
                })
            })
            .collect()
    };
    let (folds, ns) = (
        of_kind(BifurcationKind::Fold),
        of_kind(BifurcationKind::NeimarkSacker),
    );
    let extrema: Vec<ScaleExtremum> = loci
        .curves
        .iter()
        .filter(|(k, _)| *k == BifurcationKind::Fold)
        .flat_map(|(_, l)| &l.extrema)
        .map(|e| ScaleExtremum {
            cusp: e.cusp,
            maximum: e.maximum,
            located: e.located,
            omega: e.point.omega,
            scale: e.point.parameter,
            amplitude: amplitude(&e.point.x),
        })
        .collect();
    check_points(&folds, "fold_locus")?;
    check_points(&ns, "neimark_sacker_locus")?;
    for e in &extrema {
        ensure_finite([
            ("critical_points omega", e.omega),
            ("critical_points scale", e.scale),
            ("critical_points amplitude", e.amplitude),
        ])?;
    }
    Ok(SystemLoci {
        system: path.to_path_buf(),
        output_dof: dof,
        omega: [w0, w1],
        scale: [s0, s1],
        fold_locus: folds,
        neimark_sacker_locus: ns,
        critical_points: extrema,
        skipped: loci.skipped,
    })
}

impl ScaleExtremum {
    /// `cusp` or `critical`.
    pub fn kind(&self) -> &'static str {
        if self.cusp {
            "cusp"
        } else {
            "critical"
        }
    }
}

/// The number of curves in `points`.
pub fn curves(points: &[FoldPoint]) -> usize {
    let mut c: Vec<usize> = points.iter().map(|f| f.curve).collect();
    c.dedup();
    c.len()
}

impl LociResult {
    /// The object the CLI's `--json` prints.
    pub fn to_json(&self) -> Value {
        match &self.found {
            Found::Ppf(r) => r.to_json(),
            Found::System(r) => r.to_json(),
        }
    }
}

impl PpfLoci {
    /// The object `nppf loci --json` prints.
    pub fn to_json(&self) -> Value {
        let (l, p) = (&self.loci, &self.system);
        let parameter = l.parameter;
        let name = parameter.name();
        let points = |v: &[FoldPoint]| -> Vec<Value> {
            v.iter()
                .map(|f| json!({"omega": f.omega, name: f.parameter, "amplitude": f.amplitude, "curve": f.curve}))
                .collect()
        };
        let mut out = json!({
            "controller": format!("{:?}", self.controller).to_lowercase(),
            "parameter": name,
            "grid": self.grid,
            format!("isola_birth_{name}"): l.isola_birth,
            format!("isola_split_{name}"): l.isola_split,
            format!("isola_merge_{name}"): l.isola_merge,
            format!("isola_death_{name}"): l.isola_death,
            "isola_at_grid_end": l.isola_at_end,
            "equal_peak_bandwidth": self.equal_peak_bandwidth,
            "equal_peak_bandwidth_at_grid_end": self.equal_peak_bandwidth_at_grid_end,
            "isola_at_grid_start": l.isola_at_start,
            "fold_locus": points(&l.fold_locus),
            "critical_points": l.critical.iter().map(|c| json!({"kind": c.kind.name(), "omega": c.point.omega, name: c.point.parameter, "amplitude": c.point.amplitude})).collect::<Vec<_>>(),
            "neimark_sacker_locus": points(&l.neimark_sacker_locus),
            "skipped": l.skipped,
        });
        // The fixed values of the other parameters.
        if parameter != Parameter::Delta {
            out["delta"] = json!(p.delta);
        }
        if parameter != Parameter::G {
            out["g"] = json!(p.g);
        }
        if parameter != Parameter::Beta && self.controller == LociController::Nppf {
            out["beta"] = json!(p.beta);
        }
        out
    }
}

impl SystemLoci {
    /// The object `nppf loci --system FILE --json` prints.
    pub fn to_json(&self) -> Value {
        let points = |v: &[FoldPoint]| -> Vec<Value> {
            v.iter()
                .map(|f| json!({"omega": f.omega, "scale": f.parameter, "amplitude": f.amplitude, "curve": f.curve}))
                .collect()
        };
        json!({
            "system": self.system.display().to_string(),
            "parameter": "scale",
            "output_dof": self.output_dof,
            "fold_locus": points(&self.fold_locus),
            "neimark_sacker_locus": points(&self.neimark_sacker_locus),
            "critical_points": self.critical_points.iter().map(|e| json!({
                "kind": e.kind(),
                "maximum": e.maximum,
                "located": e.located,
                "omega": e.omega,
                "scale": e.scale,
                "amplitude": e.amplitude,
            })).collect::<Vec<_>>(),
            "skipped": self.skipped,
        })
    }
}

#[cfg(all(test, feature = "clap"))]
mod clap_tests {
    use super::*;

    #[test]
    fn the_default_is_what_the_cli_parses_without_flags() {
        let parsed: LociRequest = crate::clap_parse::request(&[]).unwrap();
        assert_eq!(
            format!("{parsed:?}"),
            format!("{:?}", LociRequest::default())
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Silent;

    #[test]
    fn requests_read_the_python_keywords_and_refusals_name_the_key() {
        let r: LociRequest = serde_json::from_value(json!({
            "controller": "nppf", "parameter": "g", "grid": [0.01, 0.2], "beta_rule": "exact"
        }))
        .unwrap();
        assert_eq!(r.grid.as_deref(), Some("0.01:0.2"));
        assert_eq!(r.parameter, Some(LociParameter::G));
        assert!(serde_json::from_value::<LociRequest>(json!({"grids": 1})).is_err());
        let bad = LociRequest {
            grid_points: Some(1),
            ..LociRequest::default()
        };
        assert_eq!(loci(&bad, &Silent).unwrap_err().key(), Some("grid_points"));
    }

    #[test]
    fn the_lppf_isola_is_born_at_the_first_order_fold_condition() {
        // The LPPF of section 2.4 at g = 0.05: the isola born below delta = 0.01 merges
        // with the main branch inside the default grid; the birth lies before the merge,
        // both inside the grid, and the fold locus reaches down to the birth's delta.
        let r = loci(
            &LociRequest {
                grid_points: Some(8),
                ..LociRequest::default()
            },
            &Silent,
        )
        .unwrap();
        let Found::Ppf(p) = &r.found else {
            panic!("{:?}", r.found)
        };
        let g = 0.05f64;
        // Eq. (11), (14): mu = 1, alpha_opt = sqrt(3 g / (4 (2 - g))).
        assert_eq!(p.system.mu, 1.0);
        assert!((p.system.alpha - (3.0 * g / (4.0 * (2.0 - g))).sqrt()).abs() < 1e-15);
        let birth = p.loci.isola_birth.expect("an isola is born");
        let merge = p.loci.isola_merge.expect("the isola merges");
        assert!(
            p.grid[0] < birth && birth < merge && merge <= p.grid[1],
            "{birth} {merge}"
        );
        let j = r.to_json();
        assert_eq!(j["isola_birth_delta"], json!(birth));
        assert_eq!(j["controller"], "lppf");
        assert!(j.get("beta").is_none() && j.get("delta").is_none());
    }
}

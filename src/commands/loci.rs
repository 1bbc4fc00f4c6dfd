//! `nppf loci`: where the isola of the LPPF or NPPF system is born and merges with the main
//! branch as δ grows, and the folds in the (Ω, δ) plane ([`nppf_ppf::loci`]).

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::max_abs;
use nppf_engine::hb::HbOptions;
use nppf_engine::locus::{continue_seeds, Family, LocusOptions, ParameterExtremum, Seed};
use nppf_plot::{Dash, Figure, Line, Marker, Markers, Rgb, CYCLE};
use nppf_ppf::loci::{CriticalKind, FoldPoint, Loci, Parameter};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::Control;
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::json;

use super::num;
use super::system_args::{
    parse_interval, parse_range, MAX_CONTROLLER_PARAMETER, MAX_DELTA, MIN_GAIN,
};
use crate::output::{outln, warnln};
use crate::progress::Progress;

/// The most `--grid-points`: each grid value costs a response and an isola search, about
/// [`SECONDS_PER_GRID_POINT`] (measured: 40 values in 5.9 s, 10 in 1.9 s).
pub const MAX_GRID_POINTS: usize = 400;
/// Seconds a grid value costs (measured on the 2-core reference machine).
const SECONDS_PER_GRID_POINT: f64 = 0.15;
/// The largest `--scale` end: a nonlinear force 1000 times the file's.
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LociController {
    Lppf,
    Nppf,
}

impl LociController {
    /// `LPPF` or `NPPF`.
    fn name(self) -> &'static str {
        match self {
            Self::Lppf => "LPPF",
            Self::Nppf => "NPPF",
        }
    }
}

/// How the NPPF's β is chosen (`loci` always uses μ = 1 and α_opt of eq. 11 and 14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LociBetaRule {
    /// Eq. (37) as printed: β = 2g − 9/16 g².
    Series,
    /// The root of the equal-peak condition (36) at first order in δ, for μ = 1, α_opt
    /// and an undamped primary (whatever --zeta is; 2g for g < 1e-5).
    Exact,
}

/// The parameter continued with Ω.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LociParameter {
    Delta,
    Beta,
    G,
}

/// Arguments of `nppf loci`. Its defaults differ from `frf`'s on purpose: the LPPF, whose
/// isola section 2.4 describes; Ω up to 2.4, where the isola and the detuned resonance lie
/// for δ up to 0.01; and δ = 0.008 for `--parameter beta|g`, where eq. (37)'s NPPF has
/// merged with its isola, so that raising β splits it off again and kills it.
#[derive(Args, Debug)]
pub struct LociArgs {
    /// The controller (default the LPPF, whose isola section 2.4 describes; `frf`'s
    /// default is the NPPF of Figure 4(b)).
    #[arg(long, value_enum)]
    pub controller: Option<LociController>,
    /// Normalised gain g in [1e-6, 1) [default: 0.05]; μ, α and β from eq. (11), (14)
    /// and (37).
    #[arg(long, allow_hyphen_values = true)]
    pub g: Option<f64>,
    /// Modal damping ratio of the primary, in [0, 1) [default: 0.01].
    #[arg(long, allow_hyphen_values = true)]
    pub zeta: Option<f64>,
    /// Frequency range MIN:MAX of each response (default 0.6:2.4, wider than `frf`'s
    /// 0.6:1.5 so as to hold the isola and the detuned resonance for δ up to 0.01; with
    /// `--system`, the file's `[analysis] omega`).
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// The second parameter of the loci, beside Ω (β: NPPF only; g: μ and α of the
    /// `--g` design held) [default: delta].
    #[arg(long, value_enum)]
    pub parameter: Option<LociParameter>,
    /// δ in (0, 1] when the parameter is β or g (default 0.008: eq. (37)'s NPPF has
    /// merged with its isola there, so the isola's split and death in β both show);
    /// refused with `--parameter delta`.
    #[arg(long, allow_hyphen_values = true)]
    pub delta: Option<f64>,
    /// Range MIN:MAX of the parameter whose grid values seed the loci (default
    /// 0.0005:0.01 for δ, 0.01:0.4 for β, 0.01:0.2 for g, each doubled, spacing kept, while
    /// an isola still exists at its end, up to δ = 0.04, β = 3.2, g = 0.8; a range given
    /// here is kept as it is). Allowed: δ in (0, 1], β in (0, 100], g in (0, 1).
    #[arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)]
    pub grid: Option<String>,
    /// Number of evenly spaced grid values, 2 to 400 (each costs about 0.15 s; over the
    /// default range before it is widened) [default: 20].
    #[arg(long)]
    pub grid_points: Option<usize>,
    /// Rule for the NPPF's β: eq. (37) or the root of eq. (36) [default: series]; refused
    /// with the LPPF and with `--parameter beta`.
    #[arg(long, value_enum)]
    pub beta_rule: Option<LociBetaRule>,
    /// A general system file (TOML, as `nppf frf --system`): the loci in (Ω, s), s the
    /// factor of every nonlinear force, through the folds and Neimark-Sacker points of its
    /// response at s = 1 (the PPF flags are then not used).
    #[arg(long, value_name = "FILE.toml")]
    pub system: Option<PathBuf>,
    /// With `--system` only: range MIN:MAX of the nonlinear scale s, 0 < MIN < 1 < MAX
    /// <= 1000 [default: 0.1:2].
    #[arg(long, allow_hyphen_values = true)]
    pub scale: Option<String>,
    /// Draw the loci to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nppf loci`.
pub fn run(args: &LociArgs) -> Result<()> {
    run_to(args, None)
}

/// The object `nppf loci --json` prints (the Python package's path).
pub fn json(args: &LociArgs) -> Result<serde_json::Value> {
    let mut out = None;
    run_to(args, Some(&mut out))?;
    out.ok_or_else(|| anyhow::anyhow!("loci: no result"))
}

/// `nppf loci`; with `sink`, the JSON object goes there instead of stdout.
fn run_to(args: &LociArgs, sink: Option<&mut Option<serde_json::Value>>) -> Result<()> {
    super::distinct_outputs(&[("--plot", args.plot.as_deref())])?;
    if let Some(path) = &args.system {
        return run_system(args, path, sink);
    }
    super::refuse_ignored(
        &given(&[("--scale", args.scale.is_some())]),
        "without --system (the nonlinear scale is a system file's parameter)",
    )?;
    let controller = args.controller.unwrap_or(LociController::Lppf);
    let parameter = args.parameter.unwrap_or(LociParameter::Delta);
    if parameter == LociParameter::Delta {
        super::refuse_ignored(
            &given(&[("--delta", args.delta.is_some())]),
            "with --parameter delta (delta is then the parameter; give its range with --grid)",
        )?;
    }
    if args.beta_rule.is_some() {
        if controller == LociController::Lppf {
            super::refuse_ignored(&["--beta-rule"], "with --controller lppf (it has no beta)")?;
        }
        if parameter == LociParameter::Beta {
            super::refuse_ignored(
                &["--beta-rule"],
                "with --parameter beta (beta is then the parameter; give its range with --grid)",
            )?;
        }
    }
    let g = args.g.unwrap_or(0.05);
    if !(MIN_GAIN..1.0).contains(&g) {
        bail!(
            "--g: must be in [{}, 1) (eq. 14 needs g < 1; below {0} the controller barely acts), got {}",
            num(MIN_GAIN),
            shown(g)
        );
    }
    let zeta = args.zeta.unwrap_or(0.01);
    if !(0.0..1.0).contains(&zeta) {
        bail!(
            "--zeta: the primary's damping ratio must be in [0, 1), got {}",
            shown(zeta)
        );
    }
    let grid_points = args.grid_points.unwrap_or(20);
    if !(2..=MAX_GRID_POINTS).contains(&grid_points) {
        bail!(
            "--grid-points: must be from 2 to {MAX_GRID_POINTS} (each value costs about {} s, \
             {MAX_GRID_POINTS} about {} s, more when the default grid is widened), got {grid_points}",
            num(SECONDS_PER_GRID_POINT),
            num((SECONDS_PER_GRID_POINT * MAX_GRID_POINTS as f64).round())
        );
    }
    let delta = args.delta.unwrap_or(0.008);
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
    let (lo, hi, limit) = match &args.grid {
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
    let omega = parse_range("--omega", args.omega.as_deref().unwrap_or("0.6:2.4"))?;
    super::warn_isola_resolution(omega, 60);
    let control = match controller {
        LociController::Lppf => Control::Lppf,
        LociController::Nppf => Control::Nppf,
    };
    let p = Normalised {
        omega_1: 1.0,
        mu: lppf::MU_OPT,
        g,
        delta,
        beta: match (control, args.beta_rule.unwrap_or(LociBetaRule::Series)) {
            (Control::Nppf, LociBetaRule::Series) => nppf::beta_opt_series(g),
            (Control::Nppf, LociBetaRule::Exact) => nppf::beta_opt_exact(g)?,
            _ => 0.0,
        },
        alpha: lppf::alpha_opt(g),
        zeta,
    };
    let options = FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: omega[0],
            omega_end: omega[1],
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    };
    let name = parameter.name();
    let mut progress = Progress::spinner("loci");
    let l = nppf_ppf::loci::loci_until_gone(
        &p,
        control,
        &options,
        parameter,
        (lo, hi, grid_points),
        limit,
        &mut |value, i| {
            progress.set_message(format!(
                "responses and isola search at {name} = {} (grid value {})",
                num(value),
                i + 1
            ))
        },
    )?;
    let (end, grid) = (l.grid_end, l.grid.clone());
    if parameter == Parameter::Delta {
        progress.set_message("equal-peak bandwidth".into());
    }
    let bandwidth = match parameter {
        Parameter::Delta => {
            nppf_ppf::loci::equal_peak_bandwidth(&p, control, &options, &grid, l.isola_merge)?
        }
        _ => None,
    };
    progress.finish();
    // Still equal at the grid's last value: only a lower bound.
    let bandwidth_at_end = bandwidth.is_some_and(|b| b >= end * (1.0 - 1e-12));
    if end > hi {
        warnln!(
            "note: an isola still existed at {name} = {}, the default grid's end: the grid was widened to {}:{}",
            num(hi),
            num(lo),
            num(end)
        );
    }
    if l.isola_at_end {
        warnln!(
            "warning: an isola still exists at the grid's end, {name} = {}: its merge or death lies beyond{}",
            num(end),
            if args.grid.is_some() {
                " (widen --grid)"
            } else {
                " the widest default grid (give a wider --grid)"
            }
        );
    }
    if let Some(path) = &args.plot {
        let symbol = match parameter {
            Parameter::Delta => "δ",
            Parameter::Beta => "β",
            Parameter::G => "g",
        };
        let mut fig = Figure::new()
            .title(format!(
                "{} (g = {g}): fold and Neimark-Sacker loci in (Ω, {symbol})",
                controller.name()
            ))
            .x_label("Ω")
            .y_label(symbol);
        add_loci(&mut fig, &l, CYCLE[0], "");
        crate::plots::save(&fig, path)?;
    }
    check_points(&l.fold_locus, "fold_locus")?;
    check_points(&l.neimark_sacker_locus, "neimark_sacker_locus")?;
    check_points(
        &l.critical.iter().map(|c| c.point).collect::<Vec<_>>(),
        "critical_points",
    )?;
    super::finite::ensure_finite(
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
    let points = |v: &[FoldPoint]| -> Vec<serde_json::Value> {
        v.iter()
            .map(|f| json!({"omega": f.omega, name: f.parameter, "amplitude": f.amplitude, "curve": f.curve}))
            .collect()
    };
    let mut out = json!({
        "controller": format!("{controller:?}").to_lowercase(),
        "parameter": name,
        "grid": [lo, end],
        format!("isola_birth_{name}"): l.isola_birth,
        format!("isola_split_{name}"): l.isola_split,
        format!("isola_merge_{name}"): l.isola_merge,
        format!("isola_death_{name}"): l.isola_death,
        "isola_at_grid_end": l.isola_at_end,
        "equal_peak_bandwidth": bandwidth,
        "equal_peak_bandwidth_at_grid_end": bandwidth_at_end,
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
        out["g"] = json!(g);
    }
    if parameter != Parameter::Beta && control == Control::Nppf {
        out["beta"] = json!(p.beta);
    }
    if let Some(sink) = sink {
        *sink = Some(out);
        return Ok(());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&out)?).map_err(super::finite::stdout_error)?;
    } else {
        let show = |v: Option<f64>| v.map_or("none in the range".into(), |d| format!("{d:.6}"));
        let bandwidth = match parameter {
            Parameter::Delta => format!(
                "; peaks within 2 % up to delta = {}{}",
                show(bandwidth),
                if bandwidth_at_end {
                    " (the grid's end: at least)"
                } else {
                    ""
                }
            ),
            _ => String::new(),
        };
        let mut events = Vec::new();
        if l.isola_at_start {
            events.push(format!("an isola exists at the grid's start {name} = {lo}"));
        } else if let Some(b) = l.isola_birth {
            events.push(format!("isola born at {name} = {b:.6}"));
        }
        if let Some(v) = l.isola_split {
            events.push(format!("splits off the main branch at {name} = {v:.6}"));
        }
        if let Some(v) = l.isola_merge {
            events.push(format!("merges with the main branch at {name} = {v:.6}"));
        }
        if let Some(v) = l.isola_death {
            events.push(format!("dies at {name} = {v:.6}"));
        }
        if l.isola_at_end {
            events.push(format!(
                "still exists at the grid's end {name} = {}",
                num(end)
            ));
        }
        if events.is_empty() {
            events.push(format!("no isola for {name} in {}:{}", num(lo), num(end)));
        }
        outln!(
            "{}, g = {g}: {}{}; {} fold loci ({} points), {} Neimark-Sacker loci",
            controller.name(),
            events.join(", "),
            bandwidth,
            curves(&l.fold_locus),
            l.fold_locus.len(),
            curves(&l.neimark_sacker_locus)
        )
        .map_err(super::finite::stdout_error)?;
        for c in &l.critical {
            outln!(
                "  {:<12} {name} = {:.6}, Omega = {:.5}, max |y1| = {:.4}",
                c.kind.name(),
                c.point.parameter,
                c.point.omega,
                c.point.amplitude
            )
            .map_err(super::finite::stdout_error)?;
        }
    }
    Ok(())
}

/// Refuses a non-finite number among `points` (of the output's `key`) before it would
/// be printed as `null`.
fn check_points(points: &[FoldPoint], key: &str) -> Result<()> {
    for f in points {
        super::finite::ensure_finite(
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

/// The number of curves in `points`.
fn curves(points: &[FoldPoint]) -> usize {
    let mut c: Vec<usize> = points.iter().map(|f| f.curve).collect();
    c.dedup();
    c.len()
}

/// One line per curve of `points`, the first labelled `label`.
fn add_curves(fig: &mut Figure, points: &[FoldPoint], colour: Rgb, dash: Dash, label: String) {
    let mut curves: Vec<usize> = points.iter().map(|f| f.curve).collect();
    curves.dedup();
    for (i, curve) in curves.into_iter().enumerate() {
        let (w, d): (Vec<f64>, Vec<f64>) = points
            .iter()
            .filter(|f| f.curve == curve)
            .map(|f| (f.omega, f.parameter))
            .unzip();
        let mut line = Line::new(&w, &d).colour(colour).dash(dash);
        if i == 0 {
            line = line.label(label.clone());
        }
        fig.add(line);
    }
}

/// The fold loci of `l` (solid) and its Neimark-Sacker loci (dashed), one line per
/// curve, with the isola's births, merges and the cusps as markers, labelled with
/// `suffix`.
pub fn add_loci(fig: &mut Figure, l: &Loci, colour: Rgb, suffix: &str) {
    add_curves(
        fig,
        &l.fold_locus,
        colour,
        Dash::Solid,
        format!("fold loci{suffix}"),
    );
    add_curves(
        fig,
        &l.neimark_sacker_locus,
        colour,
        Dash::Dashed,
        format!("Neimark-Sacker loci{suffix}"),
    );
    for (kind, marker, name) in [
        (CriticalKind::IsolaBirth, Marker::Circle, "isola born"),
        (CriticalKind::Split, Marker::TriangleUp, "isola splits off"),
        (CriticalKind::Merge, Marker::Square, "isola merges"),
        (CriticalKind::IsolaDeath, Marker::TriangleDown, "isola dies"),
        (CriticalKind::Cusp, Marker::Cross, "cusp"),
    ] {
        let (w, d): (Vec<f64>, Vec<f64>) = l
            .critical
            .iter()
            .filter(|c| c.kind == kind)
            .map(|c| (c.point.omega, c.point.parameter))
            .unzip();
        if !w.is_empty() {
            fig.add(
                Markers::new(&w, &d, marker)
                    .colour(colour)
                    .size(6.0)
                    .label(format!("{name}{suffix}")),
            );
        }
    }
}

/// `nppf loci --system FILE`: the loci of a general system in (Ω, nonlinear scale).
fn run_system(
    args: &LociArgs,
    path: &std::path::Path,
    sink: Option<&mut Option<serde_json::Value>>,
) -> Result<()> {
    super::refuse_ignored(
        &given(&[
            ("--controller", args.controller.is_some()),
            ("--g", args.g.is_some()),
            ("--zeta", args.zeta.is_some()),
            ("--parameter", args.parameter.is_some()),
            ("--delta", args.delta.is_some()),
            ("--grid", args.grid.is_some()),
            ("--grid-points", args.grid_points.is_some()),
            ("--beta-rule", args.beta_rule.is_some()),
        ]),
        "with --system (the file defines the system; its parameter is the nonlinear scale, --scale)",
    )?;
    let [s0, s1] = parse_interval(
        "--scale",
        args.scale.as_deref().unwrap_or("0.1:2"),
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
    let omega = match (&args.omega, loaded.analysis.omega) {
        (Some(text), _) => parse_range("--omega", text)?,
        (None, Some(w)) => w,
        (None, None) => parse_range("--omega", "0.6:2.4")?,
    };
    let (w0, w1) = (omega[0].min(omega[1]), omega[0].max(omega[1]));
    let h = loaded.analysis.harmonics.unwrap_or(5);
    let dof = loaded.analysis.output_dof.unwrap_or(0);
    let options = FrfOptions {
        hb: HbOptions {
            harmonics: h,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: omega[0],
            omega_end: omega[1],
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    };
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
    let extrema: Vec<_> = loci
        .curves
        .iter()
        .filter(|(k, _)| *k == BifurcationKind::Fold)
        .flat_map(|(_, l)| &l.extrema)
        .collect();
    if let Some(plot) = &args.plot {
        let mut fig = Figure::new().x_label("Ω").y_label("s");
        add_curves(&mut fig, &folds, CYCLE[0], Dash::Solid, "fold loci".into());
        add_curves(
            &mut fig,
            &ns,
            CYCLE[0],
            Dash::Dashed,
            "Neimark-Sacker loci".into(),
        );
        crate::plots::save(&fig, plot)?;
    }
    check_points(&folds, "fold_locus")?;
    check_points(&ns, "neimark_sacker_locus")?;
    for e in &extrema {
        super::finite::ensure_finite([
            ("critical_points omega", e.point.omega),
            ("critical_points scale", e.point.parameter),
            ("critical_points amplitude", amplitude(&e.point.x)),
        ])?;
    }
    let points = |v: &[FoldPoint]| -> Vec<serde_json::Value> {
        v.iter()
            .map(|f| json!({"omega": f.omega, "scale": f.parameter, "amplitude": f.amplitude, "curve": f.curve}))
            .collect()
    };
    let kind = |e: &ParameterExtremum| if e.cusp { "cusp" } else { "critical" };
    let out = json!({
        "system": path.display().to_string(),
        "parameter": "scale",
        "output_dof": dof,
        "fold_locus": points(&folds),
        "neimark_sacker_locus": points(&ns),
        "critical_points": extrema.iter().map(|e| json!({
            "kind": kind(e),
            "maximum": e.maximum,
            "located": e.located,
            "omega": e.point.omega,
            "scale": e.point.parameter,
            "amplitude": amplitude(&e.point.x),
        })).collect::<Vec<_>>(),
        "skipped": loci.skipped,
    });
    if let Some(sink) = sink {
        *sink = Some(out);
        return Ok(());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&out)?).map_err(super::finite::stdout_error)?;
    } else {
        outln!(
            "{}: {} fold loci ({} points), {} Neimark-Sacker loci, in Omega {w0}:{w1} and scale {s0}:{s1}",
            path.display(),
            curves(&folds),
            folds.len(),
            curves(&ns)
        ).map_err(super::finite::stdout_error)?;
        for e in extrema {
            outln!(
                "  {:<9} scale = {:.6} ({}), Omega = {:.5}, max |q{dof}| = {:.4}",
                kind(e),
                e.point.parameter,
                if e.maximum { "largest" } else { "smallest" },
                e.point.omega,
                amplitude(&e.point.x)
            )
            .map_err(super::finite::stdout_error)?;
        }
    }
    Ok(())
}

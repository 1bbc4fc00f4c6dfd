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
use super::system_args::parse_range;
use crate::progress::Progress;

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
    #[arg(long, value_enum, default_value = "lppf")]
    pub controller: LociController,
    /// Normalised gain g; μ, α and β from eq. (11), (14) and (37).
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub g: f64,
    /// Modal damping ratio of the primary.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub zeta: f64,
    /// Frequency range MIN:MAX of each response (default 0.6:2.4, wider than `frf`'s
    /// 0.6:1.5 so as to hold the isola and the detuned resonance for δ up to 0.01; with
    /// `--system`, the file's `[analysis] omega`).
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// The second parameter of the loci, beside Ω (β: NPPF only; g: μ and α of the
    /// `--g` design held).
    #[arg(long, value_enum, default_value = "delta")]
    pub parameter: LociParameter,
    /// δ when the parameter is β or g (default 0.008: eq. (37)'s NPPF has merged with its
    /// isola there, so the isola's split and death in β both show).
    #[arg(long, default_value_t = 0.008, allow_hyphen_values = true)]
    pub delta: f64,
    /// Range MIN:MAX of the parameter whose grid values seed the loci (default
    /// 0.0005:0.01 for δ, 0.01:0.4 for β, 0.01:0.2 for g, each doubled, spacing kept, while
    /// an isola still exists at its end, up to δ = 0.04, β = 3.2, g = 0.8; a range given
    /// here is kept as it is).
    #[arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)]
    pub grid: Option<String>,
    /// Number of evenly spaced grid values (over the default range before it is widened).
    #[arg(long, default_value_t = 20)]
    pub grid_points: usize,
    /// Rule for the NPPF's β: eq. (37) or the root of eq. (36).
    #[arg(long, value_enum, default_value = "series")]
    pub beta_rule: LociBetaRule,
    /// A general system file (TOML, as `nppf frf --system`): the loci in (Ω, s), s the
    /// factor of every nonlinear force, through the folds and Neimark-Sacker points of its
    /// response at s = 1 (the PPF flags are then not used).
    #[arg(long, value_name = "FILE.toml")]
    pub system: Option<PathBuf>,
    /// With `--system`: range MIN:MAX of the nonlinear scale s (must contain 1).
    #[arg(long, default_value = "0.1:2", allow_hyphen_values = true)]
    pub scale: String,
    /// Draw the loci to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nppf loci`.
pub fn run(args: &LociArgs) -> Result<()> {
    if let Some(path) = &args.system {
        return run_system(args, path);
    }
    if !(args.g > 0.0 && args.g < 1.0) {
        bail!("--g: must be in (0, 1), got {}", args.g);
    }
    if !(0.0..1.0).contains(&args.zeta) {
        bail!(
            "--zeta: the primary's damping ratio must be in [0, 1), got {}",
            args.zeta
        );
    }
    if !(2..=400).contains(&args.grid_points) {
        bail!("--grid-points: need 2 to 400, got {}", args.grid_points);
    }
    if !(args.delta.is_finite() && args.delta > 0.0) {
        bail!("--delta: must be positive, got {}", args.delta);
    }
    let parameter = match args.parameter {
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
            let [lo, hi] = parse_range("--grid", text)?;
            (lo, hi, hi)
        }
        None => (default_lo, default_hi, limit),
    };
    if !(lo > 0.0 && lo < hi) {
        bail!("--grid: need 0 < MIN < MAX, got {lo}:{hi}");
    }
    let omega = parse_range("--omega", args.omega.as_deref().unwrap_or("0.6:2.4"))?;
    super::warn_isola_resolution(omega, 60);
    if parameter == Parameter::G && hi >= 1.0 {
        bail!("--grid: g must stay below 1 (above, the closed loop is statically unstable, eq. 20), got {hi}");
    }
    let control = match args.controller {
        LociController::Lppf => Control::Lppf,
        LociController::Nppf => Control::Nppf,
    };
    let g = args.g;
    let p = Normalised {
        omega_1: 1.0,
        mu: lppf::MU_OPT,
        g,
        delta: args.delta,
        beta: match (control, args.beta_rule) {
            (Control::Nppf, LociBetaRule::Series) => nppf::beta_opt_series(g),
            (Control::Nppf, LociBetaRule::Exact) => nppf::beta_opt_exact(g)?,
            _ => 0.0,
        },
        alpha: lppf::alpha_opt(g),
        zeta: args.zeta,
    };
    let options = FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: omega[0],
            omega_end: omega[1],
            ..Default::default()
        },
        skip_stability: false,
    };
    let name = parameter.name();
    let mut progress = Progress::spinner("loci");
    let l = nppf_ppf::loci::loci_until_gone(
        &p,
        control,
        &options,
        parameter,
        (lo, hi, args.grid_points),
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
        eprintln!(
            "note: an isola still existed at {name} = {}, the default grid's end: the grid was widened to {}:{}",
            num(hi),
            num(lo),
            num(end)
        );
    }
    if l.isola_at_end {
        eprintln!(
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
                args.controller.name()
            ))
            .x_label("Ω")
            .y_label(symbol);
        add_loci(&mut fig, &l, CYCLE[0], "");
        crate::plots::save(&fig, path)?;
    }
    let points = |v: &[FoldPoint]| -> Vec<serde_json::Value> {
        v.iter()
            .map(|f| json!({"omega": f.omega, name: f.parameter, "amplitude": f.amplitude, "curve": f.curve}))
            .collect()
    };
    let mut out = json!({
        "controller": format!("{:?}", args.controller).to_lowercase(),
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
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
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
        println!(
            "{}, g = {g}: {}{}; {} fold loci ({} points), {} Neimark-Sacker loci",
            args.controller.name(),
            events.join(", "),
            bandwidth,
            curves(&l.fold_locus),
            l.fold_locus.len(),
            curves(&l.neimark_sacker_locus)
        );
        for c in &l.critical {
            println!(
                "  {:<12} {name} = {:.6}, Omega = {:.5}, max |y1| = {:.4}",
                c.kind.name(),
                c.point.parameter,
                c.point.omega,
                c.point.amplitude
            );
        }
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
fn run_system(args: &LociArgs, path: &std::path::Path) -> Result<()> {
    if args.parameter != LociParameter::Delta || args.grid.is_some() {
        bail!("--parameter, --grid: not used with --system (its parameter is the nonlinear scale, --scale)");
    }
    let loaded = crate::system_file::load(path)?;
    let sys = &loaded.system;
    let [s0, s1] = parse_range("--scale", &args.scale)?;
    if !(s0 < 1.0 && s1 > 1.0) {
        bail!("--scale: need 0 < MIN < 1 < MAX, got {s0}:{s1}");
    }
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
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{}: {} fold loci ({} points), {} Neimark-Sacker loci, in Omega {w0}:{w1} and scale {s0}:{s1}",
            path.display(),
            curves(&folds),
            folds.len(),
            curves(&ns)
        );
        for e in extrema {
            println!(
                "  {:<9} scale = {:.6} ({}), Omega = {:.5}, max |q{dof}| = {:.4}",
                kind(e),
                e.point.parameter,
                if e.maximum { "largest" } else { "smallest" },
                e.point.omega,
                amplitude(&e.point.x)
            );
        }
    }
    Ok(())
}

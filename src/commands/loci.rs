//! `nppf loci`: where the isola of the LPPF or NPPF system is born and merges with the main
//! branch as δ grows, and the folds in the (Ω, δ) plane ([`nppf_ppf::loci`]).

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_plot::{Dash, Figure, Line, Marker, Markers, Rgb, CYCLE};
use nppf_ppf::loci::{CriticalKind, FoldPoint, Loci};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::Control;
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::json;

use super::system_args::parse_range;

/// The controllers with an isola story.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LociController {
    Lppf,
    Nppf,
}

/// Arguments of `nppf loci`.
#[derive(Args, Debug)]
pub struct LociArgs {
    #[arg(long, value_enum, default_value = "lppf")]
    pub controller: LociController,
    /// Normalised gain g; μ, α and β from eq. (11), (14) and (37).
    #[arg(long, default_value_t = 0.05)]
    pub g: f64,
    /// Modal damping ratio of the primary.
    #[arg(long, default_value_t = 0.01)]
    pub zeta: f64,
    /// Frequency range MIN:MAX of each response.
    #[arg(long, default_value = "0.6:2.4")]
    pub omega: String,
    /// Largest δ of the grid.
    #[arg(long, default_value_t = 0.01)]
    pub delta_max: f64,
    /// Step of the δ grid on which folds seed the continued loci (and the equal-peak
    /// bandwidth is bracketed before bisection).
    #[arg(long, default_value_t = 0.0005)]
    pub delta_step: f64,
    /// Rule for the NPPF's β: eq. (37) or the root of eq. (36).
    #[arg(long, value_enum, default_value = "series")]
    pub beta_rule: super::system_args::BetaRule,
    /// Draw the fold locus in the (Ω, δ) plane to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nppf loci`.
pub fn run(args: &LociArgs) -> Result<()> {
    if !(args.g > 0.0 && args.g < 1.0) {
        bail!("--g: must be in (0, 1), got {}", args.g);
    }
    if !(args.zeta.is_finite() && args.zeta >= 0.0) {
        bail!("--zeta: must be finite and non-negative, got {}", args.zeta);
    }
    if !(args.delta_step > 0.0
        && args.delta_max >= args.delta_step
        && args.delta_max / args.delta_step <= 400.0)
    {
        bail!("--delta-step, --delta-max: need 0 < step <= max and at most 400 grid points");
    }
    let omega = parse_range("--omega", &args.omega)?;
    let control = match args.controller {
        LociController::Lppf => Control::Lppf,
        LociController::Nppf => Control::Nppf,
    };
    let g = args.g;
    let p = Normalised {
        omega_1: 1.0,
        mu: lppf::MU_OPT,
        g,
        delta: 0.0,
        beta: match (control, args.beta_rule) {
            (Control::Nppf, super::system_args::BetaRule::Series) => nppf::beta_opt_series(g),
            (Control::Nppf, super::system_args::BetaRule::Exact) => nppf::beta_opt_exact(g)?,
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
    let n = (args.delta_max / args.delta_step).round() as usize;
    let deltas: Vec<f64> = (1..=n).map(|i| args.delta_step * i as f64).collect();
    let l = nppf_ppf::loci::loci(&p, control, &options, &deltas)?;
    let bandwidth =
        nppf_ppf::loci::equal_peak_bandwidth(&p, control, &options, &deltas, l.isola_merge_delta)?;
    if let Some(path) = &args.plot {
        let mut fig = Figure::new().x_label("Ω").y_label("δ");
        add_loci(&mut fig, &l, CYCLE[0], "");
        crate::plots::save(&fig, path)?;
    }
    let out = json!({
        "controller": format!("{:?}", args.controller).to_lowercase(),
        "g": g,
        "isola_birth_delta": l.isola_birth_delta,
        "isola_merge_delta": l.isola_merge_delta,
        "equal_peak_bandwidth": bandwidth,
        "beta": p.beta,
        "fold_locus": l.fold_locus.iter().map(|f| json!({"omega": f.omega, "delta": f.delta, "amplitude": f.amplitude, "curve": f.curve})).collect::<Vec<_>>(),
        "critical_points": l.critical.iter().map(|c| json!({"kind": c.kind.name(), "omega": c.point.omega, "delta": c.point.delta, "amplitude": c.point.amplitude})).collect::<Vec<_>>(),
        "neimark_sacker_locus": l.neimark_sacker_locus.iter().map(|f| json!({"omega": f.omega, "delta": f.delta, "amplitude": f.amplitude, "curve": f.curve})).collect::<Vec<_>>(),
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        let show = |v: Option<f64>| v.map_or("none in the range".into(), |d| format!("{d:.5}"));
        println!(
            "{:?}, g = {g}: isola born at delta = {}, merges with the main branch at delta = {}; \
             peaks within 2 % up to delta = {}; {} fold loci ({} points), {} Neimark-Sacker loci",
            args.controller,
            show(l.isola_birth_delta),
            show(l.isola_merge_delta),
            show(bandwidth),
            curves(&l.fold_locus),
            l.fold_locus.len(),
            curves(&l.neimark_sacker_locus)
        );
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
            .map(|f| (f.omega, f.delta))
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
        (CriticalKind::Merge, Marker::Square, "isola merges"),
        (CriticalKind::Cusp, Marker::Cross, "cusp"),
    ] {
        let (w, d): (Vec<f64>, Vec<f64>) = l
            .critical
            .iter()
            .filter(|c| c.kind == kind)
            .map(|c| (c.point.omega, c.point.delta))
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

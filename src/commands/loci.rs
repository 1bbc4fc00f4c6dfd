//! `nppf loci`: where the isola of the LPPF or NPPF system is born and merges with the main
//! branch as δ grows, and the folds in the (Ω, δ) plane ([`nppf_api::loci`]).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use nppf_api::loci::{curves, Found, LociRequest, LociResult};
use nppf_plot::{Dash, Figure, CYCLE};

use crate::plots::{add_curves, add_loci};
use nppf_ppf::loci::Parameter;

use super::finite::stdout_error;
use super::num;
use crate::output::{outln, warnln};

pub use nppf_api::loci::{LociBetaRule, LociController, LociParameter, MAX_GRID_POINTS, MAX_SCALE};

/// Arguments of `nppf loci` ([`LociRequest`]) and where its results go.
#[derive(Args, Debug)]
pub struct LociArgs {
    #[command(flatten)]
    pub request: LociRequest,
    /// Draw the loci to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nppf loci`.
pub fn run(args: &LociArgs) -> Result<()> {
    super::distinct_outputs(&[("--plot", args.plot.as_deref())])?;
    let result = nppf_api::loci::loci(&args.request, &crate::progress::Bars::default())?;
    for note in &result.notes {
        warnln!("{note}");
    }
    super::emit(&result.warnings);
    if let Some(path) = &args.plot {
        plot(&result, path)?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&result.to_json())?).map_err(stdout_error)?;
        return Ok(());
    }
    match &result.found {
        Found::Ppf(r) => {
            let l = &r.loci;
            let name = l.parameter.name();
            let g = r.system.g;
            let [lo, end] = r.grid;
            let bandwidth = r.equal_peak_bandwidth;
            let show = |v: Option<f64>| v.map_or("none in the range".into(), |d| format!("{d:.6}"));
            let bandwidth = match l.parameter {
                Parameter::Delta => format!(
                    "; peaks within 2 % up to delta = {}{}",
                    show(bandwidth),
                    if r.equal_peak_bandwidth_at_grid_end {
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
                r.controller.name(),
                events.join(", "),
                bandwidth,
                curves(&l.fold_locus),
                l.fold_locus.len(),
                curves(&l.neimark_sacker_locus)
            )
            .map_err(stdout_error)?;
            for c in &l.critical {
                outln!(
                    "  {:<12} {name} = {:.6}, Omega = {:.5}, max |y1| = {:.4}",
                    c.kind.name(),
                    c.point.parameter,
                    c.point.omega,
                    c.point.amplitude
                )
                .map_err(stdout_error)?;
            }
        }
        Found::System(r) => {
            let ([w0, w1], [s0, s1], dof) = (r.omega, r.scale, r.output_dof);
            outln!(
                "{}: {} fold loci ({} points), {} Neimark-Sacker loci, in Omega {w0}:{w1} and scale {s0}:{s1}",
                r.system.display(),
                curves(&r.fold_locus),
                r.fold_locus.len(),
                curves(&r.neimark_sacker_locus)
            )
            .map_err(stdout_error)?;
            for e in &r.critical_points {
                outln!(
                    "  {:<9} scale = {:.6} ({}), Omega = {:.5}, max |q{dof}| = {:.4}",
                    e.kind(),
                    e.scale,
                    if e.maximum { "largest" } else { "smallest" },
                    e.omega,
                    e.amplitude
                )
                .map_err(stdout_error)?;
            }
        }
    }
    Ok(())
}

/// Draws the loci: in (Ω, parameter) with the isola's events, or in (Ω, s).
fn plot(result: &LociResult, path: &std::path::Path) -> Result<()> {
    let fig = match &result.found {
        Found::Ppf(r) => {
            let symbol = match r.loci.parameter {
                Parameter::Delta => "δ",
                Parameter::Beta => "β",
                Parameter::G => "g",
            };
            let mut fig = Figure::new()
                .title(format!(
                    "{} (g = {}): fold and Neimark-Sacker loci in (Ω, {symbol})",
                    r.controller.name(),
                    r.system.g
                ))
                .x_label("Ω")
                .y_label(symbol);
            add_loci(&mut fig, &r.loci, CYCLE[0], "");
            fig
        }
        Found::System(r) => {
            let mut fig = Figure::new().x_label("Ω").y_label("s");
            add_curves(
                &mut fig,
                &r.fold_locus,
                CYCLE[0],
                Dash::Solid,
                "fold loci".into(),
            );
            add_curves(
                &mut fig,
                &r.neimark_sacker_locus,
                CYCLE[0],
                Dash::Dashed,
                "Neimark-Sacker loci".into(),
            );
            fig
        }
    };
    crate::plots::save(&fig, path)
}

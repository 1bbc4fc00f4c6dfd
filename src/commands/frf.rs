//! `nppf frf`: frequency responses by harmonic balance and pseudo-arclength continuation,
//! with Hill stability and located bifurcations (section 2.4), for the PPF system of
//! eq. (5)-(6) or a general system file ([`nppf_api::frf`] computes them).
//!
//! Output: CSV (one row per point: branch, Ω, stability, max |q| and first-harmonic
//! amplitude per DOF) on stdout or `--out FILE`; or `--json`, one object with `branches`,
//! `bifurcations` and `peaks`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use nppf_api::frf::{BranchKind, FrfRequest, FrfResult, Response};
use nppf_engine::hb::max_abs;

use crate::output::outln;

/// Arguments of `nppf frf`: the request and where its outputs go.
#[derive(Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    pub request: FrfRequest,
    /// Write the CSV here instead of stdout (with --json too: the CSV to this file, the
    /// JSON to stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of CSV on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also draw the response to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
}

/// The response of the output DOF against Ω, with its bifurcations.
pub fn figure(result: &FrfResult) -> nppf_plot::Figure {
    match &result.response {
        Response::Full { problem, branches } => {
            let (n, h, d) = (problem.system.dofs(), problem.harmonics, problem.output_dof);
            let name = &problem.dof_names[d];
            let mut plot =
                crate::plots::FrfPlot::new("Ω", &format!("max |{}|", crate::plots::pretty(name)));
            for (id, c) in branches.iter().enumerate() {
                let label = match c.kind {
                    BranchKind::Main => format!("H = {h}"),
                    BranchKind::Isola => format!("isola {id}"),
                    BranchKind::Open { .. } => format!("detached branch {id}"),
                    BranchKind::Crossing { omega, .. } => {
                        format!(
                            "branch {id}, crossing at Ω = {}",
                            nppf_api::text::num(omega)
                        )
                    }
                };
                plot.add_response(&c.response, |x| max_abs(x, n, h, d), &label);
            }
            plot.finish()
        }
        Response::Condensed(c) => {
            let (responses, name) = c.output_responses();
            let mut plot =
                crate::plots::FrfPlot::new("Ω", &format!("max |{}|", crate::plots::pretty(&name)));
            for (id, (response, crosses)) in responses.iter().enumerate() {
                let h = response.harmonics;
                let label = crossing_label(id, *crosses).unwrap_or(format!("H = {h}"));
                plot.add_response(response, |x| max_abs(x, 1, h, 0), &label);
            }
            plot.finish()
        }
    }
}

/// The legend of crossing branch `id`, at the branch point at `crosses`.
fn crossing_label(id: usize, crosses: Option<f64>) -> Option<String> {
    crosses.map(|omega| {
        format!(
            "branch {id}, crossing at Ω = {}",
            nppf_api::text::num(omega)
        )
    })
}

/// Writes the CSV of `result` to `path` or stdout (finite numbers only).
fn write_csv(path: Option<&std::path::Path>, result: &FrfResult) -> Result<()> {
    let (header, rows) = result.csv_table();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    super::finite::write_csv(path, &header, &rows)
}

/// Runs `nppf frf`.
pub fn run(args: &FrfArgs) -> Result<()> {
    super::distinct_outputs(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    let result = nppf_api::frf::frf(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    if let Some(path) = &args.plot {
        crate::plots::save(&figure(&result), path)?;
    }
    // --out is the CSV file, --json what stdout holds: with both, the CSV goes to the
    // file and the JSON to stdout.
    if let Some(path) = &args.out {
        write_csv(Some(path), &result)?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&result.to_json())?)
            .map_err(super::finite::stdout_error)?;
    } else if args.out.is_none() {
        write_csv(None, &result)?;
    }
    Ok(())
}

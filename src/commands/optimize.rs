//! `nppf optimize`: the NPPF's cubic coefficient β that minimises the largest response
//! over the frequency range at a given δ (full harmonic balance), beside the fixed rules
//! eq. (37) and (36); with `--delta-range`, the one β best over a range of δ.
//! `--objective worst` (the default) minimises the largest response over the main branch
//! and its isolas (continued in β), `from-rest` the main branch's alone; both figures are
//! printed for each β. The β range starts at 4 times the rules and is doubled while the
//! best value lies at its end (`at_bound` if it still does after the last doubling);
//! `at_range_end` when the largest response lies at an end of `--omega`.

use anyhow::Result;
use clap::Args;
use nppf_api::optimize::{optimize, OptimizeRequest};
use nppf_ppf::tuning::forcing::{BetaOptimum, Largest, Objective, MAX_DOUBLINGS};

use super::num;
use crate::output::outln;

/// Arguments of `nppf optimize`.
#[derive(Args, Debug)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub request: OptimizeRequest,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nppf optimize`.
pub fn run(args: &OptimizeArgs) -> Result<()> {
    let result = optimize(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&result.to_json())?)
            .map_err(super::finite::stdout_error)?;
    } else {
        print_table(
            &args.request,
            result.objective,
            &result.best,
            &result.rules,
            result.robust.as_ref(),
            result.deltas.as_deref(),
        )?;
    }
    Ok(())
}

/// The human-readable answer: the β found and the rules, each with both figures.
fn print_table(
    args: &OptimizeRequest,
    objective: Objective,
    best: &BetaOptimum,
    rules: &[f64; 2],
    robust: Option<&BetaOptimum>,
    deltas: Option<&[f64]>,
) -> Result<()> {
    let what = match objective {
        Objective::Worst => "the worst case (main branch and isolas)",
        Objective::FromRest => "the main branch's peak (from rest)",
    };
    outln!("delta = {}: beta minimising {what}", num(args.delta))
        .map_err(super::finite::stdout_error)?;
    outln!(
        "  {:<14} {:>9}  {:>14}  {:>14}",
        "",
        "beta",
        "worst |y1|",
        "from rest |y1|"
    )
    .map_err(super::finite::stdout_error)?;
    let row = |name: &str, beta: f64, l: &Largest| {
        outln!(
            "  {name:<14} {beta:>9.5}  {:>14.4}  {:>14.4}",
            l.worst.peak,
            l.from_rest.peak
        )
        .map_err(super::finite::stdout_error)
    };
    row("optimum", best.beta, &best.largest)?;
    row("eq. (37)", rules[0], &best.rules_largest[0])?;
    row("root of (36)", rules[1], &best.rules_largest[1])?;
    if best.at_bound {
        outln!(
            "  (the optimum is at the end of the range searched, [0, {:.4}] after \
             {MAX_DOUBLINGS} doublings: a bound, not a minimum)",
            best.beta_max
        )
        .map_err(super::finite::stdout_error)?;
    }
    if best.at_range_end {
        outln!(
            "  (its largest response is at the end of --omega, Omega = {:.4}: the resonance \
             lies beyond it; widen the range)",
            best.omega
        )
        .map_err(super::finite::stdout_error)?;
    }
    if let (Some(r), Some(d)) = (robust, deltas) {
        row("one beta (*)", r.beta, &r.largest)?;
        outln!(
            "  (*) best over {} values of delta in {}, each figure the largest over them",
            d.len(),
            args.delta_range.as_deref().unwrap_or("")
        )
        .map_err(super::finite::stdout_error)?;
        if r.at_bound {
            outln!("  (that beta is at the end of the range searched: a bound, not a minimum)")
                .map_err(super::finite::stdout_error)?;
        }
        if r.at_range_end {
            outln!(
                "  (its largest response is at the end of --omega, Omega = {:.4}: widen the range)",
                r.omega
            )
            .map_err(super::finite::stdout_error)?;
        }
    }
    Ok(())
}

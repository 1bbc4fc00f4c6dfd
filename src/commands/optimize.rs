//! `nppf optimize`: the NPPF's cubic coefficient β that minimises the largest response
//! over the frequency range at a given δ (full harmonic balance, isolas included and
//! continued in β), beside the fixed rules eq. (37) and (36); with `--delta-range`, the one
//! β best over a range of δ. The β range starts at 4 times the rules and is doubled while
//! the best value lies at its end (`at_bound` if it still does after the last doubling);
//! `at_range_end` when the largest response lies at an end of `--omega`.

use anyhow::{bail, Result};
use clap::Args;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_ppf::model::Normalised;
use nppf_ppf::tuning::forcing::{optimal_beta_search, robust_beta_search, MAX_DOUBLINGS};
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::json;

use super::system_args::parse_range;

/// Arguments of `nppf optimize`.
#[derive(Args, Debug)]
pub struct OptimizeArgs {
    /// Controller: only `nppf` has a β to optimise.
    #[arg(long, default_value = "nppf")]
    pub controller: String,
    /// Normalised gain g (eq. 4); μ and α from eq. (11) and (14).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub g: f64,
    /// Normalised nonlinearity δ.
    #[arg(long, default_value_t = 0.005, allow_negative_numbers = true)]
    pub delta: f64,
    /// Modal damping ratio of the primary.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub zeta: f64,
    /// Frequency range MIN:MAX; wide enough for the resonances of the merged branch.
    #[arg(long, default_value = "0.6:2.4")]
    pub omega: String,
    /// Harmonics of the balance.
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Also the one β best over δ in A:B (`--deltas` values).
    #[arg(long, value_name = "A:B")]
    pub delta_range: Option<String>,
    /// Number of δ values in `--delta-range`.
    #[arg(long, default_value_t = 5)]
    pub deltas: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nppf optimize`.
pub fn run(args: &OptimizeArgs) -> Result<()> {
    if args.controller != "nppf" {
        bail!(
            "--controller: only nppf has a cubic coefficient to optimise, got {:?}",
            args.controller
        );
    }
    if !(args.g > 0.0 && args.g < 1.0) {
        bail!("--g: must be in (0, 1), got {}", args.g);
    }
    if !(args.delta.is_finite() && args.delta >= 0.0) {
        bail!(
            "--delta: must be finite and non-negative, got {}",
            args.delta
        );
    }
    if !(args.zeta >= 0.0 && args.zeta < 1.0) {
        bail!(
            "--zeta: must be in [0, 1) (the primary is a lightly damped structure: modal \
             damping ratio below 1), got {}",
            args.zeta
        );
    }
    if !(1..=16).contains(&args.harmonics) {
        bail!("--harmonics: 1 to 16 here (each β costs a full response with its isolas)");
    }
    let omega = parse_range("--omega", &args.omega)?;
    super::warn_isola_resolution(omega, 40);
    // Checked before the search, which takes seconds.
    let deltas: Option<Vec<f64>> = match &args.delta_range {
        Some(range) => {
            let [a, b] = parse_range("--delta-range", range)?;
            if args.deltas < 2 {
                bail!("--deltas: at least 2, got {}", args.deltas);
            }
            Some(
                (0..args.deltas)
                    .map(|i| a + (b - a) * i as f64 / (args.deltas - 1) as f64)
                    .collect(),
            )
        }
        None => None,
    };
    let options = FrfOptions {
        hb: HbOptions {
            harmonics: args.harmonics,
            time_samples: None,
        },
        continuation: ContinuationOptions {
            omega_start: omega[0],
            omega_end: omega[1],
            ..Default::default()
        },
        skip_stability: true,
    };
    let g = args.g;
    let p = Normalised {
        omega_1: 1.0,
        mu: lppf::MU_OPT,
        g,
        delta: args.delta,
        beta: 0.0,
        alpha: lppf::alpha_opt(g),
        zeta: args.zeta,
    };
    let (series, exact) = (nppf::beta_opt_series(g), nppf::beta_opt_exact(g)?);
    // The first range searched; doubled while the best value lies at its end, up to
    // 2^MAX_DOUBLINGS times (`at_bound` when the best value is still there).
    let beta_max = 4.0 * series.max(exact);
    let rules = [series, exact];
    let best = optimal_beta_search(&p, &options, beta_max, &rules)?;
    let (beta, peak) = (best.beta, best.peak);
    // At the rules with every isola the search met (the probe search alone may miss one).
    let (peak_series, peak_exact) = (best.at_rules[0], best.at_rules[1]);
    let mut out = json!({
        "delta": args.delta, "g": g,
        "beta": beta, "peak": peak,
        "beta_series": series, "peak_series": peak_series,
        "beta_exact": exact, "peak_exact": peak_exact,
        "beta_searched": [0.0, best.beta_max],
        "at_bound": best.at_bound,
        "omega_peak": best.omega, "at_range_end": best.at_range_end,
    });
    if let Some(deltas) = deltas {
        let r = robust_beta_search(&p, &deltas, &options, beta_max, &rules)?;
        out["robust"] = json!({
            "deltas": deltas, "beta": r.beta, "worst_peak": r.peak,
            "beta_searched": [0.0, r.beta_max], "at_bound": r.at_bound,
            "omega_peak": r.omega, "at_range_end": r.at_range_end,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "delta = {}: optimal beta = {beta:.5} gives max |y1| = {peak:.4}",
            args.delta
        );
        if best.at_bound {
            println!(
                "  (at the end of the range searched, [0, {:.4}] after {MAX_DOUBLINGS} doublings: \
                 a bound, not a minimum)",
                best.beta_max
            );
        }
        if best.at_range_end {
            println!(
                "  (the largest response is at the end of --omega, Omega = {}: the resonance lies \
                 beyond it; widen the range)",
                best.omega
            );
        }
        println!("  eq. (37) beta = {series:.5}: {peak_series:.4};  root of (36) beta = {exact:.5}: {peak_exact:.4}");
        if let Some(r) = out.get("robust") {
            println!(
                "  one beta for delta in {}: {:.5} (worst max |y1| {:.4})",
                args.delta_range.as_deref().unwrap_or(""),
                r["beta"],
                r["worst_peak"]
            );
            if r["at_bound"].as_bool() == Some(true) {
                println!(
                    "  (that beta is at the end of the range searched: a bound, not a minimum)"
                );
            }
        }
    }
    Ok(())
}

//! `nppf tune`: the H-infinity design of the LPPF and NPPF controllers.
//!
//! Input: the built-in test bed of Table 1 (default), a TOML file (`--config`), or a
//! normalised gain alone (`--g`). Output: a table, or with `--json` one JSON object with
//! the keys `normalised`, `dimensional`, `excitation_levels` and `table1_printed`. Keys are
//! always present: `dimensional` and `excitation_levels` are `null` with `--g` (there is no
//! plant), `table1_printed` is `null` unless the input is the built-in test bed.

use anyhow::Result;
use clap::Args;
use nppf_api::tune::{tune, TuneRequest};
use nppf_ppf::model::TABLE1_PRINTED;
use nppf_ppf::tuning::design::Design;

use super::num;
use crate::output::{out, outln};

/// The H-infinity design of the LPPF and NPPF: for the test bed of Table 1, a design file
/// (`--config`) or a normalised gain (`--g`).
#[derive(Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub request: TuneRequest,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Runs `nppf tune`.
pub fn run(args: &TuneArgs) -> Result<()> {
    let result = tune(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    if args.json {
        outln!("{}", super::finite::json_text(&result.to_json())?)
            .map_err(super::finite::stdout_error)?;
    } else {
        out!("{}", table(&result.design, result.test_bed)).map_err(super::finite::stdout_error)?;
    }
    Ok(())
}

/// One line of the report: quantity, computed value, Table 1's printed value, equation.
type Row = (&'static str, String, Option<f64>, &'static str);

/// The human-readable report; Table 1's printed values beside the computed ones for
/// the built-in test bed.
fn table(d: &Design, test_bed: bool) -> String {
    let t = TABLE1_PRINTED;
    let n = &d.normalised;
    let (m, [f1, f2]) = (&n.minimax, n.fixed_points);
    let freqs: Vec<String> = m.peak_frequencies.iter().map(|&f| num(f)).collect();
    let mut sections: Vec<(&str, Vec<Row>)> = vec![(
        "normalised",
        vec![
            ("g", num(n.g), Some(t.g), "(4)"),
            ("mu_opt", num(n.mu_opt), Some(1.0), "(11)"),
            ("alpha_1", num(n.alpha_1), None, "(12)"),
            ("alpha_2", num(n.alpha_2), None, "(13)"),
            ("alpha_opt", num(n.alpha_opt), Some(t.alpha_opt), "(14)"),
            (
                "fixed points Omega_f1, Omega_f2",
                format!("{}, {}", num(f1), num(f2)),
                None,
                "(9)-(10)",
            ),
            ("peak bound sqrt(2/g)", num(n.peak_bound), None, "(15)"),
            (
                "true max |y1| of (mu_opt, alpha_opt)",
                format!(
                    "{} at Omega {}",
                    num(n.fixed_point_peak),
                    num(n.fixed_point_peak_frequency)
                ),
                None,
                "(8)",
            ),
            ("g_max = mu_opt^2", num(n.g_max), None, "(20)"),
            (
                "beta_opt, series as printed",
                num(n.beta_opt_series),
                Some(t.beta_opt),
                "(37)",
            ),
            (
                "beta_opt, root of (36)",
                num(n.beta_opt_exact),
                None,
                "(36)",
            ),
            ("exact minimax: mu", num(m.mu), None, ""),
            ("exact minimax: alpha", num(m.alpha), None, ""),
            ("exact minimax: max |y1|", num(m.peak), None, "(8)"),
            (
                "exact minimax: equal peaks at Omega",
                freqs.join(", "),
                None,
                "",
            ),
        ],
    )];
    if let Some(dim) = &d.dimensional {
        sections.push((
            "dimensional",
            vec![
                ("omega_1 (rad/s)", num(dim.omega_1), None, "(4)"),
                (
                    "omega_f = mu_opt omega_1 (rad/s)",
                    num(dim.omega_f),
                    None,
                    "(4)",
                ),
                ("alpha", num(dim.alpha), Some(t.alpha_opt), "(14)"),
                (
                    "kappa (1/(m^2 s^6)), beta series (37)",
                    num(dim.kappa_series),
                    Some(t.kappa_opt),
                    "(4)",
                ),
                (
                    "kappa (1/(m^2 s^6)), beta root of (36)",
                    num(dim.kappa_exact),
                    None,
                    "(4)",
                ),
            ],
        ));
    }
    let levels: Vec<(String, String, Option<f64>)> = d
        .excitation_levels
        .iter()
        .flatten()
        .enumerate()
        .map(|(i, l)| (num(l.force), num(l.delta), t.deltas.get(i).copied()))
        .collect();
    let source = if test_bed {
        "the test bed of Table 1"
    } else {
        "the given input"
    };
    let mut out = format!(
        "H-infinity design of the PPF controller for {source}
"
    );
    let line = |label: &str, computed: &str, printed: Option<f64>, eq: &str| {
        let printed = printed.filter(|_| test_bed).map(num).unwrap_or_default();
        let text = format!("  {label:<40} {computed:>24} {printed:>12}  {eq}");
        format!("{}\n", text.trim_end())
    };
    let head = if test_bed { "Table 1" } else { "" };
    for (title, rows) in &sections {
        out.push_str(&format!(
            "\n  {title:<40} {:>24} {head:>12}  eq.\n",
            "computed"
        ));
        for (label, computed, printed, eq) in rows {
            out.push_str(&line(label, computed, *printed, eq));
        }
    }
    if !levels.is_empty() {
        out.push_str(&format!(
            "\n  {:<40} {:>24} {head:>12}  eq.\n",
            "excitation F_d (N)", "delta"
        ));
        for (force, delta, printed) in &levels {
            out.push_str(&line(force, delta, *printed, "(4)"));
        }
    }
    out
}

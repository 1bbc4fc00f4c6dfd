//! `nppf tune`: the H-infinity design of the LPPF and NPPF controllers.
//!
//! Input: the built-in test bed of Table 1 (default), a TOML file (`--config`), or a
//! normalised gain alone (`--g`). Output: a table, or with `--json` one JSON object with
//! the keys `normalised`, `dimensional`, `excitation_levels` and `table1_printed`. Keys are
//! always present: `dimensional` and `excitation_levels` are `null` with `--g` (there is no
//! plant), `table1_printed` is `null` unless the input is the built-in test bed.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use nppf_ppf::config;
use nppf_ppf::model::{Setup, TABLE1_PRINTED};
use nppf_ppf::tuning::design::Design;
use serde_json::{json, Value};

use super::num;
use crate::output::{out, outln};

/// The smallest `--g`: the design is accurate down to it (the minimax peak within 1e-5 of
/// sqrt(2/g) at g = 1e-20), but below, sqrt(2/g) of eq. (15) overflows towards infinity.
pub const TUNE_MIN_GAIN: f64 = 1e-300;

/// The H-infinity design of the LPPF and NPPF: for the test bed of Table 1, a design file
/// (`--config`) or a normalised gain (`--g`).
#[derive(Args)]
pub struct TuneArgs {
    /// TOML design input (plant, controller gain g1, excitation levels); default: Table 1.
    #[arg(long, value_name = "FILE", conflicts_with = "g")]
    config: Option<PathBuf>,
    /// A normalised gain g in [1e-300, 1) instead of a plant (no dimensional values); below
    /// 1e-300 the peak bound sqrt(2/g) of eq. (15) leaves floating point (infinite at
    /// g = 1e-308).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    g: Option<f64>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Runs `nppf tune`.
pub fn run(args: &TuneArgs) -> Result<()> {
    let (design, test_bed) = design(args)?;
    if args.json {
        outln!("{}", super::finite::json_text(&json(&design, test_bed)?)?)
            .map_err(super::finite::stdout_error)?;
    } else {
        // The same check as the JSON's: no non-finite number in the table either.
        super::finite::json_text(&design)?;
        out!("{}", table(&design, test_bed)).map_err(super::finite::stdout_error)?;
    }
    Ok(())
}

/// The design of `--g`, `--config` or Table 1 (then `true`: the built-in test bed).
pub fn design(args: &TuneArgs) -> Result<(Design, bool)> {
    Ok(match (&args.config, args.g) {
        (_, Some(g)) => {
            if !(TUNE_MIN_GAIN..1.0).contains(&g) {
                bail!(
                    "--g: must be in [{}, 1) (below, the peak bound sqrt(2/g) of eq. 15 \
                     overflows), got {}",
                    num(TUNE_MIN_GAIN),
                    if g.is_finite() { num(g) } else { g.to_string() }
                );
            }
            (Design::from_gain(g)?, false)
        }
        (Some(path), None) => (Design::from_setup(&config::load(path)?)?, false),
        (None, None) => (Design::from_setup(&Setup::table1())?, true),
    })
}

/// The object `nppf tune --json` prints: the design with `table1_printed` (Table 1's
/// printed values for the built-in test bed, else null). A non-finite number is refused.
pub fn json(design: &Design, test_bed: bool) -> Result<Value> {
    // Checked before it becomes a `Value` (where NaN would turn into null).
    super::finite::json_text(design)?;
    let mut out = serde_json::to_value(design)?;
    out["table1_printed"] = if test_bed {
        let t = TABLE1_PRINTED;
        json!({ "g": t.g, "alpha_opt": t.alpha_opt, "kappa_opt": t.kappa_opt,
                "beta_opt": t.beta_opt, "deltas": t.deltas })
    } else {
        Value::Null
    };
    Ok(out)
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

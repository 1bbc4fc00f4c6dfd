//! `tune`: the H-infinity design of the LPPF and NPPF controllers (eq. 7-37) for the
//! built-in test bed of Table 1, a design file or a normalised gain alone.

use std::path::PathBuf;

use anyhow::bail;
use nppf_ppf::config;
use nppf_ppf::model::{Setup, TABLE1_PRINTED};
use nppf_ppf::tuning::design::Design;
use serde_json::{json, Value};

use crate::progress::Progress;
use crate::text::num;

/// The smallest `--g`: the design is accurate down to it (the minimax peak within 1e-5 of
/// sqrt(2/g) at g = 1e-20), but below, sqrt(2/g) of eq. (15) overflows towards infinity.
pub const TUNE_MIN_GAIN: f64 = 1e-300;

/// The H-infinity design of the LPPF and NPPF: for the test bed of Table 1, a design file
/// (`--config`) or a normalised gain (`--g`).
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct TuneRequest {
    /// TOML design input (plant, controller gain g1, excitation levels); default: Table 1.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE", conflicts_with = "g"))]
    pub config: Option<PathBuf>,
    /// A normalised gain g in [1e-300, 1) instead of a plant (no dimensional values); below
    /// 1e-300 the peak bound sqrt(2/g) of eq. (15) leaves floating point (infinite at
    /// g = 1e-308).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "G", allow_negative_numbers = true)
    )]
    pub g: Option<f64>,
}

/// The design of a [`TuneRequest`].
#[derive(Debug, Clone)]
pub struct TuneResult {
    /// The normalised design (eq. 4-37, the exact minimax), the dimensional values and the
    /// excitation levels' δ (none with a gain alone).
    pub design: Design,
    /// Whether the input is the built-in test bed of Table 1 (whose printed values are
    /// then shown beside the computed ones).
    pub test_bed: bool,
    pub warnings: Vec<String>,
}

/// The H-infinity design (section 2.2-2.3): μ_opt and α_opt of eq. (11) and (14), the
/// fixed points of eq. (9)-(10), the peak bound of eq. (15), β_opt of eq. (37) and the
/// root of eq. (36), the exact minimax of eq. (8); with a plant, the dimensional values
/// (eq. 4) and δ of each excitation level. Every number is checked finite.
pub fn tune(request: &TuneRequest, progress: &dyn Progress) -> crate::Result<TuneResult> {
    let ((design, test_bed), warnings) = crate::progress::run(progress, || {
        let out = match (&request.config, request.g) {
            (Some(_), Some(_)) => {
                bail!("--config: cannot be used with --g (the gain comes from the plant)")
            }
            (None, Some(g)) => {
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
        };
        // Checked here, before it becomes a `Value` (where NaN would turn into null).
        crate::json::json_text(&out.0)?;
        Ok(out)
    })?;
    Ok(TuneResult {
        design,
        test_bed,
        warnings,
    })
}

impl TuneResult {
    /// The object `nppf tune --json` prints: the design (`normalised`, `dimensional`,
    /// `excitation_levels`) with `table1_printed` (Table 1's printed values for the
    /// built-in test bed, else null).
    pub fn to_json(&self) -> Value {
        let mut out = serde_json::to_value(&self.design).unwrap_or(Value::Null);
        out["table1_printed"] = if self.test_bed {
            let t = TABLE1_PRINTED;
            json!({ "g": t.g, "alpha_opt": t.alpha_opt, "kappa_opt": t.kappa_opt,
                    "beta_opt": t.beta_opt, "deltas": t.deltas })
        } else {
            Value::Null
        };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Silent;

    #[test]
    fn a_gain_alone_gives_the_closed_forms_of_eq_11_to_15_and_37() {
        let g: f64 = 0.05;
        let r = tune(
            &TuneRequest {
                g: Some(g),
                ..Default::default()
            },
            &Silent,
        )
        .unwrap();
        let n = &r.design.normalised;
        assert_eq!(n.mu_opt, 1.0);
        assert!((n.alpha_opt - (3.0 * g / (4.0 * (2.0 - g))).sqrt()).abs() < 1e-15);
        assert!((n.peak_bound - (2.0 / g).sqrt()).abs() < 1e-12);
        assert!((n.beta_opt_series - (2.0 * g - 9.0 / 16.0 * g * g)).abs() < 1e-15);
        // Eq. (9)-(10): Omega_f^2 = 1 -+ sqrt(g/2) at mu = 1.
        let [f1, f2] = n.fixed_points;
        assert!((f1 * f1 - (1.0 - (g / 2.0).sqrt())).abs() < 1e-12, "{f1}");
        assert!((f2 * f2 - (1.0 + (g / 2.0).sqrt())).abs() < 1e-12, "{f2}");
        assert!(!r.test_bed && r.warnings.is_empty());
        let j = r.to_json();
        assert!(j["dimensional"].is_null() && j["table1_printed"].is_null());
        assert_eq!(j["normalised"]["g"], g);
    }

    #[test]
    fn the_default_is_table_1_and_a_bad_gain_names_the_flag() {
        let r = tune(&TuneRequest::default(), &Silent).unwrap();
        assert!(r.test_bed);
        let j = r.to_json();
        assert_eq!(j["table1_printed"]["g"], TABLE1_PRINTED.g);
        assert!(!j["dimensional"].is_null());
        let e = tune(
            &TuneRequest {
                g: Some(1.5),
                ..Default::default()
            },
            &Silent,
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("g"));
    }

    #[cfg(feature = "clap")]
    #[test]
    fn the_default_is_what_clap_parses_from_no_flags() {
        let parsed: TuneRequest = crate::clap_parse::request(&[]).unwrap();
        assert_eq!(
            format!("{parsed:?}"),
            format!("{:?}", TuneRequest::default())
        );
    }
}

//! `optimize`: the NPPF's cubic coefficient β that minimises the largest response over the
//! frequency range at a given δ (full harmonic balance), beside the fixed rules eq. (37)
//! and (36); with `delta_range`, the one β best over a range of δ (beyond the paper).

use anyhow::bail;
use nppf_engine::frf::FrfOptions;
use nppf_ppf::model::Normalised;
use nppf_ppf::tuning::forcing::{
    optimal_beta_search, robust_beta_search, BetaOptimum, Largest, Objective,
};
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::{json, Value};

use crate::params::{parse_interval, parse_range, MAX_DELTA, MIN_GAIN};
use crate::progress::{Progress, Stage};
use crate::text::num;

/// The default `--omega`.
pub const DEFAULT_OMEGA: &str = "0.6:2.4";

/// What `nppf optimize` computes (`--json` stays in the CLI).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct OptimizeRequest {
    /// Kept for compatibility: only `nppf` has a β to optimise.
    #[cfg_attr(feature = "clap", arg(long, default_value = "nppf", hide = true))]
    pub controller: String,
    /// What β minimises: `worst`, the largest response over the main branch and every
    /// isola (what a disturbance can bring), or `from-rest`, the largest peak of the main
    /// branch alone (continued from the low end of --omega, where a response from rest
    /// starts; isolas ignored: what eq. 36-37 tune). Both figures are printed either way.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value = "worst", value_parser = ["worst", "from-rest"])
    )]
    pub objective: String,
    /// Normalised gain g (eq. 4), in [1e-6, 1); μ and α from eq. (11) and (14).
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.05, allow_negative_numbers = true)
    )]
    pub g: f64,
    /// Normalised nonlinearity δ in [0, 1] (the paper's 0.003, as `frf`).
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.003, allow_negative_numbers = true)
    )]
    pub delta: f64,
    /// Modal damping ratio of the primary.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.01, allow_negative_numbers = true)
    )]
    pub zeta: f64,
    /// Frequency range MIN:MAX. Wider than `frf`'s 0.6:1.5: at larger δ (or β) the isola's
    /// and the merged branch's resonances lie beyond Ω = 1.5, and a narrower range would
    /// hide the worst case.
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            default_value = DEFAULT_OMEGA,
            value_name = "MIN:MAX",
            allow_hyphen_values = true
        )
    )]
    #[serde(deserialize_with = "omega_text")]
    pub omega: String,
    /// Harmonics of the balance, 1 to 16.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, default_value_t = 5)
    )]
    pub harmonics: usize,
    /// Also the one β best over δ in A:B, 0 <= A < B <= 1 (`--deltas` values).
    #[cfg_attr(feature = "clap", arg(long, value_name = "A:B"))]
    #[serde(deserialize_with = "crate::params::range_text")]
    pub delta_range: Option<String>,
    /// Number of δ values in `--delta-range`, 2 to 100 (default 5; each costs about 5 s);
    /// only with `--delta-range`.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub deltas: Option<usize>,
}

impl Default for OptimizeRequest {
    fn default() -> Self {
        Self {
            controller: "nppf".into(),
            objective: "worst".into(),
            g: 0.05,
            delta: 0.003,
            zeta: 0.01,
            omega: DEFAULT_OMEGA.into(),
            harmonics: 5,
            delta_range: None,
            deltas: None,
        }
    }
}

/// `omega` as `"MIN:MAX"` or a pair ([`crate::params::range_text`]); null is the default.
fn omega_text<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    Ok(crate::params::range_text(d)?.unwrap_or_else(|| DEFAULT_OMEGA.into()))
}

/// The most `--deltas` values: each costs a β search of about [`SECONDS_PER_DELTA`]
/// seconds at H = 5 (measured on the 2-core reference machine: 4 values, 23 s with the
/// single-δ search), so 100 take about 9 minutes.
pub const MAX_DELTAS: usize = 100;
/// Seconds a δ value of `--delta-range` costs at `--harmonics 5` (measured).
pub const SECONDS_PER_DELTA: f64 = 5.0;

/// The answer of [`optimize`].
#[derive(Debug, Clone)]
pub struct OptimizeResult {
    pub objective: Objective,
    /// δ and g of the request.
    pub delta: f64,
    pub g: f64,
    /// β of eq. (37) and the root of eq. (36).
    pub rules: [f64; 2],
    /// The β found at δ, with the largest responses at it and at the rules.
    pub best: BetaOptimum,
    /// With `delta_range`: its δ values and the one β best over them.
    pub deltas: Option<Vec<f64>>,
    pub robust: Option<BetaOptimum>,
    pub warnings: Vec<String>,
}

/// `seconds` in words: seconds, minutes, hours or days.
fn duration(seconds: f64) -> String {
    match seconds {
        s if s < 120.0 => format!("{} s", num(s.round())),
        s if s < 7200.0 => format!("{} min", num((s / 60.0).round())),
        s if s < 172_800.0 => format!("{} h", num((s / 3600.0).round())),
        s => format!("{} days", num((s / 86_400.0).round())),
    }
}

/// A number for a message: short, `NaN` and `inf` as themselves.
fn shown(v: f64) -> String {
    if v.is_finite() {
        num(v)
    } else {
        v.to_string()
    }
}

/// The NPPF's β minimising the largest response `max |y1|` over `omega` at δ (the full
/// harmonic balance of eq. 4-6 with μ, α of eq. 11 and 14), by `objective`: the worst
/// case over the main branch and its isolas (continued in β), or the main branch's peak
/// from rest; beside the rules of eq. (37) and (36). The β range starts at 4 times the
/// rules and is doubled while the best value lies at its end (`at_bound` if it still does
/// after the last doubling). With `delta_range`, also the one β best over its δ values.
pub fn optimize(
    request: &OptimizeRequest,
    progress: &dyn Progress,
) -> crate::Result<OptimizeResult> {
    let (mut result, warnings) = crate::progress::run(progress, || compute(request, progress))?;
    result.warnings = warnings;
    Ok(result)
}

fn compute(args: &OptimizeRequest, progress: &dyn Progress) -> anyhow::Result<OptimizeResult> {
    if args.controller != "nppf" {
        bail!(
            "--controller: only nppf has a cubic coefficient to optimise, got {:?}",
            args.controller
        );
    }
    let objective: Objective = args
        .objective
        .parse()
        .map_err(|e| anyhow::anyhow!("--objective: {e}"))?;
    if !(MIN_GAIN..1.0).contains(&args.g) {
        bail!(
            "--g: must be in [{}, 1) (eq. 14 needs g < 1; below {0} the controller barely acts), got {}",
            num(MIN_GAIN),
            shown(args.g)
        );
    }
    if !(0.0..=MAX_DELTA).contains(&args.delta) {
        bail!(
            "--delta: must be in [0, {}] (the paper's cases are below 0.02), got {}",
            num(MAX_DELTA),
            shown(args.delta)
        );
    }
    if !(args.zeta >= 0.0 && args.zeta < 1.0) {
        bail!(
            "--zeta: must be in [0, 1) (the primary is a lightly damped structure: modal \
             damping ratio below 1), got {}",
            shown(args.zeta)
        );
    }
    if !(1..=16).contains(&args.harmonics) {
        bail!(
            "--harmonics: must be from 1 to 16 here (each beta costs a full response with its \
             isolas), got {}",
            args.harmonics
        );
    }
    let omega = parse_range("--omega", &args.omega)?;
    if args.delta_range.is_none() {
        crate::check::refuse_ignored(
            &[("--deltas", args.deltas.is_some())]
                .iter()
                .filter_map(|(f, given)| given.then_some(*f))
                .collect::<Vec<_>>(),
            "without --delta-range A:B (the delta values it spans)",
        )?;
    }
    crate::check::warn_isola_resolution(omega, 40);
    // Checked before the search, which takes seconds.
    let deltas: Option<Vec<f64>> = match &args.delta_range {
        None => None,
        Some(range) => {
            let [a, b] = parse_interval(
                "--delta-range",
                range,
                [0.0, MAX_DELTA],
                false,
                "the values of --delta",
            )?;
            let n = args.deltas.unwrap_or(5);
            if !(2..=MAX_DELTAS).contains(&n) {
                bail!(
                    "--deltas: must be from 2 to {MAX_DELTAS} (each value costs a beta search, \
                     about {} s at --harmonics 5: {n} values would take about {}), got {n}",
                    SECONDS_PER_DELTA,
                    duration(n as f64 * SECONDS_PER_DELTA * args.harmonics as f64 / 5.0)
                );
            }
            Some(
                (0..n)
                    .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                    .collect(),
            )
        }
    };
    let options = FrfOptions {
        skip_stability: true,
        ..FrfOptions::over(args.harmonics, omega)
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
    let mut stage = Stage::bar(progress, "optimize");
    let best = optimal_beta_search(&p, &options, beta_max, &rules, objective, |s| {
        stage.set_fraction(s.fraction())
    })?;
    stage.finish();
    let robust = match &deltas {
        Some(deltas) => {
            let mut stage = Stage::bar(progress, "optimize over --delta-range");
            let r = robust_beta_search(&p, deltas, &options, beta_max, &rules, objective, |s| {
                stage.set_fraction(s.fraction())
            })?;
            stage.finish();
            Some(r)
        }
        None => None,
    };
    check_finite(&best, &rules, robust.as_ref())?;
    Ok(OptimizeResult {
        objective,
        delta: args.delta,
        g,
        rules,
        best,
        deltas,
        robust,
        warnings: Vec::new(),
    })
}

/// Refuses a non-finite number in the answer (in JSON it would be `null`).
fn check_finite(
    best: &BetaOptimum,
    rules: &[f64; 2],
    robust: Option<&BetaOptimum>,
) -> anyhow::Result<()> {
    for (prefix, o) in std::iter::once(("", best)).chain(robust.map(|r| ("robust.", r))) {
        let l = &o.largest;
        crate::json::ensure_finite(
            [
                (format!("{prefix}beta"), o.beta),
                (format!("{prefix}peak"), o.peak),
                (format!("{prefix}omega_peak"), o.omega),
                (format!("{prefix}beta_searched"), o.beta_max),
                (format!("{prefix}peak_worst"), l.worst.peak),
                (format!("{prefix}peak_from_rest"), l.from_rest.peak),
                (format!("{prefix}omega_worst"), l.worst.omega),
                (format!("{prefix}omega_from_rest"), l.from_rest.omega),
            ]
            .iter()
            .map(|(k, v)| (k.as_str(), *v)),
        )?;
    }
    let rl = &best.rules_largest;
    crate::json::ensure_finite([
        ("beta_series", rules[0]),
        ("beta_exact", rules[1]),
        ("peak_series", best.at_rules[0]),
        ("peak_exact", best.at_rules[1]),
        ("peak_series_worst", rl[0].worst.peak),
        ("peak_series_from_rest", rl[0].from_rest.peak),
        ("peak_exact_worst", rl[1].worst.peak),
        ("peak_exact_from_rest", rl[1].from_rest.peak),
    ])
}

/// `peak_{prefix}worst` and `peak_{prefix}from_rest` (and their `omega_` when `omega`).
fn figures(out: &mut Value, prefix: &str, l: &Largest, omega: bool) {
    out[format!("peak_{prefix}worst")] = json!(l.worst.peak);
    out[format!("peak_{prefix}from_rest")] = json!(l.from_rest.peak);
    if omega {
        out[format!("omega_{prefix}worst")] = json!(l.worst.omega);
        out[format!("omega_{prefix}from_rest")] = json!(l.from_rest.omega);
    }
}

impl OptimizeResult {
    /// The object `nppf optimize --json` prints.
    pub fn to_json(&self) -> Value {
        let (best, [series, exact]) = (&self.best, self.rules);
        // At the rules with every isola the search met (the probe search alone may miss
        // one).
        let [at_series, at_exact] = [best.rules_largest[0], best.rules_largest[1]];
        let mut out = json!({
            "objective": self.objective.name(),
            "delta": self.delta, "g": self.g,
            "beta": best.beta, "peak": best.peak,
            "omega_peak": best.omega, "at_range_end": best.at_range_end,
            "beta_searched": [0.0, best.beta_max],
            "at_bound": best.at_bound,
            "beta_series": series, "peak_series": best.at_rules[0],
            "beta_exact": exact, "peak_exact": best.at_rules[1],
        });
        figures(&mut out, "", &best.largest, true);
        figures(&mut out, "series_", &at_series, false);
        figures(&mut out, "exact_", &at_exact, false);
        if let (Some(deltas), Some(r)) = (&self.deltas, &self.robust) {
            let mut robust = json!({
                "deltas": deltas, "beta": r.beta, "peak": r.peak,
                "beta_searched": [0.0, r.beta_max], "at_bound": r.at_bound,
                "omega_peak": r.omega, "at_range_end": r.at_range_end,
            });
            figures(&mut robust, "", &r.largest, true);
            out["robust"] = robust;
        }
        out
    }
}

#[cfg(test)]
mod tests;

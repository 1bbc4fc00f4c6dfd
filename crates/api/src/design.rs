//! `design`, the main job: the tuned LPPF and NPPF for the built-in test bed (Table 1) or a
//! design file, and what each achieves at every excitation level, from rest and in the
//! worst case over coexisting responses (`nppf_ppf::performance`); or, with a structure,
//! the design on one of its modes checked on the whole structure (`nppf_structure::design`).

use std::path::PathBuf;

use anyhow::bail;
use nppf_engine::hb::max_abs;
use nppf_ppf::config;
use nppf_ppf::model::Setup;
use nppf_ppf::performance::{
    predict, BetaRule, LevelPrediction, Performance, Prediction, PredictionOptions, Summary,
};
use nppf_structure::design::{design_structure_modes, StructureDesign, StructureOptions};
use serde_json::Value;

use crate::progress::{Progress, Stage};
use crate::table::Cell;
use crate::text::num;

/// The default `--omega`.
pub const DEFAULT_OMEGA: &str = "0.5:2.5";

/// `--beta`: how the NPPF's β is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Beta {
    #[default]
    Series,
    Exact,
    Optimal,
    Robust,
}

impl From<Beta> for BetaRule {
    fn from(b: Beta) -> Self {
        match b {
            Beta::Series => BetaRule::Series,
            Beta::Exact => BetaRule::Exact,
            Beta::Optimal => BetaRule::Optimal,
            Beta::Robust => BetaRule::Robust,
        }
    }
}

/// What `nppf design` computes (its output flags stay in the CLI).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct DesignRequest {
    /// Design input (plant, actuator gain g1, excitation levels); default: Table 1.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE"))]
    pub config: Option<PathBuf>,
    /// Normalised frequency range MIN:MAX of the predicted responses.
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "MIN:MAX",
            default_value = DEFAULT_OMEGA,
            allow_hyphen_values = true
        )
    )]
    #[serde(deserialize_with = "omega_text")]
    pub omega: String,
    /// The NPPF's beta: eq. (37), the root of eq. (36), the worst-case optimum at each
    /// level (a level-dependent controller) or one beta best over all levels.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Beta::Series))]
    pub beta: Beta,
    /// A structure file (beam or matrices with an actuator; `nppf modes`), or
    /// builtin:testbed-beam: tune on one of its modes and check on the whole structure.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "FILE", conflicts_with = "config")
    )]
    pub structure: Option<PathBuf>,
    /// With --structure: the targeted mode, from 1, or several (`1,2`: one filter per
    /// mode, tuned in turn with the ones before in place, each checked with all).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "R[,R...]",
            requires = "structure",
            allow_hyphen_values = true
        )
    )]
    pub mode: Option<String>,
}

impl Default for DesignRequest {
    fn default() -> Self {
        Self {
            config: None,
            omega: DEFAULT_OMEGA.into(),
            beta: Beta::Series,
            structure: None,
            mode: None,
        }
    }
}

/// `omega` as `"MIN:MAX"` or a pair ([`crate::params::range_text`]); null is the default.
fn omega_text<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    Ok(crate::params::range_text(d)?.unwrap_or_else(|| DEFAULT_OMEGA.into()))
}

/// What was designed.
#[derive(Debug, Clone)]
pub enum Designed {
    /// The single-mode design (no `structure`): the prediction and its summary.
    Mode {
        performance: Box<Performance>,
        summary: Box<Summary>,
    },
    /// With `structure`: one design per mode of `mode`, in that order.
    Structure(Vec<StructureDesign>),
}

/// The result of [`design`].
#[derive(Debug, Clone)]
pub struct DesignResult {
    pub designed: Designed,
    pub warnings: Vec<String>,
}

/// The design and its predicted performance (sections 2.2-2.4): the LPPF of eq. (11) and
/// (14) and the NPPF with β by `beta` (eq. 37, the root of eq. 36, or the worst-case
/// optimum found by harmonic balance over the main branch and its isolas), each level's
/// responses without control, with the LPPF and with the NPPF; with `structure`, tuned on
/// the mode's SDOF model (its modal mass and stiffness at the actuator) and checked on the
/// whole structure (closed-loop stability, spillover). Warns when `omega` holds no
/// resonance. Every number of the summary is checked finite.
pub fn design(request: &DesignRequest, progress: &dyn Progress) -> crate::Result<DesignResult> {
    let (designed, warnings) = crate::progress::run(progress, || {
        let designed = match &request.structure {
            Some(path) => Designed::Structure(structure_designs(request, path, progress)?),
            None => {
                let performance = performance(request, progress)?;
                let summary = performance.summary();
                Designed::Mode {
                    performance: Box::new(performance),
                    summary: Box::new(summary),
                }
            }
        };
        let summaries: Vec<Summary> = match &designed {
            Designed::Mode { summary, .. } => vec![(**summary).clone()],
            Designed::Structure(d) => d.iter().map(|d| d.summary.as_summary()).collect(),
        };
        for s in &summaries {
            if let Some(w) = no_resonance_warning(s, &request.omega) {
                crate::warn!("{w}");
            }
        }
        // Checked here, so that a result holds finite numbers only.
        json_text(&designed)?;
        Ok(designed)
    })?;
    Ok(DesignResult { designed, warnings })
}

/// The prediction of a single-mode design ([`predict`]): the setup of `config` or Table 1,
/// checked, at the `omega` range and `beta` rule.
fn performance(request: &DesignRequest, progress: &dyn Progress) -> anyhow::Result<Performance> {
    let setup = match &request.config {
        Some(path) => config::load(path)?,
        None => Setup::table1(),
    };
    if setup.plant.zeta <= 0.0 {
        // The uncontrolled reference is then unbounded at resonance (no reduction to
        // compute), and its harmonic balance singular wherever k Omega = 1, k <= H.
        bail!(
            "{}plant.zeta: design needs a damped primary (zeta > 0; Table 1 has 0.01): \
             undamped, the uncontrolled response is unbounded at its resonance and singular \
             at Omega = 1/k for each harmonic k, so no reduction can be computed; got {}",
            request
                .config
                .as_ref()
                .map_or(String::new(), |p| format!("{}: ", p.display())),
            num(setup.plant.zeta)
        );
    }
    let options = PredictionOptions {
        omega: crate::params::parse_range("--omega", &request.omega)?,
        beta: request.beta.into(),
        ..Default::default()
    };
    let mut stage = Stage::bar(progress, "design");
    let performance = predict(&setup, &options, |f| stage.set_fraction(f))?;
    stage.finish();
    Ok(performance)
}

/// The designs of `structure` (a file or `builtin:testbed-beam`), one per mode of `mode`
/// (default 1), at the `omega` range and `beta` rule.
fn structure_designs(
    request: &DesignRequest,
    path: &std::path::Path,
    progress: &dyn Progress,
) -> anyhow::Result<Vec<StructureDesign>> {
    let modes: Vec<usize> = match &request.mode {
        None => vec![1],
        Some(text) => text
            .split(',')
            .map(|m| {
                m.trim().parse::<usize>().map_err(|_| {
                    anyhow::anyhow!(
                        "--mode: expected mode numbers from 1, e.g. 1 or 1,2; got `{text}`"
                    )
                })
            })
            .collect::<anyhow::Result<_>>()?,
    };
    let structure = crate::modes::load_structure(path)?;
    let options = StructureOptions {
        prediction: PredictionOptions {
            omega: crate::params::parse_range("--omega", &request.omega)?,
            beta: request.beta.into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut stage = Stage::bar(progress, "design");
    let designs = design_structure_modes(&structure, &modes, &options, |f| stage.set_fraction(f))
        .map_err(crate::modes::structure_error)?;
    stage.finish();
    Ok(designs)
}

/// The warning for a design whose range holds no resonance: every level's responses,
/// controlled or not, largest at an end of the range (still rising there), so that the
/// reductions compare no peaks. It says which end and which way to widen `--omega`.
pub fn no_resonance_warning(s: &Summary, omega: &str) -> Option<String> {
    let responses: Vec<_> = s
        .levels
        .iter()
        .flat_map(|l| [&l.none, &l.lppf, &l.nppf])
        .collect();
    if responses.is_empty() || !responses.iter().all(|r| r.at_range_end) {
        return None;
    }
    let [lo, hi] = [
        s.omega_range[0].min(s.omega_range[1]),
        s.omega_range[0].max(s.omega_range[1]),
    ];
    // Where each maximum lies, in units of the design's natural frequency.
    let low = |r: &&nppf_ppf::performance::ResponseSummary| {
        let at = r.max_frequency_hz / s.natural_frequency_hz;
        (at - lo).abs() <= (at - hi).abs()
    };
    let end = if responses.iter().all(low) {
        Some(("lower", lo, "below"))
    } else if !responses.iter().any(low) {
        Some(("upper", hi, "above"))
    } else {
        None
    };
    let (where_, widen) = match end {
        Some((end, at, way)) => (
            format!(
                "the {end} end of the range, Omega = {}, still rising towards it",
                num(at)
            ),
            format!("widen --omega {way} {}", num(at)),
        ),
        None => (
            "an end of the range".to_string(),
            "widen --omega".to_string(),
        ),
    };
    Some(format!(
        "warning: the analysed range holds no resonance (--omega {omega}: every response is \
         largest at {where_}, so the reductions compare no peaks); the resonance is near \
         Omega = 1: {widen} (the default is {DEFAULT_OMEGA})"
    ))
}

/// The summary's text: `summary.json` and what `nppf design --json` prints, its keys in
/// the summary's field order (one structure design's summary, or `{"modes": [...]}` for
/// several); refused when a number is not finite.
fn json_text(designed: &Designed) -> anyhow::Result<String> {
    match designed {
        Designed::Mode { summary, .. } => crate::json::json_text(summary),
        Designed::Structure(designs) => match &designs[..] {
            [one] => crate::json::json_text(&one.summary),
            _ => {
                let summaries: Vec<_> = designs.iter().map(|d| &d.summary).collect();
                crate::json::json_text(&serde_json::json!({ "modes": summaries }))
            }
        },
    }
}

impl DesignResult {
    /// The object `nppf design --json` prints (and `summary.json` holds): the design's
    /// summary; with `structure`, one design's summary or `{"modes": [...]}` for several.
    pub fn to_json(&self) -> Value {
        serde_json::from_str(&self.json_text()).unwrap_or(Value::Null)
    }

    /// [`DesignResult::to_json`] as the CLI prints it (pretty, the keys in the summary's
    /// field order).
    pub fn json_text(&self) -> String {
        // Checked when the result was made.
        json_text(&self.designed).unwrap_or_default()
    }

    /// The single-mode prediction, without `structure`.
    pub fn performance(&self) -> Option<&Performance> {
        match &self.designed {
            Designed::Mode { performance, .. } => Some(performance),
            Designed::Structure(_) => None,
        }
    }

    /// The single-mode summary, without `structure`.
    pub fn summary(&self) -> Option<&Summary> {
        match &self.designed {
            Designed::Mode { summary, .. } => Some(summary),
            Designed::Structure(_) => None,
        }
    }

    /// The structure designs, with `structure` (else empty).
    pub fn structure_designs(&self) -> &[StructureDesign] {
        match &self.designed {
            Designed::Mode { .. } => &[],
            Designed::Structure(d) => d,
        }
    }
}

/// The three predictions of a level with their names (`none`, `lppf`, `nppf`).
pub fn named(l: &LevelPrediction) -> [(&'static str, &Prediction); 3] {
    [("none", &l.none), ("lppf", &l.lppf), ("nppf", &l.nppf)]
}

/// `max |y1|` of a coefficient vector of the PPF system at `harmonics`.
pub fn y1(x: &[f64], harmonics: usize) -> f64 {
    max_abs(x, x.len() / (2 * harmonics + 1), harmonics, 0)
}

/// One point of `frf.csv`: controller, force (N), branch (0 the main one), frequency (Hz),
/// receptance (m/N), stable.
pub type FrfRow = (&'static str, f64, usize, f64, f64, bool);

/// The header of `frf.csv`.
pub const FRF_HEADER: [&str; 6] = [
    "controller",
    "force_n",
    "branch",
    "frequency_hz",
    "receptance_m_per_n",
    "stable",
];

/// The rows of `frf.csv`: every level's responses, controlled or not, branch by branch.
pub fn frf_rows(perf: &Performance) -> Vec<FrfRow> {
    let (m_per_n, hz) = perf.scales();
    let h = perf.options.harmonics;
    let mut rows = Vec::new();
    for level in &perf.levels {
        for (name, p) in named(level) {
            let branches = std::iter::once(&p.main).chain(p.detached.iter().map(|d| &d.response));
            for (b, r) in branches.enumerate() {
                for (j, q) in r.points().iter().enumerate() {
                    rows.push((
                        name,
                        level.force,
                        b,
                        q.omega * hz,
                        y1(&q.x, h) * m_per_n,
                        r.stable(j).unwrap_or(true),
                    ));
                }
            }
        }
    }
    rows
}

/// `frf.csv` as cells ([`FRF_HEADER`], [`frf_rows`]): the controller's name a label.
pub fn frf_table(perf: &Performance) -> Vec<Vec<Cell>> {
    frf_rows(perf)
        .into_iter()
        .map(|(name, force, b, f, x, stable)| {
            vec![
                Cell::Label(name.into()),
                Cell::Number(force),
                Cell::Number(b as f64),
                Cell::Number(f),
                Cell::Number(x),
                Cell::Flag(stable),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use super::*;
    use crate::{Interrupt, Silent};

    fn run(request: DesignRequest) -> DesignResult {
        design(&request, &Silent).unwrap()
    }

    #[test]
    fn the_lppf_is_eq_11_and_14_and_the_uncontrolled_peak_the_duffing_backbone() {
        let r = run(DesignRequest::default());
        let s = r.summary().unwrap();
        let l = &s.lppf;
        let g = l.g;
        let plant = Setup::table1().plant;
        // Eq. (4): g = g1 / (k_t omega_1^2)... as the plant defines it; eq. (11), (14), (20).
        assert!((g - plant.normalised_gain(39000.0)).abs() < 1e-15);
        assert_eq!(l.mu, 1.0);
        assert!((l.alpha - (3.0 * g / (4.0 * (2.0 - g))).sqrt()).abs() < 1e-14);
        assert!((l.stability_margin - (1.0 - g)).abs() < 1e-14);
        assert!((l.omega_f_rad_s - plant.omega_1()).abs() < 1e-9);
        // The uncontrolled primary at the smallest level, by the first harmonic: at the peak
        // c w a = F and m w^2 = k_t + 3/4 k3 a^2 (the hardening backbone).
        let force = Setup::table1().excitation.levels[0];
        let (m, kt, k3) = (plant.m1, plant.k_t(), plant.k3);
        let c = 2.0 * plant.zeta * (kt * m).sqrt();
        let mut a = force / (c * plant.omega_1());
        for _ in 0..200 {
            let w = ((kt + 0.75 * k3 * a * a) / m).sqrt();
            a = force / (c * w);
        }
        let got = s.levels[0].none.max_receptance_m_per_n;
        assert!(
            (got / (a / force) - 1.0).abs() < 0.03,
            "{got} vs the backbone's {}",
            a / force
        );
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        // The JSON is the summary, and the CSV has every point of every branch.
        let j = r.to_json();
        assert_eq!(j["lppf"]["g"], g);
        assert_eq!(j["levels"].as_array().unwrap().len(), 7);
        let rows = frf_table(r.performance().unwrap());
        assert!(rows.len() > 7 * 3 * 10 && rows.iter().all(|row| row.len() == FRF_HEADER.len()));
    }

    #[test]
    fn a_range_far_from_the_resonance_warns_which_end_and_the_default_does_not() {
        let r = run(DesignRequest {
            omega: "3:4".into(),
            ..Default::default()
        });
        assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
        let w = &r.warnings[0];
        assert!(
            w.starts_with("the analysed range holds no resonance (--omega 3:4: ")
                && w.contains("the lower end of the range, Omega = 3")
                && w.contains("widen --omega below 3"),
            "{w}"
        );
        let r = run(DesignRequest {
            omega: "0.1:0.3".into(),
            ..Default::default()
        });
        assert!(
            r.warnings.len() == 1
                && r.warnings[0].contains("the upper end of the range, Omega = 0.3"),
            "{:?}",
            r.warnings
        );
        assert!(run(DesignRequest::default()).warnings.is_empty());
    }

    /// A progress sink whose token the test requests.
    struct Stoppable(Interrupt);

    impl Progress for Stoppable {
        fn interrupt(&self) -> Option<&Interrupt> {
            Some(&self.0)
        }
    }

    #[test]
    fn a_long_design_stops_soon_after_its_token_is_requested() {
        let sink = Stoppable(Interrupt::new());
        let request = DesignRequest {
            beta: Beta::Optimal,
            ..Default::default()
        };
        let (result, stopped) = std::thread::scope(|s| {
            let token = sink.0.clone();
            let stopper = s.spawn(move || {
                std::thread::sleep(Duration::from_millis(200));
                token.request();
                Instant::now()
            });
            let result = design(&request, &sink);
            let end = Instant::now();
            (result, end - stopper.join().unwrap())
        });
        assert!(
            matches!(result, Err(crate::Error::Interrupted)),
            "{result:?}"
        );
        assert!(
            stopped < Duration::from_secs(1),
            "stopped {stopped:?} after the request"
        );
    }

    #[test]
    fn a_request_reads_python_keywords_a_pair_and_kebab_case_names() {
        let r: DesignRequest =
            serde_json::from_value(serde_json::json!({"omega": [0.6, 1.5], "beta": "optimal"}))
                .unwrap();
        assert_eq!((r.omega.as_str(), r.beta), ("0.6:1.5", Beta::Optimal));
        let r: DesignRequest = serde_json::from_value(serde_json::json!({})).unwrap();
        assert_eq!(format!("{r:?}"), format!("{:?}", DesignRequest::default()));
        assert!(serde_json::from_value::<DesignRequest>(serde_json::json!({"out": "x"})).is_err());
    }

    #[cfg(feature = "clap")]
    #[test]
    fn the_default_is_what_clap_parses_from_no_flags() {
        let parsed: DesignRequest = crate::clap_parse::request(&[]).unwrap();
        assert_eq!(
            format!("{parsed:?}"),
            format!("{:?}", DesignRequest::default())
        );
    }
}

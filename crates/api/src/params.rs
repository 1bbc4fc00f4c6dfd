//! What `nppf frf` and `nppf simulate` share: the PPF system's flags (eq. 4-6 with the
//! tuning of eq. 11, 14, 36-37), or a general system file (`--system`, which the PPF
//! flags conflict with), and frequency ranges.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use nppf_engine::system::MechanicalSystem;
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};
use nppf_ppf::tuning::{lppf, nppf};
use serde_json::{json, Value};

use crate::system_file;
use crate::text::num;

/// Which controller acts on the Duffing oscillator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum ControllerArg {
    Lppf,
    Nppf,
    None,
}

impl ControllerArg {
    pub fn name(self) -> &'static str {
        match self {
            Self::Lppf => "lppf",
            Self::Nppf => "nppf",
            Self::None => "none",
        }
    }
}

/// How β is chosen when `--beta` is not given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum BetaRule {
    /// Eq. (37) as printed: β = 2g − 9/16 g².
    Series,
    /// The root of the equal-peak condition (36) at first order in δ, always solved for
    /// μ = 1, α = α_opt (eq. 11, 14) and an undamped primary, whatever the system's own μ,
    /// α and damping are (2g for g < 1e-5).
    Exact,
}

/// The defaults of the PPF flags: the paper's Figure 4(b) NPPF.
pub const DEFAULT_CONTROLLER: ControllerArg = ControllerArg::Nppf;
pub const DEFAULT_G: f64 = 0.05;
pub const DEFAULT_DELTA: f64 = 0.003;
pub const DEFAULT_ZETA: f64 = 0.01;

/// The PPF system's parameters, shared by `nppf frf` and `nppf simulate`. Every flag is
/// optional so that one given with `--system`, or one that the chosen controller does not
/// use (β for `lppf`; g, μ, α and β for `none`), is refused. A request flattens it
/// (`#[serde(flatten)]`: its fields are the request's keys).
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct PpfArgs {
    /// Controller on the Duffing oscillator [default: nppf].
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub controller: Option<ControllerArg>,
    /// Normalised gain g (eq. 4), in (0, mu^2) [default: 0.05].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub g: Option<f64>,
    /// Normalised nonlinearity delta = k3 F_d^2 / k_t^3 (eq. 4) [default: 0.003].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub delta: Option<f64>,
    /// Cubic coefficient beta of the NPPF (eq. 6) [default: --beta-ratio x the
    /// --beta-rule value].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true, conflicts_with_all = ["beta_rule", "beta_ratio"]))]
    pub beta: Option<f64>,
    /// Rule for beta when --beta is not given: series (eq. 37) or exact (eq. 36 solved
    /// for mu = 1, alpha = alpha_opt, zeta = 0, whatever --mu, --alpha, --zeta are)
    /// [default: series].
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub beta_rule: Option<BetaRule>,
    /// beta = R x the --beta-rule value, R finite and >= 0 (Figure 4(a) uses
    /// beta / beta_opt = 1/4 to 4) [default: 1].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "R", allow_negative_numbers = true)
    )]
    pub beta_ratio: Option<f64>,
    /// Frequency ratio mu [default: eq. (11), 1].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub mu: Option<f64>,
    /// Controller damping alpha [default: eq. (14), alpha_opt(g)].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub alpha: Option<f64>,
    /// Modal damping ratio of the primary [default: 0.01, section 2.4].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub zeta: Option<f64>,
}

fn finite(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        bail!("--{name}: must be a finite number, got {v}")
    }
}

/// The largest `--delta` accepted: δ = 1 already bends the response far beyond the
/// paper's cases (δ ≤ 0.02) and the harmonic balance's reach at small H.
pub const MAX_DELTA: f64 = 1.0;
/// The largest `--mu`, `--alpha` and `|--beta|` accepted (the paper's values are near
/// 1, 0.14 and 0.1); beyond, the controller is detuned past any meaning.
pub const MAX_CONTROLLER_PARAMETER: f64 = 100.0;
/// The smallest normalised gain g that `tune`, `optimize` and `loci` accept: below, the
/// fixed points of eq. (9)-(10) lie closer than 1e-3 and the peak bound sqrt(2/g) of
/// eq. (15) exceeds 1400 (at g = 1e-308 it is infinite).
pub const MIN_GAIN: f64 = 1e-6;
/// The frequencies `parse_range` accepts: from `MIN_FREQUENCY` to `MAX_FREQUENCY`, so
/// that Ω², (H Ω)² and the period 2π/Ω stay far inside floating point.
pub const MIN_FREQUENCY: f64 = 1e-9;
pub const MAX_FREQUENCY: f64 = 1e9;

/// Checks `0 < v <= MAX_CONTROLLER_PARAMETER` for `--name`.
fn controller_parameter(name: &str, v: f64) -> Result<f64> {
    let v = finite(name, v)?;
    if !(v > 0.0 && v <= MAX_CONTROLLER_PARAMETER) {
        bail!(
            "--{name}: must be in (0, {}], got {}",
            num(MAX_CONTROLLER_PARAMETER),
            num(v)
        );
    }
    Ok(v)
}

impl PpfArgs {
    /// The controller, given or default.
    pub fn controller(&self) -> ControllerArg {
        self.controller.unwrap_or(DEFAULT_CONTROLLER)
    }

    /// The flags given on the command line, in the order of `--help`.
    pub fn given(&self) -> Vec<&'static str> {
        [
            ("--controller", self.controller.is_some()),
            ("--g", self.g.is_some()),
            ("--delta", self.delta.is_some()),
            ("--beta", self.beta.is_some()),
            ("--beta-rule", self.beta_rule.is_some()),
            ("--beta-ratio", self.beta_ratio.is_some()),
            ("--mu", self.mu.is_some()),
            ("--alpha", self.alpha.is_some()),
            ("--zeta", self.zeta.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
        .collect()
    }

    /// The given flags that the chosen controller does not use: the β flags without the
    /// NPPF, and g, μ, α as well without a controller.
    pub fn unused(&self) -> Vec<&'static str> {
        let unused: &[&str] = match self.controller() {
            ControllerArg::Nppf => &[],
            ControllerArg::Lppf => &["--beta", "--beta-rule", "--beta-ratio"],
            ControllerArg::None => &[
                "--g",
                "--beta",
                "--beta-rule",
                "--beta-ratio",
                "--mu",
                "--alpha",
            ],
        };
        self.given()
            .into_iter()
            .filter(|f| unused.contains(f))
            .collect()
    }

    /// The normalised parameters, tuned by eq. (11), (14) and (37)/(36) unless
    /// overridden. Without a controller, g, μ, α and β are not computed or checked (they
    /// are 0, 1, 0 and 0); with the LPPF, β is 0.
    pub fn normalised(&self) -> Result<Normalised> {
        let delta = finite("delta", self.delta.unwrap_or(DEFAULT_DELTA))?;
        if delta < 0.0 {
            bail!("--delta: must be non-negative, got {}", num(delta));
        }
        if delta > MAX_DELTA {
            bail!(
                "--delta: must be in [0, {}] (the paper's cases are below 0.02), got {}",
                num(MAX_DELTA),
                num(delta)
            );
        }
        let zeta = finite("zeta", self.zeta.unwrap_or(DEFAULT_ZETA))?;
        if !(0.0..1.0).contains(&zeta) {
            bail!(
                "--zeta: the primary's damping ratio must be in [0, 1) (a lightly damped structure), got {}",
                num(zeta)
            );
        }
        let controller = self.controller();
        if controller == ControllerArg::None {
            return Ok(Normalised {
                omega_1: 1.0,
                mu: 1.0,
                g: 0.0,
                delta,
                beta: 0.0,
                alpha: 0.0,
                zeta,
            });
        }
        let g = finite("g", self.g.unwrap_or(DEFAULT_G))?;
        let mu = finite("mu", self.mu.unwrap_or(lppf::MU_OPT))?;
        if mu <= 0.0 {
            bail!("--mu: must be positive, got {}", num(mu));
        }
        let mu = controller_parameter("mu", mu)?;
        if !(g > 0.0 && g < mu * mu) {
            bail!(
                "--g: must be in (0, mu^2) = (0, {}) for a stable loop (eq. 20), got {}",
                num(mu * mu),
                num(g)
            );
        }
        let alpha = match self.alpha {
            Some(a) => finite("alpha", a)?,
            None if g < 1.0 => lppf::alpha_opt(g),
            None => bail!("--alpha: eq. (14) needs 0 < g < 1; give --alpha"),
        };
        if alpha <= 0.0 {
            bail!("--alpha: must be positive, got {}", num(alpha));
        }
        let alpha = controller_parameter("alpha", alpha)?;
        let beta = if controller == ControllerArg::Nppf {
            self.beta_value(g)?
        } else {
            0.0
        };
        Ok(Normalised {
            omega_1: 1.0,
            mu,
            g,
            delta,
            beta,
            alpha,
            zeta,
        })
    }

    /// β of the NPPF: `--beta`, else `--beta-ratio` times the `--beta-rule` value.
    fn beta_value(&self, g: f64) -> Result<f64> {
        if let Some(b) = self.beta {
            let b = finite("beta", b)?;
            if b.abs() > MAX_CONTROLLER_PARAMETER {
                bail!(
                    "--beta: must be in [-{0}, {0}], got {1}",
                    num(MAX_CONTROLLER_PARAMETER),
                    num(b)
                );
            }
            if b < 0.0 {
                crate::warn!(
                    "warning: --beta {}: a negative beta makes a softening controller (the \
                     paper's NPPF hardens, beta > 0)",
                    num(b)
                );
            }
            return Ok(b);
        }
        let ratio = finite("beta-ratio", self.beta_ratio.unwrap_or(1.0))?;
        if ratio < 0.0 {
            bail!("--beta-ratio: must be non-negative, got {}", num(ratio));
        }
        let rule = match self.beta_rule.unwrap_or(BetaRule::Series) {
            BetaRule::Series => nppf::beta_opt_series(g),
            BetaRule::Exact => {
                nppf::beta_opt_exact(g).map_err(|e| anyhow::anyhow!("--beta-rule exact: {e}"))?
            }
        };
        Ok(ratio * rule)
    }

    pub fn control(&self) -> Control {
        match self.controller() {
            ControllerArg::Lppf => Control::Lppf,
            ControllerArg::Nppf => Control::Nppf,
            ControllerArg::None => Control::None,
        }
    }
}

/// Deserialises a range field of a request (`omega`, `grid`, ...) from either the CLI's
/// text `"MIN:MAX"` or a pair `[MIN, MAX]` (a Python tuple), into the text the field's
/// parser ([`parse_range`], [`parse_interval`]) reads: the pair's numbers are written in
/// Rust's shortest round-trip form, so they parse back to the same `f64`s.
pub fn range_text<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum Range {
        Text(String),
        Pair(f64, f64),
    }
    Ok(
        match <Option<Range> as serde::Deserialize>::deserialize(d)? {
            None => None,
            Some(Range::Text(t)) => Some(t),
            Some(Range::Pair(a, b)) => Some(format!("{a:?}:{b:?}")),
        },
    )
}

/// Parses a frequency range `START:END` (either order): both ends finite, from
/// [`MIN_FREQUENCY`] to [`MAX_FREQUENCY`], and distinct. Errors name `flag` and state the
/// allowed range.
pub fn parse_range(flag: &str, text: &str) -> Result<[f64; 2]> {
    let (a, b) = text
        .split_once(':')
        .with_context(|| format!("{flag}: expected START:END, got {:?}", short_text(text)))?;
    let parse = |s: &str| {
        s.trim().parse::<f64>().with_context(|| {
            format!(
                "{flag}: {:?} is not a number (expected START:END)",
                short_text(s)
            )
        })
    };
    let (lo, hi) = (parse(a)?, parse(b)?);
    for v in [lo, hi] {
        if !(v.is_finite() && (MIN_FREQUENCY..=MAX_FREQUENCY).contains(&v)) {
            bail!(
                "{flag}: both ends must be from {} to {}, got {}",
                num(MIN_FREQUENCY),
                num(MAX_FREQUENCY),
                if v.is_finite() { num(v) } else { v.to_string() }
            );
        }
    }
    if lo == hi {
        bail!("{flag}: the range {}:{} is empty", num(lo), num(hi));
    }
    Ok([lo, hi])
}

/// Parses a parameter range `MIN:MAX` for `flag`: two finite numbers, MIN < MAX, both in
/// `[lo, hi]` (`(lo, hi]` when `open_lo`); `what` says what bounds them. Errors state the
/// allowed interval.
pub fn parse_interval(
    flag: &str,
    text: &str,
    [lo, hi]: [f64; 2],
    open_lo: bool,
    what: &str,
) -> Result<[f64; 2]> {
    let (a, b) = text
        .split_once(':')
        .with_context(|| format!("{flag}: expected MIN:MAX, got {:?}", short_text(text)))?;
    let parse = |s: &str| {
        s.trim().parse::<f64>().with_context(|| {
            format!(
                "{flag}: {:?} is not a number (expected MIN:MAX)",
                short_text(s)
            )
        })
    };
    let (a, b) = (parse(a)?, parse(b)?);
    let inside = |v: f64| v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
    let interval = format!(
        "{}{}, {}]",
        if open_lo { "(" } else { "[" },
        num(lo),
        num(hi)
    );
    for v in [a, b] {
        if !inside(v) {
            bail!(
                "{flag}: both ends must be in {interval} ({what}), got {}",
                if v.is_finite() { num(v) } else { v.to_string() }
            );
        }
    }
    if a >= b {
        bail!("{flag}: need MIN < MAX, got {}:{}", num(a), num(b));
    }
    Ok([a, b])
}

/// `text` cut to 40 characters for an error message.
fn short_text(text: &str) -> String {
    if text.chars().count() > 40 {
        format!("{}...", text.chars().take(40).collect::<String>())
    } else {
        text.to_string()
    }
}

/// Hill matrix sizes `2 N (2H + 1)` above which `nppf frf` warns that the stability
/// analysis is slow: its eigenvalues cost about `(size / HILL_SIZE_PER_SECOND)^3` seconds
/// a point (measured: 0.34 s a point at size 516, 2 DOFs and H = 64; 0.05 s at H = 32).
pub const SLOW_HILL_SIZE: usize = 300;

/// The Hill matrix size whose eigenvalues take about one second on the 2-core reference
/// machine.
const HILL_SIZE_PER_SECOND: f64 = 750.0;

/// The most a frequency response may be estimated to take (one branch of 100 points)
/// before it is refused: one hour.
pub const BUDGET_SECONDS: f64 = 3600.0;

/// A warning for `harmonics` on a system of `dofs` DOFs when Hill's stability analysis
/// would take long, with the estimate, or `None`; refused (naming `--harmonics`) when
/// the estimate for a branch of 100 points is above [`BUDGET_SECONDS`].
pub fn harmonics_warning(harmonics: usize, dofs: usize) -> Result<Option<String>> {
    let size = 2 * dofs * (2 * harmonics + 1);
    if size <= SLOW_HILL_SIZE {
        return Ok(None);
    }
    let per_point = (size as f64 / HILL_SIZE_PER_SECOND).powi(3);
    let cost = format!(
        "--harmonics: H = {harmonics} with {dofs} DOFs: Hill's stability matrix is {size} x {size}, \
         about {} s a point, {} s for a branch of 100 points",
        num(per_point),
        num((100.0 * per_point).round())
    );
    if 100.0 * per_point > BUDGET_SECONDS {
        bail!(
            "{cost}, more than the {} s a run may take; use --solver condensed (the default \
             above 8 DOFs: only the nonlinear DOFs' harmonics are unknowns) or a smaller \
             --harmonics",
            num(BUDGET_SECONDS)
        );
    }
    Ok(Some(format!(
        "warning: {cost}; a smaller --harmonics is faster"
    )))
}

/// The system to solve: the PPF system or a general system file, with DOF names, the
/// file's analysis settings and a JSON description of the parameters.
pub struct SystemChoice {
    pub system: MechanicalSystem,
    pub dof_names: Vec<String>,
    pub analysis: system_file::Analysis,
    pub description: Value,
}

impl SystemChoice {
    /// The system file if `system` is given, else the PPF system. A PPF flag given with
    /// `--system`, or one the chosen controller does not use (the β flags for `lppf`; g,
    /// μ, α and β for `none`), is refused ([`crate::check::refuse_ignored`]).
    pub fn from_args(ppf: &PpfArgs, system: Option<&PathBuf>) -> Result<Self> {
        let source = system.map(|p| system_file::SystemSource::File(p.clone()));
        Self::from_source(ppf, source.as_ref())
    }

    /// As [`Self::from_args`], the general system from any [`system_file::SystemSource`].
    pub fn from_source(ppf: &PpfArgs, system: Option<&system_file::SystemSource>) -> Result<Self> {
        if let Some(source) = system {
            let why = match source {
                system_file::SystemSource::File(_) => {
                    "with --system (the file defines the whole system)"
                }
                system_file::SystemSource::Memory { .. } => {
                    "with a System (it defines the whole system)"
                }
            };
            crate::check::refuse_ignored(&ppf.given(), why)?;
            let loaded = source.load()?;
            return Ok(Self {
                dof_names: (0..loaded.system.dofs()).map(|i| format!("q{i}")).collect(),
                description: source.description(),
                system: loaded.system,
                analysis: loaded.analysis,
            });
        }
        crate::check::refuse_ignored(
            &ppf.unused(),
            &format!("with --controller {}", ppf.controller().name()),
        )?;
        let p = ppf.normalised()?;
        let control = ppf.control();
        let description = match control {
            Control::None => json!({
                "controller": "none",
                "g": null, "mu": null, "alpha": null, "beta": null,
                "delta": p.delta, "zeta": p.zeta,
            }),
            _ => json!({
                "controller": ppf.controller().name(),
                "g": p.g, "mu": p.mu, "alpha": p.alpha, "delta": p.delta,
                "beta": p.beta, "zeta": p.zeta,
            }),
        };
        Ok(Self {
            system: normalised_system(&p, control)?,
            dof_names: if control == Control::None {
                vec!["y1".into()]
            } else {
                vec!["y1".into(), "y2".into()]
            },
            analysis: system_file::Analysis::default(),
            description,
        })
    }

    /// The output DOF: the flag, else the file's `analysis.output_dof`, else 0; checked.
    pub fn output_dof(&self, flag: Option<usize>) -> Result<usize> {
        let d = flag.or(self.analysis.output_dof).unwrap_or(0);
        if d >= self.system.dofs() {
            bail!(
                "--output-dof: {d} is out of range (the system has {} DOFs, counted from 0)",
                self.system.dofs()
            );
        }
        Ok(d)
    }
}

#[cfg(all(test, feature = "clap"))]
mod tests {
    use super::*;

    fn args(flags: &[&str]) -> PpfArgs {
        crate::clap_parse::request(flags).unwrap_or_else(|e| panic!("{flags:?}: {e}"))
    }

    fn error(flags: &[&str]) -> String {
        format!("{:#}", args(flags).normalised().unwrap_err())
    }

    #[test]
    fn defaults_are_the_figure_4b_nppf() {
        let a = args(&[]);
        assert!(a.given().is_empty() && a.unused().is_empty());
        let p = a.normalised().unwrap();
        let g: f64 = 0.05;
        // Eq. (11), (14), (37).
        let alpha = (3.0 * g / (4.0 * (2.0 - g))).sqrt();
        assert_eq!((p.g, p.mu, p.delta, p.zeta), (g, 1.0, 0.003, 0.01));
        assert!((p.alpha - alpha).abs() < 1e-15);
        assert!((p.beta - (2.0 * g - 9.0 / 16.0 * g * g)).abs() < 1e-15);
        assert_eq!(a.control(), Control::Nppf);
    }

    #[test]
    fn beta_ratio_scales_the_rule() {
        let g: f64 = 0.05;
        let series = 2.0 * g - 9.0 / 16.0 * g * g;
        // The root of eq. (36) in closed form (nppf::beta_opt_series docs).
        let exact = g * (32.0 - g) * (16.0 + g) / (4.0 * (g * g + 2.0 * g + 64.0));
        for (flags, want) in [
            (&["--beta-ratio", "4"][..], 4.0 * series),
            (&["--beta-ratio", "0.25"], 0.25 * series),
            (&["--beta-ratio", "0"], 0.0),
            (&["--beta-ratio", "4", "--beta-rule", "exact"], 4.0 * exact),
            (&["--beta-rule", "exact"], exact),
            (&["--beta", "0.3"], 0.3),
        ] {
            let beta = args(flags).normalised().unwrap().beta;
            assert!((beta - want).abs() <= 1e-14, "{flags:?}: {beta} vs {want}");
        }
        for bad in ["-1", "nan", "inf"] {
            assert!(error(&["--beta-ratio", bad]).starts_with("--beta-ratio: must be"));
        }
        // --beta fixes beta: a ratio or a rule beside it is a usage error.
        for other in [["--beta-ratio", "2"], ["--beta-rule", "exact"]] {
            let flags = ["--beta", "0.3", other[0], other[1]];
            assert!(
                crate::clap_parse::request::<PpfArgs>(&flags).is_err(),
                "{flags:?}"
            );
        }
    }

    #[test]
    fn no_controller_neither_computes_nor_checks_g_mu_alpha() {
        // g = 5 is outside eq. (20) and eq. (14); neither applies without a controller.
        let a = args(&["--controller", "none", "--g", "5", "--mu", "-1"]);
        let p = a.normalised().unwrap();
        assert_eq!((p.g, p.alpha, p.beta), (0.0, 0.0, 0.0));
        assert_eq!(a.unused(), ["--g", "--mu"]);
        let a = args(&["--controller", "none", "--delta", "0.01", "--zeta", "0.02"]);
        assert!(a.unused().is_empty());
        assert_eq!(a.normalised().unwrap().delta, 0.01);
        // delta and zeta still count.
        assert!(error(&["--controller", "none", "--delta", "-1"]).starts_with("--delta"));
    }

    #[test]
    fn lppf_does_not_use_the_beta_flags() {
        let a = args(&["--controller", "lppf"]);
        assert!(a.unused().is_empty());
        assert_eq!(a.normalised().unwrap().beta, 0.0);
        let a = args(&[
            "--controller",
            "lppf",
            "--beta-rule",
            "exact",
            "--beta-ratio",
            "2",
        ]);
        assert_eq!(a.unused(), ["--beta-rule", "--beta-ratio"]);
        assert_eq!(a.normalised().unwrap().beta, 0.0);
        assert_eq!(
            args(&["--controller", "lppf", "--beta", "1"]).unused(),
            ["--beta"]
        );
        assert_eq!(
            args(&["--g", "0.1", "--zeta", "0", "--controller", "nppf"]).given(),
            ["--controller", "--g", "--zeta"]
        );
    }

    #[test]
    fn errors_name_the_flag_and_keep_numbers_short() {
        let e = error(&["--g", "1e300"]);
        assert!(
            e.starts_with("--g: must be in (0, mu^2)") && e.len() < 100,
            "{e}"
        );
        assert!(error(&["--mu", "0"]).starts_with("--mu: must be positive"));
        assert!(error(&["--alpha", "-1e200"]).len() < 60);
        assert!(error(&["--g", "1.5", "--mu", "2"]).starts_with("--alpha: eq. (14)"));
        // Eq. (36) has real fixed points only for g < 2 (here mu = 2 allows g up to 4).
        let e = error(&[
            "--beta-rule",
            "exact",
            "--g",
            "2.5",
            "--mu",
            "2",
            "--alpha",
            "0.1",
        ]);
        assert!(
            e.starts_with("--beta-rule exact: g: must be in (0, 2)"),
            "{e}"
        );
    }

    #[test]
    fn ranges_and_bounds_state_the_allowed_values() {
        assert_eq!(parse_range("--omega", "0.6:1.5").unwrap(), [0.6, 1.5]);
        assert_eq!(parse_range("--omega", " 2 : 1 ").unwrap(), [2.0, 1.0]);
        for (text, needle) in [
            ("1", "--omega: expected START:END"),
            ("a:1", "--omega: \"a\" is not a number"),
            ("1:2:3", "--omega: \"2:3\" is not a number"),
            (
                "0:1",
                "--omega: both ends must be from 1.00000e-9 to 1.00000e9, got 0",
            ),
            (
                "1:1e308",
                "--omega: both ends must be from 1.00000e-9 to 1.00000e9, got 1.00000e308",
            ),
            ("1e-308:1", "got 1.00000e-308"),
            ("nan:1", "got NaN"),
            ("1:inf", "got inf"),
            ("1:1e400", "got inf"),
            ("-1:1", "got -1"),
            ("1.5:1.5", "--omega: the range 1.5:1.5 is empty"),
        ] {
            let e = format!("{:#}", parse_range("--omega", text).unwrap_err());
            assert!(
                e.starts_with("--omega: ") && e.contains(needle),
                "{text}: {e}"
            );
        }
        let long = "x".repeat(10_000);
        assert!(format!("{:#}", parse_range("--omega", &long).unwrap_err()).len() < 100);
        assert!(error(&["--delta", "1e308"]).starts_with("--delta: must be in [0, 1]"));
        assert!(error(&["--mu", "1e308"]).starts_with("--mu: must be in (0, 100]"));
        assert!(error(&["--alpha", "1e3"]).starts_with("--alpha: must be in (0, 100]"));
        assert!(error(&["--beta", "-1e3"]).starts_with("--beta: must be in [-100, 100]"));
        // A softening controller is allowed, with a warning.
        assert_eq!(args(&["--beta", "-1"]).normalised().unwrap().beta, -1.0);
    }

    #[test]
    fn large_harmonics_warn_with_an_estimate() {
        assert!(harmonics_warning(5, 2).unwrap().is_none());
        assert!(harmonics_warning(32, 2).unwrap().is_none());
        let w = harmonics_warning(64, 2).unwrap().unwrap();
        // 2 N (2H + 1) = 516; (516 / 750)^3 = 0.3257 s.
        assert!(
            w.contains("516 x 516") && w.contains("about 0.325") && w.contains("33 s"),
            "{w}"
        );
        assert!(harmonics_warning(10, 8)
            .unwrap()
            .unwrap()
            .contains("336 x 336"));
        // 300 DOFs at H = 5: 6600 x 6600, (6600 / 750)^3 = 681 s a point: refused.
        let e = harmonics_warning(5, 300).unwrap_err().to_string();
        assert!(e.starts_with("--harmonics: H = 5 with 300 DOFs: Hill's stability matrix is 6600 x 6600, about 681.472 s a point"), "{e}");
        assert!(
            e.contains("more than the 3600 s a run may take; use --solver condensed"),
            "{e}"
        );
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        fn number_text() -> impl Strategy<Value = String> {
            prop_oneof![
                (-1e3..1e3f64).prop_map(|v| v.to_string()),
                (-400i32..400).prop_map(|e| format!("1e{e}")),
                (-400i32..400).prop_map(|e| format!("-1e{e}")),
                prop_oneof![
                    Just("nan"),
                    Just("inf"),
                    Just("-inf"),
                    Just(""),
                    Just("0"),
                    Just("-0"),
                    Just("x")
                ]
                .prop_map(String::from),
            ]
        }

        fn value() -> impl Strategy<Value = f64> {
            prop_oneof![
                4 => -2.0..2.0f64,
                1 => (-320i32..309).prop_map(|e| 10f64.powi(e)),
                1 => (-320i32..309).prop_map(|e| -(10f64.powi(e))),
                1 => prop_oneof![Just(0.0), Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
            ]
        }

        proptest! {
            #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

            #[test]
            fn parse_range_accepts_valid_ranges_or_names_the_flag(
                a in number_text(), b in number_text(), sep in prop_oneof![Just(":"), Just(","), Just("::")]
            ) {
                let text = format!("{a}{sep}{b}");
                match parse_range("--omega", &text) {
                    Ok([lo, hi]) => {
                        for v in [lo, hi] {
                            prop_assert!((MIN_FREQUENCY..=MAX_FREQUENCY).contains(&v));
                        }
                        prop_assert!(lo != hi);
                    }
                    Err(e) => {
                        let e = format!("{e:#}");
                        prop_assert!(e.starts_with("--omega: ") && e.len() < 120, "{e}");
                    }
                }
            }

            #[test]
            fn ppf_flags_give_finite_parameters_or_name_the_flag(
                g in proptest::option::of(value()),
                delta in proptest::option::of(value()),
                beta in proptest::option::of(value()),
                mu in proptest::option::of(value()),
                alpha in proptest::option::of(value()),
                zeta in proptest::option::of(value()),
                ratio in proptest::option::of(value()),
                controller in proptest::option::of(prop_oneof![
                    Just(ControllerArg::Nppf), Just(ControllerArg::Lppf), Just(ControllerArg::None)
                ]),
            ) {
                let a = PpfArgs {
                    controller, g, delta, beta_ratio: if beta.is_some() { None } else { ratio },
                    beta, mu, alpha, zeta, beta_rule: None,
                };
                match a.normalised() {
                    Ok(p) => {
                        for v in [p.g, p.mu, p.alpha, p.beta, p.delta, p.zeta] {
                            prop_assert!(v.is_finite());
                        }
                        prop_assert!((0.0..=MAX_DELTA).contains(&p.delta));
                        prop_assert!((0.0..1.0).contains(&p.zeta));
                        if a.controller() != ControllerArg::None {
                            prop_assert!(p.g > 0.0 && p.g < p.mu * p.mu);
                            prop_assert!(p.alpha > 0.0 && p.mu > 0.0);
                            // The PPF system is then built without an error.
                            prop_assert!(normalised_system(&p, a.control()).is_ok());
                        }
                    }
                    Err(e) => {
                        let e = format!("{e:#}");
                        prop_assert!(e.starts_with("--") && e.len() < 160, "{e}");
                    }
                }
            }
        }
    }
}

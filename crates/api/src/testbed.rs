//! `testbed`: the experiment of section 3 on the virtual test bed (`nppf-testbed`): the
//! beam's first mode under the sampled-data loop of Figure 7 at 10 kHz, with the controller
//! tuned by the code of section 2, or a `config` design file.
//!
//! - [`white_noise`]: band-limited noise, the H1 receptance estimate (Figures 8-9);
//! - [`sweep`]: a linear sine sweep, `x / F_d` and its envelope (Figures 10-13(b));
//! - [`sine`]: fixed-frequency excitation, the time series (Figure 13(c)).
//!
//! `model = beam` replaces the single mode by the first [`BEAM_MODES`] modes of
//! `builtin:testbed-beam` ([`beam_plant`]).
//!
//! Each result holds the recorded signals ([`Signals`]) and the derived curve, writes the
//! CLI's CSVs and gives the summary the CLI's `--json` prints. Frequencies are in Hz,
//! displacements in m, forces in N, receptances in m/N.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Context, Result};
use nppf_ppf::model::Setup;
use nppf_testbed::sine::{SineOptions, SineResult as SineRecord};
use nppf_testbed::sweep::{SweepOptions, SweepResult as SweepRecord};
use nppf_testbed::white_noise::{WhiteNoiseOptions, WhiteNoiseResult as WhiteNoiseRecord};
use nppf_testbed::{
    BedConfig, ControllerKind, ModalPlant, Peak, PlantMode, PlantModel, Signals, TestBed, Tuning,
    MAX_SAMPLES,
};
use serde_json::{json, Value};

use crate::check::refuse_ignored;
use crate::progress::{Progress, Stage};
use crate::text::num;

/// The compensator and which β_opt the NPPF's κ comes from: the PPF parameters' enums
/// (one definition for every command).
pub use crate::params::{BetaRule, ControllerArg as Controller};

/// The structure under the actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Model {
    /// The beam's first mode, Table 1 (section 3).
    SingleMode,
    /// `builtin:testbed-beam`: its first 5 modes (8.58, 61.9, 183.7, 372.7, 629.8 Hz)
    /// with the static correction of the rest; the controller tuned on Table 1, which
    /// its mode 1 reproduces.
    Beam,
}

/// How many modes of `builtin:testbed-beam` the `model = beam` bed keeps (the rest enter
/// as a residual flexibility). Five modes reach about 1 kHz, ten times the noise and
/// sweep bands and well above the controller's 8.6 Hz filter.
pub const BEAM_MODES: usize = 5;

/// The first [`BEAM_MODES`] modes of `builtin:testbed-beam` as the bed's modal plant:
/// frequency, damping ratio, the mass-normalised shape at the actuator and at the sensor,
/// and the residual flexibility `c^T K^-1 b - sum_kept (c^T phi_r)(b^T phi_r) / omega_r^2`.
pub fn beam_plant() -> Result<ModalPlant> {
    let st = nppf_structure::testbed::testbed_beam().context("--model beam")?;
    let kept = BEAM_MODES.min(st.modes.len());
    let modes: Vec<PlantMode> = (0..kept)
        .map(|r| PlantMode {
            omega: st.modes.omega[r],
            zeta: st.modes.damping_ratio(r, &st.damping),
            input: st.at_actuator(r).participation,
            output: st.at_sensor(r).participation,
        })
        .collect();
    let flexibility = st
        .static_flexibility()
        .ok_or_else(|| anyhow!("--model beam: the beam's stiffness is singular"))?;
    let kept_flexibility: f64 = modes
        .iter()
        .map(|m| m.input * m.output / (m.omega * m.omega))
        .sum();
    Ok(ModalPlant {
        modes,
        residual_flexibility: flexibility - kept_flexibility,
    })
}

/// The bed and its controller, shared by the three tests (flattened into each request).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct BedRequest {
    /// The plant: Table 1's single mode, or the multi-mode test bed beam.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "single-mode"))]
    pub model: Model,
    /// Compensator closing the loop [default: nppf].
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub controller: Option<Controller>,
    /// A controller exported by `nppf export` (its controller.json) instead of one tuned
    /// here: the loop closed with exactly that compensator, at its sample rate.
    #[cfg_attr(feature = "clap", arg(long, value_name = "controller.json"))]
    pub controller_file: Option<PathBuf>,
    /// TOML design file (plant, g1) instead of Table 1 (see `nppf tune`).
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub config: Option<PathBuf>,
    /// Feedback gain g1 (default: the design's, Table 1: 39000); the tuning is redone.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub g1: Option<f64>,
    /// alpha = R * alpha_opt (eq. 14; Figure 8: 0.01 to 100) [default: 1]; LPPF and
    /// NPPF only.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "R", allow_negative_numbers = true)
    )]
    pub alpha_ratio: Option<f64>,
    /// kappa = R * kappa_opt (eq. 4, 37; Figure 11: 0.25 to 4) [default: 1]; NPPF only.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "R", allow_negative_numbers = true)
    )]
    pub kappa_ratio: Option<f64>,
    /// Which beta_opt kappa_opt comes from [default: series]; NPPF only.
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub beta_rule: Option<BetaRule>,
    /// RMS of Gaussian sensor noise (m).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "M",
            default_value_t = 0.0,
            allow_negative_numbers = true
        )
    )]
    pub sensor_noise: f64,
    /// Loop rate (Hz).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "HZ",
            default_value_t = 10_000.0,
            allow_negative_numbers = true
        )
    )]
    pub sample_rate: f64,
}

impl Default for BedRequest {
    fn default() -> Self {
        Self {
            model: Model::SingleMode,
            controller: None,
            controller_file: None,
            config: None,
            g1: None,
            alpha_ratio: None,
            kappa_ratio: None,
            beta_rule: None,
            sensor_noise: 0.0,
            sample_rate: 10_000.0,
        }
    }
}

/// What `testbed white-noise` runs.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct WhiteNoiseRequest {
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub bed: BedRequest,
    /// Length of the record (s).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "S",
            default_value_t = 200.0,
            allow_negative_numbers = true
        )
    )]
    pub duration: f64,
    /// RMS of the disturbance (N).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "N",
            default_value_t = 5e-3,
            allow_negative_numbers = true
        )
    )]
    pub force_rms: f64,
    /// Noise band LO:HI (Hz); peaks are then reported within it (default: noise in
    /// 2-20 Hz, peaks in 4-15 Hz).
    #[cfg_attr(feature = "clap", arg(long, value_name = "LO:HI"))]
    #[serde(deserialize_with = "crate::params::range_text")]
    pub band: Option<String>,
    /// Length of a Welch segment (s); default 20, at most half the duration.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "S", allow_negative_numbers = true)
    )]
    pub segment: Option<f64>,
    /// Seed of the noise.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, default_value_t = 1)
    )]
    pub seed: u64,
    /// Keep the cubic branches (spring and NPPF cubic) on.
    #[cfg_attr(feature = "clap", arg(long))]
    pub nonlinear: bool,
}

impl Default for WhiteNoiseRequest {
    fn default() -> Self {
        Self {
            bed: BedRequest::default(),
            duration: 200.0,
            force_rms: 5e-3,
            band: None,
            segment: None,
            seed: 1,
            nonlinear: false,
        }
    }
}

/// What `testbed sweep` runs.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct SweepRequest {
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub bed: BedRequest,
    /// Force amplitude F_d (N); Table 1: 0.004 to 0.027.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "F", allow_negative_numbers = true, required = true)
    )]
    pub force: Option<f64>,
    /// Lower end of the sweep (Hz).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "HZ",
            default_value_t = 4.0,
            allow_negative_numbers = true
        )
    )]
    pub from: f64,
    /// Upper end of the sweep (Hz).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "HZ",
            default_value_t = 15.0,
            allow_negative_numbers = true
        )
    )]
    pub to: f64,
    /// Sweep rate (Hz/s).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "HZ/S",
            default_value_t = 0.02,
            allow_negative_numbers = true
        )
    )]
    pub rate: f64,
    /// Sweep downwards, from --to to --from.
    #[cfg_attr(feature = "clap", arg(long))]
    pub down: bool,
}

impl Default for SweepRequest {
    fn default() -> Self {
        Self {
            bed: BedRequest::default(),
            force: None,
            from: 4.0,
            to: 15.0,
            rate: 0.02,
            down: false,
        }
    }
}

/// What `testbed sine` runs.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct SineRequest {
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub bed: BedRequest,
    /// Force amplitude F_d (N).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "F", allow_negative_numbers = true, required = true)
    )]
    pub force: Option<f64>,
    /// Excitation frequency (Hz).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "HZ",
            allow_negative_numbers = true,
            required = true
        )
    )]
    pub frequency: Option<f64>,
    /// Length of the run (s).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "S",
            default_value_t = 100.0,
            allow_negative_numbers = true
        )
    )]
    pub duration: f64,
    /// The first S seconds are left out of the summary (the transient).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "S",
            default_value_t = 40.0,
            allow_negative_numbers = true
        )
    )]
    pub settle: f64,
}

impl Default for SineRequest {
    fn default() -> Self {
        Self {
            bed: BedRequest::default(),
            force: None,
            frequency: None,
            duration: 100.0,
            settle: 40.0,
        }
    }
}

/// One of the tests, by name (`test = "white-noise" | "sweep" | "sine"` beside the test's
/// keys).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(tag = "test", rename_all = "kebab-case")]
pub enum TestbedRequest {
    WhiteNoise(WhiteNoiseRequest),
    Sweep(SweepRequest),
    Sine(SineRequest),
}

/// The result of [`white_noise`]: the bed, the record (signals, H1 estimate, peaks) and
/// the closed form's peaks.
#[derive(Debug, Clone)]
pub struct WhiteNoiseResult {
    pub bed: TestBed,
    pub record: WhiteNoiseRecord,
    pub options: WhiteNoiseOptions,
    /// The closed form's peaks on a fine grid over the peak band.
    pub closed_form_peaks: Vec<Peak>,
    pub warnings: Vec<String>,
}

/// The result of [`sweep`]: the bed, the record (signals, envelope, jump, peaks).
#[derive(Debug, Clone)]
pub struct SweepResult {
    pub bed: TestBed,
    pub record: SweepRecord,
    pub options: SweepOptions,
    pub warnings: Vec<String>,
}

/// The result of [`sine`]: the bed, the record (signals, frequencies, amplitudes).
#[derive(Debug, Clone)]
pub struct SineResult {
    pub bed: TestBed,
    pub record: SineRecord,
    pub options: SineOptions,
    pub warnings: Vec<String>,
}

/// The result of [`testbed`].
#[derive(Debug, Clone)]
pub enum TestbedResult {
    WhiteNoise(WhiteNoiseResult),
    Sweep(SweepResult),
    Sine(SineResult),
}

/// Runs the test the request names ([`white_noise`], [`sweep`], [`sine`]).
pub fn testbed(request: &TestbedRequest, progress: &dyn Progress) -> crate::Result<TestbedResult> {
    Ok(match request {
        TestbedRequest::WhiteNoise(r) => TestbedResult::WhiteNoise(white_noise(r, progress)?),
        TestbedRequest::Sweep(r) => TestbedResult::Sweep(sweep(r, progress)?),
        TestbedRequest::Sine(r) => TestbedResult::Sine(sine(r, progress)?),
    })
}

/// `value`, if finite and `ok`; else an error naming `flag` and the `requirement`.
fn check(flag: &str, value: f64, requirement: &str, ok: impl Fn(f64) -> bool) -> Result<f64> {
    if !value.is_finite() {
        bail!("{flag}: must be a finite number, got {value}");
    }
    if !ok(value) {
        bail!("{flag}: must be {requirement}, got {}", num(value));
    }
    Ok(value)
}

/// A value the command line requires (`--force`), or an error naming it.
fn required(flag: &str, value: Option<f64>) -> Result<f64> {
    value.with_context(|| format!("{flag}: required"))
}

/// Refuses a force (`--force`, `--force-rms`) outside the bed's meaningful range
/// ([`TestBed::force_range`]), stating it.
fn check_force(flag: &str, value: f64, bed: &TestBed) -> Result<f64> {
    let [lo, hi] = bed.force_range();
    check(
        flag,
        value,
        &format!(
            "from {} N (below, the motion is under any sensor and the spectra under double \
             precision) to {} N (the linear response at the peak receptance reaches the \
             bed's travel, {} m)",
            num(lo),
            num(hi),
            num(bed.config().max_displacement)
        ),
        |v| (lo..=hi).contains(&v),
    )
}

/// Refuses a non-finite number about to be written to a CSV or JSON output.
fn finite(what: &str, values: impl IntoIterator<Item = f64>) -> Result<()> {
    if values.into_iter().any(|v| !v.is_finite()) {
        bail!("{what}: the result holds a non-finite number (nothing written)");
    }
    Ok(())
}

fn positive(flag: &str, value: f64) -> Result<f64> {
    check(flag, value, "positive", |v| v > 0.0)
}

/// Refuses a run longer than the bed records, naming `flag`.
fn check_samples(flag: &str, seconds: f64, fs: f64) -> Result<()> {
    let samples = seconds * fs;
    if samples > MAX_SAMPLES as f64 {
        bail!(
            "{flag}: the run would last {} s ({} samples at {} Hz), more than the bed \
             records ({MAX_SAMPLES} samples)",
            num(seconds),
            num(samples),
            num(fs)
        );
    }
    Ok(())
}

impl BedRequest {
    /// The bed: Table 1 or the design file, the controller tuned as the flags say. The
    /// controller flags the chosen controller does not use are refused.
    pub fn build(&self) -> Result<TestBed> {
        let given = |flag: &'static str, set: bool| set.then_some(flag);
        let exported = match &self.controller_file {
            Some(path) => {
                let tuning = [
                    given("--controller", self.controller.is_some()),
                    given("--g1", self.g1.is_some()),
                    given("--alpha-ratio", self.alpha_ratio.is_some()),
                    given("--kappa-ratio", self.kappa_ratio.is_some()),
                    given("--beta-rule", self.beta_rule.is_some()),
                ];
                let tuning: Vec<&str> = tuning.into_iter().flatten().collect();
                refuse_ignored(
                    &tuning,
                    "with --controller-file (the file holds the controller)",
                )?;
                let file = crate::export::read_controller_file(path)?;
                if self.sample_rate != BedRequest::default().sample_rate
                    && self.sample_rate != file.sample_rate
                {
                    bail!(
                        "--sample-rate: the controller file was exported for {} Hz, got {}",
                        num(file.sample_rate),
                        num(self.sample_rate)
                    );
                }
                Some(file)
            }
            None => None,
        };
        let controller = (exported.as_ref().map(|f| f.controller))
            .unwrap_or(self.controller.unwrap_or(Controller::Nppf));
        let unused: Vec<&str> = match controller {
            Controller::Nppf => vec![],
            Controller::Lppf => [
                given("--kappa-ratio", self.kappa_ratio.is_some()),
                given("--beta-rule", self.beta_rule.is_some()),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Controller::None => [
                given("--g1", self.g1.is_some()),
                given("--alpha-ratio", self.alpha_ratio.is_some()),
                given("--kappa-ratio", self.kappa_ratio.is_some()),
                given("--beta-rule", self.beta_rule.is_some()),
            ]
            .into_iter()
            .flatten()
            .collect(),
        };
        let name = match controller {
            Controller::Lppf => "lppf",
            Controller::Nppf => "nppf",
            Controller::None => "none",
        };
        refuse_ignored(&unused, &format!("with --controller {name}"))?;
        let g1 = self.g1.map(|g| positive("--g1", g)).transpose()?;
        let alpha_ratio = positive("--alpha-ratio", self.alpha_ratio.unwrap_or(1.0))?;
        let kappa_ratio = check(
            "--kappa-ratio",
            self.kappa_ratio.unwrap_or(1.0),
            "non-negative",
            |v| v >= 0.0,
        )?;
        let noise = check("--sensor-noise", self.sensor_noise, "non-negative", |v| {
            v >= 0.0
        })?;
        let fs = check("--sample-rate", self.sample_rate, "at least 100 Hz", |v| {
            v >= 100.0
        })?;
        if self.model == Model::Beam && self.config.is_some() {
            bail!(
                "--config: not with --model beam (the beam is fitted to Table 1, whose design \
                 tunes its controller)"
            );
        }
        let setup = match &self.config {
            Some(path) => nppf_ppf::config::load(path).map_err(|e| anyhow!("--config: {e}"))?,
            None => Setup::table1(),
        };
        let tuning = Tuning {
            kind: match controller {
                Controller::Lppf => ControllerKind::Lppf,
                Controller::Nppf => ControllerKind::Nppf,
                Controller::None => ControllerKind::None,
            },
            g1,
            alpha_ratio,
            kappa_ratio,
            beta: match self.beta_rule.unwrap_or(BetaRule::Series) {
                BetaRule::Series => nppf_testbed::BetaRule::Series,
                BetaRule::Exact => nppf_testbed::BetaRule::Exact,
            },
        };
        let mut config = BedConfig::from_setup(&setup, &tuning).map_err(|e| {
            let source = match (g1.is_some(), &self.config) {
                (true, _) => "--g1",
                (false, Some(_)) => "--config",
                (false, None) => "controller tuning",
            };
            anyhow!("{source}: {e}")
        })?;
        config.sample_rate = fs;
        if let Some(file) = exported {
            config.controller.params = file.params;
            config.sample_rate = file.sample_rate;
        }
        config.sensor.noise_rms = noise;
        if self.model == Model::Beam {
            config.plant = PlantModel::Modes(beam_plant()?);
        }
        TestBed::new(config).context("test bed")
    }
}

/// Runs `f` under a progress bar named `stage`, finished whatever the outcome.
fn with_progress<T, E>(
    progress: &dyn Progress,
    stage: &'static str,
    f: impl FnOnce(&mut dyn FnMut(f64)) -> Result<T, E>,
) -> Result<T, E> {
    let mut bar = Stage::bar(progress, stage);
    let result = f(&mut |x| bar.set_fraction(x));
    bar.finish();
    result
}

/// The controller and loop rate, for the JSON summary ([`TestBed::summary`]).
pub fn bed_json(bed: &TestBed) -> Value {
    // A struct of numbers and a name: its conversion cannot fail.
    let mut v = serde_json::to_value(bed.summary()).unwrap_or(Value::Null);
    let (model, hz): (&str, Vec<f64>) = match &bed.config().plant {
        PlantModel::SingleMode => ("single-mode", vec![bed.config().omega_1()]),
        PlantModel::Modes(mp) => ("beam", mp.modes.iter().map(|m| m.omega).collect()),
    };
    v["model"] = json!(model);
    v["mode_frequencies_hz"] = json!(hz
        .iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect::<Vec<_>>());
    v
}

/// `LO:HI` of `--band`: two positive numbers.
fn parse_band(text: &str) -> Result<[f64; 2]> {
    let (a, b) = text
        .split_once(':')
        .with_context(|| format!("--band: expected LO:HI, got {text:?}"))?;
    let parse = |s: &str| -> Result<f64> {
        let v: f64 = s
            .trim()
            .parse()
            .with_context(|| format!("--band: {s:?} is not a number"))?;
        positive("--band", v)
    };
    Ok([parse(a)?, parse(b)?])
}

/// Runs `testbed white-noise` (section 3.1, Figures 8-9): band-limited white noise on
/// the bed, the cubic branches off unless `nonlinear`, and the H1 estimate of `x / F_d`
/// (Welch segments) with its peaks, beside the closed form's.
pub fn white_noise(
    request: &WhiteNoiseRequest,
    progress: &dyn Progress,
) -> crate::Result<WhiteNoiseResult> {
    let (r, warnings) = crate::progress::run(progress, || white_noise_run(request, progress))?;
    Ok(WhiteNoiseResult { warnings, ..r })
}

fn white_noise_run(a: &WhiteNoiseRequest, progress: &dyn Progress) -> Result<WhiteNoiseResult> {
    let duration = positive("--duration", a.duration)?;
    let bed = a.bed.build()?;
    let force_rms = check_force("--force-rms", a.force_rms, &bed)?;
    let fs = bed.config().sample_rate;
    check_samples("--duration", duration, fs)?;
    let defaults = WhiteNoiseOptions::default();
    let (band_hz, peak_band_hz) = match &a.band {
        Some(text) => {
            let [lo, hi] = parse_band(text)?;
            if lo >= hi || hi >= 0.5 * fs {
                bail!(
                    "--band: need LO < HI < half the loop rate ({} Hz), got {text}",
                    num(0.5 * fs)
                );
            }
            ([lo, hi], [lo, hi])
        }
        None => (defaults.band_hz, defaults.peak_band_hz),
    };
    if band_hz[1] >= 0.5 * fs {
        bail!(
            "--sample-rate: must be above twice the noise band's upper corner ({} Hz)",
            num(band_hz[1])
        );
    }
    // The Welch resolution 1/segment must be finer than the peaks' separation.
    let shortest = 1.0 / defaults.peak_separation_hz;
    let segment = match a.segment {
        Some(s) => check(
            "--segment",
            s,
            &format!(
                "from {} s (a resolution 1/segment finer than the {} Hz the reported peaks \
                 lie apart) to --duration ({} s)",
                num(shortest),
                num(defaults.peak_separation_hz),
                num(duration)
            ),
            |v| v >= shortest && v <= duration,
        )?,
        None => defaults.segment_duration.min(0.5 * duration),
    };
    if segment < shortest {
        bail!(
            "--duration: must be at least {} s (two Welch segments of {} s, the shortest \
             that resolves peaks {} Hz apart), got {}",
            num(2.0 * shortest),
            num(shortest),
            num(defaults.peak_separation_hz),
            num(duration)
        );
    }
    let options = WhiteNoiseOptions {
        duration,
        force_rms,
        band_hz,
        seed: a.seed,
        linear: !a.nonlinear,
        segment_duration: segment,
        peak_band_hz,
        ..defaults
    };
    let r = with_progress(progress, "white noise", |p| bed.white_noise(&options, p))?;
    finite(
        "white noise",
        r.frf
            .h
            .iter()
            .flat_map(|h| [h.re, h.im])
            .chain(r.frf.coherence.iter().copied())
            .chain(r.signals.displacement.iter().copied())
            .chain(r.signals.control_force.iter().copied()),
    )?;
    // The closed form's peaks on a fine grid over the same band.
    let closed_form_peaks = bed.closed_form_peaks(peak_band_hz, 0.001);
    Ok(WhiteNoiseResult {
        bed,
        record: r,
        options,
        closed_form_peaks,
        warnings: Vec::new(),
    })
}

/// Runs `testbed sweep` (section 3.2, Figures 10-13): a linear sine sweep of amplitude
/// `force` from `from` to `to` Hz (down when `down`), `x / F_d`, its envelope, the jump
/// and the envelope's peaks.
pub fn sweep(request: &SweepRequest, progress: &dyn Progress) -> crate::Result<SweepResult> {
    let (r, warnings) = crate::progress::run(progress, || sweep_run(request, progress))?;
    Ok(SweepResult { warnings, ..r })
}

fn sweep_run(a: &SweepRequest, progress: &dyn Progress) -> Result<SweepResult> {
    let from = positive("--from", a.from)?;
    let to = check("--to", a.to, &format!("above --from ({from} Hz)"), |v| {
        v > from
    })?;
    let rate = positive("--rate", a.rate)?;
    let force = required("--force", a.force)?;
    let bed = a.bed.build()?;
    let force = check_force("--force", force, &bed)?;
    let fs = bed.config().sample_rate;
    if to >= 0.5 * fs {
        bail!(
            "--to: must be below half the loop rate ({} Hz), got {}",
            num(0.5 * fs),
            num(to)
        );
    }
    check_samples("--rate", (to - from) / rate, fs)?;
    let (from_hz, to_hz) = if a.down { (to, from) } else { (from, to) };
    let options = SweepOptions {
        force,
        from_hz,
        to_hz,
        rate_hz_per_s: rate,
        ..SweepOptions::default()
    };
    let r = with_progress(progress, "sweep", |p| bed.sweep(&options, p))?;
    finite(
        "sweep",
        r.envelope
            .iter()
            .chain(&r.signals.displacement)
            .chain(&r.signals.control_force)
            .copied(),
    )?;
    Ok(SweepResult {
        bed,
        record: r,
        options,
        warnings: Vec::new(),
    })
}

/// Runs `testbed sine` (Figure 13(c)): sine excitation of amplitude `force` at
/// `frequency` Hz for `duration` s; the summary (frequencies, amplitudes, max |x|) of
/// the record after `settle` s.
pub fn sine(request: &SineRequest, progress: &dyn Progress) -> crate::Result<SineResult> {
    let (r, warnings) = crate::progress::run(progress, || sine_run(request, progress))?;
    Ok(SineResult { warnings, ..r })
}

fn sine_run(a: &SineRequest, progress: &dyn Progress) -> Result<SineResult> {
    let duration = positive("--duration", a.duration)?;
    let settle = check(
        "--settle",
        a.settle,
        &format!("non-negative and below --duration ({} s)", num(duration)),
        |v| (0.0..duration).contains(&v),
    )?;
    let (force, frequency) = (
        required("--force", a.force)?,
        required("--frequency", a.frequency)?,
    );
    let bed = a.bed.build()?;
    let force = check_force("--force", force, &bed)?;
    let fs = bed.config().sample_rate;
    // At least 4 cycles in the analysed record; below half the loop rate (Nyquist).
    let lowest = 4.0 / (duration - settle);
    let frequency = check(
        "--frequency",
        frequency,
        &format!(
            "from {} Hz (4 cycles in the {} s analysed after --settle) to below {} Hz \
             (half --sample-rate)",
            num(lowest),
            num(duration - settle),
            num(0.5 * fs)
        ),
        |f| f >= lowest && f < 0.5 * fs,
    )?;
    check_samples("--duration", duration, fs)?;
    let options = SineOptions {
        force,
        frequency_hz: frequency,
        duration,
        settle,
        ..SineOptions::default()
    };
    let r = with_progress(progress, "sine", |p| bed.sine(&options, p))?;
    finite(
        "sine",
        r.signals
            .displacement
            .iter()
            .chain(&r.signals.control_force)
            .chain(&r.summary.amplitudes)
            .chain(&r.summary.frequencies_hz)
            .copied()
            .chain([r.summary.max_displacement, r.summary.max_normalised]),
    )?;
    Ok(SineResult {
        bed,
        record: r,
        options,
        warnings: Vec::new(),
    })
}

/// The recorded signals as named series: `time_s`, `disturbance_n`, `displacement_m`,
/// `control_force_n`.
pub fn signal_series(s: &Signals) -> Vec<(String, Vec<f64>)> {
    vec![
        ("time_s".into(), (0..s.len()).map(|n| s.time(n)).collect()),
        ("disturbance_n".into(), s.disturbance.clone()),
        ("displacement_m".into(), s.displacement.clone()),
        ("control_force_n".into(), s.control_force.clone()),
    ]
}

/// Writes the recorded signals, every `every`th sample, with `extra` columns per sample.
fn write_signals(
    w: &mut dyn Write,
    s: &Signals,
    every: usize,
    extra_header: &str,
    mut extra: impl FnMut(usize) -> String,
) -> std::io::Result<()> {
    writeln!(
        w,
        "time_s,{extra_header}disturbance_n,displacement_m,control_force_n"
    )?;
    for n in (0..s.len()).step_by(every.max(1)) {
        writeln!(
            w,
            "{:.5},{}{:.7e},{:.7e},{:.7e}",
            s.time(n),
            extra(n),
            s.disturbance[n],
            s.displacement[n],
            s.control_force[n]
        )?;
    }
    Ok(())
}

/// A summary object with the test's name and the bed.
fn summary_json(summary: &impl serde::Serialize, test: &str, bed: &TestBed) -> Value {
    // A struct of numbers, names and lists: its conversion cannot fail.
    let mut v = serde_json::to_value(summary).unwrap_or(Value::Null);
    v["test"] = json!(test);
    v["bed"] = bed_json(bed);
    v
}

impl WhiteNoiseResult {
    /// The object `nppf testbed white-noise --json` prints.
    pub fn to_json(&self) -> Value {
        let (r, o) = (&self.record, &self.options);
        let mut summary = summary_json(&r.summary, "white-noise", &self.bed);
        summary["closed_form_peaks"] =
            serde_json::to_value(&self.closed_form_peaks).unwrap_or(Value::Null);
        summary["duration"] = json!(o.duration);
        summary["force_rms"] = json!(o.force_rms);
        summary["band_hz"] = json!(o.band_hz);
        summary["segment_duration"] = json!(o.segment_duration);
        summary["segments"] = json!(r.frf.segments);
        summary["resolution_hz"] = json!(1.0 / o.segment_duration);
        summary["linear"] = json!(o.linear);
        summary
    }

    /// The signals ([`signal_series`]) and the estimate: `frequency_hz`,
    /// `magnitude_m_per_n`, `phase_deg`, `coherence`.
    pub fn series(&self) -> Vec<(String, Vec<f64>)> {
        let frf = &self.record.frf;
        let mut series = signal_series(&self.record.signals);
        series.extend([
            ("frequency_hz".into(), frf.frequencies.clone()),
            (
                "magnitude_m_per_n".into(),
                frf.h.iter().map(|h| h.norm()).collect(),
            ),
            (
                "phase_deg".into(),
                frf.h.iter().map(|h| h.arg().to_degrees()).collect(),
            ),
            ("coherence".into(), frf.coherence.clone()),
        ]);
        series
    }

    /// Writes the CSV of `--out`: the estimate beside the closed form, per frequency.
    pub fn write_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let frf = &self.record.frf;
        writeln!(
            w,
            "frequency_hz,magnitude_m_per_n,phase_deg,coherence,\
             closed_form_magnitude_m_per_n,closed_form_phase_deg"
        )?;
        for (k, &f) in frf.frequencies.iter().enumerate() {
            let (h, c) = (frf.h[k], self.bed.linear_receptance(f));
            writeln!(
                w,
                "{f:.6},{:.7e},{:.4},{:.6},{:.7e},{:.4}",
                h.norm(),
                h.arg().to_degrees(),
                frf.coherence[k],
                c.norm(),
                c.arg().to_degrees()
            )?;
        }
        Ok(())
    }

    /// Writes the CSV of `--signals`: every `every`th sample of the signals.
    pub fn write_signals(&self, w: &mut dyn Write, every: usize) -> std::io::Result<()> {
        write_signals(w, &self.record.signals, every, "", |_| String::new())
    }
}

impl SweepResult {
    /// The object `nppf testbed sweep --json` prints.
    pub fn to_json(&self) -> Value {
        let (r, o) = (&self.record, &self.options);
        let mut summary = summary_json(&r.summary, "sweep", &self.bed);
        let (lo, hi) = (o.from_hz.min(o.to_hz), o.from_hz.max(o.to_hz));
        summary["force"] = json!(o.force);
        summary["from_hz"] = json!(o.from_hz);
        summary["to_hz"] = json!(o.to_hz);
        summary["rate_hz_per_s"] = json!(o.rate_hz_per_s);
        summary["duration"] = json!((hi - lo) / o.rate_hz_per_s);
        summary["samples"] = json!(r.signals.len());
        summary
    }

    /// The signals ([`signal_series`]).
    pub fn series(&self) -> Vec<(String, Vec<f64>)> {
        signal_series(&self.record.signals)
    }

    /// Writes the CSV of `--out`: every `every`th sample of the signals with the sweep's
    /// frequency, `x / F_d` and its envelope.
    pub fn write_csv(&self, w: &mut dyn Write, every: usize) -> std::io::Result<()> {
        let r = &self.record;
        write_signals(
            w,
            &r.signals,
            every,
            "frequency_hz,normalised_m_per_n,envelope_m_per_n,",
            |k| {
                format!(
                    "{:.6},{:.7e},{:.7e},",
                    r.frequency_hz(k),
                    r.normalised_displacement(k),
                    r.envelope[k]
                )
            },
        )
    }
}

impl SineResult {
    /// The object `nppf testbed sine --json` prints.
    pub fn to_json(&self) -> Value {
        let o = &self.options;
        let mut summary = summary_json(&self.record.summary, "sine", &self.bed);
        summary["force"] = json!(o.force);
        summary["frequency_hz"] = json!(o.frequency_hz);
        summary["duration"] = json!(o.duration);
        summary["settle"] = json!(o.settle);
        summary
    }

    /// The signals ([`signal_series`]).
    pub fn series(&self) -> Vec<(String, Vec<f64>)> {
        signal_series(&self.record.signals)
    }

    /// Writes the CSV of `--out`: every `every`th sample of the signals.
    pub fn write_csv(&self, w: &mut dyn Write, every: usize) -> std::io::Result<()> {
        write_signals(w, &self.record.signals, every, "", |_| String::new())
    }
}

impl TestbedResult {
    /// The object the CLI's `--json` prints for the test.
    pub fn to_json(&self) -> Value {
        match self {
            Self::WhiteNoise(r) => r.to_json(),
            Self::Sweep(r) => r.to_json(),
            Self::Sine(r) => r.to_json(),
        }
    }

    /// The recorded signals (and white noise's estimate) as named series.
    pub fn series(&self) -> Vec<(String, Vec<f64>)> {
        match self {
            Self::WhiteNoise(r) => r.series(),
            Self::Sweep(r) => r.series(),
            Self::Sine(r) => r.series(),
        }
    }

    /// The warnings the test gave.
    pub fn warnings(&self) -> &[String] {
        match self {
            Self::WhiteNoise(r) => &r.warnings,
            Self::Sweep(r) => &r.warnings,
            Self::Sine(r) => &r.warnings,
        }
    }
}

#[cfg(all(test, feature = "clap"))]
mod clap_tests {
    use super::*;
    use crate::clap_parse::request;

    #[test]
    fn the_defaults_are_what_the_cli_parses_without_flags() {
        let w: WhiteNoiseRequest = request(&[]).unwrap();
        assert_eq!(
            format!("{w:?}"),
            format!("{:?}", WhiteNoiseRequest::default())
        );
        // --force (and the sine's --frequency) are required on the command line.
        let s: SweepRequest = request(&["--force", "0.01"]).unwrap();
        let want = SweepRequest {
            force: Some(0.01),
            ..SweepRequest::default()
        };
        assert_eq!(format!("{s:?}"), format!("{want:?}"));
        let s: SineRequest = request(&["--force", "0.01", "--frequency", "8"]).unwrap();
        let want = SineRequest {
            force: Some(0.01),
            frequency: Some(8.0),
            ..SineRequest::default()
        };
        assert_eq!(format!("{s:?}"), format!("{want:?}"));
        assert!(request::<SweepRequest>(&[]).is_err());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Silent;

    #[test]
    fn requests_name_their_test_and_refusals_their_key() {
        let r: TestbedRequest = serde_json::from_value(json!({
            "test": "sine", "force": 0.005, "frequency": 6, "controller": "none",
            "model": "single-mode"
        }))
        .unwrap();
        let TestbedRequest::Sine(s) = &r else {
            panic!("{r:?}")
        };
        assert_eq!(
            (s.force, s.frequency, s.bed.controller),
            (Some(0.005), Some(6.0), Some(Controller::None))
        );
        assert!(
            serde_json::from_value::<TestbedRequest>(json!({"test": "sine", "forse": 1})).is_err()
        );
        let e = sweep(&SweepRequest::default(), &Silent).unwrap_err();
        assert_eq!(e.key(), Some("force"));
        let e = sine(
            &SineRequest {
                force: Some(0.005),
                frequency: Some(6.0),
                settle: 200.0,
                ..SineRequest::default()
            },
            &Silent,
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("settle"));
    }

    #[test]
    fn a_sine_on_the_open_loop_bed_has_the_closed_form_receptance() {
        // No controller and a small force: the steady amplitude of the simulated loop is
        // F |H(f)|, H the bed's linear receptance in closed form.
        let request = SineRequest {
            bed: BedRequest {
                controller: Some(Controller::None),
                ..BedRequest::default()
            },
            force: Some(0.004),
            frequency: Some(6.0),
            duration: 30.0,
            settle: 20.0,
        };
        let r = sine(&request, &Silent).unwrap();
        let exact = r.bed.linear_receptance(6.0).norm();
        let got = r.record.summary.max_normalised;
        assert!((got - exact).abs() < 0.03 * exact, "{got} vs {exact}");
        let j = r.to_json();
        assert_eq!(j["test"], "sine");
        assert_eq!(j["frequency_hz"], json!(6.0));
        let series = r.series();
        assert_eq!(series[0].0, "time_s");
        assert_eq!(series[2].1, r.record.signals.displacement);
    }
}

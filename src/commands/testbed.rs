//! `nppf testbed`: the experiment of section 3 on the virtual test bed (`nppf-testbed`):
//! the beam's first mode under the sampled-data loop of Figure 7 at 10 kHz, with the
//! controller tuned by the code of section 2, or a `--config` design file.
//!
//! - `white-noise`: band-limited noise, the H1 receptance estimate (Figures 8-9);
//! - `sweep`: a linear sine sweep, `x / F_d` and its envelope (Figures 10-13(b));
//! - `sine`: fixed-frequency excitation, the time series (Figure 13(c)).
//!
//! `--model beam` replaces the single mode by the first [`BEAM_MODES`] modes of
//! `builtin:testbed-beam` ([`beam_plant`]).
//!
//! Each writes its signals and derived curve as CSV (`--out`), draws them (`--plot`) and
//! prints a summary (`--json` for one JSON object). Frequencies are in Hz, displacements
//! in m, forces in N, receptances in m/N.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use nppf_plot::{Dash, Figure, Line, Marker, Markers, Rgb, Scale, CYCLE};
use nppf_ppf::model::Setup;
use nppf_testbed::sine::SineOptions;
use nppf_testbed::sweep::SweepOptions;
use nppf_testbed::white_noise::WhiteNoiseOptions;
use nppf_testbed::{
    BedConfig, BetaRule, ControllerKind, ModalPlant, Peak, PlantMode, PlantModel, Signals, TestBed,
    Tuning, MAX_SAMPLES,
};
use serde_json::{json, Value};

use super::{distinct_outputs, num, refuse_ignored, write_file, Report};
use crate::output::outln;
use crate::progress::Progress;

/// Arguments of `nppf testbed`.
#[derive(Args, Debug)]
pub struct TestbedArgs {
    #[command(subcommand)]
    pub test: Test,
}

/// The tests of section 3.
#[derive(Subcommand, Debug)]
pub enum Test {
    /// Band-limited white noise and the H1 receptance estimate, cubic branches off
    /// (section 3.1, Figures 8-9).
    WhiteNoise(WhiteNoiseArgs),
    /// A linear sine sweep: x / F_d and its envelope, jumps (section 3.2, Figures 10-13).
    Sweep(SweepArgs),
    /// Fixed-frequency sine excitation: the time series and its frequencies (Figure 13(c)).
    Sine(SineArgs),
}

/// The compensator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    Lppf,
    Nppf,
    None,
}

/// Which beta_opt the NPPF's kappa comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BetaRuleArg {
    /// Eq. (37) as printed (Table 1).
    Series,
    /// The root of eq. (36).
    Exact,
}

/// The structure under the actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// The beam's first mode, Table 1 (section 3).
    SingleMode,
    /// `builtin:testbed-beam`: its first 5 modes (8.58, 61.9, 183.7, 372.7, 629.8 Hz)
    /// with the static correction of the rest; the controller tuned on Table 1, which
    /// its mode 1 reproduces.
    Beam,
}

/// How many modes of `builtin:testbed-beam` the `--model beam` bed keeps (the rest enter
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

/// The bed and its controller, shared by the three tests.
#[derive(Args, Debug)]
pub struct BedArgs {
    /// The plant: Table 1's single mode, or the multi-mode test bed beam.
    #[arg(long, value_enum, default_value = "single-mode")]
    pub model: ModelArg,
    /// Compensator closing the loop.
    #[arg(long, value_enum, default_value = "nppf")]
    pub controller: ControllerArg,
    /// TOML design file (plant, g1) instead of Table 1 (see `nppf tune`).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Feedback gain g1 (default: the design's, Table 1: 39000); the tuning is redone.
    #[arg(long, allow_negative_numbers = true)]
    pub g1: Option<f64>,
    /// alpha = R * alpha_opt (eq. 14; Figure 8: 0.01 to 100) [default: 1]; LPPF and
    /// NPPF only.
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub alpha_ratio: Option<f64>,
    /// kappa = R * kappa_opt (eq. 4, 37; Figure 11: 0.25 to 4) [default: 1]; NPPF only.
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub kappa_ratio: Option<f64>,
    /// Which beta_opt kappa_opt comes from [default: series]; NPPF only.
    #[arg(long, value_enum)]
    pub beta_rule: Option<BetaRuleArg>,
    /// RMS of Gaussian sensor noise (m).
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub sensor_noise: f64,
    /// Loop rate (Hz).
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 10_000.0,
        allow_negative_numbers = true
    )]
    pub sample_rate: f64,
}

/// Where the results go.
#[derive(Args, Debug)]
pub struct OutputArgs {
    /// Write the CSV here.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Draw the result to this file (.svg or .png).
    #[arg(long, value_name = "FILE.svg|png")]
    pub plot: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write every Nth sample of the time signals (default 10: 1 kHz at the default loop
    /// rate, 50 samples a period at 20 Hz; 1: all, at the loop rate).
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub every: usize,
}

/// Arguments of `nppf testbed white-noise`.
#[derive(Args, Debug)]
pub struct WhiteNoiseArgs {
    #[command(flatten)]
    pub bed: BedArgs,
    /// Length of the record (s).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 200.0,
        allow_negative_numbers = true
    )]
    pub duration: f64,
    /// RMS of the disturbance (N).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 5e-3,
        allow_negative_numbers = true
    )]
    pub force_rms: f64,
    /// Noise band LO:HI (Hz); peaks are then reported within it (default: noise in
    /// 2-20 Hz, peaks in 4-15 Hz).
    #[arg(long, value_name = "LO:HI")]
    pub band: Option<String>,
    /// Length of a Welch segment (s); default 20, at most half the duration.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub segment: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Keep the cubic branches (spring and NPPF cubic) on.
    #[arg(long)]
    pub nonlinear: bool,
    /// Also write the time signals to this CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub signals: Option<PathBuf>,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Arguments of `nppf testbed sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub bed: BedArgs,
    /// Force amplitude F_d (N); Table 1: 0.004 to 0.027.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub force: f64,
    /// Lower end of the sweep (Hz).
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 4.0,
        allow_negative_numbers = true
    )]
    pub from: f64,
    /// Upper end of the sweep (Hz).
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 15.0,
        allow_negative_numbers = true
    )]
    pub to: f64,
    /// Sweep rate (Hz/s).
    #[arg(
        long,
        value_name = "HZ/S",
        default_value_t = 0.02,
        allow_negative_numbers = true
    )]
    pub rate: f64,
    /// Sweep downwards, from --to to --from.
    #[arg(long)]
    pub down: bool,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Arguments of `nppf testbed sine`.
#[derive(Args, Debug)]
pub struct SineArgs {
    #[command(flatten)]
    pub bed: BedArgs,
    /// Force amplitude F_d (N).
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub force: f64,
    /// Excitation frequency (Hz).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub frequency: f64,
    /// Length of the run (s).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 100.0,
        allow_negative_numbers = true
    )]
    pub duration: f64,
    /// The first S seconds are left out of the summary (the transient).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 40.0,
        allow_negative_numbers = true
    )]
    pub settle: f64,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Runs `nppf testbed`.
pub fn run(args: &TestbedArgs) -> Result<()> {
    run_to(args, None)
}

/// What `nppf testbed ... --json` prints, with the recorded signals (`time_s`,
/// `disturbance_n`, `displacement_m`, `control_force_n`, and for white noise the estimate
/// `frequency_hz`, `magnitude_m_per_n`, `phase_deg`, `coherence`): the Python package's
/// path.
pub fn report_of(args: &TestbedArgs) -> Result<Report> {
    let mut report = Report::default();
    run_to(args, Some(&mut report))?;
    Ok(report)
}

/// `nppf testbed`; with `sink`, the summary and signals go there instead of stdout.
fn run_to(args: &TestbedArgs, sink: Option<&mut Report>) -> Result<()> {
    match &args.test {
        Test::WhiteNoise(a) => white_noise(a, sink),
        Test::Sweep(a) => sweep(a, sink),
        Test::Sine(a) => sine(a, sink),
    }
}

/// The recorded signals as named series.
fn signal_series(s: &Signals) -> Vec<(String, Vec<f64>)> {
    vec![
        ("time_s".into(), (0..s.len()).map(|n| s.time(n)).collect()),
        ("disturbance_n".into(), s.disturbance.clone()),
        ("displacement_m".into(), s.displacement.clone()),
        ("control_force_n".into(), s.control_force.clone()),
    ]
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

impl OutputArgs {
    fn check(&self) -> Result<()> {
        if self.every == 0 {
            bail!("--every: must be at least 1");
        }
        if let Some(path) = &self.plot {
            let ext = path.extension().and_then(|e| e.to_str());
            if !ext.is_some_and(|e| e.eq_ignore_ascii_case("svg") || e.eq_ignore_ascii_case("png"))
            {
                bail!(
                    "--plot: the file name must end in .svg or .png, got {}",
                    path.display()
                );
            }
        }
        Ok(())
    }
}

impl BedArgs {
    /// The bed: Table 1 or the design file, the controller tuned as the flags say. The
    /// controller flags the chosen controller does not use are refused.
    fn build(&self) -> Result<TestBed> {
        let given = |flag: &'static str, set: bool| set.then_some(flag);
        let unused: Vec<&str> = match self.controller {
            ControllerArg::Nppf => vec![],
            ControllerArg::Lppf => [
                given("--kappa-ratio", self.kappa_ratio.is_some()),
                given("--beta-rule", self.beta_rule.is_some()),
            ]
            .into_iter()
            .flatten()
            .collect(),
            ControllerArg::None => [
                given("--g1", self.g1.is_some()),
                given("--alpha-ratio", self.alpha_ratio.is_some()),
                given("--kappa-ratio", self.kappa_ratio.is_some()),
                given("--beta-rule", self.beta_rule.is_some()),
            ]
            .into_iter()
            .flatten()
            .collect(),
        };
        let name = match self.controller {
            ControllerArg::Lppf => "lppf",
            ControllerArg::Nppf => "nppf",
            ControllerArg::None => "none",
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
        if self.model == ModelArg::Beam && self.config.is_some() {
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
            kind: match self.controller {
                ControllerArg::Lppf => ControllerKind::Lppf,
                ControllerArg::Nppf => ControllerKind::Nppf,
                ControllerArg::None => ControllerKind::None,
            },
            g1,
            alpha_ratio,
            kappa_ratio,
            beta: match self.beta_rule.unwrap_or(BetaRuleArg::Series) {
                BetaRuleArg::Series => BetaRule::Series,
                BetaRuleArg::Exact => BetaRule::Exact,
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
        config.sensor.noise_rms = noise;
        if self.model == ModelArg::Beam {
            config.plant = PlantModel::Modes(beam_plant()?);
        }
        TestBed::new(config).context("test bed")
    }
}

/// Runs `f` with a progress bar on stderr, cleared whatever the outcome.
fn with_progress<T, E>(
    prefix: &'static str,
    f: impl FnOnce(&mut dyn FnMut(f64)) -> Result<T, E>,
) -> Result<T, E> {
    let mut progress = Progress::bar(prefix);
    let result = f(&mut |x| progress.set_fraction(x));
    progress.finish();
    result
}

/// The controller and loop rate, for the JSON summary ([`TestBed::summary`]).
fn bed_json(bed: &TestBed) -> Value {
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

/// Prints the JSON object, or the text lines.
fn report(json_flag: bool, summary: &Value, text: impl FnOnce() -> Vec<String>) -> Result<()> {
    if json_flag {
        outln!("{}", serde_json::to_string_pretty(summary)?)?;
    } else {
        for line in text() {
            outln!("{line}")?;
        }
    }
    Ok(())
}

fn peaks_text(peaks: &[Peak]) -> String {
    let list: Vec<String> = peaks
        .iter()
        .map(|p| format!("{:.5} m/N at {:.3} Hz", p.magnitude, p.frequency_hz))
        .collect();
    if list.is_empty() {
        "none".into()
    } else {
        list.join(", ")
    }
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
    for n in (0..s.len()).step_by(every) {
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

/// Runs `nppf testbed white-noise`.
fn white_noise(a: &WhiteNoiseArgs, sink: Option<&mut Report>) -> Result<()> {
    a.output.check()?;
    distinct_outputs(&[
        ("--out", a.output.out.as_deref()),
        ("--plot", a.output.plot.as_deref()),
        ("--signals", a.signals.as_deref()),
    ])?;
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
    let r = with_progress("white noise", |p| bed.white_noise(&options, p))?;
    let closed = |f: f64| bed.linear_receptance(f);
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
    if let Some(path) = &a.output.out {
        write_file(path, |w| {
            writeln!(
                w,
                "frequency_hz,magnitude_m_per_n,phase_deg,coherence,\
                 closed_form_magnitude_m_per_n,closed_form_phase_deg"
            )?;
            for (k, &f) in r.frf.frequencies.iter().enumerate() {
                let (h, c) = (r.frf.h[k], closed(f));
                writeln!(
                    w,
                    "{f:.6},{:.7e},{:.4},{:.6},{:.7e},{:.4}",
                    h.norm(),
                    h.arg().to_degrees(),
                    r.frf.coherence[k],
                    c.norm(),
                    c.arg().to_degrees()
                )?;
            }
            Ok(())
        })?;
    }
    if let Some(path) = &a.signals {
        write_file(path, |w| {
            write_signals(w, &r.signals, a.output.every, "", |_| String::new())
        })?;
    }
    // The closed form's peaks on a fine grid over the same band.
    let closed_peaks = bed.closed_form_peaks(peak_band_hz, 0.001);
    if let Some(path) = &a.output.plot {
        let band = |f: &f64| (band_hz[0]..=band_hz[1]).contains(f);
        let (f, h): (Vec<f64>, Vec<f64>) = r
            .frf
            .frequencies
            .iter()
            .zip(&r.frf.h)
            .filter(|(f, _)| band(f))
            .map(|(&f, h)| (f, h.norm()))
            .unzip();
        let grid = fine_grid(band_hz, 0.005);
        let exact: Vec<f64> = grid.iter().map(|&f| closed(f).norm()).collect();
        let mut fig = Figure::new()
            .x_label("f (Hz)")
            .y_label("|x/F| (m/N)")
            .y_scale(Scale::Log10)
            .x_range(band_hz[0], band_hz[1]);
        fig.add(Line::new(&f, &h).colour(CYCLE[0]).label("H₁ estimate"));
        fig.add(
            Line::new(&grid, &exact)
                .colour(Rgb::BLACK)
                .width(1.2)
                .dash(Dash::Dashed)
                .label("closed form"),
        );
        let peaks = &r.summary.peaks;
        if !peaks.is_empty() {
            let (pf, pm): (Vec<f64>, Vec<f64>) =
                peaks.iter().map(|p| (p.frequency_hz, p.magnitude)).unzip();
            fig.add(
                Markers::new(&pf, &pm, Marker::Circle)
                    .colour(CYCLE[1])
                    .label("peaks"),
            );
        }
        crate::plots::save(&fig, path)?;
    }
    let mut summary = serde_json::to_value(&r.summary)?;
    summary["test"] = json!("white-noise");
    summary["bed"] = bed_json(&bed);
    summary["closed_form_peaks"] = serde_json::to_value(&closed_peaks)?;
    summary["duration"] = json!(duration);
    summary["force_rms"] = json!(force_rms);
    summary["band_hz"] = json!(band_hz);
    summary["segment_duration"] = json!(segment);
    summary["segments"] = json!(r.frf.segments);
    summary["resolution_hz"] = json!(1.0 / segment);
    summary["linear"] = json!(options.linear);
    if let Some(sink) = sink {
        sink.series = signal_series(&r.signals);
        sink.series.extend([
            ("frequency_hz".into(), r.frf.frequencies.clone()),
            (
                "magnitude_m_per_n".into(),
                r.frf.h.iter().map(|h| h.norm()).collect(),
            ),
            (
                "phase_deg".into(),
                r.frf.h.iter().map(|h| h.arg().to_degrees()).collect(),
            ),
            ("coherence".into(), r.frf.coherence.clone()),
        ]);
        sink.json = summary;
        return Ok(());
    }
    report(a.output.json, &summary, || {
        vec![
            format!(
                "white noise, {} s, {} segments of {} s: H1 estimate of x/F_d",
                num(duration),
                r.frf.segments,
                num(segment)
            ),
            format!("peaks:             {}", peaks_text(&r.summary.peaks)),
            format!("closed-form peaks: {}", peaks_text(&closed_peaks)),
        ]
    })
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

pub(crate) use nppf_testbed::{fine_grid, local_maxima};

/// Reduces a long record to at most `2 * buckets` points that keep its extremes: the
/// smallest and largest value of each bucket of samples, in their order. A dense
/// oscillation then draws as the band it fills.
pub(crate) fn min_max(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let size = n.div_ceil(buckets.max(1)).max(1);
    if size <= 2 {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for start in (0..n).step_by(size) {
        let end = (start + size).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            xs.push(x[i]);
            ys.push(y[i]);
        }
    }
    (xs, ys)
}

/// Runs `nppf testbed sweep`.
fn sweep(a: &SweepArgs, sink: Option<&mut Report>) -> Result<()> {
    a.output.check()?;
    distinct_outputs(&[
        ("--out", a.output.out.as_deref()),
        ("--plot", a.output.plot.as_deref()),
    ])?;
    let from = positive("--from", a.from)?;
    let to = check("--to", a.to, &format!("above --from ({from} Hz)"), |v| {
        v > from
    })?;
    let rate = positive("--rate", a.rate)?;
    let bed = a.bed.build()?;
    let force = check_force("--force", a.force, &bed)?;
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
    let r = with_progress("sweep", |p| bed.sweep(&options, p))?;
    let n = r.signals.len();
    finite(
        "sweep",
        r.envelope
            .iter()
            .chain(&r.signals.displacement)
            .chain(&r.signals.control_force)
            .copied(),
    )?;
    if let Some(path) = &a.output.out {
        write_file(path, |w| {
            write_signals(
                w,
                &r.signals,
                a.output.every,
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
        })?;
    }
    if let Some(path) = &a.output.plot {
        let f: Vec<f64> = (0..n).map(|k| r.frequency_hz(k)).collect();
        let x: Vec<f64> = (0..n).map(|k| r.normalised_displacement(k)).collect();
        let (fx, xx) = min_max(&f, &x, 1500);
        let (fe, ee) = min_max(&f, &r.envelope, 1500);
        let mut fig = Figure::new()
            .x_label("f (Hz)")
            .y_label("x/F (m/N)")
            .x_range(from, to);
        fig.add(
            Line::new(&fx, &xx)
                .colour(Rgb::hex(0xA9C8E4))
                .width(0.8)
                .label("x/F"),
        );
        fig.add(
            Line::new(&fe, &ee)
                .colour(CYCLE[0])
                .width(1.8)
                .label("envelope"),
        );
        crate::plots::save(&fig, path)?;
    }
    let s = &r.summary;
    let mut summary = serde_json::to_value(s)?;
    summary["test"] = json!("sweep");
    summary["bed"] = bed_json(&bed);
    summary["force"] = json!(force);
    summary["from_hz"] = json!(from_hz);
    summary["to_hz"] = json!(to_hz);
    summary["rate_hz_per_s"] = json!(rate);
    summary["duration"] = json!((to - from) / rate);
    summary["samples"] = json!(n);
    if let Some(sink) = sink {
        sink.series = signal_series(&r.signals);
        sink.json = summary;
        return Ok(());
    }
    report(a.output.json, &summary, || {
        vec![
            format!(
                "sweep {} -> {} Hz at {} Hz/s, F_d = {} N: envelope max {:.5} m/N at {:.3} Hz",
                num(from_hz),
                num(to_hz),
                num(rate),
                num(force),
                s.envelope_max,
                s.envelope_max_frequency_hz
            ),
            match s.jump_frequency_hz {
                Some(f) => format!(
                    "jump at {f:.3} Hz (envelope change {:.2} of its max)",
                    s.largest_change
                ),
                None => format!(
                    "no jump (largest envelope change {:.2} of its max)",
                    s.largest_change
                ),
            },
            format!("envelope peaks: {}", peaks_text(&s.peaks)),
        ]
    })
}

/// Runs `nppf testbed sine`.
fn sine(a: &SineArgs, sink: Option<&mut Report>) -> Result<()> {
    a.output.check()?;
    distinct_outputs(&[
        ("--out", a.output.out.as_deref()),
        ("--plot", a.output.plot.as_deref()),
    ])?;
    let duration = positive("--duration", a.duration)?;
    let settle = check(
        "--settle",
        a.settle,
        &format!("non-negative and below --duration ({} s)", num(duration)),
        |v| (0.0..duration).contains(&v),
    )?;
    let bed = a.bed.build()?;
    let force = check_force("--force", a.force, &bed)?;
    let fs = bed.config().sample_rate;
    // At least 4 cycles in the analysed record; below half the loop rate (Nyquist).
    let lowest = 4.0 / (duration - settle);
    let frequency = check(
        "--frequency",
        a.frequency,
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
    let r = with_progress("sine", |p| bed.sine(&options, p))?;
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
    if let Some(path) = &a.output.out {
        write_file(path, |w| {
            write_signals(w, &r.signals, a.output.every, "", |_| String::new())
        })?;
    }
    if let Some(path) = &a.output.plot {
        let n = r.signals.len();
        let t: Vec<f64> = (0..n).map(|k| r.signals.time(k)).collect();
        let x: Vec<f64> = r.signals.displacement.iter().map(|x| 1e3 * x).collect();
        let cut = r.settled_from.min(n);
        let settle_buckets = (2000 * cut / n.max(1)).max(1);
        let (t0, x0) = min_max(&t[..cut], &x[..cut], settle_buckets);
        let (t1, x1) = min_max(&t[cut..], &x[cut..], 2000 - settle_buckets.min(1999));
        let mut fig = Figure::new()
            .x_label("t (s)")
            .y_label("x (mm)")
            .x_range(0.0, duration);
        if cut > 0 {
            fig.add(
                Line::new(&t0, &x0)
                    .colour(Rgb::hex(0xA9C8E4))
                    .width(0.8)
                    .label("settling (not analysed)"),
            );
        }
        fig.add(
            Line::new(&t1, &x1)
                .colour(CYCLE[0])
                .width(0.8)
                .label(format!("F = {} mN at {frequency} Hz", 1e3 * force)),
        );
        crate::plots::save(&fig, path)?;
    }
    let s = &r.summary;
    let mut summary = serde_json::to_value(s)?;
    summary["test"] = json!("sine");
    summary["bed"] = bed_json(&bed);
    summary["force"] = json!(force);
    summary["frequency_hz"] = json!(frequency);
    summary["duration"] = json!(duration);
    summary["settle"] = json!(settle);
    if let Some(sink) = sink {
        sink.series = signal_series(&r.signals);
        sink.json = summary;
        return Ok(());
    }
    report(a.output.json, &summary, || {
        let lines: Vec<String> = s
            .frequencies_hz
            .iter()
            .zip(&s.amplitudes)
            .map(|(f, a)| format!("{f:.4} Hz ({a:.3e} m)"))
            .collect();
        vec![
            format!(
                "sine {} Hz, F_d = {} N, after {} s: max |x| {:.4e} m ({:.5} m/N)",
                num(frequency),
                num(force),
                num(settle),
                s.max_displacement,
                s.max_normalised
            ),
            format!("frequencies: {}", lines.join(", ")),
        ]
    })
}

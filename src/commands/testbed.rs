//! `nppf testbed`: the experiment of section 3 on the virtual test bed
//! ([`nppf_api::testbed`]): the beam's first mode under the sampled-data loop of Figure 7
//! at 10 kHz, with the controller tuned by the code of section 2, or a `--config` design
//! file.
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

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use nppf_api::testbed::{SineRequest, SweepRequest, WhiteNoiseRequest};
use nppf_plot::{Dash, Figure, Line, Marker, Markers, Rgb, Scale, CYCLE};
use nppf_testbed::Peak;
use serde_json::Value;

use super::{distinct_outputs, num, write_file};
use crate::output::outln;
use crate::plots::min_max;
use crate::progress::Bars;
use nppf_testbed::fine_grid;

pub use nppf_api::testbed::{beam_plant, BEAM_MODES};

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
    pub request: WhiteNoiseRequest,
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
    pub request: SweepRequest,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Arguments of `nppf testbed sine`.
#[derive(Args, Debug)]
pub struct SineArgs {
    #[command(flatten)]
    pub request: SineRequest,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Runs `nppf testbed`.
pub fn run(args: &TestbedArgs) -> Result<()> {
    match &args.test {
        Test::WhiteNoise(a) => white_noise(a),
        Test::Sweep(a) => sweep(a),
        Test::Sine(a) => sine(a),
    }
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

/// Runs `nppf testbed white-noise`.
fn white_noise(a: &WhiteNoiseArgs) -> Result<()> {
    a.output.check()?;
    distinct_outputs(&[
        ("--out", a.output.out.as_deref()),
        ("--plot", a.output.plot.as_deref()),
        ("--signals", a.signals.as_deref()),
    ])?;
    let result = nppf_api::testbed::white_noise(&a.request, &Bars::default())?;
    super::emit(&result.warnings);
    let (bed, r) = (&result.bed, &result.record);
    let (band_hz, duration, segment) = (
        result.options.band_hz,
        result.options.duration,
        result.options.segment_duration,
    );
    if let Some(path) = &a.output.out {
        write_file(path, |w| result.write_csv(w))?;
    }
    if let Some(path) = &a.signals {
        write_file(path, |w| result.write_signals(w, a.output.every))?;
    }
    if let Some(path) = &a.output.plot {
        let closed = |f: f64| bed.linear_receptance(f);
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
    report(a.output.json, &result.to_json(), || {
        vec![
            format!(
                "white noise, {} s, {} segments of {} s: H1 estimate of x/F_d",
                num(duration),
                r.frf.segments,
                num(segment)
            ),
            format!("peaks:             {}", peaks_text(&r.summary.peaks)),
            format!(
                "closed-form peaks: {}",
                peaks_text(&result.closed_form_peaks)
            ),
        ]
    })
}

/// Runs `nppf testbed sweep`.
fn sweep(a: &SweepArgs) -> Result<()> {
    a.output.check()?;
    distinct_outputs(&[
        ("--out", a.output.out.as_deref()),
        ("--plot", a.output.plot.as_deref()),
    ])?;
    let result = nppf_api::testbed::sweep(&a.request, &Bars::default())?;
    super::emit(&result.warnings);
    let (r, o) = (&result.record, &result.options);
    let (from_hz, to_hz) = (o.from_hz, o.to_hz);
    let n = r.signals.len();
    if let Some(path) = &a.output.out {
        write_file(path, |w| result.write_csv(w, a.output.every))?;
    }
    if let Some(path) = &a.output.plot {
        let f: Vec<f64> = (0..n).map(|k| r.frequency_hz(k)).collect();
        let x: Vec<f64> = (0..n).map(|k| r.normalised_displacement(k)).collect();
        let (fx, xx) = min_max(&f, &x, 1500);
        let (fe, ee) = min_max(&f, &r.envelope, 1500);
        let mut fig = Figure::new()
            .x_label("f (Hz)")
            .y_label("x/F (m/N)")
            .x_range(from_hz.min(to_hz), from_hz.max(to_hz));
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
    report(a.output.json, &result.to_json(), || {
        vec![
            format!(
                "sweep {} -> {} Hz at {} Hz/s, F_d = {} N: envelope max {:.5} m/N at {:.3} Hz",
                num(from_hz),
                num(to_hz),
                num(o.rate_hz_per_s),
                num(o.force),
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
fn sine(a: &SineArgs) -> Result<()> {
    a.output.check()?;
    distinct_outputs(&[
        ("--out", a.output.out.as_deref()),
        ("--plot", a.output.plot.as_deref()),
    ])?;
    let result = nppf_api::testbed::sine(&a.request, &Bars::default())?;
    super::emit(&result.warnings);
    let (r, o) = (&result.record, &result.options);
    let (force, frequency, duration, settle) = (o.force, o.frequency_hz, o.duration, o.settle);
    if let Some(path) = &a.output.out {
        write_file(path, |w| result.write_csv(w, a.output.every))?;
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
    report(a.output.json, &result.to_json(), || {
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

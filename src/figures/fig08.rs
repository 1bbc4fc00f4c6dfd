//! Figure 8: the white-noise test of section 3.1 on the virtual test bed, LPPF with
//! α/α_opt from 1/100 to 100, cubic branches off: the H1 estimate of the receptance `x/F_d`
//! beside the closed form of the linear loop. Also the helpers of the test-bed figures
//! (8-13): the bed of Table 1 with its sensor, the white-noise panels, peak lists.

use anyhow::{Context, Result};
use nppf_plot::{Dash, Figure, Line, Rgb, Scale, CYCLE};
use nppf_ppf::tuning::lppf::fixed_points;
use nppf_testbed::white_noise::WhiteNoiseOptions;
use nppf_testbed::{BedConfig, ControllerKind, Peak, TestBed, Tuning};
use rayon::prelude::*;

use super::{Output, Section};
use nppf_api::row;
use nppf_testbed::{fine_grid, local_maxima};

/// RMS of the sensor noise of every test-bed figure (m). Ideal sensor readings leave the
/// 27 mN sweep of Figure 13 on the unstable periodic branch well past the Neimark-Sacker
/// point (up to 10.8 Hz, a fold jump); an eddy-current sensor's 1 µm makes it fall into the
/// quasi-periodic motion near 10 Hz as the paper observes. Elsewhere it changes the numbers
/// by about 1 % (the white-noise estimates by less than 0.1 %).
pub(super) const SENSOR_NOISE: f64 = 1e-6;

/// The white-noise record (s), as the paper.
const DURATION: f64 = 200.0;
/// Welch segments (s): 0.02 Hz resolution, 7 averages over 200 s with half overlap; the
/// default 20 s (0.05 Hz) flattens the sharp peaks of α = α_opt/100 by 22 %.
const SEGMENT: f64 = 50.0;
/// The plotted band (Hz), inside the 2-20 Hz noise band.
const PLOT_BAND: [f64; 2] = [3.0, 15.0];

/// The bed of Table 1 with the controller of `tuning` and the sensor of [`SENSOR_NOISE`].
pub(super) fn bed(tuning: &Tuning) -> Result<TestBed> {
    let mut config = BedConfig::table1(tuning).context("test bed")?;
    config.sensor.noise_rms = SENSOR_NOISE;
    TestBed::new(config).context("test bed")
}

/// `run` on each job in parallel (rayon's pool, shared with the figures running beside
/// this one); the results in the order of `jobs`, or the first error in that order.
pub(super) fn in_parallel<J: Sync, T: Send>(
    jobs: &[J],
    run: impl Fn(&J) -> Result<T> + Sync + Send,
) -> Result<Vec<T>> {
    let done: Vec<Result<T>> = jobs.par_iter().map(run).collect();
    done.into_iter().collect()
}

/// "0.0215 m/N at 7.74 Hz, ..." of a peak list.
pub(super) fn peaks_text(peaks: &[Peak]) -> String {
    if peaks.is_empty() {
        return "none".into();
    }
    peaks
        .iter()
        .map(|p| format!("{:.4} m/N at {:.2} Hz", p.magnitude, p.frequency_hz))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The ratio of the second peak to the first, when there are two.
pub(super) fn ratio_text(peaks: &[Peak]) -> String {
    match peaks {
        [a, b, ..] => format!("second/first {:.3}", b.magnitude / a.magnitude),
        _ => "one peak".into(),
    }
}

/// A legend entry with nothing drawn: one point left of the fixed x range `x_lo`
/// (outside it, so it does not count in the automatic y range either).
pub(super) fn legend_entry(x_lo: f64, colour: Rgb, width: f64, label: &str) -> Line {
    Line::new(&[x_lo - 1e3], &[1.0])
        .colour(colour)
        .width(width)
        .label(label)
}

/// A white-noise receptance estimate and the closed form of the same loop.
pub(super) struct Estimate {
    pub label: String,
    /// Frequencies (Hz) and `|H1|` (m/N) in the plotted band.
    pub f: Vec<f64>,
    pub h: Vec<f64>,
    /// The closed form on a 0.005 Hz grid.
    pub closed_f: Vec<f64>,
    pub closed_h: Vec<f64>,
    /// Peaks of the estimate and of the closed form in the plotted band.
    pub peaks: Vec<Peak>,
    pub closed_peaks: Vec<Peak>,
    /// Mean coherence over the plotted band.
    pub coherence: f64,
}

impl Estimate {
    /// `|x/F_d|` of the estimate (nearest bin) and of the closed form at `f` Hz.
    pub fn at(&self, f: f64) -> (f64, f64) {
        let nearest = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .min_by(|a, b| (a.0 - f).abs().total_cmp(&(b.0 - f).abs()))
                .map_or(f64::NAN, |p| *p.1)
        };
        (
            nearest(&self.f, &self.h),
            nearest(&self.closed_f, &self.closed_h),
        )
    }

    /// The largest value of each curve in the plotted band.
    pub fn max(&self) -> (f64, f64) {
        let m = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .filter(|p| (PLOT_BAND[0]..=PLOT_BAND[1]).contains(p.0))
                .fold(0.0f64, |m, p| m.max(*p.1))
        };
        (m(&self.f, &self.h), m(&self.closed_f, &self.closed_h))
    }

    /// The found bullet.
    pub fn describe(&self) -> String {
        let (est, closed) = self.max();
        format!(
            "{}: H1 peaks {} ({}); closed form {}; max in {}-{} Hz {:.4} m/N (closed form {:.4}); \
             mean coherence {:.4}",
            self.label,
            peaks_text(&self.peaks),
            ratio_text(&self.peaks),
            peaks_text(&self.closed_peaks),
            PLOT_BAND[0],
            PLOT_BAND[1],
            est,
            closed,
            self.coherence
        )
    }
}

/// The white-noise test of section 3.1 (200 s, 5 mN RMS in 2-20 Hz, cubic branches off)
/// on the bed of `tuning`.
pub(super) fn white_noise(tuning: &Tuning, label: &str) -> Result<Estimate> {
    let bed = bed(tuning)?;
    let options = WhiteNoiseOptions {
        duration: DURATION,
        segment_duration: SEGMENT,
        peak_band_hz: PLOT_BAND,
        ..WhiteNoiseOptions::default()
    };
    let r = bed
        .white_noise(&options, |_| {})
        .with_context(|| format!("white noise, {label}"))?;
    let inside = |f: &f64| (PLOT_BAND[0]..=PLOT_BAND[1]).contains(f);
    let (mut f, mut h, mut coherence) = (Vec::new(), Vec::new(), Vec::new());
    for (k, freq) in r.frf.frequencies.iter().enumerate() {
        if inside(freq) {
            f.push(*freq);
            h.push(r.frf.h[k].norm());
            coherence.push(r.frf.coherence[k]);
        }
    }
    let closed_f = fine_grid(PLOT_BAND, 0.005);
    let closed_h: Vec<f64> = closed_f
        .iter()
        .map(|&f| bed.linear_receptance(f).norm())
        .collect();
    let grid = fine_grid(options.peak_band_hz, 0.0005);
    let magnitude: Vec<f64> = grid
        .iter()
        .map(|&f| bed.linear_receptance(f).norm())
        .collect();
    Ok(Estimate {
        label: label.into(),
        coherence: coherence.iter().sum::<f64>() / coherence.len().max(1) as f64,
        f,
        h,
        closed_f,
        closed_h,
        peaks: r.summary.peaks,
        closed_peaks: local_maxima(&grid, &magnitude),
    })
}

/// The receptance panel: each estimate solid, its closed form dashed in the same colour;
/// and its CSV.
pub(super) fn receptance_panel(
    out: &Output,
    s: &mut Section,
    name: &str,
    estimates: &[Estimate],
) -> Result<()> {
    let mut fig = Figure::new()
        .x_label("f (Hz)")
        .y_label("|x/F_d| (m/N)")
        .y_scale(Scale::Log10)
        .x_range(PLOT_BAND[0], PLOT_BAND[1]);
    let mut rows = Vec::new();
    for (i, e) in estimates.iter().enumerate() {
        fig.add(
            Line::new(&e.f, &e.h)
                .colour(CYCLE[i % CYCLE.len()])
                .width(1.8)
                .label(&e.label),
        );
        rows.extend(
            e.f.iter()
                .zip(&e.h)
                .map(|(&f, &h)| row![e.label.as_str(), "estimate", f, h]),
        );
        rows.extend(
            e.closed_f
                .iter()
                .zip(&e.closed_h)
                .map(|(&f, &h)| row![e.label.as_str(), "closed_form", f, h]),
        );
    }
    // The closed forms on top, thin black dashes: they lie on the estimates.
    for (i, e) in estimates.iter().enumerate() {
        let mut line = Line::new(&e.closed_f, &e.closed_h)
            .colour(Rgb::BLACK)
            .width(0.9)
            .dash(Dash::Dashed);
        if i == 0 {
            line = line.label("closed form (linear loop)");
        }
        fig.add(line);
    }
    out.figure(s, name, &fig)?;
    out.csv(
        s,
        name,
        &["curve", "kind", "frequency_hz", "magnitude_m_per_n"],
        &rows,
    )?;
    Ok(())
}

/// The fixed points of eq. (9)-(10) in Hz and how far apart the estimates are there
/// (the curves of Figure 2 all cross at them; the primary's 1 % damping moves them a
/// little).
fn fixed_point_spread(estimates: &[Estimate]) -> Result<String> {
    let c = BedConfig::table1(&Tuning::optimal(ControllerKind::Lppf))?;
    let g = c.controller.params.g1 / (c.k_t * c.omega_1().powi(2));
    let (a, b) = fixed_points(1.0, g);
    let f1 = c.omega_1() / std::f64::consts::TAU;
    let spread = |omega: f64| {
        let v: Vec<f64> = estimates.iter().map(|e| e.at(omega * f1).0).collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        format!(
            "{:.2} Hz (Ω = {omega:.4}): estimates {lo:.4} to {hi:.4} m/N",
            omega * f1
        )
    };
    Ok(format!(
        "fixed points (eq. 9-10, g = {g:.4}): {}; {} (all five curves pass near both)",
        spread(a),
        spread(b)
    ))
}

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 8: white-noise receptance for different α (test bed, LPPF)",
        "\"Figure 8 plots the transfer function between the disturbance force and the measured \
         tip displacement, where the parameter α is varied from 1/100 to 100 times the \
         theoretical optimum value\" (cubic branches off, 200 s of white noise around 8.6 Hz, \
         g1 = 39000); \"the obtained experimental results are in accordance with the \
         theoretical analysis\" (Figure 2: the curves cross at the fixed points and only \
         α_opt makes them the equal maxima).",
    );
    let jobs = [
        (0.01, "α/α_opt = 1/100"),
        (0.1, "α/α_opt = 1/10"),
        (1.0, "α/α_opt = 1"),
        (10.0, "α/α_opt = 10"),
        (100.0, "α/α_opt = 100"),
    ];
    let estimates = in_parallel(&jobs, |(ratio, label)| {
        let tuning = Tuning {
            alpha_ratio: *ratio,
            ..Tuning::optimal(ControllerKind::Lppf)
        };
        white_noise(&tuning, label)
    })?;
    s.found.push(format!(
        "bed: Table 1, LPPF g1 = 39000, μ = 1, α_opt from eq. (14); white noise {DURATION} s, \
         5 mN RMS in 2-20 Hz, H1 by Welch ({SEGMENT} s Hann segments, half overlap: \
         {:.3} Hz resolution); sensor noise {} µm RMS",
        1.0 / SEGMENT,
        SENSOR_NOISE * 1e6
    ));
    for e in &estimates {
        s.found.push(e.describe());
    }
    s.found.push(fixed_point_spread(&estimates)?);
    if let Some(best) = estimates
        .iter()
        .min_by(|a, b| a.max().0.total_cmp(&b.max().0))
    {
        s.found.push(format!(
            "lowest maximum: {} ({:.4} m/N)",
            best.label,
            best.max().0
        ));
    }
    receptance_panel(out, &mut s, "fig08", &estimates)?;
    Ok(s)
}

//! Figure 10: the sweeps of section 3.2 on the virtual test bed with the optimal LPPF at
//! 4 to 16.5 mN: (a) the tip displacement normalised by the excitation level against the
//! instantaneous frequency, (b) its envelope. Also the sweep helpers of Figures 11-13.

use anyhow::{Context, Result};
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::signal::{dominant_frequencies, PeakOptions};
use nppf_plot::{Figure, Line, Rgb, CYCLE};
use nppf_ppf::model::{Setup, TABLE1_PRINTED};
use nppf_ppf::system::Control;
use nppf_testbed::sweep::{SweepOptions, SweepSummary};
use nppf_testbed::{ControllerKind, Tuning};

use super::fig08::{bed, in_parallel, legend_entry, peaks_text, ratio_text, SENSOR_NOISE};
use super::{paper_params, solve, Cell, Output, Section};
use crate::plots::min_max;
use nppf_api::row;

/// Points per plotted sweep: the smallest and largest sample of each of this many buckets
/// (0.37 s, three cycles, each), so the oscillation draws as the band it fills.
const BUCKETS: usize = 1500;
/// The span (Hz of sweep) over which a drop of the envelope counts as one jump, as the
/// bed's jump criterion (0.1 Hz: 5 s at 0.02 Hz/s).
const JUMP_WINDOW_HZ: f64 = 0.1;

/// One sweep reduced to what the figures draw and report.
pub(super) struct Sweep {
    pub label: String,
    /// `x/F_d` (m/N) against the sweep frequency (Hz), thinned.
    pub history: (Vec<f64>, Vec<f64>),
    /// The envelope of `x/F_d`, averaged over buckets of 0.18 s (the sensor noise averages
    /// out, a modulation of the envelope stays).
    pub envelope: (Vec<f64>, Vec<f64>),
    pub summary: SweepSummary,
    /// The largest fall of the envelope within [`JUMP_WINDOW_HZ`], as a fraction of its
    /// maximum, and where (Hz).
    pub drop: (f64, f64),
    /// The 10 s windows of the record (sweep frequencies from, to, Hz) whose spectrum has
    /// lines that are no multiple of the swept forcing, with the strongest such line
    /// (Hz, amplitude in m): a modulated (quasi-periodic) response.
    pub side_lines: Vec<(f64, f64, f64, f64)>,
}

/// The windows in which the spectrum of the sweep is sought for side lines (s).
const WINDOW_S: f64 = 10.0;
/// The windows are searched at a tenth of the loop rate.
const DECIMATE: usize = 10;
/// Spectral lines below this fraction of the window's largest are not counted.
const LINE_THRESHOLD: f64 = 0.03;
/// A line this far (Hz) from every multiple (1 to 3) of the window's sweep band is
/// no multiple of the forcing.
const SIDE_HZ: f64 = 0.25;

/// The side lines of the displacement `x` (sampled at `fs`) of a sweep whose frequency at
/// sample `k` is `freq(k)`, by windows of [`WINDOW_S`]; the first window (the free
/// response from rest), the window holding `skip_hz` and the next (the transient after a
/// jump there) are left out.
fn side_lines(
    x: &[f64],
    fs: f64,
    freq: impl Fn(usize) -> f64,
    skip_hz: f64,
) -> Result<Vec<(f64, f64, f64, f64)>> {
    let len = (WINDOW_S * fs).round() as usize;
    let options = PeakOptions {
        relative_threshold: LINE_THRESHOLD,
        max_peaks: 8,
    };
    let mut out = Vec::new();
    let mut start = len;
    while start + len <= x.len() {
        let (a, b) = (freq(start), freq(start + len - 1));
        let (lo, hi) = (a.min(b), a.max(b));
        start += len;
        if (lo - (hi - lo)..=hi).contains(&skip_hz) {
            continue;
        }
        // Every 10th sample (1 kHz) is plenty for lines up to three times 15 Hz.
        let window: Vec<f64> = x[start - len..start]
            .iter()
            .step_by(DECIMATE)
            .copied()
            .collect();
        let lines = dominant_frequencies(&window, DECIMATE as f64 / fs, &options)?;
        let off = lines.iter().filter(|l| {
            (1..=3).all(|k| {
                let k = k as f64;
                l.frequency < k * lo - SIDE_HZ || l.frequency > k * hi + SIDE_HZ
            })
        });
        if let Some(l) = off.max_by(|p, q| p.amplitude.total_cmp(&q.amplitude)) {
            out.push((a, b, l.frequency, l.amplitude));
        }
    }
    Ok(out)
}

/// "16.5 mN (δ = 0.00276)": the level and its δ from eq. (4) for Table 1.
pub(super) fn level_label(force: f64) -> String {
    let delta = Setup::table1().plant.delta(force);
    format!("{} mN (δ = {delta:.5})", force * 1e3)
}

/// The sweep of section 3.2 (4 to 15 Hz at 0.02 Hz/s, 550 s at 10 kHz) at `force` (N) on
/// the bed of `tuning`.
fn sweep(tuning: &Tuning, force: f64, label: &str) -> Result<Sweep> {
    let bed = bed(tuning)?;
    let options = SweepOptions {
        force,
        ..SweepOptions::default()
    };
    let r = bed
        .sweep(&options, |_| {})
        .with_context(|| format!("sweep, {label}"))?;
    let n = r.signals.len();
    let f: Vec<f64> = (0..n).map(|k| r.frequency_hz(k)).collect();
    let x: Vec<f64> = (0..n).map(|k| r.normalised_displacement(k)).collect();
    let history = min_max(&f, &x, BUCKETS);
    drop(x);
    let envelope = bucket_means(&f, &r.envelope, 2 * BUCKETS);
    let emax = r.summary.envelope_max;
    let window = ((JUMP_WINDOW_HZ / options.rate_hz_per_s * r.signals.sample_rate).round()
        as usize)
        .clamp(1, n.max(2) - 1);
    let (mut largest, mut at) = (0.0f64, 0usize);
    for k in window..n {
        let fall = r.envelope[k - window] - r.envelope[k];
        if fall > largest {
            largest = fall;
            at = k - window / 2;
        }
    }
    let side_lines = side_lines(
        &r.signals.displacement,
        r.signals.sample_rate,
        |k| r.frequency_hz(k),
        f[at],
    )?;
    Ok(Sweep {
        side_lines,
        label: label.into(),
        history,
        envelope,
        summary: r.summary.clone(),
        drop: (if emax > 0.0 { largest / emax } else { 0.0 }, f[at]),
    })
}

/// The sweeps of `jobs` (tuning, force in N, label), in order, two at a time (each holds
/// about 0.3 GB while it runs).
pub(super) fn sweeps(jobs: &[(Tuning, f64, String)]) -> Result<Vec<Sweep>> {
    in_parallel(jobs, |(tuning, force, label)| sweep(tuning, *force, label))
}

/// The mean of `x` and of `y` over each of `buckets` consecutive runs of samples.
fn bucket_means(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let size = n.div_ceil(buckets.max(1)).max(1);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    x[..n]
        .chunks(size)
        .zip(y[..n].chunks(size))
        .map(|(a, b)| (mean(a), mean(b)))
        .unzip()
}

impl Sweep {
    /// The found bullet: envelope peaks, their ratio, maximum and the steepest fall.
    pub fn describe(&self) -> String {
        let s = &self.summary;
        format!(
            "{}: envelope peaks {} ({}); maximum {:.4} m/N at {:.2} Hz; steepest fall {:.0} % \
             of the maximum within {JUMP_WINDOW_HZ} Hz at {:.2} Hz ({}); {}",
            self.label,
            peaks_text(&s.peaks),
            ratio_text(&s.peaks),
            s.envelope_max,
            s.envelope_max_frequency_hz,
            100.0 * self.drop.0,
            self.drop.1,
            if s.jump {
                "a jump by the bed's criterion, more than 50 %"
            } else {
                "below the bed's 50 % jump criterion"
            },
            if self.side_lines.is_empty() {
                format!(
                    "no line off the multiples of the forcing above {:.0} % in any {WINDOW_S} s \
                     window",
                    100.0 * LINE_THRESHOLD
                )
            } else {
                let list: Vec<String> = self
                    .side_lines
                    .iter()
                    .map(|(a, b, f, amp)| {
                        format!("{a:.1}-{b:.1} Hz: {f:.2} Hz ({:.0} µm)", amp * 1e6)
                    })
                    .collect();
                format!(
                    "modulated: lines off the multiples of the forcing in the {WINDOW_S} s \
                     windows {}",
                    list.join("; ")
                )
            }
        )
    }
}

/// The bullet on how far the two envelope peaks stay within 5 % of each other, for sweeps
/// at the rising levels `forces` (N).
pub(super) fn equal_peaks(name: &str, forces: &[f64], sweeps: &[Sweep]) -> String {
    let gap = |sw: &Sweep| match sw.summary.peaks.as_slice() {
        [a, b, ..] => (b.magnitude / a.magnitude - 1.0).abs(),
        _ => f64::INFINITY,
    };
    let equal = forces
        .iter()
        .zip(sweeps)
        .take_while(|(_, sw)| gap(sw) <= 0.05)
        .last();
    match equal {
        Some((f, _)) => format!(
            "{name}: the two envelope peaks stay within 5 % of each other up to {} mN",
            f * 1e3
        ),
        None => format!(
            "{name}: the two envelope peaks differ by more than 5 % from {} mN on",
            forces.first().map_or(0.0, |f| f * 1e3)
        ),
    }
}

/// The fold bifurcations of the harmonic-balance LPPF response (H = 5, g = 0.05, 1 %
/// damping, as Figure 4(b)) at the δ of eq. (4) for `force` and at Table 1's printed δ,
/// in Hz (`f = Ω f1`).
fn folds(force: f64) -> Result<String> {
    let setup = Setup::table1();
    let plant = setup.plant;
    let f1 = plant.omega_1() / std::f64::consts::TAU;
    let printed = setup
        .excitation
        .levels
        .iter()
        .zip(TABLE1_PRINTED.deltas)
        .find(|(f, _)| (**f - force).abs() < 1e-9)
        .map(|(_, d)| d);
    let mut parts = Vec::new();
    for (which, delta) in [("eq. (4)", Some(plant.delta(force))), ("Table 1", printed)] {
        let Some(delta) = delta else { continue };
        let r = solve(&paper_params(delta, 0.0), Control::Lppf, [0.6, 1.5])?;
        let list: Vec<String> = r
            .response
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::Fold)
            .map(|b| {
                format!(
                    "{:.3} Hz ({:.4} m/N)",
                    b.omega * f1,
                    r.y1(&b.x) / plant.k_t()
                )
            })
            .collect();
        parts.push(format!(
            "at δ = {delta:.5} ({which}) {}",
            if list.is_empty() {
                "none".into()
            } else {
                list.join(", ")
            }
        ));
    }
    Ok(format!(
        "harmonic balance, LPPF at {} mN (H = 5, g = 0.05): folds {}",
        force * 1e3,
        parts.join("; ")
    ))
}

/// The settings bullet of the sweep figures.
pub(super) fn settings() -> String {
    let o = SweepOptions::default();
    format!(
        "bed: Table 1 (m1 = 0.093 kg, k_t = 270.27 N/m, k3 = 2e8 N/m³, 1 % damping with the \
         negative-damping loop on, 10 kHz loop), controller tuned by eq. (11), (14), (37); \
         sweep {} to {} Hz at {} Hz/s ({} s), peak-hold envelope; sensor noise {} µm RMS",
        o.from_hz,
        o.to_hz,
        o.rate_hz_per_s,
        (o.to_hz - o.from_hz) / o.rate_hz_per_s,
        SENSOR_NOISE * 1e6
    )
}

fn figure(y_label: &str) -> Figure {
    let o = SweepOptions::default();
    Figure::new()
        .x_label("f (Hz), instantaneous sweep frequency")
        .y_label(y_label)
        .x_range(o.from_hz, o.to_hz)
}

/// Panel (a): the thinned time histories overlaid, drawn in the order of `bottom_first`
/// (indices into `sweeps`) so that the smaller ones, drawn last, stay visible inside the
/// larger; the legend in the order of `sweeps`.
pub(super) fn history_panel(
    out: &Output,
    s: &mut Section,
    name: &str,
    sweeps: &[Sweep],
    bottom_first: &[usize],
) -> Result<()> {
    let mut fig = figure("x/F_d (m/N)");
    for &i in bottom_first {
        let (f, x) = &sweeps[i].history;
        fig.add(Line::new(f, x).colour(colour(i)).width(0.8));
    }
    for (i, sw) in sweeps.iter().enumerate() {
        fig.add(legend_entry(
            SweepOptions::default().from_hz,
            colour(i),
            3.0,
            &sw.label,
        ));
    }
    out.figure(s, name, &fig)?;
    let rows = rows(sweeps, |sw| &sw.history);
    out.csv(
        s,
        name,
        &["curve", "frequency_hz", "x_over_f_m_per_n"],
        &rows,
    )?;
    Ok(())
}

/// The largest force first: `n - 1, ..., 0` for sweeps listed by rising level.
pub(super) fn by_level(n: usize) -> Vec<usize> {
    (0..n).rev().collect()
}

/// Panel (b): the envelopes.
pub(super) fn envelope_panel(
    out: &Output,
    s: &mut Section,
    name: &str,
    sweeps: &[Sweep],
) -> Result<()> {
    let fig = envelope_figure(sweeps);
    out.figure(s, name, &fig)?;
    out.csv(s, name, ENVELOPE_HEADER, &envelope_rows(sweeps))?;
    Ok(())
}

/// The CSV header of an envelope panel.
pub(super) const ENVELOPE_HEADER: &[&str] = &["curve", "frequency_hz", "envelope_m_per_n"];

/// The envelope figure, for a panel that adds to it.
pub(super) fn envelope_figure(sweeps: &[Sweep]) -> Figure {
    let mut fig = figure("envelope of x/F_d (m/N)");
    for (i, sw) in sweeps.iter().enumerate() {
        let (f, e) = &sw.envelope;
        fig.add(
            Line::new(f, e)
                .colour(colour(i))
                .width(1.5)
                .label(&sw.label),
        );
    }
    fig
}

/// The CSV rows of the envelopes.
pub(super) fn envelope_rows(sweeps: &[Sweep]) -> Vec<Vec<Cell>> {
    rows(sweeps, |sw| &sw.envelope)
}

pub(super) fn colour(i: usize) -> Rgb {
    CYCLE[i % CYCLE.len()]
}

fn rows(sweeps: &[Sweep], curve: impl Fn(&Sweep) -> &(Vec<f64>, Vec<f64>)) -> Vec<Vec<Cell>> {
    sweeps
        .iter()
        .flat_map(|sw| {
            let (f, y) = curve(sw);
            f.iter()
                .zip(y)
                .map(|(&f, &y)| row![sw.label.as_str(), f, y])
                .collect::<Vec<_>>()
        })
        .collect()
}

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 10: LPPF sweeps at 4 to 16.5 mN (test bed)",
        "\"Figure 10 (a) plots the time history of the tip displacement normalised to the \
         level of the excitation force which is varied from 4 to 16.5 mN, while Figure 10 (b) \
         depicts the envelope of the normalised response\"; \"the LPPF controller is only \
         effective for weakly nonlinear systems. In addition, a jump phenomenon associated \
         with positive cubic springs is experimentally observed which indicates the existence \
         of the fold bifurcations\" (Figure 4(b), 5(a): the second peak grows and bends to \
         the right with δ).",
    );
    s.found.push(settings());
    let tuning = Tuning::optimal(ControllerKind::Lppf);
    let forces = [4e-3, 8e-3, 12e-3, 16.5e-3];
    let jobs: Vec<_> = forces
        .iter()
        .map(|&f| (tuning, f, level_label(f)))
        .collect();
    let sweeps = sweeps(&jobs)?;
    for sw in &sweeps {
        s.found.push(sw.describe());
    }
    s.found.push(equal_peaks("LPPF", &forces, &sweeps));
    s.found.push(folds(16.5e-3)?);
    history_panel(out, &mut s, "fig10a", &sweeps, &by_level(sweeps.len()))?;
    envelope_panel(out, &mut s, "fig10b", &sweeps)?;
    Ok(s)
}

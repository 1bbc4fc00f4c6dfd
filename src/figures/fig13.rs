//! Figure 13: the optimal NPPF on the virtual test bed at 8 to 27 mN: (a) the sweeps'
//! `x/F_d` against the instantaneous frequency, (b) their envelopes, and (c) fixed-frequency
//! sine excitation at 27 mN from 9.7 to 10.2 Hz, where the response is quasi-periodic
//! (side lines that are no multiple of the forcing) until it drops at 10.2 Hz.

use anyhow::{Context, Result};
use nppf_plot::{Figure, Line, CYCLE};
use nppf_testbed::sine::SineOptions;
use nppf_testbed::{ControllerKind, Tuning};

use super::fig08::{bed, legend_entry, SENSOR_NOISE};
use super::fig10::{
    by_level, envelope_panel, equal_peaks, history_panel, level_label, settings, sweeps,
};
use super::{Output, Section};
use crate::plots::min_max;
use nppf_api::row;

/// The sweep levels of panels (a) and (b) (N).
const LEVELS: [f64; 6] = [8e-3, 12e-3, 16.5e-3, 20e-3, 23e-3, 27e-3];
/// Panel (c): the level (N) and the excitation frequencies (Hz).
const SINE_FORCE: f64 = 27e-3;
const SINE_HZ: [f64; 6] = [9.7, 9.8, 9.9, 10.0, 10.1, 10.2];
/// The last `WINDOW` seconds of each 100 s run are drawn, over `WIDTH_HZ` of the
/// frequency axis centred on the excitation frequency.
const WINDOW: f64 = 6.0;
const WIDTH_HZ: f64 = 0.08;
/// A line further than this from every multiple of the forcing is another frequency (Hz).
const OFF_HARMONIC_HZ: f64 = 0.02;

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 13: optimal NPPF at 8 to 27 mN, and sine excitation at 27 mN (test bed)",
        "\"the control performance with the NPPF controller is maintained for a larger range \
         of excitation force amplitudes compared to the LPPF controller. However, when the \
         disturbance was increased to 27 mN, the response of the system is modulated around \
         10 Hz\"; with sine excitation at 27 mN from 9.7 to 10.2 Hz \"the system response \
         below 10.1 Hz exhibits more than one frequency component ... a clear sign of the \
         quasiperiodic oscillations. At 10.2 Hz, the maximum amplitude of the system response \
         suddenly decreases and the quasiperiodic motion disappears\"; the sweep follows the \
         main curve to the first Neimark-Sacker point near 9.7 Hz, is quasi-periodic between \
         9.7 and 10.1 Hz and then jumps down (Figure 5(b), δ = 0.008).",
    );
    s.found.push(settings());
    let tuning = Tuning::optimal(ControllerKind::Nppf);
    let jobs: Vec<_> = LEVELS
        .iter()
        .map(|&f| (tuning, f, level_label(f)))
        .collect();
    let sweeps = sweeps(&jobs)?;
    for sw in &sweeps {
        s.found.push(sw.describe());
    }
    s.found.push(format!(
        "{} (compare the LPPF's in Figure 10)",
        equal_peaks("NPPF", &LEVELS, &sweeps)
    ));
    history_panel(out, &mut s, "fig13a", &sweeps, &by_level(sweeps.len()))?;
    envelope_panel(out, &mut s, "fig13b", &sweeps)?;
    drop(sweeps);
    sine_panel(out, &mut s, &tuning)?;
    Ok(s)
}

/// Panel (c): one 100 s sine run from rest per frequency, the last seconds of each drawn
/// side by side on the frequency axis, coloured by whether its spectrum has lines that are
/// no multiple of the forcing.
fn sine_panel(out: &Output, s: &mut Section, tuning: &Tuning) -> Result<()> {
    let bed = bed(tuning)?;
    let options = SineOptions {
        force: SINE_FORCE,
        ..SineOptions::default()
    };
    s.found.push(format!(
        "(c): sine {} mN from rest for {} s at each frequency, the first {} s left out of the \
         analysis; dominant lines of x above {} % of the largest (Hann window); the last \
         {WINDOW} s drawn, {WIDTH_HZ} Hz wide on the axis; sensor noise {} µm RMS",
        SINE_FORCE * 1e3,
        options.duration,
        options.settle,
        100.0 * options.relative_threshold,
        SENSOR_NOISE * 1e6
    ));
    let mut fig = Figure::new()
        .x_label(format!(
            "excitation frequency (Hz); each trace: the last {WINDOW} s of x/F_d"
        ))
        .y_label("x/F_d (m/N)")
        .x_range(SINE_HZ[0] - WIDTH_HZ, SINE_HZ[SINE_HZ.len() - 1] + WIDTH_HZ);
    let mut rows = Vec::new();
    let mut maxima = Vec::new();
    let mut classes = [false; 2];
    for hz in SINE_HZ {
        let r = bed
            .sine(
                &SineOptions {
                    frequency_hz: hz,
                    ..options
                },
                |_| {},
            )
            .with_context(|| format!("sine at {hz} Hz"))?;
        let sum = &r.summary;
        let others: Vec<(f64, f64)> = sum
            .frequencies_hz
            .iter()
            .zip(&sum.amplitudes)
            .filter(|(g, _)| {
                let k = (*g / hz).round();
                (*g - k * hz).abs() > OFF_HARMONIC_HZ
            })
            .map(|(g, a)| (*g, *a))
            .collect();
        let quasi = !others.is_empty();
        classes[quasi as usize] = true;
        let lines: Vec<String> = sum
            .frequencies_hz
            .iter()
            .zip(&sum.amplitudes)
            .map(|(g, a)| format!("{g:.3} Hz ({:.1} µm)", a * 1e6))
            .collect();
        s.found.push(format!(
            "(c) {hz} Hz: max |x|/F_d = {:.4} m/N; lines {}; {}",
            sum.max_normalised,
            lines.join(", "),
            if quasi {
                let list: Vec<String> = others.iter().map(|(g, _)| format!("{g:.3}")).collect();
                format!(
                    "not multiples of the forcing: {} Hz (quasi-periodic; modulation {:.3} Hz)",
                    list.join(", "),
                    (others[0].0 - hz).abs()
                )
            } else {
                "every line a multiple of the forcing (periodic)".into()
            }
        ));
        maxima.push((hz, sum.max_normalised, quasi));
        // The window: the last WINDOW seconds, mapped onto the frequency axis.
        let fs = r.signals.sample_rate;
        let n = r.signals.len();
        let first = n.saturating_sub((WINDOW * fs).round() as usize);
        let t: Vec<f64> = (first..n).map(|k| r.signals.time(k)).collect();
        let x: Vec<f64> = r.signals.displacement[first..]
            .iter()
            .map(|x| x / SINE_FORCE)
            .collect();
        // One bucket per forcing period: its crest and trough, the band the motion fills.
        let (t, x) = min_max(&t, &x, (WINDOW * hz).round() as usize);
        let t0 = r.signals.time(first);
        let axis: Vec<f64> = t
            .iter()
            .map(|t| hz + ((t - t0) / WINDOW - 0.5) * WIDTH_HZ)
            .collect();
        fig.add(
            Line::new(&axis, &x)
                .colour(CYCLE[quasi as usize])
                .width(0.7),
        );
        rows.extend(
            t.iter()
                .zip(&x)
                .zip(&axis)
                .map(|((&t, &x), &a)| row![hz, t, x, a, quasi]),
        );
    }
    for (quasi, label) in [
        (false, "one frequency (periodic)"),
        (true, "more than one frequency (quasi-periodic)"),
    ] {
        if classes[quasi as usize] {
            fig.add(legend_entry(
                SINE_HZ[0] - WIDTH_HZ,
                CYCLE[quasi as usize],
                3.0,
                label,
            ));
        }
    }
    let quasi: Vec<f64> = maxima.iter().filter(|m| m.2).map(|m| m.0).collect();
    s.found.push(match (quasi.first(), quasi.last()) {
        (Some(a), Some(b)) => format!(
            "(c) quasi-periodic from {a} to {b} Hz; largest max |x|/F_d {:.4} m/N; at {} Hz {:.4} m/N",
            maxima.iter().fold(0.0f64, |m, v| m.max(v.1)),
            SINE_HZ[SINE_HZ.len() - 1],
            maxima.last().map_or(f64::NAN, |m| m.1)
        ),
        _ => "(c) no quasi-periodic response found".into(),
    });
    out.figure(s, "fig13c", &fig)?;
    out.csv(
        s,
        "fig13c",
        &[
            "excitation_hz",
            "time_s",
            "x_over_f_m_per_n",
            "plot_axis_hz",
            "quasi_periodic",
        ],
        &rows,
    )?;
    Ok(())
}

//! Figure 5: LPPF and NPPF for δ from 0.0001 to 0.008 (g = 0.05) by harmonic balance, the
//! quasi-periodic responses between the Neimark-Sacker points by time integration, and the
//! quasi-periodic time series at Ω = 1.16.

use anyhow::Result;
use nppf_engine::time::{
    omega_steps, steady_state, stepped_sweep, Classification, SteadyStateOptions,
};
use nppf_plot::{Figure, Line, CYCLE};
use nppf_ppf::system::{normalised_system, Control};

use nppf_ppf::isola::isolas;

use super::{
    branch_rows, describe_bifurcations, describe_peaks, options, paper_params, peak_gap, solve,
    Output, Section,
};
use crate::plots::FrfPlot;
use nppf_api::row;

/// A range wide enough for the merged branch's resonance near Ω = 2 at δ = 0.008.
const RANGE: [f64; 2] = [0.6, 2.4];
const DELTAS: [f64; 5] = [0.0001, 0.0008, 0.003, 0.005, 0.008];

fn panel(out: &Output, s: &mut Section, control: Control, name: &str, with_qp: bool) -> Result<()> {
    let mut plot = FrfPlot::new("Ω", "|y₁|");
    let mut rows = Vec::new();
    for delta in DELTAS {
        let beta = if control == Control::Nppf { 1.0 } else { 0.0 };
        let p = paper_params(delta, beta);
        let r = solve(&p, control, RANGE)?;
        plot.add_response(&r.response, |x| r.y1(x), &format!("δ = {delta}"));
        rows.extend(r.rows(&row!["main branch", delta]));
        for iso in isolas(&p, control, &options(RANGE), &r.response, 60)? {
            let (lo, hi) = iso
                .points()
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), q| {
                    (a.min(q.omega), b.max(q.omega))
                });
            let top = iso.points().iter().map(|q| r.y1(&q.x)).fold(0.0, f64::max);
            plot.add_companion(&iso, |x| r.y1(x), &format!("isola, δ = {delta}"));
            rows.extend(branch_rows(&iso, |x| r.y1(x), &row!["isola", delta]));
            s.found.push(format!(
                "δ = {delta}: an isola (found from the one-term polynomial, continued to a closed curve) over Ω = {lo:.3}…{hi:.3}, \
                 |y₁| up to {top:.2}, not reached by continuation from the main branch; its bifurcations: {}",
                iso.bifurcations
                    .iter()
                    .map(|b| format!("{} at Ω = {:.4}", b.kind.name().replace('_', "-"), b.omega))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let (w, m) = r.max();
        s.found.push(format!(
            "δ = {delta}: peaks {}; largest |y₁| = {m:.3} at Ω = {w:.4}; peak gap {}; bifurcations: {}",
            describe_peaks(&r),
            peak_gap(&r).map_or("-".into(), |g| format!("{:.1} %", 100.0 * g)),
            describe_bifurcations(&r)
        ));
    }
    if with_qp {
        let (omega, max) = quasi_periodic_maxima(s)?;
        plot.add_quasi_periodic(&omega, &max);
        rows.extend(
            omega
                .iter()
                .zip(&max)
                .map(|(&w, &m)| row!["quasi-periodic (time integration)", 0.008, w, m, false]),
        );
    }
    out.figure(s, name, &plot.finish())?;
    out.csv(
        s,
        name,
        &["curve", "delta", "omega", "max_y1", "stable"],
        &rows,
    )?;
    Ok(())
}

/// A stepped sweep up through the Neimark-Sacker interval of the δ = 0.008 NPPF, each step
/// from the previous state: the maxima of the responses classified quasi-periodic.
fn quasi_periodic_maxima(s: &mut Section) -> Result<(Vec<f64>, Vec<f64>)> {
    let sys = normalised_system(&paper_params(0.008, 1.0), Control::Nppf)?;
    let omegas = omega_steps(1.10, 1.40, 0.01)?;
    let options = SteadyStateOptions {
        keep_time_series: false,
        ..Default::default()
    };
    let states = stepped_sweep(&sys, &omegas, &[0.0; 4], &options, |_| {})?;
    let qp: Vec<_> = states
        .iter()
        .filter(|st| st.classification == Classification::QuasiPeriodic)
        .collect();
    let omega: Vec<f64> = qp.iter().map(|st| st.omega).collect();
    let max: Vec<f64> = qp.iter().map(|st| st.max_abs[0]).collect();
    s.found.push(match (omega.first(), omega.last()) {
        (Some(a), Some(b)) => format!(
            "stepped sweep up (time integration, from rest at Ω = 1.10): quasi-periodic from Ω = {a:.2} to {b:.2} \
             (max |y₁| up to {:.3}), then back on a periodic branch",
            max.iter().fold(0.0f64, |m, v| m.max(*v))
        ),
        _ => "stepped sweep up: no quasi-periodic response found".into(),
    });
    Ok((omega, max))
}

pub fn run_a(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 5(a): LPPF for δ from 0.0001 to 0.008",
        "below δ = 0.0008 the peaks stay equal; at 0.003 a visible difference; above 0.005 \
         the controller is completely detuned, the second resonance much greater; between \
         0.003 and 0.005 the second resonance shifts suddenly, as an isola merges with the \
         main curve.",
    );
    panel(out, &mut s, Control::Lppf, "fig05a", false)?;
    Ok(s)
}

pub fn run_b(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 5(b): NPPF for δ from 0.0001 to 0.008",
        "the NPPF compensates the detuning until δ reaches 0.005; at 0.008 the isola merges \
         with the main curve, and a pair of Neimark-Sacker bifurcations bounds a branch of \
         quasi-periodic solutions (computed by time integration, maximum plotted) that breaks \
         near the first fold.",
    );
    panel(out, &mut s, Control::Nppf, "fig05b", true)?;
    Ok(s)
}

pub fn run_c(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 5(c): quasi-periodic motion at Ω = 1.16",
        "NPPF, g = 0.05, δ = 0.008, Ω = 1.16: a quasi-periodic time series; the resonance peak \
         is amplified.",
    );
    let sys = normalised_system(&paper_params(0.008, 1.0), Control::Nppf)?;
    let st = steady_state(&sys, 1.16, &[0.0; 4], &SteadyStateOptions::default())?;
    let t0 = st.time.first().copied().unwrap_or(0.0);
    let t: Vec<f64> = st.time.iter().map(|t| t - t0).collect();
    let mut fig = Figure::new().x_label("τ − τ₀").y_label("y₁");
    fig.add(
        Line::new(&t, &st.displacements[0])
            .colour(CYCLE[0])
            .width(1.0),
    );
    out.figure(&mut s, "fig05c", &fig)?;
    let rows: Vec<_> = t
        .iter()
        .zip(&st.displacements[0])
        .zip(&st.displacements[1])
        .map(|((&t, &a), &b)| row![t, a, b])
        .collect();
    out.csv(&mut s, "fig05c", &["tau", "y1", "y2"], &rows)?;
    let lines: Vec<String> = st
        .dominant_frequencies
        .iter()
        .take(5)
        .map(|p| format!("{:.4}", p.angular()))
        .collect();
    s.found.push(format!(
        "classified {} after {} forcing periods (Poincaré spread {:.3}); max |y₁| = {:.3} over {} periods; \
         dominant frequencies {} (the forcing 1.16 and side lines: a second, incommensurate frequency)",
        st.classification.label(),
        st.transient_periods,
        st.evidence.spread,
        st.max_abs[0],
        st.section.len().saturating_sub(1),
        lines.join(", ")
    ));
    Ok(s)
}

/// The smallest δ on a grid at which the two highest peaks differ by more than 5 %.
pub fn detuning_delta(control: Control) -> Result<Option<f64>> {
    let beta = if control == Control::Nppf { 1.0 } else { 0.0 };
    for i in 1..=40 {
        let delta = 0.0002 * i as f64;
        let r = solve(&paper_params(delta, beta), control, RANGE)?;
        let peaks: Vec<f64> = r.peaks.iter().map(|p| p.amplitude).collect();
        // The design's criterion: a resonance beyond the range counts as unequal too.
        if !nppf_ppf::performance::equal_peaks(&peaks, r.max().1) {
            return Ok(Some(delta));
        }
    }
    Ok(None)
}

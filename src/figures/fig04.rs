//! Figure 4: the NPPF on the Duffing oscillator by harmonic balance (g = 0.05, δ = 0.003):
//! (a) β/β_opt from 1/4 to 4, (b) the optimal NPPF against the optimal LPPF.

use anyhow::Result;
use nppf_ppf::system::Control;
use nppf_ppf::tuning::nppf::beta_opt_exact;

use super::{
    describe_bifurcations, describe_peaks, paper_params, peak_gap, solve, Output, Section,
};
use crate::plots::FrfPlot;
use nppf_api::row;

const RANGE: [f64; 2] = [0.6, 1.5];

pub fn run_a(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 4(a): NPPF for different β",
        "g = 0.05, μ and α optimal, δ = 0.003, β/β_opt = 1/4, 1/2, 1, 2, 4: the first peak \
         rises with β and the second falls; equal peaks at β_opt (eq. 37); a pair of fold \
         bifurcations for β/β_opt = 4.",
    );
    let mut plot = FrfPlot::new("Ω", "|y₁|");
    let mut rows = Vec::new();
    for (ratio, label) in [
        (0.25, "1/4"),
        (0.5, "1/2"),
        (1.0, "1"),
        (2.0, "2"),
        (4.0, "4"),
    ] {
        let r = solve(&paper_params(0.003, ratio), Control::Nppf, RANGE)?;
        plot.add_response(&r.response, |x| r.y1(x), &format!("β/β_opt = {label}"));
        rows.extend(r.rows(&row![format!("β/β_opt = {label}"), ratio]));
        s.found.push(format!(
            "β/β_opt = {label}: peaks {}; peak gap {}; bifurcations: {}",
            describe_peaks(&r),
            peak_gap(&r).map_or("-".into(), |g| format!("{:.2} %", 100.0 * g)),
            describe_bifurcations(&r)
        ));
    }
    out.figure(&mut s, "fig04a", &plot.finish())?;
    out.csv(
        &mut s,
        "fig04a",
        &["curve", "beta_ratio", "omega", "max_y1", "stable"],
        &rows,
    )?;
    Ok(s)
}

pub fn run_b(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 4(b): optimal NPPF against optimal LPPF",
        "g = 0.05, δ = 0.003: the LPPF is detuned, with the hardening of the second peak; the \
         NPPF keeps the two peaks approximately equal.",
    );
    let mut plot = FrfPlot::new("Ω", "|y₁|");
    let mut rows = Vec::new();
    let mut exact = paper_params(0.003, 1.0);
    exact.beta = beta_opt_exact(exact.g)?;
    let cases = [
        ("LPPF", paper_params(0.003, 0.0), Control::Lppf),
        (
            "NPPF, β from eq. (37)",
            paper_params(0.003, 1.0),
            Control::Nppf,
        ),
        ("NPPF, β from eq. (36)", exact, Control::Nppf),
    ];
    for (label, p, control) in cases {
        let r = solve(&p, control, RANGE)?;
        plot.add_response(&r.response, |x| r.y1(x), label);
        let beta = if control == Control::Nppf {
            p.beta
        } else {
            0.0
        };
        rows.extend(r.rows(&row![label, beta]));
        s.found.push(format!(
            "{label} (β = {:.5}): peaks {}; peak gap {}; bifurcations: {}",
            if control == Control::Nppf {
                p.beta
            } else {
                0.0
            },
            describe_peaks(&r),
            peak_gap(&r).map_or("-".into(), |g| format!("{:.2} %", 100.0 * g)),
            describe_bifurcations(&r)
        ));
    }
    out.figure(&mut s, "fig04b", &plot.finish())?;
    out.csv(
        &mut s,
        "fig04b",
        &["curve", "beta", "omega", "max_y1", "stable"],
        &rows,
    )?;
    Ok(s)
}

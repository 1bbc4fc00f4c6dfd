//! Figures beyond the paper (issue 7): the folds of the LPPF and NPPF in the (Ω, δ) plane,
//! with the isola's birth and merge; the largest response against δ for each rule for β,
//! including β optimised for each δ; and the β at which the isola splits off and dies, for
//! each δ.

use anyhow::Result;
use nppf_engine::frf::FrfOptions;
use nppf_plot::{Dash, Figure, Line, Marker, Markers, Scale, CYCLE};

use crate::plots::add_loci;
use nppf_ppf::loci::{equal_peak_bandwidth, loci, CriticalKind, Parameter};
use nppf_ppf::system::Control;
use nppf_ppf::tuning::forcing::{optimal_beta_search, worst_response, Objective};
use nppf_ppf::tuning::nppf::{beta_opt_exact, beta_opt_series};

use super::{options, paper_params, Output, Section};
use nppf_api::row;
use nppf_api::text::num;

const RANGE: [f64; 2] = [0.6, 2.4];

fn deltas() -> Vec<f64> {
    (1..=20).map(|i| 0.0005 * i as f64).collect()
}

pub fn run_loci(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Beyond the paper: fold loci and the isola",
        "(not in the paper) section 2.4 explains the LPPF's sudden detuning between δ = 0.003 and 0.005 by an \
         isola merging with the main curve, and says the NPPF delays the merge; here the folds of the main \
         branch and of the isolas are continued in (Ω, δ) (minimally augmented fold condition), and the \
         isola's birth and merge located as extrema of δ along them.",
    );
    let opts = options(RANGE);
    let mut fig = Figure::new().x_label("Ω").y_label("δ");
    let mut rows = Vec::new();
    let g = 0.05;
    let cases = [
        ("LPPF", paper_params(0.0, 0.0), Control::Lppf),
        ("NPPF, eq. (37)", paper_params(0.0, 1.0), Control::Nppf),
        (
            "NPPF, root of (36)",
            {
                let mut p = paper_params(0.0, 1.0);
                p.beta = beta_opt_exact(g)?;
                p
            },
            Control::Nppf,
        ),
    ];
    let computed = super::fig08::in_parallel(&cases, |(_, p, control)| {
        let l = loci(p, *control, &opts, Parameter::Delta, &deltas())?;
        let bw = equal_peak_bandwidth(p, *control, &opts, &deltas(), l.isola_merge)?;
        Ok((l, bw))
    })?;
    for (i, ((label, _, _), (l, bw))) in cases.into_iter().zip(computed).enumerate() {
        if i < 2 {
            add_loci(&mut fig, &l, CYCLE[i], &format!(", {label}"));
        }
        rows.extend(
            l.fold_locus
                .iter()
                .map(|f| row![label, f.curve as f64, f.omega, f.parameter, f.amplitude]),
        );
        let last = *deltas().last().unwrap_or(&0.0);
        let show =
            |v: Option<f64>| v.map_or(format!("none up to {}", num(last)), |d| format!("{d:.6}"));
        // `equal_peak_bandwidth`: None when even the smallest δ of the grid fails, the
        // grid's end when every δ passes.
        let equal = match bw {
            None => format!("not even at δ = {}", num(deltas()[0])),
            Some(d) if d >= last => format!("up to at least δ = {} (the grid's end)", num(last)),
            Some(d) => format!("up to δ = {d:.6}"),
        };
        let critical: Vec<String> = l
            .critical
            .iter()
            .map(|c| {
                format!(
                    "{} at δ = {:.6}, Ω = {:.4}",
                    c.kind.name(),
                    c.point.parameter,
                    c.point.omega
                )
            })
            .collect();
        s.found.push(format!(
            "{label}: isola born at δ = {}, merges with the main branch at δ = {}; equal peaks (2 %) {equal}; \
             extrema of δ on the fold loci: {}",
            show(l.isola_birth),
            show(l.isola_merge),
            critical.join("; ")
        ));
    }
    out.figure(&mut s, "beyond_fold_loci", &fig)?;
    out.csv(
        &mut s,
        "beyond_fold_loci",
        &["controller", "curve", "omega", "delta", "amplitude"],
        &rows,
    )?;
    Ok(s)
}

pub fn run_peaks(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Beyond the paper: the largest response against δ, β optimised for each δ",
        "(not in the paper) \"it is foreseen that this bandwidth can be further extended if β is assumed to be \
         also dependent on δ\": max |y₁| over Ω (isolas included) for the LPPF, the NPPF with eq. (37), with the \
         root of (36), and with β minimising it at each δ.",
    );
    let g = 0.05;
    let opts: FrfOptions = FrfOptions {
        skip_stability: true,
        ..options(RANGE)
    };
    let (series, exact) = (beta_opt_series(g), beta_opt_exact(g)?);
    let grid: Vec<f64> = (0..=10).map(|i| 0.001 * i as f64).collect();
    let mut curves: [Vec<f64>; 4] = Default::default();
    let mut betas = Vec::new();
    let mut rows = Vec::new();
    let mut at_bound = false;
    // Each δ is independent: in parallel, collected in order.
    let found = super::fig08::in_parallel(&grid, |&delta| {
        let lppf = worst_response(&paper_params(delta, 0.0), &opts)?;
        // The rules are evaluated with every isola the search followed in β.
        let found = optimal_beta_search(
            &paper_params(delta, 1.0),
            &opts,
            4.0 * exact,
            &[series, exact],
            Objective::Worst,
            |_| {},
        )?;
        Ok((lppf, found))
    })?;
    for (&delta, (lppf, found)) in grid.iter().zip(found) {
        let (s37, s36, b, best) = (found.at_rules[0], found.at_rules[1], found.beta, found.peak);
        at_bound |= found.at_bound;
        for (c, v) in curves.iter_mut().zip([lppf, s37, s36, best]) {
            c.push(v);
        }
        betas.push(b);
        rows.push(row![delta, lppf, s37, s36, best, b]);
    }
    let mut fig = Figure::new().x_label("δ").y_label("max over Ω of max |y₁|");
    for (i, (c, label)) in curves
        .iter()
        .zip([
            "LPPF",
            "NPPF, eq. (37)",
            "NPPF, root of (36)",
            "NPPF, β optimised for each δ",
        ])
        .enumerate()
    {
        // The rules' curves coincide over much of the range: each drawn differently
        // (the wide ones first, the thin and dotted on top) and marked at the grid points.
        let (width, dash, marker) = [
            (2.6, Dash::Solid, Marker::Square),
            (2.0, Dash::Dashed, Marker::Circle),
            (1.4, Dash::Dotted, Marker::TriangleUp),
            (1.0, Dash::Solid, Marker::Cross),
        ][i];
        fig.add(
            Line::new(&grid, c)
                .colour(CYCLE[i])
                .width(width)
                .dash(dash)
                .label(label),
        );
        fig.add(Markers::new(&grid, c, marker).colour(CYCLE[i]).size(5.0));
    }
    out.figure(&mut s, "beyond_peak_vs_delta", &fig)?;
    out.csv(
        &mut s,
        "beyond_peak_vs_delta",
        &[
            "delta",
            "lppf",
            "nppf_eq37",
            "nppf_eq36",
            "nppf_optimal",
            "beta_optimal",
        ],
        &rows,
    )?;
    for (i, &delta) in grid.iter().enumerate() {
        s.found.push(format!(
            "δ = {delta:.3}: LPPF {:.3}, eq. (37) {:.3}, root of (36) {:.3}, optimal β = {:.4} gives {:.3} ({:.1} % below eq. 37)",
            curves[0][i],
            curves[1][i],
            curves[2][i],
            betas[i],
            curves[3][i],
            100.0 * (1.0 - curves[3][i] / curves[1][i])
        ));
    }
    s.found.push(format!(
        "β searched from [0, {:.4}] (4 × the root of 36), the range doubled while the best value lay at its end{}; \
         H = 5; isolas included (40 probes, and every isola met followed in β); the LPPF's isolas by the probes \
         alone, which miss the narrow isola just after its birth (δ = 0.002523 to about 0.0026)",
        4.0 * exact,
        if at_bound { " (the optimum lay at the last bound at some δ)" } else { "" }
    ));
    Ok(s)
}

/// The NPPF's isola in the (δ, β) plane: for each δ, the loci continued in (Ω, β) give
/// the β above which the isola detaches from the main branch (split) and the β above
/// which it no longer exists (death), beside eq. (37).
pub fn run_regimes(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Beyond the paper: where the NPPF's isola is, in (δ, β)",
        "(not in the paper) for each δ, the fold loci continued in (Ω, β) at fixed δ locate the β at which the \
         isola splits off the main branch (above it, a response from rest stays on the low main branch) and the \
         β at which the isola dies (above it, no large periodic response exists at all).",
    );
    let opts = options(RANGE);
    let series = beta_opt_series(0.05);
    let deltas = [
        0.0026, 0.0028, 0.003, 0.0035, 0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.01,
    ];
    let grid: Vec<f64> = (0..16).map(|i| 2.2 * i as f64 / 15.0).collect();
    let found = super::fig08::in_parallel(&deltas, |&delta| {
        let l = loci(
            &paper_params(delta, 1.0),
            Control::Nppf,
            &opts,
            Parameter::Beta,
            &grid,
        )?;
        let first = |kind: CriticalKind| {
            l.critical
                .iter()
                .find(|c| c.kind == kind)
                .map(|c| c.point.parameter)
        };
        Ok((first(CriticalKind::Split), first(CriticalKind::IsolaDeath)))
    })?;
    let mut fig = Figure::new()
        .x_label("δ")
        .y_label("β")
        .y_scale(Scale::Log10);
    let mut rows = Vec::new();
    for (i, (pick, label)) in [
        (0usize, "isola splits off the main branch above"),
        (1, "isola dies above"),
    ]
    .into_iter()
    .enumerate()
    {
        let (d, b): (Vec<f64>, Vec<f64>) = deltas
            .iter()
            .zip(&found)
            .filter_map(|(&d, f)| if pick == 0 { f.0 } else { f.1 }.map(|b| (d, b)))
            .unzip();
        fig.add(Line::new(&d, &b).colour(CYCLE[i]).label(label));
        fig.add(
            Markers::new(&d, &b, Marker::Circle)
                .colour(CYCLE[i])
                .size(5.0),
        );
    }
    fig.add(
        Line::new(&[deltas[0], 0.01], &[series, series])
            .colour(CYCLE[2])
            .dash(Dash::Dashed)
            .label("eq. (37)"),
    );
    for (&delta, (split, death)) in deltas.iter().zip(&found) {
        let show = |v: &Option<f64>| v.map_or("none".into(), |b| format!("{b:.5}"));
        rows.push(row![delta, *split, *death]);
        s.found.push(format!(
            "δ = {delta}: the isola splits off above β = {}, dies above β = {} (eq. 37: {series:.4})",
            show(split),
            show(death)
        ));
    }
    s.found.push(
        "β grid 0 to 2.2 (16 values) seeding the loci; \"none\": no such point in that range (below δ = 0.003118 \
         the LPPF's isola is already detached at β = 0; below 0.002523 there is none)"
            .into(),
    );
    out.figure(&mut s, "beyond_beta_regimes", &fig)?;
    s.csv_notes.push(
        "`beta_split` or `beta_death` is empty where there is no such point for β in 0…2.2".into(),
    );
    out.csv(
        &mut s,
        "beyond_beta_regimes",
        &["delta", "beta_split", "beta_death"],
        &rows,
    )?;
    Ok(s)
}

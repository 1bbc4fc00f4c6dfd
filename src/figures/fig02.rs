//! Figure 2: the receptance eq. (8) for α/α_opt = 0, 1/4, 1, 4, ∞ (μ = 1, g = 0.2): every
//! curve passes through the two fixed points, eq. (9)-(10).

use anyhow::Result;
use nppf_plot::{Figure, Line, Marker, Markers, Scale, CYCLE};
use nppf_ppf::tuning::lppf::{alpha_opt, fixed_points, Lppf};

use super::{Output, Section};
use nppf_api::row;

/// |y1| of eq. (8); `alpha = ∞` is its limit `1 / |1 − Ω²|` (the controller locked).
pub fn modulus(mu: f64, alpha: f64, g: f64, omega: f64) -> f64 {
    if alpha.is_infinite() {
        1.0 / (1.0 - omega * omega).abs()
    } else {
        Lppf { mu, alpha, g }.modulus(omega)
    }
}

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 2: receptance for different controller damping ratios",
        "|y₁| against Ω for α/α_opt = 0, 1/4, 1, 4 and ∞ with μ = 1 and g = 0.2: all curves \
         intersect at two frequencies (the fixed points), and only the optimal damping makes \
         the fixed points the maxima; the controller softens the system at low frequency.",
    );
    let (g, mu) = (0.2, 1.0);
    let a_opt = alpha_opt(g);
    let omega: Vec<f64> = (0..=2000).map(|i| 0.5 + 1.0 * i as f64 / 2000.0).collect();
    let ratios = [
        (0.0, "0"),
        (0.25, "1/4"),
        (1.0, "1"),
        (4.0, "4"),
        (f64::INFINITY, "∞"),
    ];
    let mut fig = Figure::new()
        .x_label("Ω")
        .y_label("|y₁|")
        .y_scale(Scale::Log10)
        .y_range(0.3, 100.0);
    let mut rows = Vec::new();
    for (i, (r, label)) in ratios.iter().enumerate() {
        let y: Vec<f64> = omega
            .iter()
            .map(|&w| modulus(mu, r * a_opt, g, w))
            .collect();
        let curve = format!("α/α_opt = {label}");
        let ratio = r.is_finite().then_some(*r);
        rows.extend(
            omega
                .iter()
                .zip(&y)
                .map(|(&w, &v)| row![curve.as_str(), ratio, w, v.is_finite().then_some(v)]),
        );
        fig.add(
            Line::new(&omega, &y)
                .label(format!("α/α_opt = {label}"))
                .colour(CYCLE[i]),
        );
    }
    let (f1, f2) = fixed_points(mu, g);
    let at = |w: f64| modulus(mu, 0.0, g, w);
    fig.add(
        Markers::new(&[f1, f2], &[at(f1), at(f2)], Marker::Circle)
            .label("fixed points, eq. (9)-(10)"),
    );
    out.figure(&mut s, "fig02", &fig)?;
    out.csv(
        &mut s,
        "fig02",
        &["curve", "alpha_ratio", "omega", "y1"],
        &rows,
    )?;
    s.csv_notes.push(
        "`alpha_ratio` is empty for α/α_opt = ∞ (the controller locked), and `y1` is empty where that \
         undamped curve is unbounded (Ω = 1)"
            .into(),
    );
    // The invariance the figure shows: |y1| at the fixed points for every finite damping.
    let spread = |w: f64| {
        let v: Vec<f64> = [0.0, 0.25, 1.0, 4.0, 100.0]
            .iter()
            .map(|r| modulus(mu, r * a_opt, g, w))
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        (hi - lo) / lo
    };
    s.found.push(format!(
        "fixed points Ω_f1 = {f1:.5}, Ω_f2 = {f2:.5} (eq. 9-10), where |y₁| = {:.5} and {:.5}; over α/α_opt = 0…100 \
         |y₁| there varies by {:.1e} and {:.1e} (relative): the curves do cross there",
        at(f1),
        at(f2),
        spread(f1),
        spread(f2)
    ));
    s.found.push(format!(
        "α_opt = {a_opt:.5} (eq. 14); μ = 1 equalises the fixed points: {:.5} vs {:.5} (eq. 15 gives sqrt(2/g) = {:.5} for the fixed-point value with α = 0)",
        at(f1),
        at(f2),
        (2.0f64 / g).sqrt()
    ));
    let static_gain = modulus(mu, a_opt, g, 0.0);
    s.found.push(format!(
        "softening: at Ω → 0, |y₁| = μ²/(μ² − g) = {static_gain:.4} > 1 with the controller, 1 with α = ∞"
    ));
    Ok(s)
}

//! Figure 3: the receptance eq. (8) for g = 0, 0.01, 0.05, 0.5 with μ and α optimal
//! (eq. 11, 14): the peaks fall with the gain as eq. (15) says.

use anyhow::Result;
use nppf_plot::{Figure, Line, Scale, CYCLE};
use nppf_ppf::tuning::lppf::{alpha_opt, peak_bound, Lppf, MU_OPT};
use nppf_ppf::tuning::minimax::{max_response, minimax};

use super::{Output, Section};
use nppf_api::row;

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 3: receptance for different feedback gains",
        "|y₁| against Ω for g = 0, 0.01, 0.05 and 0.5 with μ and α optimal: the performance \
         index decreases as the gain grows (eq. 15), the approximation of α (eq. 14) is more \
         visible at larger g, and the low-frequency response is amplified more.",
    );
    let omega: Vec<f64> = (0..=2400).map(|i| 0.2 + 1.4 * i as f64 / 2400.0).collect();
    let mut fig = Figure::new()
        .x_label("Ω")
        .y_label("|y₁|")
        .y_scale(Scale::Log10)
        .y_range(0.3, 100.0);
    let mut rows = Vec::new();
    for (i, g) in [0.0, 0.01, 0.05, 0.5].into_iter().enumerate() {
        // g = 0 leaves eq. (8) at 0/0 at Ω = μ (α_opt = 0): the bare primary instead.
        let tuned = (g > 0.0).then(|| Lppf {
            mu: MU_OPT,
            alpha: alpha_opt(g),
            g,
        });
        let y: Vec<f64> = match &tuned {
            Some(l) => omega.iter().map(|&w| l.modulus(w)).collect(),
            None => omega.iter().map(|w| 1.0 / (1.0 - w * w).abs()).collect(),
        };
        rows.extend(
            omega
                .iter()
                .zip(&y)
                .map(|(&w, &v)| row![g, w, v.is_finite().then_some(v)]),
        );
        fig.add(
            Line::new(&omega, &y)
                .label(format!("g = {g}"))
                .colour(CYCLE[i]),
        );
        if let Some(l) = &tuned {
            let true_max = max_response(l);
            let exact = minimax(g)?;
            s.found.push(format!(
                "g = {g}: max |y₁| = {:.4} at Ω = {:.4} (eq. 15 bound sqrt(2/g) = {:.4}); the exact minimax tuning \
                 (μ = {:.4}, α = {:.4}) gives {:.4}, {:.2} % lower",
                true_max.value,
                true_max.omega,
                peak_bound(g),
                exact.mu,
                exact.alpha,
                exact.peak,
                100.0 * (1.0 - exact.peak / true_max.value)
            ));
        }
    }
    s.found.push(
        "g = 0 is the undamped primary (infinite peak at Ω = 1); at Ω → 0 the controlled |y₁| is 1/(1 − g): the \
         low-frequency amplification grows with g"
            .into(),
    );
    out.figure(&mut s, "fig03", &fig)?;
    out.csv(&mut s, "fig03", &["g", "omega", "y1"], &rows)?;
    s.csv_notes
        .push("`y1` is empty where the undamped primary (g = 0) is unbounded (Ω = 1)".into());
    Ok(s)
}

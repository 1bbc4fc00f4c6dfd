//! Figure 12: the experimental performance index (the envelope of `x/F_d` over the 4-15 Hz
//! sweep) of the optimal LPPF and NPPF at 16.5 mN and g1 = 39000 on the virtual test bed.

use anyhow::Result;
use nppf_plot::{Dash, Figure, Line};
use nppf_ppf::model::Setup;
use nppf_ppf::system::Control;
use nppf_testbed::{ControllerKind, Tuning};

use super::fig10::{colour, envelope_figure, envelope_rows, settings, sweeps, ENVELOPE_HEADER};
use super::fig11::FORCE;
use super::{paper_params, solve, Cell, Output, Section};
use nppf_api::row;

/// The prediction of section 2.4 for the same level, in the units of the bed: the
/// harmonic-balance response (H = 5, g = 0.05 and 1 % damping as Figure 4(b)) with δ of
/// eq. (4) for 16.5 mN, `x/F_d = max |y1| / k_t` against `f = Ω f1`; its bullet, its
/// dashed curves and their CSV rows.
fn harmonic_balance(fig: &mut Figure, rows: &mut Vec<Vec<Cell>>) -> Result<String> {
    let plant = Setup::table1().plant;
    let delta = plant.delta(FORCE);
    let f1 = plant.omega_1() / std::f64::consts::TAU;
    let mut parts = Vec::new();
    for (i, (name, control, beta)) in [("LPPF", Control::Lppf, 0.0), ("NPPF", Control::Nppf, 1.0)]
        .into_iter()
        .enumerate()
    {
        let r = solve(&paper_params(delta, beta), control, [0.45, 1.75])?;
        let (omega, y1) = r.max();
        parts.push(format!(
            "{name} {:.4} m/N at {:.2} Hz",
            y1 / plant.k_t(),
            omega * f1
        ));
        let points = r.response.points();
        let f: Vec<f64> = points.iter().map(|p| p.omega * f1).collect();
        let x: Vec<f64> = points.iter().map(|p| r.y1(&p.x) / plant.k_t()).collect();
        let stable: Vec<bool> = (0..points.len())
            .map(|k| r.response.stable(k).unwrap_or(true))
            .collect();
        let label = format!("{name} (harmonic balance)");
        fig.add(
            Line::new(&f, &x)
                .colour(colour(i))
                .width(1.0)
                .dash(Dash::Dashed)
                .stability(&stable)
                .label(&label),
        );
        rows.extend(f.iter().zip(&x).map(|(&f, &x)| row![label.as_str(), f, x]));
    }
    Ok(format!(
        "harmonic balance for the same level (H = 5, g = 0.05, δ = {delta:.5}; dashed, \
         unstable parts dotted): largest response {}",
        parts.join(", ")
    ))
}

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 12: optimal LPPF against optimal NPPF at 16.5 mN (test bed)",
        "\"The control performance of the LPPF and NPPF controllers is experimentally \
         compared for the same feedback gain g1 = 39000 (normalised gain g = 0.05) and the \
         excitation level F_d = 16.5 mN (δ = 0.003) ... It can be seen that the detuned \
         control performance with the LPPF controller in terms of the H∞ norm is retrieved \
         by the NPPF controller as predicted in Figure 4 (b).\"",
    );
    s.found
        .push(format!("{}; F_d = {} mN", settings(), FORCE * 1e3));
    let jobs: Vec<_> = [
        ("LPPF", ControllerKind::Lppf),
        ("NPPF", ControllerKind::Nppf),
    ]
    .into_iter()
    .map(|(label, kind)| (Tuning::optimal(kind), FORCE, label.to_string()))
    .collect();
    let sweeps = sweeps(&jobs)?;
    for sw in &sweeps {
        s.found.push(sw.describe());
    }
    if let [lppf, nppf] = sweeps.as_slice() {
        let (a, b) = (lppf.summary.envelope_max, nppf.summary.envelope_max);
        s.found.push(format!(
            "H∞ norm (envelope maximum): LPPF {a:.4} m/N, NPPF {b:.4} m/N: the NPPF is {:.0} % \
             lower",
            100.0 * (1.0 - b / a)
        ));
    }
    let mut fig = envelope_figure(&sweeps);
    let mut rows = envelope_rows(&sweeps);
    s.found.push(harmonic_balance(&mut fig, &mut rows)?);
    out.figure(&mut s, "fig12", &fig)?;
    out.csv(&mut s, "fig12", ENVELOPE_HEADER, &rows)?;
    Ok(s)
}

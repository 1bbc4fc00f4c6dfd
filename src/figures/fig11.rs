//! Figure 11: the sweeps of section 3.2 on the virtual test bed with the NPPF at 16.5 mN
//! (δ = 0.003 printed) and κ from 1/4 to 4 times κ_opt, as Figure 4(a) does with β:
//! (a) `x/F_d` against the instantaneous frequency, (b) its envelope.

use anyhow::Result;
use nppf_testbed::{ControllerKind, Tuning};

use super::fig10::{envelope_panel, history_panel, settings, sweeps};
use super::{Output, Section};

/// The level of Figures 11 and 12 (N).
pub(super) const FORCE: f64 = 16.5e-3;

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 11: NPPF sweeps at 16.5 mN for κ from κ_opt/4 to 4 κ_opt (test bed)",
        "\"the coefficient of the cubic term of the NPPF controller κ is varied over a range \
         from 1/4 to 4 times the theoretical optimum value\" (as Figure 4(a), F_d = 16.5 mN, \
         δ = 0.003); the results \"again agree well with the theoretical analysis i.e. the \
         resonance peaks of equal amplitude are obtained with the derived optimal setting of \
         κ\" (Figure 4(a): the first peak rises with β and the second falls; folds at \
         4 β_opt).",
    );
    s.found.push(format!(
        "{}; F_d = {} mN; κ_opt from β_opt of eq. (37) by eq. (4)",
        settings(),
        FORCE * 1e3
    ));
    let mut jobs = Vec::new();
    for (ratio, label) in [
        (0.25, "κ/κ_opt = 1/4"),
        (0.5, "κ/κ_opt = 1/2"),
        (1.0, "κ/κ_opt = 1"),
        (2.0, "κ/κ_opt = 2"),
        (4.0, "κ/κ_opt = 4"),
    ] {
        let tuning = Tuning {
            kappa_ratio: ratio,
            ..Tuning::optimal(ControllerKind::Nppf)
        };
        jobs.push((tuning, FORCE, label.to_string()));
    }
    let sweeps = sweeps(&jobs)?;
    for sw in &sweeps {
        s.found.push(sw.describe());
    }
    let equal = sweeps
        .iter()
        .filter_map(|sw| match sw.summary.peaks.as_slice() {
            [a, b, ..] => Some((sw, (b.magnitude / a.magnitude - 1.0).abs())),
            _ => None,
        })
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((sw, gap)) = equal {
        s.found.push(format!(
            "most nearly equal peaks: {} (they differ by {:.1} %)",
            sw.label,
            100.0 * gap
        ));
    }
    // The largest maximum first, so each smaller one shows inside it.
    let mut order: Vec<usize> = (0..sweeps.len()).collect();
    order.sort_by(|&a, &b| {
        let max = |i: usize| sweeps[i].summary.envelope_max;
        max(b).total_cmp(&max(a))
    });
    history_panel(out, &mut s, "fig11a", &sweeps, &order)?;
    envelope_panel(out, &mut s, "fig11b", &sweeps)?;
    Ok(s)
}

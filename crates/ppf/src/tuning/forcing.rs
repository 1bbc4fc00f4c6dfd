//! Forcing-dependent NPPF tuning, which the paper leaves for future work (end of section
//! 2.4): the cubic coefficient β that minimises the largest response `max |y1|` over the
//! frequency range at a given δ, computed with the full H-harmonic balance, isolas
//! included; and the one β that is best over a range of δ (a controller with fixed
//! coefficients).
//!
//! The objective is the maximum over the main branch and its isolas of `max_t |y1(t)|`
//! (refined peaks, and the range ends where a resonance lies beyond them). It is not smooth
//! (the maximum switches between the two resonances), so β is found by a scan of
//! [`SCAN`] values on `[0, beta_max]` plus the rules of eq. (37) and (36), then a
//! golden-section search in the bracket around the best scan value.

use nppf_engine::frf::{frequency_response, peaks, FrfOptions};
use nppf_engine::hb::max_abs;
use nppf_engine::EngineError;

use crate::isola::isolas;
use crate::model::Normalised;
use crate::system::{normalised_system, Control};

/// Values of β scanned before the golden-section search.
pub const SCAN: usize = 16;

/// `max |y1|` over the range of the NPPF with parameters `p`, over the main branch and
/// its isolas (found with 40 probe frequencies).
pub fn worst_response(p: &Normalised, options: &FrfOptions) -> Result<f64, EngineError> {
    let sys = normalised_system(p, Control::Nppf)?;
    let h = options.hb.harmonics;
    let y1 = |x: &[f64]| max_abs(x, 2, h, 0);
    let main = frequency_response(&sys, options, |_| {})?;
    let mut branches = isolas(p, Control::Nppf, options, &main, 40)?;
    branches.push(main);
    let mut worst = 0.0f64;
    for r in &branches {
        worst = r.points().iter().map(|q| y1(&q.x)).fold(worst, f64::max);
        worst = peaks(&sys, options, r, y1)?
            .iter()
            .map(|pk| pk.amplitude)
            .fold(worst, f64::max);
    }
    Ok(worst)
}

/// The β in `[0, beta_max]` minimising `objective(β)`, with `extra` candidates added to the
/// scan; returns `(β, objective)`.
fn minimise(
    beta_max: f64,
    extra: &[f64],
    mut objective: impl FnMut(f64) -> Result<f64, EngineError>,
) -> Result<(f64, f64), EngineError> {
    let mut scan: Vec<(f64, f64)> = Vec::new();
    for b in (0..SCAN)
        .map(|i| beta_max * i as f64 / (SCAN - 1) as f64)
        .chain(extra.iter().copied())
    {
        scan.push((b, objective(b)?));
    }
    scan.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = (0..scan.len())
        .min_by(|&i, &j| scan[i].1.total_cmp(&scan[j].1))
        .expect("a scan");
    let (mut lo, mut hi) = (
        scan[best.saturating_sub(1)].0,
        scan[(best + 1).min(scan.len() - 1)].0,
    );
    let mut found = scan[best];
    const GOLD: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (hi - GOLD * (hi - lo), lo + GOLD * (hi - lo));
    let (mut fa, mut fb) = (objective(a)?, objective(b)?);
    for _ in 0..24 {
        if fa < fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - GOLD * (hi - lo);
            fa = objective(a)?;
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + GOLD * (hi - lo);
            fb = objective(b)?;
        }
        for (x, f) in [(a, fa), (b, fb)] {
            if f < found.1 {
                found = (x, f);
            }
        }
    }
    Ok(found)
}

/// The β minimising [`worst_response`] at the δ of `p` (other parameters as in `p`),
/// searched on `[0, beta_max]` with `rules` (e.g. eq. 37 and 36) among the candidates.
pub fn optimal_beta(
    p: &Normalised,
    options: &FrfOptions,
    beta_max: f64,
    rules: &[f64],
) -> Result<(f64, f64), EngineError> {
    minimise(beta_max, rules, |beta| {
        worst_response(&Normalised { beta, ..*p }, options)
    })
}

/// The one β minimising the largest [`worst_response`] over `deltas`: what a controller
/// with fixed coefficients achieves over that range of forcing.
pub fn robust_beta(
    p: &Normalised,
    deltas: &[f64],
    options: &FrfOptions,
    beta_max: f64,
    rules: &[f64],
) -> Result<(f64, f64), EngineError> {
    minimise(beta_max, rules, |beta| {
        deltas.iter().try_fold(0.0f64, |m, &delta| {
            Ok(m.max(worst_response(&Normalised { beta, delta, ..*p }, options)?))
        })
    })
}

//! Many loci at once: every located fold and Neimark-Sacker point of one or more
//! frequency responses of a [`Family`] continued, each curve once.

use super::{critical_frequency, fold_locus, neimark_sacker_locus, Family, Locus, LocusOptions};
use crate::bifurcation::{Bifurcation, BifurcationKind};

/// A located bifurcation of the family's system at `parameter`, to continue from.
#[derive(Debug, Clone)]
pub struct Seed {
    pub bifurcation: Bifurcation,
    pub parameter: f64,
}

/// The continued loci and how many seeds gave none.
#[derive(Debug, Clone, Default)]
pub struct Loci {
    /// Each curve once, in the order of its first seed: fold or Neimark-Sacker.
    pub curves: Vec<(BifurcationKind, Locus)>,
    /// Fold and Neimark-Sacker seeds not located, without a complex pair (Neimark-Sacker),
    /// or from which the continuation failed to start (period-doubling seeds are ignored).
    pub skipped: usize,
}

/// Relative tolerances of a seed lying on a continued locus: its Ω within `2e-3` of the
/// range, its coefficients within `1e-2` of their size, of the locus interpolated to its
/// parameter (between points up to a step apart).
const ON_LOCUS: (f64, f64) = (2e-3, 1e-2);

/// Whether `seed` lies on `locus`.
fn on_locus(locus: &Locus, seed: &Seed, options: &LocusOptions) -> bool {
    let (b, p) = (&seed.bifurcation, seed.parameter);
    let size =
        b.x.iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
    // Offsets in the parameter, a point landed on the range's end (to rounding) counting
    // as at it.
    let offset = |v: f64| {
        let d = v - p;
        if d.abs() <= 1e-9 * p.abs().max(f64::MIN_POSITIVE) {
            0.0
        } else {
            d
        }
    };
    locus.points.windows(2).any(|w| {
        let (da, db) = (offset(w[0].parameter), offset(w[1].parameter));
        if da * db > 0.0 {
            return false;
        }
        let f = if da == db { 0.0 } else { da / (da - db) };
        let omega = w[0].omega + f * (w[1].omega - w[0].omega);
        (omega - b.omega).abs() < ON_LOCUS.0 * (options.omega.1 - options.omega.0)
            && w[0]
                .x
                .iter()
                .zip(&w[1].x)
                .zip(&b.x)
                .all(|((u, v), x)| (u + f * (v - u) - x).abs() < ON_LOCUS.1 * size)
    })
}

/// Continues every fold and Neimark-Sacker seed of `family` within `options`' ranges,
/// skipping a seed that lies on a locus already continued from an earlier one.
pub fn continue_seeds(family: &mut Family<'_>, seeds: &[Seed], options: LocusOptions) -> Loci {
    let mut out = Loci::default();
    for seed in seeds {
        let b = &seed.bifurcation;
        let start = match b.kind {
            BifurcationKind::PeriodDoubling | BifurcationKind::BranchPoint => continue,
            _ if !b.located => None,
            BifurcationKind::Fold => Some(None),
            BifurcationKind::NeimarkSacker => critical_frequency(b).map(Some),
        };
        let Some(kappa) = start else {
            out.skipped += 1;
            continue;
        };
        if out
            .curves
            .iter()
            .any(|(kind, l)| *kind == b.kind && on_locus(l, seed, &options))
        {
            continue;
        }
        let locus = match kappa {
            None => fold_locus(family, &b.x, b.omega, seed.parameter, options),
            Some(k) => neimark_sacker_locus(family, &b.x, b.omega, seed.parameter, k, options),
        };
        match locus {
            Ok(l) => out.curves.push((b.kind, l)),
            Err(_) => out.skipped += 1,
        }
    }
    out
}

//! Resonance peaks of a magnitude curve (an FRF estimate or a sweep envelope) for the
//! summaries of the tests.

use serde::Serialize;

/// A resonance peak.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Magnitude: receptance (m/N) or normalised envelope (m/N).
    pub magnitude: f64,
}

/// `lo, lo + step, ...` up to `hi` (`band = [lo, hi]`, Hz): the grid of the closed-form
/// curves and peaks beside the estimates.
pub fn fine_grid(band: [f64; 2], step: f64) -> Vec<f64> {
    let n = ((band[1] - band[0]) / step).floor() as usize;
    (0..=n).map(|k| band[0] + k as f64 * step).collect()
}

/// The interior local maxima of a sampled curve `m` over `f`, refined by a parabola
/// through each maximum and its neighbours (every one, however small: for smooth closed
/// forms; the estimates' peaks skip ripples by a separation instead).
pub fn local_maxima(f: &[f64], m: &[f64]) -> Vec<Peak> {
    (1..m.len().saturating_sub(1))
        .filter(|&i| m[i] > m[i - 1] && m[i] >= m[i + 1])
        .map(|i| {
            let (a, b, c) = (m[i - 1], m[i], m[i + 1]);
            let curvature = a - 2.0 * b + c;
            let delta = if curvature < 0.0 {
                (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            Peak {
                frequency_hz: f[i] + delta * (f[i + 1] - f[i]),
                magnitude: b - 0.25 * (a - c) * delta,
            }
        })
        .collect()
}

/// The peaks of `magnitude` over uniformly spaced `frequency` within `band` (Hz): points
/// that are the largest within `separation` Hz on either side (so ripples of an estimate
/// do not count) and either reach `relative_threshold` times the largest value in the
/// band or stand [`PROMINENCE`] times above the valleys on both sides (a resonance far
/// below the largest, as a beam's mode 2 at 0.2 % of mode 1, is a peak; a bump on a
/// flank is not). The frequency and value are refined by a parabola through the point and
/// its neighbours. Sorted by frequency.
pub(crate) fn find_peaks(
    frequency: &[f64],
    magnitude: &[f64],
    band: [f64; 2],
    separation: f64,
    relative_threshold: f64,
) -> Vec<Peak> {
    peak_indices(frequency, magnitude, band, separation, relative_threshold)
        .into_iter()
        .map(|i| refine(frequency, magnitude, i))
        .collect()
}

/// How far (a ratio, 6 dB) a peak below the relative threshold must stand above the
/// lowest values between it and the nearest higher point on each side (or the band's end).
pub const PROMINENCE: f64 = 2.0;

/// Peaks far below the largest are not looked for under this share of it (where an
/// estimate's noise is as large as its value).
const PROMINENT_FLOOR: f64 = 1e-4;

/// `magnitude[inside[k]]` over the higher of the lowest values between it and the nearest
/// higher point on each side (the band's end if none).
fn prominence(inside: &[usize], k: usize, magnitude: &[f64]) -> f64 {
    let m = magnitude[inside[k]];
    let valley = |side: &mut dyn Iterator<Item = &usize>| {
        side.map(|&j| magnitude[j])
            .take_while(|&v| v <= m)
            .fold(m, f64::min)
    };
    let left = valley(&mut inside[..k].iter().rev());
    let right = valley(&mut inside[k + 1..].iter());
    m / left.max(right)
}

/// The indices of the points [`find_peaks`] reports, before refinement, in order.
pub(crate) fn peak_indices(
    frequency: &[f64],
    magnitude: &[f64],
    band: [f64; 2],
    separation: f64,
    relative_threshold: f64,
) -> Vec<usize> {
    let inside: Vec<usize> = (0..frequency.len().min(magnitude.len()))
        .filter(|&i| frequency[i] >= band[0] && frequency[i] <= band[1])
        .collect();
    let Some(&largest) = inside
        .iter()
        .max_by(|&&a, &&b| magnitude[a].total_cmp(&magnitude[b]))
    else {
        return Vec::new();
    };
    let floor = relative_threshold * magnitude[largest];
    let mut peaks = Vec::new();
    for (k, &i) in inside.iter().enumerate() {
        let m = magnitude[i];
        if !m.is_finite()
            || m < PROMINENT_FLOOR * magnitude[largest]
            || (m < floor && prominence(&inside, k, magnitude) < PROMINENCE)
        {
            continue;
        }
        let mut before = inside[..k]
            .iter()
            .rev()
            .take_while(|&&j| frequency[i] - frequency[j] <= separation);
        let mut after = inside[k + 1..]
            .iter()
            .take_while(|&&j| frequency[j] - frequency[i] <= separation);
        // Strictly above everything before, at least everything after: a plateau counts
        // once, at its first point.
        if before.any(|&j| magnitude[j] >= m) || after.any(|&j| magnitude[j] > m) {
            continue;
        }
        // A local maximum of the whole curve, not the end of a falling flank.
        if i == 0 || i + 1 >= magnitude.len() || magnitude[i - 1] >= m || magnitude[i + 1] > m {
            continue;
        }
        peaks.push(i);
    }
    peaks
}

/// The vertex of the parabola through samples `i - 1, i, i + 1`.
fn refine(frequency: &[f64], magnitude: &[f64], i: usize) -> Peak {
    if i == 0 || i + 1 >= magnitude.len() {
        return Peak {
            frequency_hz: frequency[i],
            magnitude: magnitude[i],
        };
    }
    let (a, b, c) = (magnitude[i - 1], magnitude[i], magnitude[i + 1]);
    let curvature = a - 2.0 * b + c;
    if curvature >= 0.0 {
        return Peak {
            frequency_hz: frequency[i],
            magnitude: b,
        };
    }
    let delta = (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
    let step = frequency[i + 1] - frequency[i];
    Peak {
        frequency_hz: frequency[i] + delta * step,
        magnitude: b - 0.25 * (a - c) * delta,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_resonances_and_ripple() {
        let f: Vec<f64> = (0..2000).map(|i| i as f64 * 0.01).collect();
        let lorentz = |f: f64, f0: f64, h: f64| h / (1.0 + ((f - f0) / 0.3).powi(2));
        let m: Vec<f64> = f
            .iter()
            .enumerate()
            .map(|(i, &f)| {
                lorentz(f, 7.6, 1.0) + lorentz(f, 9.7, 0.8) + 1e-3 * (i as f64 * 1.3).sin()
            })
            .collect();
        let p = find_peaks(&f, &m, [4.0, 15.0], 0.25, 0.1);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!((p[0].frequency_hz - 7.6).abs() < 0.02 && (p[1].frequency_hz - 9.7).abs() < 0.03);
        assert!((p[0].magnitude - 1.0).abs() < 0.02);
        // The ripple on the flanks is not a peak; a threshold keeps the smaller one only
        // because it stands far above the valley between them.
        assert_eq!(find_peaks(&f, &m, [4.0, 15.0], 0.25, 0.9).len(), 2);
        assert!(find_peaks(&f, &m, [30.0, 40.0], 0.25, 0.1).is_empty());
        // A shoulder 0.8 times the main peak, 0.4 Hz away: its valley is shallow, so the
        // threshold drops it.
        let shoulder: Vec<f64> = f
            .iter()
            .map(|&f| lorentz(f, 7.6, 1.0) + lorentz(f, 8.0, 0.8))
            .collect();
        let above = find_peaks(&f, &shoulder, [4.0, 15.0], 0.25, 0.1).len();
        assert!(above >= 1 && find_peaks(&f, &shoulder, [4.0, 15.0], 0.25, 0.99).len() == 1);
    }

    #[test]
    fn a_resonance_far_below_the_largest_is_found_by_its_prominence() {
        // Mode 2 at 0.2 % of mode 1 (the test bed beam's 62 Hz mode under its 8.6 Hz one),
        // with the flank of mode 1 between them.
        let f: Vec<f64> = (0..10_000).map(|i| 2.0 + i as f64 * 0.01).collect();
        let mode = |f: f64, f0: f64, zeta: f64, a: f64| {
            let r = f / f0;
            a / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
        };
        let m: Vec<f64> = f
            .iter()
            .map(|&f| (mode(f, 8.6, 0.01, 1.0) - mode(f, 62.0, 0.01, 0.002)).abs())
            .collect();
        let p = find_peaks(&f, &m, [2.0, 100.0], 0.3, 0.1);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!((p[1].frequency_hz - 62.0).abs() < 0.05, "{p:?}");
    }

    #[test]
    fn parabola_vertex_is_exact_for_a_parabola() {
        let f: Vec<f64> = (0..11).map(|i| i as f64).collect();
        let m: Vec<f64> = f.iter().map(|&f| 5.0 - (f - 4.3).powi(2)).collect();
        let p = refine(&f, &m, 4);
        assert!((p.frequency_hz - 4.3).abs() < 1e-12 && (p.magnitude - 5.0).abs() < 1e-12);
    }
}

//! Axis ranges, the data-to-pixel transform and tick placement and labels.

use crate::{Error, Scale};

/// Whether `v` can be shown on an axis of this scale.
pub(crate) fn valid(v: f64, scale: Scale) -> bool {
    v.is_finite() && (scale == Scale::Linear || v > 0.0)
}

/// Value to axis units (log10 on log axes).
pub(crate) fn forward(v: f64, scale: Scale) -> f64 {
    match scale {
        Scale::Linear => v,
        Scale::Log10 => v.log10(),
    }
}

/// Fraction of the data span added on each side of an automatic range.
const MARGIN: f64 = 0.03;

/// The axis range in axis units (log10 of the values on log axes): the explicit
/// range if given (checked), else the extent of `values` (already filtered by
/// [`valid`]) with a small margin. A zero-width extent is widened.
pub(crate) fn range(
    axis: char,
    scale: Scale,
    explicit: Option<(f64, f64)>,
    values: impl Iterator<Item = f64>,
) -> Result<(f64, f64), Error> {
    if let Some((lo, hi)) = explicit {
        let bad = |reason| Error::InvalidRange {
            axis,
            lo,
            hi,
            reason,
        };
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(bad("bounds must be finite"));
        }
        if lo >= hi {
            return Err(bad("the lower bound must be below the upper bound"));
        }
        if scale == Scale::Log10 && lo <= 0.0 {
            return Err(bad("a log axis needs positive bounds"));
        }
        return Ok((forward(lo, scale), forward(hi, scale)));
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        let t = forward(v, scale);
        lo = lo.min(t);
        hi = hi.max(t);
    }
    if lo > hi {
        return Err(Error::NoData);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
        let d = match scale {
            Scale::Log10 => 0.3,
            Scale::Linear if lo == 0.0 => 1.0,
            Scale::Linear => 0.1 * lo.abs(),
        };
        if (lo - d).is_finite() && (hi + d).is_finite() {
            return Ok((lo - d, hi + d));
        }
    }
    let (lo, hi) = (lo - MARGIN * span, hi + MARGIN * span);
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(Error::InvalidRange {
            axis,
            lo,
            hi,
            reason: "the data span is too large to draw",
        });
    }
    Ok((lo, hi))
}

/// Linear map from axis units to pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Map {
    pub scale: Scale,
    /// Range in axis units.
    pub lo: f64,
    pub hi: f64,
    /// Pixel positions of `lo` and `hi`.
    pub p0: f64,
    pub p1: f64,
}

impl Map {
    /// Pixel position of an axis-unit value.
    pub fn px_t(&self, t: f64) -> f64 {
        self.p0 + (t - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0)
    }
    /// Pixel position of a data value (valid on this scale).
    pub fn px(&self, v: f64) -> f64 {
        self.px_t(forward(v, self.scale))
    }
}

/// Tick marks of one axis, positions in axis units.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct Ticks {
    /// Major ticks with their labels (`None`: tick and grid line only).
    pub major: Vec<(f64, Option<String>)>,
    /// Minor ticks (log axes).
    pub minor: Vec<f64>,
    /// Common factor of the labels, e.g. "×10⁻³", written at the axis end.
    pub factor: Option<String>,
}

/// A 1-2-5 step giving about `target` intervals over `span`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target.max(1.0);
    let mag = 10f64.powf(raw.log10().floor());
    let m = raw / mag;
    let m = if m < 1.5 {
        1.0
    } else if m < 3.0 {
        2.0
    } else if m < 7.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Multiples of `step` in [lo, hi].
fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let eps = 1e-9 * step;
    let first = ((lo - eps) / step).ceil();
    let last = ((hi + eps) / step).floor();
    if !(first.is_finite() && last.is_finite()) || last - first > 1000.0 {
        return Vec::new();
    }
    (first as i64..=last as i64)
        .map(|i| i as f64 * step)
        .collect()
}

fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            d => ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'][d as usize - '0' as usize],
        })
        .collect()
}

/// Typographic minus and no "-0".
fn tidy(s: String) -> String {
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "−")
    }
}

/// Labels for evenly spaced values, with a common power-of-ten factor when
/// the values are very small or very large.
fn linear_labels(values: &[f64], step: f64) -> (Vec<String>, Option<String>) {
    let max = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let e = if max >= 1e5 || (max > 0.0 && max < 1e-2) {
        max.log10().floor() as i32
    } else {
        0
    };
    let div = 10f64.powi(e);
    let decimals = (-((step / div).log10() + 1e-9).floor()).max(0.0) as usize;
    let labels = values
        .iter()
        .map(|v| {
            let v = if v.abs() < 1e-9 * step { 0.0 } else { *v };
            tidy(format!("{:.*}", decimals, v / div))
        })
        .collect();
    (labels, (e != 0).then(|| format!("×10{}", superscript(e))))
}

/// Ticks for a linear axis spanning `length` px, about one label per `spacing` px.
fn linear(lo: f64, hi: f64, length: f64, spacing: f64) -> Ticks {
    let step = nice_step(hi - lo, length / spacing);
    let values = multiples(lo, hi, step);
    let (labels, factor) = linear_labels(&values, step);
    Ticks {
        major: values
            .into_iter()
            .zip(labels.into_iter().map(Some))
            .collect(),
        minor: Vec::new(),
        factor,
    }
}

/// Plain decimal for m·10^k (k >= -6), else "m×10ᵏ".
fn log_label(m: u32, k: i32) -> String {
    if (-6..=5).contains(&k) {
        let v = m as f64 * 10f64.powi(k);
        format!("{:.*}", (-k).max(0) as usize, v)
    } else if m == 1 {
        format!("10{}", superscript(k))
    } else {
        format!("{m}×10{}", superscript(k))
    }
}

/// Ticks for a log axis (`lo`, `hi` in decades) spanning `length` px.
fn log(lo: f64, hi: f64, length: f64, spacing: f64) -> Ticks {
    let k0 = (lo - 1e-9).floor() as i32;
    let k1 = (hi + 1e-9).ceil() as i32;
    let inside = |t: f64| t >= lo - 1e-9 && t <= hi + 1e-9;
    let decades: Vec<i32> = (k0..=k1).filter(|&k| inside(k as f64)).collect();
    let max_labels = (length / spacing).max(2.0);
    if decades.len() >= 3 {
        let stride = (decades.len() as f64 / max_labels).ceil().max(1.0) as i32;
        let plain = decades.iter().all(|k| (-3..=4).contains(k));
        let label = |k: i32| {
            if plain {
                log_label(1, k)
            } else {
                format!("10{}", superscript(k))
            }
        };
        let major = decades
            .iter()
            .map(|&k| (k as f64, (k.rem_euclid(stride) == 0).then(|| label(k))))
            .collect();
        let minor = if stride == 1 {
            (k0..=k1)
                .flat_map(|k| (2..=9).map(move |m| k as f64 + (m as f64).log10()))
                .filter(|&t| inside(t))
                .collect()
        } else {
            Vec::new()
        };
        return Ticks {
            major,
            minor,
            factor: None,
        };
    }
    // Under three decades: label 1-2-5 or every mantissa, whichever first
    // gives three ticks; the other mantissas become minor ticks.
    for set in [&[1u32, 2, 5][..], &[1, 2, 3, 4, 5, 6, 7, 8, 9][..]] {
        let mut major = Vec::new();
        let mut minor = Vec::new();
        for k in k0..=k1 {
            for m in 1..=9u32 {
                let t = k as f64 + (m as f64).log10();
                if !inside(t) {
                    continue;
                }
                if set.contains(&m) {
                    major.push((t, Some(log_label(m, k))));
                } else {
                    minor.push(t);
                }
            }
        }
        if major.len() >= 3 || (major.len() == 2 && set.len() == 3 && hi - lo >= 0.7) {
            return Ticks {
                major,
                minor,
                factor: None,
            };
        }
    }
    // Less than a factor of about 1.5: even steps in value space.
    let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
    let step = nice_step(vhi - vlo, max_labels);
    let values: Vec<f64> = multiples(vlo, vhi, step)
        .into_iter()
        .filter(|v| *v > 0.0)
        .collect();
    let (labels, factor) = linear_labels(&values, step);
    Ticks {
        major: values
            .iter()
            .map(|v| v.log10())
            .zip(labels.into_iter().map(Some))
            .collect(),
        minor: Vec::new(),
        factor,
    }
}

/// Ticks for an axis of `scale` over [lo, hi] in axis units.
pub(crate) fn ticks(scale: Scale, lo: f64, hi: f64, length: f64, spacing: f64) -> Ticks {
    match scale {
        Scale::Linear => linear(lo, hi, length, spacing),
        Scale::Log10 => log(lo, hi, length, spacing),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &Ticks) -> Vec<&str> {
        t.major.iter().filter_map(|(_, l)| l.as_deref()).collect()
    }

    #[test]
    fn automatic_log_range_uses_decades_with_a_margin() {
        let v = [1e-6, 3e-5, 2e-3];
        let (lo, hi) = range('y', Scale::Log10, None, v.into_iter()).unwrap();
        let span = 2e-3f64.log10() - (-6.0);
        assert!((lo - (-6.0 - 0.03 * span)).abs() < 1e-12);
        assert!((hi - (2e-3f64.log10() + 0.03 * span)).abs() < 1e-12);
    }

    #[test]
    fn degenerate_ranges_are_widened_not_fatal() {
        let (lo, hi) = range('y', Scale::Log10, None, [5.0, 5.0].into_iter()).unwrap();
        assert!(lo < 5f64.log10() && hi > 5f64.log10() && hi - lo > 0.5);
        let (lo, hi) = range('x', Scale::Linear, None, [0.0].into_iter()).unwrap();
        assert_eq!((lo, hi), (-1.0, 1.0));
        let (lo, hi) = range('x', Scale::Linear, None, [-2.0, -2.0].into_iter()).unwrap();
        assert!(lo < -2.0 && hi > -2.0);
        assert!(matches!(
            range('x', Scale::Linear, None, std::iter::empty()),
            Err(Error::NoData)
        ));
    }

    #[test]
    fn explicit_ranges_are_checked() {
        let r = |s, lo, hi| range('x', s, Some((lo, hi)), std::iter::empty());
        assert_eq!(r(Scale::Log10, 1.0, 1000.0).unwrap(), (0.0, 3.0));
        for (s, lo, hi) in [
            (Scale::Log10, 0.0, 10.0),
            (Scale::Log10, -1.0, 10.0),
            (Scale::Linear, 2.0, 2.0),
            (Scale::Linear, 3.0, 1.0),
            (Scale::Linear, f64::NAN, 1.0),
        ] {
            assert!(matches!(r(s, lo, hi), Err(Error::InvalidRange { .. })));
        }
    }

    #[test]
    fn linear_ticks_are_nice_and_inside() {
        let t = ticks(Scale::Linear, 0.785, 1.315, 500.0, 70.0);
        assert_eq!(labels(&t), ["0.8", "0.9", "1.0", "1.1", "1.2", "1.3"]);
        let t = ticks(Scale::Linear, -1.05, 1.05, 300.0, 60.0);
        assert_eq!(labels(&t), ["−1.0", "−0.5", "0.0", "0.5", "1.0"]);
        let t = ticks(Scale::Linear, -2.1e-3, 2.1e-3, 300.0, 60.0);
        assert_eq!(labels(&t), ["−2", "−1", "0", "1", "2"]);
        assert_eq!(t.factor.as_deref(), Some("×10⁻³"));
    }

    #[test]
    fn log_ticks_over_many_decades() {
        let t = ticks(Scale::Log10, -6.2, -1.8, 300.0, 50.0);
        assert_eq!(labels(&t), ["10⁻⁶", "10⁻⁵", "10⁻⁴", "10⁻³", "10⁻²"]);
        assert_eq!(t.minor.len(), 8 * 4 + 2 + 1); // 2e-7..9e-7 above -6.2, 2e-2 below -1.8
        let t = ticks(Scale::Log10, -0.1, 2.1, 400.0, 70.0);
        assert_eq!(labels(&t), ["1", "10", "100"]);
        // 24 decades on a short axis: every other or fewer labelled.
        let t = ticks(Scale::Log10, -12.0, 12.0, 200.0, 50.0);
        assert!(labels(&t).len() <= 5 && labels(&t).contains(&"10⁰"));
    }

    #[test]
    fn log_ticks_over_narrow_ranges() {
        // About one decade: 1-2-5.
        let t = ticks(Scale::Log10, 0.6, 1.6, 400.0, 70.0);
        assert_eq!(labels(&t), ["5", "10", "20"]);
        assert_eq!(t.minor.len(), 6); // 4, 6..9, 30
                                      // 7 Hz to 12 Hz: every mantissa.
        let t = ticks(Scale::Log10, 7f64.log10(), 12f64.log10(), 400.0, 70.0);
        assert_eq!(labels(&t), ["7", "8", "9", "10"]);
        // 9.7 Hz to 10.2 Hz: even steps.
        let t = ticks(Scale::Log10, 9.7f64.log10(), 10.2f64.log10(), 400.0, 70.0);
        assert_eq!(labels(&t), ["9.7", "9.8", "9.9", "10.0", "10.1", "10.2"]);
    }
}

//! Pixel-space geometry: dash cutting, clipping, sampling and decimation.

/// A point in figure pixels (x to the right, y downwards).
pub(crate) type P = (f64, f64);

fn dist(a: P, b: P) -> f64 {
    (b.0 - a.0).hypot(b.1 - a.1)
}

fn lerp(a: P, b: P, t: f64) -> P {
    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
}

/// Cut a pixel polyline into dashes `on` px long separated by gaps `off` px
/// long, measured along its arclength and starting with a dash. Each dash is
/// returned as its own polyline (it may bend with the curve).
pub(crate) fn dash(points: &[P], on: f64, off: f64) -> Vec<Vec<P>> {
    let mut out = Vec::new();
    if points.len() < 2 || !(on > 0.0 && off > 0.0) {
        return out;
    }
    let mut cur = vec![points[0]];
    let mut drawing = true;
    let mut remaining = on;
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = dist(a, b);
        let mut done = 0.0;
        while len - done > remaining {
            done += remaining;
            let p = lerp(a, b, done / len);
            if drawing {
                cur.push(p);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![p];
            }
            drawing = !drawing;
            remaining = if drawing { on } else { off };
        }
        remaining -= len - done;
        if drawing {
            cur.push(b);
        }
    }
    if drawing && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// An axis-aligned rectangle in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn contains(&self, p: P, tol: f64) -> bool {
        p.0 >= self.x0 - tol && p.0 <= self.x1 + tol && p.1 >= self.y0 - tol && p.1 <= self.y1 + tol
    }
}

/// Liang-Barsky: the part of segment a-b inside `r`, as parameters (t0, t1).
fn clip_segment(a: P, b: P, r: &Rect) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The parts of a polyline inside `r`, each a polyline of at least two points.
pub(crate) fn clip(points: &[P], r: &Rect) -> Vec<Vec<P>> {
    let mut out = Vec::new();
    let mut cur: Vec<P> = Vec::new();
    let flush = |cur: &mut Vec<P>, out: &mut Vec<Vec<P>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, r) {
            Some((t0, t1)) => {
                if t0 > 0.0 || cur.is_empty() {
                    flush(&mut cur, &mut out);
                    cur.push(lerp(a, b, t0));
                }
                cur.push(lerp(a, b, t1));
                if t1 < 1.0 {
                    flush(&mut cur, &mut out);
                }
            }
            None => flush(&mut cur, &mut out),
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// Points every `step` px along a polyline (for legend placement).
pub(crate) fn sample(points: &[P], step: f64, out: &mut Vec<P>) {
    if let Some(&p) = points.first() {
        out.push(p);
    }
    for w in points.windows(2) {
        let n = (dist(w[0], w[1]) / step).ceil().max(1.0) as usize;
        for i in 1..=n {
            out.push(lerp(w[0], w[1], i as f64 / n as f64));
        }
    }
}

/// Round a polyline to backend pixels (`k` backend px per figure px) and thin
/// it without visible change: consecutive duplicates are dropped, and a run of
/// more than four points in one pixel column keeps only its first, lowest,
/// highest and last points.
pub(crate) fn to_backend(points: &[P], k: f64) -> Vec<(i32, i32)> {
    let px: Vec<(i32, i32)> = points
        .iter()
        .map(|p| ((p.0 * k).round() as i32, (p.1 * k).round() as i32))
        .collect();
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(px.len());
    let push = |q: (i32, i32), out: &mut Vec<(i32, i32)>| {
        if out.last() != Some(&q) {
            out.push(q);
        }
    };
    let mut i = 0;
    while i < px.len() {
        let mut j = i + 1;
        while j < px.len() && px[j].0 == px[i].0 {
            j += 1;
        }
        let run = &px[i..j];
        if run.len() <= 4 {
            run.iter().for_each(|&q| push(q, &mut out));
        } else {
            let lo = (0..run.len()).min_by_key(|&m| run[m].1).unwrap();
            let hi = (0..run.len()).max_by_key(|&m| run[m].1).unwrap();
            let mut keep = [0, lo, hi, run.len() - 1];
            keep.sort_unstable();
            keep.iter().for_each(|&m| push(run[m], &mut out));
        }
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn length(p: &[P]) -> f64 {
        p.windows(2).map(|w| dist(w[0], w[1])).sum()
    }

    /// A spiral-ish curve in pixel space sampled with `n` points.
    fn curve(n: usize) -> Vec<P> {
        (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64 * 6.0;
                (
                    50.0 + 80.0 * t + 30.0 * t.sin(),
                    200.0 - 60.0 * (2.0 * t).cos(),
                )
            })
            .collect()
    }

    #[test]
    fn dashes_have_the_pattern_length_along_the_curve() {
        let (on, off) = (6.0, 4.0);
        let pts = curve(5000);
        let dashes = dash(&pts, on, off);
        for d in &dashes[..dashes.len() - 1] {
            assert!((length(d) - on).abs() < 1e-9, "{}", length(d));
        }
        // Totals: whole periods give `on` each, the remainder up to `on`.
        let total = length(&pts);
        let drawn: f64 = dashes.iter().map(|d| length(d)).sum();
        assert!((drawn - expected_drawn(total, on, off)).abs() < 1e-6);
        assert!(total > 50.0 * (on + off));
        let ratio = drawn / (total - drawn);
        assert!((ratio - on / off).abs() < 0.05, "{ratio}");
    }

    /// Dash length drawn along a polyline of length `total`.
    fn expected_drawn(total: f64, on: f64, off: f64) -> f64 {
        let n = (total / (on + off)).floor();
        n * on + (total - n * (on + off)).min(on)
    }

    #[test]
    fn dashes_do_not_depend_on_point_density() {
        let (on, off) = (6.0, 4.0);
        // Straight line: exactly the same dashes at any density.
        let line = |n: usize| -> Vec<P> {
            (0..n)
                .map(|i| {
                    let t = i as f64 / (n - 1) as f64;
                    (10.0 + 300.0 * t, 20.0 + 400.0 * t)
                })
                .collect()
        };
        let coarse = dash(&line(2), on, off);
        let dense = dash(&line(10_001), on, off);
        assert_eq!(coarse.len(), dense.len());
        for (a, b) in coarse.iter().zip(&dense) {
            let (a0, a1) = (a[0], *a.last().unwrap());
            let (b0, b1) = (b[0], *b.last().unwrap());
            assert!(dist(a0, b0) < 1e-6 && dist(a1, b1) < 1e-6);
        }
        // Curved line: counts and the on/off ratio agree between 200 and
        // 20000 points (the polyline length changes slightly with sampling).
        let (c, d) = (curve(200), curve(20_000));
        let (dc, dd) = (dash(&c, on, off), dash(&d, on, off));
        assert!((dc.len() as f64 - dd.len() as f64).abs() <= 1.0);
        for (pts, ds) in [(&c, &dc), (&d, &dd)] {
            let drawn: f64 = ds.iter().map(|x| length(x)).sum();
            assert!((drawn - expected_drawn(length(pts), on, off)).abs() < 1e-6);
        }
        let share =
            |pts: &[P], ds: &[Vec<P>]| ds.iter().map(|x| length(x)).sum::<f64>() / length(pts);
        assert!((share(&c, &dc) - share(&d, &dd)).abs() < 0.01);
        assert!((share(&d, &dd) - on / (on + off)).abs() < 0.02);
        // Dense data with many points per dash still yields dashes, not dots.
        assert!(dd.iter().all(|x| x.len() > 2));
    }

    #[test]
    fn short_or_degenerate_polylines() {
        assert!(dash(&[], 6.0, 4.0).is_empty());
        assert!(dash(&[(1.0, 1.0)], 6.0, 4.0).is_empty());
        // Shorter than a dash: drawn whole.
        let d = dash(&[(0.0, 0.0), (3.0, 0.0)], 6.0, 4.0);
        assert_eq!(d, vec![vec![(0.0, 0.0), (3.0, 0.0)]]);
        // Repeated points do not break it.
        let d = dash(&[(0.0, 0.0), (0.0, 0.0), (20.0, 0.0)], 6.0, 4.0);
        assert_eq!(d.len(), 2);
    }

    #[test]
    fn clipping_keeps_inside_parts() {
        let r = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 10.0,
            y1: 10.0,
        };
        let pts = [
            (-5.0, 5.0),
            (5.0, 5.0),
            (5.0, 15.0),
            (8.0, 15.0),
            (8.0, 5.0),
            (9.0, 5.0),
        ];
        let c = clip(&pts, &r);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0], vec![(0.0, 5.0), (5.0, 5.0), (5.0, 10.0)]);
        assert_eq!(c[1], vec![(8.0, 10.0), (8.0, 5.0), (9.0, 5.0)]);
        assert!(clip(&[(-1.0, -1.0), (-2.0, 20.0)], &r).is_empty());
    }

    #[test]
    fn backend_thinning_keeps_column_extremes() {
        let pts: Vec<P> = (0..1000)
            .map(|i| (i as f64 / 1000.0, (i as f64 * 0.7).sin() * 50.0))
            .collect();
        let q = to_backend(&pts, 1.0);
        assert!(q.len() <= 8, "{}", q.len());
        let (lo, hi) = (
            q.iter().map(|p| p.1).min().unwrap(),
            q.iter().map(|p| p.1).max().unwrap(),
        );
        assert_eq!((lo, hi), (-50, 50));
    }
}

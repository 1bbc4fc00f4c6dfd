//! Layout into a list of pixel-space primitives, and their output through
//! plotters' SVG and bitmap backends.

use crate::axis::{self, Map, Ticks};
use crate::font::{self, FAMILY, HEIGHT_PER_EM};
use crate::geom::{self, Rect, P};
use crate::{Dash, Error, Figure, Legend, Line, Marker, Markers, Rgb, Series, CYCLE};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, FontTransform};

// Sizes in figure px.
const EM_TITLE: f64 = 14.5;
const EM_LABEL: f64 = 13.5;
const EM_TICK: f64 = 12.0;
const EM_LEGEND: f64 = 11.5;
const PAD: f64 = 6.0;
const TICK: f64 = 4.0;
const MINOR_TICK: f64 = 2.5;
/// Text extent above and below the baseline, per em.
const ASCENT: f64 = 0.76;
const DESCENT: f64 = 0.24;
/// Height of digits, per em.
const DIGITS: f64 = 0.73;
const GRID: Rgb = Rgb(0xdc, 0xdc, 0xdc);
const GRID_MINOR: Rgb = Rgb(0xef, 0xef, 0xef);
/// Distance of the legend from the plot frame.
const LEGEND_INSET: f64 = 8.0;
const LEGEND_FRAME: Rgb = Rgb(0xb0, 0xb0, 0xb0);

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Align {
    Left,
    Center,
    Right,
}

/// A drawing primitive in figure pixels.
#[derive(Clone, Debug)]
pub(crate) enum Prim {
    Path {
        pts: Vec<P>,
        colour: Rgb,
        width: f64,
    },
    Fill {
        pts: Vec<P>,
        colour: Rgb,
    },
    Circle {
        c: P,
        r: f64,
        colour: Rgb,
        fill: bool,
    },
    Rect {
        r: Rect,
        fill: Option<Rgb>,
        stroke: Rgb,
    },
    /// Text with its baseline through `at`; rotated text reads upwards and
    /// has its baseline on the vertical through `at`.
    Text {
        text: String,
        at: P,
        em: f64,
        align: Align,
        rotated: bool,
    },
}

/// A laid-out figure.
#[derive(Debug)]
pub(crate) struct Scene {
    pub prims: Vec<Prim>,
    /// The plot area.
    #[cfg_attr(not(test), allow(dead_code))]
    pub plot: Rect,
    /// The legend box, if drawn.
    pub legend: Option<Rect>,
    /// Number of data samples under the legend box.
    pub legend_overlap: usize,
    /// Pixel samples of the drawn data.
    pub samples: Vec<P>,
    /// The y map.
    pub ym: Map,
    /// Canvas width in px: the figure's, or more when the legend is outside the plot.
    pub width: u32,
}

/// A line's drawable points: runs of (x, y, stable) split at undrawable points.
struct LineData<'a> {
    line: &'a Line,
    colour: Rgb,
    runs: Vec<Vec<(f64, f64, bool)>>,
}

struct MarkerData<'a> {
    m: &'a Markers,
    colour: Rgb,
    pts: Vec<(f64, f64)>,
}

enum Prepared<'a> {
    Line(LineData<'a>),
    Markers(MarkerData<'a>),
}

impl Prepared<'_> {
    fn points(&self) -> Box<dyn Iterator<Item = (f64, f64)> + '_> {
        match self {
            Prepared::Line(l) => Box::new(l.runs.iter().flatten().map(|p| (p.0, p.1))),
            Prepared::Markers(m) => Box::new(m.pts.iter().copied()),
        }
    }
}

fn sane(v: f64, default: f64, max: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        v.min(max)
    } else {
        default
    }
}

/// Check lengths and keep only drawable points.
fn prepare(fig: &Figure) -> Result<Vec<Prepared<'_>>, Error> {
    let (sx, sy) = (fig.x.scale, fig.y.scale);
    let ok = |x: f64, y: f64| axis::valid(x, sx) && axis::valid(y, sy);
    let mut cycle = 0;
    let mut out = Vec::new();
    for (index, s) in fig.series.iter().enumerate() {
        let mismatch = |label: &Option<String>, what, expected, got| Error::LengthMismatch {
            index,
            label: label.clone(),
            what,
            expected,
            got,
        };
        match s {
            Series::Line(l) => {
                if l.x.len() != l.y.len() {
                    return Err(mismatch(&l.label, "y values", l.x.len(), l.y.len()));
                }
                if let Some(st) = &l.stable {
                    if st.len() != l.x.len() {
                        return Err(mismatch(&l.label, "stability flags", l.x.len(), st.len()));
                    }
                }
                let colour = l.colour.unwrap_or_else(|| {
                    cycle += 1;
                    CYCLE[(cycle - 1) % CYCLE.len()]
                });
                let mut runs = Vec::new();
                let mut cur = Vec::new();
                for i in 0..l.x.len() {
                    let (x, y) = (l.x[i], l.y[i]);
                    if ok(x, y) {
                        let st = l.stable.as_ref().map_or(true, |s| s[i]);
                        cur.push((x, y, st));
                    } else if !cur.is_empty() {
                        runs.push(std::mem::take(&mut cur));
                    }
                }
                if !cur.is_empty() {
                    runs.push(cur);
                }
                out.push(Prepared::Line(LineData {
                    line: l,
                    colour,
                    runs,
                }));
            }
            Series::Markers(m) => {
                if m.x.len() != m.y.len() {
                    return Err(mismatch(&m.label, "y values", m.x.len(), m.y.len()));
                }
                let pts =
                    m.x.iter()
                        .zip(&m.y)
                        .map(|(&x, &y)| (x, y))
                        .filter(|&(x, y)| ok(x, y));
                out.push(Prepared::Markers(MarkerData {
                    m,
                    colour: m.colour.unwrap_or(Rgb::BLACK),
                    pts: pts.collect(),
                }));
            }
        }
    }
    if out.iter().all(|p| p.points().next().is_none()) {
        return Err(Error::NoData);
    }
    Ok(out)
}

/// Axis ranges (in axis units). An automatic range only considers points
/// inside the other axis' explicit range, if any are.
fn ranges(fig: &Figure, data: &[Prepared]) -> Result<[(f64, f64); 2], Error> {
    let all = || data.iter().flat_map(|p| p.points());
    let within = |r: Option<(f64, f64)>, v: f64| r.map_or(true, |(lo, hi)| v >= lo && v <= hi);
    let pick = |use_x: bool| -> Vec<f64> {
        let other = if use_x { fig.y.range } else { fig.x.range };
        let sel = |(x, y): (f64, f64)| {
            let (v, o) = if use_x { (x, y) } else { (y, x) };
            within(other, o).then_some(v)
        };
        let v: Vec<f64> = all().filter_map(sel).collect();
        if v.is_empty() {
            all().map(|(x, y)| if use_x { x } else { y }).collect()
        } else {
            v
        }
    };
    let xr = axis::range('x', fig.x.scale, fig.x.range, pick(true).into_iter())?;
    let yr = axis::range('y', fig.y.scale, fig.y.range, pick(false).into_iter())?;
    Ok([xr, yr])
}

fn max_label_width(t: &Ticks, em: f64) -> f64 {
    t.major
        .iter()
        .filter_map(|(_, l)| l.as_deref())
        .map(|l| font::text_width(l, em))
        .fold(0.0, f64::max)
}

fn text(out: &mut Vec<Prim>, s: &str, at: P, em: f64, align: Align, rotated: bool) {
    if !s.is_empty() {
        out.push(Prim::Text {
            text: s.to_string(),
            at,
            em,
            align,
            rotated,
        });
    }
}

fn line(out: &mut Vec<Prim>, a: P, b: P, colour: Rgb, width: f64) {
    out.push(Prim::Path {
        pts: vec![a, b],
        colour,
        width,
    });
}

/// Cut a pixel polyline by `dash`, clip it to `clip`, and emit it.
fn stroke(
    out: &mut Vec<Prim>,
    pts: &[P],
    dash: Dash,
    colour: Rgb,
    width: f64,
    clip: &Rect,
    samples: &mut Vec<P>,
) {
    let pieces = match dash.pattern(width) {
        None => vec![pts.to_vec()],
        Some((on, off)) => geom::dash(pts, on, off),
    };
    for piece in pieces {
        for c in geom::clip(&piece, clip) {
            geom::sample(&c, 2.0, samples);
            out.push(Prim::Path {
                pts: c,
                colour,
                width,
            });
        }
    }
}

fn marker(out: &mut Vec<Prim>, m: Marker, (cx, cy): P, size: f64, colour: Rgb, filled: bool) {
    let r = size / 2.0;
    let poly = |pts: Vec<P>, out: &mut Vec<Prim>| {
        if filled {
            out.push(Prim::Fill { pts, colour });
        } else {
            let mut pts = pts;
            pts.push(pts[0]);
            pts.push(pts[1]);
            out.push(Prim::Path {
                pts,
                colour,
                width: 1.2,
            });
        }
    };
    let tri = |dir: f64| {
        let s = 1.25 * size;
        let h = s * 3f64.sqrt() / 2.0;
        vec![
            (cx - s / 2.0, cy - dir * h / 3.0),
            (cx + s / 2.0, cy - dir * h / 3.0),
            (cx, cy + dir * 2.0 * h / 3.0),
        ]
    };
    match m {
        Marker::Circle => out.push(Prim::Circle {
            c: (cx, cy),
            r,
            colour,
            fill: filled,
        }),
        Marker::TriangleDown => poly(tri(1.0), out),
        Marker::TriangleUp => poly(tri(-1.0), out),
        Marker::Square => {
            let a = 0.9 * r;
            poly(
                vec![
                    (cx - a, cy - a),
                    (cx + a, cy - a),
                    (cx + a, cy + a),
                    (cx - a, cy + a),
                ],
                out,
            )
        }
        Marker::Cross => {
            let a = 0.8 * r;
            line(out, (cx - a, cy - a), (cx + a, cy + a), colour, 1.5);
            line(out, (cx - a, cy + a), (cx + a, cy - a), colour, 1.5);
        }
    }
}

enum Sample {
    Line {
        colour: Rgb,
        width: f64,
        dash: Dash,
    },
    Marker {
        m: Marker,
        size: f64,
        colour: Rgb,
        filled: bool,
    },
}

/// The smallest fraction of the plot height an automatic legend may leave below it
/// when the y range is raised for the data to pass under it: the range grows by at
/// most `1 / MIN_BELOW_LEGEND` (43 %); a taller legend goes outside, right of the plot.
const MIN_BELOW_LEGEND: f64 = 0.7;

/// Lay the figure out. If an automatic legend covers data in every corner
/// and the y range is automatic, the top of the range is raised just enough
/// for the data under an upper corner's legend to pass below it, if that raises it
/// by at most 43 %; otherwise the legend goes outside the plot, on its right (the
/// canvas widens by the legend's width), and the range stays the data's.
pub(crate) fn build(fig: &Figure) -> Result<Scene, Error> {
    let scene = layout(fig, None, false)?;
    let (Legend::Auto, None, Some(r)) = (fig.legend, fig.y.range, scene.legend) else {
        return Ok(scene);
    };
    if scene.legend_overlap == 0 {
        return Ok(scene);
    }
    let (plot, ym) = (scene.plot, scene.ym);
    // Fraction of the plot height left below the legend.
    let q = (plot.y1 - (r.y1 - r.y0) - LEGEND_INSET - 6.0 - plot.y0) / (plot.y1 - plot.y0);
    if q < MIN_BELOW_LEGEND {
        return layout(fig, None, true);
    }
    let width = r.x1 - r.x0;
    let spans = [
        (plot.x1 - LEGEND_INSET - width, plot.x1 - LEGEND_INSET),
        (plot.x0 + LEGEND_INSET, plot.x0 + LEGEND_INSET + width),
    ];
    let top = spans
        .iter()
        .map(|&(a, b)| {
            let y = scene
                .samples
                .iter()
                .filter(|p| p.0 >= a - 3.0 && p.0 <= b + 3.0)
                .map(|p| p.1)
                .fold(f64::INFINITY, f64::min);
            // Axis value of the highest sample under the legend.
            let t = ym.lo + (y - ym.p0) / (ym.p1 - ym.p0) * (ym.hi - ym.lo);
            ym.lo + (t - ym.lo) / q
        })
        .fold(f64::INFINITY, f64::min);
    if top.is_finite() && top > ym.hi {
        layout(fig, Some(top), false)
    } else {
        Ok(scene)
    }
}

/// Lay the figure out, with the top of an automatic y range raised to `y_top`
/// (axis units) if given, and the legend in a corner or `outside` the plot.
fn layout(fig: &Figure, y_top: Option<f64>, outside: bool) -> Result<Scene, Error> {
    let (w, h) = (fig.width as f64, fig.height as f64);
    let scale_ok = fig.png_scale.is_finite() && fig.png_scale > 0.0 && fig.png_scale <= 8.0;
    if !(100..=8000).contains(&fig.width) || !(100..=8000).contains(&fig.height) || !scale_ok {
        return Err(Error::InvalidSize {
            width: fig.width,
            height: fig.height,
            scale: fig.png_scale,
        });
    }
    font::ensure()?;
    let data = prepare(fig)?;
    let [(xlo, xhi), (ylo, mut yhi)] = ranges(fig, &data)?;
    if let Some(t) = y_top {
        yhi = yhi.max(t);
    }

    // Margins, iterated because tick labels depend on the plot size and vice versa.
    let title_bottom = fig
        .title
        .as_ref()
        .map(|_| PAD + (ASCENT + DESCENT) * EM_TITLE);
    let xtick_base = TICK + 3.0 + DIGITS * EM_TICK;
    let xlabel_base = xtick_base + DESCENT * EM_TICK + 7.0 + ASCENT * EM_LABEL;
    let ylabel_w = if fig.y.label.is_empty() {
        0.0
    } else {
        (ASCENT + DESCENT) * EM_LABEL + 7.0
    };
    let mut right: f64 = 14.0;
    let mut top = title_bottom.map_or(12.0, |b| b + 8.0);
    let mut bottom = xtick_base + DESCENT * EM_TICK + PAD;
    let (mut left, mut xt, mut yt);
    let mut iterations = 0;
    loop {
        let plot_h = (h - top - bottom).max(20.0);
        yt = axis::ticks(fig.y.scale, ylo, yhi, plot_h, 55.0);
        left = PAD + ylabel_w + max_label_width(&yt, EM_TICK) + TICK + 3.0;
        let plot_w = (w - left - right).max(20.0);
        xt = axis::ticks(fig.x.scale, xlo, xhi, plot_w, 85.0);
        // Room for the last x label, the x label row and the y factor.
        let xm = Map {
            scale: fig.x.scale,
            lo: xlo,
            hi: xhi,
            p0: left,
            p1: left + plot_w,
        };
        let overhang = xt
            .major
            .iter()
            .filter_map(|(t, l)| {
                l.as_ref()
                    .map(|l| xm.px_t(*t) + font::text_width(l, EM_TICK) / 2.0)
            })
            .fold(0.0, f64::max);
        let new_right = right.max(overhang - (w - 4.0) + right);
        let new_bottom = if fig.x.label.is_empty() && xt.factor.is_none() {
            bottom
        } else {
            xlabel_base + DESCENT * EM_LABEL + PAD
        };
        let new_top = if yt.factor.is_some() {
            top.max(title_bottom.unwrap_or(0.0) + EM_TICK + 8.0)
        } else {
            top
        };
        iterations += 1;
        if (new_right, new_bottom, new_top) == (right, bottom, top) || iterations == 4 {
            break;
        }
        (right, bottom, top) = (new_right, new_bottom, new_top);
    }
    let plot = Rect {
        x0: left,
        y0: top,
        x1: (w - right).max(left + 20.0),
        y1: (h - bottom).max(top + 20.0),
    };
    let xm = Map {
        scale: fig.x.scale,
        lo: xlo,
        hi: xhi,
        p0: plot.x0,
        p1: plot.x1,
    };
    let ym = Map {
        scale: fig.y.scale,
        lo: ylo,
        hi: yhi,
        p0: plot.y1,
        p1: plot.y0,
    };

    let mut prims = Vec::new();
    // Grid.
    let inside = |p: f64, a: f64, b: f64| p >= a.min(b) - 0.01 && p <= a.max(b) + 0.01;
    for &t in &xt.minor {
        let x = xm.px_t(t);
        line(&mut prims, (x, plot.y0), (x, plot.y1), GRID_MINOR, 1.0);
    }
    for &t in &yt.minor {
        let y = ym.px_t(t);
        line(&mut prims, (plot.x0, y), (plot.x1, y), GRID_MINOR, 1.0);
    }
    for (t, _) in &xt.major {
        let x = xm.px_t(*t);
        line(&mut prims, (x, plot.y0), (x, plot.y1), GRID, 1.0);
    }
    for (t, _) in &yt.major {
        let y = ym.px_t(*t);
        line(&mut prims, (plot.x0, y), (plot.x1, y), GRID, 1.0);
    }

    // Series: lines first, then markers.
    let mut samples: Vec<P> = Vec::new();
    let mut entries: Vec<(String, Sample)> = Vec::new();
    let to_px = |x: f64, y: f64| (xm.px(x), ym.px(y));
    for d in &data {
        if let Prepared::Line(l) = d {
            let width = sane(l.line.width, 1.5, 20.0);
            for run in &l.runs {
                for (pts, stable) in split_stability(run, to_px) {
                    let dash = match (stable, l.line.dash) {
                        (true, d) => d,
                        (false, Dash::Dashed) => Dash::Dotted,
                        (false, _) => Dash::Dashed,
                    };
                    stroke(&mut prims, &pts, dash, l.colour, width, &plot, &mut samples);
                }
            }
        }
    }
    for d in &data {
        if let Prepared::Markers(m) = d {
            let size = sane(m.m.size, 7.0, 40.0);
            for &(x, y) in &m.pts {
                let c = to_px(x, y);
                if plot.contains(c, 0.5) {
                    marker(&mut prims, m.m.marker, c, size, m.colour, m.m.filled);
                    let r = size / 2.0;
                    samples.extend([
                        c,
                        (c.0 - r, c.1 - r),
                        (c.0 + r, c.1 - r),
                        (c.0 - r, c.1 + r),
                        (c.0 + r, c.1 + r),
                    ]);
                }
            }
        }
    }
    for d in &data {
        let has_points = d.points().next().is_some();
        match d {
            Prepared::Line(l) if has_points => {
                if let Some(label) = &l.line.label {
                    let width = sane(l.line.width, 1.5, 20.0);
                    let sample = Sample::Line {
                        colour: l.colour,
                        width,
                        dash: l.line.dash,
                    };
                    entries.push((label.clone(), sample));
                }
            }
            Prepared::Markers(m) if has_points => {
                if let Some(label) = &m.m.label {
                    let size = sane(m.m.size, 7.0, 40.0);
                    let sample = Sample::Marker {
                        m: m.m.marker,
                        size,
                        colour: m.colour,
                        filled: m.m.filled,
                    };
                    entries.push((label.clone(), sample));
                }
            }
            _ => {}
        }
    }

    // Frame, ticks and labels.
    prims.push(Prim::Rect {
        r: plot,
        fill: None,
        stroke: Rgb::BLACK,
    });
    let mut last_right = f64::NEG_INFINITY;
    for (t, l) in &xt.major {
        let x = xm.px_t(*t);
        line(
            &mut prims,
            (x, plot.y1),
            (x, plot.y1 + TICK),
            Rgb::BLACK,
            1.0,
        );
        if let Some(l) = l {
            let half = font::text_width(l, EM_TICK) / 2.0;
            if x - half >= last_right + 8.0 && inside(x, plot.x0, plot.x1) {
                text(
                    &mut prims,
                    l,
                    (x, plot.y1 + xtick_base),
                    EM_TICK,
                    Align::Center,
                    false,
                );
                last_right = x + half;
            }
        }
    }
    let mut last_y = f64::INFINITY;
    for (t, l) in &yt.major {
        let y = ym.px_t(*t);
        line(
            &mut prims,
            (plot.x0 - TICK, y),
            (plot.x0, y),
            Rgb::BLACK,
            1.0,
        );
        if let Some(l) = l {
            if last_y - y >= 1.4 * EM_TICK && inside(y, plot.y0, plot.y1) {
                let at = (plot.x0 - TICK - 3.0, y + DIGITS * EM_TICK / 2.0);
                text(&mut prims, l, at, EM_TICK, Align::Right, false);
                last_y = y;
            }
        }
    }
    for &t in &xt.minor {
        let x = xm.px_t(t);
        line(
            &mut prims,
            (x, plot.y1),
            (x, plot.y1 + MINOR_TICK),
            Rgb::BLACK,
            1.0,
        );
    }
    for &t in &yt.minor {
        let y = ym.px_t(t);
        line(
            &mut prims,
            (plot.x0 - MINOR_TICK, y),
            (plot.x0, y),
            Rgb::BLACK,
            1.0,
        );
    }
    let cx = (plot.x0 + plot.x1) / 2.0;
    let cy = (plot.y0 + plot.y1) / 2.0;
    text(
        &mut prims,
        &fig.x.label,
        (cx, plot.y1 + xlabel_base),
        EM_LABEL,
        Align::Center,
        false,
    );
    if let Some(f) = &xt.factor {
        text(
            &mut prims,
            f,
            (plot.x1, plot.y1 + xlabel_base),
            EM_TICK,
            Align::Right,
            false,
        );
    }
    text(
        &mut prims,
        &fig.y.label,
        (PAD + ASCENT * EM_LABEL, cy),
        EM_LABEL,
        Align::Center,
        true,
    );
    if let Some(f) = &yt.factor {
        text(
            &mut prims,
            f,
            (plot.x0, plot.y0 - 5.0),
            EM_TICK,
            Align::Left,
            false,
        );
    }
    if let Some(t) = &fig.title {
        text(
            &mut prims,
            t,
            (cx, PAD + ASCENT * EM_TITLE),
            EM_TITLE,
            Align::Center,
            false,
        );
    }

    let (legend, legend_overlap) = if entries.is_empty() || fig.legend == Legend::Hidden {
        (None, 0)
    } else {
        let (r, n) = legend(
            &mut prims,
            &entries,
            fig.legend,
            &plot,
            &samples,
            outside.then_some(w - plot.x1),
        );
        (Some(r), n)
    };
    let width = match legend {
        Some(r) if outside => (r.x1 + PAD).ceil().max(w) as u32,
        _ => fig.width,
    };
    Ok(Scene {
        prims,
        plot,
        legend,
        legend_overlap,
        samples,
        ym,
        width,
    })
}

/// Split a run into pixel polylines of constant stability, changing halfway
/// between points of different stability.
fn split_stability(run: &[(f64, f64, bool)], to_px: impl Fn(f64, f64) -> P) -> Vec<(Vec<P>, bool)> {
    let mut out = Vec::new();
    let Some(&(x0, y0, s0)) = run.first() else {
        return out;
    };
    let mut cur = vec![to_px(x0, y0)];
    let mut state = s0;
    for &(x, y, s) in &run[1..] {
        let p = to_px(x, y);
        if s == state {
            cur.push(p);
        } else {
            let a = *cur.last().unwrap();
            let m = ((a.0 + p.0) / 2.0, (a.1 + p.1) / 2.0);
            cur.push(m);
            out.push((std::mem::replace(&mut cur, vec![m, p]), state));
            state = s;
        }
    }
    out.push((cur, state));
    out
}

/// Draw the legend box in the requested (or least crowded) corner, or right of the
/// plot at `outside` px from it. Returns the box and the number of data samples it covers.
fn legend(
    out: &mut Vec<Prim>,
    entries: &[(String, Sample)],
    pos: Legend,
    plot: &Rect,
    samples: &[P],
    outside: Option<f64>,
) -> (Rect, usize) {
    let (pad_x, pad_y, sample_w, gap, inset) = (7.0, 4.0, 28.0, 6.0, LEGEND_INSET);
    let row = 1.5 * EM_LEGEND;
    let text_w = entries
        .iter()
        .map(|(l, _)| font::text_width(l, EM_LEGEND))
        .fold(0.0, f64::max);
    let bw = 2.0 * pad_x + sample_w + gap + text_w;
    let bh = 2.0 * pad_y + row * entries.len() as f64;
    let at = |p: Legend| {
        let left = plot.x0 + inset;
        let right = plot.x1 - inset - bw;
        let upper = plot.y0 + inset;
        let lower = plot.y1 - inset - bh;
        let (x0, y0) = match p {
            Legend::UpperLeft => (left, upper),
            Legend::LowerRight => (right, lower),
            Legend::LowerLeft => (left, lower),
            _ => (right, upper),
        };
        Rect {
            x0,
            y0,
            x1: x0 + bw,
            y1: y0 + bh,
        }
    };
    let corners = [
        Legend::UpperRight,
        Legend::UpperLeft,
        Legend::LowerRight,
        Legend::LowerLeft,
    ];
    let score = |r: &Rect| samples.iter().filter(|&&p| r.contains(p, 3.0)).count();
    let r = if let Some(gap) = outside {
        Rect {
            x0: plot.x1 + gap,
            y0: plot.y0,
            x1: plot.x1 + gap + bw,
            y1: plot.y0 + bh,
        }
    } else if pos == Legend::Auto {
        corners.iter().map(|&c| at(c)).min_by_key(score).unwrap()
    } else {
        at(pos)
    };
    let overlap = score(&r);
    out.push(Prim::Rect {
        r,
        fill: Some(Rgb::WHITE),
        stroke: LEGEND_FRAME,
    });
    for (i, (label, sample)) in entries.iter().enumerate() {
        let yc = r.y0 + pad_y + (i as f64 + 0.5) * row;
        let (xs0, xs1) = (r.x0 + pad_x, r.x0 + pad_x + sample_w);
        match *sample {
            Sample::Line {
                colour,
                width,
                dash,
            } => {
                let mut ignore = Vec::new();
                let big = Rect {
                    x0: 0.0,
                    y0: 0.0,
                    x1: f64::MAX,
                    y1: f64::MAX,
                };
                stroke(
                    out,
                    &[(xs0, yc), (xs1, yc)],
                    dash,
                    colour,
                    width.min(row / 3.0),
                    &big,
                    &mut ignore,
                );
            }
            Sample::Marker {
                m,
                size,
                colour,
                filled,
            } => {
                marker(
                    out,
                    m,
                    ((xs0 + xs1) / 2.0, yc),
                    size.min(0.8 * row),
                    colour,
                    filled,
                );
            }
        }
        let at = (xs1 + gap, yc + DIGITS * EM_LEGEND / 2.0);
        text(out, label, at, EM_LEGEND, Align::Left, false);
    }
    (r, overlap)
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Svg,
    Png,
}

fn draw_err<E: std::fmt::Display>(e: E) -> Error {
    Error::Draw(e.to_string())
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn ipt(p: P, k: f64) -> (i32, i32) {
    ((p.0 * k).round() as i32, (p.1 * k).round() as i32)
}

/// Draw the scene, `k` backend px per figure px.
fn emit<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &Scene,
    k: f64,
    kind: Kind,
) -> Result<(), Error> {
    let width = |w: f64| ((w * k).round() as u32).max(1);
    for p in &scene.prims {
        match p {
            Prim::Path {
                pts,
                colour,
                width: w,
            } => {
                let q = geom::to_backend(pts, k);
                let bw = width(*w);
                let style = rgb(*colour).stroke_width(bw);
                if q.len() < 2 {
                    continue;
                }
                if kind == Kind::Svg || bw == 1 || q.len() == 2 {
                    root.draw(&PathElement::new(q, style)).map_err(draw_err)?;
                } else {
                    // plotters fills a wide polyline as one polygon, which
                    // leaves holes where the line folds back on itself: draw
                    // it segment by segment, with round joins.
                    for s in q.windows(2) {
                        root.draw(&PathElement::new(s.to_vec(), style))
                            .map_err(draw_err)?;
                    }
                    let join = rgb(*colour).filled();
                    for &v in &q[1..q.len() - 1] {
                        root.draw(&Circle::new(v, bw / 2, join)).map_err(draw_err)?;
                    }
                }
            }
            Prim::Fill { pts, colour } => {
                let q: Vec<_> = pts.iter().map(|&p| ipt(p, k)).collect();
                root.draw(&Polygon::new(q, rgb(*colour).filled()))
                    .map_err(draw_err)?;
            }
            Prim::Circle { c, r, colour, fill } => {
                let style = if *fill {
                    rgb(*colour).filled()
                } else {
                    rgb(*colour).stroke_width(width(1.2))
                };
                let radius = ((r * k).round() as u32).max(1);
                root.draw(&Circle::new(ipt(*c, k), radius, style))
                    .map_err(draw_err)?;
            }
            Prim::Rect { r, fill, stroke } => {
                let corners = [ipt((r.x0, r.y0), k), ipt((r.x1, r.y1), k)];
                if let Some(fill) = fill {
                    root.draw(&Rectangle::new(corners, rgb(*fill).filled()))
                        .map_err(draw_err)?;
                }
                let style = rgb(*stroke).stroke_width(width(1.0));
                root.draw(&Rectangle::new(corners, style))
                    .map_err(draw_err)?;
            }
            Prim::Text {
                text,
                at,
                em,
                align,
                rotated,
            } => {
                // Both backends anchor text at its top (VPos::Top); the baseline
                // then lies `drop` below the anchor.
                let (size, drop) = match kind {
                    Kind::Svg => (em * 1.24, 0.76 * em),
                    Kind::Png => (em * HEIGHT_PER_EM, em * HEIGHT_PER_EM / 2.0),
                };
                let mut font = FontDesc::new(FontFamily::Name(FAMILY), size * k, FontStyle::Normal);
                let anchor = if *rotated {
                    font = font.transform(FontTransform::Rotate270);
                    (at.0 - drop, at.1)
                } else {
                    (at.0, at.1 - drop)
                };
                let h = match align {
                    Align::Left => HPos::Left,
                    Align::Center => HPos::Center,
                    Align::Right => HPos::Right,
                };
                let style = font.color(&BLACK).pos(Pos::new(h, VPos::Top));
                root.draw(&Text::new(text.as_str(), ipt(anchor, k), style))
                    .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

/// Render to an SVG document.
pub(crate) fn svg(fig: &Figure) -> Result<String, Error> {
    let scene = build(fig)?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (scene.width, fig.height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        emit(&root, &scene, 1.0, Kind::Svg)?;
        root.present().map_err(draw_err)?;
    }
    Ok(s)
}

/// Supersampling factor of PNG output: drawn at this multiple, then averaged down.
const SUPERSAMPLE: u32 = 2;

/// Render to PNG bytes.
pub(crate) fn png(fig: &Figure) -> Result<Vec<u8>, Error> {
    let scene = build(fig)?;
    let s = fig.png_scale;
    let (w, h) = (
        (scene.width as f64 * s).round() as u32,
        (fig.height as f64 * s).round() as u32,
    );
    if !(16..=8000).contains(&w) || !(16..=8000).contains(&h) {
        return Err(Error::InvalidSize {
            width: fig.width,
            height: fig.height,
            scale: s,
        });
    }
    // Large images need no antialiasing, and their 2x buffer would be huge.
    let n = if w * h <= 4_000_000 { SUPERSAMPLE } else { 1 };
    let (bw, bh) = (w * n, h * n);
    let mut big = vec![255u8; (bw * bh * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        emit(&root, &scene, s * n as f64, Kind::Png)?;
        root.present().map_err(draw_err)?;
    }
    let small = downsample(&big, bw as usize, bh as usize, n as usize);
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| Error::Encode(e.to_string()))?;
        writer
            .write_image_data(&small)
            .map_err(|e| Error::Encode(e.to_string()))?;
    }
    Ok(out)
}

/// Average `n` x `n` blocks of an RGB image.
fn downsample(src: &[u8], w: usize, h: usize, n: usize) -> Vec<u8> {
    let (sw, sh) = (w / n, h / n);
    let mut out = vec![0u8; sw * sh * 3];
    for y in 0..sh {
        for x in 0..sw {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..n {
                    for dx in 0..n {
                        sum += src[((y * n + dy) * w + x * n + dx) * 3 + c] as u32;
                    }
                }
                out[(y * sw + x) * 3 + c] = ((sum + (n * n / 2) as u32) / (n * n) as u32) as u8;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scale;

    fn paths(s: &Scene, colour: Rgb) -> usize {
        s.prims
            .iter()
            .filter(|p| matches!(p, Prim::Path { colour: c, .. } if *c == colour))
            .count()
    }

    #[test]
    fn stability_runs_split_halfway() {
        let run = [
            (0.0, 0.0, true),
            (2.0, 0.0, true),
            (4.0, 0.0, false),
            (6.0, 0.0, false),
            (8.0, 0.0, true),
        ];
        let s = split_stability(&run, |x, y| (x, y));
        assert_eq!(s.len(), 3);
        assert_eq!(s[0], (vec![(0.0, 0.0), (2.0, 0.0), (3.0, 0.0)], true));
        assert_eq!(
            s[1],
            (vec![(3.0, 0.0), (4.0, 0.0), (6.0, 0.0), (7.0, 0.0)], false)
        );
        assert_eq!(s[2], (vec![(7.0, 0.0), (8.0, 0.0)], true));
    }

    #[test]
    fn unstable_part_is_dashed_in_the_same_colour() {
        let x: Vec<f64> = (0..=1000).map(|i| i as f64 / 1000.0).collect();
        let y: Vec<f64> = x.iter().map(|v| v * v).collect();
        let st: Vec<bool> = x.iter().map(|&v| !(0.4..0.6).contains(&v)).collect();
        let c = Rgb(1, 2, 3);
        let mut fig = Figure::new().legend(Legend::Hidden);
        fig.add(Line::new(&x, &y).stability(&st).colour(c));
        let s = build(&fig).unwrap();
        // Two solid runs plus many dashes.
        assert!(paths(&s, c) > 10, "{}", paths(&s, c));
        let mut fig = Figure::new().legend(Legend::Hidden);
        fig.add(Line::new(&x, &y).colour(c));
        assert_eq!(paths(&build(&fig).unwrap(), c), 1);
    }

    #[test]
    fn bad_points_are_dropped_and_empty_figures_fail() {
        let nan = f64::NAN;
        let mut fig = Figure::new().y_scale(Scale::Log10);
        fig.add(Line::new(&[nan, nan], &[1.0, 2.0]));
        fig.add(Line::new(&[1.0, 2.0, 3.0], &[-1.0, 0.0, f64::INFINITY]));
        assert!(matches!(build(&fig), Err(Error::NoData)));
        assert!(matches!(Figure::new().to_svg(), Err(Error::NoData)));
        // One good point is enough; a NaN breaks the line in two.
        let c = Rgb(9, 9, 9);
        let mut fig = Figure::new().y_scale(Scale::Log10);
        fig.add(Line::new(&[1.0, 2.0, 3.0, 4.0, 5.0], &[1.0, 2.0, nan, 4.0, 5.0]).colour(c));
        assert_eq!(paths(&build(&fig).unwrap(), c), 2);
        let mut fig = Figure::new();
        fig.add(Markers::new(&[1.0], &[1.0], Marker::Square));
        assert!(build(&fig).is_ok());
    }

    #[test]
    fn length_mismatch_and_bad_sizes_are_reported() {
        let mut fig = Figure::new();
        fig.add(Line::new(&[1.0, 2.0], &[1.0]).label("a"));
        let e = build(&fig).unwrap_err();
        assert!(e.to_string().contains("\"a\""), "{e}");
        let mut fig = Figure::new();
        fig.add(Line::new(&[1.0, 2.0], &[1.0, 2.0]).stability(&[true]));
        assert!(matches!(
            build(&fig),
            Err(Error::LengthMismatch {
                what: "stability flags",
                ..
            })
        ));
        let mut fig = Figure::new().size(10, 10);
        fig.add(Line::new(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(matches!(build(&fig), Err(Error::InvalidSize { .. })));
        let mut fig = Figure::new().png_scale(f64::NAN);
        fig.add(Line::new(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(matches!(fig.to_png(), Err(Error::InvalidSize { .. })));
    }

    #[test]
    fn zero_width_data_and_explicit_ranges() {
        let mut fig = Figure::new().x_scale(Scale::Log10).y_scale(Scale::Log10);
        fig.add(Line::new(&[3.0, 3.0], &[2.0, 2.0]));
        assert!(build(&fig).is_ok());
        let mut fig = Figure::new().y_range(1.0, 1.0);
        fig.add(Line::new(&[0.0, 1.0], &[0.0, 1.0]));
        assert!(matches!(
            build(&fig),
            Err(Error::InvalidRange { axis: 'y', .. })
        ));
    }

    #[test]
    fn clipped_to_an_explicit_range() {
        let x: Vec<f64> = (0..200).map(|i| i as f64 / 10.0).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin() * 10.0).collect();
        let mut fig = Figure::new().x_range(2.0, 8.0).y_range(-5.0, 5.0);
        fig.add(Line::new(&x, &y));
        let s = build(&fig).unwrap();
        for p in &s.prims {
            if let Prim::Path { pts, colour, .. } = p {
                if *colour == CYCLE[0] {
                    assert!(pts.iter().all(|&q| s.plot.contains(q, 1e-9)));
                }
            }
        }
    }

    #[test]
    fn automatic_legend_avoids_the_data() {
        // Data fills the upper right; the legend should go elsewhere.
        let x: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
        let y: Vec<f64> = x.iter().map(|v| v.powi(6)).collect();
        let mut fig = Figure::new();
        fig.add(Line::new(&x, &y).label("steep"));
        fig.add(Markers::new(&[0.9, 0.95, 1.0], &[1.0, 1.0, 1.0], Marker::Circle).label("top"));
        let s = build(&fig).unwrap();
        let r = s.legend.unwrap();
        assert!(r.x0 < (s.plot.x0 + s.plot.x1) / 2.0, "{r:?}");
        let fig = fig.legend(Legend::LowerRight);
        let r = build(&fig).unwrap().legend.unwrap();
        assert!(r.x1 > (s.plot.x0 + s.plot.x1) / 2.0 && r.y1 > (s.plot.y0 + s.plot.y1) / 2.0);
    }

    #[test]
    fn extreme_values_do_not_panic() {
        let tiny = f64::MIN_POSITIVE;
        let cases: [(&[f64], &[f64]); 6] = [
            (&[0.0, 1.0], &[1e300, -1e300]),
            (&[0.0, 1.0], &[f64::MAX, f64::MIN]),
            (&[0.0, 1.0], &[tiny, 2.0 * tiny]),
            (&[0.0, 1.0], &[1e10, 1e10 * (1.0 + 1e-11)]),
            (&[1e-320, 1e300], &[1.0, 1.0]),
            (&[-0.0, 0.0], &[5e-324, 5e-324]),
        ];
        for (x, y) in cases {
            for scale in [Scale::Linear, Scale::Log10] {
                let mut fig = Figure::new().x_scale(scale).y_scale(scale);
                fig.add(Line::new(x, y).label("l"));
                fig.add(Markers::new(x, y, Marker::Cross));
                let _ = fig.to_svg(); // may fail with NoData or InvalidRange, never panic
            }
        }
    }

    #[test]
    fn crowded_corners_raise_the_y_range() {
        let x: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let mut fig = Figure::new();
        fig.add(Line::new(&x, &vec![1.0; 50]).label("top"));
        fig.add(Line::new(&x, &vec![0.0; 50]).label("bottom"));
        let s = build(&fig).unwrap();
        assert_eq!(s.legend_overlap, 0);
        assert!(s.ym.hi > 1.1, "{}", s.ym.hi);
        // Not with a fixed range or a fixed corner.
        let s = build(&fig.clone().y_range(-0.1, 1.1)).unwrap();
        assert!(s.legend_overlap > 0);
        let s = build(&fig.legend(Legend::UpperLeft)).unwrap();
        assert!(s.legend_overlap > 0 && s.ym.hi < 1.1);
    }

    #[test]
    fn a_tall_legend_goes_outside_instead_of_doubling_the_range() {
        // Figure 5(b)'s case: curves rising to 25 at both ends of the x range under a
        // nine-entry legend. Raising the range for the legend would double it (to 50);
        // the legend goes right of the plot and the axis ends within a tick of 25.
        let x: Vec<f64> = (0..=100).map(|i| 0.6 + 1.8 * i as f64 / 100.0).collect();
        let mut fig = Figure::new();
        for k in 0..9 {
            let y: Vec<f64> = x
                .iter()
                .map(|&w| 2.0 + 23.0 * ((w - 1.5).abs() / 0.9).powi(2) * (1.0 - 0.02 * k as f64))
                .collect();
            fig.add(Line::new(&x, &y).label(format!("curve number {k}")));
        }
        let s = build(&fig).unwrap();
        assert!(s.ym.hi >= 25.0 && s.ym.hi <= 30.0, "{}", s.ym.hi);
        let r = s.legend.unwrap();
        assert!(r.x0 > s.plot.x1, "legend {r:?} inside plot {:?}", s.plot);
        assert_eq!(s.legend_overlap, 0);
        assert!(s.width > 600 && r.x1 < s.width as f64);
        // The drawn files have the wider canvas.
        let svg = fig.to_svg().unwrap();
        assert!(
            svg.contains(&format!("width=\"{}\"", s.width)),
            "{}",
            &svg[..200]
        );
        // A short legend still only raises the range a little.
        let mut small = Figure::new();
        small.add(Line::new(&x, &vec![25.0; x.len()]).label("top"));
        small.add(Line::new(&x, &vec![0.0; x.len()]).label("bottom"));
        let s = build(&small).unwrap();
        assert!(s.ym.hi > 25.0 && s.ym.hi < 25.0 * 1.43 + 1.0, "{}", s.ym.hi);
        assert_eq!(s.width, 600);
    }

    #[test]
    fn downsample_averages_blocks() {
        let src = [0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255];
        assert_eq!(downsample(&src, 2, 2, 2), vec![191, 191, 191]);
    }
}

//! The figures the commands draw, built from engine results with `nppf-plot`: frequency
//! responses (stable solid, unstable dashed, ● folds, ∇ Neimark-Sacker points, ■ period
//! doubling, ▲ branch points, ◆-like squares for quasi-periodic maxima), time series and sweeps.

use std::path::Path;

use anyhow::{bail, Context, Result};
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::frf::FrequencyResponse;
use nppf_plot::{Dash, Figure, Line, Marker, Markers, Rgb, CYCLE};
use nppf_ppf::loci::{CriticalKind, FoldPoint, Loci};

/// A frequency-response figure being assembled: curves first, bifurcation markers (one
/// legend entry per kind, whatever the number of curves) added by [`FrfPlot::finish`].
pub struct FrfPlot {
    figure: Figure,
    curves: usize,
    folds: (Vec<f64>, Vec<f64>),
    neimark_sacker: (Vec<f64>, Vec<f64>),
    doubling: (Vec<f64>, Vec<f64>),
    branch_points: (Vec<f64>, Vec<f64>),
    quasi_periodic: (Vec<f64>, Vec<f64>),
    /// A point of a curve with unstable parts, if any: where the legend's
    /// "unstable (dashed)" entry is anchored (it draws nothing).
    unstable: Option<(f64, f64)>,
}

impl FrfPlot {
    pub fn new(x_label: &str, y_label: &str) -> Self {
        Self {
            figure: Figure::new().x_label(x_label).y_label(y_label),
            curves: 0,
            folds: Default::default(),
            neimark_sacker: Default::default(),
            doubling: Default::default(),
            branch_points: Default::default(),
            quasi_periodic: Default::default(),
            unstable: None,
        }
    }

    fn next_colour(&self) -> Rgb {
        CYCLE[self.curves % CYCLE.len()]
    }

    /// Adds a continued branch with `amplitude(x)` on the y axis and its bifurcations.
    pub fn add_response(
        &mut self,
        response: &FrequencyResponse,
        amplitude: impl Fn(&[f64]) -> f64,
        label: &str,
    ) -> &mut Self {
        let colour = self.next_colour();
        self.curves += 1;
        self.draw(response, amplitude, label, colour, 1.5)
    }

    /// Adds a branch that belongs to the previous curve (an isola of the same parameters):
    /// same colour, thinner line, its own legend entry.
    pub fn add_companion(
        &mut self,
        response: &FrequencyResponse,
        amplitude: impl Fn(&[f64]) -> f64,
        label: &str,
    ) -> &mut Self {
        let colour = CYCLE[self.curves.saturating_sub(1) % CYCLE.len()];
        self.draw(response, amplitude, label, colour, 1.0)
    }

    fn draw(
        &mut self,
        response: &FrequencyResponse,
        amplitude: impl Fn(&[f64]) -> f64,
        label: &str,
        colour: Rgb,
        width: f64,
    ) -> &mut Self {
        let pts = response.points();
        let x: Vec<f64> = pts.iter().map(|p| p.omega).collect();
        let y: Vec<f64> = pts.iter().map(|p| amplitude(&p.x)).collect();
        let mut line = Line::new(&x, &y).label(label).colour(colour).width(width);
        if !response.floquet.is_empty() {
            let stable: Vec<bool> = (0..pts.len())
                .map(|i| response.stable(i).unwrap_or(true))
                .collect();
            if let Some(i) = stable.iter().position(|s| !s) {
                self.unstable.get_or_insert((x[i], y[i]));
            }
            line = line.stability(&stable);
        }
        self.figure.add(line);
        for b in &response.bifurcations {
            let set = match b.kind {
                BifurcationKind::Fold => &mut self.folds,
                BifurcationKind::NeimarkSacker => &mut self.neimark_sacker,
                BifurcationKind::PeriodDoubling => &mut self.doubling,
                BifurcationKind::BranchPoint => &mut self.branch_points,
            };
            set.0.push(b.omega);
            set.1.push(amplitude(&b.x));
        }
        self
    }

    /// Adds maxima of quasi-periodic responses found by time integration.
    pub fn add_quasi_periodic(&mut self, omega: &[f64], max: &[f64]) -> &mut Self {
        self.quasi_periodic.0.extend_from_slice(omega);
        self.quasi_periodic.1.extend_from_slice(max);
        self
    }

    /// The figure with its markers, and a legend entry saying that dashed is unstable
    /// when a curve has unstable parts.
    pub fn finish(mut self) -> Figure {
        if let Some((x, y)) = self.unstable {
            self.figure.add(
                Line::new(&[x], &[y])
                    .colour(Rgb::GREY)
                    .dash(Dash::Dashed)
                    .label("dashed: unstable"),
            );
        }
        let sets = [
            (&self.folds, Marker::Circle, "fold bifurcation", true),
            (
                &self.neimark_sacker,
                Marker::TriangleDown,
                "Neimark-Sacker bifurcation",
                true,
            ),
            (&self.doubling, Marker::Square, "period doubling", true),
            (
                &self.branch_points,
                Marker::TriangleUp,
                "branch point",
                true,
            ),
            (
                &self.quasi_periodic,
                Marker::Square,
                "quasi-periodic (max, time integration)",
                false,
            ),
        ];
        for (set, marker, label, filled) in sets {
            if !set.0.is_empty() {
                self.figure.add(
                    Markers::new(&set.0, &set.1, marker)
                        .label(label)
                        .filled(filled)
                        .size(if filled { 7.0 } else { 5.0 }),
                );
            }
        }
        self.figure
    }
}

/// A plain x-y figure with one line per series `(label, x, y)`.
pub fn lines(x_label: &str, y_label: &str, series: &[(&str, &[f64], &[f64])]) -> Figure {
    let mut fig = Figure::new().x_label(x_label).y_label(y_label);
    for (i, (label, x, y)) in series.iter().enumerate() {
        let mut line = Line::new(x, y).colour(CYCLE[i % CYCLE.len()]);
        if !label.is_empty() {
            line = line.label(*label);
        }
        fig.add(line);
    }
    fig
}

/// Saves a figure (SVG or PNG by the extension) atomically
/// ([`crate::output::atomic_write`]), with the path in any error.
pub fn save(figure: &Figure, path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("svg") => figure.to_svg().map(String::into_bytes),
        Some("png") => figure.to_png(),
        _ => bail!(
            "cannot write the plot {}: the file name must end in .svg or .png",
            path.display()
        ),
    }
    .with_context(|| format!("cannot draw the plot {}", path.display()))?;
    crate::output::atomic_write_bytes(path, &bytes)
        .with_context(|| format!("cannot write the plot {}", path.display()))
}

/// A DOF name with a subscript digit for plots: `y1` → `y₁`, `q0` → `q₀`.
pub fn pretty(name: &str) -> String {
    const SUB: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];
    name.chars()
        .map(|c| c.to_digit(10).map_or(c, |d| SUB[d as usize]))
        .collect()
}

/// Reduces a long record to at most `2 * buckets` points that keep its extremes: the
/// smallest and largest value of each bucket of samples, in their order. A dense
/// oscillation then draws as the band it fills.
pub fn min_max(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let size = n.div_ceil(buckets.max(1)).max(1);
    if size <= 2 {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for start in (0..n).step_by(size) {
        let end = (start + size).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            xs.push(x[i]);
            ys.push(y[i]);
        }
    }
    (xs, ys)
}

/// One line per curve of `points`, the first labelled `label`.
pub fn add_curves(fig: &mut Figure, points: &[FoldPoint], colour: Rgb, dash: Dash, label: String) {
    let mut curves: Vec<usize> = points.iter().map(|f| f.curve).collect();
    curves.dedup();
    for (i, curve) in curves.into_iter().enumerate() {
        let (w, d): (Vec<f64>, Vec<f64>) = points
            .iter()
            .filter(|f| f.curve == curve)
            .map(|f| (f.omega, f.parameter))
            .unzip();
        let mut line = Line::new(&w, &d).colour(colour).dash(dash);
        if i == 0 {
            line = line.label(label.clone());
        }
        fig.add(line);
    }
}

/// The fold loci of `l` (solid) and its Neimark-Sacker loci (dashed), one line per
/// curve, with the isola's births, merges and the cusps as markers, labelled with
/// `suffix`.
pub fn add_loci(fig: &mut Figure, l: &Loci, colour: Rgb, suffix: &str) {
    add_curves(
        fig,
        &l.fold_locus,
        colour,
        Dash::Solid,
        format!("fold loci{suffix}"),
    );
    add_curves(
        fig,
        &l.neimark_sacker_locus,
        colour,
        Dash::Dashed,
        format!("Neimark-Sacker loci{suffix}"),
    );
    for (kind, marker, name) in [
        (CriticalKind::IsolaBirth, Marker::Circle, "isola born"),
        (CriticalKind::Split, Marker::TriangleUp, "isola splits off"),
        (CriticalKind::Merge, Marker::Square, "isola merges"),
        (CriticalKind::IsolaDeath, Marker::TriangleDown, "isola dies"),
        (CriticalKind::Cusp, Marker::Cross, "cusp"),
    ] {
        let (w, d): (Vec<f64>, Vec<f64>) = l
            .critical
            .iter()
            .filter(|c| c.kind == kind)
            .map(|c| (c.point.omega, c.point.parameter))
            .unzip();
        if !w.is_empty() {
            fig.add(
                Markers::new(&w, &d, marker)
                    .colour(colour)
                    .size(6.0)
                    .label(format!("{name}{suffix}")),
            );
        }
    }
}

//! The figure description: axes, series and output.

use crate::{render, Dash, Error, Legend, Marker, Rgb, Scale};
use std::path::Path;

/// One axis: label, scale and optional range.
#[derive(Clone, Debug, Default)]
pub(crate) struct Axis {
    pub label: String,
    pub scale: Scale,
    pub range: Option<(f64, f64)>,
}

/// A single-panel figure, written to SVG or PNG.
///
/// Settings are builder methods consuming `self`; series are added with
/// [`Figure::add`]. Nothing is checked until the figure is rendered.
///
/// ```
/// use nppf_plot::{Figure, Line, Marker, Markers, Scale};
/// let w = [0.8, 0.9, 1.0, 1.1, 1.2];
/// let y = [2.0, 6.0, 4.0, 7.0, 1.5];
/// let mut fig = Figure::new()
///     .x_label("Ω (normalised)")
///     .y_label("|y₁|")
///     .y_scale(Scale::Log10);
/// fig.add(Line::new(&w, &y).stability(&[true, true, false, true, true]).label("NPPF"))
///     .add(Markers::new(&[1.1], &[7.0], Marker::Circle).label("fold"));
/// let svg = fig.to_svg()?;
/// assert!(svg.contains("NPPF"));
/// # Ok::<(), nppf_plot::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Figure {
    pub(crate) title: Option<String>,
    pub(crate) x: Axis,
    pub(crate) y: Axis,
    pub(crate) legend: Legend,
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) png_scale: f64,
    pub(crate) series: Vec<Series>,
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: None,
            x: Axis::default(),
            y: Axis::default(),
            legend: Legend::Auto,
            width: 600,
            height: 420,
            png_scale: 1.0,
            series: Vec::new(),
        }
    }
}

impl Figure {
    /// An empty 600 x 420 px figure with linear axes and an automatic legend.
    pub fn new() -> Self {
        Self::default()
    }
    /// Title above the plot.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }
    /// x-axis label, e.g. `"Ω (normalised)"` or `"f (Hz)"`.
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x.label = label.into();
        self
    }
    /// y-axis label, e.g. `"|y₁|"` or `"x/F (m/N)"`.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y.label = label.into();
        self
    }
    /// x-axis scale (linear by default).
    pub fn x_scale(mut self, scale: Scale) -> Self {
        self.x.scale = scale;
        self
    }
    /// y-axis scale (linear by default).
    pub fn y_scale(mut self, scale: Scale) -> Self {
        self.y.scale = scale;
        self
    }
    /// Fixed x range (data outside is clipped); automatic otherwise.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x.range = Some((lo, hi));
        self
    }
    /// Fixed y range (data outside is clipped); automatic otherwise.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y.range = Some((lo, hi));
        self
    }
    /// Legend position ([`Legend::Auto`] by default).
    pub fn legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }
    /// Size in px (SVG user units); 600 x 420 by default, about one paper column.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
    /// Pixel density of PNG output: 2.0 gives a 1200 x 840 image of the same
    /// figure (default 1.0). SVG output is unaffected.
    pub fn png_scale(mut self, scale: f64) -> Self {
        self.png_scale = scale;
        self
    }
    /// Add a series. Lines take the next colour of [`CYCLE`](crate::CYCLE)
    /// unless given one; markers are black unless given a colour. Lines are
    /// drawn first, then markers, each in the order added.
    pub fn add(&mut self, series: impl Into<Series>) -> &mut Self {
        self.series.push(series.into());
        self
    }

    /// Render to an SVG document.
    pub fn to_svg(&self) -> Result<String, Error> {
        render::svg(self)
    }
    /// Render to PNG file contents.
    pub fn to_png(&self) -> Result<Vec<u8>, Error> {
        render::png(self)
    }
    /// Render and write to `path`; the format follows its extension, `.svg` or `.png`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let bytes = match ext.as_deref() {
            Some("svg") => self.to_svg()?.into_bytes(),
            Some("png") => self.to_png()?,
            _ => return Err(Error::UnknownExtension(path.to_path_buf())),
        };
        std::fs::write(path, bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// A series of a [`Figure`].
#[derive(Clone, Debug)]
pub enum Series {
    /// A polyline.
    Line(Line),
    /// Unconnected markers.
    Markers(Markers),
}

impl From<Line> for Series {
    fn from(l: Line) -> Self {
        Series::Line(l)
    }
}

impl From<Markers> for Series {
    fn from(m: Markers) -> Self {
        Series::Markers(m)
    }
}

/// A polyline through (x, y) points, optionally with a stability flag per point.
///
/// Points that cannot be drawn (non-finite, or non-positive on a log axis)
/// break the line.
#[derive(Clone, Debug)]
pub struct Line {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) stable: Option<Vec<bool>>,
    pub(crate) colour: Option<Rgb>,
    pub(crate) width: f64,
    pub(crate) dash: Dash,
    pub(crate) label: Option<String>,
}

impl Line {
    /// A solid line, 1.5 px wide, through the points `(x[i], y[i])`.
    pub fn new(x: &[f64], y: &[f64]) -> Self {
        Line {
            x: x.to_vec(),
            y: y.to_vec(),
            stable: None,
            colour: None,
            width: 1.5,
            dash: Dash::Solid,
            label: None,
        }
    }
    /// Legend label.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
    /// Colour (else the next of the cycle).
    pub fn colour(mut self, colour: Rgb) -> Self {
        self.colour = Some(colour);
        self
    }
    /// Width in px.
    pub fn width(mut self, width: f64) -> Self {
        self.width = width;
        self
    }
    /// Stroke pattern ([`Dash::Solid`] by default).
    pub fn dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }
    /// Frequency-response style: runs of stable points are drawn with the
    /// line's own pattern, unstable runs dashed (dotted if the line is itself
    /// dashed), in the same colour and with one legend entry. A change of
    /// stability is placed halfway between the two points.
    pub fn stability(mut self, stable: &[bool]) -> Self {
        self.stable = Some(stable.to_vec());
        self
    }
}

/// Markers at (x, y) points; points that cannot be drawn are skipped.
#[derive(Clone, Debug)]
pub struct Markers {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) marker: Marker,
    pub(crate) size: f64,
    pub(crate) colour: Option<Rgb>,
    pub(crate) filled: bool,
    pub(crate) label: Option<String>,
}

impl Markers {
    /// Filled black markers, 7 px across.
    pub fn new(x: &[f64], y: &[f64], marker: Marker) -> Self {
        Markers {
            x: x.to_vec(),
            y: y.to_vec(),
            marker,
            size: 7.0,
            colour: None,
            filled: true,
            label: None,
        }
    }
    /// Legend label.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
    /// Colour (black by default).
    pub fn colour(mut self, colour: Rgb) -> Self {
        self.colour = Some(colour);
        self
    }
    /// Size across in px.
    pub fn size(mut self, size: f64) -> Self {
        self.size = size;
        self
    }
    /// Filled (default) or outlined; crosses are always strokes.
    pub fn filled(mut self, filled: bool) -> Self {
        self.filled = filled;
        self
    }
}

//! Colours, line dashes, marker shapes, axis scales and legend positions.

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black.
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    /// White.
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    /// Mid grey.
    pub const GREY: Rgb = Rgb(128, 128, 128);

    /// Colour from `0xRRGGBB`.
    pub const fn hex(rgb: u32) -> Rgb {
        Rgb((rgb >> 16) as u8, (rgb >> 8) as u8, rgb as u8)
    }
}

/// Default colour cycle for lines: the Okabe-Ito palette (colour-blind safe,
/// distinct in greyscale print), without its yellow, which is too light on white.
pub const CYCLE: [Rgb; 7] = [
    Rgb::hex(0x0072B2), // blue
    Rgb::hex(0xD55E00), // vermillion
    Rgb::hex(0x009E73), // bluish green
    Rgb::hex(0xCC79A7), // reddish purple
    Rgb::hex(0xE69F00), // orange
    Rgb::hex(0x56B4E9), // sky blue
    Rgb::BLACK,
];

/// How a line is stroked. Dashes are cut by arclength in pixel space, so they
/// look the same however densely the line is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Dash {
    /// Continuous line.
    #[default]
    Solid,
    /// Dashes of 4 line widths, gaps of 2.7 (6 px on, 4 px off at the default width).
    Dashed,
    /// Square dots one line width long, gaps of 2 widths.
    Dotted,
}

impl Dash {
    /// (on, off) lengths in px for a line of `width` px; `None` for solid.
    pub(crate) fn pattern(self, width: f64) -> Option<(f64, f64)> {
        let w = width.max(1.5);
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some((4.0 * w, 2.7 * w)),
            Dash::Dotted => Some((width.max(1.0), 2.0 * w)),
        }
    }
}

/// Marker shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// Circle (the paper's fold bifurcation symbol •).
    Circle,
    /// Triangle pointing down, ∇ (the paper's Neimark-Sacker symbol).
    TriangleDown,
    /// Triangle pointing up.
    TriangleUp,
    /// Square.
    Square,
    /// Diagonal cross ×; always drawn as strokes.
    Cross,
}

/// Axis scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Base-10 logarithmic; non-positive values are dropped.
    Log10,
}

/// Where the legend goes. Only labelled series appear in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Legend {
    /// The inner corner that covers the fewest data points (upper right on ties).
    #[default]
    Auto,
    /// Upper right corner.
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
    /// No legend.
    Hidden,
}

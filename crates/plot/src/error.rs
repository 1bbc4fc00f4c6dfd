//! The error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong when a [`Figure`](crate::Figure) is rendered or saved.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The output file name ends in neither `.svg` nor `.png`.
    #[error("unsupported output file {0:?}: the name must end in .svg or .png")]
    UnknownExtension(PathBuf),
    /// A series was given arrays of different lengths.
    #[error("series {index}{}: {expected} x values but {got} {what}", label_suffix(.label))]
    LengthMismatch {
        /// Position of the series in the order it was added (from 0).
        index: usize,
        /// Its legend label, if any.
        label: Option<String>,
        /// What was too short or too long ("y values", "stability flags").
        what: &'static str,
        /// Number of x values.
        expected: usize,
        /// Number of the other values.
        got: usize,
    },
    /// No series has a single point that can be drawn (finite, and positive on log axes).
    #[error("nothing to plot: no series has a finite point (positive on a log axis)")]
    NoData,
    /// An explicit axis range is unusable.
    #[error("invalid {axis} range [{lo}, {hi}]: {reason}")]
    InvalidRange {
        /// `'x'` or `'y'`.
        axis: char,
        /// Lower bound as given.
        lo: f64,
        /// Upper bound as given.
        hi: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// Figure size or PNG scale out of bounds.
    #[error("invalid figure size {width}x{height} (scale {scale}): need 100..=8000 px per side and a scale in (0, 8]")]
    InvalidSize {
        /// Width in px.
        width: u32,
        /// Height in px.
        height: u32,
        /// PNG scale factor.
        scale: f64,
    },
    /// The embedded font could not be registered (should not happen).
    #[error("the embedded font could not be loaded")]
    Font,
    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    /// Writing the output file failed.
    #[error("cannot write {path:?}")]
    Io {
        /// The file that could not be written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

fn label_suffix(label: &Option<String>) -> String {
    match label {
        Some(l) => format!(" ({l:?})"),
        None => String::new(),
    }
}

//! Publication plots (SVG and PNG) from plain data: lines, dashed unstable
//! branches of frequency responses, bifurcation markers, log axes and a legend.
//!
//! Everything is drawn in one embedded font (DejaVu Sans, with Greek letters,
//! sub- and superscripts), so no system font or C library is needed.
//!
//! ```no_run
//! use nppf_plot::{Figure, Line, Marker, Markers};
//! let (w, y, stable) = (vec![0.9, 1.0, 1.1], vec![3.0, 9.0, 4.0], vec![true, false, true]);
//! let mut fig = Figure::new().x_label("Ω (normalised)").y_label("|y₁|");
//! fig.add(Line::new(&w, &y).stability(&stable).label("δ = 0.003"));
//! fig.add(Markers::new(&[1.0], &[9.0], Marker::Circle).label("fold"));
//! fig.save("response.svg")?; // or .png
//! # Ok::<(), nppf_plot::Error>(())
//! ```

#![warn(missing_docs)]

mod axis;
mod error;
mod figure;
mod font;
mod geom;
mod render;
mod style;

pub use error::Error;
pub use figure::{Figure, Line, Markers, Series};
pub use style::{Dash, Legend, Marker, Rgb, Scale, CYCLE};

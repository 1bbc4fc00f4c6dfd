//! The embedded font (DejaVu Sans), registered once with plotters' ab_glyph text renderer.

use crate::Error;
use plotters::style::{register_font, FontDesc, FontFamily, FontStyle};
use std::sync::OnceLock;

/// Family name under which the font is registered. It is also the `font-family`
/// written into SVG text, so viewers without DejaVu Sans fall back to a sans-serif face.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

pub(crate) static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// (ascent − descent) / units-per-em of DejaVu Sans, (1901 + 483) / 2048.
/// ab_glyph scales a font so that ascent − descent equals the requested size,
/// so the bitmap backend needs `em * HEIGHT_PER_EM` to draw text `em` pixels high.
pub(crate) const HEIGHT_PER_EM: f64 = 2384.0 / 2048.0;

/// Register the embedded font (once per process).
pub(crate) fn ensure() -> Result<(), Error> {
    static OK: OnceLock<bool> = OnceLock::new();
    if *OK.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err(Error::Font)
    }
}

/// Advance width in px of `text` set at `em` px. [`ensure`] must have succeeded.
pub(crate) fn text_width(text: &str, em: f64) -> f64 {
    // Measure at 10x size: plotters rounds the width to whole pixels.
    let font = FontDesc::new(
        FontFamily::Name(FAMILY),
        10.0 * em * HEIGHT_PER_EM,
        FontStyle::Normal,
    );
    match font.box_size(text) {
        Ok((w, _)) => w as f64 / 10.0,
        Err(_) => 0.6 * em * text.chars().count() as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ab_glyph::{Font, FontRef};

    #[test]
    fn height_constant_matches_the_font() {
        let f = FontRef::try_from_slice(FONT_BYTES).unwrap();
        let ratio = f.height_unscaled() as f64 / f.units_per_em().unwrap() as f64;
        assert!((ratio - HEIGHT_PER_EM).abs() < 1e-9, "{ratio}");
    }

    #[test]
    fn font_covers_the_symbols_of_the_labels() {
        let f = FontRef::try_from_slice(FONT_BYTES).unwrap();
        let text = "ΩωαβγδεζημκλπσφΔ |y₀₁₂₃| αₒₚₜ x²³⁰¹⁴⁵⁶⁷⁸⁹⁻ ×−·∞≈° (m/N) (Hz) ∇•";
        let missing: Vec<char> = text
            .chars()
            .filter(|&c| c != ' ' && f.glyph_id(c).0 == 0)
            .collect();
        assert!(missing.is_empty(), "missing glyphs: {missing:?}");
    }

    #[test]
    fn widths_grow_with_text_and_size() {
        ensure().unwrap();
        let a = text_width("10", 12.0);
        let b = text_width("1000", 12.0);
        assert!(a > 8.0 && a < 20.0, "{a}");
        assert!((b / a - 2.0).abs() < 0.05);
        assert!((text_width("1000", 24.0) / b - 2.0).abs() < 0.05);
    }
}

//! Render figures to SVG and PNG files and check that they are valid and not trivial.

use nppf_plot::{Dash, Error, Figure, Legend, Line, Marker, Markers, Rgb, Scale, CYCLE};
use std::path::PathBuf;

#[path = "../examples/demo.rs"]
mod demo;

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("nppf-plot")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Two resonance peaks; the unstable middle of the second is flagged.
fn response() -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let w: Vec<f64> = (0..=2000).map(|i| 0.6 + 0.8 * i as f64 / 2000.0).collect();
    let y: Vec<f64> = w
        .iter()
        .map(|&o| {
            1.0 / ((0.8f64 - o * o).powi(2) + 0.01).sqrt()
                + 0.5 / ((1.3f64 - o * o).powi(2) + 0.005).sqrt()
        })
        .collect();
    let stable = w.iter().map(|&o| !(1.1..1.15).contains(&o)).collect();
    (w, y, stable)
}

fn figure() -> Figure {
    let (w, y, stable) = response();
    let y_lin: Vec<f64> = w.iter().map(|&o| 4.0 + 2.0 * (o - 0.6)).collect();
    let y_dash: Vec<f64> = w.iter().map(|&o| 8.0 - 3.0 * (o - 0.6)).collect();
    let mut fig = Figure::new()
        .title("Test figure")
        .x_label("Ω (normalised)")
        .y_label("|y₁|")
        .legend(Legend::UpperRight);
    fig.add(Line::new(&w, &y_lin).label("solid line"))
        .add(
            Line::new(&w, &y_dash)
                .dash(Dash::Dashed)
                .label("dashed line"),
        )
        .add(Line::new(&w, &y).stability(&stable).label("response"))
        .add(Markers::new(&[w[1250], w[1375]], &[y[1250], y[1375]], Marker::Circle).label("fold"))
        .add(Markers::new(&[w[750]], &[y[750]], Marker::TriangleDown).label("Neimark-Sacker"));
    fig
}

#[test]
fn svg_is_valid_xml_with_the_expected_content() {
    let path = out_dir("response").join("response.svg");
    figure().save(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("valid XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some("600"));
    assert_eq!(root.attribute("height"), Some("420"));

    let elements = |tag: &'static str| {
        doc.descendants()
            .filter(move |n| n.tag_name().name() == tag)
    };
    let stroked = |c: Rgb| {
        let h = hex(c);
        elements("polyline")
            .filter(|n| {
                n.attribute("stroke")
                    .is_some_and(|s| s.eq_ignore_ascii_case(&h))
            })
            .count()
    };
    // Solid line: one polyline plus its legend sample.
    assert_eq!(stroked(CYCLE[0]), 2);
    // Dashed line over ~500 px at 10 px per dash period: about 50 dashes.
    let dashed = stroked(CYCLE[1]);
    assert!((30..=120).contains(&dashed), "{dashed}");
    // Stability curve: stable runs, a few dashes, one legend sample.
    let curve = stroked(CYCLE[2]);
    assert!((4..=40).contains(&curve), "{curve}");
    // Grid, ticks and series together: some tens of polylines, not thousands.
    let total = elements("polyline").count();
    assert!((60..=400).contains(&total), "{total}");
    // Markers: 2 folds + legend sample; 1 triangle + legend sample.
    assert_eq!(elements("circle").count(), 3);
    assert_eq!(elements("polygon").count(), 2);

    let texts: Vec<String> = elements("text")
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    for want in [
        "Ω (normalised)",
        "|y₁|",
        "Test figure",
        "solid line",
        "dashed line",
        "response",
        "fold",
        "Neimark-Sacker",
    ] {
        assert!(
            texts.iter().any(|t| t == want),
            "missing text {want:?} in {texts:?}"
        );
    }
    // Tick labels are numbers.
    assert!(texts.iter().filter(|t| t.parse::<f64>().is_ok()).count() >= 8);
    for n in elements("text") {
        assert!(n
            .attribute("font-family")
            .unwrap()
            .starts_with("DejaVu Sans"));
    }
}

/// Decode a PNG into (width, height, RGB bytes).
fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut dec = png::Decoder::new(bytes).read_info().unwrap();
    let mut buf = vec![0; dec.output_buffer_size()];
    let info = dec.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Fraction of non-white pixels and the set of distinct colours.
fn stats(rgb: &[u8]) -> (f64, std::collections::HashSet<[u8; 3]>) {
    let px: Vec<[u8; 3]> = rgb.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let ink = px.iter().filter(|p| **p != [255, 255, 255]).count() as f64 / px.len() as f64;
    (ink, px.into_iter().collect())
}

fn near(set: &std::collections::HashSet<[u8; 3]>, c: Rgb) -> bool {
    set.iter().any(|p| {
        (p[0] as i32 - c.0 as i32).abs()
            + (p[1] as i32 - c.1 as i32).abs()
            + (p[2] as i32 - c.2 as i32).abs()
            < 30
    })
}

#[test]
fn png_decodes_and_is_not_blank() {
    let path = out_dir("response").join("response.png");
    figure().save(&path).unwrap();
    let (w, h, rgb) = decode(&std::fs::read(&path).unwrap());
    assert_eq!((w, h), (600, 420));
    let (ink, colours) = stats(&rgb);
    assert!((0.03..0.5).contains(&ink), "non-white fraction {ink}");
    assert!(colours.len() > 20, "{} colours", colours.len());
    for c in [Rgb::BLACK, CYCLE[0], CYCLE[1], CYCLE[2]] {
        assert!(near(&colours, c), "colour {c:?} not drawn");
    }
    // A larger density gives a larger image of the same figure.
    let (w2, h2, _) = decode(&figure().png_scale(2.0).to_png().unwrap());
    assert_eq!((w2, h2), (1200, 840));
}

#[test]
fn log_axes_drop_non_positive_values() {
    // FRF estimate over three decades with a few unusable values.
    let f: Vec<f64> = (0..400).map(|i| 10f64.powf(i as f64 / 133.0)).collect();
    let mut h: Vec<f64> = f
        .iter()
        .map(|&f| 1e-4 / ((1.0 - (f / 8.6f64).powi(2)).powi(2) + (0.04 * f / 8.6).powi(2)).sqrt())
        .collect();
    h[10] = 0.0;
    h[11] = -1.0;
    h[12] = f64::NAN;
    let mut fig = Figure::new()
        .x_label("f (Hz)")
        .y_label("x/F (m/N)")
        .x_scale(Scale::Log10)
        .y_scale(Scale::Log10);
    fig.add(Line::new(&f, &h).label("H₁ estimate"));
    fig.add(
        Markers::new(&[8.6, -1.0], &[2.5e-3, 1.0], Marker::Square)
            .filled(false)
            .label("peak"),
    );
    let dir = out_dir("log");
    fig.save(dir.join("frf.svg")).unwrap();
    fig.save(dir.join("frf.png")).unwrap();
    let svg = fig.to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "text")
        .filter_map(|n| n.text())
        .map(str::trim)
        .collect();
    assert!(texts.contains(&"10⁻⁴"), "{texts:?}");
    assert!(texts.contains(&"10") && texts.contains(&"100"), "{texts:?}");
    let (_, _, rgb) = decode(&fig.to_png().unwrap());
    let (ink, colours) = stats(&rgb);
    assert!(ink > 0.02 && colours.len() > 10);
}

#[test]
fn small_values_get_a_common_factor() {
    let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 1e-3).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|&t| 2e-3 * (t * 9.0).sin() * (t * 0.3).sin())
        .collect();
    let mut fig = Figure::new().x_label("t (s)").y_label("x/F (m/N)");
    fig.add(Line::new(&t, &x).width(1.0));
    fig.save(out_dir("time").join("time.png")).unwrap();
    let svg = fig.to_svg().unwrap();
    assert!(svg.contains("×10⁻³"));
    // 20 000 points thinned to a few per pixel column.
    assert!(svg.len() < 120_000, "{}", svg.len());
}

#[test]
fn demo_example_renders() {
    let dir = out_dir("demo");
    for ext in ["svg", "png"] {
        let path = dir.join(format!("demo.{ext}"));
        demo::figure().save(&path).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    }
}

#[test]
fn save_reports_bad_paths() {
    let fig = figure();
    assert!(matches!(
        fig.save("figure.pdf"),
        Err(Error::UnknownExtension(_))
    ));
    assert!(matches!(
        fig.save("figure"),
        Err(Error::UnknownExtension(_))
    ));
    let missing = out_dir("errors").join("no-such-dir").join("f.svg");
    assert!(matches!(fig.save(&missing), Err(Error::Io { .. })));
}

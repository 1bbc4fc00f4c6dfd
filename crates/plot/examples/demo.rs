//! A typical frequency response: two resonance peaks, the second bent over by a
//! hardening spring (folds, an unstable dashed segment), and a second curve
//! with a Neimark-Sacker pair.
//!
//! `cargo run -p nppf-plot --example demo -- out.svg` (or `out.png`).

use nppf_plot::{Figure, Line, Marker, Markers};

/// A synthetic response: the linear two-mode receptance |H(Ω)| with every
/// point above Ω ≈ 1 moved to Ω' = sqrt(Ω² + b|H|²), which bends the second
/// peak as a cubic spring does. Returns (Ω', |H|, stable), unstable where Ω'
/// runs backwards.
fn response(b: f64, share: f64) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let modes = [(0.88, 0.05, 1.0 - share), (1.12, 0.05, share)]; // (ω, ζ, share)
    let mut w = Vec::new();
    let mut y = Vec::new();
    for i in 0..=4000 {
        let om = 0.6 + 0.8 * i as f64 / 4000.0;
        let (mut re, mut im) = (0.0, 0.0);
        for (wn, z, r) in modes {
            let (a, c) = (wn * wn - om * om, 2.0 * z * wn * om);
            let d = a * a + c * c;
            re += r * a / d;
            im -= r * c / d;
        }
        let h = re.hypot(im);
        let upper = 1.0 / (1.0 + (-(om - 1.0) / 0.02).exp());
        w.push((om * om + b * upper * h * h).sqrt());
        y.push(h);
    }
    let mut stable: Vec<bool> = w.windows(2).map(|p| p[1] >= p[0]).collect();
    stable.push(true);
    (w, y, stable)
}

/// Indices where the stability flag changes (the folds).
fn changes(stable: &[bool]) -> Vec<usize> {
    (1..stable.len())
        .filter(|&i| stable[i] != stable[i - 1])
        .collect()
}

/// The demo figure.
pub fn figure() -> Figure {
    let (w1, y1, s1) = response(0.018, 0.62);
    let (w2, y2, mut s2) = response(0.004, 0.55);
    // Pretend a Neimark-Sacker pair bounds an unstable stretch near the second peak.
    let peak = (0..y2.len())
        .filter(|&i| w2[i] > 1.0)
        .max_by(|&a, &b| y2[a].total_cmp(&y2[b]))
        .unwrap();
    let ns = [peak - 160, peak - 40];
    s2[ns[0]..ns[1]].iter_mut().for_each(|s| *s = false);

    let folds = changes(&s1);
    let mut fig = Figure::new().x_label("Ω (normalised)").y_label("|y₁|");
    fig.add(Line::new(&w1, &y1).stability(&s1).label("LPPF"))
        .add(Line::new(&w2, &y2).stability(&s2).label("NPPF"))
        .add(
            Markers::new(&pick(&w1, &folds), &pick(&y1, &folds), Marker::Circle)
                .label("fold bifurcation"),
        )
        .add(
            Markers::new(&pick(&w2, &ns), &pick(&y2, &ns), Marker::TriangleDown)
                .label("Neimark-Sacker bifurcation"),
        );
    fig
}

fn pick(v: &[f64], idx: &[usize]) -> Vec<f64> {
    idx.iter().map(|&i| v[i]).collect()
}

#[allow(dead_code)]
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: demo OUTPUT.svg|OUTPUT.png");
        std::process::exit(2);
    };
    if let Err(e) = figure().save(&path) {
        eprintln!("demo: {e}");
        std::process::exit(1);
    }
    println!("wrote {path}");
}

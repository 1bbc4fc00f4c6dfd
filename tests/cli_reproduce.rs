//! `nppf reproduce` writes every panel of the paper's figures and the report.

mod common;

#[test]
fn reproduce_writes_every_panel_and_the_report() {
    let dir = std::env::temp_dir().join(format!("nppf-reproduce-{}", std::process::id()));
    let out = common::nppf(&["reproduce", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let paper = [
        "fig02", "fig03", "fig04a", "fig04b", "fig05a", "fig05b", "fig05c", "fig08", "fig09",
        "fig10a", "fig10b", "fig11a", "fig11b", "fig12", "fig13a", "fig13b", "fig13c",
    ];
    let beyond = [
        "beyond_fold_loci",
        "beyond_peak_vs_delta",
        "beyond_beta_regimes",
    ];
    for panel in paper.iter().chain(&beyond) {
        for ext in ["svg", "png", "csv"] {
            let file = dir.join(format!("{panel}.{ext}"));
            let size = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
            assert!(
                size > if ext == "csv" { 200 } else { 1000 },
                "{} missing or nearly empty ({size} bytes)",
                file.display()
            );
        }
        let svg = std::fs::read_to_string(dir.join(format!("{panel}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") || svg.starts_with("<?xml"),
            "{panel}.svg is not SVG"
        );
        let png = std::fs::read(dir.join(format!("{panel}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{panel}.png is not PNG");
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in ["Table 1", "Errata", "Figure 2", "Figure 5(b)", "Figure 13"] {
        assert!(report.contains(needle), "report.md lacks {needle}");
    }
    // Figure 2's invariance at the fixed points and Figure 5(b)'s Neimark-Sacker pair are
    // reported as found, not only as the paper's claim.
    assert!(report.contains("fixed points Ω_f1"));
    assert!(report.matches("neimark-sacker at").count() >= 2);
    // Beyond the paper: the located merge of the LPPF's isola, and for each δ the β at which
    // the NPPF's isola dies, which is the β the per-δ optimisation finds (two methods).
    assert!(report.contains("merges with the main branch at δ = 0.00311"));
    let death = |delta: &str| -> f64 {
        let line = report
            .lines()
            .find(|l| l.starts_with(&format!("- δ = {delta}: the isola splits off")))
            .unwrap_or_else(|| panic!("no regime line for {delta}"));
        line.split("dies above β = ").nth(1).unwrap()[..7]
            .parse()
            .unwrap()
    };
    let optimal = |delta: &str| -> f64 {
        let line = report
            .lines()
            .find(|l| l.starts_with(&format!("- δ = {delta}: LPPF")))
            .unwrap_or_else(|| panic!("no peak line for {delta}"));
        line.split("optimal β = ").nth(1).unwrap()[..6]
            .parse()
            .unwrap()
    };
    for (regime, peak) in [("0.005", "0.005"), ("0.008", "0.008")] {
        let (d, o) = (death(regime), optimal(peak));
        assert!(
            (d - o).abs() < 2e-3 * d,
            "delta {regime}: death {d} vs optimum {o}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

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
    let panels = [
        "fig02", "fig03", "fig04a", "fig04b", "fig05a", "fig05b", "fig05c", "fig08", "fig09",
        "fig10a", "fig10b", "fig11a", "fig11b", "fig12", "fig13a", "fig13b", "fig13c",
    ];
    for panel in panels {
        for ext in ["svg", "png", "csv"] {
            let file = dir.join(format!("{panel}.{ext}"));
            let size = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
            assert!(
                size > 1000,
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
    std::fs::remove_dir_all(&dir).ok();
}

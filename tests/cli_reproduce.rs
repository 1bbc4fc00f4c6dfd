//! `nppf reproduce` end to end on the fast panels (the figures' data are tested against
//! independent values in `src/figures/tests.rs`): the files, the CSVs as a strict reader
//! sees them, the report, the count printed, and a bad `--only`.

mod common;

#[test]
fn reproduce_writes_the_panels_well_formed_csvs_and_the_report() {
    let dir = std::env::temp_dir().join(format!("nppf-reproduce-{}", std::process::id()));
    let out = common::nppf(&[
        "reproduce",
        "--out",
        dir.to_str().unwrap(),
        "--only",
        "fig02,fig03,fig04a,fig04b,fig05c",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.starts_with("wrote 5 panels of 5 figures"),
        "{stdout}"
    );
    for panel in ["fig02", "fig03", "fig04a", "fig04b", "fig05c"] {
        for ext in ["svg", "png", "csv"] {
            let file = dir.join(format!("{panel}.{ext}"));
            let size = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
            assert!(size > 200, "{} missing or nearly empty", file.display());
        }
        let svg = std::fs::read_to_string(dir.join(format!("{panel}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
        let png = std::fs::read(dir.join(format!("{panel}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        // Every row as wide as the header (a strict reader), every field of a column
        // either a label (all of it) or a finite number or empty.
        let mut r = csv::Reader::from_path(dir.join(format!("{panel}.csv"))).unwrap();
        let header = r.headers().unwrap().clone();
        let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        assert!(rows.len() > 100, "{panel}: {} rows", rows.len());
        for (c, name) in header.iter().enumerate() {
            let numbers = rows
                .iter()
                .filter(|row| !row[c].is_empty())
                .map(|row| row[c].parse::<f64>())
                .collect::<Vec<_>>();
            let numeric = numbers.iter().filter(|v| v.is_ok()).count();
            assert!(
                numeric == 0 || numeric == numbers.len(),
                "{panel}.csv: column {name} mixes numbers and labels"
            );
            assert!(
                numbers.iter().flatten().all(|v| v.is_finite()),
                "{panel}: {name}"
            );
        }
    }
    // fig04b's labels hold commas: quoted, so each row has the header's five fields.
    let text = std::fs::read_to_string(dir.join("fig04b.csv")).unwrap();
    assert!(text.contains("\"NPPF, β from eq. (37)\""));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "Table 1",
        "Errata",
        "Figure 2",
        "Figure 4(b)",
        "Partial run",
    ] {
        assert!(report.contains(needle), "report.md lacks {needle}");
    }
    assert!(report.contains("fixed points Ω_f1"));
    std::fs::remove_dir_all(&dir).ok();

    let out = common::nppf(&[
        "reproduce",
        "--out",
        dir.to_str().unwrap(),
        "--only",
        "fig6",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--only") && err.contains("fig05b"), "{err}");
    assert!(!dir.exists());
}

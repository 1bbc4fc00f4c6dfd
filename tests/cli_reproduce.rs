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

#[test]
fn reproduce_replaces_only_its_own_folder_and_whole() {
    let dir = std::env::temp_dir().join(format!("nppf-reproduce-own-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // A folder holding someone else's file is refused (it would be replaced whole).
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let out = common::nppf(&[
        "reproduce",
        "--only",
        "fig02",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: --out:") && err.contains("notes.txt"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    // A file is refused too.
    let file = dir.join("notes.txt");
    let out = common::nppf(&[
        "reproduce",
        "--only",
        "fig02",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    // A previous run's folder is replaced by the new run's whole output.
    let paper = dir.join("paper");
    for only in ["fig02", "fig03"] {
        let out = common::nppf(&[
            "reproduce",
            "--only",
            only,
            "--out",
            paper.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut names: Vec<String> = std::fs::read_dir(&paper)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["fig03.csv", "fig03.png", "fig03.svg", "report.md"]);
    let mut siblings: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    siblings.sort();
    assert_eq!(siblings, ["notes.txt", "paper"], "temporaries left behind");
    std::fs::remove_dir_all(&dir).ok();
}

/// The figures run in parallel (rayon): the files of a run on one thread and on three are
/// the same bytes. fig09's three white-noise estimates run in parallel inside the figure.
#[test]
fn a_parallel_reproduction_is_the_serial_one_byte_for_byte() {
    let only = "fig02,fig04b,fig05c,fig09";
    let run = |threads: &str| {
        let dir = std::env::temp_dir().join(format!(
            "nppf-reproduce-{}-threads-{threads}",
            std::process::id()
        ));
        let out = assert_cmd::Command::cargo_bin("nppf")
            .unwrap()
            .env("RAYON_NUM_THREADS", threads)
            .args(["reproduce", "--out", dir.to_str().unwrap(), "--only", only])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    };
    let (serial, parallel) = (run("1"), run("3"));
    let mut compared = 0;
    for panel in only.split(',') {
        for ext in ["csv", "svg", "png"] {
            let name = format!("{panel}.{ext}");
            let a = std::fs::read(serial.join(&name)).unwrap();
            let b = std::fs::read(parallel.join(&name)).unwrap();
            assert!(a == b, "{name} differs between one thread and three");
            compared += 1;
        }
    }
    assert_eq!(compared, 12);
    std::fs::remove_dir_all(&serial).ok();
    std::fs::remove_dir_all(&parallel).ok();
}

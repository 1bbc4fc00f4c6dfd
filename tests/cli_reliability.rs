//! What `nppf` guarantees whatever happens to its outputs: a closed stdout ends it quietly
//! (exit 0), a full disk or device is one line on stderr and exit 1, never a panic (101);
//! a bad or badly scaled system file is refused naming the key, or solved in bounded time.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(assert_cmd::cargo::cargo_bin("nppf"))
}

/// Runs `nppf ARGS` with stdout (or stderr) sent to /dev/full.
fn to_dev_full(args: &[&str], stderr: bool) -> std::process::Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let mut cmd = bin();
    cmd.args(args);
    if stderr {
        cmd.stderr(full).stdout(Stdio::null());
    } else {
        cmd.stdout(full).stderr(Stdio::piped());
    }
    cmd.output().unwrap()
}

#[test]
fn a_full_stdout_is_one_line_on_stderr_and_exit_1() {
    for args in [
        &["tune"][..],
        &["tune", "--json"],
        &["--help"],
        &["frf", "--help"],
    ] {
        let out = to_dev_full(args, false);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: cannot write to stdout: No space left on device"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn a_full_stderr_is_exit_1_without_a_panic() {
    // `--bogus` is a usage error written to stderr: exit 2 even though it is lost.
    let out = to_dev_full(&["frf", "--bogus"], true);
    assert_eq!(out.status.code(), Some(2));
    // A warning that cannot be written is dropped; the run goes on.
    let out = to_dev_full(&["frf", "--omega", "0.5:0.6", "--json"], true);
    assert_eq!(out.status.code(), Some(0));
}

/// Runs `nppf ARGS`, reads `n` bytes of its stdout and closes the pipe.
fn closed_after(args: &[&str], n: usize) -> (Option<i32>, String) {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut buf = vec![0; n];
    stdout.read_exact(&mut buf).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_closed_stdout_ends_the_run_quietly() {
    for args in [
        &["frf", "--json"][..],
        &["frf"],
        &["tune"],
        &["--help"],
        &["simulate", "--omega", "1.0"],
        // A CSV far larger than the pipe's buffer, so that the write itself fails: the
        // csv writer's error keeps its BrokenPipe kind.
        &["frf", "--omega", "0.6:2.4", "--max-step", "0.005"],
    ] {
        let (code, err) = closed_after(args, 10);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nppf-reliab-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_heavily_damped_system_file_ends_in_bounded_time() {
    // Damping 1e9: the unbounded QR iteration of nalgebra never returned on its Hill matrix.
    let dir = scratch("damped");
    let file = dir.join("damped.toml");
    std::fs::write(
        &file,
        "mass = [[1.0, 0.0], [0.0, 0.5]]\ndamping = [[1e9, 0.0], [0.0, 1e9]]\n\
         stiffness = [[2.0, -1.0], [-1.0, 1.0]]\nforce = [0.1, 0.0]\n\
         [[cubic]]\ndof = 0\nk = 0.5\n",
    )
    .unwrap();
    let start = Instant::now();
    let out = common::nppf(&["frf", "--system", file.to_str().unwrap(), "--json"]);
    assert!(start.elapsed() < Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() || (err.lines().count() == 1 && err.starts_with("error: ")),
        "{err}"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn physically_invalid_system_files_are_refused_naming_the_key() {
    let dir = scratch("invalid");
    let file = dir.join("s.toml");
    for (mass, damping, stiffness, needle) in [
        (
            "[[-1.0]]",
            "[[0.1]]",
            "[[1.0]]",
            "mass: must be positive definite",
        ),
        (
            "[[1.0]]",
            "[[-0.1]]",
            "[[1.0]]",
            "damping: must be positive semi-definite",
        ),
        (
            "[[1.0]]",
            "[[0.1]]",
            "[[-1.0]]",
            "stiffness: must be positive semi-definite",
        ),
        (
            "[[1.0, 0.5], [0.0, 1.0]]",
            "[[0.1, 0.0], [0.0, 0.1]]",
            "[[1.0, 0.0], [0.0, 1.0]]",
            "mass: must be symmetric",
        ),
    ] {
        let n = if mass.contains("],") { 2 } else { 1 };
        let force = if n == 2 { "[1.0, 0.0]" } else { "[1.0]" };
        std::fs::write(
            &file,
            format!(
                "mass = {mass}\ndamping = {damping}\nstiffness = {stiffness}\nforce = {force}\n"
            ),
        )
        .unwrap();
        for cmd in ["frf", "simulate"] {
            let mut args = vec![cmd, "--system", file.to_str().unwrap()];
            if cmd == "simulate" {
                args.extend(["--omega", "1.0"]);
            }
            let out = common::nppf(&args);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(err.contains(needle), "{needle}: {err}");
        }
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn an_interrupted_or_failed_write_leaves_no_file_under_the_final_name() {
    let dir = scratch("atomic");
    // A plot whose folder does not exist: nothing is created anywhere.
    let plot = dir.join("missing").join("f.svg");
    let out = common::nppf(&["frf", "--plot", plot.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(!plot.exists() && !dir.join("missing").exists());
    // A finished CSV is whole and no temporary is left beside it.
    let csv = dir.join("frf.csv");
    let out = common::nppf(&["frf", "--out", csv.to_str().unwrap()]);
    assert!(out.status.success());
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["frf.csv"]);
    std::fs::remove_dir_all(dir).ok();
}

/// Runs `nppf ARGS`, which must be refused: exit 2, one line on stderr starting with
/// `error: NEEDLE`, no number written out in full, within a second (before any work).
fn refused(args: &[&str], needle: &str) {
    let t = Instant::now();
    let out = common::nppf(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with(&format!("error: {needle}")),
        "{args:?}: {err}"
    );
    let longest_digits = err
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest_digits <= 16, "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}");
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "{args:?} refused after {:?}",
        t.elapsed()
    );
}

#[test]
fn flags_out_of_range_ignored_or_conflicting_are_refused_naming_the_flag() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/two_dof_duffing.toml");
    let cases: &[(&[&str], &str)] = &[
        // tune: g = 1e-308 made the peak bound infinite (printed as null).
        (
            &["tune", "--g", "1e-308", "--json"],
            "--g: must be in [1.00000e-300, 1)",
        ),
        (&["tune", "--g", "nan"], "--g: must be in"),
        (&["tune", "--g", "1"], "--g: must be in"),
        // optimize: every flag in its range, the work bounded.
        (
            &["optimize", "--g", "1e-300"],
            "--g: must be in [1.00000e-6, 1)",
        ),
        (
            &["optimize", "--delta", "1e308"],
            "--delta: must be in [0, 1]",
        ),
        (
            &["optimize", "--delta", "nan"],
            "--delta: must be in [0, 1]",
        ),
        (&["optimize", "--zeta", "inf"], "--zeta: must be in [0, 1)"),
        (
            &["optimize", "--harmonics", "17"],
            "--harmonics: must be from 1 to 16",
        ),
        (
            &["optimize", "--deltas", "4"],
            "--deltas: has no effect without --delta-range",
        ),
        (
            &[
                "optimize",
                "--delta-range",
                "0.001:0.002",
                "--deltas",
                "1000000",
            ],
            "--deltas: must be from 2 to 100",
        ),
        (
            &["optimize", "--delta-range", "0:2"],
            "--delta-range: both ends must be in [0, 1]",
        ),
        (
            &["optimize", "--delta-range", "0.01:0.001"],
            "--delta-range: need MIN < MAX",
        ),
        (
            &["optimize", "--delta-range", "a:1"],
            "--delta-range: \"a\" is not a number",
        ),
        // loci: ranges, bounded work, flags without effect.
        (&["loci", "--g", "0"], "--g: must be in [1.00000e-6, 1)"),
        (
            &["loci", "--zeta", "1"],
            "--zeta: the primary's damping ratio must be in [0, 1)",
        ),
        (
            &["loci", "--grid-points", "1000000"],
            "--grid-points: must be from 2 to 400",
        ),
        (
            &["loci", "--grid-points", "1"],
            "--grid-points: must be from 2 to 400",
        ),
        (
            &["loci", "--grid", "0:0.01"],
            "--grid: both ends must be in (0, 1]",
        ),
        (&["loci", "--grid", "0.01:0.001"], "--grid: need MIN < MAX"),
        (
            &["loci", "--parameter", "g", "--grid", "0.1:1"],
            "--grid: both ends must be in (0,",
        ),
        (
            &["loci", "--parameter", "beta", "--grid", "0.1:1e300"],
            "--grid: both ends must be in (0, 100]",
        ),
        (
            &["loci", "--parameter", "beta", "--delta", "2"],
            "--delta: must be in (0, 1]",
        ),
        (
            &["loci", "--delta", "0.01"],
            "--delta: has no effect with --parameter delta",
        ),
        (
            &["loci", "--scale", "0.1:3"],
            "--scale: has no effect without --system",
        ),
        (
            &["loci", "--controller", "lppf", "--beta-rule", "exact"],
            "--beta-rule: has no effect with --controller lppf",
        ),
        (
            &[
                "loci",
                "--controller",
                "nppf",
                "--parameter",
                "beta",
                "--beta-rule",
                "exact",
            ],
            "--beta-rule: has no effect with --parameter beta",
        ),
        (
            &["loci", "--system", file, "--g", "0.1"],
            "--g: has no effect with --system",
        ),
        (
            &[
                "loci",
                "--system",
                file,
                "--grid-points",
                "5",
                "--zeta",
                "0",
            ],
            "--zeta, --grid-points: have no effect with --system",
        ),
        (
            &["loci", "--system", file, "--scale", "1.5:2"],
            "--scale: need MIN < 1 < MAX",
        ),
        (
            &["loci", "--system", file, "--scale", "0.5:1e300"],
            "--scale: both ends must be in (0, 1000]",
        ),
        // frf: PPF flags without effect are refused as with --system.
        (
            &["frf", "--controller", "lppf", "--beta", "1"],
            "--beta: has no effect with --controller lppf",
        ),
        (
            &["frf", "--controller", "none", "--mu", "2", "--alpha", "0.1"],
            "--mu, --alpha: have no effect with --controller none",
        ),
        (
            &["frf", "--system", file, "--delta", "0.1"],
            "--delta: has no effect with --system",
        ),
        (&["frf", "--mu", "1e308"], "--mu: must be in (0, 100]"),
        (&["frf", "--delta", "1e308"], "--delta: must be in [0, 1]"),
        (
            &["frf", "--out", "same.csv", "--plot", "same.csv"],
            "--plot: names the same file as --out",
        ),
        (
            &["frf", "--output-dof", "2"],
            "--output-dof: 2 is out of range",
        ),
        (&["frf", "--max-step", "0"], "--max-step: must be from"),
        (
            &["frf", "--harmonics", "65"],
            "--harmonics: must be from 1 to 64",
        ),
        (
            &["design", "--omega", "0:1"],
            "--omega: both ends must be from",
        ),
    ];
    for (args, needle) in cases {
        refused(args, needle);
    }
    assert!(!std::path::Path::new("same.csv").exists());
}

#[test]
fn design_refuses_an_undamped_primary_naming_plant_zeta() {
    let dir = scratch("zeta0");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/test_bed.toml"
    ))
    .unwrap();
    let undamped: String = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("zeta") {
                "zeta = 0"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert_ne!(undamped, text);
    let file = dir.join("undamped.toml");
    std::fs::write(&file, undamped).unwrap();
    let out_dir = dir.join("out");
    let out = common::nppf(&[
        "design",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("plant.zeta: design needs a damped primary") && err.contains("got 0"),
        "{err}"
    );
    assert!(!out_dir.exists());
    // `tune` designs for an undamped primary anyway (eq. 7-37) and accepts it.
    let out = common::nppf(&["tune", "--config", file.to_str().unwrap(), "--json"]);
    assert!(out.status.success());
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn design_warns_when_the_range_holds_no_resonance_and_prints_no_reduction() {
    let dir = scratch("noresonance");
    let out = common::nppf(&[
        "design",
        "--omega",
        "3:4",
        "--out",
        dir.join("d").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: the analysed range holds no resonance (--omega 3:4"),
        "{err}"
    );
    assert!(!table.contains("-0.0"), "{table}");
    assert!(
        table.contains("-: both maxima at an end of the range"),
        "{table}"
    );
    // The default range holds the resonance: no such warning, and reductions given.
    let out = common::nppf(&["design", "--out", dir.join("e").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && !err.contains("no resonance"),
        "{err}"
    );
    // frf.csv, strictly read: the controller quoted, every other field a finite number.
    let text = std::fs::read_to_string(dir.join("e").join("frf.csv")).unwrap();
    assert!(
        text.starts_with("\"controller\",\"force_n\""),
        "{}",
        &text[..80]
    );
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let mut rows = 0;
    for r in reader.records() {
        let r = r.unwrap();
        assert_eq!(r.len(), 6);
        assert!(["none", "lppf", "nppf"].contains(&&r[0]));
        for v in r.iter().skip(1) {
            assert!(v.parse::<f64>().unwrap().is_finite(), "{r:?}");
        }
        rows += 1;
    }
    assert!(rows > 100);
    assert!(text.lines().nth(1).unwrap().starts_with("\"none\","));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn frf_json_with_out_writes_the_csv_there_and_the_json_to_stdout() {
    let dir = scratch("json-out");
    let csv_path = dir.join("both.csv");
    let out = common::nppf(&[
        "frf",
        "--json",
        "--out",
        csv_path.to_str().unwrap(),
        "--omega",
        "0.8:1.2",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = v["branches"][0]["points"].as_array().unwrap();
    let mut reader = csv::Reader::from_path(&csv_path).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), points.len());
    // The same points in both: omega and max |y1| agree (to 1e-15: serde_json's reader
    // may round the last digit).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * a.abs().max(b.abs());
    for (r, p) in rows.iter().zip(points) {
        let (w, y) = (r[1].parse::<f64>().unwrap(), r[3].parse::<f64>().unwrap());
        assert!(close(w, p["omega"].as_f64().unwrap()), "{r:?}");
        assert!(close(y, p["amplitude"].as_f64().unwrap()), "{r:?}");
    }
    std::fs::remove_dir_all(dir).ok();
}

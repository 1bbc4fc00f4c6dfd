//! Inputs whose cost or size is beyond what a run may take are refused before anything is
//! allocated or computed, naming the key or flag (issue 22): a matrix file's size line, a
//! FIFO given as a matrix file, a large system where a dense copy would be made, a full
//! balance estimated at hours; and the physical checks of a large sparse system, which
//! have no dense eigenvalues to lean on.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nppf-budget-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A Matrix Market file of `n` DOFs: the chain tridiag(-1, `d`, -1) (diagonal only when
/// `d` is `None`: the unit matrix).
fn matrix(path: &Path, n: usize, d: Option<f64>) {
    let mut t = String::from("%%MatrixMarket matrix coordinate real symmetric\n");
    let entries = if d.is_some() { 2 * n - 1 } else { n };
    t.push_str(&format!("{n} {n} {entries}\n"));
    for i in 1..=n {
        t.push_str(&format!("{i} {i} {}\n", d.unwrap_or(1.0)));
        if d.is_some() && i < n {
            t.push_str(&format!("{} {i} -1\n", i + 1));
        }
    }
    std::fs::write(path, t).unwrap();
}

/// A system file on the given matrix files, forced and with a cubic at DOF 0.
fn system(dir: &Path, mass: &str, stiffness: &str, n: usize) -> PathBuf {
    let mut force = vec!["0"; n];
    force[n - 1] = "0.1";
    let path = dir.join("system.toml");
    std::fs::write(
        &path,
        format!(
            "mass = \"{mass}\"\nstiffness = \"{stiffness}\"\ndamping = \"{mass}\"\n\
             force = [{}]\n[[cubic]]\ndof = 0\nk = 0.5\n",
            force.join(", ")
        ),
    )
    .unwrap();
    path
}

/// Runs `nppf ARGS`, which must be refused (exit 2) within `seconds`; its stderr.
fn refused(args: &[&str], seconds: f64) -> String {
    ended(args, seconds, 2)
}

/// Runs `nppf ARGS`, which must end with `code` and one line on stderr within `seconds`.
fn ended(args: &[&str], seconds: f64, code: i32) -> String {
    let start = Instant::now();
    let out = common::nppf(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(
        start.elapsed() < Duration::from_secs_f64(seconds),
        "{args:?} took {:?}",
        start.elapsed()
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

#[test]
fn a_size_line_of_a_billion_rows_is_refused_before_any_allocation() {
    let dir = scratch("size");
    std::fs::write(
        dir.join("m.mtx"),
        "%%MatrixMarket matrix coordinate real general\n1000000000 1000000000 1\n1 1 1\n",
    )
    .unwrap();
    let path = system(&dir, "m.mtx", "m.mtx", 1);
    let err = refused(&["frf", "--system", path.to_str().unwrap()], 5.0);
    assert!(
        err.contains(
            "mass: m.mtx: line 2: 1000000000 x 1000000000 is larger than the 10000000 rows"
        ),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_fifo_as_a_matrix_file_is_refused_instead_of_waiting_for_a_writer() {
    let dir = scratch("fifo");
    let status = std::process::Command::new("mkfifo")
        .arg(dir.join("m.mtx"))
        .status()
        .unwrap();
    assert!(status.success());
    let path = system(&dir, "m.mtx", "m.mtx", 1);
    // A file that cannot be read: exit 1, as for a missing one.
    let err = ended(&["frf", "--system", path.to_str().unwrap()], 5.0, 1);
    assert!(
        err.contains("mass: cannot read the Matrix Market file m.mtx: not a regular file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_large_system_is_never_copied_dense() {
    let dir = scratch("dense");
    let n = 100_000;
    matrix(&dir.join("i.mtx"), n, None);
    let path = system(&dir, "i.mtx", "i.mtx", n);
    let p = path.to_str().unwrap();
    // Each would have made three 80 GB dense copies.
    for args in [
        &["loci", "--system", p][..],
        &["simulate", "--system", p, "--omega", "1"],
        &["frf", "--system", p, "--solver", "full"],
    ] {
        let err = refused(args, 10.0);
        assert!(
            err.contains(
                "mass: 100000 DOFs is more than the 2000 of an analysis on dense matrices"
            ),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_full_balance_estimated_at_hours_is_refused_with_its_estimate() {
    let dir = scratch("hours");
    matrix(&dir.join("i.mtx"), 300, None);
    matrix(&dir.join("k.mtx"), 300, Some(2.0));
    let path = system(&dir, "i.mtx", "k.mtx", 300);
    let err = refused(
        &[
            "frf",
            "--system",
            path.to_str().unwrap(),
            "--solver",
            "full",
        ],
        10.0,
    );
    // 2 N (2H + 1) = 6600 at H = 5: (6600 / 750)^3 = 681 s a point.
    assert!(err.contains("--harmonics: H = 5 with 300 DOFs: Hill's stability matrix is 6600 x 6600, about 681.472 s a point"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_large_indefinite_mass_or_stiffness_is_refused() {
    // 300 DOFs, above the 200 of the dense checks. tridiag(-1, 1.9, -1) has a positive
    // diagonal and the eigenvalue 1.9 - 2 cos(π / 301) < 0; it used to pass as a mass
    // (every point "stable") or a stiffness (every point unstable) without a word.
    let dir = scratch("indefinite");
    let n = 300;
    matrix(&dir.join("i.mtx"), n, None);
    matrix(&dir.join("k.mtx"), n, Some(2.0));
    matrix(&dir.join("bad.mtx"), n, Some(1.9));
    let mass = system(&dir, "bad.mtx", "k.mtx", n);
    let err = refused(&["frf", "--system", mass.to_str().unwrap()], 10.0);
    assert!(
        err.contains("mass: must be positive definite (its sparse Cholesky factor failed)"),
        "{err}"
    );
    let stiffness = system(&dir, "i.mtx", "bad.mtx", n);
    let err = refused(&["frf", "--system", stiffness.to_str().unwrap()], 10.0);
    assert!(
        err.contains("stiffness: must be positive semi-definite (a negative spring)"),
        "{err}"
    );
    // The definite chain passes the same checks and is solved.
    let good = system(&dir, "i.mtx", "k.mtx", n);
    let out = common::nppf(&[
        "frf",
        "--system",
        good.to_str().unwrap(),
        "--omega",
        "0.02:0.03",
        "--harmonics",
        "1",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_huge_value_is_not_echoed_whole() {
    let huge = "x".repeat(100_000);
    let err = refused(&["frf", "--stability", &huge], 5.0);
    assert!(
        err.len() < 400 && err.contains("... (100002 characters)"),
        "{}",
        &err[..err.len().min(400)]
    );
}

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
    let out = to_dev_full(
        &["frf", "--controller", "none", "--g", "0.1", "--json"],
        true,
    );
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
            assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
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

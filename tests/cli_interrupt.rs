//! Interrupted and concurrent runs (issues 12 and 22): `reproduce`, `design`, and a long
//! `testbed sweep` stopped by SIGINT mid-way exit with 130, leave nothing under the final
//! name (or the previous complete output untouched) and no temporary behind; a re-run
//! completes; two runs writing one `--out` end with one run's whole file.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nppf-interrupt-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn nppf() -> Command {
    let mut c = Command::new(assert_cmd::cargo::cargo_bin("nppf"));
    c.stdout(Stdio::null()).stderr(Stdio::null());
    c
}

fn run(args: &[&str]) {
    let status = nppf().args(args).status().unwrap();
    assert!(status.success(), "{args:?}: {status}");
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Waits until `ready()` holds (true) or the child has exited (false).
fn wait_for(child: &mut Child, mut ready: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(300) {
        if ready() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("the run neither got ready nor ended in 300 s");
}

/// Sends `signal` to the child and reaps it: it must end with 130, as after Ctrl-C.
fn signal(child: &mut Child, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        Some(130),
        "the interrupted run ended with {status}"
    );
}

/// Sends SIGINT to the child (as Ctrl-C does) and reaps it.
fn interrupt(child: &mut Child) {
    signal(child, "-INT");
}

/// The temporary sibling prefix of `name` for process `pid`.
fn temp_prefix(name: &str, pid: u32) -> String {
    format!(".{name}.tmp-{pid}-")
}

#[test]
fn an_interrupted_sweep_leaves_the_previous_file_and_no_temporary() {
    let dir = scratch("sweep");
    let out = dir.join("big.csv");
    let short = [
        "testbed", "sweep", "--force", "0.01", "--from", "8", "--to", "9",
    ];
    // A previous complete output.
    run(&[&short[..], &["--rate", "1", "--out", out.to_str().unwrap()]].concat());
    let previous = fs::read(&out).unwrap();
    assert!(previous.len() > 1000);
    // The full 550 s sweep (550 000 rows), interrupted while its file is being written.
    let mut child = nppf()
        .args(["testbed", "sweep", "--force", "0.01", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    let prefix = temp_prefix("big.csv", child.id());
    let writing = wait_for(&mut child, || {
        entries(&dir)
            .iter()
            .any(|e| e.starts_with(&prefix) && fs::metadata(dir.join(e)).is_ok_and(|m| m.len() > 0))
    });
    assert!(writing, "the sweep ended before its file was being written");
    interrupt(&mut child);
    assert_eq!(fs::read(&out).unwrap(), previous, "big.csv was touched");
    assert_eq!(entries(&dir), ["big.csv"], "a temporary was left behind");
    // A re-run completes, and its file is whole: every row as wide as the header.
    run(&[
        &short[..],
        &["--rate", "0.5", "--out", out.to_str().unwrap()],
    ]
    .concat());
    let text = fs::read_to_string(&out).unwrap();
    let width = text.lines().next().unwrap().split(',').count();
    assert_eq!(width, 7);
    assert!(text.lines().skip(1).all(|l| l.split(',').count() == width));
    assert!(text.ends_with('\n'));
    fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_interrupted_reproduce_leaves_no_folder_under_its_name() {
    let dir = scratch("reproduce");
    let out = dir.join("paper");
    let mut child = nppf()
        .args(["reproduce", "--only", "fig02,fig03", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    let prefix = temp_prefix("paper", child.id());
    // Interrupted once its first panel is written into the temporary folder.
    let started = wait_for(&mut child, || {
        entries(&dir).iter().any(|e| {
            e.starts_with(&prefix)
                && fs::read_dir(dir.join(e)).is_ok_and(|mut d| d.next().is_some())
        })
    });
    assert!(started, "reproduce ended before writing a panel");
    interrupt(&mut child);
    assert!(!out.exists(), "a partial folder is under the final name");
    assert!(entries(&dir).is_empty(), "left behind: {:?}", entries(&dir));
    // A re-run completes and holds the whole output.
    run(&[
        "reproduce",
        "--only",
        "fig02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        entries(&out),
        ["fig02.csv", "fig02.png", "fig02.svg", "report.md"]
    );
    let report = fs::read(out.join("report.md")).unwrap();
    // Interrupted again with that complete folder in place: it is left untouched.
    let mut child = nppf()
        .args(["reproduce", "--only", "fig03", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    let prefix2 = temp_prefix("paper", child.id());
    let started = wait_for(&mut child, || {
        entries(&dir).iter().any(|e| {
            e.starts_with(&prefix2)
                && fs::read_dir(dir.join(e)).is_ok_and(|mut d| d.next().is_some())
        })
    });
    assert!(started, "reproduce ended before writing a panel");
    signal(&mut child, "-TERM");
    assert_eq!(
        entries(&out),
        ["fig02.csv", "fig02.png", "fig02.svg", "report.md"]
    );
    assert_eq!(fs::read(out.join("report.md")).unwrap(), report);
    assert_eq!(entries(&dir), ["paper"], "a temporary was left behind");
    fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_interrupted_design_leaves_the_previous_folder_whole_and_no_temporary() {
    let dir = scratch("design");
    let out = dir.join("d");
    let quick = ["design", "--out", out.to_str().unwrap()];
    run(&quick);
    let previous: Vec<(String, Vec<u8>)> = entries(&out)
        .into_iter()
        .map(|e| {
            let bytes = fs::read(out.join(&e)).unwrap();
            (e, bytes)
        })
        .collect();
    assert_eq!(previous.len(), 8, "{:?}", entries(&out));
    // The beam's design (about 10 s), interrupted while it computes.
    let mut child = nppf()
        .args(["design", "--structure", "builtin:testbed-beam", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    interrupt(&mut child);
    assert_eq!(entries(&dir), ["d"], "a temporary was left behind");
    for (name, bytes) in &previous {
        assert_eq!(&fs::read(out.join(name)).unwrap(), bytes, "{name} changed");
    }
    assert_eq!(entries(&out).len(), previous.len());
    // A folder holding someone's own file is refused before anything is computed.
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = nppf().args(quick).stderr(Stdio::piped()).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("holds \"notes.txt\", which design did not write"),
        "{stderr}"
    );
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_sweeps_writing_one_file_leave_one_whole_output() {
    let dir = scratch("concurrent");
    let args = |force: &str, out: &Path| -> Vec<String> {
        [
            "testbed", "sweep", "--force", force, "--from", "7", "--to", "11", "--rate", "0.1",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([
            "--every".into(),
            "1".into(),
            "--out".into(),
            out.display().to_string(),
        ])
        .collect()
    };
    // Each run alone, for its whole output (the bed is deterministic without noise).
    let (a, b, same) = (dir.join("a.csv"), dir.join("b.csv"), dir.join("same.csv"));
    run(&args("0.004", &a)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    run(&args("0.027", &b)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    let (a, b) = (fs::read(a).unwrap(), fs::read(b).unwrap());
    assert_ne!(a, b);
    let mut first = nppf().args(args("0.004", &same)).spawn().unwrap();
    let mut second = nppf().args(args("0.027", &same)).spawn().unwrap();
    assert!(first.wait().unwrap().success());
    assert!(second.wait().unwrap().success());
    let got = fs::read(&same).unwrap();
    assert!(
        got == a || got == b,
        "same.csv is neither run's whole output"
    );
    assert_eq!(entries(&dir), ["a.csv", "b.csv", "same.csv"]);
    fs::remove_dir_all(&dir).ok();
}

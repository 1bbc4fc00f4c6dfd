//! What the CLI tests share: running `nppf` and parsing its JSON.

#![allow(dead_code)]

use assert_cmd::Command;
use serde_json::Value;

/// Runs `nppf ARGS` to completion.
pub fn nppf(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("nppf")
        .unwrap()
        .args(args)
        .output()
        .unwrap()
}

/// Runs `nppf ARGS`, which must succeed, and parses its stdout as JSON.
pub fn json(args: &[&str]) -> Value {
    let out = nppf(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

//! The subcommands of `nppf`, one file each, and what they share.

pub mod design;
pub mod export;
pub mod finite;
pub mod frf;
pub mod loci;
pub mod modes;
pub mod optimize;
pub mod reproduce;
pub mod simulate;
pub mod testbed;
pub mod tune;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_file_for_two_outputs_is_refused() {
        let a = Path::new("x.csv");
        assert!(distinct_outputs(&[("--out", Some(a)), ("--plot", None)]).is_ok());
        let e = distinct_outputs(&[("--out", Some(a)), ("--plot", Some(a))]).unwrap_err();
        assert!(e
            .to_string()
            .starts_with("--plot: names the same file as --out"));
    }
}

/// Refuses two output flags naming one file (one would silently overwrite the other):
/// `outputs` are the given output flags with their paths.
pub fn distinct_outputs(outputs: &[(&str, Option<&Path>)]) -> Result<()> {
    let given: Vec<(&str, &Path)> = outputs
        .iter()
        .filter_map(|(flag, path)| path.map(|p| (*flag, p)))
        .collect();
    for (i, (a, pa)) in given.iter().enumerate() {
        for (b, pb) in &given[i + 1..] {
            if pa == pb {
                anyhow::bail!(
                    "{b}: names the same file as {a} ({}); give each output its own file",
                    pa.display()
                );
            }
        }
    }
    Ok(())
}

/// Passes a library result's warnings on to the CLI's collector (`main` prints each on
/// stderr as `warning: ...`).
pub fn emit(warnings: &[String]) {
    for w in warnings {
        nppf_api::warn!("{w}");
    }
}

/// Reports a command-line parsing error: help and version go to stdout in full; a real
/// error is reduced to its first line (it names the argument) with exit code 2.
pub fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let mut out = std::io::stdout().lock();
            match write!(out, "{e}").and_then(|()| out.flush()) {
                Ok(()) => ExitCode::SUCCESS,
                // A closed pipe (`nppf --help | head -1`) is the reader's choice.
                Err(w) if w.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(w) => {
                    crate::output::warnln!("error: cannot write to stdout: {w}");
                    ExitCode::FAILURE
                }
            }
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = write!(std::io::stderr().lock(), "{e}");
            ExitCode::from(2)
        }
        _ => {
            // The first line names the argument, except for missing arguments, whose names
            // follow on the next lines: join those onto one line.
            let text = e.to_string();
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            let first = lines.next().unwrap_or("error: invalid arguments");
            let line = if e.kind() == ErrorKind::MissingRequiredArgument {
                let names: Vec<&str> = lines
                    .take_while(|l| l.starts_with(' '))
                    .map(str::trim)
                    .collect();
                format!("{first} {}", names.join(", "))
            } else {
                first.to_string()
            };
            crate::output::warnln!("{}", nppf_api::text::short_message(&line));
            ExitCode::from(2)
        }
    }
}

pub use nppf_api::text::num;

/// Writes a file atomically through a buffered writer ([`crate::output::atomic_write`]):
/// the bytes go to `.NAME.tmp-PID-N` beside it, renamed onto `path` when complete. The
/// path is in any error.
pub fn write_file(
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    crate::output::atomic_write(path, body)
}

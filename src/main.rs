//! `nppf`: design and analysis of linear and nonlinear positive position feedback
//! (LPPF / NPPF) controllers for Duffing oscillators. One subcommand per file in
//! `commands/`.

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use nppf::{commands, output};

#[derive(Parser)]
#[command(name = "nppf", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: tune LPPF and NPPF for a structure and predict their responses at every excitation level (table, CSV, plots).
    Design(commands::design::DesignArgs),
    /// The controller parameters alone, from the closed-form H-infinity rules (eq. 7-37) and the exact minimax; no responses.
    Tune(commands::tune::TuneArgs),
    /// Frequency response by harmonic balance + continuation, with the stability of every point (monodromy or Hill) and bifurcations (section 2.4).
    Frf(commands::frf::FrfArgs),
    /// Direct time integration: steady states, stepped and continuous sine sweeps.
    Simulate(commands::simulate::SimulateArgs),
    /// Where the isola is born and merges as delta grows, and the fold locus (beyond the paper).
    Loci(commands::loci::LociArgs),
    /// The NPPF's beta optimised for a given delta (beyond the paper), isolas included.
    Optimize(commands::optimize::OptimizeArgs),
    /// Every figure of the paper as SVG + PNG + CSV, and report.md.
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Natural frequencies, modal masses and stiffnesses at the actuator, and mode shapes of a structure (beam or matrices).
    Modes(commands::modes::ModesArgs),
    /// The experiment of section 3 on the virtual test bed: white noise, sweeps, sine (Figures 8-13).
    Testbed(commands::testbed::TestbedArgs),
    /// The designed LPPF or NPPF as dependency-free C99 and Rust for the rig's real-time loop (eq. 2-3).
    Export(commands::export::ExportArgs),
}

fn main() -> ExitCode {
    nppf::signals::install();
    let code = output_guard(|| {
        let cli = match Cli::try_parse() {
            Ok(cli) => cli,
            Err(e) => return commands::usage_error(e),
        };
        let (result, warnings) = nppf_api::warnings::collect(|| match cli.command {
            Command::Design(args) => commands::design::run(&args),
            Command::Tune(args) => commands::tune::run(&args),
            Command::Frf(args) => commands::frf::run(&args),
            Command::Simulate(args) => commands::simulate::run(&args),
            Command::Loci(args) => commands::loci::run(&args),
            Command::Optimize(args) => commands::optimize::run(&args),
            Command::Reproduce(args) => commands::reproduce::run(&args),
            Command::Testbed(args) => commands::testbed::run(&args),
            Command::Modes(args) => commands::modes::run(&args),
            Command::Export(args) => commands::export::run(&args),
        });
        for w in warnings {
            output::warn(&format!("warning: {w}"));
        }
        // Whatever stdout still buffers must reach it, or the run failed.
        let result = result.and_then(|()| {
            std::io::stdout()
                .flush()
                .map_err(|e| anyhow::Error::new(e).context("cannot write to stdout"))
        });
        match result {
            Ok(()) => ExitCode::SUCCESS,
            // A closed pipe (`nppf frf | head`) is the reader's choice, not an error.
            Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
            Err(_) if nppf::signals::requested() => {
                output::warn("interrupted: no output written");
                ExitCode::from(130)
            }
            Err(e) => {
                output::warn(&nppf_api::text::short_message(&format!("error: {e:#}")));
                exit_code(&e)
            }
        }
    });
    code
}

/// The library's own code when the error is an [`nppf_api::Error`] (2 refused input, 1 a
/// failure, 130 an interrupt); otherwise 1 when the computation or a file operation failed (a singular or diverging solve, no
/// convergence, an unstable simulated loop, a file that could not be read or written); 2
/// when the input was refused (a flag, a key or a file's content out of its range).
fn exit_code(e: &anyhow::Error) -> ExitCode {
    use nppf_engine::EngineError;
    use nppf_ppf::PpfError;
    use nppf_testbed::TestbedError;
    if let Some(e) = e.chain().find_map(|c| c.downcast_ref::<nppf_api::Error>()) {
        return ExitCode::from(e.exit_code());
    }
    let engine_failure = |e: &EngineError| !matches!(e, EngineError::InvalidInput(_));
    let failed = e.chain().any(|c| {
        c.is::<std::io::Error>()
            || c.is::<nppf_plot::Error>()
            || c.downcast_ref::<EngineError>().is_some_and(engine_failure)
            || match c.downcast_ref::<PpfError>() {
                Some(PpfError::NoConvergence { .. }) => true,
                Some(PpfError::Engine(e)) => engine_failure(e),
                _ => false,
            }
            || match c.downcast_ref::<TestbedError>() {
                Some(TestbedError::Unstable { .. }) => true,
                Some(TestbedError::Signal(e)) => engine_failure(e),
                Some(TestbedError::Design(PpfError::NoConvergence { .. })) => true,
                _ => false,
            }
    });
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::from(2)
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The start of the message with which `print!`/`println!` (`eprint!`/`eprintln!`) panic
/// when stdout (stderr) cannot be written.
const PRINT_PANIC: [&str; 2] = ["failed printing to stdout: ", "failed printing to stderr: "];

/// Runs `run` so that a failed `print!`/`eprint!` ends the program without a panic
/// message: a closed pipe quietly with exit 0 (the reader stopped reading, as `head`
/// does), any other write error (a full disk) with one line on stderr, if stderr can still
/// take it, and exit 1. Files being written at that moment are left only as their
/// temporary names ([`output`]). Any other panic is a bug and is reported as usual.
fn output_guard(run: impl FnOnce() -> ExitCode) -> ExitCode {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if print_failure(info.payload()).is_none() {
            default_hook(info);
        }
    }));
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(code) => code,
        Err(payload) => match print_failure(payload.as_ref()) {
            Some(message) if message.ends_with(&broken_pipe_text()) => ExitCode::SUCCESS,
            Some(message) => {
                let message = message.replacen("failed printing to", "cannot write to", 1);
                output::warn(&format!("error: {message}"));
                ExitCode::FAILURE
            }
            None => std::panic::resume_unwind(payload),
        },
    }
}

/// The message of a panic raised by a failed `print!`/`eprint!`, if it is one.
fn print_failure(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    let message = payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))?;
    PRINT_PANIC
        .iter()
        .any(|p| message.starts_with(p))
        .then_some(message)
}

/// How a broken pipe's `io::Error` is displayed, as it ends a print panic's message.
fn broken_pipe_text() -> String {
    // EPIPE is 32 on Linux, the BSDs and macOS.
    #[cfg(unix)]
    {
        std::io::Error::from_raw_os_error(32).to_string()
    }
    #[cfg(not(unix))]
    {
        std::io::Error::from(std::io::ErrorKind::BrokenPipe).to_string()
    }
}

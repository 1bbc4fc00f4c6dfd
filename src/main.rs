//! `nppf`: design and analysis of linear and nonlinear positive position feedback
//! (LPPF / NPPF) controllers for Duffing oscillators. One subcommand per file in
//! `commands/`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod commands;
mod figures;
mod plots;
mod progress;
mod system_file;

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
    /// Frequency response by harmonic balance + continuation, with Hill stability and bifurcations (section 2.4).
    Frf(commands::frf::FrfArgs),
    /// Direct time integration: steady states, stepped and continuous sine sweeps.
    Simulate(commands::simulate::SimulateArgs),
    /// Where the isola is born and merges as delta grows, and the fold locus (beyond the paper).
    Loci(commands::loci::LociArgs),
    /// The NPPF's beta optimised for a given delta (beyond the paper), isolas included.
    Optimize(commands::optimize::OptimizeArgs),
    /// Every figure of the paper as SVG + PNG + CSV, and report.md.
    Reproduce(commands::reproduce::ReproduceArgs),
    /// The experiment of section 3 on the virtual test bed: white noise, sweeps, sine (Figures 8-13).
    Testbed(commands::testbed::TestbedArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return commands::usage_error(e),
    };
    let result = match cli.command {
        Command::Design(args) => commands::design::run(&args),
        Command::Tune(args) => commands::tune::run(&args),
        Command::Frf(args) => commands::frf::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::Loci(args) => commands::loci::run(&args),
        Command::Optimize(args) => commands::optimize::run(&args),
        Command::Reproduce(args) => commands::reproduce::run(&args),
        Command::Testbed(args) => commands::testbed::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`nppf frf | head`) is the reader's choice, not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

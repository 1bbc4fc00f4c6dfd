//! `nppf export`: the designed LPPF or NPPF as C99 and Rust for the rig
//! ([`nppf_api::export`]), written to a folder whole or not at all.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use nppf_api::export::{export, ExportRequest};

use crate::output::outln;

/// Arguments of `nppf export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub request: ExportRequest,
    /// Folder for nppf_controller.h, nppf_controller.c, nppf_controller.rs and
    /// controller.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Print controller.json on stdout too.
    #[arg(long)]
    pub json: bool,
}

/// The files `nppf export` writes.
const FILES: [&str; 4] = [
    "nppf_controller.h",
    "nppf_controller.c",
    "nppf_controller.rs",
    "controller.json",
];

/// Runs `nppf export`.
pub fn run(args: &ExportArgs) -> Result<()> {
    crate::output::check_replaceable(&args.out, "export", |name| FILES.contains(&name))?;
    let result = export(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    let folder = crate::output::AtomicDir::new(&args.out)?;
    for (name, text) in &result.files {
        super::write_file(&folder.path().join(name), |w| write!(w, "{text}"))?;
    }
    folder.commit()?;
    if args.json {
        let json = serde_json::to_string_pretty(&result.json)?;
        outln!("{json}").map_err(super::finite::stdout_error)?;
    }
    Ok(())
}

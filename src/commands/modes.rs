//! `nppf modes`: the natural frequencies of a structure and each mode's modal mass and
//! stiffness referred to the actuator point (`nppf_structure`), as a table or JSON; the
//! mass-normalised shapes as CSV with `--out`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use nppf_api::modes::{modes, ModesRequest};

use crate::commands::num;
use crate::output::outln;

/// Arguments of `nppf modes`.
#[derive(Args, Debug)]
pub struct ModesArgs {
    #[command(flatten)]
    pub request: ModesRequest,
    /// Print the summary as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Folder for modes.json and shapes.csv.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Modes shown in the table (all of them in the JSON).
const TABLE_MODES: usize = 10;

/// Runs `nppf modes`.
pub fn run(args: &ModesArgs) -> Result<()> {
    if let Some(out) = &args.out {
        crate::output::check_replaceable(out, "modes", |name| {
            matches!(name, "modes.json" | "shapes.csv")
        })?;
    }
    let result = modes(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    let summary = &result.summary;
    // The summary in its fields' order (`to_json`'s object, whose keys a `Value` sorts).
    let json = super::finite::json_text(summary)?;
    if let Some(out) = &args.out {
        // Both files or neither, under a temporary name until whole.
        let folder = crate::output::AtomicDir::new(out)?;
        let dir = folder.path();
        super::write_file(&dir.join("modes.json"), |w| writeln!(w, "{json}"))?;
        let (header, rows) = result.shapes_rows();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        super::finite::write_csv(Some(&dir.join("shapes.csv")), &header, &rows)?;
        folder.commit()?;
    }
    if args.json {
        outln!("{json}").map_err(super::finite::stdout_error)?;
        return Ok(());
    }
    let opt = |v: Option<f64>| v.map_or("node".to_string(), num);
    let mut t = format!(
        "{} DOFs, {}; modal mass and stiffness referred to the actuator point\n",
        summary.dofs,
        if summary.collocated {
            "collocated sensor"
        } else {
            "separate sensor"
        }
    );
    if let Some(b) = &summary.beam {
        t.push_str(&format!(
            "beam {} m, {} elements, tip mass {} kg; actuator at {} m, sensor at {} m\n",
            num(b.beam.length),
            b.beam.elements,
            num(b.beam.tip_mass),
            num(b.actuator_position),
            num(b.sensor_position)
        ));
    }
    t.push_str(&format!(
        "  {:<5} {:<12} {:<12} {:<14} {:<8}\n",
        "mode", "f (Hz)", "m (kg)", "k (N/m)", "zeta"
    ));
    for r in 0..summary.natural_frequencies_hz.len().min(TABLE_MODES) {
        t.push_str(&format!(
            "  {:<5} {:<12} {:<12} {:<14} {:<8}\n",
            r + 1,
            num(summary.natural_frequencies_hz[r]),
            opt(summary.modal_mass[r]),
            opt(summary.modal_stiffness[r]),
            num(summary.damping_ratios[r])
        ));
    }
    if summary.natural_frequencies_hz.len() > TABLE_MODES {
        t.push_str(&format!(
            "  ... {} modes in all (--json lists every one)\n",
            summary.natural_frequencies_hz.len()
        ));
    }
    if let Some(f) = summary.static_flexibility_m_per_n {
        t.push_str(&format!(
            "static flexibility at the actuator: {} m/N (1/k of mode 1 alone: {})\n",
            num(f),
            opt(summary.modal_stiffness[0].map(|k| 1.0 / k))
        ));
    }
    crate::output::out!("{t}").map_err(super::finite::stdout_error)?;
    if let Some(dir) = &args.out {
        outln!("modes.json and shapes.csv written to {}", dir.display())
            .map_err(super::finite::stdout_error)?;
    }
    Ok(())
}

//! `nppf design`, the main job: the tuned LPPF and NPPF for the built-in test bed (Table 1)
//! or a design file, and what each achieves at every excitation level, from rest and in
//! the worst case over coexisting responses (`nppf_ppf::performance`); a table or JSON,
//! plots and a CSV.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use nppf_api::design::{design, frf_table, named, y1, DesignRequest, FRF_HEADER};
use nppf_plot::{Figure, Line, CYCLE};
use nppf_ppf::performance::{BetaRule, Performance, ResponseSummary, Summary};

use crate::commands::num;
use crate::output::{out, outln, AtomicDir};

/// Arguments of `nppf design`.
#[derive(Args, Debug)]
pub struct DesignArgs {
    #[command(flatten)]
    pub request: DesignRequest,
    /// Output folder for the plots, CSV and summary.json.
    #[arg(long, value_name = "DIR", default_value = "design")]
    pub out: PathBuf,
    /// Print summary.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Whether `name` is an entry `design` writes in `--out`.
fn ours(name: &str) -> bool {
    matches!(name, "frf.csv" | "summary.json" | "single_mode")
        || name.starts_with("mode_")
        || (name.starts_with("frf_") && (name.ends_with(".svg") || name.ends_with(".png")))
}

/// Runs `nppf design`. The folder is built under a temporary name and renamed when whole
/// ([`AtomicDir`]): an interrupted or failed run leaves the previous one as it was.
pub fn run(args: &DesignArgs) -> Result<()> {
    crate::output::check_replaceable(&args.out, "design", ours)?;
    let result = design(&args.request, &crate::progress::Bars::default())?;
    super::emit(&result.warnings);
    if let Some(path) = &args.request.structure {
        return run_structure(args, path, &result);
    }
    let (Some(performance), Some(summary)) = (result.performance(), result.summary()) else {
        anyhow::bail!("design: no single-mode result");
    };
    let json = result.json_text();
    let folder = AtomicDir::new(&args.out)?;
    let dir = folder.path();
    plot(performance, dir)?;
    write_csv(performance, &dir.join("frf.csv"))?;
    super::write_file(&dir.join("summary.json"), |w| writeln!(w, "{json}"))?;
    folder.commit()?;
    if args.json {
        outln!("{json}").map_err(super::finite::stdout_error)?;
    } else {
        out!("{}", table(summary)).map_err(super::finite::stdout_error)?;
        outln!(
            "plots, frf.csv and summary.json written to {}",
            args.out.display()
        )
        .map_err(super::finite::stdout_error)?;
    }
    Ok(())
}

/// A reduction in dB to one decimal ("0.0", never "-0.0"), or "-" when the controlled
/// and uncontrolled maxima both lie at an end of the range (no peaks compared).
fn db(v: Option<f64>, compared: bool) -> String {
    match v {
        Some(v) if compared && v.is_finite() => {
            let s = format!("{v:.1}");
            if s == "-0.0" {
                "0.0".into()
            } else {
                s
            }
        }
        _ => "-".into(),
    }
}

/// `frf_none`, `frf_lppf`, `frf_nppf` (SVG and PNG): every level's main branch, and its
/// detached branches thinner in the same colour; unstable parts dashed.
fn plot(perf: &Performance, out: &std::path::Path) -> Result<()> {
    let (m_per_n, hz) = perf.scales();
    let h = perf.options.harmonics;
    for (c, title) in [(0, "No control"), (1, "LPPF"), (2, "NPPF")] {
        let title = match (c, perf.options.beta) {
            (2, rule) => format!("{title} (beta: {}); dashed: unstable", rule.name()),
            _ => format!("{title}; dashed: unstable"),
        };
        let mut fig = Figure::new()
            .title(title)
            .x_label("f (Hz)")
            .y_label("max |x| / F (m/N)");
        let mut name = "";
        for (i, level) in perf.levels.iter().enumerate() {
            let (n, p) = named(level)[c];
            name = n;
            let colour = CYCLE[i % CYCLE.len()];
            let label = format!("F = {} mN", num(level.force * 1e3));
            let branches = std::iter::once(&p.main).chain(p.detached.iter().map(|d| &d.response));
            let mut labelled = [false; 2];
            for (j, r) in branches.enumerate() {
                let pts = r.points();
                let f: Vec<f64> = pts.iter().map(|q| q.omega * hz).collect();
                let y: Vec<f64> = pts.iter().map(|q| y1(&q.x, h) * m_per_n).collect();
                let stable: Vec<bool> = (0..pts.len())
                    .map(|k| r.stable(k).unwrap_or(true))
                    .collect();
                let line = Line::new(&f, &y)
                    .stability(&stable)
                    .colour(colour)
                    .width(if j == 0 { 1.5 } else { 1.0 });
                // One legend entry for the main branch, one per kind of detached branch.
                let closed = j > 0 && p.detached[j - 1].closed;
                fig.add(if j == 0 {
                    line.label(label.clone())
                } else if !std::mem::replace(&mut labelled[closed as usize], true) {
                    line.label(format!(
                        "{label}, {}",
                        if closed { "isola" } else { "detached" }
                    ))
                } else {
                    line
                });
            }
        }
        crate::plots::save(&fig, &out.join(format!("frf_{name}.svg")))?;
        crate::plots::save(&fig, &out.join(format!("frf_{name}.png")))?;
    }
    Ok(())
}

/// `frf.csv`: one row per point of every branch ([`nppf_api::design::frf_rows`]), by
/// the `csv` crate (the controller's name quoted); a non-finite number is refused before
/// it is written.
fn write_csv(perf: &Performance, path: &std::path::Path) -> Result<()> {
    super::finite::write_csv(Some(path), &FRF_HEADER, &frf_table(perf))
}

/// The human-readable summary.
fn table(s: &Summary) -> String {
    let mut t = String::new();
    let (l, np) = (&s.lppf, &s.nppf);
    t.push_str(&format!(
        "LPPF: g = {}, mu = {}, alpha = {}, omega_f = {} rad/s; stability margin 1 - g1/g1_max = {}\n",
        num(l.g),
        num(l.mu),
        num(l.alpha),
        num(l.omega_f_rad_s),
        num(l.stability_margin)
    ));
    let beta = match np.beta_rule {
        BetaRule::Series => format!("beta = {} (eq. 37)", num(np.beta)),
        BetaRule::Exact => format!("beta = {} (root of eq. 36)", num(np.beta_exact)),
        BetaRule::Optimal => "beta optimised for the worst case at each level (column beta)".into(),
        BetaRule::Robust => format!(
            "beta = {}, the one best over all levels",
            num(s.levels[0].nppf.beta.unwrap_or(f64::NAN))
        ),
    };
    t.push_str(&format!(
        "NPPF: the same, with {beta}; eq. (37) {}, root of eq. (36) {}\n\n",
        num(np.beta),
        num(np.beta_exact)
    ));
    t.push_str(
        "receptance max |x|/F (m/N): from rest (main branch) and worst (any stable response, isolas included)\n",
    );
    t.push_str(&format!(
        "  {:<7} {:<8} {:<10} | {:<8} {:<8} {:<8} {:<8} {:<5} | {:<8} {:<8} {:<8} {:<8} {:<8} {:<5}\n",
        "F (mN)", "delta", "none", "LPPF", "dB", "worst", "dB", "equal", "beta", "NPPF", "dB", "worst", "dB", "equal"
    ));
    let cols = |r: &ResponseSummary, none_at_end: bool| {
        let compared = !(none_at_end && r.at_range_end);
        format!(
            "{:<8} {:<8} {:<8} {:<8} {:<5}",
            format!("{:.5}", r.max_receptance_m_per_n),
            db(r.peak_reduction_db, compared),
            format!(
                "{:.5}{}",
                r.worst_receptance_m_per_n,
                if r.worst_receptance_m_per_n > r.max_receptance_m_per_n * (1.0 + 1e-9) {
                    "!"
                } else {
                    ""
                }
            ),
            db(r.worst_reduction_db, compared),
            if r.equal_peaks { "yes" } else { "no" }
        )
    };
    for lv in &s.levels {
        let row = format!(
            "  {:<7} {:<8} {:<10} | {} | {:<8} {}",
            num(lv.force_n * 1e3),
            format!("{:.5}", lv.delta),
            format!(
                "{:.5}{}",
                lv.none.max_receptance_m_per_n,
                if lv.none.at_range_end { "+" } else { "" }
            ),
            cols(&lv.lppf, lv.none.at_range_end),
            format!("{:.4}", lv.nppf.beta.unwrap_or(f64::NAN)),
            cols(&lv.nppf, lv.none.at_range_end),
        );
        t.push_str(row.trim_end());
        t.push('\n');
    }
    let largest = |v: Option<f64>| v.map_or("none".into(), |x| format!("{} mN", num(x * 1e3)));
    t.push_str(&format!(
        "\nlargest level with equal peaks (within 5 %, no larger stable response elsewhere): LPPF {}, NPPF {}\n",
        largest(l.largest_equal_peak_force_n),
        largest(np.largest_equal_peak_force_n)
    ));
    let mut notes = Vec::new();
    for lv in &s.levels {
        for (name, r) in [("LPPF", &lv.lppf), ("NPPF", &lv.nppf)] {
            for iso in r.isolas.iter() {
                if let (Some(m), Some(f)) = (
                    iso.max_stable_receptance_m_per_n,
                    iso.max_stable_frequency_hz,
                ) {
                    notes.push(format!(
                        "  {name} at {} mN: a stable {} over {:.2}-{:.2} Hz reaching {:.5} m/N at {:.2} Hz\n",
                        num(lv.force_n * 1e3),
                        if iso.closed { "isola" } else { "detached branch" },
                        iso.frequency_range_hz[0],
                        iso.frequency_range_hz[1],
                        m,
                        f
                    ));
                }
            }
        }
    }
    if !notes.is_empty() {
        t.push_str("!: a stable response coexists above the one from rest; a disturbance can put the structure there:\n");
        for n in notes {
            t.push_str(&n);
        }
    }
    if s.levels
        .iter()
        .any(|l| l.none.at_range_end && (l.lppf.at_range_end || l.nppf.at_range_end))
    {
        t.push_str(
            "-: both maxima at an end of the range, no peak to compare (no reduction given)\n",
        );
    }
    if s.levels.iter().any(|l| l.none.at_range_end) {
        t.push_str(
            "+: the uncontrolled resonance lies beyond the range; its reduction is a lower bound\n",
        );
    }
    t
}

/// `nppf design --structure FILE --mode R`: the design on mode R and its check on the
/// whole structure (`nppf_structure::design`); the same plots, CSV and summary keys as
/// the single-mode design, the single-mode design's plots in `single_mode/`.
fn run_structure(
    args: &DesignArgs,
    path: &std::path::Path,
    result: &nppf_api::design::DesignResult,
) -> Result<()> {
    let designs = result.structure_designs();
    let several = designs.len() > 1;
    let mut text = String::new();
    let folder = AtomicDir::new(&args.out)?;
    for d in designs {
        let dir = if several {
            folder.path().join(format!("mode_{}", d.summary.mode))
        } else {
            folder.path().to_path_buf()
        };
        write_structure(d, &dir)?;
        text.push_str(&structure_table(d, path));
    }
    let json = result.json_text();
    if several {
        super::write_file(&folder.path().join("summary.json"), |w| {
            writeln!(w, "{json}")
        })?;
    }
    folder.commit()?;
    if args.json {
        outln!("{json}").map_err(super::finite::stdout_error)?;
        return Ok(());
    }
    out!("{text}").map_err(super::finite::stdout_error)?;
    outln!(
        "plots, frf.csv and summary.json written to {}{} (the single-mode design's in single_mode/)",
        args.out.display(),
        if several { "/mode_R" } else { "" }
    )
    .map_err(super::finite::stdout_error)?;
    Ok(())
}

/// One structure design's plots, CSV and summary in `dir` (the single-mode design's in
/// `dir/single_mode`).
fn write_structure(
    d: &nppf_structure::design::StructureDesign,
    dir: &std::path::Path,
) -> Result<()> {
    let json = super::finite::json_text(&d.summary)?;
    std::fs::create_dir_all(dir.join("single_mode"))
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    let perf = d.as_performance();
    plot(&perf, dir)?;
    write_csv(&perf, &dir.join("frf.csv"))?;
    plot(&d.sdof, &dir.join("single_mode"))?;
    write_csv(&d.sdof, &dir.join("single_mode").join("frf.csv"))?;
    super::write_file(&dir.join("summary.json"), |w| writeln!(w, "{json}"))
}

/// The human-readable summary of one structure design.
fn structure_table(d: &nppf_structure::design::StructureDesign, path: &std::path::Path) -> String {
    let s = &d.summary;
    let mut t = format!(
        "mode {} of {} ({} Hz, m = {} kg, k = {} N/m at the actuator, zeta = {}); model: modes {:?}{}\n",
        s.mode,
        path.display(),
        num(s.natural_frequency_hz),
        num(d.sdof.setup.plant.m1),
        num(d.sdof.setup.plant.k_t()),
        num(s.zeta),
        s.structure.modes_in_model,
        if s.structure.static_correction_hz.is_some() {
            " + static correction"
        } else {
            ""
        }
    );
    if !s.other_filters.is_empty() {
        t.push_str(&format!(
            "with the filters of modes {:?} in place; tuned to {} Hz\n",
            s.other_filters,
            num(s.tuning_frequency_hz)
        ));
    }
    t.push_str(&table(&s.as_summary()));
    t.push_str(&format!(
        "\nclosed loop: {}, smallest damping ratio {} (structure alone {}); unstable from g1 = {} (single-mode eq. 20: {})\n",
        if s.closed_loop_stable { "stable" } else { "UNSTABLE" },
        num(s.closed_loop.min_damping_ratio),
        num(s.closed_loop.open_loop_min_damping_ratio),
        s.closed_loop.g1_max.map_or("never".into(), num),
        num(s.closed_loop.g1_max_single_mode)
    ));
    if !s.spillover.is_empty() {
        t.push_str("spillover: peak receptance (m/N) of the other modes, reduction in dB (negative: amplified)\n");
        for sp in &s.spillover {
            for l in &sp.levels {
                t.push_str(&format!(
                    "  mode {} ({:.2} Hz) at {} mN: none {:.4e}, LPPF {:.4e} ({:.3} dB), NPPF {:.4e} ({:.3} dB)\n",
                    sp.mode,
                    sp.frequency_hz,
                    num(l.force_n * 1e3),
                    l.none.receptance_m_per_n,
                    l.lppf.receptance_m_per_n,
                    l.lppf_reduction_db,
                    l.nppf.receptance_m_per_n,
                    l.nppf_reduction_db
                ));
            }
        }
    }
    t.push_str(
        "single-mode design of the same mode (nppf design), from rest: none / LPPF / NPPF (m/N)\n",
    );
    for l in &s.single_mode.levels {
        t.push_str(&format!(
            "  {} mN: {:.5} / {:.5} / {:.5}\n",
            num(l.force_n * 1e3),
            l.none.max_receptance_m_per_n,
            l.lppf.max_receptance_m_per_n,
            l.nppf.max_receptance_m_per_n
        ));
    }
    t
}

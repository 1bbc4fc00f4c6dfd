//! `nppf reproduce`: every figure of the paper, one file per figure, each writing its
//! panels (SVG + PNG + the CSV behind them) and a section of `report.md`.
//!
//! | figure | file | what |
//! |---|---|---|
//! | 2, 3 | `fig02.rs`, `fig03.rs` | the linear receptance eq. (8) for several α and g |
//! | 4(a), 4(b) | `fig04.rs` | NPPF by harmonic balance: β sweep, NPPF vs LPPF |
//! | 5(a)-(c) | `fig05.rs` | LPPF and NPPF for δ from 0.0001 to 0.008, the quasi-periodic response |
//! | 8-13 | `fig08.rs` ... `fig13.rs` | the virtual test bed of section 3 |
//! | beyond | `beyond.rs` | fold loci and isola merge; max response against δ with β optimised (issue 7) |

pub mod beyond;
pub mod fig02;
pub mod fig03;
pub mod fig04;
pub mod fig05;
pub mod fig08;
pub mod fig09;
pub mod fig10;
pub mod fig11;
pub mod fig12;
pub mod fig13;
#[cfg(test)]
mod tests;

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use nppf_engine::frf::{frequency_response, peaks, FrequencyResponse, FrfOptions, Peak};
use nppf_engine::hb::{max_abs, HbOptions};
use nppf_plot::Figure;
use nppf_ppf::model::Normalised;
use nppf_ppf::system::{normalised_system, Control};
use nppf_ppf::tuning::{lppf, nppf};

use crate::output::atomic_write as write_file;

/// One section of `report.md`.
pub struct Section {
    pub title: String,
    /// What the paper says the figure shows.
    pub paper: String,
    /// What the program found, one bullet each.
    pub found: Vec<String>,
    pub files: Vec<String>,
    /// What the CSV's columns hold, where more than the header says (empty fields).
    pub csv_notes: Vec<String>,
}

impl Section {
    pub fn new(title: &str, paper: &str) -> Self {
        Self {
            title: title.into(),
            paper: paper.into(),
            found: Vec::new(),
            files: Vec::new(),
            csv_notes: Vec::new(),
        }
    }

    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "## {}\n\n**The paper:** {}\n\n**Found:**\n\n",
            self.title, self.paper
        );
        for f in &self.found {
            let _ = writeln!(s, "- {f}");
        }
        if !self.files.is_empty() {
            let _ = writeln!(
                s,
                "\nFiles: {}",
                self.files
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        for n in &self.csv_notes {
            let _ = writeln!(s, "\nCSV: {n}");
        }
        s.push('\n');
        s
    }
}

/// Where the panels go: the temporary folder of `reproduce`'s
/// [`AtomicDir`](crate::output::AtomicDir), renamed to `--out` when every panel is written.
pub struct Output {
    pub dir: PathBuf,
}

impl Output {
    /// Writes `name.svg` and `name.png` and records them in `section`.
    pub fn figure(&self, section: &mut Section, name: &str, figure: &Figure) -> Result<()> {
        for ext in ["svg", "png"] {
            let file = format!("{name}.{ext}");
            crate::plots::save(figure, &self.dir.join(&file))?;
            section.files.push(file);
        }
        Ok(())
    }

    /// Writes `name.csv` from a header and rows of [`Cell`]s by the `csv` crate: labels
    /// quoted, numbers in their shortest exact form. Refused before anything is written:
    /// a row of the wrong length, a column that mixes labels with numbers, a non-finite
    /// number (a value that is not defined is a [`Cell::Empty`], whose meaning the figure's
    /// section states).
    pub fn csv(
        &self,
        section: &mut Section,
        name: &str,
        header: &[&str],
        rows: &[Vec<Cell>],
    ) -> Result<()> {
        let file = format!("{name}.csv");
        check_table(&file, header, rows)?;
        write_file(&self.dir.join(&file), |w| write_table(w, header, rows))?;
        section.files.push(file);
        Ok(())
    }

    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }
}

pub use nppf_api::table::{check_table, write_table, Cell};

/// The paper's section 2.4 parameters: g = 0.05, μ = 1 (eq. 11), α from eq. (14), β from
/// eq. (37) times `beta_ratio`, 1 % primary damping.
pub fn paper_params(delta: f64, beta_ratio: f64) -> Normalised {
    let g = 0.05;
    Normalised {
        omega_1: 1.0,
        mu: lppf::MU_OPT,
        g,
        delta,
        beta: nppf::beta_opt_series(g) * beta_ratio,
        alpha: lppf::alpha_opt(g),
        zeta: 0.01,
    }
}

/// A harmonic-balance frequency response (H = 5, as the paper) with its refined peaks of
/// `max |y1|`.
pub struct Response {
    pub response: FrequencyResponse,
    pub peaks: Vec<Peak>,
}

impl Response {
    /// `max |y1|` of a coefficient vector.
    pub fn y1(&self, x: &[f64]) -> f64 {
        max_abs(x, self.dofs(), self.response.harmonics, 0)
    }
    fn dofs(&self) -> usize {
        self.response
            .points()
            .first()
            .map_or(1, |p| p.x.len() / (2 * self.response.harmonics + 1))
    }
    /// The largest of the peaks (and of the range ends, where a resonance lies beyond it).
    pub fn max(&self) -> (f64, f64) {
        self.response
            .points()
            .iter()
            .map(|p| (p.omega, self.y1(&p.x)))
            .chain(self.peaks.iter().map(|p| (p.omega, p.amplitude)))
            .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a })
    }
    /// CSV rows `prefix..., omega, max_y1, stable` (1 stable, 0 not; 1 when stability
    /// was not computed).
    pub fn rows(&self, prefix: &[Cell]) -> Vec<Vec<Cell>> {
        branch_rows(&self.response, |x| self.y1(x), prefix)
    }
}

/// CSV rows `prefix..., omega, amplitude, stable` of a continued branch.
pub fn branch_rows(
    response: &FrequencyResponse,
    amplitude: impl Fn(&[f64]) -> f64,
    prefix: &[Cell],
) -> Vec<Vec<Cell>> {
    response
        .points()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut row = prefix.to_vec();
            row.extend([
                Cell::Number(p.omega),
                Cell::Number(amplitude(&p.x)),
                Cell::Flag(response.stable(i).unwrap_or(true)),
            ]);
            row
        })
        .collect()
}

/// Harmonic balance as the paper: 5 harmonics, continuation over `omega`, stability.
pub fn options(omega: [f64; 2]) -> FrfOptions {
    FrfOptions::over(HbOptions::default().harmonics, omega)
}

pub fn solve(p: &Normalised, control: Control, omega: [f64; 2]) -> Result<Response> {
    let sys = normalised_system(p, control)?;
    let options = options(omega);
    let response = frequency_response(&sys, &options, |_| {})?;
    let n = sys.dofs();
    let peaks = peaks(&sys, &options, &response, |x| max_abs(x, n, 5, 0))?;
    Ok(Response { response, peaks })
}

/// "Ω = a, |y1| = b" lists of the peaks.
pub fn describe_peaks(r: &Response) -> String {
    let list: Vec<String> = r
        .peaks
        .iter()
        .map(|p| format!("{:.4} at Ω = {:.4}", p.amplitude, p.omega))
        .collect();
    if list.is_empty() {
        "no interior peak".into()
    } else {
        list.join(", ")
    }
}

/// The bifurcations of a response as text.
pub fn describe_bifurcations(r: &Response) -> String {
    let list: Vec<String> = r
        .response
        .bifurcations
        .iter()
        .map(|b| {
            format!(
                "{} at Ω = {:.4} (|y₁| = {:.3})",
                b.kind.name().replace('_', "-"),
                b.omega,
                r.y1(&b.x)
            )
        })
        .collect();
    if list.is_empty() {
        "none".into()
    } else {
        list.join(", ")
    }
}

/// Relative difference of the two highest interior peaks, `|P2 − P1| / min`.
pub fn peak_gap(r: &Response) -> Option<f64> {
    let mut v: Vec<f64> = r.peaks.iter().map(|p| p.amplitude).collect();
    v.sort_by(|a, b| b.total_cmp(a));
    (v.len() >= 2).then(|| (v[0] - v[1]) / v[1])
}

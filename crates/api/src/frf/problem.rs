//! The system and settings of one frequency response: the PPF system or a general
//! system with the harmonics, the range, the output DOF and the continuation options;
//! and the largest response found over the range.

use anyhow::{bail, Result};
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::stability::StabilityMethod;
use nppf_engine::system::MechanicalSystem;
use serde_json::{json, Value};

use super::full::Computed;
use crate::params::{harmonics_warning, parse_range, PpfArgs, SystemChoice};
use crate::system_file::MAX_HARMONICS;
use crate::text::num;

/// A system to analyse, with names for its DOFs and the analysis settings.
pub struct Problem {
    pub system: MechanicalSystem,
    pub dof_names: Vec<String>,
    pub harmonics: usize,
    pub omega: [f64; 2],
    pub output_dof: usize,
    pub description: Value,
    /// AFT samples per period (the file's `analysis.time_samples`), else the default.
    pub time_samples: Option<usize>,
    /// How the stability is computed (monodromy where it applies, unless changed).
    pub stability: StabilityMethod,
}

impl Problem {
    /// The PPF system or a general system file, with command-line overrides.
    pub fn from_args(
        ppf: &PpfArgs,
        system: Option<&crate::system_file::SystemSource>,
        harmonics: Option<usize>,
        omega: Option<&str>,
        output_dof: Option<usize>,
    ) -> Result<Self> {
        let omega_flag = omega.map(|o| parse_range("--omega", o)).transpose()?;
        let choice = SystemChoice::from_source(ppf, system)?;
        Self::from_choice(choice, harmonics, omega_flag, output_dof)
    }

    /// A chosen system (the PPF system, a file, or one built by a library caller) with the
    /// analysis settings: the flags' values, else the file's, else the defaults; checked.
    pub fn from_choice(
        choice: SystemChoice,
        harmonics: Option<usize>,
        omega_flag: Option<[f64; 2]>,
        output_dof: Option<usize>,
    ) -> Result<Self> {
        let output_dof = choice.output_dof(output_dof)?;
        if let Some(h) = harmonics {
            if !(1..=MAX_HARMONICS).contains(&h) {
                bail!(
                    "--harmonics: must be from 1 to {MAX_HARMONICS} (larger H takes minutes), got {h}"
                );
            }
        }
        // The file's analysis.harmonics is checked when the file is read.
        let harmonics = harmonics.or(choice.analysis.harmonics).unwrap_or(5);
        if let Some(w) = harmonics_warning(harmonics, choice.system.dofs())? {
            crate::warn!("{w}");
        }
        let omega = omega_flag.or(choice.analysis.omega).unwrap_or([0.6, 1.5]);
        let time_samples = choice.analysis.time_samples;
        let SystemChoice {
            system,
            dof_names,
            description,
            ..
        } = choice;
        Ok(Self {
            system,
            dof_names,
            harmonics,
            omega,
            output_dof,
            description,
            time_samples,
            stability: StabilityMethod::default(),
        })
    }

    pub fn frf_options(&self, max_step: f64) -> Result<FrfOptions> {
        let mut options = Self::options(self.harmonics, self.omega, max_step)?;
        options.hb.time_samples = self.time_samples;
        options.stability = self.stability;
        Ok(options)
    }

    /// The analysis options for `harmonics`, the range `omega` and `--max-step`.
    pub fn options(harmonics: usize, omega: [f64; 2], max_step: f64) -> Result<FrfOptions> {
        let defaults = ContinuationOptions::default();
        if !(max_step >= defaults.min_step && max_step <= 1.0) {
            bail!(
                "--max-step: must be from {:e} (the continuation's smallest step) to 1, got {}",
                defaults.min_step,
                num(max_step)
            );
        }
        let mut options = FrfOptions::over(harmonics, omega);
        options.continuation.max_step = max_step;
        options.continuation.initial_step = defaults.initial_step.min(max_step);
        Ok(options)
    }
}

/// The largest response over the range on any branch.
#[derive(Debug, Clone, Copy)]
pub struct Maximum {
    pub omega: f64,
    pub amplitude: f64,
    /// At an end of the range, the response still rising towards it: a resonance lies
    /// beyond the range.
    pub at_range_end: bool,
}

impl Maximum {
    pub fn to_json(self) -> Value {
        json!({ "omega": self.omega, "amplitude": self.amplitude, "at_range_end": self.at_range_end })
    }
}

/// The largest response over the range on any branch: the highest peak, or a range end
/// when the response is still rising there (a resonance beyond the range).
pub fn maximum(problem: &Problem, branches: &[Computed]) -> Maximum {
    let d = problem.output_dof;
    let (omega, amplitude, at_end) = branches
        .iter()
        .flat_map(|c| {
            let points = (c.response.points().iter())
                .zip(&c.amplitudes)
                .map(|(p, a)| (p.omega, a[d], true));
            c.peaks
                .iter()
                .map(|p| (p.omega, p.amplitude, false))
                .chain(points)
        })
        .fold((f64::NAN, f64::NEG_INFINITY, false), |a, b| {
            if b.1 > a.1 {
                b
            } else {
                a
            }
        });
    let at_range_end = at_end && problem.omega.iter().any(|&w| (w - omega).abs() < 1e-12);
    Maximum {
        omega,
        amplitude,
        at_range_end,
    }
}

/// The harmonic-truncation estimate ([`nppf_engine::hb::truncation`]) above which a
/// response is warned about: the first neglected harmonics would carry 0.1 % of it.
pub const TRUNCATION_WARNING: f64 = 1e-3;

/// The largest truncation estimate over a branch's points, with the Ω where it is:
/// `points` gives each point's Ω and coefficients (of `n` DOFs, `h` harmonics).
pub fn truncation<'a>(
    points: impl Iterator<Item = (f64, &'a [f64])>,
    n: usize,
    h: usize,
) -> Option<(f64, f64)> {
    points
        .filter_map(|(omega, x)| nppf_engine::hb::truncation(x, n, h).map(|t| (t, omega)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// The warning for a branch whose truncation estimate is above [`TRUNCATION_WARNING`].
pub(super) fn truncation_warning(branch: usize, h: usize, t: Option<(f64, f64)>) -> Option<String> {
    let (t, omega) = t.filter(|t| t.0 > TRUNCATION_WARNING)?;
    Some(format!(
        "warning: harmonic truncation: on branch {branch} the harmonics above the {h} computed \
         would carry about {} of the response (at Omega = {}), so its amplitudes may be off \
         by about as much; a larger --harmonics resolves it",
        num(t),
        num(omega)
    ))
}

/// The warning for a response still rising at an end of the range: where, and an
/// `--omega` twice as wide on that side.
pub(super) fn beyond_range_warning(problem: &Problem, m: &Maximum) -> Option<String> {
    if !m.at_range_end {
        return None;
    }
    let [a, b] = problem.omega;
    let (lo, hi) = (a.min(b), a.max(b));
    // Twice as wide on the side of the maximum (and still above 0 from a positive start).
    let (lo, hi) = if (m.omega - hi).abs() <= (m.omega - lo).abs() {
        (lo, hi + (hi - lo))
    } else if lo > 0.0 {
        ((lo - (hi - lo)).max(0.5 * lo), hi)
    } else {
        (lo - (hi - lo), hi)
    };
    let wider = if a <= b { [lo, hi] } else { [hi, lo] };
    Some(format!(
        "warning: the largest response ({}) is at the range's end, Omega = {}, still rising: a \
         resonance lies beyond the range; widen --omega (e.g. --omega {}:{})",
        num(m.amplitude),
        num(m.omega),
        num(wider[0]),
        num(wider[1])
    ))
}

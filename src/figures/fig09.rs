//! Figure 9: the white-noise test of section 3.1 on the virtual test bed for several
//! feedback gains g1 (μ and α optimal for each, eq. 11 and 14) and without control, beside
//! the closed form: the peaks fall as the gain grows, the low-frequency response rises.

use anyhow::Result;
use nppf_ppf::tuning::lppf::peak_bound;
use nppf_testbed::{BedConfig, ControllerKind, Tuning};

use super::fig08::{in_parallel, receptance_panel, white_noise};
use super::{Output, Section};

/// The gains, as Figure 3's g = 0.01, 0.05 (Table 1's 39000) and 0.5, with
/// g = g1 / (k_t ω1²) and k_t ω1² = 785 000 N/m for Table 1.
const GAINS: [f64; 3] = [7_800.0, 39_000.0, 390_000.0];
/// The low frequency where the amplification is read (Hz).
const LOW: f64 = 3.0;

pub fn run(out: &Output) -> Result<Section> {
    let mut s = Section::new(
        "Figure 9: white-noise receptance for different feedback gains (test bed, LPPF)",
        "\"Figure 9 investigates the effect of the feedback gain g1 on the frequency response \
         of the driving point receptance, where the parameters α and μ were set to their \
         optimal values\"; \"the effectiveness of the LPPF controller at the optimal tuning is \
         also verified to be dependent upon the feedback gain. However ... the price to pay \
         for this superior performance is the amplification of the response at low \
         frequency\" (to be compared with Figure 3).",
    );
    let c = BedConfig::table1(&Tuning::default())?;
    let stiffness = c.k_t * c.omega_1().powi(2);
    let mut jobs = vec![(
        Tuning::optimal(ControllerKind::None),
        "no control".to_string(),
    )];
    for g1 in GAINS {
        let tuning = Tuning {
            g1: Some(g1),
            ..Tuning::optimal(ControllerKind::Lppf)
        };
        jobs.push((tuning, format!("g1 = {g1} (g = {:.3})", g1 / stiffness)));
    }
    let estimates = in_parallel(&jobs, |(tuning, label)| white_noise(tuning, label))?;
    s.found.push(
        "bed and test as Figure 8; for each g1 the tuning is redone (μ = 1, α_opt(g) from \
         eq. 14)"
            .into(),
    );
    let uncontrolled = estimates[0].at(LOW).0;
    for (k, e) in estimates.iter().enumerate() {
        let (low, closed_low) = e.at(LOW);
        let bound = match k {
            0 => String::new(),
            _ => {
                let g = GAINS[k - 1] / stiffness;
                format!(
                    "; eq. (15) bound √(2/g)/k_t = {:.4} m/N",
                    peak_bound(g) / c.k_t
                )
            }
        };
        s.found.push(format!(
            "{}{bound}; at {LOW} Hz {low:.5} m/N (closed form {closed_low:.5}), {:.2} times the \
             uncontrolled",
            e.describe(),
            low / uncontrolled
        ));
    }
    receptance_panel(out, &mut s, "fig09", &estimates)?;
    Ok(s)
}

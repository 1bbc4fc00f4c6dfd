//! Figure 12 on the virtual test bed: the 4-15 Hz sweep at 16.5 mN with the optimal LPPF
//! and NPPF of Table 1, and the peaks of the envelope of `x / F_d`.
//!
//! `cargo run --release -p nppf-testbed --example figure_12`

use nppf_testbed::sweep::SweepOptions;
use nppf_testbed::{ControllerKind, TestBed, TestbedError};

fn main() -> Result<(), TestbedError> {
    let options = SweepOptions {
        force: 16.5e-3,
        ..SweepOptions::default()
    };
    for kind in [ControllerKind::Lppf, ControllerKind::Nppf] {
        let bed = TestBed::table1(kind)?;
        let result = bed.sweep(&options, |_| {})?;
        let s = &result.summary;
        println!(
            "{kind:?}: envelope max {:.4} m/N at {:.2} Hz, jump {}",
            s.envelope_max, s.envelope_max_frequency_hz, s.jump
        );
        for p in &s.peaks {
            println!("  peak {:.4} m/N at {:.2} Hz", p.magnitude, p.frequency_hz);
        }
    }
    Ok(())
}

//! The paper's test bed as a beam (section 3): an aluminium cantilever 45 × 3 × 0.3 cm
//! (E = 70 GPa, ρ = 2700 kg/m³, 40 elements, 1 % modal damping) whose tip mass and
//! actuator position are fitted so that its first mode, referred to the actuator point,
//! is Table 1's oscillator: `ω1 = √(k_t / m1)` with `m1 = 0.093 kg`, `k_t = 270.27 N/m`
//! (8.58 Hz).
//!
//! The two fits are independent: the tip mass alone sets the first natural frequency
//! (bisection on it), and the actuator position alone sets how the mass-normalised shape
//! is scaled there, `k_1 = ω1² / (bᵀ φ_1)²` (bisection on it, `bᵀ φ_1` growing towards the
//! tip). Both are solved to a relative `1e-12`, so m1 and k_t are reproduced to that
//! precision; the bare beam's mode 1 (12.2 Hz, 0.027 kg at the tip) cannot give Table 1's
//! mass at the tip (the voice coil's moving mass and the identification's fit are lumped
//! into these two numbers). The sensor is collocated ("close to the voice coil actuator").

use crate::beam::Beam;
use crate::error::StructureError;
use crate::modes::modes;
use crate::structure::{Gain, Structure};

/// The name of the built-in beam for `--structure`.
pub const BUILTIN: &str = "builtin:testbed-beam";

/// Table 1's modal mass (kg) and stiffness (N/m) of mode 1.
pub const TABLE1_M1: f64 = 0.093;
pub const TABLE1_KT: f64 = 270.27;

/// The test bed's beam without tip mass: 45 × 3 × 0.3 cm aluminium, 40 elements.
pub fn bare_beam(tip_mass: f64) -> Result<Beam, StructureError> {
    Beam::new(0.45, 0.03, 0.003, 70e9, 2700.0, 40, tip_mass)
}

/// The fitted tip mass (kg) and actuator position (m from the clamp) (module docs).
pub fn fit_testbed() -> Result<(f64, f64), StructureError> {
    let target = (TABLE1_KT / TABLE1_M1).sqrt();
    let omega1 = |mt: f64| -> Result<f64, StructureError> {
        let (m, k) = bare_beam(mt)?.mass_stiffness();
        Ok(modes(&m, &k)?.omega[0])
    };
    // ω1 decreases with the tip mass.
    let (mut lo, mut hi) = (0.0, 1.0);
    if omega1(lo)? < target || omega1(hi)? > target {
        return Err(StructureError::invalid(
            "testbed: the tip mass fit has no root in [0, 1] kg",
        ));
    }
    while (hi - lo) > 1e-12 * hi {
        let mid = 0.5 * (lo + hi);
        if omega1(mid)? > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mt = 0.5 * (lo + hi);
    let beam = bare_beam(mt)?;
    let (m, k) = beam.mass_stiffness();
    let md = modes(&m, &k)?;
    let k1 = |x: f64| -> Result<f64, StructureError> {
        let b = beam.point("actuator.position", x)?;
        Ok(md.at_point(0, &b).modal_stiffness.unwrap_or(f64::INFINITY))
    };
    // k1 decreases towards the tip.
    let (mut lo, mut hi) = (0.05 * beam.length, beam.length);
    if k1(lo)? < TABLE1_KT || k1(hi)? > TABLE1_KT {
        return Err(StructureError::invalid(
            "testbed: the actuator position fit has no root along the beam",
        ));
    }
    while (hi - lo) > 1e-12 * hi {
        let mid = 0.5 * (lo + hi);
        if k1(mid)? > TABLE1_KT {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((mt, 0.5 * (lo + hi)))
}

/// The test bed beam (module docs) with Table 1's `k3 = 2e8 N/m³` at the actuator,
/// `g1 = 39000` and the seven excitation levels of Table 1.
pub fn testbed_beam() -> Result<Structure, StructureError> {
    let (mt, xa) = fit_testbed()?;
    Structure::from_beam(
        bare_beam(mt)?,
        0.01,
        xa,
        xa,
        2e8,
        Some(Gain::G1(39000.0)),
        vec![4e-3, 8e-3, 12e-3, 16.5e-3, 20e-3, 23e-3, 27e-3],
    )
}

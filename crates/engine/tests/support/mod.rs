//! Test problems shared by the engine's integration tests and benchmarks (the benches
//! include this file by path).

#![allow(dead_code)]

use nalgebra::DMatrix;
use nppf_engine::system::{MechanicalSystem, NonlinearElement};

/// The Duffing oscillator `q'' + 2ζ q' + q + γ q³ = F cos Ωt`.
pub fn duffing(zeta: f64, gamma: f64, force: f64) -> MechanicalSystem {
    MechanicalSystem::new(
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 2.0 * zeta),
        DMatrix::from_element(1, 1, 1.0),
        vec![force],
        vec![NonlinearElement::cubic(0, None, gamma)],
    )
    .unwrap()
}

/// The paper's NPPF-controlled Duffing oscillator, eq. (5)-(6) written out here
/// independently of the PPF crate (which the engine must not depend on): g = 0.05, μ = 1,
/// α from eq. (14), β from eq. (37), ζ = 1 %.
pub fn nppf(delta: f64) -> MechanicalSystem {
    let g: f64 = 0.05;
    let alpha = (3.0 * g / (4.0 * (2.0 - g))).sqrt();
    let beta = 2.0 * g - 9.0 / 16.0 * g * g;
    MechanicalSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_row_slice(2, 2, &[0.02, 0.0, 0.0, 2.0 * alpha]),
        DMatrix::from_row_slice(2, 2, &[1.0, -g, -1.0, 1.0]),
        vec![1.0, 0.0],
        vec![
            NonlinearElement::cubic(0, None, delta),
            NonlinearElement::cubic(1, None, delta * beta),
        ],
    )
    .unwrap()
}

//! Test problems shared by the engine's integration tests and benchmarks (the benches
//! include this file by path).

#![allow(dead_code)]

use nalgebra::DMatrix;
use nppf_engine::hb::{sin_slot, time_value};
use nppf_engine::sparse::{SparseMatrix, SparseSystem};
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

/// Issue 13's rod (examples/rod_chain.rs): `n` unit masses, fixed-free, ω₁ = 1, Rayleigh
/// damping 0.02 M + 0.01 K, a cubic spring and the forcing at the free end (DOF 0).
pub fn rod(n: usize, force: f64, cubic: f64) -> SparseSystem {
    let s = (std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin();
    let k = 1.0 / (4.0 * s * s);
    let mut e = Vec::new();
    for i in 0..n {
        e.push((i, i, if i == 0 { k } else { 2.0 * k }));
        if i + 1 < n {
            e.push((i, i + 1, -k));
            e.push((i + 1, i, -k));
        }
    }
    let stiffness = SparseMatrix::from_triplets(n, &e).unwrap();
    let mass = SparseMatrix::identity(n);
    let damping = SparseMatrix::combination(0.02, &mass, 0.01, &stiffness).unwrap();
    let mut f = vec![0.0; n];
    f[0] = force;
    SparseSystem::new(
        mass,
        damping,
        stiffness,
        f,
        vec![NonlinearElement::cubic(0, None, cubic)],
    )
    .unwrap()
}

/// `q(0)`, `q'(0)` of the harmonic coefficients `x` (`n` DOFs, `h` harmonics) at `Ω`.
pub fn initial_state(x: &[f64], n: usize, h: usize, omega: f64) -> (Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|i| time_value(x, n, h, i, 0.0)).collect();
    let qd = (0..n)
        .map(|i| {
            (1..=h)
                .map(|k| k as f64 * omega * x[sin_slot(k) * n + i])
                .sum()
        })
        .collect();
    (q, qd)
}

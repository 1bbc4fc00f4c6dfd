//! Condensed harmonic balance: one residual + Jacobian of issue 13's rod (N unit masses,
//! a cubic spring at the free end, H = 5) at a new Ω (sparse LU of every harmonic's
//! dynamic stiffness included) and at the cached Ω (the AFT and the small dense part);
//! the reduced Hill stability of one point (Craig-Bampton model of the default cut-off,
//! `1.5 (H + 1) Ω_max` with Ω_max = 1.5) and the model's construction (Lanczos included).

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_engine::condensed::CondensedBalance;
use nppf_engine::continuation::Balance;
use nppf_engine::hb::HbOptions;
use nppf_engine::stability::reduced::{CraigBampton, ReducedStability};
use nppf_engine::stability::StabilityMethod;
use std::hint::black_box;

#[path = "../tests/support/mod.rs"]
mod support;
use support::rod;

fn bench(c: &mut Criterion) {
    for n in [20, 1000, 10000] {
        let sys = rod(n, 0.1, 1.0);
        let mut cb = CondensedBalance::new(&sys, HbOptions::default()).unwrap();
        let x = cb.linear_solution(1.0).unwrap();
        let len = cb.len();
        let (mut r, mut jx, mut jo) = (vec![0.0; len], vec![0.0; len * len], vec![0.0; len]);
        let mut omega = 1.0;
        c.bench_function(
            &format!("condensed_residual_jacobian_new_omega_n{n}"),
            |b| {
                b.iter(|| {
                    omega += 1e-9;
                    cb.residual_jacobian(black_box(&x), omega, &mut r, &mut jx, &mut jo)
                })
            },
        );
        c.bench_function(
            &format!("condensed_residual_jacobian_cached_omega_n{n}"),
            |b| b.iter(|| cb.residual_jacobian(black_box(&x), omega, &mut r, &mut jx, &mut jo)),
        );
        let cutoff = 1.5 * 6.0 * 1.5;
        c.bench_function(&format!("craig_bampton_model_n{n}"), |b| {
            b.iter(|| CraigBampton::new(black_box(&sys), cutoff).unwrap())
        });
        let model = CraigBampton::new(&sys, cutoff).unwrap();
        for method in [StabilityMethod::Hill, StabilityMethod::Monodromy] {
            let mut on_model = ReducedStability::new(&model, HbOptions::default(), method).unwrap();
            c.bench_function(&format!("reduced_{}_point_n{n}", method.name()), |b| {
                b.iter(|| on_model.floquet(&mut cb, black_box(&x), omega).unwrap())
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

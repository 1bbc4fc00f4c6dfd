//! Harmonic-balance benchmarks: one full frequency response of the paper's NPPF case
//! (g = 0.05, δ = 0.003, H = 5, Ω in [0.6, 1.5], Hill stability and bifurcations), and its
//! parts.

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::{HarmonicBalance, HbOptions};
use nppf_engine::stability::{hill, monodromy};
use std::hint::black_box;

#[path = "../tests/support/mod.rs"]
mod support;
use support::nppf;

fn options(skip_stability: bool) -> FrfOptions {
    FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 1.5,
            ..Default::default()
        },
        skip_stability,
        ..Default::default()
    }
}

fn bench(c: &mut Criterion) {
    let sys = nppf(0.003);
    c.bench_function("frf_nppf_full", |b| {
        b.iter(|| frequency_response(black_box(&sys), &options(false), |_| {}).unwrap())
    });
    c.bench_function("frf_nppf_continuation_only", |b| {
        b.iter(|| frequency_response(black_box(&sys), &options(true), |_| {}).unwrap())
    });
    let mut hb = HarmonicBalance::new(&sys, HbOptions::default()).unwrap();
    let x = hb.linear_solution(1.1).unwrap();
    let n = hb.len();
    let (mut r, mut jx, mut jo) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
    c.bench_function("hb_residual_jacobian", |b| {
        b.iter(|| hb.residual_jacobian(black_box(&x), 1.1, &mut r, &mut jx, &mut jo))
    });
    c.bench_function("hill_exponents", |b| {
        b.iter(|| hill(&mut hb, black_box(&x), 1.1).unwrap())
    });
    c.bench_function("monodromy_exponents", |b| {
        b.iter(|| monodromy(&hb, black_box(&x), 1.1).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);

//! Time-integration benchmarks: one steady-state run of the paper's Figure 5(c) case
//! (NPPF, g = 0.05, δ = 0.008, Ω = 1.16, quasi-periodic: 200 transient periods, which it
//! never settles in, plus 64 recorded), a stepped sweep of a Duffing oscillator over 50
//! frequencies, and a continuous linear sine sweep of it.

use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_engine::system::MechanicalSystem;
use nppf_engine::time::{
    linear_sweep, omega_steps, steady_state, stepped_sweep, LinearSweepOptions, SteadyStateOptions,
};

#[path = "../tests/support/mod.rs"]
mod support;
use support::nppf;

/// q'' + 0.1 q' + q + 0.5 q³ = 0.3 cos(Ω t).
fn duffing() -> MechanicalSystem {
    support::duffing(0.05, 0.5, 0.3)
}

fn bench(c: &mut Criterion) {
    let sys = nppf(0.008);
    let options = SteadyStateOptions {
        max_transient_periods: 200,
        ..Default::default()
    };
    c.bench_function("steady_state_figure_5c_264_periods", |b| {
        b.iter(|| steady_state(black_box(&sys), 1.16, &[0.0; 4], &options).unwrap())
    });

    let duffing = duffing();
    let omegas = omega_steps(1.0, 1.98, 0.02).unwrap();
    assert_eq!(omegas.len(), 50);
    let options = SteadyStateOptions {
        record_periods: 16,
        samples_per_period: 32,
        keep_time_series: false,
        ..Default::default()
    };
    c.bench_function("stepped_sweep_duffing_50_frequencies", |b| {
        b.iter(|| {
            stepped_sweep(black_box(&duffing), &omegas, &[0.0, 0.0], &options, |_| {}).unwrap()
        })
    });

    // Ω from 1 to 1.8 at 1e-4 cycles per unit time²: 1273 time units, 6367 samples.
    let options = LinearSweepOptions {
        f_start: 1.0 / TAU,
        f_end: 1.8 / TAU,
        rate: 1e-4,
        sample_rate: 5.0,
        ..Default::default()
    };
    c.bench_function("linear_sweep_duffing_1273_time_units", |b| {
        b.iter(|| linear_sweep(black_box(&duffing), &[0.0, 0.0], &options, |_| {}).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);

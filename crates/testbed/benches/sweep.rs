//! A full sweep of section 3.2 (4 to 15 Hz at 0.02 Hz/s: 550 s, 5.5 million samples at
//! 10 kHz) on the Table 1 bed: the loop alone, and the whole test with the envelope.
//!
//! `CARGO_TARGET_DIR=target/h4 cargo bench -p nppf-testbed --bench sweep`

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_testbed::sweep::SweepOptions;
use nppf_testbed::{ControllerKind, TestBed};
use std::hint::black_box;

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("sweep_550s_10kHz");
    group.sample_size(10);
    let options = SweepOptions::default();
    for kind in [ControllerKind::Lppf, ControllerKind::Nppf] {
        let bed = TestBed::table1(kind).unwrap();
        let fs = bed.config().sample_rate;
        let samples = (550.0 * fs) as usize + 1;
        let (f0, rate, force) = (options.from_hz, options.rate_hz_per_s, options.force);
        group.bench_function(format!("{kind:?}/loop"), |b| {
            b.iter(|| {
                let chirp = |n: usize| {
                    let t = n as f64 / fs;
                    force * (std::f64::consts::TAU * t * (f0 + 0.5 * rate * t)).sin()
                };
                black_box(bed.simulate(samples, chirp, |_| {}).unwrap())
            })
        });
        group.bench_function(format!("{kind:?}/sweep_with_envelope"), |b| {
            b.iter(|| black_box(bed.sweep(&options, |_| {}).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);

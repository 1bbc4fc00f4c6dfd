//! Bifurcation-loci benchmarks (g = 0.05, 1 % damping, H = 5, Ω in [0.6, 2.4]): the whole
//! `loci` of the LPPF and of the NPPF (eq. 37) over δ in [0.0005, 0.01], seeded on 20
//! values of δ (`nppf loci --controller lppf|nppf` without the equal-peak bandwidth).

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_ppf::loci::{loci, Parameter};
use nppf_ppf::model::Normalised;
use nppf_ppf::system::Control;
use nppf_ppf::tuning::lppf::{alpha_opt, MU_OPT};
use nppf_ppf::tuning::nppf::beta_opt_series;
use std::hint::black_box;

const G: f64 = 0.05;

fn bench(c: &mut Criterion) {
    let options = FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 2.4,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    };
    let grid: Vec<f64> = (1..=20).map(|i| 0.0005 * i as f64).collect();
    let p = |beta: f64| Normalised {
        omega_1: 1.0,
        mu: MU_OPT,
        g: G,
        delta: 0.0,
        beta,
        alpha: alpha_opt(G),
        zeta: 0.01,
    };
    let mut group = c.benchmark_group("loci");
    group.sample_size(10);
    for (name, params, control) in [
        ("loci_lppf", p(0.0), Control::Lppf),
        ("loci_nppf", p(beta_opt_series(G)), Control::Nppf),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                loci(
                    black_box(&params),
                    control,
                    &options,
                    Parameter::Delta,
                    &grid,
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

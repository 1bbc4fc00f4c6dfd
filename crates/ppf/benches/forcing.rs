//! Forcing-dependent tuning benchmarks (g = 0.05, δ = 0.004, H = 5, Ω in [0.6, 2.4]): one
//! NPPF response with its isola search (eq. 37), and the whole search for the β that
//! minimises it (`nppf optimize --delta 0.004`).

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_ppf::model::Normalised;
use nppf_ppf::tuning::forcing::{optimal_beta_search, worst_response, Objective};
use nppf_ppf::tuning::lppf::{alpha_opt, MU_OPT};
use nppf_ppf::tuning::nppf::{beta_opt_exact, beta_opt_series};
use std::hint::black_box;

const G: f64 = 0.05;

fn params(beta: f64) -> Normalised {
    Normalised {
        omega_1: 1.0,
        mu: MU_OPT,
        g: G,
        delta: 0.004,
        beta,
        alpha: alpha_opt(G),
        zeta: 0.01,
    }
}

fn options() -> FrfOptions {
    FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: 0.6,
            omega_end: 2.4,
            ..Default::default()
        },
        skip_stability: true,
        ..Default::default()
    }
}

fn response(c: &mut Criterion) {
    let p = params(beta_opt_series(G));
    c.bench_function("worst_response_nppf_delta_0.004", |b| {
        b.iter(|| worst_response(black_box(&p), &options()).unwrap())
    });
}

fn search(c: &mut Criterion) {
    let rules = [beta_opt_series(G), beta_opt_exact(G).unwrap()];
    c.bench_function("optimal_beta_delta_0.004", |b| {
        b.iter(|| {
            optimal_beta_search(
                black_box(&params(0.0)),
                &options(),
                4.0 * rules[1],
                &rules,
                Objective::Worst,
                |_| {},
            )
            .unwrap()
        })
    });
}

criterion_group! {
    name = one_response;
    config = Criterion::default().sample_size(20);
    targets = response
}
criterion_group! {
    name = whole_search;
    config = Criterion::default().sample_size(10);
    targets = search
}
criterion_main!(one_response, whole_search);

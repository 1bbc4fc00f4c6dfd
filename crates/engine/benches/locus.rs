//! Two-parameter locus benchmarks on the paper's NPPF case (g = 0.05, eq. 37, H = 5,
//! Ω in [0.6, 2.4]): the fold locus and the Neimark-Sacker locus through a located point
//! at δ = 0.008, continued over δ in [0.0005, 0.01] (nonlinear scale 1/16 to 1.25).

use criterion::{criterion_group, criterion_main, Criterion};
use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::continuation::ContinuationOptions;
use nppf_engine::frf::{frequency_response, FrfOptions};
use nppf_engine::hb::HbOptions;
use nppf_engine::locus::{
    critical_frequency, fold_locus, neimark_sacker_locus, Family, LocusOptions,
};
use std::hint::black_box;

#[path = "../tests/support/mod.rs"]
mod support;
use support::nppf;

fn bench(c: &mut Criterion) {
    let sys = nppf(0.008);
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
    let r = frequency_response(&sys, &options, |_| {}).unwrap();
    let first = |kind| {
        r.bifurcations
            .iter()
            .find(|b| b.kind == kind && b.located)
            .expect("a located point")
    };
    let (fold, ns) = (
        first(BifurcationKind::Fold),
        first(BifurcationKind::NeimarkSacker),
    );
    let locus = LocusOptions {
        omega: (0.6, 2.4),
        parameter: (0.0625, 1.25),
        ..Default::default()
    };
    let mut family = Family::nonlinear_scale(&sys, HbOptions::default()).unwrap();
    let kappa = critical_frequency(ns).unwrap();
    let mut group = c.benchmark_group("locus");
    group.sample_size(20);
    group.bench_function("fold_locus_nppf", |b| {
        b.iter(|| fold_locus(&mut family, black_box(&fold.x), fold.omega, 1.0, locus).unwrap())
    });
    group.bench_function("neimark_sacker_locus_nppf", |b| {
        b.iter(|| {
            neimark_sacker_locus(&mut family, black_box(&ns.x), ns.omega, 1.0, kappa, locus)
                .unwrap()
        })
    });
    let l = fold_locus(&mut family, &fold.x, fold.omega, 1.0, locus).unwrap();
    let m = neimark_sacker_locus(&mut family, &ns.x, ns.omega, 1.0, kappa, locus).unwrap();
    eprintln!(
        "fold locus: {} points, ends {:?}; Neimark-Sacker locus: {} points, ends {:?}",
        l.points.len(),
        l.ends,
        m.points.len(),
        m.ends
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

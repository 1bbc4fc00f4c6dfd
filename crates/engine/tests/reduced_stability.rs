//! Stability on the Craig-Bampton model (stability::reduced: its monodromy matrix, the
//! default, and Hill's method corrected at λ = 0) along condensed branches, checked against
//! independent references: the condensed balance's own Jacobian (the corrected reduction is
//! exact at λ = 0), Hill's method on the full dense system (N ≤ 20), the monodromy along
//! the full system's orbit (a PPF on a chain, with Neimark-Sacker bifurcations), and the
//! monodromy matrix of the full system integrated over one period (N = 100).

mod support;

use support::{initial_state, rod};

use nppf_engine::bifurcation::BifurcationKind;
use nppf_engine::condensed::{self, CondensedBalance, StabilityModel};
use nppf_engine::continuation::{Balance, ContinuationOptions};
use nppf_engine::frf::FrfOptions;
use nppf_engine::hb::HbOptions;
use nppf_engine::nalgebra::DMatrix;
use nppf_engine::sparse::{SparseMatrix, SparseSystem};
use nppf_engine::stability::reduced::{CraigBampton, ReducedStability};
use nppf_engine::stability::StabilityMethod as Floquet;
use nppf_engine::time::{monodromy, Dop853Options};

fn options(lo: f64, hi: f64) -> FrfOptions {
    FrfOptions {
        hb: HbOptions::default(),
        continuation: ContinuationOptions {
            omega_start: lo,
            omega_end: hi,
            ..Default::default()
        },
        skip_stability: false,
        ..Default::default()
    }
}

#[test]
fn the_corrected_reduced_jacobian_condenses_to_the_condensed_one() {
    // Condensing the modal coordinates out of the corrected reduced Jacobian gives the
    // condensed balance's analytic Jacobian (exactness at λ = 0), at a nonlinear state.
    let sys = rod(30, 0.1, 1.0);
    let hb = HbOptions::default();
    let model = CraigBampton::new(&sys, 9.0).unwrap();
    assert!(model.modes() > 0 && model.modes() < 29);
    let mut balance = CondensedBalance::new(&sys, hb).unwrap();
    let mut hill = ReducedStability::new(&model, hb, Floquet::Hill).unwrap();
    let slots = 2 * hb.harmonics + 1;
    let x: Vec<f64> = (0..slots).map(|c| 0.7 / (1.0 + c as f64)).collect();
    let omega = 1.13;
    let jr = hill.jacobian(&mut balance, &x, omega).unwrap().to_vec();
    let nr = model.system().dofs();
    let len = nr * slots;
    let bnd: Vec<usize> = (0..slots).map(|c| c * nr).collect();
    let inner: Vec<usize> = (0..len).filter(|i| i % nr != 0).collect();
    let pick = |rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |i, j| jr[rows[i] * len + cols[j]])
    };
    let schur = pick(&bnd, &bnd)
        - pick(&bnd, &inner)
            * pick(&inner, &inner)
                .lu()
                .solve(&pick(&inner, &bnd))
                .unwrap();
    let (mut r, mut jx, mut jo) = (vec![0.0; slots], vec![0.0; slots * slots], vec![0.0; slots]);
    balance.residual_jacobian(&x, omega, &mut r, &mut jx, &mut jo);
    let scale = jx.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..slots {
        for j in 0..slots {
            let d = (schur[(i, j)] - jx[i * slots + j]).abs();
            assert!(
                d < 1e-9 * scale,
                "({i}, {j}): {} vs {}",
                schur[(i, j)],
                jx[i * slots + j]
            );
        }
    }
}

/// Compares the reduced stability of the rod's condensed response, by both methods on the
/// model, with Hill's method on the full system: the same flag at every point, the same
/// bifurcations (kind, Ω within 1e-4), and every located bifurcation's critical
/// multipliers on the unit circle.
fn compare_with_full_hill(n: usize, force: f64) -> usize {
    compare_on(&rod(n, force, 1.0), Floquet::Hill).len()
}

/// [`compare_with_full_hill`] on any system, against `reference` on the full system;
/// returns the kinds of the bifurcations found (the same by both methods and the full
/// system).
fn compare_on(sys: &SparseSystem, reference: Floquet) -> Vec<BifurcationKind> {
    let n = sys.dofs();
    let mut opts = options(0.6, 1.5);
    let response = condensed::frequency_response(sys, &opts, |_| {}).unwrap();
    opts.stability = reference;
    let full = condensed::full_stability(sys, &opts, &response.branch).unwrap();
    assert!(matches!(full.method, StabilityModel::Full { floquet } if floquet == reference));
    opts.stability = Floquet::Monodromy;
    let by_monodromy = condensed::frequency_response(sys, &opts, |_| {}).unwrap();
    assert_eq!(by_monodromy.points().len(), response.points().len());
    for (r, method) in [
        (&response, Floquet::Hill),
        (&by_monodromy, Floquet::Monodromy),
    ] {
        let reduced = r.stability.as_ref().unwrap();
        assert!(
            matches!(reduced.method, StabilityModel::Reduced { floquet, .. } if floquet == method)
        );
        compare(n, r, reduced, &full, method);
    }
    full.bifurcations.iter().map(|b| b.kind).collect()
}

/// [`compare_with_full_hill`] for one method.
/// Hill's method on the corrected model must be within its error estimate; the model's
/// monodromy, exact statically only, within twice its estimate (the check model's error
/// falls with the cut-off only about as `1/ω_c²`, so the difference understates it) and
/// Hill's method against monodromy (about 1e-7 here).
fn compare(
    n: usize,
    response: &condensed::CondensedResponse,
    reduced: &condensed::Stability,
    full: &condensed::Stability,
    method: Floquet,
) {
    let points = response.points();
    assert_eq!(reduced.floquet.len(), points.len());
    let mut worst = 0.0f64;
    for (i, (a, b)) in reduced.floquet.iter().zip(&full.floquet).enumerate() {
        // Near a stability change both are close to neutral; compare the sign there only
        // where the full method's largest real part is clearly away from zero.
        if b.max_real().abs() > 1e-6 * points[i].omega {
            assert_eq!(
                a.stable,
                b.stable,
                "N = {n}, point {i} at Omega = {}: reduced {} vs full {}",
                points[i].omega,
                a.max_real(),
                b.max_real()
            );
        }
        worst = worst.max((a.max_real() - b.max_real()).abs() / points[i].omega);
    }
    // The error estimate (the check model against the model) bounds the actual error
    // of the largest real part, and both are small.
    let bound = match method {
        Floquet::Hill => reduced.exponent_error.max(1e-9),
        _ => 2.0 * reduced.exponent_error + 1e-6,
    };
    assert!(
        worst <= bound && worst < 2e-3,
        "N = {n}, {}: actual {worst:e}, estimate {:e}",
        method.name(),
        reduced.exponent_error
    );
    let (a, b) = (&reduced.bifurcations, &full.bifurcations);
    assert_eq!(
        a.iter().map(|x| x.kind).collect::<Vec<_>>(),
        b.iter().map(|x| x.kind).collect::<Vec<_>>(),
        "N = {n}: {a:#?}\n{b:#?}"
    );
    for (p, q) in a.iter().zip(b) {
        assert!(p.located && q.located, "N = {n}: {} {}", p.omega, q.omega);
        assert!(
            (p.omega - q.omega).abs() < 1e-4,
            "N = {n}: {} vs {}",
            p.omega,
            q.omega
        );
        // On the unit circle: located by the method itself (a Neimark-Sacker or period
        // doubling), or at a fold (located by the branch's tangent) by Hill's method on the
        // corrected model; the model's monodromy has the fold's +1 to its truncation only.
        for (bif, own) in [(p, method == Floquet::Hill), (q, true)] {
            let tolerance = if own || bif.kind != BifurcationKind::Fold {
                1e-6
            } else {
                5e-3
            };
            assert!(!bif.critical_multipliers.is_empty());
            for mu in &bif.critical_multipliers {
                assert!(
                    (mu.norm() - 1.0).abs() < tolerance,
                    "N = {n}: {:?} at Omega = {}: |mu| = {}",
                    bif.kind,
                    bif.omega,
                    mu.norm()
                );
            }
        }
    }
    // The check model agrees everywhere with the corrected model; with the monodromy the
    // two may differ next to a fold, where their +1 is off by their truncation.
    if method == Floquet::Hill {
        assert_eq!(reduced.flag_disagreements, 0);
    }
}

#[test]
fn reduced_stability_matches_full_hill_n2_n8() {
    assert!(compare_with_full_hill(2, 0.03) >= 2);
    assert!(compare_with_full_hill(8, 0.08) >= 2);
}

#[test]
fn reduced_stability_matches_full_hill_n20() {
    // A resonance that bends over: two folds.
    assert!(compare_with_full_hill(20, 0.4) >= 2);
}

/// The paper's NPPF at δ = 0.02 (a pair of Neimark-Sacker bifurcations in 0.6-1.5; two
/// pairs with the chain) with a light chain of `n` masses (0.01 each, springs 2, damping
/// 0.01 of the stiffness) hung on the structure: a PPF on a structure with more modes. The
/// nonlinear DOFs (the structure, 0, and the filter, 1) are coupled non-symmetrically by
/// the controller; the chain is the interior of the Craig-Bampton model, its
/// fixed-interface modes from 3.4 to 28 rad/s (two below the cut-off of 13.5).
fn ppf_on_a_chain(n: usize) -> SparseSystem {
    let core = support::nppf(0.02);
    let (mut m, mut c, mut k) = (vec![(0, 0, 1.0), (1, 1, 1.0)], vec![], vec![]);
    for i in 0..2 {
        for j in 0..2 {
            c.push((i, j, core.damping()[(i, j)]));
            k.push((i, j, core.stiffness()[(i, j)]));
        }
    }
    let (ka, ma) = (2.0, 0.01);
    for d in 2..2 + n {
        let a = if d == 2 { 0 } else { d - 1 };
        for (i, j, v) in [(a, a, ka), (d, d, ka), (a, d, -ka), (d, a, -ka)] {
            k.push((i, j, v));
            c.push((i, j, 0.01 * v));
        }
        m.push((d, d, ma));
    }
    let size = 2 + n;
    let mut f = vec![0.0; size];
    f[0] = 1.0;
    SparseSystem::new(
        SparseMatrix::from_triplets(size, &m).unwrap(),
        SparseMatrix::from_triplets(size, &c).unwrap(),
        SparseMatrix::from_triplets(size, &k).unwrap(),
        f,
        core.nonlinear().to_vec(),
    )
    .unwrap()
}

/// Against the full system's monodromy: Hill's method on the full system is itself off by
/// up to 9e-5 of Ω here (at Ω ≈ 1.09, where the chain's modes above the harmonic window
/// disturb its truncated copies), while the reduced model, with two chain modes, agrees
/// with the time-exact monodromy to a few 1e-6.
#[test]
fn neimark_sacker_bifurcations_of_a_ppf_on_a_chain_match_the_full_monodromy() {
    let kinds = compare_on(&ppf_on_a_chain(6), Floquet::Monodromy);
    assert_eq!(kinds, [BifurcationKind::NeimarkSacker; 4]);
}

#[test]
fn reduced_multipliers_match_time_integration_n100() {
    // At a stable and an unstable point of the N = 100 rod, the largest Floquet multiplier
    // on the reduced model (both methods) matches the monodromy matrix's (the full 100-DOF
    // system integrated over one period from the recovered state), and the flags agree.
    let n = 100;
    let sys = rod(n, 5.0, 1.0);
    let mut opts = options(0.9, 1.4);
    let response = condensed::frequency_response(&sys, &opts, |_| {}).unwrap();
    opts.stability = Floquet::Monodromy;
    let by_monodromy = condensed::frequency_response(&sys, &opts, |_| {}).unwrap();
    let st = response.stability.as_ref().unwrap();
    let st_mono = by_monodromy.stability.as_ref().unwrap();
    assert_eq!(by_monodromy.points().len(), response.points().len());
    let points = response.points();
    let pick = |want: bool| {
        let idx: Vec<usize> = (0..points.len())
            .filter(|&i| st.floquet[i].stable == want && st.floquet[i].max_real().abs() > 1e-4)
            .collect();
        assert!(!idx.is_empty(), "no point with stable = {want}");
        idx[idx.len() / 2]
    };
    let dense = sys.to_dense().unwrap();
    let all: Vec<usize> = (0..n).collect();
    let mut balance = CondensedBalance::new(&sys, opts.hb).unwrap();
    let h = opts.hb.harmonics;
    for i in [pick(true), pick(false)] {
        let p = &points[i];
        let x = balance.recover(&p.x, p.omega, &all).unwrap();
        let (q, qd) = initial_state(&x, n, h, p.omega);
        let m = monodromy(
            &dense,
            p.omega,
            &q,
            &qd,
            &Dop853Options::default().with_tolerances(1e-10, 1e-12),
        )
        .unwrap();
        let largest = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, f64::max);
        let mono = largest(&mut m.multipliers.iter().map(|z| z.norm()));
        // Hill's method on the corrected model to 1e-4; the model's monodromy, with the
        // whole modal truncation, to 0.5 %.
        for (f, tolerance) in [(&st.floquet[i], 1e-4), (&st_mono.floquet[i], 5e-3)] {
            let reduced = largest(&mut f.multipliers.iter().map(|z| z.norm()));
            assert!(
                (mono - reduced).abs() < tolerance * mono,
                "Omega = {}: full monodromy {mono} vs reduced {reduced}",
                p.omega
            );
            assert_eq!(f.stable, mono < 1.0);
        }
    }
}

/// The reduced stability runs its points on every thread of rayon's pool: one thread and
/// two give bit-identical Floquet data, bifurcations and error estimates (the rod with two
/// folds).
#[test]
fn the_reduced_stability_is_the_same_on_one_thread_and_two() {
    let sys = rod(20, 0.4, 1.0);
    let opts = options(0.6, 1.5);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let r = pool.install(|| condensed::frequency_response(&sys, &opts, |_| {}).unwrap());
        r.stability.unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.floquet, two.floquet);
    assert!(one.bifurcations.len() >= 2);
    assert_eq!(one.bifurcations, two.bifurcations);
    assert_eq!(one.exponent_error.to_bits(), two.exponent_error.to_bits());
    assert_eq!(one.flag_disagreements, two.flag_disagreements);
}

"""Numbers against closed forms, independent of the code."""

import numpy as np
import pytest

import nppf


def test_duffing_at_small_forcing_is_the_linear_receptance():
    # 1 DOF, m = 1, c = 0.04, k = 1, F = 1e-4, a cubic spring whose force is 1e-8 of the
    # linear one at that amplitude: |X| = F / sqrt((k - Ω²)² + (cΩ)²).
    F, c = 1e-4, 0.04
    s = nppf.System(mass=[[1.0]], damping=[[c]], stiffness=[[1.0]], force=[F], cubic=[{"dof": 0, "k": 1e-2}])
    r = nppf.frf(s, omega=(0.5, 1.5), harmonics=3)
    w = r.omega
    exact = F / np.sqrt((1 - w**2) ** 2 + (c * w) ** 2)
    assert np.allclose(r.amplitude_h1, exact, rtol=1e-5)
    assert np.allclose(r.amplitude, exact, rtol=1e-5)
    # The peak: at sqrt(1 - c²/2), |X| = F / (c sqrt(1 - c²/4)).
    peak = max(r.peaks, key=lambda p: p["amplitude"])
    assert peak["omega"] == pytest.approx(np.sqrt(1 - c**2 / 2), rel=1e-4)
    assert peak["amplitude"] == pytest.approx(F / (c * np.sqrt(1 - c**2 / 4)), rel=1e-5)
    assert r.stable.all()


def test_two_dof_linear_response_and_phase_from_the_coefficients():
    # X = (K - Ω² M + iΩ C)^-1 F, and q(t) = Re(X e^{iΩt}) = a1 cos + b1 sin: X = a1 - i b1.
    M = np.diag([1.0, 0.5])
    K = np.array([[3.0, -1.0], [-1.0, 1.0]])
    C = 0.02 * K + 0.01 * M
    F = np.array([1e-4, 0.0])
    r = nppf.frf(nppf.System(mass=M, damping=C, stiffness=K, force=F), omega=(0.3, 2.5), harmonics=2)
    for i, w in enumerate(r.omega):
        X = np.linalg.solve(K - w**2 * M + 1j * w * C, F)
        got = np.array([r.harmonic(1, d)[i] for d in range(2)])
        assert np.allclose(got, X, rtol=1e-8, atol=1e-14)
    # The mean and the higher harmonics of a linear system are zero.
    assert np.abs(r.coefficients[:, 0, :]).max() < 1e-14
    assert np.abs(r.coefficients[:, 3:, :]).max() < 1e-14


def test_sparse_input_equals_dense():
    sp = pytest.importorskip("scipy.sparse")
    K = np.array([[2.0, -1.0], [-1.0, 2.0]])
    dense = nppf.System(mass=np.eye(2), damping=0.02 * K, stiffness=K, force=[1e-3, 0], cubic=[{"dof": 0, "k": 0.3}])
    sparse = nppf.System(
        mass=sp.identity(2, format="csr"), damping=sp.csr_matrix(0.02 * K), stiffness=sp.csc_matrix(K),
        force=[1e-3, 0], cubic=[{"dof": 0, "k": 0.3}],
    )
    assert dense == sparse
    a, b = nppf.frf(dense, omega=(0.5, 2.0), harmonics=2), nppf.frf(sparse, omega=(0.5, 2.0), harmonics=2)
    assert a.to_dict() == b.to_dict()


def test_uncontrolled_ppf_at_zero_delta_is_the_oscillator_receptance():
    # y1'' + 2ζ y1' + y1 = cos Ωt (eq. 5 without controller, δ = 0): 1 / sqrt((1-Ω²)² + (2ζΩ)²).
    zeta = 0.01
    r = nppf.frf(controller="none", delta=0.0, zeta=zeta, omega=(0.8, 1.2), harmonics=1)
    w = r.omega
    assert np.allclose(r.amplitude, 1 / np.sqrt((1 - w**2) ** 2 + (2 * zeta * w) ** 2), rtol=1e-9)
    assert r.maximum["amplitude"] == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta**2)), rel=1e-6)


def test_steady_state_simulation_matches_the_balance():
    # Time integration (DOP853) and harmonic balance: two methods, one periodic response.
    # Below resonance (Ω = 0.8) the response is unique, so the one from rest is it.
    r = nppf.frf(harmonics=7, omega=(0.7, 0.9))
    s = nppf.simulate(omega=0.8, periods=32)
    assert np.all(np.diff(r.omega) > 0)
    amp = np.interp(0.8, r.omega, r.amplitude)
    assert s.classification == "periodic"
    assert s.max_amplitude == pytest.approx(amp, rel=2e-3)
    assert np.max(np.abs(s.displacement[0])) == pytest.approx(s.max_amplitude, rel=1e-3)


def test_tune_follows_the_closed_forms():
    # Eq. (15)'s peak bound and eq. (37)'s series as printed.
    g = 0.05
    t = nppf.tune(g=g)["normalised"]
    assert t["peak_bound"] == pytest.approx(np.sqrt(2 / g), rel=1e-12)
    assert t["beta_opt_series"] == pytest.approx(2 * g - 9 / 16 * g**2, rel=1e-12)

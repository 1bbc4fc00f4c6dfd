"""`nppf.modes`, `nppf.design(structure=...)` and `nppf.frf(solver=...)`: equal to the
CLI's JSON for the same inputs, and checked against numbers found another way (numpy's
eigenvalues, sqrt(k/m)/2π, the full harmonic balance for the condensed one)."""

import csv
import pathlib
import pickle

import numpy as np
import pytest

import nppf

ROOT = pathlib.Path(__file__).resolve().parents[2]

CHAIN = ROOT / "examples" / "two_mode_chain.toml"
# The chain's matrices as examples/two_mode_chain.toml gives them.
CHAIN_M = np.array([[0.08, 0.0], [0.0, 0.013]])
CHAIN_K = np.array([[520.0, -270.0], [-270.0, 270.0]])


def test_modes_equal_cli_and_numpy_eigenvalues(cli_json):
    m = nppf.modes(structure=CHAIN)
    assert m.to_dict() == cli_json("modes", "--structure", CHAIN)
    # Independently: the generalised eigenvalues of (K, M).
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(CHAIN_M, CHAIN_K)).real)
    assert np.allclose(m.natural_frequencies_hz, np.sqrt(w2) / (2 * np.pi), rtol=1e-10)
    # Mass-normalised shapes: Φᵀ M Φ = I and Φᵀ K Φ = diag(ω²).
    phi = m.shapes
    assert phi.shape == (2, 2)
    assert np.allclose(phi.T @ CHAIN_M @ phi, np.eye(2), atol=1e-10)
    assert np.allclose(phi.T @ CHAIN_K @ phi, np.diag(w2), rtol=1e-10, atol=1e-8)
    # Referred to the actuator (DOF 0): m_r = 1/φ_r(0)², k_r = ω_r² m_r.
    assert np.allclose(m.modal_mass, 1 / phi[0] ** 2, rtol=1e-10)
    assert np.allclose(m.modal_stiffness, w2 / phi[0] ** 2, rtol=1e-10)
    assert m.shapes_header == ["dof", "mode_1", "mode_2"]
    assert np.array_equal(m.shapes_table[:, 1:], phi)


def test_modes_of_the_builtin_beam_equal_cli(cli_json, tmp_path):
    m = nppf.modes(structure="builtin:testbed-beam")
    assert m.to_dict() == cli_json("modes", "--structure", "builtin:testbed-beam", "--out", tmp_path)
    assert m.beam is not None and len(m.natural_frequencies_hz) == m.dofs
    # The shapes table is shapes.csv.
    with open(tmp_path / "shapes.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == m.shapes_header
    assert np.allclose(np.array(rows[1:], dtype=float), m.shapes_table, rtol=1e-12, atol=0)


def test_one_dof_structure_frequency_is_sqrt_k_over_m(tmp_path):
    path = tmp_path / "one.toml"
    path.write_text(
        "mass = [[2.0]]\nstiffness = [[800.0]]\ndamping_ratio = 0.02\n"
        "[actuator]\ndof = 0\nk3 = 1e6\n[controller]\ng = 0.05\n"
        "[excitation]\nlevels = [0.01]\n"
    )
    m = nppf.modes(structure=path)
    assert m.natural_frequencies_hz[0] == pytest.approx(np.sqrt(800.0 / 2.0) / (2 * np.pi), rel=1e-12)
    assert m.modal_mass[0] == pytest.approx(2.0, rel=1e-12)
    assert m.modal_stiffness[0] == pytest.approx(800.0, rel=1e-12)
    assert m.damping_ratios[0] == pytest.approx(0.02, rel=1e-12)


def read_frf_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def test_structure_design_equals_cli(cli_json, tmp_path, assert_close):
    d = nppf.design(structure=CHAIN, mode=1)
    assert isinstance(d, nppf.StructureDesign)
    assert_close(d.to_dict(), cli_json("design", "--structure", CHAIN, "--mode", "1", "--out", tmp_path))
    assert d.mode == 1 and d.designs == []
    # The arrays are frf.csv (whole structure) and single_mode/frf.csv (the CLI's files).
    for design, csv_path in ((d, tmp_path / "frf.csv"), (d.sdof, tmp_path / "single_mode" / "frf.csv")):
        rows = read_frf_csv(csv_path)
        assert len(rows) == len(design.frequency_hz) > 0
        assert list(design.controller) == [r["controller"] for r in rows]
        assert np.array_equal(design.branch, [int(float(r["branch"])) for r in rows])
        assert np.allclose(design.force_n, [float(r["force_n"]) for r in rows], rtol=1e-12)
        assert np.allclose(design.frequency_hz, [float(r["frequency_hz"]) for r in rows], rtol=1e-12)
        assert np.allclose(
            design.receptance_m_per_n, [float(r["receptance_m_per_n"]) for r in rows], rtol=1e-12
        )
    # The levels are the file's.
    assert sorted(set(d.force_n)) == [0.004, 0.0165]


def test_results_pickle(tmp_path):
    m = nppf.modes(structure=CHAIN)
    back = pickle.loads(pickle.dumps(m))
    assert back.to_dict() == m.to_dict()
    assert np.array_equal(back.shapes, m.shapes)
    d = nppf.design(structure=CHAIN, mode=1)
    back = pickle.loads(pickle.dumps(d))
    assert back.to_dict() == d.to_dict()
    assert np.array_equal(back.receptance_m_per_n, d.receptance_m_per_n)
    assert back.sdof.to_dict() == d.sdof.to_dict()


def test_bad_structure_key_is_a_value_error(cli_error, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(CHAIN.read_text().replace("damping_ratio", "damping_ration"))
    with pytest.raises(ValueError, match="damping_ration") as e:
        nppf.modes(structure=path)
    assert str(e.value) == cli_error("modes", "--structure", path)
    with pytest.raises(ValueError, match="damping_ration"):
        nppf.design(structure=path, mode=1)
    with pytest.raises(ValueError, match="mode"):
        nppf.design(structure=CHAIN, mode="first")
    with pytest.raises(ValueError, match="mode"):
        nppf.design(mode=1)


def chain_system(n, sparse):
    """A chain of n unit masses (ground - k - m - k - ... - m), a cubic spring at DOF 0."""
    import scipy.sparse as sp

    k = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tolil()
    k[n - 1, n - 1] = 1.0
    mass = sp.identity(n)
    damping = 0.02 * k
    force = np.zeros(n)
    force[0] = 0.02
    conv = (lambda a: a.tocsr()) if sparse else (lambda a: a.toarray())
    return nppf.System(
        mass=conv(mass), damping=conv(damping), stiffness=conv(k.tocsr()), force=force,
        cubic=[{"dof": 0, "k": 0.5}],
    )


def test_condensed_frf_equals_full_and_the_cli(cli_json, tmp_path):
    pytest.importorskip("scipy")
    n = 4
    sparse = chain_system(n, sparse=True)
    flags = dict(omega=(0.2, 0.5), harmonics=3, output_dof=n - 1)
    condensed = nppf.frf(sparse, solver="condensed", **flags)
    full = nppf.frf(chain_system(n, sparse=False), solver="full", **flags)
    assert condensed.to_dict()["solver"] == "condensed"
    assert condensed.parameters == {"system": "nppf.System"}
    assert condensed.coefficients.shape == (len(condensed.omega), 7, n)
    # The same response by two methods: the curves agree where both have points.
    assert condensed.maximum["omega"] == pytest.approx(full.maximum["omega"], rel=1e-4)
    assert condensed.maximum["amplitude"] == pytest.approx(full.maximum["amplitude"], rel=1e-4)
    on = np.argsort(full.omega)
    interp = np.interp(condensed.omega, full.omega[on], full.amplitude[on])
    # Away from the fold the response is single-valued in Ω; compare there.
    far = np.abs(condensed.omega - condensed.maximum["omega"]) > 0.05
    assert far.sum() > 10
    assert np.allclose(condensed.amplitude[far], interp[far], rtol=2e-3)
    # The coefficients are the points' solution.
    assert np.allclose(np.abs(condensed.harmonic(1, n - 1)), condensed.amplitude_h1, rtol=1e-12)
    # The temporary files are sparse Matrix Market files, and the CLI reads the same.
    path = sparse.write(str(tmp_path))
    assert (tmp_path / "stiffness.mtx").read_text().startswith("%%MatrixMarket matrix coordinate")
    expected = cli_json(
        "frf", "--system", path, "--solver", "condensed", "--omega", "0.2:0.5",
        "--harmonics", "3", "--output-dof", str(n - 1),
    )
    got = nppf.frf(path, solver="condensed", **flags).to_dict()
    assert got == expected
    got = condensed.to_dict()
    got.pop("parameters")
    expected.pop("parameters")
    assert got == expected
    assert pickle.loads(pickle.dumps(condensed)).to_dict() == condensed.to_dict()
    with pytest.raises(ValueError, match="solver"):
        nppf.frf(sparse, solver="fast")


def test_structure_design_of_two_modes_equals_cli(cli_json, tmp_path, assert_close):
    d = nppf.design(structure=CHAIN, mode=[1, 2])
    expected = cli_json("design", "--structure", CHAIN, "--mode", "1,2", "--out", tmp_path)
    assert_close(d.to_dict(), expected)
    assert [x.mode for x in d.designs] == [1, 2]
    for x, summary in zip(d.designs, expected["modes"]):
        assert_close(x.to_dict(), summary)
        rows = read_frf_csv(tmp_path / f"mode_{x.mode}" / "frf.csv")
        assert np.allclose(x.receptance_m_per_n, [float(r["receptance_m_per_n"]) for r in rows], rtol=1e-12)
    with pytest.raises(ValueError, match="several"):
        d.plot()


def test_sparse_system_pickles_and_writes_matrix_market(tmp_path):
    pytest.importorskip("scipy")
    s = chain_system(3, sparse=True)
    back = pickle.loads(pickle.dumps(s))
    assert (back.stiffness != s.stiffness).nnz == 0
    path = back.write(str(tmp_path))
    text = (tmp_path / "stiffness.mtx").read_text().splitlines()
    assert text[1] == "3 3 7"  # the tridiagonal's 7 entries, no dense copy
    # The dense rows of to_toml and the Matrix Market files describe the same system.
    dense = tmp_path / "dense.toml"
    dense.write_text(s.to_toml())
    a = nppf.frf(path, solver="full", omega=(0.3, 1.0), harmonics=2).to_dict()
    b = nppf.frf(str(dense), solver="full", omega=(0.3, 1.0), harmonics=2).to_dict()
    a.pop("parameters")
    b.pop("parameters")
    assert a == b


def test_the_chains_crossing_branch_has_even_harmonics():
    """Issue 22's 20-DOF chain: its symmetric response (odd harmonics only, the odd cubic
    and the cosine force keep q(t) = -q(t + T/2)) loses stability at a branch point, and
    the crossing branch is the response that breaks the symmetry: a mean and a second
    harmonic, which the main branch has not."""
    n = 20
    k = np.diag(np.full(n, 2.0)) - np.diag(np.ones(n - 1), 1) - np.diag(np.ones(n - 1), -1)
    k[n - 1, n - 1] = 1.0
    force = np.zeros(n)
    force[n - 1] = 0.1
    system = nppf.System(
        mass=np.eye(n), damping=0.01 * np.eye(n) + 0.01 * k, stiffness=k, force=force,
        cubic=[{"dof": n - 1, "k": 0.5}],
    )
    r = nppf.frf(system, omega=(0.05, 0.07), harmonics=5, output_dof=n - 1)
    kinds = [b["kind"] for b in r.branches]
    assert kinds == ["main", "crossing"]
    assert [b["kind"] for b in r.bifurcations if b["branch"] == 0] == ["branch_point"] * 2
    assert r.coefficients.shape == (len(r.omega), 11, n)
    main, crossing = r.branch == 0, r.branch == 1
    even = np.abs(r.harmonic(0, n - 1)) + np.abs(r.harmonic(2, n - 1))
    assert np.all(even[main] < 1e-9 * r.amplitude[main])
    # Between its two ends (the branch points) the symmetry is broken, by percents.
    share = even[crossing] / r.amplitude[crossing]
    assert np.all(share[1:-1] > 1e-4)
    assert np.max(share) > 0.05

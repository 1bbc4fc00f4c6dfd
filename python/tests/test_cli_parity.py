"""The package's results equal the CLI's JSON for the same inputs (the same library
functions run; this checks the flags, the conversions and the result objects)."""

import numpy as np
import pytest

import nppf


def test_tune_equals_cli(cli_json):
    assert nppf.tune() == cli_json("tune")
    assert nppf.tune(g=0.05) == cli_json("tune", "--g", "0.05")


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        ({}, []),
        (
            dict(controller="lppf", g=0.04, delta=0.002, omega=(0.7, 1.4), harmonics=3),
            ["--controller", "lppf", "--g", "0.04", "--delta", "0.002", "--omega", "0.7:1.4", "--harmonics", "3"],
        ),
        (dict(controller="nppf", delta=0.003, all=True, harmonics=3), ["--delta", "0.003", "--all", "--harmonics", "3"]),
        (dict(delta=0.02, stability="hill"), ["--delta", "0.02", "--stability", "hill"]),
    ],
)
def test_frf_equals_cli(cli_json, kwargs, flags):
    r = nppf.frf(**kwargs)
    expected = cli_json("frf", *flags)
    assert r.to_dict() == expected
    points = [p for b in expected["branches"] for p in b["points"]]
    assert np.array_equal(r.omega, [p["omega"] for p in points])
    assert np.array_equal(r.amplitude, [p["amplitude"] for p in points])
    assert np.array_equal(r.amplitude_h1, [p["amplitude_h1"] for p in points])
    assert r.peaks == expected["peaks"]
    assert r.bifurcations == expected["bifurcations"]
    assert r.maximum == expected["maximum"]
    assert r.coefficients.shape == (len(points), 2 * expected["harmonics"] + 1, 2)
    # The coefficients are the points' solution: the first harmonic's amplitude from them.
    assert np.allclose(np.abs(r.harmonic(1, 0)), r.amplitude_h1, rtol=1e-12, atol=0)


def test_frf_of_a_system_equals_the_cli_on_its_file(cli_json, tmp_path):
    system = nppf.System(
        mass=np.eye(2),
        damping=np.array([[0.03, -0.01], [-0.01, 0.03]]),
        stiffness=np.array([[2.0, -1.0], [-1.0, 2.0]]),
        force=[0.05, 0.0],
        cubic=[{"dof": 0, "k": 0.5}, {"dof": 1, "to": 0, "k": 0.2}],
    )
    path = tmp_path / "s.toml"
    path.write_text(system.to_toml())
    r = nppf.frf(system, omega=(0.6, 2.0), harmonics=3)
    expected = cli_json("frf", "--system", path, "--omega", "0.6:2", "--harmonics", "3", "--solver", "full")
    got = r.to_dict()
    assert got.pop("parameters") == {"system": "nppf.System"}
    expected.pop("parameters")
    assert got == expected
    # The same file by its path.
    by_path = nppf.frf(str(path), omega=(0.6, 2.0), harmonics=3).to_dict()
    by_path.pop("parameters")
    assert by_path == expected


def test_simulate_equals_cli(cli_json):
    s = nppf.simulate(omega=1.1, periods=32)
    assert s.to_dict() == cli_json("simulate", "--omega", "1.1", "--periods", "32")
    assert s.kind == "steady" and s.displacement.shape == (2, s.time.size)
    stepped = nppf.simulate(omega=(0.9, 1.2), sweep="up", step=0.1, periods=32, max_transient=200)
    expected = cli_json("simulate", "--omega", "0.9:1.2", "--sweep", "up", "--step", "0.1", "--periods", "32", "--max-transient", "200")
    assert stepped.to_dict() == expected
    assert np.array_equal(stepped.max_amplitude, [s["max_amplitude"] for s in expected])


def test_design_equals_cli(cli_json, tmp_path, assert_close):
    d = nppf.design()
    assert_close(d.to_dict(), cli_json("design", "--out", tmp_path))
    import pickle

    back = pickle.loads(pickle.dumps(d))
    assert back.to_dict() == d.to_dict() and np.array_equal(back.receptance_m_per_n, d.receptance_m_per_n)
    # frf.csv holds the same responses as the arrays.
    import csv

    with open(tmp_path / "frf.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == d.frequency_hz.size
    assert [r["controller"] for r in rows] == list(d.controller)
    assert np.allclose([float(r["receptance_m_per_n"]) for r in rows], d.receptance_m_per_n, rtol=1e-12, atol=0)
    assert np.array_equal([int(r["branch"]) for r in rows], d.branch)


def test_optimize_and_loci_equal_cli(cli_json):
    o = nppf.optimize(g=0.05, delta=0.003, harmonics=3)
    assert o.to_dict() == cli_json("optimize", "--g", "0.05", "--delta", "0.003", "--harmonics", "3")
    assert o.beta == o.to_dict()["beta"]
    lo = nppf.loci()
    assert lo.to_dict() == cli_json("loci")


def test_testbed_equals_cli(cli_json):
    s = nppf.testbed.sine(force=0.004, frequency=12.0, duration=4.0, settle=2.0)
    assert s.to_dict() == cli_json("testbed", "sine", "--force", "0.004", "--frequency", "12", "--duration", "4", "--settle", "2")
    assert s.time_s.size == s.displacement_m.size == s.control_force_n.size
    w = nppf.testbed.white_noise(duration=20.0, seed=3)
    assert w.to_dict() == cli_json("testbed", "white-noise", "--duration", "20", "--seed", "3")
    assert w.frequency_hz.size == w.magnitude_m_per_n.size == w.coherence.size
    sw = nppf.testbed.sweep(force=0.004, from_=8.0, to=16.0, rate=0.5)
    assert sw.to_dict() == cli_json("testbed", "sweep", "--force", "0.004", "--from", "8", "--to", "16", "--rate", "0.5")

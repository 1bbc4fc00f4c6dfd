"""The typed library under the package (issue 21): a large scipy.sparse system in memory,
errors that name the key, warnings through `warnings`, and Ctrl-C stopping a call."""

import _thread
import json
import re
import threading
import time
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import nppf


def chain(n, k_cubic):
    """A fixed-free chain of n unit masses and unit springs, 1 % Rayleigh stiffness damping,
    forced at its free end, a cubic spring at its first DOF."""
    main = np.full(n, 2.0)
    main[-1] = 1.0
    k = sp.diags([main, -np.ones(n - 1), -np.ones(n - 1)], [0, 1, -1], format="csr")
    m = sp.identity(n, format="csr")
    force = np.zeros(n)
    force[-1] = 1e-3
    return m, 0.01 * k, k, force


def test_a_3000_dof_sparse_system_goes_to_the_engine_in_memory():
    n = 3000
    m, c, k, f = chain(n, 1e-12)
    system = nppf.System(mass=m, damping=c, stiffness=k, force=f, cubic=[{"dof": 0, "k": 1e-12}])
    # Below the first mode (about pi/(2n+1) = 5.2e-4): the chain moves quasi-statically.
    omega = (2e-4, 3e-4)
    r = nppf.frf(system, solver="auto", omega=omega, harmonics=1, output_dof=n - 1)
    assert r.to_dict()["solver"] == "condensed"
    assert r.parameters == {"system": "nppf.System"}
    # The cubic spring is negligible: each point's first harmonic is the linear receptance
    # (K - Ω²M + iΩC)⁻¹ F at the output DOF, solved here independently by scipy.
    for w, a in list(zip(r.omega, r.amplitude_h1))[:: max(1, len(r.omega) // 5)]:
        x = spla.spsolve((k - w * w * m + 1j * w * c).tocsc(), f.astype(complex))
        assert a == pytest.approx(abs(x[n - 1]), rel=1e-6)


def test_a_large_system_is_solved_sparse_by_default_and_never_densified():
    n = 3000
    m, c, k, f = chain(n, 1e-12)
    # A System's default solver is the CLI's auto: condensed for a nonlinear one.
    system = nppf.System(mass=m, damping=c, stiffness=k, force=f, cubic=[{"dof": 0, "k": 1e-12}])
    r = nppf.frf(system, omega=(2e-4, 3e-4), harmonics=1, output_dof=n - 1)
    assert r.to_dict()["solver"] == "condensed"
    # What needs the matrices dense is refused before any dense copy (a 10^6-DOF one
    # raised MemoryError for 7.28 TiB), naming the key and the budget.
    linear = nppf.System(mass=m, damping=c, stiffness=k, force=f)
    with pytest.raises(nppf.InputError, match="3000 DOFs is more than the 2000") as e:
        nppf.frf(linear, omega=(2e-4, 3e-4), harmonics=1)
    assert e.value.key == "mass"
    with pytest.raises(nppf.InputError, match="more than the 2000"):
        nppf.frf(system, solver="full", omega=(2e-4, 3e-4), harmonics=1)


def test_input_errors_name_the_key():
    with pytest.raises(nppf.InputError) as e:
        nppf.frf(max_step=5.0)
    assert e.value.key == "max_step"
    assert isinstance(e.value, ValueError)
    with pytest.raises(nppf.InputError) as e:
        nppf.frf(harmonics="five")
    assert e.value.key == "harmonics"
    with pytest.raises(nppf.InputError) as e:
        nppf.frf(stability="fast")
    assert e.value.key == "stability"


def test_a_range_without_the_resonance_warns():
    with pytest.warns(nppf.NppfWarning, match="at the range's end, Omega = 0.6"):
        nppf.frf(omega=(0.3, 0.6), harmonics=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        nppf.frf(omega=(0.6, 1.5), harmonics=3)


def interrupt_after(seconds):
    """Sends the main thread a KeyboardInterrupt (as Ctrl-C does) after `seconds`;
    returns a list that receives the time it was sent."""
    sent = []

    def fire():
        time.sleep(seconds)
        sent.append(time.monotonic())
        _thread.interrupt_main()

    threading.Thread(target=fire, daemon=True).start()
    return sent


def test_ctrl_c_stops_a_long_frf_within_a_second():
    start = time.monotonic()
    sent = interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        # Minutes uninterrupted: 40 harmonics, tiny steps, the isola search.
        nppf.frf(harmonics=40, max_step=1e-4, all=True)
    stopped = time.monotonic()
    assert sent, f"the call ended after {stopped - start:.2f} s, before the interrupt"
    assert stopped - sent[0] < 1.0


def test_ctrl_c_stops_an_optimal_design_within_a_second():
    # Uninterrupted, beta="optimal" takes over 20 s on the reference machine.
    sent = interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        nppf.design(beta="optimal")
    stopped = time.monotonic()
    assert sent, "the design ended before the interrupt"
    assert stopped - sent[0] < 1.0


def test_a_design_whose_range_holds_no_resonance_warns():
    # Normalised Ω from 3 to 4: every response is largest at the lower end, still rising.
    with pytest.warns(nppf.NppfWarning, match="lower end of the range"):
        d = nppf.design(omega=(3.0, 4.0))
    assert d.to_dict()["levels"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        nppf.design()


def test_a_system_refuses_what_it_would_silently_round():
    m = [[1.0, 0.0], [0.0, 1.0]]
    for spring, key in (
        ({"dof": 0.7, "k": 0.5}, "cubic[0].dof"),
        ({"dof": 0, "to": True, "k": 0.5}, "cubic[0].to"),
        ({"dof": 0, "k": 0.5, "exponent": 2.5}, "polynomial[0].exponent"),
    ):
        kind = "polynomial" if "exponent" in spring else "cubic"
        with pytest.raises(ValueError, match="^" + re.escape(key) + ": expected a whole number"):
            nppf.System(mass=m, damping=m, stiffness=m, force=[1.0, 0.0], **{kind: [spring]})
    with pytest.raises(ValueError, match="^allow_non_symmetric: expected True or False"):
        nppf.System(mass=m, damping=m, stiffness=m, force=[1.0, 0.0], allow_non_symmetric="no")
    # Whole floats are whole numbers.
    s = nppf.System(mass=m, damping=m, stiffness=m, force=[1.0, 0.0], cubic=[{"dof": 1.0, "k": 0.5}])
    assert s.cubic[0]["dof"] == 1


def test_a_system_names_its_own_keys_never_a_line_of_generated_toml():
    m = [[1.0, 0.0], [0.0, 1.0]]
    for kind, spring, message in (
        ("cubic", {"k": 0.5}, "cubic[0]: missing dof"),
        ("cubic", {"dof": 0}, "cubic[0]: missing k"),
        ("cubic", {"dof": 0, "k": "big"}, "cubic[0].k: expected a number, got 'big'"),
        ("cubic", {"dof": 0, "k": True}, "cubic[0].k: expected a number"),
        ("cubic", [0, 0.5], "cubic[0]: expected a dict"),
        ("polynomial", {"dof": 0, "k": 0.5}, "polynomial[0]: missing exponent"),
    ):
        with pytest.raises(ValueError) as e:
            nppf.System(mass=m, damping=m, stiffness=m, force=[1.0, 0.0], **{kind: [spring]})
        assert str(e.value).startswith(message), str(e.value)
        assert "line" not in str(e.value)
    # What the library checks (a DOF out of range) names the key too, without a line.
    s = nppf.System(mass=m, damping=m, stiffness=m, force=[1.0, 0.0], cubic=[{"dof": 5, "k": 0.5}])
    with pytest.raises(nppf.InputError) as e:
        nppf.frf(s)
    assert e.value.key == "cubic[0].dof" and "line" not in str(e.value), str(e.value)


def test_a_huge_value_is_not_echoed_whole():
    with pytest.raises(nppf.InputError) as e:
        nppf.frf(stability="x" * 5_000_000)
    assert e.value.key == "stability"
    assert len(str(e.value)) < 300 and "characters)" in str(e.value), str(e.value)[:300]


def test_export_gives_the_files_the_cli_writes(cli, tmp_path):
    """`nppf.export` returns, byte for byte, what `nppf export --out` writes."""
    out = tmp_path / "rig"
    code, _, err = cli("export", "--controller", "lppf", "--sample-rate", "5000", "--out", out)
    assert code == 0, err
    e = nppf.export(controller="lppf", sample_rate=5000)
    assert sorted(e["files"]) == sorted(p.name for p in out.iterdir())
    for name, text in e["files"].items():
        assert (out / name).read_text() == text, name
    assert e["controller"] == json.loads((out / "controller.json").read_text())
    assert e["controller"]["kappa"] == 0.0
    with pytest.raises(ValueError, match="none has nothing to export"):
        nppf.export(controller="none")
    with pytest.raises(ValueError, match="kappa-ratio"):
        nppf.export(controller="lppf", kappa_ratio=2.0)

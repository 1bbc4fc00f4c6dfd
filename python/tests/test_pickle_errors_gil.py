"""Pickling, errors with the CLI's messages, and the GIL released while the engine runs."""

import pickle
import threading
import time

import numpy as np
import pytest

import nppf


def test_inputs_and_results_pickle():
    system = nppf.System(mass=[[1.0]], damping=[[0.02]], stiffness=[[1.0]], force=[0.01], cubic=[{"dof": 0, "k": 0.5}])
    assert pickle.loads(pickle.dumps(system)) == system
    results = [
        nppf.frf(system, omega=(0.5, 1.5), harmonics=3),
        nppf.simulate(omega=1.1, periods=32),
        nppf.testbed.sine(force=0.004, frequency=12.0, duration=2.0, settle=1.0),
    ]
    for r in results:
        back = pickle.loads(pickle.dumps(r))
        assert type(back) is type(r)
        assert back.to_dict() == r.to_dict()
        for key, value in vars(r).items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(getattr(back, key), value), key


@pytest.mark.parametrize(
    "call, flags",
    [
        (lambda: nppf.frf(g=2.0), ["frf", "--g", "2.0"]),
        (lambda: nppf.frf(harmonics=100), ["frf", "--harmonics", "100"]),
        (lambda: nppf.frf(omega=(1.0, 1.0)), ["frf", "--omega", "1.0:1.0"]),
        (lambda: nppf.frf(controller="lppf", beta=0.1), ["frf", "--controller", "lppf", "--beta", "0.1"]),
        (lambda: nppf.tune(g=-1.0), ["tune", "--g", "-1.0"]),
        (lambda: nppf.simulate(omega=(0.9, 1.1)), ["simulate", "--omega", "0.9:1.1"]),
        (lambda: nppf.optimize(controller="lppf"), ["optimize", "--controller", "lppf"]),
        (lambda: nppf.testbed.sine(force=-1.0, frequency=12.0), ["testbed", "sine", "--force", "-1.0", "--frequency", "12.0"]),
    ],
)
def test_bad_input_raises_value_error_with_the_cli_message(cli_error, call, flags):
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == cli_error(*flags)


def test_a_bad_system_names_the_key(cli_error, tmp_path):
    bad = nppf.System(mass=[[1.0]], damping=[[0.02]], stiffness=[[1.0]], force=[0.01], cubic=[{"dof": 2, "k": 0.5}])
    path = tmp_path / "bad.toml"
    path.write_text(bad.to_toml())
    with pytest.raises(ValueError, match=r"^cubic\[0\]\.dof: 2 is out of range") as e:
        nppf.frf(bad)
    assert cli_error("frf", "--system", path).endswith(str(e.value))
    with pytest.raises(ValueError, match="mass: expected a 2-D matrix"):
        nppf.System(mass=[1.0], damping=[[0.0]], stiffness=[[1.0]], force=[1.0])
    with pytest.raises(ValueError, match="^stiffness"):
        nppf.frf(nppf.System(mass=[[1.0]], damping=[[0.0]], stiffness=[[float("nan")]], force=[1.0]))
    with pytest.raises(ValueError, match="not available from Python"):
        nppf.loci(plot="x.svg")
    with pytest.raises(ValueError, match="with a System"):
        nppf.frf(bad, g=0.05)


def test_the_gil_is_released_while_the_engine_runs():
    # While a thread is inside the native FRF, this thread keeps running Python code; with
    # the GIL held it would stand still until the call returned.
    done = threading.Event()
    spins = 0

    def work():
        nppf.frf(harmonics=12, all=True)
        done.set()

    t = threading.Thread(target=work)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        spins += 1
    elapsed = time.perf_counter() - start
    t.join()
    assert elapsed > 0.05, "the FRF was too quick to tell"
    assert spins > 10_000, f"only {spins} iterations in {elapsed:.3f} s: the GIL was held"


def test_two_threads_run_two_frfs_at_once():
    # Each thread's native time overlaps the other's: the calls' intervals intersect.
    spans = {}

    def work(name):
        t0 = time.perf_counter()
        nppf.frf(harmonics=9, all=True)
        spans[name] = (t0, time.perf_counter())

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = spans[0], spans[1]
    assert max(a0, b0) < min(a1, b1), "the two calls did not overlap"


def test_plot_draws_when_matplotlib_is_installed():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    r = nppf.frf(harmonics=3, all=True)
    ax = r.plot()
    assert len(ax.lines) >= 2
    s = nppf.simulate(omega=1.1, periods=32)
    assert len(s.plot().lines) == 1


def test_the_installed_package_carries_its_type_stubs():
    import pathlib

    folder = pathlib.Path(nppf.__file__).parent
    for name in ("__init__.pyi", "_native.pyi", "testbed.pyi", "py.typed"):
        assert (folder / name).is_file(), name
    # Every public function has a docstring.
    for name in ("tune", "frf", "simulate", "design", "optimize", "loci", "study", "maximum"):
        assert getattr(nppf, name).__doc__, name
    for name in ("white_noise", "sweep", "sine"):
        assert getattr(nppf.testbed, name).__doc__, name

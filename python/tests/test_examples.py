"""examples/python/tour.py and examples/python/robust_design.py run as written (in a
subprocess, as `python SCRIPT ...` from a temporary folder): the tour whole (about 20 s),
the robust design with its own `--samples 20 --check` (60 responses instead of the
default 3000, checked against a serial rerun). Skipped only where matplotlib is not
installed (python/test.sh installs it when it can); both need the `examples` extra
(scipy, matplotlib, dask, distributed)."""

import importlib.util
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"

needs_matplotlib = pytest.mark.skipif(
    importlib.util.find_spec("matplotlib") is None, reason="matplotlib is not installed"
)


def run(script, *args, cwd):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, f"{script} failed:\n{p.stdout}\n{p.stderr}"
    return p.stdout


@needs_matplotlib
def test_the_tour_runs_as_written(tmp_path):
    out = run("tour.py", "out", cwd=tmp_path)
    assert "written to out" in out
    for name in ("frf.png", "duffing.png", "design_nppf.png", "monte_carlo.png", "tour.pkl"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name


@needs_matplotlib
def test_the_robust_design_runs_as_written(tmp_path):
    out = run("robust_design.py", "--samples", "20", "--check", "--plot", "robust.png", cwd=tmp_path)
    assert "60 responses" in out and "robust choice: beta" in out and "serial rerun: identical" in out
    assert (tmp_path / "robust.png").stat().st_size > 0

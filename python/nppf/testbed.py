"""The virtual test bed of section 3 (`nppf testbed`): white-noise identification, a
swept sine and a stepped sine, with the controller in the sampled loop.

Keyword arguments are the CLI's flags (`controller="nppf"`, `config`, `g1`,
`alpha_ratio`, `kappa_ratio`, `beta_rule`, `sensor_noise`, `sample_rate`, and the test's
own: `duration`, `force_rms`, `band=(lo, hi)`, `segment`, `seed`, `nonlinear` for white
noise; `force`, `from_`/`to` (`from` is a Python keyword: write `from_=` or
`**{"from": ...}`), `rate` for a sweep; `force`, `frequency`, `duration`, `settle` for a
sine). Returns a `TestbedRun` with the summary of `--json` and the recorded signals.
"""

from __future__ import annotations

import os
from typing import Any

from . import _native
from ._results import TestbedRun

__all__ = ["white_noise", "sweep", "sine"]


def _run(test: str, flags: Any) -> TestbedRun:
    for key in ("out", "plot", "json", "signals", "every"):
        if flags.get(key) not in (None, False):
            raise ValueError(
                f"--{key}: not available from Python: the run returns its signals "
                "(result.time_s, ...) and result.plot()"
            )
    if "from_" in flags:
        flags["from"] = flags.pop("from_")
    if flags.get("config") is not None:
        flags["config"] = os.fspath(flags["config"])
    data, series, warnings = _native.testbed(test=test, **flags)
    from . import _warn

    _warn(warnings)
    return TestbedRun(data, series)


def white_noise(**flags: Any) -> TestbedRun:
    """`nppf testbed white-noise --json`: the H1 estimate of x/F_d from band-limited
    white noise, beside the closed-form receptance."""
    return _run("white-noise", flags)


def sweep(**flags: Any) -> TestbedRun:
    """`nppf testbed sweep --json`: a linear swept sine from `from_` to `to` Hz at `rate`
    Hz/s with force amplitude `force`; the envelope of the response."""
    return _run("sweep", flags)


def sine(**flags: Any) -> TestbedRun:
    """`nppf testbed sine --json`: a steady sine at `frequency` Hz: amplitudes and
    frequency content after `settle` seconds."""
    return _run("sine", flags)

"""nppf: linear and nonlinear positive position feedback (LPPF / NPPF) controllers for
Duffing oscillators, from Python.

The functions are the CLI's commands with keyword arguments named like its flags
(`nppf frf --g 0.05 --omega 0.6:1.5` is `nppf.frf(g=0.05, omega=(0.6, 1.5))`); they run
the same library code, with the GIL released, and return the numbers of the CLI's
`--json` (`result.to_dict()`) with numpy arrays beside them. Bad input raises ValueError
with the CLI's message. Parameter studies over many inputs: `nppf.study`.
"""

from __future__ import annotations

import json as _json
import os
from typing import Any, Dict, Optional, Tuple, Union

from . import _native
from ._flags import argv as _argv
from ._results import Design, FrequencyResponse, Loci, Optimum, Simulation, TestbedRun
from ._study import maximum, study
from ._system import System
from . import testbed

__version__ = _native.__version__

__all__ = [
    "System",
    "tune",
    "frf",
    "simulate",
    "design",
    "optimize",
    "loci",
    "testbed",
    "study",
    "maximum",
    "FrequencyResponse",
    "Simulation",
    "Design",
    "Loci",
    "Optimum",
    "TestbedRun",
]

Range = Tuple[float, float]
PathLike = Union[str, "os.PathLike[str]"]

# Flags that name output files or stdout formats: Python returns the data instead.
_FILE_FLAGS = ("out", "plot", "json", "signals")


def _refuse_files(flags: Dict[str, Any]) -> None:
    for key in _FILE_FLAGS:
        if flags.get(key) not in (None, False):
            raise ValueError(
                f"--{key}: not available from Python: the function returns the data "
                "(result.to_dict(), result.plot())"
            )


def _system_arg(system: Any) -> Tuple[Optional[str], Optional[str]]:
    """(a system file path for --system, a System's file text)."""
    if system is None:
        return None, None
    if isinstance(system, System):
        return None, system.to_toml()
    if isinstance(system, (str, os.PathLike)):
        return os.fspath(system), None
    raise ValueError(f"system: expected an nppf.System or a file path, got {type(system).__name__}")


def tune(*, g: Optional[float] = None, config: Optional[PathLike] = None) -> Dict[str, Any]:
    """`nppf tune --json`: the H-infinity design of the LPPF and NPPF (eq. 11-15, 36-37)
    for Table 1's test bed, a design file `config`, or a normalised gain `g`. Returns the
    same dict (`normalised`, `dimensional`, `excitation_levels`, `table1_printed`)."""
    return _json.loads(_native.tune(_argv(g=g, config=config)))


def frf(
    system: Union[System, PathLike, None] = None,
    *,
    controller: Optional[str] = None,
    g: Optional[float] = None,
    delta: Optional[float] = None,
    beta: Optional[float] = None,
    beta_rule: Optional[str] = None,
    beta_ratio: Optional[float] = None,
    mu: Optional[float] = None,
    alpha: Optional[float] = None,
    zeta: Optional[float] = None,
    harmonics: Optional[int] = None,
    omega: Optional[Range] = None,
    output_dof: Optional[int] = None,
    max_step: Optional[float] = None,
    all: bool = False,
) -> FrequencyResponse:
    """`nppf frf --json`: the frequency response by harmonic balance and pseudo-arclength
    continuation with Hill stability (section 2.4), of the PPF system of eq. (5)-(6) (the
    flags) or of `system` (an `nppf.System` or a system file's path; the PPF flags are
    then refused). `all=True` also searches for isolas. Full harmonic balance (the CLI's
    `--solver full`) for every system."""
    path, text = _system_arg(system)
    flags = _argv(
        controller=controller,
        g=g,
        delta=delta,
        beta=beta,
        beta_rule=beta_rule,
        beta_ratio=beta_ratio,
        mu=mu,
        alpha=alpha,
        zeta=zeta,
        harmonics=harmonics,
        omega=omega,
        output_dof=output_dof,
        max_step=max_step,
        all=all,
        system=path,
    )
    data, coefficients = _native.frf(flags, text)
    return FrequencyResponse(_json.loads(data), coefficients)


def simulate(
    system: Union[System, PathLike, None] = None,
    *,
    omega: Union[float, Range],
    sweep: Optional[str] = None,
    step: Optional[float] = None,
    rate: Optional[float] = None,
    periods: Optional[int] = None,
    max_transient: Optional[int] = None,
    output_dof: Optional[int] = None,
    controller: Optional[str] = None,
    g: Optional[float] = None,
    delta: Optional[float] = None,
    beta: Optional[float] = None,
    beta_rule: Optional[str] = None,
    beta_ratio: Optional[float] = None,
    mu: Optional[float] = None,
    alpha: Optional[float] = None,
    zeta: Optional[float] = None,
) -> Simulation:
    """`nppf simulate --json`: time integration (DOP853) from rest: a steady state at
    `omega=W`, a stepped sweep (`sweep="up"|"down"`, `omega=(lo, hi)`, `step`) or a
    continuous linear sweep (`rate=dΩ/dt`, `omega=(from, to)`)."""
    path, text = _system_arg(system)
    flags = _argv(
        controller=controller,
        g=g,
        delta=delta,
        beta=beta,
        beta_rule=beta_rule,
        beta_ratio=beta_ratio,
        mu=mu,
        alpha=alpha,
        zeta=zeta,
        omega=omega,
        sweep=sweep,
        step=step,
        rate=rate,
        periods=periods,
        max_transient=max_transient,
        output_dof=output_dof,
        system=path,
    )
    data, series = _native.simulate(flags, text)
    return Simulation(_json.loads(data), series)


def design(
    *,
    config: Optional[PathLike] = None,
    omega: Optional[Range] = None,
    beta: Optional[str] = None,
) -> Design:
    """`nppf design --json` (no files written): the tuned LPPF and NPPF and their
    predicted responses at every excitation level against no control, for Table 1's test
    bed or the design file `config`; `beta` is `series`, `exact`, `optimal` or `robust`."""
    out = _native.design(_argv(config=config, omega=omega, beta=beta))
    return Design(_json.loads(out[0]), out[1:])


def optimize(**flags: Any) -> Optimum:
    """`nppf optimize --json`: the NPPF's β minimising the largest response (flags `g`,
    `delta`, `zeta`, `harmonics`, `omega=(lo, hi)`, `objective="worst"|"from-rest"`,
    `delta_range=(a, b)`, `deltas`, `controller`)."""
    _refuse_files(flags)
    return Optimum(_json.loads(_native.optimize(_argv(**flags))))


def loci(**flags: Any) -> Loci:
    """`nppf loci --json`: fold and Neimark-Sacker loci (flags as the CLI's: `controller`,
    `parameter`, `g`, `delta`, `beta`, `zeta`, `grid=(lo, hi)`, `grid_points`, `omega`,
    `harmonics`, `system` (a file path), `scale=(lo, hi)`, ...)."""
    _refuse_files(flags)
    return Loci(_json.loads(_native.loci(_argv(**flags))))

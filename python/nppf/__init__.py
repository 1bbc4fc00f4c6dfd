"""nppf: linear and nonlinear positive position feedback (LPPF / NPPF) controllers for
Duffing oscillators, from Python.

The functions are the CLI's commands with keyword arguments named like its flags
(`nppf frf --g 0.05 --omega 0.6:1.5` is `nppf.frf(g=0.05, omega=(0.6, 1.5))`): each
fills the command's typed request of the library `nppf_api`, runs it on a worker thread
with the GIL released (Ctrl-C stops it), and returns the numbers of the CLI's `--json`
(`result.to_dict()`) with numpy arrays beside them. Bad input raises `nppf.InputError`
(a ValueError; `.key` names the argument) with the CLI's message, a failed computation
`nppf.ComputationError` (a RuntimeError); the result's warnings are issued as
`nppf.NppfWarning`. Parameter studies over many inputs: `nppf.study`.
"""

from __future__ import annotations

import os
import warnings as _warnings
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._results import (
    Design,
    FrequencyResponse,
    Loci,
    Modes,
    Optimum,
    Simulation,
    StructureDesign,
    TestbedRun,
)
from ._study import maximum, study
from ._system import System
from . import testbed

__version__ = _native.__version__

__all__ = [
    "System",
    "InputError",
    "ComputationError",
    "NppfWarning",
    "tune",
    "export",
    "frf",
    "simulate",
    "design",
    "modes",
    "optimize",
    "loci",
    "testbed",
    "study",
    "maximum",
    "FrequencyResponse",
    "Simulation",
    "Design",
    "Modes",
    "StructureDesign",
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


class NppfWarning(UserWarning):
    """A warning of an nppf computation (its result holds what was computed)."""


InputError = _native.InputError
ComputationError = _native.ComputationError


def _warn(warnings: Sequence[str]) -> None:
    for w in warnings:
        _warnings.warn(w, NppfWarning, stacklevel=3)


def _system(system: Any) -> Any:
    """`system` as the native module takes it: None, a path, or a `System`."""
    if system is None or isinstance(system, System):
        return system
    if isinstance(system, (str, os.PathLike)):
        return os.fspath(system)
    raise ValueError(f"system: expected an nppf.System or a file path, got {type(system).__name__}")


def _path(path: Any) -> Optional[str]:
    """A path keyword (`str` or `os.PathLike`) as text."""
    return None if path is None else os.fspath(path)


def tune(*, g: Optional[float] = None, config: Optional[PathLike] = None) -> Dict[str, Any]:
    """`nppf tune --json` (`nppf_api::tune::tune`): the H-infinity design of the LPPF and
    NPPF (eq. 11-15, 36-37) for Table 1's test bed, a design file `config`, or a
    normalised gain `g`. Returns the same dict (`normalised`, `dimensional`,
    `excitation_levels`, `table1_printed`)."""
    data, warnings = _native.tune(g=g, config=_path(config))
    _warn(warnings)
    return data


def export(
    *,
    controller: Optional[str] = None,
    config: Optional[PathLike] = None,
    g1: Optional[float] = None,
    alpha_ratio: Optional[float] = None,
    kappa_ratio: Optional[float] = None,
    beta_rule: Optional[str] = None,
    sample_rate: Optional[float] = None,
) -> Dict[str, Any]:
    """`nppf export` (`nppf_api::export::export`) without writing a file: the LPPF or
    NPPF (`controller`, default "nppf") tuned as the test bed tunes it, for a loop at
    `sample_rate` Hz (default 10 kHz), as code for the rig. Returns `{"controller":
    controller.json's dict, "files": {name: text}}` with the files the command writes
    (`nppf_controller.h`, `nppf_controller.c`, `nppf_controller.rs`, `controller.json`)."""
    data, files, warnings = _native.export(
        controller=controller, config=_path(config), g1=g1, alpha_ratio=alpha_ratio,
        kappa_ratio=kappa_ratio, beta_rule=beta_rule, sample_rate=sample_rate,
    )
    _warn(warnings)
    return {"controller": data, "files": dict(files)}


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
    solver: Optional[str] = None,
    stability: Optional[str] = None,
) -> FrequencyResponse:
    """`nppf frf --json` (`nppf_api::frf::frf`): the frequency response by harmonic
    balance and pseudo-arclength continuation with the stability of every point (section
    2.4; the CLI's default `--stability auto`), of the PPF system of eq. (5)-(6) (the
    keyword arguments) or of `system` (an `nppf.System` or a system file's path; the PPF
    arguments are then refused). `all=True` also searches for isolas.

    `solver` (the CLI's `--solver`, for a `system`): `"full"` (every DOF's harmonics are
    unknowns, the matrices dense: at most 2000 DOFs), `"condensed"` (only the nonlinear
    DOFs' harmonics, the linear DOFs solved exactly per harmonic with sparse LU; the
    result reports every DOF up to 100 DOFs, else the output and nonlinear DOFs) or
    `"auto"` (the default, as in the CLI: condensed above 8 DOFs or with sparse matrices,
    else full). A `System`'s matrices go to the library in memory (scipy.sparse ones stay
    sparse), never through a file; the result's `parameters` say
    `{"system": "nppf.System"}`.

    `stability` (the CLI's `--stability`): `"auto"` (the default: the monodromy matrix
    along the orbit where it applies, else Hill's method), `"hill"` (the paper's) or
    `"monodromy"`; each branch's `stability_method` in the JSON says which was used.

    Warnings of the call (a resonance beyond the range, an incomplete branch) are issued
    as `nppf.NppfWarning`; Ctrl-C stops the call within one continuation step."""
    data, coefficients, warnings = _native.frf(
        _system(system),
        solver=solver,
        stability=stability,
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
    )
    _warn(warnings)
    return FrequencyResponse(data, coefficients)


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
    continuous linear sweep (`rate=dΩ/dt`, `omega=(from, to)`) (`nppf_api::simulate`)."""
    data, series, warnings = _native.simulate(
        _system(system),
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
    )
    _warn(warnings)
    return Simulation(data, series)


def design(
    *,
    config: Optional[PathLike] = None,
    omega: Optional[Range] = None,
    beta: Optional[str] = None,
    structure: Optional[PathLike] = None,
    mode: Union[int, Sequence[int], None] = None,
) -> Union[Design, StructureDesign]:
    """`nppf design --json` (no files written): the tuned LPPF and NPPF and their
    predicted responses at every excitation level against no control, for Table 1's test
    bed or the design file `config`; `beta` is `series`, `exact`, `optimal` or `robust`.

    With `structure` (a structure file's path or `"builtin:testbed-beam"`, as for `modes`)
    and `mode` (from 1, or several: `[1, 2]`, one filter per mode tuned in turn): the
    filters designed on the modal model of that mode and checked on the whole structure
    (`nppf design --structure FILE --mode R`), a `StructureDesign` (`nppf_api::design`).
    A range `omega` that holds no resonance gives an `NppfWarning`; Ctrl-C stops the
    call (also `beta="optimal"`) within a second."""
    if mode is not None and structure is None:
        raise ValueError("mode: needs structure (the modes of a structure file)")
    if structure is not None:
        if config is not None:
            raise ValueError("structure: give either structure or config, not both")
        if mode is None:
            mode_text = None
        elif isinstance(mode, (int, np.integer)) and not isinstance(mode, bool):
            mode_text = str(int(mode))
        else:
            try:
                mode_text = ",".join(str(int(m)) for m in mode)  # type: ignore[union-attr]
            except (TypeError, ValueError):
                raise ValueError(
                    f"mode: expected a mode number from 1 or a list of them, got {mode!r}"
                ) from None
        data, per_mode, warnings = _native.design(
            structure=_path(structure), mode=mode_text, omega=omega, beta=beta
        )
        _warn(warnings)
        return StructureDesign(data, per_mode)
    data, columns, warnings = _native.design(config=_path(config), omega=omega, beta=beta)
    _warn(warnings)
    return Design(data, columns)


def modes(*, structure: PathLike) -> Modes:
    """`nppf modes --structure FILE --json`: the natural frequencies of a structure (a
    beam or matrices with an actuator, or `"builtin:testbed-beam"`) and each mode's modal
    mass and stiffness referred to the actuator point, with the mass-normalised shapes."""
    data, shapes, header, table, warnings = _native.modes(structure=_path(structure))
    _warn(warnings)
    return Modes(data, shapes, header, table)


def optimize(**flags: Any) -> Optimum:
    """`nppf optimize --json` (`nppf_api::optimize`): the NPPF's β minimising the largest
    response (keywords `g`, `delta`, `zeta`, `harmonics`, `omega=(lo, hi)`,
    `objective="worst"|"from-rest"`, `delta_range=(a, b)`, `deltas`, `controller`)."""
    _refuse_files(flags)
    data, warnings = _native.optimize(**flags)
    _warn(warnings)
    return Optimum(data)


def loci(**flags: Any) -> Loci:
    """`nppf loci --json` (`nppf_api::loci`): fold and Neimark-Sacker loci (keywords as the
    CLI's flags: `controller`, `parameter`, `g`, `delta`, `beta`, `zeta`, `grid=(lo, hi)`,
    `grid_points`, `omega`, `harmonics`, `system` (a file path), `scale=(lo, hi)`, ...)."""
    _refuse_files(flags)
    if "system" in flags:
        flags["system"] = _path(flags["system"])
    data, warnings = _native.loci(**flags)
    _warn(warnings)
    return Loci(data)

"""Result objects: numpy arrays for the data, the CLI's JSON lists and dicts beside them.

Every result keeps the object the CLI's `--json` prints (`to_dict()` returns it) and
pickles (plain attributes: dicts, lists and numpy arrays).
"""

from __future__ import annotations

import copy
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np


def _axes(ax: Any) -> Any:
    """`ax`, or a new figure's axes; a clear ImportError without matplotlib."""
    if ax is not None:
        return ax
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("plot() needs matplotlib: pip install matplotlib") from e
    return plt.figure().add_subplot()


class _Result:
    _json: Any

    def to_dict(self) -> Any:
        """The object that the CLI's `--json` prints for the same inputs (a copy)."""
        return copy.deepcopy(self._json)


class FrequencyResponse(_Result):
    """`nppf frf`: the branches' points as flat arrays over every branch in order.

    Arrays (one entry per point): `omega`, `amplitude` (max |q| of the output DOF over a
    period), `amplitude_h1` (its first harmonic), `amplitudes` (points x N, max |q_k|),
    `stable` (each point's stability; False also where it was not computed, see
    `stable_known`),
    `branch` (0 the main branch, then the detached and crossing ones), `coefficients`
    (points x (2H+1) x N: slot 0 the mean, 2k-1 the cos(kΩt), 2k the sin(kΩt) coefficient). From the JSON:
    `peaks`, `bifurcations`, `maximum`, `branches` (per branch: `id`, `kind`, `isola`,
    `complete`, `termination`, `crosses`), `parameters`, `harmonics`, `output_dof`. From the
    condensed solver (`solver="condensed"`), `amplitudes` and `coefficients` run over the
    JSON's `reported_dofs` (every DOF up to 100 DOFs), and `stable` is unknown where the
    JSON's `stability_computed` is false.
    """

    def __init__(self, data: Dict[str, Any], coefficients: Sequence[np.ndarray]) -> None:
        self._json = data
        branches = data["branches"]
        points = [p for b in branches for p in b["points"]]
        self.omega = np.array([p["omega"] for p in points], dtype=float)
        self.amplitude = np.array([p["amplitude"] for p in points], dtype=float)
        self.amplitude_h1 = np.array([p["amplitude_h1"] for p in points], dtype=float)
        n = len(points[0]["amplitudes"]) if points else 0
        self.amplitudes = np.array([p["amplitudes"] for p in points], dtype=float).reshape(
            len(points), n
        )
        self.stable_known = np.array([p["stable"] is not None for p in points], dtype=bool)
        self.stable = np.array([bool(p["stable"]) for p in points], dtype=bool)
        self.branch = np.array(
            [b["id"] for b in branches for _ in b["points"]], dtype=np.int64
        )
        self.coefficients = (
            np.concatenate(list(coefficients), axis=0)
            if len(coefficients)
            else np.zeros((0, 2 * data["harmonics"] + 1, n))
        )
        self.peaks: List[Dict[str, Any]] = data["peaks"]
        self.bifurcations: List[Dict[str, Any]] = data["bifurcations"]
        self.maximum: Dict[str, Any] = data["maximum"]
        self.parameters: Dict[str, Any] = data["parameters"]
        self.harmonics: int = data["harmonics"]
        self.output_dof: str = data["output_dof"]
        self.branches: List[Dict[str, Any]] = [
            {k: v for k, v in b.items() if k != "points"} for b in branches
        ]

    def harmonic(self, k: int, dof: int = 0) -> np.ndarray:
        """The complex amplitude `a_k - i b_k` of harmonic `k` of `dof` at every point, so
        that the harmonic is `Re(c exp(i k Ω t))` (k = 0: the mean)."""
        h = self.harmonics
        if not 0 <= k <= h:
            raise ValueError(f"k: must be from 0 to {h}, got {k}")
        if k == 0:
            return self.coefficients[:, 0, dof].astype(complex)
        return self.coefficients[:, 2 * k - 1, dof] - 1j * self.coefficients[:, 2 * k, dof]

    def plot(self, ax: Any = None) -> Any:
        """Draws the response (stable solid, unstable dashed) and its bifurcations on `ax`
        (a new figure's if None; needs matplotlib); returns the axes."""
        ax = _axes(ax)
        for b in self.branches:
            on = self.branch == b["id"]
            w, a, s = self.omega[on], self.amplitude[on], self.stable[on]
            label = "main" if b["id"] == 0 else f"{b['kind']} {b['id']}"
            line = ax.plot(w, np.where(s, a, np.nan), label=label)[0]
            ax.plot(w, np.where(s, np.nan, a), "--", color=line.get_color())
        for f in self.bifurcations:
            ax.plot(f["omega"], f["amplitude"], "k.", ms=5)
        ax.set_xlabel("Ω")
        ax.set_ylabel(f"max |{self.output_dof}|")
        ax.legend()
        return ax

    def __repr__(self) -> str:
        m = self.maximum
        return (
            f"FrequencyResponse({len(self.omega)} points on {len(self.branches)} branch(es), "
            f"maximum {m['amplitude']:.6g} at Ω = {m['omega']:.6g})"
        )


class Simulation(_Result):
    """`nppf simulate`: a steady state, a stepped sweep or a continuous sweep.

    `kind` is `steady`, `stepped` or `sweep`. A steady state: its JSON keys as attributes
    (`classification`, `max_amplitude`, `amplitude_h1`, `frequencies`, ...) and the time
    series `time` with `displacement` (N x samples, the DOFs in order). A stepped sweep:
    `omega`, `max_amplitude`, `amplitude_h1`, `classification` per frequency (`states`: the
    JSON list). A continuous sweep: `time`, `omega` (Ω(t)), `displacement` and `envelope`
    (N x samples) and the JSON's `envelope_max`, `envelope_max_omega`.
    """

    def __init__(self, data: Any, series: Sequence[Tuple[str, np.ndarray]]) -> None:
        self._json = data
        named = dict(series)
        if isinstance(data, list):
            self.kind = "stepped"
            self.states: List[Dict[str, Any]] = data
            self.omega = np.array([s["omega"] for s in data], dtype=float)
            self.max_amplitude = np.array([s["max_amplitude"] for s in data], dtype=float)
            self.amplitude_h1 = np.array([s["amplitude_h1"] for s in data], dtype=float)
            self.classification = [s["classification"] for s in data]
            return
        for key, value in data.items():
            setattr(self, key, value)
        self.time = named.pop("time")
        if "omega" in named:
            self.kind = "sweep"
            self.omega = named.pop("omega")
            env = [k for k in named if k.startswith("envelope_")]
            self.envelope = np.array([named.pop(k) for k in env])
        else:
            self.kind = "steady"
        self.dof_names = list(named)
        self.displacement = np.array([named[k] for k in self.dof_names])

    def plot(self, ax: Any = None, dof: int = 0) -> Any:
        """Draws the time series, the stepped sweep's amplitudes, or the continuous sweep's
        response and envelope against Ω(t) (needs matplotlib); returns the axes."""
        ax = _axes(ax)
        if self.kind == "stepped":
            ax.plot(self.omega, self.max_amplitude, "o-")
            ax.set_xlabel("Ω")
            ax.set_ylabel("max |q|")
        elif self.kind == "sweep":
            ax.plot(self.omega, self.displacement[dof], lw=0.5)
            ax.plot(self.omega, self.envelope[dof])
            ax.set_xlabel("Ω(t)")
        else:
            ax.plot(self.time, self.displacement[dof])
            ax.set_xlabel("t")
        return ax

    def __repr__(self) -> str:
        return f"Simulation(kind={self.kind!r})"


class Design(_Result):
    """`nppf design`: the summary (`to_dict()`: what `design --json` prints; `lppf`,
    `nppf`, `levels`, ... as attributes) and the responses of `frf.csv` as arrays:
    `controller` (per point: "none", "lppf", "nppf"), `force_n`, `branch`,
    `frequency_hz`, `receptance_m_per_n`, `stable`."""

    def __init__(self, text_json: Dict[str, Any], columns: Tuple[Any, ...]) -> None:
        self._json = text_json
        for key, value in text_json.items():
            setattr(self, key, value)
        names, force, branch, freq, rec, stable = columns
        self.controller = np.array(names, dtype=object)
        self.force_n = np.asarray(force)
        self.branch = np.asarray(branch).astype(np.int64)
        self.frequency_hz = np.asarray(freq)
        self.receptance_m_per_n = np.asarray(rec)
        self.stable = np.asarray(stable)

    def plot(self, ax: Any = None, controller: str = "nppf") -> Any:
        """Draws `controller`'s main-branch responses at every level (needs matplotlib)."""
        ax = _axes(ax)
        for force in np.unique(self.force_n):
            on = (self.controller == controller) & (self.force_n == force) & (self.branch == 0)
            ax.plot(self.frequency_hz[on], self.receptance_m_per_n[on], label=f"{force * 1e3:g} mN")
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("receptance (m/N)")
        ax.set_title(controller.upper())
        ax.legend()
        return ax

    def __repr__(self) -> str:
        return f"Design({len(self._json.get('levels', []))} levels)"


class StructureDesign(Design):
    """`nppf design --structure FILE --mode R`: `to_dict()` is what `--json` prints.

    One mode: the summary's keys as attributes (`mode`, `lppf`, `nppf`, `levels`,
    `closed_loop`, `spillover`, `structure`, `single_mode`, ...), the responses of the
    filters on the whole structure as `Design`'s arrays (`controller`, `force_n`, `branch`,
    `frequency_hz`, `receptance_m_per_n`, `stable`: the rows of `frf.csv`) and `sdof`, a
    `Design` of the single-mode prediction (`single_mode/frf.csv`); `designs` is empty.
    Several modes (`mode=[1, 2]`): `modes` (the JSON's list) and `designs`, one
    `StructureDesign` per mode in order."""

    def __init__(self, data: Dict[str, Any], per_mode: Sequence[Tuple[Any, Any]]) -> None:
        if "modes" in data:
            self._json = data
            self.modes: List[Dict[str, Any]] = data["modes"]
            self.designs: List["StructureDesign"] = [
                StructureDesign(m, [cols]) for m, cols in zip(data["modes"], per_mode)
            ]
            return
        whole, single = per_mode[0]
        super().__init__(data, whole)
        self.sdof = Design(data["single_mode"], single)
        self.designs = []

    def plot(self, ax: Any = None, controller: str = "nppf") -> Any:
        """Draws `controller`'s main-branch responses on the whole structure at every level
        (one mode's design; needs matplotlib)."""
        if self.designs:
            raise ValueError("plot: a design of several modes: plot one of `designs`")
        return super().plot(ax, controller)

    def __repr__(self) -> str:
        if self.designs:
            return f"StructureDesign(modes {[d.mode for d in self.designs]})"
        return f"StructureDesign(mode {self._json['mode']}, {len(self._json['levels'])} levels)"


class Modes(_Result):
    """`nppf modes`: `to_dict()` is what `--json` prints; its keys as attributes (`dofs`,
    `collocated`, `static_flexibility_m_per_n`, `beam` for a beam) with the per-mode lists
    as numpy arrays: `natural_frequencies_hz`, `modal_mass` (kg) and `modal_stiffness`
    (N/m) referred to the actuator point (NaN where the actuator is at a node of the
    mode), `damping_ratios`; `shapes` (DOFs x modes, mass-normalised: Φᵀ M Φ = I) and the
    table of `shapes.csv` (`shapes_header`, `shapes_table`: for a beam the deflection at
    the clamp and every node, else one row per DOF)."""

    def __init__(
        self, data: Dict[str, Any], shapes: np.ndarray, header: List[str], table: np.ndarray
    ) -> None:
        self._json = data
        for key, value in data.items():
            setattr(self, key, value)

        def floats(key: str) -> np.ndarray:
            return np.array([np.nan if v is None else v for v in data[key]], dtype=float)

        self.natural_frequencies_hz = floats("natural_frequencies_hz")
        self.modal_mass = floats("modal_mass")
        self.modal_stiffness = floats("modal_stiffness")
        self.damping_ratios = floats("damping_ratios")
        self.shapes = np.asarray(shapes)
        self.shapes_header = list(header)
        self.shapes_table = np.asarray(table)

    def __repr__(self) -> str:
        f = self.natural_frequencies_hz
        first = f"{f[0]:.6g} Hz" if len(f) else "none"
        return f"Modes({self.dofs} DOFs, {len(f)} modes, first {first})"


class Loci(_Result):
    """`nppf loci`: the JSON object's keys as attributes; `to_dict()` returns it."""

    def __init__(self, data: Dict[str, Any]) -> None:
        self._json = data
        for key, value in data.items():
            setattr(self, key, value)

    def __repr__(self) -> str:
        return f"Loci(keys={sorted(self._json)})"


class Optimum(Loci):
    """`nppf optimize`: the JSON object's keys as attributes (`beta`, `peak`, ...)."""

    def __repr__(self) -> str:
        return f"Optimum(beta={self._json['beta']:.6g}, peak={self._json['peak']:.6g})"


class TestbedRun(_Result):
    """`nppf testbed TEST`: the summary (`to_dict()`; its keys as attributes) and the
    recorded signals `time_s`, `disturbance_n`, `displacement_m`, `control_force_n`, and
    for white noise the estimate `frequency_hz`, `magnitude_m_per_n`, `phase_deg`,
    `coherence`."""

    __test__ = False  # not a pytest class

    def __init__(self, data: Dict[str, Any], series: Sequence[Tuple[str, np.ndarray]]) -> None:
        self._json = data
        for key, value in data.items():
            setattr(self, key, value)
        for key, value in series:
            setattr(self, key, value)
        self.signals = [k for k, _ in series]

    def plot(self, ax: Any = None) -> Any:
        """The estimate's magnitude (white noise) or the displacement against time."""
        ax = _axes(ax)
        if hasattr(self, "magnitude_m_per_n"):
            ax.semilogy(self.frequency_hz, self.magnitude_m_per_n)
            ax.set_xlabel("frequency (Hz)")
            ax.set_ylabel("|x/F_d| (m/N)")
        else:
            ax.plot(self.time_s, self.displacement_m)
            ax.set_xlabel("time (s)")
            ax.set_ylabel("displacement (m)")
        return ax

    def __repr__(self) -> str:
        return f"TestbedRun(test={self._json.get('test')!r})"

"""`System`: a general structure `M q'' + C q' + K q + f_nl(q) = force cos(Ω t)`."""

from __future__ import annotations

import numbers
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Tuple

import numpy as np


def _matrix(name: str, value: Any) -> Any:
    """A scipy.sparse matrix kept sparse (as COO, float, square-checked), or `_dense`."""
    if hasattr(value, "tocoo"):  # scipy.sparse
        m = value.tocoo().astype(float)
        if len(m.shape) != 2:
            raise ValueError(f"{name}: expected a 2-D matrix")
        return m
    return _dense(name, value)


def _is_sparse(a: Any) -> bool:
    return hasattr(a, "tocoo")


def _mtx(a: Any) -> str:
    """A sparse matrix as Matrix Market coordinate text (1-based; exact `repr` floats)."""
    m = a.tocoo()
    lines = ["%%MatrixMarket matrix coordinate real general", f"{m.shape[0]} {m.shape[1]} {m.nnz}"]
    lines += [
        f"{int(i) + 1} {int(j) + 1} {_number(v)}" for i, j, v in zip(m.row, m.col, m.data)
    ]
    return "\n".join(lines) + "\n"


def _dense(name: str, value: Any) -> np.ndarray:
    """A numpy array or scipy.sparse matrix as a dense float matrix."""
    if hasattr(value, "toarray"):  # scipy.sparse
        value = value.toarray()
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected a matrix of numbers ({e})") from None
    if a.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D matrix, got {a.ndim} dimension(s)")
    return a


def _number(x: float) -> str:
    """A float in TOML (exact: `repr` round-trips; nan and inf are TOML words too)."""
    x = float(x)
    if np.isnan(x):
        return "nan"
    if np.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def _spring(
    kind: str, i: int, s: Mapping[str, Any], keys: Iterable[str], required: Iterable[str]
) -> Dict[str, Any]:
    """A spring's dict checked here, naming `kind[i].key`, so that no error quotes a line
    of the system file text the package writes for the library."""
    if not isinstance(s, Mapping):
        raise ValueError(f"{kind}[{i}]: expected a dict such as {{'dof': 0, 'k': 0.5}}, got {s!r}")
    unknown = set(s) - set(keys)
    if unknown:
        raise ValueError(f"{kind}[{i}]: unknown key(s) {', '.join(sorted(unknown))}")
    missing = [k for k in required if s.get(k) is None]
    if missing:
        raise ValueError(f"{kind}[{i}]: missing {', '.join(missing)}")
    out = dict(s)
    k = out["k"]
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Real):
        raise ValueError(f"{kind}[{i}].k: expected a number, got {k!r}")
    for key in ("dof", "to", "exponent"):
        v = out.get(key)
        if v is None:
            continue
        # A whole number only: 0.7 is not DOF 0, 2.5 not exponent 2, True not 1.
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Integral, numbers.Real)) or v != int(v):
            raise ValueError(f"{kind}[{i}].{key}: expected a whole number, got {v!r}")
        out[key] = int(v)
    return out


class System:
    """A structure for `frf`, `simulate`: `M q'' + C q' + K q + Σ springs = force cos(Ω t)`.

    `mass`, `damping`, `stiffness`: N x N numpy arrays or scipy.sparse matrices (kept
    sparse: `write` puts them in Matrix Market files, which the condensed solver of
    `frf(solver="condensed")` reads without a dense copy; `to_toml` writes them dense);
    `force`: N amplitudes; `cubic`: grounded or connecting cubic springs
    `[{"dof": 0, "k": 0.5}, {"dof": 1, "to": 0, "k": 0.1}]` (k r^3 with r = q[dof] or
    q[dof] - q[to]); `polynomial`: the same with an `exponent`. Checked exactly as the CLI
    checks a system file (the error names the key: `cubic[0].dof: ...`), when used.
    """

    def __init__(
        self,
        mass: Any,
        damping: Any,
        stiffness: Any,
        force: Any,
        cubic: Iterable[Mapping[str, Any]] = (),
        polynomial: Iterable[Mapping[str, Any]] = (),
        allow_non_symmetric: bool = False,
    ) -> None:
        self.mass = _matrix("mass", mass)
        self.damping = _matrix("damping", damping)
        self.stiffness = _matrix("stiffness", stiffness)
        self.force = np.atleast_1d(np.asarray(force, dtype=float))
        self.cubic: List[Dict[str, Any]] = [
            _spring("cubic", i, s, ("dof", "to", "k"), ("dof", "k")) for i, s in enumerate(cubic)
        ]
        self.polynomial: List[Dict[str, Any]] = [
            _spring("polynomial", i, s, ("dof", "to", "k", "exponent"), ("dof", "k", "exponent"))
            for i, s in enumerate(polynomial)
        ]
        if not isinstance(allow_non_symmetric, (bool, np.bool_)):
            raise ValueError(
                f"allow_non_symmetric: expected True or False, got {allow_non_symmetric!r}"
            )
        self.allow_non_symmetric = bool(allow_non_symmetric)

    @property
    def dofs(self) -> int:
        """Number of degrees of freedom N."""
        return int(self.mass.shape[0])

    def to_toml(self, files: Optional[Mapping[str, str]] = None) -> str:
        """The system file (TOML) the CLI reads with `--system`; `files` maps a matrix key
        to the Matrix Market file (relative path) written for it instead of its rows."""
        files = dict(files or {})

        def matrix(key: str, a: Any) -> str:
            if key in files:
                return '"' + files[key] + '"'
            if _is_sparse(a):
                a = a.toarray()
            rows = ("[" + ", ".join(_number(v) for v in row) + "]" for row in a)
            return "[" + ", ".join(rows) + "]"

        lines = [
            f"mass = {matrix('mass', self.mass)}",
            f"damping = {matrix('damping', self.damping)}",
            f"stiffness = {matrix('stiffness', self.stiffness)}",
            "force = [" + ", ".join(_number(v) for v in self.force) + "]",
        ]
        if self.allow_non_symmetric:
            lines.append("allow_non_symmetric = true")
        for kind, springs in (("cubic", self.cubic), ("polynomial", self.polynomial)):
            for s in springs:
                lines.append(f"\n[[{kind}]]")
                for key in ("dof", "to", "k", "exponent"):
                    if key in s and s[key] is not None:
                        v = s[key]
                        text = _number(v) if key == "k" else str(int(v))
                        lines.append(f"{key} = {text}")
        return "\n".join(lines) + "\n"

    def _memory(self) -> Tuple[str, List[Tuple[str, int, Any, Any, Any]]]:
        """The system for the native module: the system file's text with every matrix key
        naming an in-memory matrix (`"memory:mass"`), and those matrices as
        `(name, n, rows, cols, values)` (COO, 0-based; a dense matrix's nonzeros)."""
        matrices = []
        for key in ("mass", "damping", "stiffness"):
            a = getattr(self, key)
            if a.shape[0] != a.shape[1]:
                raise ValueError(f"{key}: the matrix is {a.shape[0]} x {a.shape[1]}, not square")
            if _is_sparse(a):
                m = a.tocoo()
                rows, cols, values = m.row, m.col, m.data
            else:
                rows, cols = np.nonzero(a)
                values = a[rows, cols]
            matrices.append(
                (
                    key,
                    int(a.shape[0]),
                    np.asarray(rows, dtype=np.int64).tolist(),
                    np.asarray(cols, dtype=np.int64).tolist(),
                    np.asarray(values, dtype=float).tolist(),
                )
            )
        text = self.to_toml({key: f"memory:{key}" for key in ("mass", "damping", "stiffness")})
        return text, matrices

    def write(self, folder: str) -> str:
        """Writes the system file `system.toml` into `folder`, each scipy.sparse matrix as a
        Matrix Market file beside it (`mass.mtx`, ...); returns the system file's path."""
        files = {}
        for key in ("mass", "damping", "stiffness"):
            a = getattr(self, key)
            if _is_sparse(a):
                name = f"{key}.mtx"
                with open(os.path.join(folder, name), "w", encoding="utf-8") as f:
                    f.write(_mtx(a))
                files[key] = name
        path = os.path.join(folder, "system.toml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.to_toml(files))
        return path

    def __repr__(self) -> str:
        return (
            f"System(dofs={self.dofs}, cubic={len(self.cubic)}, "
            f"polynomial={len(self.polynomial)})"
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, System) and self.to_toml() == other.to_toml()

    __hash__ = None  # type: ignore[assignment]

"""Keyword arguments to the command-line flags the native module parses.

`harmonics=5` becomes `--harmonics 5`, `omega=(0.6, 1.5)` becomes `--omega 0.6:1.5`,
`all=True` becomes `--all`; `None` and `False` leave a flag out. Floats are written with
`repr`, which round-trips exactly, so the CLI and Python read the same numbers.
"""

from __future__ import annotations

import numbers
import os
from typing import Any, Iterable, List


def value_text(name: str, value: Any) -> str:
    """The text of one flag's value, as the CLI reads it."""
    if isinstance(value, bool):
        raise ValueError(f"--{name}: expected a value, got {value!r}")
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, (str, os.PathLike)):
        return os.fspath(value)
    if isinstance(value, (tuple, list)) or hasattr(value, "__array__"):
        items = list(value)
        if len(items) != 2:
            raise ValueError(f"--{name}: expected a pair (MIN, MAX), got {len(items)} values")
        return ":".join(value_text(name, v) for v in items)
    raise ValueError(f"--{name}: cannot pass a {type(value).__name__}")


def argv(leading: Iterable[str] = (), **flags: Any) -> List[str]:
    """The argument list of `flags` (keyword names with `_` for `-`), after `leading`."""
    out = list(leading)
    for key, value in flags.items():
        if value is None or value is False:
            continue
        name = key.rstrip("_").replace("_", "-")
        out.append(f"--{name}")
        if value is not True:
            out.append(value_text(name, value))
    return out

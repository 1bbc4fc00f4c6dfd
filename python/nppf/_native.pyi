"""The compiled binding (pyo3) over the typed library `nppf_api`: each function takes the
command's request fields as keyword arguments, runs the library on a worker thread with
the GIL released (Ctrl-C stops it), and returns the `--json` object as Python objects,
numpy arrays beside it, and the call's warnings."""

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class InputError(ValueError):
    key: str

class ComputationError(RuntimeError): ...

Series = List[Tuple[str, npt.NDArray[np.float64]]]
Warnings = List[str]
Columns = Tuple[
    List[str],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.bool_],
]

def tune(**kwargs: Any) -> Tuple[Dict[str, Any], Warnings]: ...
def export(**kwargs: Any) -> Tuple[Dict[str, Any], List[Tuple[str, str]], Warnings]: ...
def frf(
    system: Any = None, **kwargs: Any
) -> Tuple[Dict[str, Any], List[npt.NDArray[np.float64]], Warnings]: ...
def simulate(system: Any = None, **kwargs: Any) -> Tuple[Any, Series, Warnings]: ...
def design(
    **kwargs: Any,
) -> Tuple[Dict[str, Any], Union[Columns, List[Tuple[Columns, Columns]]], Warnings]: ...
def modes(
    **kwargs: Any,
) -> Tuple[
    Dict[str, Any], npt.NDArray[np.float64], List[str], npt.NDArray[np.float64], Warnings
]: ...
def optimize(**kwargs: Any) -> Tuple[Dict[str, Any], Warnings]: ...
def loci(**kwargs: Any) -> Tuple[Dict[str, Any], Warnings]: ...
def testbed(**kwargs: Any) -> Tuple[Dict[str, Any], Series, Warnings]: ...

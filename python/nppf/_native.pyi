"""The compiled binding (pyo3): each function takes a command's flags as a list of
strings, parses them with the CLI's parser, runs the library with the GIL released and
returns the `--json` object as text with numpy arrays beside it."""

from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

Series = List[Tuple[str, npt.NDArray[np.float64]]]

def tune(argv: List[str]) -> str: ...
def frf(argv: List[str], system: Optional[str] = None) -> Tuple[str, List[npt.NDArray[np.float64]]]: ...
def simulate(argv: List[str], system: Optional[str] = None) -> Tuple[str, Series]: ...
def design(
    argv: List[str],
) -> Tuple[
    str,
    List[str],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.bool_],
]: ...
Columns = Tuple[
    List[str],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.bool_],
]

def design_structure(argv: List[str]) -> Tuple[str, List[Tuple[Columns, Columns]]]: ...
def modes(
    argv: List[str],
) -> Tuple[str, npt.NDArray[np.float64], List[str], npt.NDArray[np.float64]]: ...
def optimize(argv: List[str]) -> str: ...
def loci(argv: List[str]) -> str: ...
def testbed(argv: List[str]) -> Tuple[str, Series]: ...

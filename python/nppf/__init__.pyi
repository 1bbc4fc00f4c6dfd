import os
from typing import (
    Any,
    Callable,
    Dict,
    Iterable,
    List,
    Literal,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    Union,
    overload,
)

from . import testbed as testbed
from ._results import Design as Design
from ._results import FrequencyResponse as FrequencyResponse
from ._results import Loci as Loci
from ._results import Modes as Modes
from ._results import StructureDesign as StructureDesign
from ._results import Optimum as Optimum
from ._results import Simulation as Simulation
from ._results import TestbedRun as TestbedRun
from ._system import System as System
from ._native import InputError as InputError
from ._native import ComputationError as ComputationError

class NppfWarning(UserWarning): ...

__version__: str

Range = Tuple[float, float]
PathLike = Union[str, os.PathLike[str]]
Controller = Literal["lppf", "nppf", "none"]
BetaRule = Literal["series", "exact"]

def tune(*, g: Optional[float] = ..., config: Optional[PathLike] = ...) -> Dict[str, Any]: ...
def export(
    *,
    controller: Optional[str] = ...,
    config: Optional[PathLike] = ...,
    g1: Optional[float] = ...,
    alpha_ratio: Optional[float] = ...,
    kappa_ratio: Optional[float] = ...,
    beta_rule: Optional[str] = ...,
    sample_rate: Optional[float] = ...,
) -> Dict[str, Any]: ...
def frf(
    system: Union[System, PathLike, None] = ...,
    *,
    controller: Optional[Controller] = ...,
    g: Optional[float] = ...,
    delta: Optional[float] = ...,
    beta: Optional[float] = ...,
    beta_rule: Optional[BetaRule] = ...,
    beta_ratio: Optional[float] = ...,
    mu: Optional[float] = ...,
    alpha: Optional[float] = ...,
    zeta: Optional[float] = ...,
    harmonics: Optional[int] = ...,
    omega: Optional[Range] = ...,
    output_dof: Optional[int] = ...,
    max_step: Optional[float] = ...,
    all: bool = ...,
    solver: Optional[Literal["full", "condensed", "auto"]] = ...,
    stability: Optional[Literal["auto", "hill", "monodromy"]] = ...,
) -> FrequencyResponse: ...
def simulate(
    system: Union[System, PathLike, None] = ...,
    *,
    omega: Union[float, Range],
    sweep: Optional[Literal["up", "down"]] = ...,
    step: Optional[float] = ...,
    rate: Optional[float] = ...,
    periods: Optional[int] = ...,
    max_transient: Optional[int] = ...,
    output_dof: Optional[int] = ...,
    controller: Optional[Controller] = ...,
    g: Optional[float] = ...,
    delta: Optional[float] = ...,
    beta: Optional[float] = ...,
    beta_rule: Optional[BetaRule] = ...,
    beta_ratio: Optional[float] = ...,
    mu: Optional[float] = ...,
    alpha: Optional[float] = ...,
    zeta: Optional[float] = ...,
) -> Simulation: ...
@overload
def design(
    *,
    config: Optional[PathLike] = ...,
    omega: Optional[Range] = ...,
    beta: Optional[Literal["series", "exact", "optimal", "robust"]] = ...,
    structure: None = ...,
    mode: None = ...,
) -> Design: ...
@overload
def design(
    *,
    config: None = ...,
    omega: Optional[Range] = ...,
    beta: Optional[Literal["series", "exact", "optimal", "robust"]] = ...,
    structure: PathLike,
    mode: Union[int, Sequence[int], None] = ...,
) -> StructureDesign: ...
def modes(*, structure: PathLike) -> Modes: ...
def optimize(**flags: Any) -> Optimum: ...
def loci(**flags: Any) -> Loci: ...
def maximum(**frf_flags: Any) -> Dict[str, Any]: ...
def study(
    function: Callable[..., Any],
    parameters: Iterable[Mapping[str, Any]],
    *,
    client: Any = ...,
    workers: Optional[int] = ...,
    chunk: Optional[int] = ...,
) -> List[Any]: ...

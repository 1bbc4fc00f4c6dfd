"""Parameter studies: one function mapped over many parameter sets, on a Dask cluster or
a local process pool, results in the order of the parameters.

Each call runs in the native code with the GIL released, but a single response is
sequential: a study gains by running many at once, in processes (each Dask worker, or
each pool process, computes its share). Results travel back by pickle, so any result
object of this package can be returned whole; a study of thousands of responses returns
small summaries (`maximum`, below) to keep the traffic low.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence


def _call_chunk(function: Callable[..., Any], chunk: Sequence[Mapping[str, Any]]) -> List[Any]:
    return [function(**p) for p in chunk]


def maximum(**frf_flags: Any) -> Dict[str, Any]:
    """The largest response of `nppf.frf(**frf_flags)` over its range on any branch,
    isolas included: the worst case a design must bear (the README's "the worst case is
    what to design for"), so `all=True` (the isola search) unless `all=False` is given,
    which is the explicit choice of the main branch alone (the response swept up from
    rest). The JSON's `maximum` (`omega`, `amplitude`, `at_range_end`): a small,
    picklable figure for studies of thousands of responses."""
    from . import frf

    frf_flags.setdefault("all", True)
    return dict(frf(**frf_flags).maximum)


def study(
    function: Callable[..., Any],
    parameters: Iterable[Mapping[str, Any]],
    *,
    client: Any = None,
    workers: Optional[int] = None,
    chunk: Optional[int] = None,
) -> List[Any]:
    """`[function(**p) for p in parameters]`, in parallel, in the parameters' order.

    `client`: a `dask.distributed.Client`; the parameter sets are sent in chunks of
    `chunk` (default: about four chunks per worker) as Dask tasks. Without a client, a
    local `ProcessPoolExecutor` with `workers` processes (default: every core; 1 runs in
    this process). `function` must be picklable: a module-level function, a
    `functools.partial` of one, or (with Dask, which uses cloudpickle) a function defined
    in a script or notebook. A worker's exception is raised here.
    """
    params = [dict(p) for p in parameters]
    if not params:
        return []
    if client is not None:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
    else:
        n_workers = workers if workers is not None else (os.cpu_count() or 1)
        if n_workers < 1:
            raise ValueError(f"workers: must be at least 1, got {n_workers}")
    if chunk is None:
        chunk = max(1, math.ceil(len(params) / (4 * n_workers)))
    if chunk < 1:
        raise ValueError(f"chunk: must be at least 1, got {chunk}")
    chunks = [params[i : i + chunk] for i in range(0, len(params), chunk)]
    if client is not None:
        futures = client.map(_call_chunk, [function] * len(chunks), chunks, pure=False)
        parts = client.gather(futures)
    elif n_workers == 1:
        parts = [_call_chunk(function, c) for c in chunks]
    else:
        with ProcessPoolExecutor(max_workers=n_workers) as pool:
            parts = list(pool.map(_call_chunk, [function] * len(chunks), chunks))
    return [r for part in parts for r in part]

"""Parameter studies: a Dask LocalCluster with two worker processes, and the local process
pool, give the serial run's results exactly, in the parameters' order."""

import functools

import numpy as np
import pytest

import nppf

PARAMS = [
    {"delta": d, "zeta": z, "mu": m, "harmonics": 3, "omega": (0.6, 1.6)}
    for d, z, m in [
        (0.001, 0.01, 1.0),
        (0.003, 0.012, 0.98),
        (0.002, 0.008, 1.02),
        (0.004, 0.01, 1.01),
        (0.0025, 0.015, 0.99),
        (0.0015, 0.009, 1.03),
    ]
]


def test_serial_study_is_the_plain_loop():
    serial = nppf.study(nppf.maximum, PARAMS, workers=1)
    assert serial == [dict(nppf.frf(**p, all=True).maximum) for p in PARAMS]
    assert nppf.study(nppf.maximum, []) == []
    with pytest.raises(ValueError, match="workers"):
        nppf.study(nppf.maximum, PARAMS, workers=0)


def test_maximum_is_the_worst_case_isolas_included():
    # At delta = 0.0035 the NPPF of g = 0.05 has an isola far above its main branch
    # (issue 22: 25.0 against 5.97); from rest is the explicit all=False.
    flags = {"controller": "nppf", "g": 0.05, "delta": 0.0035, "omega": (0.6, 2.5)}
    worst = nppf.maximum(**flags)
    from_rest = nppf.maximum(**flags, all=False)
    r = nppf.frf(**flags, all=True)
    assert worst == dict(r.maximum)
    isolas = [b["id"] for b in r.branches if b["isola"]]
    assert isolas, "no isola found"
    top = r.amplitude[np.isin(r.branch, isolas)].max()
    assert worst["amplitude"] >= top > 3 * from_rest["amplitude"]


def test_process_pool_equals_serial():
    serial = nppf.study(nppf.maximum, PARAMS, workers=1)
    assert nppf.study(nppf.maximum, PARAMS, workers=2, chunk=2) == serial


def test_dask_local_cluster_equals_serial():
    distributed = pytest.importorskip("distributed")
    serial = nppf.study(nppf.maximum, PARAMS, workers=1)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        assert nppf.study(nppf.maximum, PARAMS, client=client) == serial
        # Whole result objects travel back by pickle too.
        frfs = nppf.study(functools.partial(nppf.frf, controller="lppf"), PARAMS[:2], client=client, chunk=1)
        assert [r.to_dict() for r in frfs] == [nppf.frf(controller="lppf", **p).to_dict() for p in PARAMS[:2]]
        # A worker's error arrives here as the ValueError it is.
        with pytest.raises(ValueError, match="--delta"):
            nppf.study(nppf.maximum, [{"delta": -1.0}], client=client)

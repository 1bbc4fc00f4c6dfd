"""Monte Carlo robust design of the NPPF: which cubic coefficient β keeps the largest
response low when the structure is not what the design assumed?

Uncertain: the normalised nonlinearity δ (the excitation level and k3, eq. 4), the
primary's damping ratio ζ, and the controller's frequency mistuning (ω_f = μ ω_1 with μ
off its optimum 1, eq. 11). For each candidate β (eq. 37's value times a factor) the same
random sample of (δ, ζ, μ) is solved by harmonic balance (`nppf.frf`), and the largest
response over the range is kept. The β with the lowest 95th percentile is the robust
choice.

    python examples/python/robust_design.py                    # 1000 samples, local Dask cluster
    python examples/python/robust_design.py --samples 200 --workers 2 --pool
    python examples/python/robust_design.py --scheduler tcp://host:8786   # an existing cluster

Every response is independent: the study runs on a `dask.distributed` cluster (a
`LocalCluster` of `--workers` processes unless `--scheduler` names one) or, with
`--pool` or without Dask installed, on a local process pool. `--check` reruns the study
serially and asserts identical results. `--plot FILE` draws the distributions,
`--pickle FILE` saves the study.
"""

from __future__ import annotations

import argparse
import pickle
import time

import numpy as np

import nppf

G = 0.05  # the controller's normalised gain (Table 1)
BETA_FACTORS = (0.5, 1.0, 2.0)  # candidate β as multiples of eq. (37)'s


def sample(n: int, seed: int = 1) -> list:
    """n random structures: δ uniform in [0.0005, 0.004], ζ lognormal around 0.01 (±30 %),
    μ normal around 1 (1 % mistuning, one standard deviation)."""
    rng = np.random.default_rng(seed)
    delta = rng.uniform(0.0005, 0.004, n)
    zeta = 0.01 * np.exp(rng.normal(0.0, 0.3, n))
    mu = rng.normal(1.0, 0.01, n)
    return [
        {"delta": float(d), "zeta": float(z), "mu": float(m)} for d, z, m in zip(delta, zeta, mu)
    ]


def parameters(structures: list, beta: float, harmonics: int) -> list:
    """The frf flags of every structure with the controller of coefficient `beta`."""
    return [
        dict(s, g=G, beta=beta, harmonics=harmonics, omega=(0.6, 2.0)) for s in structures
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--harmonics", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler", help="address of a running Dask scheduler")
    ap.add_argument("--pool", action="store_true", help="a local process pool, no Dask")
    ap.add_argument("--check", action="store_true", help="rerun serially and compare")
    ap.add_argument("--plot", help="draw the distributions to this file")
    ap.add_argument("--pickle", help="save the study to this file")
    args = ap.parse_args()

    beta_opt = nppf.tune(g=G)["normalised"]["beta_opt_series"]
    structures = sample(args.samples)
    studies = {f: parameters(structures, f * beta_opt, args.harmonics) for f in BETA_FACTORS}
    flat = [p for f in BETA_FACTORS for p in studies[f]]

    client = cluster = None
    if not args.pool:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            print("dask.distributed is not installed: a local process pool")
        else:
            if args.scheduler:
                client = Client(args.scheduler)
            else:
                cluster = LocalCluster(
                    n_workers=args.workers, threads_per_worker=1, processes=True,
                    dashboard_address=None,
                )
                client = Client(cluster)
    start = time.perf_counter()
    try:
        results = nppf.study(nppf.maximum, flat, client=client, workers=args.workers)
        workers = len(client.scheduler_info()["workers"]) if client else args.workers
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    seconds = time.perf_counter() - start
    print(
        f"{len(flat)} responses in {seconds:.1f} s on {workers} worker(s): "
        f"{len(flat) / seconds:.1f} responses/s, {len(flat) / seconds / workers:.1f} per worker"
    )

    peaks = {}
    for i, f in enumerate(BETA_FACTORS):
        part = results[i * args.samples : (i + 1) * args.samples]
        peaks[f] = np.array([r["amplitude"] for r in part])
        beyond = sum(r["at_range_end"] for r in part)
        print(
            f"beta = {f:>4} x eq. (37) = {f * beta_opt:.4f}: max |y1| mean {peaks[f].mean():.3f}, "
            f"95th percentile {np.percentile(peaks[f], 95):.3f}, worst {peaks[f].max():.3f}"
            + (f" ({beyond} at the range's end)" if beyond else "")
        )
    best = min(BETA_FACTORS, key=lambda f: np.percentile(peaks[f], 95))
    print(f"robust choice: beta = {best} x eq. (37) = {best * beta_opt:.4f}")

    if args.check:
        serial = nppf.study(nppf.maximum, flat, workers=1)
        assert serial == results, "the distributed study differs from the serial one"
        print("serial rerun: identical")
    if args.pickle:
        with open(args.pickle, "wb") as f:
            pickle.dump({"structures": structures, "beta_opt": beta_opt, "results": results}, f)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots()
        for f in BETA_FACTORS:
            ax.hist(peaks[f], bins=40, histtype="step", label=f"β = {f} × eq. (37)")
        ax.set_xlabel("largest |y1| over Ω")
        ax.set_ylabel("structures")
        ax.legend()
        fig.savefig(args.plot)


if __name__ == "__main__":
    main()

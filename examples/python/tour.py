"""A notebook-style tour: an FRF, a design and a small Dask-distributed Monte Carlo study,
each computed, plotted and pickled. Run it as a script or paste the cells into Jupyter:

    pip install ./python matplotlib dask distributed
    python examples/python/tour.py OUTDIR
"""

import pathlib
import pickle
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import nppf  # noqa: E402



def main() -> None:
    # Dask starts its worker processes by re-importing this file: the work runs under
    # the main guard (in Jupyter, run the cells as they are).
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "tour")
    out.mkdir(parents=True, exist_ok=True)

    # %% The NPPF of Figure 4(b), with its isolas, and the same structure as a general System.
    r = nppf.frf(controller="nppf", g=0.05, delta=0.003, omega=(0.6, 1.5), all=True)
    print(r)
    print("peaks:", [(round(p["omega"], 4), round(p["amplitude"], 3)) for p in r.peaks])
    r.plot().figure.savefig(out / "frf.png")
    duffing = nppf.System(
        mass=np.eye(1), damping=[[0.02]], stiffness=[[1.0]], force=[1.0], cubic=[{"dof": 0, "k": 0.003}]
    )
    nppf.frf(duffing, omega=(0.6, 1.5)).plot().figure.savefig(out / "duffing.png")

    # %% The design of Table 1's test bed: LPPF and NPPF against no control.
    d = nppf.design()
    print("largest equal-peak level, NPPF:", d.nppf["largest_equal_peak_force_n"], "N")
    d.plot(controller="nppf").figure.savefig(out / "design_nppf.png")

    # %% A small Monte Carlo over δ, ζ and ω_f mistuning on a local Dask cluster.
    from distributed import Client, LocalCluster

    rng = np.random.default_rng(0)
    params = [
        {"delta": float(dl), "zeta": float(z), "mu": float(m), "harmonics": 3, "omega": (0.6, 2.0)}
        for dl, z, m in zip(rng.uniform(5e-4, 4e-3, 40), 0.01 * np.exp(rng.normal(0, 0.3, 40)), rng.normal(1, 0.01, 40))
    ]
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster) as client:
        study = nppf.study(nppf.maximum, params, client=client)
    peaks = np.array([s["amplitude"] for s in study])
    print(f"Monte Carlo: max |y1| median {np.median(peaks):.3f}, 95th percentile {np.percentile(peaks, 95):.3f}")
    fig, ax = plt.subplots()
    ax.hist(peaks, bins=15)
    ax.set_xlabel("largest |y1|")
    fig.savefig(out / "monte_carlo.png")

    # %% Everything pickles.
    with open(out / "tour.pkl", "wb") as f:
        pickle.dump({"frf": r, "design": d, "system": duffing, "study": study}, f)
    with open(out / "tour.pkl", "rb") as f:
        back = pickle.load(f)
    assert back["frf"].to_dict() == r.to_dict() and back["study"] == study
    print("written to", out)


if __name__ == "__main__":
    main()

"""The rheology of the steady uniform shear flow: a*, eta* and the normal stresses against alpha (d = 2, 3),
measured by ``jaxdsmc.shear.steady`` beside Grad's approximation (``jaxdsmc.theory.usf_grad``).

Each point is one run at the ``jaxdsmc shear`` defaults (N = 1000, 8 replicas, t = 100). The results are
saved after each point (benchmarks/results/usf_rheology.json), so an interrupted sweep keeps what it did;
the figure is docs/usf_rheology.png.

    python benchmarks/validation/usf_rheology.py               # 2 x 5 points, about 4 minutes on the 2-core machine
    python benchmarks/validation/usf_rheology.py --plot-only   # the figure again from the saved JSON

Cited by: docs/shear.md, "The steady uniform shear flow".
Stored results: benchmarks/results/usf_rheology.json, docs/usf_rheology.png.
Run time: about 4 min.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import json  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, shear, theory  # noqa: E402

# isort: on

BENCHMARKS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(BENCHMARKS, "results", "usf_rheology.json")
FIGURE = os.path.join(os.path.dirname(BENCHMARKS), "docs", "usf_rheology.png")
ALPHAS = (0.9, 0.8, 0.7, 0.6, 0.5)
KEYS = ("a_star", "eta_star", "Pxx_star", "Pyy_star", "zeta_star", "temperature", "transient")


def measure(particles: int, replicas: int, time: float) -> list[dict]:
    rows = []
    for dim in (2, 3):
        for alpha in ALPHAS:
            scene = jd.Scene(particles=particles, replicas=replicas, dim=dim)
            r = shear.steady(scene, alpha, time=time, progress=False)
            row = {"dim": dim, "alpha": alpha, "energy_balance": r["energy_balance"], "wall_time_s": r["wall_time_s"]}
            row |= {k: r[k] for k in KEYS} | {f"{k}_err": r.get(f"{k}_err") for k in KEYS if f"{k}_err" in r}
            if dim == 3:
                row |= {"Pzz_star": r["Pzz_star"], "Pzz_star_err": r["Pzz_star_err"]}
            rows.append(row)
            print(
                f"d={dim} alpha={alpha}: a*={r['a_star']:.4f}({r['a_star_err']:.4f}) "
                f"eta*={r['eta_star']:.4f}({r['eta_star_err']:.4f}) balance={r['energy_balance']['value']:.2e}"
                f"({r['energy_balance']['err']:.1e}) {r['wall_time_s']:.0f} s",
                flush=True,
            )
            _io.write_json(OUT, {"particles": particles, "replicas": replicas, "time": time, "points": rows})
    return rows


def plot(rows: list[dict]) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    curve = np.linspace(0.4, 1.0, 61)
    for dim, color in ((2, "C0"), (3, "C3")):
        pts = [r for r in rows if r["dim"] == dim]
        al = np.array([r["alpha"] for r in pts])
        grad = {k: np.asarray(v) for k, v in theory.usf_grad(curve, dim).items()}
        for ax, key, label in ((axes[0], "a_star", "a*"), (axes[1], "eta_star", "eta*")):
            y, e = np.array([r[key] for r in pts]), np.array([r[f"{key}_err"] for r in pts])
            ax.errorbar(al, y, e, fmt="o", color=color, label=f"DSMC d={dim}")
            ax.plot(curve, grad[key], "--", color=color, label=f"Grad d={dim}")
            ax.set_ylabel(label)
        for key, marker in (("Pxx_star", "o"), ("Pyy_star", "s")):
            y, e = np.array([r[key] for r in pts]), np.array([r[f"{key}_err"] for r in pts])
            axes[2].errorbar(al, y, e, fmt=marker, color=color, label=f"{key[:3]}* d={dim}")
            axes[2].plot(curve, grad[key], "--", color=color)
    axes[2].set_ylabel("normal stresses P*")
    for ax in axes:
        ax.set_xlabel("alpha")
        ax.legend(fontsize=7)
    fig.suptitle("steady uniform shear flow: DSMC (N = 1000, 8 replicas) and Grad's approximation (dashed)")
    fig.tight_layout()
    _io.write_with(FIGURE, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--time", type=float, default=100.0)
    args = ap.parse_args()
    if args.plot_only:
        with open(OUT) as f:
            rows = json.load(f)["points"]
    else:
        rows = measure(args.particles, args.replicas, args.time)
    plot(rows)
    print(f"figure: {FIGURE}")


if __name__ == "__main__":
    main()

"""Where to cut the kappa* integrand exp(+omega0 t) G_kappa(t), and how to treat its tail.

Runs ``jaxdsmc.experiments.transport`` at a few alphas and plots, per alpha, the integrand (log scale, with
the exponential fitted on the early window and the first-Sonine one) and the running integral
K nu0 v0 Integral_0^t_c (no tail) against the cut-off t_c, with its jackknife error band, the exponential-fit
kappa* and the direct integral (cut at ``jaxdsmc.transport.CUTOFF`` / (lambda - omega0) plus the fitted tail).

    python benchmarks/validation/heat_cutoff.py --out docs/heat_cutoff.png --json benchmarks/results/heat_cutoff.json
    python benchmarks/validation/heat_cutoff.py --from benchmarks/results/heat_cutoff.json --out docs/heat_cutoff.png

Cited by: docs/validation.md, "Where to cut the integrand".
Stored results: benchmarks/results/heat_cutoff.json, docs/heat_cutoff.png.
Run time: about 10 min (the stored run: 572 s of simulation); --from replots in seconds.
"""

from __future__ import annotations

import argparse
import json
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
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from jaxdsmc import _io, experiments  # noqa: E402
from jaxdsmc.correlations import HEAT, SHEAR, FluxCorrelation  # noqa: E402

# isort: on

KEEP = (
    "alpha", "dim", "particles", "replicas", "time", "seed", "omega0", "v0", "wall_time_s",
    "kappa_star_fit", "kappa_star_fit_err", "kappa_star", "kappa_star_err", "lambda_kappa", "lambda_kappa_err",
    "lambda_kappa_sonine", "heat_fit_window", "heat_cutoff", "g_kappa_0_fit", "kappa_star_sonine",
    "kappa_star_modified_sonine", "times", "g_kappa", "g_kappa_err", "kappa_running", "kappa_running_err",
    "mu_star_fit", "mu_star_fit_err", "mu_star", "mu_star_err",
)  # fmt: skip


def plot(results: list[dict], path: str) -> None:
    fig, axes = plt.subplots(2, len(results), figsize=(4.2 * len(results), 7.0), squeeze=False)
    for col, r in enumerate(results):
        t = np.asarray(r["times"])
        grow = np.exp(r["omega0"] * t)
        f, e = np.asarray(r["g_kappa"]) * grow, np.asarray(r["g_kappa_err"]) * grow
        ax = axes[0, col]
        ok = f > 0
        ax.errorbar(t[ok], f[ok], e[ok], fmt=".", ms=2, lw=0.5, label=r"$e^{\omega_0 t} G_\kappa(t)$")
        lam = r["lambda_kappa"] * r["v0"]
        ax.plot(t, r["g_kappa_0_fit"] * np.exp(-(lam - r["omega0"]) * t), "-", lw=1, label="fit (early window)")
        lam_s = r["lambda_kappa_sonine"] * r["v0"]
        ax.plot(t, f[0] * np.exp(-(lam_s - r["omega0"]) * t), ":", color="k", lw=1, label="first Sonine rate")
        ax.axvline(r["heat_fit_window"], color="gray", lw=0.6, ls="--")
        ax.axvline(r["heat_cutoff"], color="C3", lw=0.8, ls="--", label="cut-off")
        ax.set_yscale("log")  # points <= 0 (noise beyond the cut-off) are not shown
        ax.set_ylim(1e-3, 2 * f[0])
        ax.set_title(rf"$\alpha$ = {r['alpha']:g}, d = {r['dim']}, N = {r['particles']}, R = {r['replicas']}")
        ax.set_xlabel("t")
        ax.legend(frameon=False, fontsize=7)
        ax = axes[1, col]
        run, run_e = np.asarray(r["kappa_running"]), np.asarray(r["kappa_running_err"])
        ax.plot(t, run, "-", lw=1, label="running integral (no tail)")
        ax.fill_between(t, run - run_e, run + run_e, alpha=0.3)
        ax.axhspan(
            r["kappa_star_fit"] - r["kappa_star_fit_err"],
            r["kappa_star_fit"] + r["kappa_star_fit_err"],
            color="C1",
            alpha=0.3,
        )
        ax.axhline(r["kappa_star_fit"], color="C1", lw=1, label="exponential fit")
        ax.errorbar(
            [r["heat_cutoff"]], [r["kappa_star"]], [r["kappa_star_err"]], fmt="s", color="C3",
            capsize=3, label="direct (cut-off + tail)",
        )  # fmt: skip
        ax.axhline(r["kappa_star_sonine"], color="k", lw=0.8, ls="-", label="Sonine")
        ax.axhline(r["kappa_star_modified_sonine"], color="gray", lw=0.8, ls="--", label="modified Sonine")
        ax.set_xlabel(r"cut-off $t_c$")
        ax.set_ylabel(r"$\kappa^*$")
        ax.legend(frameon=False, fontsize=7)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--alphas", default="0.9,0.6,0.3")
    p.add_argument("--dim", type=int, default=2)
    p.add_argument("--particles", type=int, default=1000)
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--time", type=float, default=1500.0)
    p.add_argument("--seed", type=int, default=11)
    p.add_argument("--lags", type=int, default=240, help="lags of 0.05 (the transport default is shorter)")
    p.add_argument("--from", dest="source", default=None, help="plot saved results instead of running")
    p.add_argument("--json", default=None)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    if a.source:
        with open(a.source) as fh:
            results = json.load(fh)
    else:
        scene = jd.Scene(dim=a.dim, particles=a.particles, replicas=a.replicas)
        alphas = np.array([float(x) for x in a.alphas.split(",")])
        corr = experiments.sized_correlation(scene, FluxCorrelation(fluxes=(SHEAR, HEAT), lags=a.lags))
        out = experiments.transport(scene, alphas, time=a.time, seed=a.seed, progress=False, correlation=corr)
        results = [{k: r[k] for k in KEEP} for r in out]
        if a.json:
            _io.write_json(a.json, results)
    plot(results, a.out)


if __name__ == "__main__":
    main()

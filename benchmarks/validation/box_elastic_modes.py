"""The elastic gas's hydrodynamic modes in the box: eta* from the decay of the transverse-momentum mode and kappa*
from the heat mode at k = 2 pi / L, against the Chapman-Enskog values (docs/box.md, "Elastic hydrodynamics").

Measures: for each slab length L (the modes along its long axis x), the decay rates of the transverse and heat
autocorrelations (jaxdsmc.modes.elastic_transport, jackknife errors over the replicas) and the eta*, kappa* they
imply.

    python benchmarks/validation/box_elastic_modes.py [--dim 2] [--lengths 6,8] [--width 1] [--per-cell 8] \
        [--replicas 8] [--time 400] [--out benchmarks/results/box_elastic_modes.json]

Cited by: docs/box.md, "Elastic hydrodynamics".
Stored results: benchmarks/results/box_elastic_modes.json.
Run time: about 10 min per length.
"""

import argparse
import json
import os
import platform
import time

import jaxdsmc as jd

jd.configure()

import jax  # noqa: E402

from jaxdsmc import geometry, modes  # noqa: E402
from jaxdsmc._io import write_json  # noqa: E402

EXACT = {2: (1.021971, 1.029724), 3: (1.016034, 1.025218)}  # eta*, kappa* (docs/validation.md, elastic checks)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dim", type=int, default=2, choices=(2, 3))
    p.add_argument("--lengths", default="6,8")
    p.add_argument("--width", type=float, default=1.0)
    p.add_argument("--per-cell", type=float, default=8.0)
    p.add_argument("--replicas", type=int, default=8)
    p.add_argument("--time", type=float, default=400.0)
    p.add_argument("--transient", type=float, default=10.0)
    p.add_argument("--lags", type=int, default=60)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="benchmarks/results/box_elastic_modes.json")
    a = p.parse_args()
    rows = []
    for length in (float(x) for x in a.lengths.split(",")):
        sides = (length,) + (a.width,) * (a.dim - 1)
        box = jd.Box(sides=sides).resolve(a.dim)
        n = max(2, round(a.per_cell * box.n_cells))
        scene = jd.Scene(
            dim=a.dim,
            particles=n,
            replicas=a.replicas,
            box=box,
            observables=(jd.StationaryAverages(blocks=10), jd.Modes(lags=a.lags)),
        )
        start = time.perf_counter()
        run = jd.simulate(scene, jd.Params(alpha=1.0), time=a.time, seed=a.seed, window=(a.transient, a.time))
        wall = time.perf_counter() - start
        fit = modes.elastic_transport(run)
        disc = box.discretisation(a.dim)
        row = {
            "length": length,
            "sides": list(sides),
            "particles": n,
            "cells": list(box.cells),
            "k_lambda": fit.k * geometry.mean_free_path(a.dim),
            "cell_over_lambda": list(disc.cell_over_lambda),
            "dt_over_tau": disc.dt_over_tau,
            "predicted_eta_error": disc.viscosity_error,
            "predicted_kappa_error": disc.conductivity_error,
            "eta_star": list(fit.eta_star),
            "kappa_star": list(fit.kappa_star),
            "sound_speed": list(fit.sound_speed),
            "sound_speed_exact": (1 + 2 / a.dim) ** 0.5 * 0.5**0.5,
            "transverse_fit": [fit.transverse.t_min, fit.transverse.t_max],
            "heat_fit": [fit.heat.t_min, fit.heat.t_max],
            "wall_s": wall,
        }
        eta, kappa = EXACT[a.dim]
        print(
            f"L = {length:g}: k lambda = {row['k_lambda']:.3f}, eta* = {fit.eta_star[0]:.4f} +- {fit.eta_star[1]:.4f} "
            f"(CE {eta}), kappa* = {fit.kappa_star[0]:.4f} +- {fit.kappa_star[1]:.4f} (CE {kappa}), "
            f"c_s = {fit.sound_speed[0]:.4f} +- {fit.sound_speed[1]:.4f} (exact {row['sound_speed_exact']:.4f}), "
            f"{wall:.0f} s",
            flush=True,
        )
        rows.append(row)
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}",
        "settings": vars(a),
        "exact": {"eta_star": EXACT[a.dim][0], "kappa_star": EXACT[a.dim][1]},
        "rows": rows,
        "note": "eta* and kappa* at finite k and at the default discretisation; not extrapolated",
    }
    write_json(a.out, out)
    print(json.dumps({"written": a.out}))


if __name__ == "__main__":
    main()

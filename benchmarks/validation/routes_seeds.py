"""The shear response against the paper's Green-Kubo J' near the elastic limit, at more alphas and seeds than
the routes table (docs/shear.md, "Verdict"): is the table's disagreement at alpha = 0.9 (seed 0) a property of
alpha = 0.9 or of that run?

Each (alpha, seed) runs the table's two runs with its settings (``jaxdsmc.routes``: d = 2, N = 2000, 16
replicas per batch, 1% target; the response by ``response.navier_stokes``, J' by ``experiments.viscosity``
with t <= 3000), cached in benchmarks/results/routes_seeds/points/ like the table's, and prints and saves
(routes_seeds.json) eta* by both with the difference and its standard error.

    python benchmarks/validation/routes_seeds.py     # alpha = 0.95, 0.85, 0.7 (seed 0) and 0.9 (seeds 1, 2, 3): ~20 min

Cited by: docs/shear.md, "Verdict".
Stored results: benchmarks/results/routes_seeds/.
Run time: about 20 min.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
from jaxdsmc import _io, experiments, response, routes  # noqa: E402
from jaxdsmc.results import NavierStokesResult, ViscosityResult  # noqa: E402
from jaxdsmc.scene import Scene  # noqa: E402

# isort: on

POINTS = ((0.95, 0), (0.85, 0), (0.7, 0), (0.9, 1), (0.9, 2), (0.9, 3))
OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "routes_seeds")


def main() -> list[dict]:
    n, reps, target = 2000, 16, 0.01
    scene = Scene(dim=2, particles=n, replicas=reps)
    rows = []
    for alpha, seed in POINTS:
        common = {"dim": 2, "alpha": alpha, "particles": n, "replicas": reps, "seed": seed}
        tag = f"d2-a{alpha:g}" + (f"-s{seed}" if seed else "")
        gk = routes._cached(
            OUT,
            f"gk-{tag}",
            common | {"target_error": target, "time": routes.GREEN_KUBO_TIME},
            ViscosityResult,
            lambda a=alpha, s=seed: experiments.viscosity(
                scene, a, time=routes.GREEN_KUBO_TIME, target_error=target, seed=s, progress=False
            )[0],
        )
        ns = routes._cached(
            OUT,
            f"response-{tag}",
            common | {"target_error": target, "batch_seeds": "rng.sub_seed"},  # not the seeds seed + k of before
            NavierStokesResult,
            lambda a=alpha, s=seed: response.navier_stokes(scene, a, target_error=target, seed=s, progress=False),
        )
        diff = ns["eta_star"] - gk["eta_star"]
        err = math.hypot(ns["eta_star_err"], gk["eta_star_err"])
        row = {
            "alpha": alpha,
            "seed": seed,
            "response": ns["eta_star"],
            "response_err": ns["eta_star_err"],
            "gk_direct": gk["eta_star"],
            "gk_direct_err": gk["eta_star_err"],
            "gk_fit": gk["eta_star_fit"],
            "gk_fit_err": gk["eta_star_fit_err"],
            "response_minus_gk_direct": diff,
            "response_minus_gk_direct_err": err,
            "j2_0": gk["j2_0"],
            "j2_0_err": gk["j2_0_err"],
        }
        rows.append(row)
        print(
            f"alpha {alpha:g} seed {seed}: response {row['response']:.4f}({row['response_err']:.4f})  "
            f"J' {row['gk_direct']:.4f}({row['gk_direct_err']:.4f}) fit {row['gk_fit']:.4f}({row['gk_fit_err']:.4f})"
            f"  difference {diff:+.4f}({err:.4f}) = {diff / err:+.1f} standard errors",
            flush=True,
        )
        _io.write_json(os.path.join(OUT, "routes_seeds.json"), rows)
    return rows


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    main()

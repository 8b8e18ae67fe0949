"""Issue 16, a lever measured: what taking the Green-Kubo time origins half as often costs in statistics.

The viscosity scene takes one time origin per fold (``scene.steps_per_fold`` steps), and at N = 2000 its fold
work is comparable with the collisions' (docs/performance.md, "What the Green-Kubo bookkeeping costs"). This
runs ``experiments.viscosity`` at alpha = 0.6 (or ``--alpha``; d = 2, N = 500, 16 replicas, t = 3000) for eight
seeds (or ``--seeds``) with 20 and with 40 steps per fold, and prints the mean eta*, its scatter over the
seeds and the rms reported error: if the origins' density mattered, the errors at 40 would be larger.

    python benchmarks/design/origin_spacing.py [--alpha 0.6] [--seeds 8]   # about 6 minutes for 8 seeds
    # benchmarks/results/origin_spacing.json (origin_spacing_a0.2.json for --alpha 0.2, _s24 for --seeds 24)

Cited by: docs/performance.md, "What the Green-Kubo bookkeeping costs".
Decided: time origins every 40 steps instead of 20 cost no statistics (no shift of eta* at the 0.25% level), so the
fold interval may be chosen for speed alone.
Stored results: benchmarks/results/origin_spacing.json, benchmarks/results/origin_spacing_a0.2.json,
benchmarks/results/origin_spacing_a0.2_s24.json.
Run time: about 6 min for 8 seeds.
"""

from __future__ import annotations

import argparse
import os

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import numpy as np  # noqa: E402
from jaxdsmc import _io, experiments  # noqa: E402

# isort: on

TIME = 3000.0


def main(alpha: float, seeds: int = 8) -> dict:
    out = {}
    for spf in (20, 40):
        scene = jd.Scene(particles=500, replicas=16, steps_per_fold=spf)
        runs = [experiments.viscosity(scene, alpha, time=TIME, seed=s, progress=False)[0] for s in range(seeds)]
        eta = np.array([r["eta_star"] for r in runs])
        err = np.array([r["eta_star_err"] for r in runs])
        out[str(spf)] = {
            "eta_star": eta.tolist(),
            "eta_star_err": err.tolist(),
            "mean": float(eta.mean()),
            "scatter": float(eta.std(ddof=1)),
            "rms_error": float(np.sqrt(np.mean(err**2))),
        }
        print(
            f"steps per fold {spf}: "
            + "  ".join(f"{k} {v:.4f}" for k, v in out[str(spf)].items() if k != "eta_star" and k != "eta_star_err")
        )
    name = "origin_spacing.json" if alpha == 0.6 else f"origin_spacing_a{alpha:g}.json"
    name = name if seeds == 8 else name.replace(".json", f"_s{seeds}.json")
    _io.write_json(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", name), out)
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--alpha", type=float, default=0.6)
    parser.add_argument("--seeds", type=int, default=8)
    args = parser.parse_args()
    main(args.alpha, args.seeds)

"""The viscosity scene's collision rate at 20 and 40 steps per fold, side by side in one process.

The correlations' work (time origins, lag points, the update of C) is per fold, so longer folds cost less per
collision (docs/performance.md, "What the Green-Kubo bookkeeping costs"). N = 2000, 16 replicas, alpha = 0.6,
float32, after compilation; the two in turn, ``--rounds`` times, at run lengths t = 200 and 600.

    python benchmarks/design/fold_interval.py [--rounds 4] [--json benchmarks/results/fold_interval.json]   # ~3 min

Cited by: docs/performance.md, "What the Green-Kubo bookkeeping costs".
Decided: the default of N / K steps per fold stayed (2026-12-23): at real run lengths 40 steps per fold gave no gain
beyond the machine's scatter.
Stored results: benchmarks/results/fold_interval.json.
Run time: about 3 min.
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

PARAMS = dict(alpha=np.array([0.6]), omega0=np.array([float(jd.theory.zeta0(0.6)) / 2]))
FOLDS, TIMES = (20, 40), (200.0, 600.0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument(
        "--json", default=os.path.join(os.path.dirname(os.path.dirname(__file__)), "results", "fold_interval.json")
    )
    args = ap.parse_args()
    scenes = {f: experiments.viscosity_scene(jd.Scene(particles=2000, replicas=16, steps_per_fold=f)) for f in FOLDS}
    for scene in scenes.values():
        jd.simulate(scene, jd.Params(**PARAMS), time=0.5, progress=False)  # compile
    rates = {f"t={t:g} folds={f}": [] for t in TIMES for f in FOLDS}
    for _ in range(args.rounds):
        for t in TIMES:
            for f, scene in scenes.items():
                run = jd.simulate(scene, jd.Params(**PARAMS), time=t, progress=False)
                collisions = float(np.sum(run.states.collisions))
                rates[f"t={t:g} folds={f}"].append(collisions / (run.wall_time - run.compile_time))
    ratios = {
        f"t={t:g}": (np.array(rates[f"t={t:g} folds=40"]) / np.array(rates[f"t={t:g} folds=20"])).tolist()
        for t in TIMES
    }
    for key, r in ratios.items():
        print(f"{key}: 40 / 20 steps per fold, rate ratios {np.round(r, 3)}, median {np.median(r):.3f}", flush=True)
    _io.write_json(args.json, {"collisions_per_s": rates, "ratio_40_over_20": ratios})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

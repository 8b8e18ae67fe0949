"""Is the fixed cost of a step's operations what limits the engine? Collision rates of the plain steady
engine and of the viscosity scene at several candidate slots per step K, in one process, the scenes in turn.

If a step's fixed cost (its kernels' launch, about a microsecond each on XLA:CPU) dominated, fewer, larger
steps would be faster in proportion; if the work per candidate slot dominates, K changes little until the
deferrals (which grow as K^2 / N) cost. N = 2000, 16 replicas, alpha = 0.6, float32, t = 200 per run after
compilation, three rounds, medians (docs/performance.md, "A tighter majorant: why the engine keeps the global one").

    python benchmarks/design/slots_per_step.py      # about 3 minutes; benchmarks/results/slots_per_step.json

Cited by: docs/performance.md, "The speed classes in a serial loop".
Decided: K = N/20 candidate slots per step stays the default: a step's fixed cost is a minor part of its time, so
fewer candidates per collision (a tighter majorant) remain the lever.
Stored results: benchmarks/results/slots_per_step.json.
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

SLOTS = (50, 100, 200, 400)  # the default at N = 2000 is 100
PARAMS = dict(alpha=np.array([0.6]), omega0=np.array([float(jd.theory.zeta0(0.6)) / 2]))


def rate(scene, time: float = 200.0) -> tuple[float, float]:
    run = jd.simulate(scene, jd.Params(**PARAMS), time=time, progress=False, chunks=2)
    collisions = float(np.sum(run.states.collisions))
    return collisions / (run.wall_time - run.compile_time), collisions / float(np.sum(run.states.candidates))


def main() -> None:
    scenes = {}
    for k in SLOTS:
        base = jd.Scene(particles=2000, replicas=16, pairs=k)
        scenes[f"plain K={k}"] = base.replace(streaming=True)
        scenes[f"viscosity K={k}"] = experiments.viscosity_scene(base)
    for scene in scenes.values():
        jd.simulate(scene, jd.Params(**PARAMS), time=0.5, progress=False)  # compile
    rates = {name: [] for name in scenes}
    acceptance = {}
    for _ in range(3):
        for name, scene in scenes.items():
            r, acceptance[name] = rate(scene)
            rates[name].append(r)
    out = {
        name: {"collisions_per_s": v, "median": float(np.median(v)), "acceptance": acceptance[name]}
        for name, v in rates.items()
    }
    for name, row in out.items():
        print(f"{name:18s} {row['median']:.3e} collisions/s  acceptance {row['acceptance']:.3f}", flush=True)
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "slots_per_step.json")
    _io.write_json(path, {"particles": 2000, "replicas": 16, "alpha": 0.6, "rows": out})


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    main()

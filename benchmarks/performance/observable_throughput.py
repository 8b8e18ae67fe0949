"""Collision throughput of the Green-Kubo scenes after compilation, beside the plain engine they run on: the
plain steady representation (no observable), the same with the stationary averages, with the shear-flux
correlations alone, the viscosity scene (both) and the transport scene (shear and heat fluxes). The scenes
run in turn, ``--repeats`` times; the ratios of the medians to "plain" are what the observables cost.

    python benchmarks/performance/observable_throughput.py [--steps-per-fold 20] > out.json   # about 3 minutes

Before/after comparisons of two trees: run it on each alternately (``PYTHONPATH=<tree>``, ``--label``); the
rates of repeated runs vary by about 15% on a shared machine.

Cited by: docs/performance.md, "What the Green-Kubo bookkeeping costs", and docs/performance.md, "Heat-flux
correlations".
Stored results: benchmarks/results/observable_throughput/.
Run time: about 3 min.
"""

from __future__ import annotations

import argparse
import json
import sys

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import numpy as np  # noqa: E402
from jaxdsmc import experiments  # noqa: E402
from jaxdsmc.correlations import FluxCorrelation  # noqa: E402

# isort: on


def rate(scene, time: float) -> float:
    params = jd.Params(alpha=np.array([0.6]), omega0=np.array([float(jd.theory.zeta0(0.6)) / 2]))
    jd.simulate(scene, params, time=0.5, progress=False)  # compile
    run = jd.simulate(scene, params, time=time, progress=False, chunks=4)
    return float(np.sum(run.states.collisions)) / (run.wall_time - run.compile_time)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--label", default="")
    p.add_argument("--time", type=float, default=100.0)
    p.add_argument("--particles", type=int, default=2000)
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--steps-per-fold", type=int, default=jd.Scene().steps_per_fold)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    base = jd.Scene(particles=a.particles, replicas=a.replicas, steps_per_fold=a.steps_per_fold)
    plain = base.replace(streaming=True)
    correlation = experiments.sized_correlation(base, FluxCorrelation())
    scenes = {
        "plain": plain,
        "averages": plain.replace(observables=(jd.StationaryAverages(),)),
        "correlation": plain.replace(observables=(correlation,)),
        "viscosity": experiments.viscosity_scene(base),
        "transport": experiments.transport_scene(base),
    }
    rates = {k: [] for k in scenes}
    for _ in range(a.repeats):
        for k, scene in scenes.items():
            rates[k].append(rate(scene, a.time))
    median = {k: float(np.median(v)) for k, v in rates.items()}
    out = {
        "label": a.label,
        "particles": a.particles,
        "replicas": a.replicas,
        "steps_per_fold": a.steps_per_fold,
        "collisions_per_s": rates,
        "median_over_plain": {k: median[k] / median["plain"] for k in scenes if k != "plain"},
    }
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()

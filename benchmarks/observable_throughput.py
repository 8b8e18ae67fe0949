"""Collision throughput of the Green-Kubo scenes after compilation, beside the plain engine they run on: the
plain steady representation (no observable), the same with the stationary averages, the viscosity scene
(averages and the shear-flux correlations) and, where the code has it, the transport scene (shear and heat
fluxes). The ratios to "plain" are what the observables cost.

    PYTHONPATH=<tree> python benchmarks/observable_throughput.py --label new --time 150

Run it on two trees alternately (for a before/after ratio on one machine): the rates of repeated runs
vary by about 15% on a shared machine.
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

# isort: on


def rate(scene, time: float) -> float:
    params = jd.Params(alpha=np.array([0.6]), omega0=np.array([float(jd.theory.zeta0(0.6)) / 2]))
    jd.simulate(scene, params, time=0.5, progress=False)  # compile
    run = jd.simulate(scene, params, time=time, progress=False, chunks=4)
    return float(np.sum(run.states.collisions)) / (run.wall_time - run.compile_time)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--label", default="")
    p.add_argument("--time", type=float, default=150.0)
    p.add_argument("--particles", type=int, default=2000)
    p.add_argument("--replicas", type=int, default=16)
    a = p.parse_args()
    base = jd.Scene(particles=a.particles, replicas=a.replicas)
    plain = base.replace(streaming=True)
    out = {
        "label": a.label,
        "plain": rate(plain, a.time),
        "averages": rate(plain.replace(observables=(jd.StationaryAverages(),)), a.time),
        "viscosity": rate(experiments.viscosity_scene(base), a.time),
    }
    if hasattr(experiments, "transport_scene"):
        out["transport"] = rate(experiments.transport_scene(base), a.time)
    out |= {f"{k}_over_plain": out[k] / out["plain"] for k in ("averages", "viscosity", "transport") if k in out}
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()

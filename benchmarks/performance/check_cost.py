"""What one error check of ``--target-error`` costs: the analysis (``jaxdsmc.viscosity.measure``) of a run of the
viscosity scene (alpha = 0.6, d = 2, N = 2000, 16 replicas, t = 1500, seed 0), timed on five calls after the
run's own (docs/performance.md, "Time to a 1% eta*"). To compare two versions, run it on each tree in turn:

    python benchmarks/performance/check_cost.py                     # this tree
    PYTHONPATH=<other tree> python benchmarks/performance/check_cost.py

Cited by: docs/performance.md, "Time to a 1% eta*".
Stored results: none (it prints its figures).
Run time: not measured (one viscosity run of t = 1500 at N = 2000, then five analyses).
"""

from __future__ import annotations

import argparse
import json
import time

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
from jaxdsmc import experiments, viscosity  # noqa: E402

# isort: on


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args(argv)  # no options: --help only
    scene = jd.Scene(dim=2, particles=2000, replicas=16, dtype="float32")
    runs = []
    measure = viscosity.measure

    def keep(run, point=0, start=None):
        runs.append(run)
        return measure(run, point, start)

    experiments.measure = keep
    experiments.viscosity(scene, 0.6, time=1500, progress=False)
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        m = measure(runs[-1], 0)
        walls.append(time.perf_counter() - t0)
    print(
        json.dumps(
            {"module": jd.__file__, "measure_s": walls, "eta_star": m["eta_star"], "eta_star_err": m["eta_star_err"]}
        )
    )


if __name__ == "__main__":
    main()

"""Where a candidate's time goes: collision rates of the engine as it is, and of two variants of its step.

- ``compacted_physics.diff``: the acceptance test on all K candidate slots, then the collision physics, the
  observables' rows and the scatter on the first ceil(0.35 K) + 8 accepted candidates only, compacted into
  slots of their own (a prefix sum and a scatter). Same sequence of collisions (an accepted candidate past the
  compacted slots is counted as a violation and dropped: for timing only; none occur at alpha = 0.6).
- ``no_physics.diff``: the contact geometry and the restitution replaced by one multiply (wrong physics, for
  timing only: what the per-pair physics costs).

Run it on the engine and on each variant in turn, alternating, in separate processes (docs/performance.md,
"Where a candidate's time goes"):

    python benchmarks/design/prototypes/candidate_cost_measure.py
    git apply benchmarks/design/prototypes/compacted_physics.diff
    python benchmarks/design/prototypes/candidate_cost_measure.py
    git apply -R benchmarks/design/prototypes/compacted_physics.diff

Rows: the plain steady engine and the viscosity scene at N = 2000 (t = 200) and the plain engine at N = 10^4
(t = 40), 16 replicas, alpha = 0.6, float32, after compilation; the better of two runs. Prints collisions/s,
the acceptance and candidates/s (the figure to compare when a variant changes the acceptance).

Cited by: docs/performance.md, "Where a candidate's time goes".
Decided: neither variant was adopted: the collision physics is a small part of a candidate's cost, and computing it
on the accepted candidates only pays only for the viscosity scene.
Stored results: benchmarks/results/candidate_cost.txt.
Run time: not measured.
"""

from __future__ import annotations

import argparse
import sys

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import numpy as np  # noqa: E402
from jaxdsmc import experiments  # noqa: E402

# isort: on

PARAMS = dict(alpha=np.array([0.6]), omega0=np.array([float(jd.theory.zeta0(0.6)) / 2]))
ROWS = {
    "plain N=2000": (2000, False, 200.0),
    "viscosity N=2000": (2000, True, 200.0),
    "plain N=10^4": (10_000, False, 40.0),
}


def main() -> int:
    for name, (n, viscosity, time) in ROWS.items():
        base = jd.Scene(particles=n, replicas=16)
        scene = experiments.viscosity_scene(base) if viscosity else base.replace(streaming=True)
        jd.simulate(scene, jd.Params(**PARAMS), time=0.5, progress=False)  # compile
        best = None
        for _ in range(2):
            run = jd.simulate(scene, jd.Params(**PARAMS), time=time, progress=False, chunks=2)
            collisions, candidates = float(np.sum(run.states.collisions)), float(np.sum(run.states.candidates))
            seconds = run.wall_time - run.compile_time
            if best is None or collisions / seconds > best[0]:
                best = (collisions / seconds, collisions / candidates, candidates / seconds)
        print(
            f"{name:18s} {best[0]:.3e} collisions/s  acceptance {best[1]:.4f}  {best[2]:.3e} candidates/s", flush=True
        )
    return 0


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    sys.exit(main())

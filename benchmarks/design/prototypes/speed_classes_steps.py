"""What a step of the speed-class prototype does: candidates processed per step and collisions per sweep, against
the global majorant, with the prototype's safety class (bound sqrt(N d / 2) v_hat) and with a safety bound of
8 v_hat (``majorant.SAFETY_BOUND``). The acceptance alone (accepted over processed) hides a congestion: when a few
slots draw many candidates per step, only one per slot is processed and the rest are deferred, so the steps fill
with deferred candidates and process few (docs/performance.md, "Speed classes: a prototype").

    git apply benchmarks/design/prototypes/speed_classes.diff
    python benchmarks/design/prototypes/speed_classes_steps.py   # about a minute
    git apply -R benchmarks/design/prototypes/speed_classes.diff

One replica, d = 2, N = 10^4, alpha = 0.6, streaming, float32, the scene's defaults (K = 500, 20 steps per fold);
30 sweeps from the Maxwellian; the figures are those of the last sweep.

Cited by: docs/performance.md, "Speed classes: a prototype".
Decided: part of the speed-class prototype's verdict: not adopted.
Stored results: benchmarks/results/speed_classes_steps.txt.
Run time: about a minute.
"""

from __future__ import annotations

import argparse
import sys

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import numpy as np  # noqa: E402

try:
    from jaxdsmc import dynamics, majorant
except ImportError:  # the prototype is not applied
    print(
        "speed_classes_steps.py: jaxdsmc.majorant is missing: "
        "apply benchmarks/design/prototypes/speed_classes.diff first "
        "(it applies to commit 5aa1a8c: git worktree add /tmp/classes 5aa1a8c)",
        file=sys.stderr,
    )
    sys.exit(2)

# isort: on


def row(classes: int, safety: float | None) -> str:
    majorant.SAFETY_BOUND = safety
    scene = jd.Scene(particles=10_000, replicas=1, streaming=True, classes=classes)
    params = jd.Params(alpha=0.6, omega0=float(jd.theory.zeta0(0.6)) / 2)
    state = dynamics.init(scene, jax.random.key(0))
    sweep = jax.jit(lambda k, s: dynamics.sweep(scene, k, s, params))
    for i in range(30):
        state, info = sweep(jax.random.key(i + 1), state)
    processed = int(info.candidates) / scene.steps_per_fold
    acceptance = int(info.accepted) / int(info.candidates)
    return (
        f"classes {classes:2d}  safety bound {'sqrt(N d/2)' if safety is None else safety!s:>11}: "
        f"processed per step {processed:6.1f} of K = {scene.pairs}, acceptance {acceptance:.3f}, "
        f"collisions per sweep {int(info.accepted)}, deferred at the end {int(np.sum(state.deferred))}, "
        f"violations {int(state.violations)}"
    )


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    for classes, safety in [(0, None), (12, None), (6, None), (12, 8.0), (6, 8.0)]:
        print(row(classes, safety), flush=True)

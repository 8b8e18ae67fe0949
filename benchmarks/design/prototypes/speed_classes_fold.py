"""What a fold of the speed-class prototype costs: the placement of every particle in the slots of its class, against
the global majorant's fold (docs/performance.md, "Speed classes: a prototype").

    git apply benchmarks/design/prototypes/speed_classes.diff
    python benchmarks/design/prototypes/speed_classes_fold.py   # under a minute
    git apply -R benchmarks/design/prototypes/speed_classes.diff

8 replicas on one XLA device, d = 2, N = 10^4, alpha = 0.6, from the Maxwellian start: 20 folds in one compiled loop,
the best of three; then the placement (``majorant.place``) alone, 20 calls.

Cited by: docs/performance.md, "Speed classes: a prototype".
Decided: part of the speed-class prototype's verdict: not adopted.
Stored results: benchmarks/results/speed_classes_fold.txt.
Run time: under a minute.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # benchmarks/: _timing, baselines

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402

from _timing import best_ms  # noqa: E402

try:
    from jaxdsmc import dynamics, majorant
except ImportError:  # the prototype is not applied
    print(
        "speed_classes_fold.py: jaxdsmc.majorant is missing: "
        "apply benchmarks/design/prototypes/speed_classes.diff first "
        "(it applies to commit 5aa1a8c: git worktree add /tmp/classes 5aa1a8c)",
        file=sys.stderr,
    )
    sys.exit(2)

# isort: on

R = 8


def row(classes: int) -> str:
    scene = jd.Scene(particles=10_000, replicas=R, streaming=True, classes=classes)
    params = jd.Params(alpha=0.6, omega0=float(jd.theory.zeta0(0.6)) / 2)
    states = jax.vmap(lambda k: dynamics.init(scene, k))(jax.random.split(jax.random.key(0), R))
    fold = jax.vmap(lambda s: dynamics.fold(scene, s, params))
    folds = jax.jit(lambda s: jax.lax.fori_loop(0, 20, lambda i, x: fold(x), s))
    line = f"classes {classes:2d}: fold {best_ms(folds, states, 20, tries=3):.2f} ms"
    if classes:
        place = jax.jit(jax.vmap(lambda u, e: majorant.place(scene.layout, u, e)))
        line += f", placement alone {best_ms(lambda s: place(s.velocities, s.energy), states, 1, tries=3):.2f} ms"
    return line


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    for classes in (0, 12):
        print(row(classes), flush=True)

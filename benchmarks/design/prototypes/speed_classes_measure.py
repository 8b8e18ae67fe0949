"""Measure the speed-class majorant prototype against the global majorant, side by side in one process.

The prototype is not part of the engine (docs/performance.md, "Speed classes: a prototype"); apply it first:

    git apply benchmarks/design/prototypes/speed_classes.diff
    python benchmarks/design/prototypes/speed_classes_measure.py --json benchmarks/results/speed_classes.json
    python benchmarks/design/prototypes/speed_classes_measure.py --quick \
        --json benchmarks/results/speed_classes_quick.json
    python benchmarks/design/prototypes/speed_classes_measure.py --quick --safety 8 \
        --json benchmarks/results/speed_classes_quick_safety8.json
    git apply -R benchmarks/design/prototypes/speed_classes.diff

Each row: one compiled sweep (``dynamics.sweep``, vmapped over the replicas on one device), ``--warm`` sweeps
from the Maxwellian start, then ``--sweeps`` timed sweeps; acceptance = accepted / processed candidates over
the timed sweeps. A row "bookkeeping off" replaces the prototype's slot moves by nothing (wrong physics: it
only times what the moves cost).

Cited by: docs/performance.md, "Speed classes: a prototype".
Decided: the speed-class majorant was not adopted (docs/performance.md, "Speed classes: a prototype").
Stored results: benchmarks/results/speed_classes.json, benchmarks/results/speed_classes_quick.json,
benchmarks/results/speed_classes_quick_safety8.json.
Run time: not measured.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # benchmarks/: _timing, baselines

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from _timing import machine  # noqa: E402

try:
    from jaxdsmc import _io, dynamics, majorant
except ImportError:  # the prototype is not applied
    print(
        "speed_classes_measure.py: jaxdsmc.majorant is missing: "
        "apply benchmarks/design/prototypes/speed_classes.diff first "
        "(it applies to commit 5aa1a8c: git worktree add /tmp/classes 5aa1a8c)",
        file=sys.stderr,
    )
    sys.exit(2)

# isort: on

GRID = [  # (dim, N, alpha, classes)
    (2, 10_000, 0.6, 0),
    (2, 10_000, 0.6, 12),
    (2, 10_000, 0.6, 6),
    (2, 10_000, 0.6, "off"),
    (2, 10_000, 1.0, 0),
    (2, 10_000, 1.0, 12),
    (2, 10_000, 0.2, 0),
    (2, 10_000, 0.2, 12),
    (3, 10_000, 0.6, 0),
    (3, 10_000, 0.6, 12),
    (2, 1000, 0.6, 0),
    (2, 1000, 0.6, 12),
    (2, 100_000, 0.6, 0),
    (2, 100_000, 0.6, 12),
]


def row(dim, n, alpha, classes, replicas, warm, sweeps):
    real_move = majorant.move
    if classes == "off":
        majorant.move = lambda lay, occ, stack, free, *a: (occ, stack, free, jnp.zeros((), jnp.int32))
    try:
        c = 12 if classes == "off" else classes
        scene = jd.Scene(dim=dim, particles=n, replicas=replicas, streaming=True, classes=c)
        params = jd.Params(alpha=alpha, omega0=float(jd.theory.zeta0(alpha, dim)) / 2)
        states = jax.vmap(lambda k: dynamics.init(scene, k))(jax.random.split(jax.random.key(0), replicas))
        sweep = jax.jit(jax.vmap(lambda k, s: dynamics.sweep(scene, k, s, params)))
        keys = jax.random.split(jax.random.key(1), (warm + sweeps, replicas))
        for k in keys[:warm]:
            states, _ = sweep(k, states)
        jax.block_until_ready(states)
        c0, p0 = np.sum(states.collisions), np.sum(states.candidates)
        start = time.perf_counter()
        for k in keys[warm:]:
            states, _ = sweep(k, states)
        jax.block_until_ready(states)
        seconds = time.perf_counter() - start
    finally:
        majorant.move = real_move
    collisions, candidates = np.sum(states.collisions) - c0, np.sum(states.candidates) - p0
    return {
        "dim": dim,
        "particles": n,
        "alpha": alpha,
        "classes": classes,
        "replicas": replicas,
        "slots_per_particle": scene.slots / n,
        "acceptance": float(collisions / candidates),
        "collisions_per_s": float(collisions / seconds),
        "ms_per_sweep": 1e3 * seconds / sweeps,
        "violations": int(np.sum(states.violations)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--warm", type=int, default=20)
    ap.add_argument("--sweeps", type=int, default=10)
    ap.add_argument("--json", default=None)
    ap.add_argument("--quick", action="store_true", help="N = 10^4, alpha = 0.6: global, 12 classes, moves off, global")
    ap.add_argument("--safety", type=float, default=None, help="majorant.SAFETY_BOUND (default: sqrt(N d / 2))")
    args = ap.parse_args()
    majorant.SAFETY_BOUND = args.safety
    rows = []
    grid = [GRID[0], GRID[1], GRID[3], GRID[0]] if args.quick else GRID
    for dim, n, alpha, classes in grid:
        r = row(dim, n, alpha, classes, args.replicas, args.warm, args.sweeps)
        rows.append(r)
        print(
            f"d={dim} N={n} alpha={alpha} classes={classes}: acceptance {r['acceptance']:.3f}, "
            f"{r['collisions_per_s']:.3g} collisions/s, {r['ms_per_sweep']:.1f} ms per sweep, "
            f"slots/N {r['slots_per_particle']:.3f}, violations {r['violations']}",
            flush=True,
        )
    if args.json:
        _io.write_json(args.json, {"machine": machine(), "replicas": args.replicas, "rows": rows})


if __name__ == "__main__":
    main()

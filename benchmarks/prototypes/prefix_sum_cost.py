"""What a prefix sum costs inside the collision steps on XLA:CPU: the obstacle of the speed classes' bookkeeping.

The moves of ``speed_classes.diff`` rank the outgoing particles of a step per class and the free slots per class:
prefix sums over the 2K outgoing particles. This times one prefix sum of (8 walkers, 2K = 1000, 3) int64 per step
inside a ``lax.scan`` of 20 steps (the shape of N = 10^4 at K = 500, three packed counters), as ``jnp.cumsum`` and
as ``lax.associative_scan``, against a step that only adds (docs/performance.md, "Speed classes: a prototype"):

    python benchmarks/prototypes/prefix_sum_cost.py   # seconds
"""

from __future__ import annotations

import os
import sys

import jax
import jax.numpy as jnp

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from _timing import best_ms  # noqa: E402

jax.config.update("jax_enable_x64", True)
R, L, STEPS = 8, 1000, 20


def timed(prefix) -> float:
    """Microseconds per step of a scan whose step takes one prefix sum (the best of five runs)."""

    def body(s, a):
        return s + prefix(a + s[:, :1] * 0)[:, -1:], None

    fn = jax.jit(lambda xs: jax.lax.scan(body, jnp.zeros((R, 1, 3), jnp.int64), xs)[0])
    xs = jax.random.randint(jax.random.key(0), (STEPS, R, L, 3), 0, 2).astype(jnp.int64)
    return 1e3 * best_ms(fn, xs, STEPS)


if __name__ == "__main__":
    for name, prefix in [
        ("jnp.cumsum", lambda a: jnp.cumsum(a, axis=1)),
        ("lax.associative_scan", lambda a: jax.lax.associative_scan(jnp.add, a, axis=1)),
        ("no prefix sum", lambda a: a),
    ]:
        print(f"{name:22s} {timed(prefix):7.1f} us per step", flush=True)

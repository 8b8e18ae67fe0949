"""What a prefix sum costs inside the collision steps on XLA:CPU: the obstacle of the speed classes' bookkeeping.

The moves of ``speed_classes.diff`` rank the outgoing particles of a step per class and the free slots per class:
prefix sums over the 2K outgoing particles. This times one prefix sum of (8 walkers, 2K = 1000, 3) int64 per step
inside a ``lax.scan`` of 20 steps (the shape of N = 10^4 at K = 500, three packed counters), as ``jnp.cumsum``, as
``lax.associative_scan`` and as two products with a 32 x 32 triangular matrix of ones (within blocks of 32, then
over the block totals; float32, exact for counts below 2^24), against a step that only adds and, in the same
process, a whole step of the global majorant (a sweep of the steady scene, N = 10^4, K = 500, 8 walkers, float32,
over its 20 steps) (docs/performance.md, "Speed classes: a prototype"):

    python benchmarks/design/prototypes/prefix_sum_cost.py   # seconds

Cited by: docs/performance.md, "Speed classes: a prototype".
Decided: part of the speed-class prototype's verdict: the prefix sums its bookkeeping needs cost, at the fastest,
half to three quarters of a global step on XLA:CPU.
Stored results: benchmarks/results/prefix_sum_cost.txt.
Run time: seconds.
"""

from __future__ import annotations

import argparse
import os
import sys

import jax
import jax.numpy as jnp

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # benchmarks/: _timing, baselines
from _timing import best_ms  # noqa: E402

jax.config.update("jax_enable_x64", True)
import jaxdsmc as jd  # noqa: E402
from jaxdsmc import dynamics  # noqa: E402

R, L, STEPS = 8, 1000, 20
BLOCK = 32  # BLOCK^2 >= L


def timed(prefix) -> float:
    """Microseconds per step of a scan whose step takes one prefix sum (the best of five runs)."""

    def body(s, a):
        return s + prefix(a + s[:, :1] * 0)[:, -1:], None

    fn = jax.jit(lambda xs: jax.lax.scan(body, jnp.zeros((R, 1, 3), jnp.int64), xs)[0])
    xs = jax.random.randint(jax.random.key(0), (STEPS, R, L, 3), 0, 2).astype(jnp.int64)
    return 1e3 * best_ms(fn, xs, STEPS)


def blocked(a: jax.Array) -> jax.Array:
    """Inclusive prefix sum along axis 1 of (R, L, C) integers as matrix products (float32, exact below 2^24)."""
    r, n, c = a.shape
    ones = jnp.triu(jnp.ones((BLOCK, BLOCK), jnp.float32))
    x = jnp.pad(jnp.moveaxis(a, 1, 2).astype(jnp.float32), ((0, 0), (0, 0), (0, BLOCK * BLOCK - n)))
    within = (x.reshape(-1, BLOCK) @ ones).reshape(r * c, BLOCK, BLOCK)
    totals = within[:, :, -1]
    out = within + (totals @ ones - totals)[:, :, None]
    return jnp.moveaxis(out.reshape(r, c, BLOCK * BLOCK)[:, :, :n], 2, 1).astype(a.dtype)


def global_step() -> float:
    """Microseconds per step of the engine's sweep (global majorant) for R walkers of N = 10^4 (best of five)."""
    scene = jd.Scene(particles=10_000, replicas=R, streaming=True)
    params = jd.Params(alpha=0.6, omega0=float(jd.theory.zeta0(0.6)) / 2)
    keys = jax.random.split(jax.random.key(0), R)
    states = jax.vmap(lambda k: dynamics.init(scene, k))(keys)
    sweep = jax.vmap(lambda k, s: dynamics.sweep(scene, k, s, params)[0])
    sweeps = jax.jit(lambda s: jax.lax.fori_loop(0, 10, lambda i, x: sweep(keys, x), s))
    return 1e3 * best_ms(sweeps, states, 10 * scene.steps_per_fold)


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    check = jax.random.randint(jax.random.key(1), (R, L, 3), 0, 2).astype(jnp.int64)
    assert bool(jnp.all(blocked(check) == jnp.cumsum(check, axis=1)))
    for name, prefix in [
        ("jnp.cumsum", lambda a: jnp.cumsum(a, axis=1)),
        ("lax.associative_scan", lambda a: jax.lax.associative_scan(jnp.add, a, axis=1)),
        ("blocked matmuls", blocked),
        ("no prefix sum", lambda a: a),
    ]:
        print(f"{name:22s} {timed(prefix):7.1f} us per step", flush=True)
    print(f"{'global majorant step':22s} {global_step():7.1f} us per step", flush=True)

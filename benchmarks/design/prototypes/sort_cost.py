"""What sorting costs inside the collision steps on XLA:CPU: the price of placing a step's outgoing particles by
speed into the slots its candidates held (a speed-class scheme without holes, prefix sums or moves into free
slots; docs/performance.md, "Speed classes: a prototype").

Times, per step inside a ``lax.scan`` of 20 steps, for 8 walkers: a sort of 2K = 1000 float32 keys with an int32
payload (the step's outgoing particles by speed), the same as a bitonic network within groups of 16 (8 candidates'
slots; compare-exchange passes of reshapes and elementwise selects, no gathers), and a per-fold sort of all
N = 10^4 keys; in the same process a whole step of the global majorant (a sweep of the steady scene, N = 10^4,
K = 500, 8 walkers, float32, over its 20 steps):

    python benchmarks/design/prototypes/sort_cost.py   # seconds

Cited by: docs/performance.md, "Speed classes: a prototype".
Decided: part of the speed-class prototype's verdict: not adopted.
Stored results: benchmarks/results/sort_cost.txt.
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
from prefix_sum_cost import global_step  # noqa: E402

R, L, N, STEPS = 8, 1000, 10_000, 20


def timed(op, width: int) -> float:
    """Microseconds per step of a scan whose step applies ``op`` to (R, width) keys (the best of five runs)."""

    def body(s, a):
        k, p = op(a + s[:, :1], jnp.broadcast_to(jnp.arange(width, dtype=jnp.int32), a.shape))
        return s + k[:, -1:] + p[:, -1:].astype(jnp.float32), None

    fn = jax.jit(lambda xs: jax.lax.scan(body, jnp.zeros((R, 1), jnp.float32), xs)[0])
    xs = jax.random.uniform(jax.random.key(0), (STEPS, R, width), jnp.float32)
    return 1e3 * best_ms(fn, xs, STEPS)


def full_sort(k, p):
    return jax.lax.sort((k, p), dimension=1, num_keys=1)


def bitonic16(k, p):
    """Sort within consecutive groups of 16 along axis 1: the 10 compare-exchange passes of a bitonic network,
    each written with reshapes and elementwise min/max/select (no gathers)."""
    r, n = k.shape
    g = 16
    size = 2
    while size <= g:
        stride = size // 2
        while stride >= 1:
            shape = (r, n // (2 * stride), 2, stride)
            kk, pp = k.reshape(shape), p.reshape(shape)
            lo, hi, plo, phi = kk[:, :, 0], kk[:, :, 1], pp[:, :, 0], pp[:, :, 1]
            # pair block b holds elements b * 2 stride + j; ascending where that index has the bit ``size`` clear
            # (at the last stage, size = g, every group ascending)
            up = (((jnp.arange(n // (2 * stride)) * 2 * stride) & size) == 0) | (size == g)
            swap = jnp.where(up[None, :, None], lo > hi, lo < hi)
            k = jnp.stack([jnp.where(swap, hi, lo), jnp.where(swap, lo, hi)], axis=2).reshape(r, n)
            p = jnp.stack([jnp.where(swap, phi, plo), jnp.where(swap, plo, phi)], axis=2).reshape(r, n)
            stride //= 2
        size *= 2
    return k, p


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    x = jax.random.uniform(jax.random.key(1), (R, 992), jnp.float32)
    s, _ = bitonic16(x, jnp.zeros(x.shape, jnp.int32))
    assert bool(jnp.all(s.reshape(R, -1, 16) == jnp.sort(x.reshape(R, -1, 16), axis=-1)))
    for name, op, width in [
        ("sort of 2K = 1000", full_sort, L),
        ("bitonic, groups of 16", bitonic16, 992),
        ("sort of N = 10^4", full_sort, N),
        ("nothing (2K = 1000)", lambda k, p: (k, p), L),
    ]:
        print(f"{name:24s} {timed(op, width):8.1f} us per step", flush=True)
    print(f"{'global majorant step':24s} {global_step():8.1f} us per step", flush=True)

"""The timer the benchmark scripts share: the best of a few calls of a compiled function after a first call (its
compilation), which on this machine, whose pace changes from one minute to the next, is the steadiest figure."""

from __future__ import annotations

import time

import jax


def best_ms(fn, arg, repeats: int, tries: int = 5) -> float:
    """Milliseconds per repeat of ``fn(arg)``, a compiled call that does ``repeats`` repeats: the best of ``tries``."""
    jax.block_until_ready(fn(arg))
    best = float("inf")
    for _ in range(tries):
        start = time.perf_counter()
        jax.block_until_ready(fn(arg))
        best = min(best, time.perf_counter() - start)
    return 1e3 * best / repeats

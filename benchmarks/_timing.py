"""What the benchmark scripts share: the timer, the best of a few calls of a compiled function
after a first call (its compilation), which on this machine, whose pace changes from one minute to the next, is the
steadiest figure; and the description of the machine every stored result records.

Import it after ``jaxdsmc.configure()`` (it imports JAX). Every script in benchmarks/performance/, validation/ and
design/ puts benchmarks/ on ``sys.path`` first, so ``from _timing import best_ms, machine`` and ``import baselines``
work from any of them."""

from __future__ import annotations

import os
import platform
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


def machine() -> dict:
    """The CPU, its cores available to this process, the JAX version and devices, and the Python version."""
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {
        "cpu": cpu,
        "cores": len(os.sched_getaffinity(0)),
        "jax": jax.__version__,
        "devices": len(jax.devices()),
        "python": platform.python_version(),
    }

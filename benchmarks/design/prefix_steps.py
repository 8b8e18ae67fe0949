"""Issue 16, a design measurement: how long is a step that needs no deferral?

A state-dependent proposal law (a tighter, per-pair majorant: docs/performance.md, "A tighter majorant: why
the engine keeps the global one") is exact without any serial argument if a step processes only its leading
candidates, up to the first that shares a particle with an earlier one. This script measures that leading
run with the clocks' proposals (proposer drawn with probability proportional to its speed, partner uniform)
from a Maxwellian gas of hard disks, and the acceptance |g| / (|v_i| + |v_j|) of the run's candidates,
against the birthday estimate sqrt(pi N / 8) = 0.63 sqrt(N) and the engine's K = N / 20 slots per step.

    python benchmarks/design/prefix_steps.py        # about a minute; benchmarks/results/prefix_steps.json

Cited by: docs/performance.md, "A tighter majorant: why the engine keeps the global one".
Decided: the engine keeps the deferred-conflict steps: a step without deferral holds about 0.63 sqrt(N) candidates
against the K = N/20 slots.
Stored results: benchmarks/results/prefix_steps.json.
Run time: about a minute.
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

from jaxdsmc import _io

SIZES = (2000, 10_000, 100_000)
TRIALS = 400


def leading_run(rng, v: np.ndarray, s: np.ndarray) -> tuple[int, list[float]]:
    """Candidates before the first repeated particle, and their acceptances."""
    n, used, acc = len(s), set(), []
    p = s / s.sum()
    while True:
        i = int(rng.choice(n, p=p))
        j = int(rng.integers(n - 1))
        j += j >= i
        if i in used or j in used:
            return len(acc), acc
        used.update((i, j))
        acc.append(float(np.linalg.norm(v[i] - v[j]) / (s[i] + s[j])))


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []
    for n in SIZES:
        v = rng.normal(size=(n, 2))
        s = np.linalg.norm(v, axis=1)
        runs = [leading_run(rng, v, s) for _ in range(TRIALS)]
        lengths = np.array([r[0] for r in runs], float)
        acc = np.concatenate([r[1] for r in runs])
        rows.append(
            {
                "particles": n,
                "leading_run": float(lengths.mean()),
                "leading_run_err": float(lengths.std(ddof=1) / math.sqrt(TRIALS)),
                "birthday_estimate": math.sqrt(math.pi * n / 8),
                "engine_slots": n // 20,
                "acceptance": float(acc.mean()),
            }
        )
        print(rows[-1], flush=True)
    out = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "prefix_steps.json")
    _io.write_json(out, {"trials": TRIALS, "rows": rows})


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    main()

"""Issue 16, a design measurement: how often would per-particle clocks break the serial order of a step?

Per-particle clocks (docs/performance.md, "A tighter majorant: why the engine keeps the global one"): particle
i proposes pairs (i, j), j uniform, at a rate proportional to its speed, and a pair is accepted with
|g| / (|v_i| + |v_j|). A step of the engine
draws K candidates ahead (here with Poisson times from the step-start speeds) and processes at once those
that are the first of both their particles. When a processed candidate collides, each of its particles
proposes from then on at its new speed, so its proposals over the rest of the step are drawn again; such a
proposal (i, j) at time t breaks the serial order if j's processed candidate of the same step lies after t.
This script draws one step at a time from a Maxwellian gas of elastic hard disks (N = 2000, exact speeds,
NumPy) and counts, per accepted collision and per step, those hazards, beside the acceptance, for several
K / N.

    python benchmarks/design/clock_hazard.py        # about half a minute; benchmarks/results/clock_hazard.json

Cited by: docs/performance.md, "A tighter majorant: why the engine keeps the global one".
Decided: per-particle clocks are not built: their redrawn proposals break a step's serial order in 9% of the default
steps.
Stored results: benchmarks/results/clock_hazard.json.
Run time: about half a minute.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from jaxdsmc import _io

N, STEPS = 2000, 2000
SLOTS = (25, 50, 100, 200)  # K; the engine's default is N / 20 = 100


def one_step(rng, k: int) -> tuple[int, int, int, int]:
    """Processed candidates, accepted collisions, redrawn proposals and hazards of one step from a fresh
    Maxwellian."""
    v = rng.normal(size=(N, 2)) * np.sqrt(0.5)
    s = np.linalg.norm(v, axis=1)
    times = np.cumsum(rng.exponential(size=k)) / s.sum()
    proposer = rng.choice(N, size=k, p=s / s.sum())
    partner = (proposer + rng.integers(1, N, size=k)) % N  # uniform among the others
    first = {}
    for slot, (p, q) in enumerate(zip(proposer, partner, strict=True)):
        first.setdefault(p, slot)
        first.setdefault(q, slot)
    processed = [c for c in range(k) if first[proposer[c]] == c and first[partner[c]] == c]
    processed_at = {}  # particle -> time of its processed candidate
    for c in processed:
        processed_at[proposer[c]] = processed_at[partner[c]] = times[c]
    accepted = redrawn = hazards = 0
    for c in processed:
        i, j = proposer[c], partner[c]
        g = v[i] - v[j]
        if rng.random() * (s[i] + s[j]) >= np.linalg.norm(g):
            continue
        accepted += 1
        theta = np.arcsin(2 * rng.random() - 1)  # hard disks: impact angle density cos(theta) / 2
        gh = g / np.linalg.norm(g)
        sigma = np.cos(theta) * gh + np.sin(theta) * np.array([-gh[1], gh[0]])
        delta = (g @ sigma) * sigma
        for particle, new in ((i, v[i] - delta), (j, v[j] + delta)):
            rest = times[-1] - times[c]
            m = rng.poisson(np.linalg.norm(new) * rest)
            redrawn += m
            for t, other in zip(
                times[c] + rng.random(m) * rest, (particle + rng.integers(1, N, size=m)) % N, strict=True
            ):
                hazards += processed_at.get(other, -np.inf) > t
    return len(processed), accepted, redrawn, hazards


def main() -> list[dict]:
    rng = np.random.default_rng(3)
    rows = []
    for k in SLOTS:
        steps = np.array([one_step(rng, k) for _ in range(STEPS)])
        processed, accepted, redrawn, hazards = steps.sum(axis=0)
        row = {
            "pairs_per_step": k,
            "processed": float(processed / (STEPS * k)),
            "acceptance": float(accepted / processed),
            "redrawn_per_collision": float(redrawn / accepted),
            "hazards_per_collision": float(hazards / accepted),
            "hazards_per_collision_err": float(np.sqrt(hazards) / accepted),
            "steps_with_a_hazard": float(np.mean(steps[:, 3] > 0)),
        }
        rows.append(row)
        print("  ".join(f"{key} {x:.4g}" for key, x in row.items()), flush=True)
    _io.write_json(
        os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "clock_hazard.json"),
        {"particles": N, "steps": STEPS, "rows": rows},
    )
    return rows


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    main()

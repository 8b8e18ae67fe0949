"""Issue 16, a design measurement: would a per-particle majorant whose proposal table is frozen between
folds accept more candidates than the engine's global one?

The engine proposes uniformly random pairs and accepts |g| / g_max with g_max = 2 max|v| (``jaxdsmc.dynamics``).
A tighter exact scheme proposes pair (i, j) at a rate proportional to q_i + q_j and accepts |g| / (c (q_i + q_j)),
with c (q_i + q_j) >= |g| for every pair. The deferred-conflict steps need the proposal law to be fixed over a
block of candidates (it must not depend on the collisions of the block), so the weights q would be set at a
fold, q_i = |v_i| + m (m a floor, a fraction of the mean speed), and the scale c raised as collisions move
speeds past their weights: c = max_i |v_i| / q_i. This script follows an elastic gas of hard disks (N = 10^4,
v0 = 1; serial DSMC in NumPy, exact) from a fold and prints, against the collisions per particle since the
fold, the acceptance of the frozen table, <|g|> / (c <q_i + q_j>), beside the global majorant's,
<|g|> / (2 max|v|). A fold of the engine's defaults lasts about 0.4 collisions per particle (N candidates at
an acceptance of 0.2).

    python benchmarks/design/majorant_tables.py      # about a minute; benchmarks/results/majorant_tables.json

Cited by: docs/performance.md, "A tighter majorant: why the engine keeps the global one".
Decided: the engine keeps the global majorant g_max = 2 max|v|: weights frozen at a fold fall below its acceptance
within a step (the scale follows the worst particle).
Stored results: benchmarks/results/majorant_tables.json.
Run time: about a minute.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from jaxdsmc import _io

N = 10_000
FLOORS = (0.0, 0.25, 0.5, 1.0)
MARKS = (0.01, 0.05, 0.1, 0.2, 0.5, 1.0)


def main() -> list[dict]:
    rng = np.random.default_rng(1)
    v = rng.normal(size=(N, 2)) * np.sqrt(0.5)
    v -= v.mean(axis=0)
    s0 = np.linalg.norm(v, axis=1)
    q = {m: s0 + m * s0.mean() for m in FLOORS}
    c = dict.fromkeys(FLOORS, 1.0)
    g_max = 2 * s0.max()
    collisions, marks, rows = 0, list(MARKS), []
    while marks:
        i, j = rng.integers(N, size=2)
        if i == j:
            continue
        g = v[i] - v[j]
        if rng.random() * g_max >= np.linalg.norm(g):
            continue
        # elastic hard disks: impact angle to g with density cos(theta) / 2 on (-pi/2, pi/2)
        theta = np.arcsin(2 * rng.random() - 1)
        gh = g / np.linalg.norm(g)
        sigma = np.cos(theta) * gh + np.sin(theta) * np.array([-gh[1], gh[0]])
        delta = (g @ sigma) * sigma
        v[i] -= delta
        v[j] += delta
        collisions += 1
        si, sj = np.linalg.norm(v[i]), np.linalg.norm(v[j])
        g_max = max(g_max, 2 * max(si, sj))
        for m in FLOORS:
            c[m] = max(c[m], si / q[m][i], sj / q[m][j])
        if 2 * collisions / N >= marks[0]:
            speeds = np.linalg.norm(v, axis=1)
            mean_g = np.sqrt(2) * speeds.mean()  # <|g|> = sqrt(2) <|v|> for a Maxwellian
            row = {"collisions_per_particle": marks.pop(0), "global": mean_g / (2 * speeds.max())}
            row |= {f"frozen_floor_{m:g}": mean_g / (c[m] * 2 * q[m].mean()) for m in FLOORS}
            rows.append(row)
            print("  ".join(f"{k} {x:.3f}" for k, x in row.items()), flush=True)
    out = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "majorant_tables.json")
    _io.write_json(out, {"particles": N, "floors_in_mean_speeds": list(FLOORS), "rows": rows})
    return rows


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options: --help only
    main()

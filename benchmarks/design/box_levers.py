"""The levers of the box's step measured side by side (issue 38, item 6; docs/performance.md "The box"): the collision
rounds (``pairing.collide_cells``) and the grouping into cells (``cells.group``, a prototype ``regroup``), each jitted
alone on one replica of the elastic equilibrium in cell order (three steps after the start), at the sizes of the
throughput table (20 particles per cell, the default time step).

- collisions: the rounds of the engine before the compaction (``git show BASE:jaxdsmc/pairing.py``, the six words
  stacked behind a barrier, the velocities as rows), the engine's rounds without the compaction (``pairing.FLOOR``
  set above the slots: every round over all slots) and the engine as it is (compacted levels);
- grouping: the engine's sort of packed keys (``cells.group``) against a counting placement
  (``benchmarks/design/prototypes/regroup.py``, not adopted) at its default reach and far-mover capacity and at others.

The variants run in turns (A, B, C, A, B, C, ...) so that each median spans the same drift of the machine's load;
the load average is recorded with the results.

    python benchmarks/design/box_levers.py                 # ~3 min
    python benchmarks/design/box_levers.py --sizes 2:100000 --repeats 3

With ``--replica-scan R1,R2,...`` it also times the whole step (``box.step`` under ``vmap``) on one device at the
first size for those replica counts, as nanoseconds per particle-step (whether more replicas per device pay).

Cited by: docs/performance.md, "The box", and docs/box.md, "Design measurements".
Decided: the box adopted the compacted collision rounds; the counting placement (prototypes/regroup.py) was not
adopted.
Stored results: benchmarks/results/box_levers.json, benchmarks/results/box_replicas.json.
Run time: about 3 min.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines
sys.path.insert(
    0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "performance")
)  # box_throughput
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "design", "prototypes"))

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from jaxdsmc import _io, box, cells, dynamics, pairing  # noqa: E402
import regroup  # noqa: E402
from box_throughput import box_of  # noqa: E402
from _timing import machine  # noqa: E402

# isort: on

DEFAULT_JSON = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "box_levers.json")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _old_pairing(base: str):
    """``jaxdsmc/pairing.py`` at commit ``base``, imported as a module of its own."""
    source = subprocess.run(
        ["git", "-C", ROOT, "show", f"{base}:jaxdsmc/pairing.py"], check=True, capture_output=True, text=True
    ).stdout
    path = os.path.join(tempfile.mkdtemp(), "pairing_base.py")
    _io.write_atomic(path, source)
    spec = importlib.util.spec_from_file_location("pairing_base", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _ms(fn, args, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        out = fn(*args)
    jax.block_until_ready(out)
    return 1e3 * (time.perf_counter() - start) / calls


def measure(dim: int, n: int, per_cell: float, repeats: int, base: str) -> dict:
    scene = jd.Scene(dim=dim, particles=n, replicas=1, streaming=False, dtype="float32", box=box_of(dim, n, per_cell))
    b = scene.box
    params = jd.Params(alpha=1.0, omega0=0.0)
    words = (jnp.uint32(12345), jnp.uint32(678))
    step = jax.jit(lambda s: box.step(scene, s, words, params))
    state = box.init(scene, jax.random.key(0))
    for _ in range(3):
        state = step(state)
    dtau = jnp.asarray(b.dt, jnp.float64)
    sides = jnp.asarray(b.sides, jnp.float32)
    previous, u = state.positions, state.velocities
    r = cells.wrap(previous + u * dtau.astype(u.dtype), sides)
    grid = cells.group(cells.cell_index(previous, b.sides, b.cells), b.n_cells)
    vmax2 = cells.cell_max(dynamics.squared_norm(u), grid.cell, b.n_cells)
    one, zero = jnp.float32(1.0), jnp.float32(0.0)
    old = _old_pairing(base)
    calls = max(2, 10**6 // n)

    def collide_with(module, floor=None):
        saved = pairing.FLOOR
        if floor is not None:
            pairing.FLOOR = floor
        try:
            fn = jax.jit(lambda u, g, m: module.collide_cells(scene, u, g, m, dtau, words, one, zero))
            out = jax.block_until_ready(fn(u, grid, vmax2))  # traced (and compiled) with this FLOOR
        finally:
            pairing.FLOOR = saved
        return fn, out

    variants = {
        f"collisions: before ({base})": collide_with(old),
        "collisions: rounds over all slots": collide_with(pairing, floor=10**12),
        "collisions: compacted levels": collide_with(pairing),
    }
    grouping = {
        "grouping: sort (cells.group)": jax.jit(
            lambda p, r: cells.group(cells.cell_index(r, b.sides, b.cells), b.n_cells)
        )
    }
    reach, fraction = regroup.REACH[dim], regroup.FAR_FRACTION[dim]
    for rr, ff in sorted({(reach, fraction), (1, 1 / 4), (2, 1 / 16)}):
        name = f"grouping: regroup reach {rr}, far <= N/{round(1 / ff)}" + (
            " (default)" if (rr, ff) == (reach, fraction) else ""
        )
        grouping[name] = jax.jit(
            lambda p, r, rr=rr, ff=ff: regroup.regroup(p, r, b.sides, b.cells, reach=rr, far_fraction=ff)
        )
    timed = {k: (fn, (u, grid, vmax2), max(1, calls // 5)) for k, (fn, _) in variants.items()}
    for k, fn in grouping.items():
        jax.block_until_ready(fn(previous, r))
        timed[k] = (fn, (previous, r), calls)
    tries: dict[str, list[float]] = {k: [] for k in timed}
    for _ in range(repeats):
        for k, (fn, args, c) in timed.items():
            tries[k].append(_ms(fn, args, c))
    tally = variants["collisions: compacted levels"][1][1]
    label = cells.cell_index(r, b.sides, b.cells)
    far = jnp.zeros(label.shape, bool)
    for a, m in enumerate(b.cells):  # cells crossed along each axis, the shorter way round the box
        crossed = jnp.abs(
            cells.cell_index(r[:, a : a + 1], b.sides[a : a + 1], (m,))
            - cells.cell_index(previous[:, a : a + 1], b.sides[a : a + 1], (m,))
        )
        far = far | (jnp.minimum(crossed, m - crossed) > reach)
    same = {
        k: bool((v[1][1].accepted == tally.accepted) & (v[1][1].candidates == tally.candidates))
        for k, v in variants.items()
    }
    return {
        "dim": dim,
        "particles": n,
        "cells": b.cells,
        "particles_per_cell": n / b.n_cells,
        "candidates_per_step": int(tally.candidates),
        "rounds_per_step": int(tally.rounds),
        "compaction_levels": pairing.levels(min(b.n_cells, n // 2)),
        "same_counts_as_before": same,
        "far_movers_fraction_at_default_reach": float(jnp.mean(far)),
        "distinct_labels": int(jnp.unique(label).size),
        "ms": {k: {"median": statistics.median(v), "low": min(v), "high": max(v)} for k, v in tries.items()},
    }


def replica_scan(dim: int, n: int, per_cell: float, replicas: list[int], repeats: int) -> dict:
    """ns per particle-step of the whole step, vmapped over each replica count on the default device, in turns."""
    params = jd.Params(alpha=1.0, omega0=0.0)
    words = (jnp.uint32(12345), jnp.uint32(678))
    steps = {}
    for count in replicas:
        scene = jd.Scene(
            dim=dim, particles=n, replicas=count, streaming=False, dtype="float32", box=box_of(dim, n, per_cell)
        )
        fn = jax.jit(jax.vmap(lambda s, scene=scene: box.step(scene, s, words, params)))
        keys = jax.random.split(jax.random.key(0), count)
        state = jax.vmap(lambda k, scene=scene: box.init(scene, k))(keys)
        for _ in range(3):
            state = fn(state)
        steps[count] = (fn, state)
    tries: dict[int, list[float]] = {c: [] for c in replicas}
    for _ in range(repeats):
        for count, (fn, state) in steps.items():
            calls = max(2, 4 * 10**5 // (n * count))
            tries[count].append(1e6 * _ms(fn, (state,), calls) / (n * count))
    return {
        "dim": dim,
        "particles": n,
        "ns_per_particle_step": {
            str(c): {"median": statistics.median(v), "low": min(v), "high": max(v)} for c, v in tries.items()
        },
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="2:100000,2:1000000,3:100000", help="comma-separated d:N")
    p.add_argument("--per-cell", type=float, default=20.0, help="mean particles per cell (default 20)")
    p.add_argument("--repeats", type=int, default=5, help="turns of every variant (default 5)")
    p.add_argument("--base", default="0da487a", help="the commit of the engine before (default 0da487a)")
    p.add_argument(
        "--replica-scan", default=None, help="comma-separated replica counts for the step scan (e.g. 1,2,4,8)"
    )
    p.add_argument("--json", default=DEFAULT_JSON, help=f"results file (default {DEFAULT_JSON})")
    args = p.parse_args(argv)
    if not 1 <= args.repeats <= 100:
        p.error(f"--repeats must be in [1, 100], got {args.repeats}")
    if not 1.0 <= args.per_cell <= 1e6:
        p.error(f"--per-cell must be in [1, 1e6], got {args.per_cell}")
    try:
        sizes = [tuple(int(x) for x in item.split(":")) for item in args.sizes.split(",")]
        if not all(len(s) == 2 and s[0] in (2, 3) and 100 <= s[1] <= 10**7 for s in sizes):
            raise ValueError
    except ValueError:
        p.error(f"--sizes must be d:N items with d in (2, 3) and N in [100, 10^7], got {args.sizes!r}")
    info = machine() | {"load_average_start": list(os.getloadavg())}
    rows = []
    for dim, n in sizes:
        row = measure(dim, n, args.per_cell, args.repeats, args.base)
        rows.append(row)
        print(f"\nd={dim} N={n}: {row['candidates_per_step']} candidates, {row['rounds_per_step']} rounds per step")
        for k, v in row["ms"].items():
            print(f"  {k:52s} {v['median']:9.3f} ms ({v['low']:.3f}-{v['high']:.3f})", flush=True)
    scan = None
    if args.replica_scan:
        try:
            counts = [int(x) for x in args.replica_scan.split(",")]
            if not all(1 <= c <= 256 for c in counts):
                raise ValueError
        except ValueError:
            p.error(f"--replica-scan must be comma-separated integers in [1, 256], got {args.replica_scan!r}")
        scan = replica_scan(*sizes[0], args.per_cell, counts, args.repeats)
        print(f"\nwhole step, one device, d={scan['dim']} N={scan['particles']}, ns per particle-step:")
        for c, v in scan["ns_per_particle_step"].items():
            print(f"  R = {c:3s} {v['median']:8.1f} ({v['low']:.1f}-{v['high']:.1f})")
    info["load_average_end"] = list(os.getloadavg())
    _io.write_json(
        args.json,
        {"machine": info, "per_cell": args.per_cell, "repeats": args.repeats, "rows": rows, "replica_scan": scan},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

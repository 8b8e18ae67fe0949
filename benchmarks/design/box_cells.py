"""Design measurements of the box's cells (issue 38, item 1): what grouping the particles by cell costs per time step
on XLA:CPU, and what a per-cell speed bound gains over one global bound.

Grouping alternatives, each jitted and timed on one replica at N = 10^4, 10^5, 10^6 (d = 2, float32 positions,
cells of side DEFAULT_CELL lambda holding ``--per-cell`` particles on average):

- ``argsort``: ``jnp.argsort`` of the int32 cell labels (a stable two-operand sort);
- ``sort u64``: ``lax.sort`` of one packed 64-bit key, cell << bits | index (the order and the sorted cells in one
  operand);
- ``sort u32``: the same packed in 32 bits (it fits while bits(N - 1) + bits(C - 1) <= 32; timed either way, with
  ``fits`` saying whether it could be used);
- each of these on random labels (uniform positions) and on nearly sorted ones: the particles sorted by cell, then
  streamed for one default time step and relabelled, which is what every step of the scene sorts;
- ``counts + cumsum``: the counts per cell by scatter-add and the offsets by a prefix sum (a counting sort's first
  half; its placement needs each particle's rank within its cell, which XLA has no primitive for but a sort);
- ``cells.group``: the scene's grouping as it is (the u32/u64 packed sort, counts and offsets).

The bounds, in the equilibrium gas (uniform positions, a Maxwellian at T = 1/2, exact averages over every pair of
each cell of a snapshot): with cell rates w_c = n_c (n_c - 1) / 2 the fraction of candidates accepted is
sum_c w_c <|g|>_c / sum_c w_c g_c, with g_c = 2 max_c |u| (per cell) or g_c = 2 max |u| (one global bound).
Three snapshots (seeds) per size; medians and spread.

    python benchmarks/design/box_cells.py              # about 3 minutes on the 2-core machine
    python benchmarks/design/box_cells.py --sizes 10000,100000 --repeats 5

Cited by: docs/box.md, "Design measurements".
Decided: the box groups particles by one sort of packed keys (cells.group) and bounds each cell by its own maximum
speed.
Stored results: benchmarks/results/box_cells.json.
Run time: about 3 min.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from dataclasses import dataclass

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines
sys.path.insert(
    0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "performance")
)  # box_throughput

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import baselines  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax import lax  # noqa: E402

from box_throughput import TEMPERATURE, Spread, _call_ms, box_of, resolved_box  # noqa: E402
from jaxdsmc import _io, _pairs, cells  # noqa: E402
from _timing import machine  # noqa: E402

# isort: on

DEFAULT_JSON = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "box_cells.json")


@dataclass(frozen=True)
class GroupingRow:
    """One grouping alternative at one size and input order (milliseconds per call)."""

    alternative: str
    particles: int
    cells: int
    input: str
    fits: bool
    ms: Spread


@dataclass(frozen=True)
class BoundRow:
    """Acceptance fractions of the candidates with a per-cell and a global bound, over the snapshots."""

    particles: int
    per_cell: float
    cells: int
    per_cell_bound: Spread
    global_bound: Spread
    candidates_global_over_per_cell: Spread


def _labels(n: int, per_cell: float, seed: int):
    """Random and nearly sorted cell labels of an equilibrium gas (see the module docstring)."""
    dim = 2
    b = resolved_box(dim, n, per_cell)
    rng = np.random.default_rng(seed)
    sides = np.asarray(b.sides)
    r = (rng.random((n, dim)) * sides).astype(np.float32)
    v = baselines.maxwellian(n, dim, seed + 1).astype(np.float32)
    side32 = jnp.asarray(sides, jnp.float32)
    label = cells.cell_index(jnp.asarray(r), b.sides, b.cells)
    order = np.argsort(np.asarray(label), kind="stable")
    r, v = r[order], v[order]
    moved = cells.wrap(jnp.asarray(r) + jnp.asarray(v) * jnp.float32(b.dt), side32)
    return b, label, cells.cell_index(moved, b.sides, b.cells)


def grouping(n: int, per_cell: float, repeats: int) -> list[GroupingRow]:
    b, random_label, near_label = _labels(n, per_cell, 0)
    n_cells = b.n_cells
    bits = max(1, (n - 1).bit_length())
    fits32 = bits + max(1, (n_cells - 1).bit_length()) <= 32
    calls = max(2, 2 * 10**5 // n)

    def packed(key_type):
        def sort(label):
            index = jnp.arange(n, dtype=key_type)
            return lax.sort((label.astype(key_type) << key_type(bits)) | index)

        return sort

    def counts(label):
        count = _pairs.segment_sum(jnp.ones((n,), jnp.int32), label, n_cells)
        return count, jnp.cumsum(count) - count

    sorts = {
        "argsort": (jnp.argsort, True),
        "sort u64": (packed(jnp.uint64), True),
        "sort u32": (packed(jnp.uint32), fits32),
    }
    inputs = (("random", random_label), ("nearly sorted", near_label))
    cases = [(name, kind, fits, fn, label) for name, (fn, fits) in sorts.items() for kind, label in inputs]
    cases.append(("counts + cumsum", "nearly sorted", True, counts, near_label))
    cases += [("cells.group", kind, True, lambda lab: cells.group(lab, n_cells), label) for kind, label in inputs]
    compiled = []
    for name, kind, fits, fn, label in cases:
        fn = jax.jit(fn)
        jax.block_until_ready(fn(label))  # compiles
        compiled.append((name, kind, fits, fn, label))
    tries: list[list[float]] = [[] for _ in compiled]
    for _ in range(repeats):  # in turns: every alternative's median spans the same drift of the machine's load
        for out, (_, _, _, fn, label) in zip(tries, compiled, strict=True):
            out.append(_call_ms(fn, (label,), calls))
    return [
        GroupingRow(name, n, n_cells, kind, fits, Spread.of(t))
        for (name, kind, fits, _, _), t in zip(compiled, tries, strict=True)
    ]


def _acceptance(n: int, per_cell: float, seed: int) -> tuple[float, float]:
    """(per-cell, global) acceptance fractions of one equilibrium snapshot (module docstring)."""
    dim = 2
    b = resolved_box(dim, n, per_cell)
    rng = np.random.default_rng(seed)
    r = rng.random((n, dim)) * np.asarray(b.sides)
    v = baselines.maxwellian(n, dim, seed + 1)
    label = baselines.box_cell_index(r, b.sides, b.cells)
    order = np.argsort(label, kind="stable")
    label, v = label[order], v[order]
    count = np.bincount(label, minlength=b.n_cells)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    speed = np.sqrt((v * v).sum(1))
    g_cell = 2 * np.maximum.reduceat(speed, start[count > 0]) if np.any(count > 0) else np.zeros(0)
    occupied = count[count > 0]
    # the sum of |g| over the pairs of every cell, cells padded to the largest count, in chunks of cells
    width = int(occupied.max())
    firsts = start[count > 0]
    sum_g = np.zeros(occupied.size)
    chunk = max(1, 2**20 // width**2)
    for lo in range(0, occupied.size, chunk):
        hi = min(lo + chunk, occupied.size)
        slot = np.arange(width)
        rows = firsts[lo:hi, None] + slot
        valid = slot < occupied[lo:hi, None]
        u = np.where(valid[..., None], v[np.minimum(rows, n - 1)], np.nan)
        g = np.linalg.norm(u[:, :, None] - u[:, None, :], axis=-1)
        sum_g[lo:hi] = np.nansum(np.triu(np.nan_to_num(g, nan=0.0), 1), axis=(1, 2))
    pairs = occupied * (occupied - 1) / 2
    numerator = sum_g.sum()  # sum_c w_c <|g|>_c
    return numerator / float((pairs * g_cell).sum()), numerator / float(pairs.sum() * 2 * speed.max())


def bounds(n: int, per_cell: float, snapshots: int) -> BoundRow:
    pairs = [_acceptance(n, per_cell, 10 + k) for k in range(snapshots)]
    cell, glob = (np.array(x) for x in zip(*pairs, strict=True))
    b = resolved_box(2, n, per_cell)
    return BoundRow(n, n / b.n_cells, b.n_cells, Spread.of(cell), Spread.of(glob), Spread.of(cell / glob))


def measured_acceptance(n: int, per_cell: float) -> dict:
    """The acceptance of the scene itself (per-cell bounds raised after collisions) over a short run, with its
    rounds per step and candidates per cell per step."""
    scene = jd.Scene(
        dim=2, particles=n, replicas=len(jax.devices()), streaming=False, dtype="float32", box=box_of(2, n, per_cell)
    )
    b = scene.box
    run = jd.simulate(scene, jd.Params(alpha=1.0, omega0=0.0), time=2.5 * b.sample_steps * b.dt, seed=0, progress=False)
    s = run.states
    steps = float(np.sum(s.steps))
    return {
        "particles": n,
        "cells": b.n_cells,
        "acceptance": float(np.sum(s.collisions) / np.sum(s.candidates)),
        "rounds_per_step": float(np.sum(s.rounds)) / steps,
        "candidates_per_cell_per_step": float(np.sum(s.candidates)) / (steps * b.n_cells),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="10000,100000,1000000", help="comma-separated N (d = 2)")
    p.add_argument("--per-cell", type=float, default=20.0, help="mean particles per default cell (default 20)")
    p.add_argument("--bound-per-cell", default="5,20,50", help="particles per cell of the bound comparison")
    p.add_argument("--repeats", type=int, default=3, help="repeats of every timing, snapshots of every bound")
    p.add_argument("--json", default=DEFAULT_JSON, help=f"results file (default {DEFAULT_JSON})")
    args = p.parse_args(argv)
    try:
        sizes = [int(x) for x in args.sizes.split(",")]
        bound_per_cell = [float(x) for x in args.bound_per_cell.split(",")]
    except ValueError:
        p.error(f"--sizes and --bound-per-cell must be comma-separated numbers, got {args.sizes!r}")
    if not all(100 <= n <= 10**8 for n in sizes):
        p.error(f"--sizes must be in [100, 10^8], got {sizes}")
    if not all(math.isfinite(x) and 2 <= x <= 1e4 for x in [*bound_per_cell, args.per_cell]):
        p.error("--per-cell and --bound-per-cell must be in [2, 10^4]")
    if not 1 <= args.repeats <= 100:
        p.error(f"--repeats must be in [1, 100], got {args.repeats}")
    info = machine() | {"load_average_start": list(os.getloadavg())}
    print(f"# {info['cpu']}, {info['cores']} cores, JAX {info['jax']} on {info['devices']} CPU devices", flush=True)
    rows: list[GroupingRow] = []
    for n in sizes:
        rows += grouping(n, args.per_cell, args.repeats)
        for r in rows[-9:]:
            print(f"# N={n} {r.alternative:16s} {r.input:14s} {r.ms.median:9.3f} ms", flush=True)
    bound_rows = [bounds(n, pc, args.repeats) for n in sizes for pc in bound_per_cell]
    measured = [measured_acceptance(n, args.per_cell) for n in sizes if n <= 10**5]
    info["load_average_end"] = list(os.getloadavg())
    _io.write_json(
        args.json,
        {
            "machine": info,
            "temperature": TEMPERATURE,
            "per_cell": args.per_cell,
            "repeats": args.repeats,
            "grouping": [dataclasses.asdict(r) for r in rows],
            "bounds": [dataclasses.asdict(r) for r in bound_rows],
            "measured_acceptance": measured,
        },
    )
    print("\ngrouping (ms per call: median (min-max))")
    print(f"{'alternative':16s} {'input':14s}" + "".join(f"{'N=' + str(n):>28s}" for n in sizes))
    keys = dict.fromkeys((r.alternative, r.input) for r in rows)
    for alt, kind in keys:
        cells_ = []
        for n in sizes:
            (r,) = [x for x in rows if (x.alternative, x.input, x.particles) == (alt, kind, n)]
            mark = "" if r.fits else "*"
            cells_.append(f"{r.ms.median:9.3f}{mark:1s} ({r.ms.low:.2f}-{r.ms.high:.2f})")
        print(f"{alt:16s} {kind:14s}" + "".join(f"{c:>28s}" for c in cells_))
    print("* the u32 key does not fit at this N and cell count (timed for comparison)")
    print("\nacceptance of candidates: per-cell bound, global bound (median (min-max) of the snapshots)")
    for r in bound_rows:
        print(
            f"N={r.particles:8d} n/cell={r.per_cell:5.1f}  per-cell {r.per_cell_bound.median:.4f} "
            f"({r.per_cell_bound.low:.4f}-{r.per_cell_bound.high:.4f})  global {r.global_bound.median:.4f} "
            f"({r.global_bound.low:.4f}-{r.global_bound.high:.4f})  "
            f"candidates x{r.candidates_global_over_per_cell.median:.2f}"
        )
    for m in measured:
        print(
            f"scene N={m['particles']}: acceptance {m['acceptance']:.4f}, rounds/step {m['rounds_per_step']:.1f}, "
            f"candidates per cell per step {m['candidates_per_cell_per_step']:.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

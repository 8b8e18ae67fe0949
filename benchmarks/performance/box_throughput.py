"""Throughput of the gas in a box (issue 38, item 6): the JAX box (``jaxdsmc.simulate`` of a ``Scene(box=Box(...))``,
float32, one replica per device unless told) against the serial Numba port of the same scheme
(``baselines.box_steps``, float64, one core), measured side by side in one run, and where the time of one JAX step
goes (its jitted pieces timed in isolation).

The gas is the elastic equilibrium (alpha = 1, no streaming, uniform positions, a Maxwellian at T = 1/2) in a
square (cubic) periodic box whose default cells (side lambda / 4) hold ``--per-cell`` particles on average, at the
default time step (0.2 tau_c). Particle-steps are N x steps x replicas; collisions the accepted candidates. Each
measurement runs ``--repeats`` times: the medians are reported with the spread (min, max); the machine is shared,
so its load average is recorded with the results.

    python benchmarks/performance/box_throughput.py  # N = 10^5, 10^6 (d = 2), 10^5 (d = 3) and the breakdown: ~5 min
    python benchmarks/performance/box_throughput.py --quick    # N = 10^4 (d = 2) and the breakdown at 10^4: ~1 min

The JAX run's first sweep is timed with its compilation (``Run.compile_time``), so its rates count the sweeps
after the first: particle-steps exactly, collisions in proportion to the steps (the gas is stationary). The two
implementations' repeats alternate, so that both see the same drift of the machine's load.

The breakdown times, on one replica at N = 10^5 (d = 2), each piece of ``box.step`` jitted alone (the pieces run
in turns, ``--repeats`` times): streaming and wrap, the cell labels, ``cells.group`` (and within it the packed
sort, and the counts and offsets), the reorder gathers, the per-cell max, ``pairing.collide_cells`` (its rounds
and its cost per candidate), the fold, and the whole step. Pieces timed alone need not add up to the step (XLA
fuses the step as a whole). The levers of the collisions and of the grouping are measured one by one in
``benchmarks/design/box_levers.py``.

Cited by: docs/performance.md, "The box", and docs/box.md, "Design measurements".
Stored results: benchmarks/results/box_throughput.json, benchmarks/results/box_throughput_1device.json,
benchmarks/results/box_throughput_quick.json.
Run time: about 5 min (--quick about 1 min).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import resource
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import baselines  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax import lax  # noqa: E402

from jaxdsmc import _io, _pairs, box, cells, dynamics, geometry, pairing  # noqa: E402
from _timing import machine  # noqa: E402

# isort: on

TEMPERATURE = 0.5
DEFAULT_JSON = os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "box_throughput.json"
)


@dataclass(frozen=True)
class Spread:
    """The median of repeated measurements with their smallest and largest values."""

    median: float
    low: float
    high: float

    @classmethod
    def of(cls, values) -> Spread:
        values = [float(v) for v in values]
        return cls(median=statistics.median(values), low=min(values), high=max(values))


@dataclass(frozen=True)
class ThroughputRow:
    """One implementation at one size: rates over the repeats, the collision frequency per particle over all
    repeats (with its Poisson standard error) against the Boltzmann rate beta <|g|>, and the memory."""

    implementation: str
    dim: int
    particles: int
    replicas: int
    dtype: str
    cells: tuple
    particles_per_cell: float
    dt: float
    steps_per_repeat: int
    particle_steps_per_s: Spread
    collisions_per_s: Spread
    candidates_per_s: Spread
    rounds_per_step: float | None
    collision_frequency: float
    collision_frequency_error: float
    boltzmann_frequency: float
    compile_s: float
    seconds_per_repeat: Spread
    step_bytes_per_particle: float | None
    peak_rss_mb: float


@dataclass(frozen=True)
class Piece:
    """One jitted piece of the JAX step, timed in isolation (milliseconds per call)."""

    name: str
    ms: Spread
    share_of_step: float


def box_of(dim: int, n: int, per_cell: float) -> geometry.Box:
    """A square (cubic) box whose cells of side ``DEFAULT_CELL`` lambda would hold ``per_cell`` particles on
    average: sides of m such cells, m^d about N / per_cell (the scene's default cells may differ, for example
    where they would hold too few particles: ``resolved_box``)."""
    m = max(1, round((n / per_cell) ** (1 / dim)))
    side = m * geometry.DEFAULT_CELL * geometry.mean_free_path(dim)
    return geometry.Box(sides=(side,) * dim, temperature=TEMPERATURE)


def resolved_box(dim: int, n: int, per_cell: float) -> geometry.Box:
    """``box_of`` with the defaults a scene of N particles gives it (its cells, time step and sweep)."""
    return jd.Scene(dim=dim, particles=n, box=box_of(dim, n, per_cell)).box


def boltzmann_frequency(dim: int) -> float:
    """beta <|g|> of the Maxwellian at ``TEMPERATURE``: beta sqrt(2) <|v|>."""
    return baselines.BETA[dim] * math.sqrt(2) * geometry.mean_speed(dim, TEMPERATURE)


def _scene(dim: int, n: int, replicas: int, per_cell: float) -> jd.Scene:
    return jd.Scene(
        dim=dim, particles=n, replicas=replicas, streaming=False, dtype="float32", box=box_of(dim, n, per_cell)
    )


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _step_bytes(scene: jd.Scene) -> float:
    """Bytes per particle of one compiled JAX step of one replica: its arguments (the state) and temporaries."""
    params = jd.Params(alpha=1.0, omega0=0.0)
    state = jax.eval_shape(lambda k: box.init(scene, k), jax.random.key(0))
    words = (jnp.uint32(1), jnp.uint32(2))
    compiled = jax.jit(lambda s: box.step(scene, s, words, params)).lower(state).compile()
    mem = compiled.memory_analysis()
    if mem is None:
        return float("nan")
    return (mem.argument_size_in_bytes + mem.temp_size_in_bytes) / scene.particles


@dataclass(frozen=True)
class Sample:
    """One timed repeat: the seconds it took, the particle-steps, collisions and candidates inside them, and over
    the whole run the collisions, the simulated time (summed over replicas) and the rounds per step."""

    seconds: float
    particle_steps: float
    collisions: float
    candidates: float
    all_collisions: int
    all_time: float
    rounds_per_step: float | None


@dataclass(frozen=True)
class Prepared:
    """An implementation compiled and paced at one size: ``once(k)`` times its k-th repeat."""

    implementation: str
    replicas: int
    dtype: str
    box: geometry.Box
    steps_per_repeat: int
    compile_s: float
    step_bytes_per_particle: float | None
    once: Callable[[int], Sample]


def prepare_jax(dim: int, n: int, replicas: int, per_cell: float, seconds: float) -> Prepared:
    scene = _scene(dim, n, replicas, per_cell)
    b = scene.box
    params = jd.Params(alpha=1.0, omega0=0.0)
    sweep = b.sample_steps * b.dt
    # compiles with the first sweep; the second sweep alone paces the measured runs
    pace = jd.simulate(scene, params, time=1.5 * sweep, seed=0, progress=False, chunks=1)
    per_sweep = max(pace.wall_time - pace.compile_time, 1e-6)
    sweeps = max(2, math.ceil(seconds / per_sweep)) + 1

    def once(k: int) -> Sample:
        # half a sweep short of the target: the accumulated time never falls an ulp short of it (one more sweep)
        run = jd.simulate(scene, params, time=(sweeps - 0.5) * sweep, seed=1 + k, progress=False, chunks=4)
        s = run.states
        steps = np.asarray(s.steps)
        timed = steps - b.sample_steps  # the first sweep ran inside compile_time
        fraction = float(timed.sum() / steps.sum())
        return Sample(
            seconds=run.wall_time - run.compile_time,
            particle_steps=float(n * timed.sum()),
            collisions=fraction * float(np.sum(s.collisions)),
            candidates=fraction * float(np.sum(s.candidates)),
            all_collisions=int(np.sum(s.collisions)),
            all_time=float(np.sum(np.asarray(s.time))),
            rounds_per_step=float(np.sum(s.rounds) / steps.sum()),
        )

    return Prepared(
        "jaxdsmc", replicas, "float32", b, sweeps * b.sample_steps, pace.compile_time, _step_bytes(scene), once
    )


def prepare_numba(dim: int, n: int, per_cell: float, seconds: float) -> Prepared:
    b = resolved_box(dim, n, per_cell)
    rng = np.random.default_rng(0)
    r = rng.random((n, dim)) * np.asarray(b.sides)
    v = baselines.maxwellian(n, dim, 1)
    v *= math.sqrt(TEMPERATURE * n * dim / (v * v).sum())  # exactly at the temperature, as jaxdsmc starts
    start = time.perf_counter()
    baselines.box_steps(r, v, b.sides, b.cells, b.dt, 1, 1.0, 0.0, 0)  # compiles (or loads the cache)
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    baselines.box_steps(r, v, b.sides, b.cells, b.dt, 2, 1.0, 0.0, 0)
    steps = max(2, math.ceil(seconds / ((time.perf_counter() - start) / 2)))

    def once(k: int) -> Sample:
        start = time.perf_counter()
        out = baselines.box_steps(r, v, b.sides, b.cells, b.dt, steps, 1.0, 0.0, 1 + k)
        return Sample(
            seconds=time.perf_counter() - start,
            particle_steps=float(n * steps),
            collisions=float(out.accepted),
            candidates=float(out.candidates),
            all_collisions=out.accepted,
            all_time=steps * b.dt,
            rounds_per_step=None,
        )

    name = "numba" if baselines.numba is not None else "python"
    return Prepared(name, 1, "float64", b, steps, compile_s, None, once)


def measure(dim: int, n: int, replicas: int, per_cell: float, seconds: float, repeats: int) -> list[ThroughputRow]:
    """The Numba port and the JAX box at one size, their repeats interleaved (the machine's load drifts)."""
    impls = [prepare_numba(dim, n, per_cell, seconds), prepare_jax(dim, n, replicas, per_cell, seconds)]
    samples: list[list[Sample]] = [[] for _ in impls]
    for k in range(repeats):
        for impl, out in zip(impls, samples, strict=True):
            out.append(impl.once(k))
    rows = []
    for impl, out in zip(impls, samples, strict=True):
        b = impl.box
        collisions = sum(x.all_collisions for x in out)
        sim_time = sum(x.all_time for x in out)
        rounds = [x.rounds_per_step for x in out if x.rounds_per_step is not None]
        rows.append(
            ThroughputRow(
                implementation=impl.implementation,
                dim=dim,
                particles=n,
                replicas=impl.replicas,
                dtype=impl.dtype,
                cells=b.cells,
                particles_per_cell=n / b.n_cells,
                dt=b.dt,
                steps_per_repeat=impl.steps_per_repeat,
                particle_steps_per_s=Spread.of(x.particle_steps / x.seconds for x in out),
                collisions_per_s=Spread.of(x.collisions / x.seconds for x in out),
                candidates_per_s=Spread.of(x.candidates / x.seconds for x in out),
                rounds_per_step=statistics.median(rounds) if rounds else None,
                collision_frequency=2 * collisions / (n * sim_time),
                collision_frequency_error=2 * math.sqrt(collisions) / (n * sim_time),
                boltzmann_frequency=boltzmann_frequency(dim),
                compile_s=impl.compile_s,
                seconds_per_repeat=Spread.of(x.seconds for x in out),
                step_bytes_per_particle=impl.step_bytes_per_particle,
                peak_rss_mb=_rss_mb(),
            )
        )
    return rows


def _call_ms(fn: Callable, args: tuple, calls: int) -> float:
    """Milliseconds per call of the compiled ``fn(*args)`` over ``calls`` calls."""
    start = time.perf_counter()
    for _ in range(calls):
        out = fn(*args)
    jax.block_until_ready(out)
    return 1e3 * (time.perf_counter() - start) / calls


def _timed(fn: Callable, *args, repeats: int, calls: int) -> tuple[Spread, object]:
    """Milliseconds per call of a jitted ``fn(*args)`` over ``repeats`` tries of ``calls`` calls, after a first
    (compiling) call; also the output."""
    out = jax.block_until_ready(fn(*args))
    return Spread.of(_call_ms(fn, args, calls) for _ in range(repeats)), out


def breakdown(dim: int, n: int, per_cell: float, repeats: int) -> tuple[list[Piece], dict]:
    """The pieces of one JAX step (one replica, each jitted alone) on an equilibrium state in cell order: all
    compiled first, then timed in turns (every turn times each piece once), so that each piece's median spans the
    same drift of the machine's load."""
    scene = jd.Scene(dim=dim, particles=n, replicas=1, streaming=False, dtype="float32", box=box_of(dim, n, per_cell))
    b = scene.box
    params = jd.Params(alpha=1.0, omega0=0.0)
    words = (jnp.uint32(12345), jnp.uint32(678))
    step = jax.jit(lambda s: box.step(scene, s, words, params))
    state = box.init(scene, jax.random.key(0))
    for _ in range(3):  # in cell order, as the scene's steps find it
        state = step(state)
    dtau = jnp.asarray(b.dt, jnp.float64)
    sides = jnp.asarray(b.sides, jnp.float32)
    bits = max(1, (n - 1).bit_length())
    key_type = jnp.uint64 if bits + max(1, (b.n_cells - 1).bit_length()) > 32 else jnp.uint32
    calls = max(2, 10**6 // n)
    one, zero = jnp.float32(1.0), jnp.float32(0.0)
    compiled: list[tuple[str, Callable, tuple, int]] = []

    def piece(name, fn, *args, k=calls):
        fn = jax.jit(fn)
        out = jax.block_until_ready(fn(*args))  # compiles (a stand-in of pairing's words is traced here)
        compiled.append((name, fn, args, k))
        return out

    def collide(u, g, m):
        return pairing.collide_cells(scene, u, g, m, dtau, words, one, zero)

    r, u = state.positions, state.velocities
    r = piece("stream + wrap", lambda r, u: cells.wrap(r + u * dtau.astype(u.dtype), sides), r, u)
    label = piece("cell labels", lambda r: cells.cell_index(r, b.sides, b.cells), r)
    grid = piece("group (cells.group)", lambda lab: cells.group(lab, b.n_cells), label)
    piece(
        "  of which the sort",
        lambda lab: lax.sort((lab.astype(key_type) << key_type(bits)) | jnp.arange(n, dtype=key_type)),
        label,
    )
    piece(
        "  of which counts + cumsum",
        lambda lab: jnp.cumsum(_pairs.segment_sum(jnp.ones((n,), jnp.int32), lab, b.n_cells)),
        label,
    )
    r, u = piece("reorder gathers", lambda r, u, o: (_pairs.take(r, o), _pairs.take(u, o)), r, u, grid.order)
    vmax2 = piece("per-cell max", lambda u, c: cells.cell_max(dynamics.squared_norm(u), c, b.n_cells), u, grid.cell)
    few = max(1, calls // 10)
    collided = piece("collisions (pairing.collide_cells)", collide, u, grid, vmax2, k=few)
    piece("fold", lambda s: box.fold(scene, s, params), state)
    compiled.append(("whole step (box.step)", step, (state,), few))
    tries: dict[str, list[float]] = {name: [] for name, *_ in compiled}
    for _ in range(repeats):
        for name, fn, args, k in compiled:
            tries[name].append(_call_ms(fn, args, k))
    pieces = {name: Spread.of(t) for name, t in tries.items()}
    whole = pieces["whole step (box.step)"].median
    rows = [Piece(name=k, ms=v, share_of_step=v.median / whole) for k, v in pieces.items()]
    tally = collided[1]
    rounds = int(tally.rounds)
    ms = pieces["collisions (pairing.collide_cells)"].median
    info = {
        "dim": dim,
        "particles": n,
        "cells": b.cells,
        "particles_per_cell": n / b.n_cells,
        "rounds_per_step": rounds,
        "candidates_per_step": int(tally.candidates),
        "accepted_per_step": int(tally.accepted),
        "ms_per_round": ms / max(rounds, 1),
        "ns_per_candidate": 1e6 * ms / max(int(tally.candidates), 1),
    }
    return rows, info


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="N = 10^4 (d = 2) only, and the breakdown at 10^4")
    p.add_argument("--sizes", default=None, help="comma-separated d:N, default 2:100000,2:1000000,3:100000")
    p.add_argument("--per-cell", type=float, default=20.0, help="mean particles per default cell (default 20)")
    p.add_argument("--replicas", type=int, default=None, help="JAX replicas (default: one per device)")
    p.add_argument("--seconds", type=float, default=3.0, help="measuring time per repeat (default 3)")
    p.add_argument("--repeats", type=int, default=3, help="repeats of every measurement (default 3)")
    p.add_argument("--breakdown-n", type=int, default=None, help="N of the step breakdown (default 10^5, quick 10^4)")
    p.add_argument("--json", default=DEFAULT_JSON, help=f"results file (default {DEFAULT_JSON})")
    args = p.parse_args(argv)
    replicas = args.replicas if args.replicas is not None else len(jax.devices())
    for name, value, lo, hi in (
        ("--per-cell", args.per_cell, 1.0, 1e6),
        ("--replicas", replicas, 1, 4096),
        ("--seconds", args.seconds, 0.01, 3600.0),
        ("--repeats", args.repeats, 1, 100),
    ):
        if not (math.isfinite(value) and lo <= value <= hi):
            p.error(f"{name} must be in [{lo}, {hi}], got {value}")
    try:
        if args.sizes is not None:
            sizes = [tuple(int(x) for x in item.split(":")) for item in args.sizes.split(",")]
        else:
            sizes = [(2, 10_000)] if args.quick else [(2, 100_000), (2, 1_000_000), (3, 100_000)]
        if not all(len(s) == 2 and s[0] in (2, 3) and 2 <= s[1] <= 10**8 for s in sizes):
            raise ValueError
    except ValueError:
        p.error(f"--sizes must be d:N items with d in (2, 3) and N in [2, 10^8], got {args.sizes!r}")
    breakdown_n = args.breakdown_n or (10_000 if args.quick else 100_000)
    if not 2 <= breakdown_n <= 10**8:
        p.error(f"--breakdown-n must be in [2, 10^8], got {breakdown_n}")
    info = machine() | {"load_average_start": list(os.getloadavg())}
    print(f"# {info['cpu']}, {info['cores']} cores, JAX {info['jax']} on {info['devices']} CPU devices", flush=True)
    rows: list[ThroughputRow] = []
    ratios = []
    for dim, n in sizes:
        ref, row = measure(dim, n, replicas, args.per_cell, args.seconds, args.repeats)
        _print(ref)
        _print(row)
        rows += [ref, row]
        ratios.append(
            {
                "dim": dim,
                "particles": n,
                "particle_steps_jax_over_numba": row.particle_steps_per_s.median / ref.particle_steps_per_s.median,
                "collisions_jax_over_numba": row.collisions_per_s.median / ref.collisions_per_s.median,
            }
        )
    pieces, where = breakdown(2, breakdown_n, args.per_cell, args.repeats)
    info["load_average_end"] = list(os.getloadavg())
    _io.write_json(
        args.json,
        {
            "machine": info,
            "alpha": 1.0,
            "temperature": TEMPERATURE,
            "per_cell": args.per_cell,
            "repeats": args.repeats,
            "rows": [dataclasses.asdict(r) for r in rows],
            "ratios": ratios,
            "breakdown": {"pieces": [dataclasses.asdict(x) for x in pieces], **where},
        },
    )
    print("\nimpl      d        N   R  n/cell  particle-steps/s (min-max)      collisions/s (min-max)   rounds/step")
    for r in rows:
        ps, cs = r.particle_steps_per_s, r.collisions_per_s
        rounds = f"{r.rounds_per_step:8.1f}" if r.rounds_per_step is not None else "       -"
        print(
            f"{r.implementation:8s} {r.dim:2d} {r.particles:8d} {r.replicas:3d} {r.particles_per_cell:6.1f}  "
            f"{ps.median:9.3e} ({ps.low:.2e}-{ps.high:.2e})  {cs.median:9.3e} ({cs.low:.2e}-{cs.high:.2e}) {rounds}"
        )
    for q in ratios:
        print(
            f"# d={q['dim']} N={q['particles']}: JAX / Numba = {q['particle_steps_jax_over_numba']:.3f} "
            f"(particle-steps), {q['collisions_jax_over_numba']:.3f} (collisions)"
        )
    print(f"\nstep breakdown, d=2 N={breakdown_n}, one replica (ms per call: median (min-max), share of the step)")
    for x in pieces:
        print(f"  {x.name:36s} {x.ms.median:9.3f} ({x.ms.low:.3f}-{x.ms.high:.3f})  {100 * x.share_of_step:5.1f}%")
    print(
        f"  rounds/step {where['rounds_per_step']}, candidates/step {where['candidates_per_step']}, "
        f"{where['ns_per_candidate']:.0f} ns of collide_cells per candidate"
    )
    return 0


def _print(row: ThroughputRow) -> None:
    print(
        f"# {row.implementation} d={row.dim} N={row.particles} R={row.replicas}: "
        f"{row.particle_steps_per_s.median:.3e} particle-steps/s, {row.collisions_per_s.median:.3e} collisions/s, "
        f"frequency {row.collision_frequency:.4f} +- {row.collision_frequency_error:.4f} "
        f"(beta <|g|> {row.boltzmann_frequency:.4f})",
        flush=True,
    )


if __name__ == "__main__":
    sys.exit(main())

"""Collision throughput of jaxdsmc against a plain NumPy and a serial Numba implementation of the same
algorithm (benchmarks/baselines.py), and against the serial Numba loop with the tighter majorant of speed classes
(``baselines.classes_steady``, 6 classes, its fastest on this machine: benchmarks/design/serial_classes.py), measured
side by side in one run, after compilation.

The scene is the steady state of the HCS (accelerating streaming) at alpha = 0.6 from a Maxwellian at
T = 1/2. Proposals are the candidate pairs processed (tested for acceptance), collisions the accepted ones.

    python benchmarks/performance/throughput.py --quick              # N = 10^4, R = 16, float32: under a minute
    python benchmarks/performance/throughput.py --json out.json      # the full grid

The baselines are serial: they run one replica; their rates do not depend on the number of replicas.

Cited by: docs/performance.md, "Collision throughput".
Stored results: benchmarks/results/throughput.json, benchmarks/results/throughput_classes/.
Run time: under a minute with --quick; the full grid not measured.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # benchmarks/: _timing, baselines

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import baselines  # noqa: E402
import numpy as np  # noqa: E402
from _timing import machine  # noqa: E402

from jaxdsmc import _io  # noqa: E402

# isort: on

ALPHA = 0.6


def jaxdsmc_row(
    dim: int, n: int, replicas: int, dtype: str, seconds: float, pairs: int | None = None, alpha: float = ALPHA
) -> dict:
    scene = jd.Scene(dim=dim, particles=n, replicas=replicas, dtype=dtype, streaming=alpha < 1, pairs=pairs)
    omega0 = float(jd.theory.zeta0(alpha, dim)) / 2
    params = jd.Params(alpha=alpha, omega0=omega0)
    # the first run compiles; a second, short one measures the pace for sizing the measured run
    compile_s = jd.simulate(scene, params, time=0.1, progress=False).compile_time
    pace = jd.simulate(scene, params, time=2.0, progress=False, chunks=4)
    per_time = max(pace.wall_time - pace.compile_time, 1e-6) / 2.0
    run = jd.simulate(scene, params, time=max(1.0, seconds / per_time), progress=False, chunks=4)
    elapsed = run.wall_time - run.compile_time
    s = run.states
    return {
        "implementation": "jaxdsmc",
        "alpha": alpha,
        "dim": dim,
        "particles": n,
        "replicas": replicas,
        "dtype": dtype,
        "pairs_per_step": scene.pairs,
        "proposals_per_s": float(np.sum(s.candidates)) / elapsed,
        "collisions_per_s": float(np.sum(s.collisions)) / elapsed,
        "compile_s": compile_s,
        "seconds": elapsed,
    }


#: The serial baselines by name; "numba-classes" is the speed-class loop with 6 classes.
BASELINES = {
    "numpy": baselines.numpy_steady,
    "numba": baselines.numba_steady,
    "numba-classes": lambda v, alpha, omega0, count, seed: baselines.classes_steady(v, alpha, omega0, count, seed, 6),
}


def baseline_row(name: str, dim: int, n: int, seconds: float) -> dict:
    fn = BASELINES[name]
    omega0 = float(jd.theory.zeta0(ALPHA, dim)) / 2
    v = baselines.maxwellian(n, dim, 0)
    start = time.perf_counter()
    fn(v.copy(), ALPHA, omega0, 2000, 0)  # compile (numba) / warm up
    compile_s = time.perf_counter() - start
    count = 200_000
    while True:
        start = time.perf_counter()
        cand, acc, _ = fn(v.copy(), ALPHA, omega0, count, 1)
        elapsed = time.perf_counter() - start
        if elapsed > seconds / 3 or count > 10**9:
            break
        count *= 4
    return {
        "implementation": name,
        "dim": dim,
        "particles": n,
        "replicas": 1,
        "dtype": "float64",
        "proposals_per_s": cand / elapsed,
        "collisions_per_s": acc / elapsed,
        "compile_s": compile_s,
        "seconds": elapsed,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="N = 10^4, R = 16, float32, alpha = 0.6 only")
    p.add_argument("--json", default=None, help="write the rows and the machine to this file")
    p.add_argument("--seconds", type=float, default=None, help="measuring time per row (default 4, quick 3)")
    args = p.parse_args(argv)
    seconds = args.seconds or (3.0 if args.quick else 4.0)
    rows = []
    if args.quick:
        configs = [(2, 10_000, 16, "float32")]
        base = [(2, 10_000)]
    else:
        configs = [
            (2, n, r, dt) for n in (1_000, 10_000, 100_000) for r in (1, 16, 64) for dt in ("float32", "float64")
        ]
        configs.append((3, 10_000, 16, "float32"))
        base = [(2, n) for n in (1_000, 10_000, 100_000)] + [(3, 10_000)]
    info = machine()
    print(f"# {info['cpu']}, {info['cores']} cores, JAX {info['jax']} on {info['devices']} CPU devices", flush=True)
    for dim, n in base:
        for name in BASELINES:
            if name == "numba-classes" and baselines.numba is None:
                print("# numba-classes skipped: numba is not installed")
                continue
            try:
                rows.append(baseline_row(name, dim, n, seconds))
            except ImportError as exc:
                print(f"# {name} skipped: {exc}")
                continue
            _print(rows[-1])
    for dim, n, r, dt in configs:
        rows.append(jaxdsmc_row(dim, n, r, dt, seconds))
        _print(rows[-1])
    for base, key in (("numba", "collisions_vs_numba"), ("numba-classes", "collisions_vs_numba_classes")):
        ref = {(r["dim"], r["particles"]): r for r in rows if r["implementation"] == base}
        for r in rows:
            if (r["dim"], r["particles"]) in ref:
                r[key] = r["collisions_per_s"] / ref[(r["dim"], r["particles"])]["collisions_per_s"]
    if args.json:  # written before the table is printed: what it shows is on disk
        _io.write_json(args.json, {"machine": info, "alpha": ALPHA, "rows": rows})
    print("\nimplementation  d      N   R  dtype    proposals/s  collisions/s  vs numba  vs classes  compile s")
    for r in rows:
        print(
            f"{r['implementation']:14s} {r['dim']:2d} {r['particles']:6d} {r['replicas']:3d}  {r['dtype']:7s} "
            f"{r['proposals_per_s']:12.3e} {r['collisions_per_s']:13.3e} "
            f"{r.get('collisions_vs_numba', float('nan')):8.2f}"
            f"{r.get('collisions_vs_numba_classes', float('nan')):11.2f}"
            f"  {r['compile_s']:8.2f}"
        )
    return 0


def _print(row: dict) -> None:
    print(
        f"# {row['implementation']} d={row['dim']} N={row['particles']} R={row['replicas']} {row['dtype']}: "
        f"{row['collisions_per_s']:.3e} collisions/s",
        flush=True,
    )


if __name__ == "__main__":
    sys.exit(main())

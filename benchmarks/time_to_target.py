"""The time to a 1% eta*: `jaxdsmc viscosity --alpha 0.6 --target-error 0.01` at its defaults, over seeds, then
the serial Numba loop's rate for the machine's pace.

Each seed runs twice in turn: first with an empty compilation cache (JAXDSMC_CACHE, a new directory: a first run
on a machine), then with the cache that run filled (every later run of the same scene shapes). ``--folds 20 40``
also runs each at 40 steps per fold (`--steps-per-fold 40`; the default is N / K = 20), as measured on
2026-12-23 (``benchmarks/results/time_to_target.json``, from before the cache, whose runs are the cold ones here).

Where a run stops scatters with its error estimate's own noise (16 replicas), so one seed's time says little:
this reports each seed's stop, eta* and wall time and the medians (docs/performance.md, "Time to a 1% eta*").

    python benchmarks/time_to_target.py [--seeds 5] [--json benchmarks/results/time_to_target_cache.json]  # ~9 min
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from jaxdsmc import _io  # JSON only: this process never starts JAX (the runs are subprocesses)

HERE = os.path.dirname(os.path.abspath(__file__))
CACHES = ("cold", "warm")


def _command(seed: int, folds: int, path: str, cache: str, mode: str) -> dict:
    args = ["viscosity", "--alpha", "0.6", "--target-error", "0.01", "--seed", str(seed)]
    args += ["--steps-per-fold", str(folds), "--quiet", "--json", path]
    env = {**os.environ, "JAXDSMC_CACHE": cache}
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "jaxdsmc.cli", *args], check=True, capture_output=True, env=env)
    total = time.perf_counter() - start
    with open(path) as f:
        r = json.load(f)
    return {
        "seed": seed,
        "steps_per_fold": folds,
        "cache": mode,
        "command_s": total,
        "wall_time_s": r["wall_time_s"],
        "compile_time_s": r["compile_time_s"],
        "stop_time": r["time"],
        "checks": len(r["convergence"]),
        "eta_star": r["eta_star"],
        "eta_star_err": r["eta_star_err"],
        "acceptance": r["acceptance"],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--folds", type=int, nargs="+", default=[20])
    ap.add_argument("--json", default=os.path.join(HERE, "results", "time_to_target_cache.json"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            for folds in args.folds:
                cache = os.path.join(tmp, f"cache-{seed}-{folds}")  # empty: the first run fills it
                for mode in CACHES:
                    rows.append(_command(seed, folds, os.path.join(tmp, "out.json"), cache, mode))
                    print(rows[-1], flush=True)
    numba = subprocess.run(
        [sys.executable, os.path.join(HERE, "throughput.py"), "--quick"], check=True, capture_output=True, text=True
    ).stdout
    rate = next(float(line.split()[6]) for line in numba.splitlines() if line.startswith("numba"))
    summary = {}
    for folds in args.folds:
        for mode in CACHES:
            sel = [r for r in rows if r["steps_per_fold"] == folds and r["cache"] == mode]
            summary[f"{folds} {mode}"] = {
                k: float(np.median([r[k] for r in sel]))
                for k in ("command_s", "wall_time_s", "compile_time_s", "stop_time", "eta_star")
            }
    print(summary, f"numba {rate:.3e} collisions/s", flush=True)
    _io.write_json(args.json, {"rows": rows, "medians": summary, "numba_collisions_per_s": rate})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

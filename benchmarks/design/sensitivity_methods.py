"""The two estimators of the steady sensitivities side by side: error and cost per parameter.

Steady representation at alpha = 0.6 (d = 2, omega0 = zeta0_Sonine / 2), N = 2000 disks, 16 replicas,
t = 1500 (transient 15), seed 0, the tool's defaults (``steady --sensitivity``):

- ``differences`` (the default): fourth-order finite differences of plain runs on common random numbers
  (``jaxdsmc.differences``, 8 points in one batched run);
- ``score``: the pathwise tangent + score of the decisions, forward mode, windows of 6/omega0
  (``jaxdsmc.sensitivity.steady``).

The reference is the differences estimator at another seed with 4 times the replicas. For each derivative
the script prints value +- error, the relative error, z against the reference, and the wall time (after
compilation; each estimator's first call compiles and is timed apart). The exact omega0 derivatives
(omega0 dT_st/domega0 = 2 T_st, dzeta0/domega0 = da2/domega0 = 0) are checks of both.

    python benchmarks/design/sensitivity_methods.py --out benchmarks/results     # about 20 minutes on 2 cores

Cited by: docs/differentiability.md, "Two estimators".
Decided: finite differences on common random numbers are the default sensitivity estimator: errors of 0.2-0.8%
against 23-170% for tangent + score at the same size.
Stored results: benchmarks/results/sensitivity_methods.json, benchmarks/results/sensitivity_methods.txt.
Run time: about 20 min.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import numpy as np  # noqa: E402

from jaxdsmc import _io, differences, experiments, sensitivity  # noqa: E402

# isort: on

ALPHA, N, REPLICAS, TIME, TRANSIENT = 0.6, 2000, 16, 1500.0, 15.0
KEYS = [(obs, p) for obs in ("temperature", "zeta0", "a2") for p in ("alpha", "omega0")]


def measure(method: str, replicas: int, seed: int, time_: float) -> dict:
    omega0 = experiments.default_omega0(ALPHA, 2)
    fn = differences.steady if method == "differences" else sensitivity.steady
    scene = jd.Scene(particles=N, replicas=replicas)
    fn(scene, ALPHA, omega0, time=2 * TRANSIENT + 90, transient=TRANSIENT, seed=seed, progress=False)  # compile
    t = time.perf_counter()
    out = fn(scene, ALPHA, omega0, time=time_, transient=TRANSIENT, seed=seed, progress=False).to_data()
    return out | {"wall_s": time.perf_counter() - t}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results")
    parser.add_argument("--time", type=float, default=TIME)
    args = parser.parse_args(argv)
    runs = {
        "differences": measure("differences", REPLICAS, 0, args.time),
        "score": measure("score", REPLICAS, 0, args.time),
        "reference": measure("differences", 4 * REPLICAS, 1, args.time),
    }
    ref = runs["reference"]
    rows = []
    for obs, p in KEYS:
        r = ref[obs][p]
        for method in ("differences", "score"):
            e = runs[method][obs][p]
            z = (e["value"] - r["value"]) / np.hypot(e["err"], r["err"])
            rows.append({"observable": obs, "parameter": p, "method": method, **e, "z": float(z)})
            rel = f"{100 * e['err'] / abs(r['value']):6.2f}%" if abs(r["value"]) > 3 * r["err"] else "   n/a"
            print(
                f"d{obs}/d{p:7s} {method:12s} {e['value']:+.5f} +- {e['err']:.5f} ({rel} of the reference "
                f"{r['value']:+.5f} +- {r['err']:.5f})  z = {z:+.2f}"
            )
    for name, run in runs.items():
        print(f"{name}: {run['wall_s']:.1f} s")
    result = {
        "settings": {"alpha": ALPHA, "particles": N, "replicas": REPLICAS, "time": args.time, "transient": TRANSIENT},
        "machine": {"cpu": platform.processor() or platform.machine(), "cores": len(os.sched_getaffinity(0))},
        "wall_s": {name: run["wall_s"] for name, run in runs.items()},
        "rows": rows,
    }
    os.makedirs(args.out, exist_ok=True)
    _io.write_json(os.path.join(args.out, "sensitivity_methods.json"), _io.stamped(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

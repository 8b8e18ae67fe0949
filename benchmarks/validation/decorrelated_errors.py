"""Do the error bars of the decorrelated origins cover the scatter between independent runs?

``jaxdsmc viscosity --origins decorrelated`` renews every replica of a point from the particles of all of them
(``jaxdsmc.origins``), so its replicas are not independent of each other. Its equal-time quantities J'(0), J1(0)
and J2(0) take their error bars from the jackknife over time blocks of the whole ensemble
(``correlations.EqualTimeBlocks``); eta* from the jackknife over replicas. This benchmark runs the same point with
independent seeds and compares, per quantity, the standard deviation of the values between seeds with the mean
reported error: their ratio is 1 for honest error bars (with a standard error of about 1 / sqrt(2 (S - 1)) for S
seeds), and chi2 = sum (x - mean)^2 / err^2 has S - 1 degrees of freedom.

    python benchmarks/validation/decorrelated_errors.py          # d = 3, alpha 0.5, N = 500, R = 16, t = 2000, 7 seeds
    python benchmarks/validation/decorrelated_errors.py --quick  # 3 seeds of N = 200, t = 400 (a smoke run, 1-2 min)

Results: benchmarks/results/decorrelated_errors.json (rewritten after every seed, so an interrupted run keeps
the seeds it finished; a rerun with more --seeds adds the missing ones).

Cited by: docs/shear.md, "Verdict".
Stored results: benchmarks/results/decorrelated_errors.json.
Run time: 17 min at --seeds 21 (--quick: a minute or two).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import numpy as np  # noqa: E402
from jaxdsmc import _io, experiments  # noqa: E402
from jaxdsmc.scene import Scene  # noqa: E402

# isort: on

KEYS = ("j_prime_0", "j1_0", "j2_0", "j1_0_deviation", "eta_star", "eta_star_fit")


def summary(runs: list[dict]) -> dict:
    """Per key: the values, the errors, std(values) / mean(err) with its approximate standard error, chi2."""
    out = {}
    for key in KEYS:
        x = np.array([r[key] for r in runs], float)
        e = np.array([r[f"{key}_err"] for r in runs], float)
        s = len(x)
        if s < 2:
            continue
        ratio = float(np.std(x, ddof=1) / np.mean(e))
        out[key] = {
            "values": x.tolist(),
            "errors": e.tolist(),
            "mean": float(np.mean(x)),
            "mean_err": float(np.std(x, ddof=1) / math.sqrt(s)),
            "scatter_over_error": ratio,
            "scatter_over_error_err": ratio / math.sqrt(2 * (s - 1)),
            "chi2": float(np.sum((x - np.mean(x)) ** 2 / e**2)),
            "dof": s - 1,
        }
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seeds", type=int, default=7)
    ap.add_argument(
        "--out", default=os.path.join(os.path.dirname(os.path.dirname(__file__)), "results", "decorrelated_errors.json")
    )
    args = ap.parse_args(argv)
    dim, alpha = 3, 0.5
    n, reps, t, seeds = (200, 8, 400.0, 3) if args.quick else (500, 16, 2000.0, args.seeds)
    out = args.out if not args.quick else "decorrelated_errors_quick.json"
    scene = Scene(dim=dim, particles=n, replicas=reps)
    runs = []
    if os.path.exists(out):  # a rerun adds the seeds missing from the saved file
        with open(out) as f:
            saved = json.load(f)
        if saved["settings"] == {"dim": dim, "alpha": alpha, "particles": n, "replicas": reps, "time": t}:
            runs = saved["runs"]
    for seed in range(seeds):
        if any(r["seed"] == seed for r in runs):
            continue
        start = time.perf_counter()
        r = experiments.viscosity(scene, alpha, time=t, seed=seed, origins="decorrelated", progress=False)[0]
        runs.append({k: r[k] for k in KEYS} | {f"{k}_err": r[f"{k}_err"] for k in KEYS} | {"seed": seed})
        print(f"seed {seed}: " + "  ".join(f"{k} {r[k]:.5f}({r[f'{k}_err']:.5f})" for k in KEYS[:4]), flush=True)
        print(f"  {time.perf_counter() - start:.0f} s", flush=True)
        _io.write_json(
            out,
            {
                "settings": {"dim": dim, "alpha": alpha, "particles": n, "replicas": reps, "time": t},
                "runs": runs,
                "summary": summary(runs),
            },
        )
    for key, s in summary(runs).items():
        print(
            f"{key:16s} std/err {s['scatter_over_error']:.2f} +- {s['scatter_over_error_err']:.2f}   "
            f"chi2 {s['chi2']:.1f} / {s['dof']}"
        )


if __name__ == "__main__":
    main()

"""a2 of ``StationaryAverages`` against its exact value in small elastic gases.

docs/validation.md, "a2 at the folds, a bias at small N".

In an elastic gas of N particles with zero total momentum the stationary state is microcanonical: the
velocities are uniform on a sphere of D = d (N - 1) dimensions, so a2 = (d/(d+2)) <c^4>/<c^2>^2 - 1 is exactly
-2 / (D + 2). Until 2026-12-23 ``StationaryAverages`` sampled a2 at the folds, weighted by the holding time of the
folded state, which is biased where the majorant between folds is the running bound (the table of that
estimator is on the validation page); it now integrates a2 in real time from sum |u|^4 kept current at each
collision. The same scenes run with a fold after every step and with the default folds, at one candidate per
step (serial) and at several (deferred conflicts).

    python benchmarks/validation/a2_fold_sampling.py [--json benchmarks/results/a2_fold_sampling.json]

Cited by: docs/validation.md, "a2 at the folds, a bias at small N".
Stored results: benchmarks/results/a2_fold_sampling.json.
Run time: about 7 min (the stored run's nine rows: 400 s).
"""

from __future__ import annotations

import argparse
import os
import time

import jaxdsmc as jd

jd.configure()

from jaxdsmc import _io  # noqa: E402

#: (N, candidate pairs per step, steps per fold, replicas, time, seed)
CASES = [
    (6, 1, 1, 256, 4000.0, 2),
    (6, 1, 20, 256, 4000.0, 2),
    (6, 3, 1, 256, 4000.0, 2),
    (6, 3, 20, 256, 4000.0, 2),
    (20, 1, 1, 128, 3000.0, 3),
    (20, 1, 20, 128, 3000.0, 3),
    (100, 5, 1, 64, 20000.0, 3),
    (100, 5, 20, 64, 20000.0, 3),
    (2000, 100, 20, 64, 6000.0, 3),  # the default folds only: a fold per step would take hours
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "a2_fold_sampling.json"))
    args = ap.parse_args()
    d, rows = 2, []
    for n, k, spf, reps, t, seed in CASES:
        scene = jd.Scene(
            dim=d,
            particles=n,
            pairs=k,
            steps_per_fold=spf,
            replicas=reps,
            dtype="float64",
            observables=(jd.StationaryAverages(),),
        )
        wall = time.perf_counter()
        run = jd.simulate(scene, jd.Params(alpha=1.0), time=t, seed=seed, progress=False)
        st = jd.analysis.stationary(run)
        a2, err = (float(x[0]) for x in st.a2)
        rate, rate_err = (float(x[0]) for x in st.collision_rate)
        exact = -2 / (d * (n - 1) + 2)
        row = {
            "N": n,
            "pairs": k,
            "steps_per_fold": spf,
            "replicas": reps,
            "time": t,
            "seed": seed,
            "a2": a2,
            "a2_err": err,
            "a2_exact": exact,
            "deviation_in_errors": (a2 - exact) / err,
            "collision_rate": rate,
            "collision_rate_err": rate_err,
            "wall_s": time.perf_counter() - wall,
        }
        rows.append(row)
        print(row, flush=True)
    _io.write_json(args.json, {"d": d, "alpha": 1.0, "rows": rows})


if __name__ == "__main__":
    main()

"""What a derivative costs: a sensitivity run against the plain run of the same size, side by side.

Steady representation at alpha = 0.6, omega0 = zeta0_Sonine/2 (d = 2, float32). For each size, in this
order and in one process: the plain run (``jaxdsmc.simulate`` with the stationary averages, what
``jaxdsmc steady`` runs), the sensitivity run with respect to alpha only and to (alpha, omega0)
(``jaxdsmc.sensitivity``, forward mode, windows of 6/omega0). Wall times exclude the compilation; the three
runs are repeated ``--repeats`` times, interleaved, and the fastest of each is kept (the machine is shared,
so single timings vary by up to 2x). Also the
relative error of dT_st/dalpha per wall-second, err/value * sqrt(wall), against that of central finite
differences (two plain runs, h = 0.03).

    python benchmarks/performance/gradient_cost.py --json benchmarks/results/gradient_cost.json   # a few minutes

Cited by: docs/differentiability.md, "What it costs".
Stored results: benchmarks/results/gradient_cost.json.
Run time: a few minutes.
"""

from __future__ import annotations

import argparse
import math

import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
from jaxdsmc import _io, analysis, sensitivity, theory

ALPHA, H = 0.6, 0.03


def plain(scene, omega0, time_, start, alpha=ALPHA, seed=0):
    scene = scene.replace(streaming=True, observables=(jd.StationaryAverages(),))
    run = jd.simulate(scene, jd.Params(alpha=alpha, omega0=omega0), time=time_, seed=seed, progress=False)
    acc = analysis.observable(run, jd.StationaryAverages).blocks
    first = int(math.ceil(start / time_ * 100))
    temp = acc.temperature[0, :, first:].sum(-1) / acc.duration[0, :, first:].sum(-1)
    return run.wall_time - run.compile_time, run.compile_time, temp


def sens(scene, omega0, time_, start, wrt, seed=0):
    sr = sensitivity.simulate(
        scene.replace(streaming=True), jd.Params(alpha=ALPHA, omega0=omega0), wrt=wrt, time=time_,
        window=(start, time_), observable=sensitivity.Windows(), progress=False, seed=seed,
    )  # fmt: skip
    d = sensitivity.stationary_derivatives(sr)["temperature"]["alpha"]
    return sr.run.wall_time - sr.run.compile_time, sr.run.compile_time, [float(x) for x in d]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", default="benchmarks/results/gradient_cost.json")
    p.add_argument("--sizes", default="100x64x600,1000x16x200", help="N x replicas x time, comma separated")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    omega0 = float(theory.zeta0(ALPHA, 2)) / 2
    start = 5 / omega0
    rows = []
    for size in args.sizes.split(","):
        n, r, t = (float(x) for x in size.split("x"))
        scene = jd.Scene(particles=int(n), replicas=int(r))
        walls = {"plain": [], "one": [], "two": []}
        for _ in range(args.repeats):
            wall_plain, compile_plain, _ = plain(scene, omega0, t, start)
            wall_1, compile_1, d1 = sens(scene, omega0, t, start, ("alpha",))
            wall_2, compile_2, d2 = sens(scene, omega0, t, start, ("alpha", "omega0"))
            for key, w in (("plain", wall_plain), ("one", wall_1), ("two", wall_2)):
                walls[key].append(w)
        wall_plain, wall_1, wall_2 = (min(walls[k]) for k in ("plain", "one", "two"))
        fd = [plain(scene, omega0, t, start, alpha=ALPHA + s * H, seed=1) for s in (-1, 1)]
        fd_d, fd_e = sensitivity.jackknife(lambda x, y: (y - x) / (2 * H), fd[0][2], fd[1][2])
        fd_wall = fd[0][0] + fd[1][0]
        row = {
            "particles": int(n), "replicas": int(r), "time": t,
            "plain_s": wall_plain, "sensitivity_alpha_s": wall_1, "sensitivity_alpha_omega0_s": wall_2,
            "ratio_one": wall_1 / wall_plain, "ratio_two": wall_2 / wall_plain,
            "all_s": walls,
            "dT_dalpha": d2, "fd_dT_dalpha": [float(fd_d), float(fd_e)], "fd_s": fd_wall,
            "rel_err_sqrt_s": d2[1] / abs(d2[0]) * math.sqrt(wall_2),
            "fd_rel_err_sqrt_s": float(fd_e / abs(fd_d)) * math.sqrt(fd_wall),
        }  # fmt: skip
        rows.append(row)
        _io.write_json(args.json, {"alpha": ALPHA, "omega0": omega0, "rows": rows})  # before the row is printed
        print(row, flush=True)


if __name__ == "__main__":
    main()

"""The elastic gas's transport coefficients from waves imposed on the box (``jaxdsmc.waves``; docs/box.md,
"Imposed waves"): eta* from a transverse wave, kappa* from a heat wave, c_s and Gamma from a longitudinal one,
each against its Chapman-Enskog value, with the box's discretisation.

    python benchmarks/validation/box_waves.py --kind transverse --length 8 --particles 8000 --replicas 16 --time 16
    python benchmarks/validation/box_waves.py --kind longitudinal --length 8 --particles 8000 --replicas 16 --time 16 \
        --t-min 0.5
    python benchmarks/validation/box_waves.py --kind heat --length 16 --particles 16000 --replicas 16 --time 30
    python benchmarks/validation/box_waves.py --kind heat --length 8 --particles 8000 --replicas 16 --time 16

Each about 10-40 s on 2 cores. One json row per run is appended to ``--out`` (default
benchmarks/results/box_waves.json; rewritten whole, strict JSON).

Cited by: docs/box.md, "Imposed waves".
Stored results: benchmarks/results/box_waves.json.
Run time: 10-40 s per run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402

from jaxdsmc import _io, geometry, theory, waves  # noqa: E402

# isort: on

#: Chapman-Enskog values (docs/box.md, "Modes").
EXACT = {2: {"eta_star": 1.021971, "kappa_star": 1.029724}, 3: {"eta_star": 1.016034, "kappa_star": 1.025218}}


def measure(args) -> dict:
    d = args.dim
    wave = jd.Wave(args.kind, args.amplitude, axis=0, harmonic=args.harmonic)
    sides = (args.length,) + (args.width,) * (d - 1)
    cells = None if args.cells is None else tuple(int(c) for c in args.cells.split(","))
    scene = jd.Scene(
        dim=d,
        particles=args.particles,
        replicas=args.replicas,
        box=jd.Box(sides=sides, cells=cells, dt=args.dt, waves=(wave,)),
        observables=(jd.ModeTrace(samples=args.samples, harmonics=(args.harmonic,)),),
    )
    start = time.perf_counter()
    run = jd.simulate(scene, jd.Params(alpha=1.0), time=args.time, seed=args.seed, progress=False)
    wall = time.perf_counter() - start
    dec = waves.decay(run, wave, t_min=args.t_min, floor=args.floor)
    got = waves.elastic_coefficient(dec, d)
    disc = scene.box.discretisation(d)
    row = {
        "settings": vars(args),
        "sides": list(sides),
        "cells": list(scene.box.cells),
        "k_lambda": dec.k * geometry.mean_free_path(d),
        "cell_over_lambda": list(disc.cell_over_lambda),
        "dt_over_tau": disc.dt_over_tau,
        "predicted_eta_error": disc.viscosity_error,
        "predicted_kappa_error": disc.conductivity_error,
        "rate": list(dec.rate),
        "window": [dec.t_min, dec.t_max],
        "temperature": dec.temperature,
        "measured": {name: list(v) for name, v in got.items()},
        "wall_s": wall,
    }
    if args.kind == "longitudinal":
        unit = math.sqrt(2 * dec.temperature) / (2 * theory.nu0(d))
        nu, d_t = EXACT[d]["eta_star"] * unit, EXACT[d]["kappa_star"] * unit * d / (d - 1)
        row["exact"] = {
            "sound_speed": math.sqrt((d + 2) / d * dec.temperature),
            "sound_damping": (2 * (d - 1) / d * nu + 2 / d * d_t) / 2,  # gamma - 1 = 2 / d
        }
    else:
        row["exact"] = {name: EXACT[d][name] for name in got}
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kind", choices=waves.KINDS, default="transverse")
    p.add_argument("--dim", type=int, choices=(2, 3), default=2)
    p.add_argument("--length", type=float, default=8.0)
    p.add_argument("--width", type=float, default=1.0)
    p.add_argument("--particles", type=int, default=8000)
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--amplitude", type=float, default=None, help="default 0.4 (velocity waves), 0.3 (heat)")
    p.add_argument("--harmonic", type=int, default=1)
    p.add_argument("--cells", default=None, help="cells per axis, comma-separated (default: the box's)")
    p.add_argument("--dt", type=float, default=None)
    p.add_argument("--time", type=float, default=16.0)
    p.add_argument("--samples", type=int, default=400)
    p.add_argument("--t-min", type=float, default=1.0)
    p.add_argument("--floor", type=float, default=0.25)
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--out", default="benchmarks/results/box_waves.json")
    args = p.parse_args(argv)
    if args.amplitude is None:
        args.amplitude = 0.3 if args.kind == "heat" else 0.4
    row = measure(args)
    print(json.dumps({k: row[k] for k in ("k_lambda", "measured", "exact", "wall_s")}))
    rows = []
    if os.path.exists(args.out):
        with open(args.out) as f:
            rows = json.load(f)["rows"]
    machine = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    _io.write_json(args.out, {"machine": machine, "rows": rows + [row]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

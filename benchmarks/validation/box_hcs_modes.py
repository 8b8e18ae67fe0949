"""The transverse mode of the homogeneous cooling state in the box (docs/box_cooling.md): transverse waves imposed
on a slab in the steady representation, their growth or decay rate lambda_perp(k) against the Navier-Stokes
prediction omega0 - nu_st k^2 with the tool's own zeta0 (the homogeneous engine's steady state, run here) and
eta* (docs/shear.md, "Routes to eta*": the shear response and the Green-Kubo integral of J').

    python benchmarks/validation/box_hcs_modes.py --alpha 0.8 --time 15 \
        --boxes "15.3:1;10.2:1;7.6:1;6.8:1;6.1:1;5.5:1,2;4.1:1"
    python benchmarks/validation/box_hcs_modes.py --table       # the tables of docs/box_cooling.md from the json
    python benchmarks/validation/box_hcs_modes.py --plot  # docs/box_modes.png and the L_perp fits (JSON) from the json

(the commands of every stored set are in docs/box_cooling.md). Per box of ``--boxes`` "L:m,m;L:m": a slab L x
``--width`` (d = 2; L x width x width in d = 3) of ``--density`` particles per l^d, ``--replicas`` walkers, in
the steady representation (omega0 = zeta0_Sonine / 2), started from the Maxwellian at the homogeneous T_st with
one transverse wave u_y = A sqrt(T_st) sin(k x) per harmonic m (k = 2 pi m / L). A wave the prediction calls
decaying is fitted from ``--t-min`` to where it falls to ``--floor`` of its start; a growing one from
``--t-min`` until it has grown by ``--growth`` (``waves.decay``'s t_max: before the nonlinear regime). The run
lasts until the slowest wave is due to get there (at most ``--time``). One json row per box is appended to
``--out`` (default benchmarks/results/box_hcs_modes.json, rewritten whole after each box, strict JSON).

The measurement, the fits, the tables and the figure are ``jaxdsmc.hcs_box`` and ``jaxdsmc.box_figures``, which
``jaxdsmc reproduce --box`` runs with the sets of docs/box_cooling.md (``jaxdsmc.box_reproduce.TRANSVERSE``); this
script runs one set and keeps its rows in ``--out``. Run time: 40-130 s a box on the 2 shared cores (the stored
sets, 8-14 min each).

Cited by: docs/box_cooling.md, "lambda_perp against Navier-Stokes", and docs/box_cooling.md, "The critical size
L_perp".
Stored results: benchmarks/results/box_hcs_modes.json, benchmarks/results/box_hcs_modes_amplitude.json,
benchmarks/results/box_hcs_modes_seed6.json, docs/box_modes.png.
Run time: 8-14 min per set of boxes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

# isort: off
import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402

from jaxdsmc import _io, box_figures, hcs_box  # noqa: E402
from jaxdsmc.hcs_box import boxes, eta_routes, mode_viscosity, points, summary  # noqa: E402, F401 (this script's API)

# isort: on

OUT = "benchmarks/results/box_hcs_modes.json"


def load(path: str) -> list:
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return json.load(f)["rows"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dim", type=int, choices=(2, 3), default=2)
    p.add_argument("--alpha", type=float, default=0.8)
    p.add_argument("--boxes", default="12:1", help='slabs and their harmonics, "L:h,h;L:h"')
    p.add_argument("--width", type=float, default=1.0)
    p.add_argument("--density", type=float, default=1300.0, help="particles per l^d")
    p.add_argument("--replicas", type=int, default=16)
    p.add_argument("--amplitude", type=float, default=0.2)
    p.add_argument("--time", type=float, default=30.0, help="the longest run")
    p.add_argument("--growth", type=float, default=2.5, help="a growing wave is fitted until a(t) / a(0) = this")
    p.add_argument("--samples", type=int, default=400)
    p.add_argument("--t-min", type=float, default=1.0)
    p.add_argument("--floor", type=float, default=0.25)
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--out", default=OUT)
    p.add_argument("--plot", action="store_true", help="draw docs/box_modes.png and print the L_perp fits")
    p.add_argument("--table", action="store_true", help="print the markdown tables of docs/box_cooling.md")
    p.add_argument("--k-lambda-max", type=float, default=0.5, help="the L_perp fit's largest k lambda")
    args = p.parse_args(argv)
    rows = load(args.out)
    if args.table:
        print(hcs_box.transverse_tables(rows, args.k_lambda_max))
        return 0
    if args.plot:
        box_figures.modes(rows, "docs/box_modes.png", args.k_lambda_max)
        print(json.dumps(summary(rows, args.k_lambda_max), indent=1))
        return 0
    settings = hcs_box.SlabSettings(
        alpha=args.alpha, dim=args.dim, width=args.width, density=args.density, replicas=args.replicas,
        amplitude=args.amplitude, time=args.time, growth=args.growth, samples=args.samples, t_min=args.t_min,
        floor=args.floor, seed=args.seed,
    )  # fmt: skip
    hom = hcs_box.homogeneous(args.dim, args.alpha, args.seed)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, jax {jax.__version__}"
    for length, harmonics in boxes(args.boxes):
        row = hcs_box.transverse_box(settings, length, harmonics, hom)
        brief = [
            {k: w.get(k) for k in ("harmonic", "k_lambda", "lambda_perp", "window", "predicted", "error")}
            for w in row["waves"]
        ]
        print(json.dumps({"length": length, "waves": brief, "wall_s": row["wall_s"]}), flush=True)
        rows = rows + [row]
        _io.write_json(args.out, {"machine": machine, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``jaxdsmc reproduce``: the paper's figures and tables over a list of alphas, or with --routes the table of
the routes to eta* (``jaxdsmc.routes``)."""

from __future__ import annotations

import os

import numpy as np

from jaxdsmc import _io, _validate, distributed, experiments, heat, response
from jaxdsmc._exit import INTERRUPTED
from jaxdsmc._validate import BadInput
from jaxdsmc.commands._common import join_run, make_out, scene_of, settings_of, strict, warn
from jaxdsmc.defaults import (
    ALPHAS,
    DEFAULT,
    QUICK,
)
from jaxdsmc.reports import (
    fmt,
    heat_table,
    table,
)


def _alphas(text: str | None) -> np.ndarray:
    """The --alphas list: comma-separated, each in [0, 1], no repeats."""
    if text is None:
        return np.array(ALPHAS)
    values = [_validate.real("alphas", x.strip(), 0.0, 1.0) for x in text.split(",")]
    if len(set(values)) != len(values):
        raise BadInput(f"alphas must not repeat a value, got {text!r}")
    return np.array(values)


def _routes(args) -> int:
    """``reproduce --routes [--heat]``: the routes table of eta* or, with --heat, of kappa* and mu*
    (``jaxdsmc.routes``), N = 2000 and 16 replicas unless given."""
    from jaxdsmc import routes

    if args.alphas is not None or args.dim is not None:
        own = "has its own alphas and dimensions (docs/shear.md, docs/heat_response.md); drop --alphas/--dim"
        raise BadInput(f"routes: --routes {own}")
    given = {"--time": args.time, "--dtype": args.dtype, "--pairs": args.pairs, "--checkpoint": args.checkpoint}
    given |= {"--coordinator": args.coordinator, "--num-processes": args.num_processes, "--process-id": args.process_id}
    unused = [flag for flag, value in given.items() if value is not None] + ["--distributed"] * args.distributed
    if unused:  # (they were ignored without a word)
        raise BadInput(
            "routes: --routes runs each point to its target error with its own time cap, precision and pairs, in "
            "one process, and keeps the finished points in OUT/points/ instead of a checkpoint; drop "
            + "/".join(unused)
        )
    size = {
        "particles": _validate.integer("particles", args.particles or 2000, 2),
        "replicas": _validate.integer("replicas", args.replicas or 16, response.MIN_REPLICAS),
        "seed": _validate.integer("seed", args.seed or 0, 0, 2**62),
    }
    if args.heat and size["replicas"] < heat.MIN_REPLICAS:
        raise BadInput(
            f"replicas: the heat-flux force's fit needs at least {heat.MIN_REPLICAS} replicas per batch, "
            f"got {size['replicas']}"
        )
    make_out(args.out)
    table = routes.HEAT if args.heat else routes.ETA
    rows = routes.reproduce(args.out, table=table, quick=args.quick, progress=not args.quiet, **size)
    n, r, seed = size["particles"], size["replicas"], size["seed"]
    print(f"jaxdsmc reproduce --routes{' --heat' * args.heat}: N={n}  replicas={r} per batch  seed={seed}")
    if args.heat:
        keys = ("kappa_prime_star_force", "kappa_prime_star_gk", "kappa_prime_star_gk1")
        keys += ("kappa_star_gk1", "mu_star_gk1")
        head = "force kappa'*       GK kappa'* natural  GK kappa'* decorr.  kappa* decorr.      mu* decorr."
    else:
        keys = ("eta_star_response", "eta_star_gk_direct", "eta_star_gk1_direct", "j2_0", "j2_0_decorrelated")
        head = "response            GK J' direct        GK J direct         J2(0)               J2(0) decorr."
    print(f"  d  alpha   {head}")
    for r in rows:
        cells = [fmt(r[k], r[k + "_err"], 4) for k in keys]
        print(f"  {r['dim']}  {r['alpha']:5.2f}   " + "  ".join(f"{c:18s}" for c in cells))
    print(f"table and figure in {args.out}")
    return 0


def _box(args) -> int:
    """``reproduce --box``: the figures and tables of docs/box_cooling.md (``jaxdsmc.box_reproduce``)."""
    from jaxdsmc import box_reproduce

    given = {"--heat": args.heat, "--routes": args.routes, "--distributed": args.distributed}
    given |= {f"--{k.replace('_', '-')}": getattr(args, k) is not None for k in _SIZES}
    unused = [flag for flag, on in given.items() if on]
    if unused:
        raise BadInput(
            "box: --box runs the sets of docs/box_cooling.md with their own sizes, seeds and times, in one process, "
            "without checkpoints; drop " + "/".join(unused)
        )
    make_out(args.out)
    log = (lambda line: None) if args.quiet else (lambda line: print(line, flush=True))  # noqa: E731
    report = box_reproduce.reproduce(args.out, quick=args.quick, progress=not args.quiet, log=log)
    print(f"jaxdsmc reproduce --box{' --quick' if args.quick else ''}: {report['machine']}")
    for e in report["l_perp"]:
        m, pred = e.get("measured"), e.get("predicted_response")
        got = "n/a" if m is None else fmt(*m["l_perp"], 3)
        want = "n/a" if pred is None else fmt(*pred["l_perp"], 3)
        print(f"  d={e['dim']}  alpha={e['alpha']:g}  L_perp measured {got}  predicted (response eta*) {want}")
    print(f"wall time {report['wall_time_s']['total_s']:.0f} s; figures and tables in {args.out}")
    return 0


#: The size and run flags of ``reproduce`` (dests) that --box refuses.
_SIZES = ("alphas", "dim", "particles", "replicas", "time", "seed", "dtype", "pairs", "checkpoint", "coordinator")
_SIZES += ("num_processes", "process_id")


def run(args) -> int:
    if args.box:
        return _box(args)
    if args.routes:
        return _routes(args)
    base = QUICK if args.quick else DEFAULT
    for key, value in base.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    scene = scene_of(args)
    settings = settings_of(args)
    alphas = _alphas(args.alphas)
    join_run(args, scene.replicas * len(alphas))
    make_out(args.out)
    from jaxdsmc import figures

    run = experiments.transport if args.heat else experiments.viscosity
    results = run(scene, alphas, progress=not args.quiet, **settings)
    if not distributed.is_main():
        return 0
    data = [strict(r) for r in results]
    out = args.out
    # Fig. 1 at the alpha nearest 0.6
    figures.fig1_dlnchi(min(results, key=lambda r: abs(r["alpha"] - 0.6)), os.path.join(out, "fig1_dlnchi.png"))
    figures.fig2_eta(results, os.path.join(out, "fig2_eta.png"))
    figures.fig3_j0(results, os.path.join(out, "fig3_j0.png"))
    figures.correlation(results[::2], os.path.join(out, "j_prime.png"))
    if args.heat:
        figures.fig4_kappa(results, os.path.join(out, "fig4_kappa.png"))
        figures.fig5_mu(results, os.path.join(out, "fig5_mu.png"))
    _io.write_json(os.path.join(out, "results.json"), [_io.stamped(r) for r in data])
    _io.write_atomic(os.path.join(out, "results.csv"), type(results[0]).csv_text(data))
    r = results[0]
    print(
        f"jaxdsmc reproduce: d={r['dim']}  N={r['particles']}  replicas={r['replicas']} per alpha  "
        f"time={r['time']:g}  seed={r['seed']}  {r['dtype']}"
    )
    print(table(results))
    if args.heat:
        print(heat_table(results))
    if figures.partial(results):  # the figures carry it too, and the CSV its interrupted column
        print(figures.partial(results))
    print(f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s); figures and tables in {out}")
    warn(results)
    return INTERRUPTED if any(r.interrupted for r in results) else 0

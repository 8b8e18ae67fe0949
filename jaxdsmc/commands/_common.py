"""What every command shares: the scene and settings from the common flags, joining a multi-process run,
the strict JSON of a result, its warnings, and the checks of output paths."""

from __future__ import annotations

import contextlib
import os
import sys

from jaxdsmc import _io, _validate, distributed, experiments, restitution
from jaxdsmc._supervisor import cluster
from jaxdsmc._validate import BadInput
from jaxdsmc.scene import DTYPES, Scene


def join_run(args, walkers: int) -> None:
    """Join the multi-process run that the flags ask for (nothing without them). This process is the child
    that ``cli.main`` started under its supervisor (``jaxdsmc._supervisor``)."""
    where = cluster(args)
    if where is None:
        return
    uneven = "replicas x points = {} must be a multiple of the {} processes"
    if where["num_processes"] is not None and walkers % where["num_processes"]:  # known: before anyone waits
        raise BadInput(uneven.format(walkers, where["num_processes"]))
    distributed.initialize(**where)
    if walkers % distributed.processes():  # detected: every process fails alike, or by the runtime's abort
        raise BadInput(uneven.format(walkers, distributed.processes()))


def scene_of(args) -> Scene:
    dim = _validate.integer("dim", args.dim, 2, 3)
    n = _validate.integer("particles", args.particles, 2)
    pairs = None if args.pairs is None else _validate.integer("pairs", args.pairs, 1, n // 2)
    name = getattr(args, "law", "constant")
    law = restitution.law(name)
    steady_shear = args.command == "shear" and not args.navier_stokes  # heated by the shear, not the streaming
    if args.command != "cool" and not steady_shear and not law.steady:
        raise BadInput(f"law: {name!r} has no steady representation (alpha depends on the impact speed); use cool")
    scene = Scene(
        restitution=law,
        dim=dim,
        particles=n,
        replicas=_validate.integer("replicas", args.replicas, 1),
        dtype=_validate.choice("dtype", args.dtype, DTYPES),
        pairs=pairs,
    )
    f = getattr(args, "steps_per_fold", None)
    return scene if f is None else scene.replace(steps_per_fold=f)  # validated there, with its range


def settings_of(args) -> dict:
    out = {"seed": _validate.integer("seed", args.seed, 0, 2**63 - 1)}
    if args.time is not None:  # (shear --navier-stokes sets its own)
        out["time"] = _validate.real("time", args.time, 0.0, lo_open=True)
    if hasattr(args, "alpha"):
        out["alpha"] = _validate.real("alpha", args.alpha, 0.0, 1.0)
    if getattr(args, "target_error", None) is not None:
        out["target_error"] = _validate.real("target_error", args.target_error, 0.0, 1.0, lo_open=True)
    if getattr(args, "transient", None) is not None:
        out["transient"] = _validate.real("transient", args.transient, 0.0, out["time"], hi_open=True)
    if getattr(args, "origins", "natural") != "natural":
        out["origins"] = _validate.choice("origins", args.origins, experiments.ORIGINS)  # replicas: origins.check
    if getattr(args, "omega0", None) is not None:
        out["omega0"] = _validate.real("omega0", args.omega0, 0.0)
    every = _validate.real("checkpoint_every", args.checkpoint_every, 0.0, lo_open=True)
    if args.checkpoint is not None:
        check_out_file("checkpoint", args.checkpoint, stream=False)
        out |= {"checkpoint": args.checkpoint, "checkpoint_every": every}
    if getattr(args, "law", "constant") == "exponential":
        if args.g_c is None:
            raise BadInput("g_c: the exponential law needs --g-c, a number in (0, inf)")
        out["g_c"] = _validate.real("g_c", args.g_c, 0.0, lo_open=True)
    elif getattr(args, "g_c", None) is not None:
        raise BadInput("g_c: only the exponential law (--law exponential) has a speed scale")
    if getattr(args, "sensitivity", False) and _validate.integer("replicas", args.replicas, 1) < 2:
        raise BadInput("replicas: --sensitivity needs at least 2 replicas (baseline and error bars)")
    return out


def warn(results: list[dict]) -> None:
    """Every warning of the results, once, on stderr."""
    seen = []
    for r in results:
        seen += [w for w in r.get("warnings", []) if w not in seen]
    for w in seen:
        print(f"jaxdsmc: warning: {w}", file=sys.stderr)


def strict(result) -> dict:
    """``result`` as strict JSON data. A result is built with its values that are not finite made null and a
    warning that says which (``jaxdsmc._schema.NULLED``): its data are those of the library's result."""
    return _io.to_strict(result)


def check_out_file(name: str, path: str, stream: bool = True) -> None:
    """Bad input unless ``path`` can be written (``jaxdsmc._io.check_target``)."""
    _io.check_target(name, path, stream=stream)


def report_to(*paths: str | None):
    """Where the report goes: stderr if one of the output ``paths`` is standard output (``-``, ``/dev/stdout``:
    that output alone on stdout, for a pipe), else stdout (a context manager)."""
    return contextlib.redirect_stdout(sys.stderr if any(_io.is_stdout(p) for p in paths) else sys.stdout)


def make_out(out: str) -> None:
    if out == "-":
        raise BadInput("out: '-' (standard output) is for a single file; --out is the folder of the tables and figures")
    if distributed.is_main():  # files are process 0's business; the others stop at their first collective
        if os.path.exists(out) and not os.path.isdir(out):
            raise BadInput(f"out: {out!r} exists and is not a folder")
        if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
            raise BadInput(f"out: the folder above {out!r} does not exist")
        os.makedirs(out, exist_ok=True)

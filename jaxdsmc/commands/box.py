"""``jaxdsmc box``: the gas in a periodic box with cells and a time step (``jaxdsmc.experiments.box_gas``):
its flags checked together, the run, the fields (.npz) and the JSON written, then the report printed."""

from __future__ import annotations

import math
import os

import numpy as np

from jaxdsmc import _io, _validate, distributed, experiments
from jaxdsmc._exit import INTERRUPTED
from jaxdsmc._validate import BadInput
from jaxdsmc.commands._common import check_out_file, join_run, report_to, strict, warn
from jaxdsmc.defaults import BOX, BOX_SCAN
from jaxdsmc.geometry import Box
from jaxdsmc.reports import report_box, report_box_scan
from jaxdsmc.scene import DTYPES, Scene

#: The suffix of the fields file beside the JSON (``out.json`` -> ``out.fields.npz``).
FIELDS_SUFFIX = ".fields.npz"
#: The most cells along one axis (``jaxdsmc.geometry.Box``).
MAX_CELLS = 2**20


def sides_of(args, dim: int) -> tuple[float, ...]:
    """The box's sides from --size (every axis), --size-y and --size-z (d = 3 only), each in (0, 1e9]."""
    size = _validate.real("size", args.size, 0.0, 1e9, lo_open=True)
    if args.size_z is not None and dim != 3:
        raise BadInput(f"size_z: --size-z needs --dim 3 (a box in d = {dim} has no z side)")
    y = size if args.size_y is None else _validate.real("size_y", args.size_y, 0.0, 1e9, lo_open=True)
    if dim == 2:
        return (size, y)
    z = size if args.size_z is None else _validate.real("size_z", args.size_z, 0.0, 1e9, lo_open=True)
    return (size, y, z)


def cells_of(text: str | None, sides: tuple[float, ...]) -> tuple[int, ...] | None:
    """--cells NX[,NY[,NZ]]: cells per axis, each in [1, 2**20]; an axis left out gets the fewest cells no longer
    than those of the last axis given (one number: square or cubic cells). None: the box's default."""
    if text is None:
        return None
    given = [c.strip() for c in str(text).split(",")]
    if not 1 <= len(given) <= len(sides):
        raise BadInput(f"cells must be 1 to {len(sides)} comma-separated integers (NX[,NY[,NZ]]), got {text!r}")
    cells = [_validate.integer("cells", c, 1, MAX_CELLS) for c in given]
    side = sides[len(cells) - 1] / cells[-1]
    for length in sides[len(cells) :]:
        n = max(1, math.ceil(length / side - 1e-9))
        if n > MAX_CELLS:
            raise BadInput(f"cells: {n} cells of side {side:.3g} along an axis of {length:g}; at most {MAX_CELLS}")
        cells.append(n)
    return tuple(cells)


def setup(args) -> tuple[Scene, dict]:
    """The box scene and the settings of ``experiments.box_gas`` from the flags, every one checked."""
    given = [flag for flag, dest in SCAN_ONLY if getattr(args, dest) is not None]
    if given:
        raise BadInput(f"{given[0].removeprefix('--').replace('-', '_')}: {given[0]} belongs to --scan-sizes")
    if args.size is None:
        raise BadInput("size: give --size L, the side of the box (units l), > 0 (or --scan-sizes L1,L2,...)")
    dim = _validate.integer("dim", args.dim, 2, 3)
    n = _validate.integer("particles", BOX["particles"] if args.particles is None else args.particles, 2)
    replicas = _validate.integer("replicas", BOX["replicas"] if args.replicas is None else args.replicas, 1)
    dtype = _validate.choice("dtype", args.dtype, DTYPES)
    alpha = _validate.real("alpha", args.alpha, 0.0, 1.0)
    time = _validate.real("time", BOX["time"] if args.time is None else args.time, 0.0, lo_open=True)
    omega0 = None if args.omega0 is None else _validate.real("omega0", args.omega0, 0.0)
    streaming = experiments.box_omega0(alpha, dim, omega0, args.free_cooling)  # checked here, before the box
    sides = sides_of(args, dim)
    cells = cells_of(args.cells, sides)
    dt = None if args.dt is None else _validate.real("dt", args.dt, 0.0, 1e9, lo_open=True)
    box = Box(sides=sides, cells=cells, dt=dt, temperature=experiments.box_temperature(alpha, dim, streaming))
    scene = Scene(dim=dim, particles=n, replicas=replicas, dtype=dtype, box=box)
    settings = {
        "alpha": alpha,
        "time": time,
        "omega0": omega0,
        "free_cooling": args.free_cooling,
        "seed": _validate.integer("seed", args.seed, 0, 2**63 - 1),
        "lags": _validate.integer("lags", BOX["lags"] if args.lags is None else args.lags, 1, 10**5),
    }
    if args.transient is not None:
        settings["transient"] = _validate.real("transient", args.transient, 0.0, time, hi_open=True)
    if args.fields_every is not None:
        settings["fields_every"] = _validate.real("fields_every", args.fields_every, 0.0, lo_open=True)
    every = _validate.real("checkpoint_every", args.checkpoint_every, 0.0, lo_open=True)
    if args.checkpoint is not None:
        check_out_file("checkpoint", args.checkpoint, stream=False)
        settings |= {"checkpoint": args.checkpoint, "checkpoint_every": every}
    return scene, settings


def fields_path(args) -> str | None:
    """The fields file beside the JSON (``FIELDS_SUFFIX``), with --fields-every; bad input unless --json names a
    file (the fields need a place beside it)."""
    if args.fields_every is None:
        return None
    if args.json is None or _io.target(args.json)[1]:
        raise BadInput(
            f"fields_every: the fields are saved beside the JSON file: give --json PATH, a file (got {args.json!r})"
        )
    root, ext = os.path.splitext(args.json)
    return (root if ext.lower() == ".json" else args.json) + FIELDS_SUFFIX


#: The flags of --scan-sizes alone, (flag, dest).
SCAN_ONLY = (("--density", "density"), ("--amplitude", "amplitude"), ("--eta-star", "eta_star"),
             ("--target-error", "target_error"))  # fmt: skip
#: The box's flags that --scan-sizes refuses, (flag, dest, what the scan does instead).
SCAN_REFUSES = (
    ("--size", "size", "the slab lengths are --scan-sizes"),
    ("--size-z", "size_z", "the slab is L x LY x LY, LY of --size-y"),
    ("--particles", "particles", "each slab holds --density particles per l^d"),
    ("--cells", "cells", "each slab has the box's default cells at T_st"),
    ("--dt", "dt", "each slab has the box's default time step at T_st"),
    ("--transient", "transient", "the fits start at t = 1"),
    ("--fields-every", "fields_every", "the scan saves no fields"),
    ("--lags", "lags", "it fits imposed waves, not correlations"),
    ("--checkpoint", "checkpoint", "a scan keeps no checkpoint (a size's run lasts about a minute)"),
    ("--coordinator", "coordinator", "a scan runs in one process"),
    ("--num-processes", "num_processes", "a scan runs in one process"),
    ("--process-id", "process_id", "a scan runs in one process"),
)


def eta_of(text: str | None) -> tuple[float, float] | None:
    """--eta-star E[,ERR]: eta* in (0, 100] and its error in [0, 100] (default 0)."""
    if text is None:
        return None
    parts = [x.strip() for x in str(text).split(",")]
    if len(parts) > 2:
        raise BadInput(f"eta_star must be E or E,ERR (eta* and its error), got {text!r}")
    value = _validate.real("eta_star", parts[0], 0.0, 100.0, lo_open=True)
    err = _validate.real("eta_star", parts[1], 0.0, 100.0) if len(parts) == 2 else 0.0
    return value, err


def scan_run(args) -> int:
    """``jaxdsmc box --scan-sizes``: the flags checked, the scan (``hcs_box.scan``), the JSON, the report."""
    from jaxdsmc import hcs_box

    for flag, dest, instead in SCAN_REFUSES:
        if getattr(args, dest) is not None:
            raise BadInput(f"{dest}: --scan-sizes does not take {flag}: {instead}")
    if args.free_cooling or args.distributed:
        flag = "--free-cooling" if args.free_cooling else "--distributed"
        raise BadInput(f"scan_sizes: --scan-sizes does not take {flag} (the steady representation, one process)")
    dim = _validate.integer("dim", args.dim, 2, 3)
    settings = {
        "dim": dim,
        "sizes": hcs_box.check_sizes(args.scan_sizes),
        "width": None if args.size_y is None else _validate.real("size_y", args.size_y, 0.0, 1e4, lo_open=True),
        "density": None if args.density is None else _validate.real("density", args.density, 0.0, 1e7, lo_open=True),
        "replicas": _validate.integer("replicas", BOX_SCAN["replicas"] if args.replicas is None else args.replicas, 2),
        "amplitude": _validate.real(
            "amplitude", BOX_SCAN["amplitude"] if args.amplitude is None else args.amplitude, 0.0, 10.0, lo_open=True
        ),
        "time": None if args.time is None else _validate.real("time", args.time, 1.0, 1e6, lo_open=True),
        "omega0": None if args.omega0 is None else _validate.real("omega0", args.omega0, 0.0),
        "eta_star": eta_of(args.eta_star),
        "seed": _validate.integer("seed", args.seed, 0, 2**63 - 1),
        "dtype": _validate.choice("dtype", args.dtype, DTYPES),
    }
    if args.target_error is not None:
        settings["target_error"] = _validate.real("target_error", args.target_error, 0.0, 1.0, lo_open=True)
    alpha = _validate.real("alpha", args.alpha, 0.0, 1.0)
    if args.json:
        check_out_file("json", args.json)
    result = hcs_box.scan(alpha, progress=not args.quiet, **settings)
    if args.json:
        _io.write_json(args.json, _io.stamped(strict(result)))
    with report_to(args.json):
        print(report_box_scan(result))
    warn([result])
    return 0


def run(args) -> int:
    """``jaxdsmc box``: settings, run, the fields file, the JSON, then the report (``--scan-sizes``: ``scan_run``)."""
    if args.scan_sizes is not None:
        return scan_run(args)
    scene, settings = setup(args)
    join_run(args, scene.replicas)
    path = fields_path(args)
    if distributed.is_main():
        if args.json:
            check_out_file("json", args.json)
        if path is not None:
            check_out_file("fields", path, stream=False)
    result, series = experiments.box_gas(scene, progress=not args.quiet, **settings)
    if not distributed.is_main():
        return 0
    if series is not None:  # first: the JSON names it
        arrays = series.arrays()
        _io.write_with(path, lambda tmp: np.savez_compressed(tmp, **arrays))
        result = result.replace(fields_file=path)
    data = strict(result)
    if args.json:
        _io.write_json(args.json, _io.stamped(data))
    with report_to(args.json):  # with --json -, stdout holds the JSON alone
        print(report_box(result))
    warn([result])
    return INTERRUPTED if result.interrupted else 0

"""The ``jaxdsmc`` commands: from the parsed flags (``jaxdsmc.cli``) to the validated settings, the run, the
files and the report (``jaxdsmc.reports``). Imported by ``cli.main`` once the flags are parsed."""

from __future__ import annotations

import os
import sys

import numpy as np

from jaxdsmc import _io, _validate, distributed, experiments, response, restitution, shear
from jaxdsmc._supervisor import cluster
from jaxdsmc._validate import BadInput
from jaxdsmc.cli import (
    ALPHAS,
    BAD_INPUT,
    DEFAULT,
    INTERNAL,
    INTERRUPTED,
    LOST,
    QUICK,
    SHEAR_MIN_TIME,
    SHEAR_RESPONSE,
    SHEAR_STEADY,
)
from jaxdsmc.reports import (
    fmt,
    heat_table,
    report_cool,
    report_sensitivity,
    report_shear,
    report_steady,
    report_transport,
    report_viscosity,
    table,
)
from jaxdsmc.results import Sensitivity
from jaxdsmc.runner import SimulationError
from jaxdsmc.scene import DTYPES, Scene


def _join(args, argv: list[str], walkers: int) -> int | None:
    """Start or join the multi-process run that the flags ask for. In the process that the user started,
    run the command in a supervised child and return its exit code; in that child (or without the flags)
    join the run and return None, so that the caller runs the command."""
    where = cluster(args)
    if where is None:
        return None
    uneven = "replicas x points = {} must be a multiple of the {} processes"
    if where["num_processes"] is not None and walkers % where["num_processes"]:  # known: before anyone waits
        raise BadInput(uneven.format(walkers, where["num_processes"]))
    if not distributed.as_worker():
        label = "this process" if where["process_id"] is None else f"process {where['process_id']}"
        return distributed.supervise(argv, label)
    distributed.initialize(**where)
    if walkers % distributed.processes():  # detected: every process fails alike, or by the runtime's abort
        raise BadInput(uneven.format(walkers, distributed.processes()))
    return None


def _scene(args) -> Scene:
    dim = _validate.integer("dim", args.dim, 2, 3)
    n = _validate.integer("particles", args.particles, 2)
    pairs = None if args.pairs is None else _validate.integer("pairs", args.pairs, 1, n // 2)
    name = getattr(args, "law", "constant")
    law = restitution.law(name)
    steady_shear = args.command == "shear" and not args.navier_stokes  # heated by the shear, not the streaming
    if args.command != "cool" and not steady_shear and not law.steady:
        raise BadInput(f"law: {name!r} has no steady representation (alpha depends on the impact speed); use cool")
    return Scene(
        restitution=law,
        dim=dim,
        particles=n,
        replicas=_validate.integer("replicas", args.replicas, 1),
        dtype=_validate.choice("dtype", args.dtype, DTYPES),
        pairs=pairs,
    )


def _settings(args) -> dict:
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
        _out_folder("checkpoint", args.checkpoint)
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


#: Estimators of ``steady --sensitivity``: the first is the default (docs/differentiability.md, "Two estimators").
SENSITIVITY_METHODS = ("differences", "score")


def _sensitivity_method(args) -> str | None:
    """The estimator of ``steady --sensitivity`` (None without --sensitivity; the flag alone is refused)."""
    method = getattr(args, "sensitivity_method", None)
    if not getattr(args, "sensitivity", False):
        if method is not None:
            raise BadInput("sensitivity_method: --sensitivity-method needs --sensitivity")
        return None
    return (
        SENSITIVITY_METHODS[0]
        if method is None
        else _validate.choice("sensitivity_method", method, SENSITIVITY_METHODS)
    )


def _check_steady_sensitivity(args, settings: dict) -> None:
    """steady --sensitivity needs omega0 > 0 (the steps of omega0 are relative; the score's windows last a
    multiple of 1/omega0) and, for the score, room for one window of ``Windows.window`` / omega0 after the
    transient. Checked once the processes have joined: the default omega0 is computed with JAX, which must
    not start before ``distributed.initialize``."""
    from jaxdsmc.sensitivity import Windows

    omega0 = (
        settings["omega0"] if "omega0" in settings else experiments.default_omega0(settings["alpha"], int(args.dim))
    )
    if omega0 <= 0:
        raise BadInput("omega0: --sensitivity needs omega0 > 0 (the steady state of the elastic gas needs none)")
    if args.sensitivity_method == "differences":
        return
    time = settings["time"]
    transient = settings.get("transient", min(max(10.0, 5.0 / omega0), time / 2))
    need = transient + Windows.window / omega0
    if time < need:
        raise BadInput(f"time: --sensitivity needs time >= transient + {Windows.window:g}/omega0 = {need:.4g}")


def _shear_setup(args) -> tuple:
    """``shear``: its defaults filled in, its flags checked together; returns the run function and the
    number of parameter points (1 for the steady flow; the twin and the amplitudes for the response)."""
    ns = args.navier_stokes
    for key, value in (SHEAR_RESPONSE if ns else SHEAR_STEADY).items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    if not ns:
        for name in ("amplitudes", "estimator", "target_error"):
            if getattr(args, name) is not None:
                raise BadInput(f"{name}: --{name.replace('_', '-')} needs --navier-stokes")
        if args.thermostat:
            raise BadInput("thermostat: --thermostat needs --navier-stokes (the steady flow is heated by the shear)")
        time = _validate.real("time", args.time, 0.0, lo_open=True)
        if time < SHEAR_MIN_TIME:
            need = f"time >= {SHEAR_MIN_TIME:g} (its transient, docs/shear.md)"
            raise BadInput(f"time: the steady shear flow needs {need}")
        rate = None if args.rate is None else _validate.real("rate", args.rate, 0.0, lo_open=True)
        return (lambda scene, **kw: shear.steady(scene, rate=rate, **kw)), 1
    for name in ("rate", "time", "transient"):
        if getattr(args, name) is not None:
            raise BadInput(
                f"{name}: --navier-stokes sets its shear rates (--amplitudes) and its window itself (docs/shear.md)"
            )
    given = response.AMPLITUDES if args.amplitudes is None else [x.strip() for x in args.amplitudes.split(",")]
    amps = response.check_amplitudes(given)
    estimator = response.ESTIMATOR if args.estimator is None else args.estimator
    _validate.choice("estimator", estimator, response.ESTIMATORS)
    options = {"amplitudes": amps, "thermostat": args.thermostat, "estimator": estimator}
    return (lambda scene, **kw: response.navier_stokes(scene, **options, **kw)), len(amps) + 1


def _sensitivity(command: str, scene, result, settings: dict, progress: bool, method: str) -> Sensitivity | None:
    """The "sensitivity" entry of ``cool``/``steady`` (``jaxdsmc.sensitivity``), same scene, time and seed;
    with --checkpoint PATH its run is checkpointed to PATH.sensitivity. None, with a warning, after an
    interrupted run (Ctrl-C ends the command); an interrupted sensitivity run adds a warning."""
    from jaxdsmc import differences, sensitivity

    if result["interrupted"]:
        result["warnings"].append("sensitivity: not run, the run was interrupted")
        return None

    common = {
        "time": settings["time"],
        "seed": settings["seed"],
        "transient": result["transient"],
        "progress": progress,
    }
    if "checkpoint" in settings:
        common |= {
            "checkpoint": f"{settings['checkpoint']}.sensitivity",
            "checkpoint_every": settings["checkpoint_every"],
        }
    if command == "steady":
        estimator = differences.steady if method == "differences" else sensitivity.steady
        out = estimator(scene, settings["alpha"], result["omega0"], **common)
    else:
        out = sensitivity.cool(scene, settings["alpha"], g_c=settings.get("g_c", 1.0), **common)
    if out["interrupted"]:
        result["warnings"].append("sensitivity: its run was interrupted: the derivatives cover it up to there")
    return Sensitivity.build(out)


def _viscosity(scene, **settings):
    return experiments.viscosity(scene, **settings)[0]


def _transport(scene, **settings):
    return experiments.transport(scene, **settings)[0]


COMMANDS = {
    "cool": (experiments.cool, report_cool),
    "steady": (experiments.steady, report_steady),
    "viscosity": (_viscosity, report_viscosity),
    "transport": (_transport, report_transport),
}


def _alphas(text: str | None) -> np.ndarray:
    """The --alphas list: comma-separated, each in [0, 1], no repeats."""
    if text is None:
        return np.array(ALPHAS)
    values = [_validate.real("alphas", x.strip(), 0.0, 1.0) for x in text.split(",")]
    if len(set(values)) != len(values):
        raise BadInput(f"alphas must not repeat a value, got {text!r}")
    return np.array(values)


def _warn(results: list[dict]) -> None:
    """Every warning of the results, once, on stderr."""
    seen = []
    for r in results:
        seen += [w for w in r.get("warnings", []) if w not in seen]
    for w in seen:
        print(f"jaxdsmc: warning: {w}", file=sys.stderr)


def _strict(result) -> dict:
    """``result`` as strict JSON data; values that are not finite become null, and say so in "warnings"
    (also appended to the result's own, which the command prints)."""
    nulled: list[str] = []
    data = _io.to_strict(result, nulled=nulled)
    if nulled:
        shown = ", ".join(nulled[:5]) + (f" and {len(nulled) - 5} more" if len(nulled) > 5 else "")
        note = f"{len(nulled)} values that could not be measured are null: {shown}"
        data["warnings"].append(note)
        result["warnings"].append(note)
    return data


def _out_folder(name: str, path: str) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise BadInput(f"{name}: the folder of {path!r} does not exist")
    if os.path.isdir(path):
        raise BadInput(f"{name}: {path!r} is a folder, not a file")


def _routes(args) -> int:
    """``reproduce --routes``: the routes table (``jaxdsmc.routes``), N = 2000 and 16 replicas unless given."""
    from jaxdsmc import routes

    if args.heat or args.alphas is not None or args.dim is not None:
        own = "has its own alphas and dimensions (docs/shear.md); drop --heat/--alphas/--dim"
        raise BadInput(f"routes: --routes {own}")
    size = {
        "particles": _validate.integer("particles", args.particles or 2000, 2),
        "replicas": _validate.integer("replicas", args.replicas or 16, response.MIN_REPLICAS),
        "seed": _validate.integer("seed", args.seed or 0, 0, 2**62),
    }
    _make_out(args.out)
    rows = routes.reproduce(args.out, quick=args.quick, progress=not args.quiet, **size)
    n, r, seed = size["particles"], size["replicas"], size["seed"]
    print(f"jaxdsmc reproduce --routes: N={n}  replicas={r} per batch  seed={seed}")
    keys = ("eta_star_response", "eta_star_gk_direct", "eta_star_gk1_direct", "j2_0", "j2_0_decorrelated")
    print("  d  alpha   response            GK J' direct        GK J direct         J2(0)               J2(0) decorr.")
    for r in rows:
        cells = [fmt(r[k], r[k + "_err"], 4) for k in keys]
        print(f"  {r['dim']}  {r['alpha']:5.2f}   " + "  ".join(f"{c:18s}" for c in cells))
    print(f"table and figure in {args.out}")
    return 0


def _make_out(out: str) -> None:
    if distributed.is_main():  # files are process 0's business; the others stop at their first collective
        if os.path.exists(out) and not os.path.isdir(out):
            raise BadInput(f"out: {out!r} exists and is not a folder")
        if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
            raise BadInput(f"out: the folder above {out!r} does not exist")
        os.makedirs(out, exist_ok=True)


def reproduce(args, argv: list[str]) -> int:
    if args.routes:
        return _routes(args)
    base = QUICK if args.quick else DEFAULT
    for key, value in base.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    scene = _scene(args)
    settings = _settings(args)
    alphas = _alphas(args.alphas)
    cluster(args)
    if (code := _join(args, argv, scene.replicas * len(alphas))) is not None:
        return code
    _make_out(args.out)
    from jaxdsmc import figures

    run = experiments.transport if args.heat else experiments.viscosity
    results = run(scene, alphas, progress=not args.quiet, **settings)
    if not distributed.is_main():
        return 0
    data = [_strict(r) for r in results]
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
    print(f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s); figures and tables in {out}")
    _warn(results)
    return 0


def calibrate(args) -> int:
    from jaxdsmc import calibrate as cal

    try:
        law = restitution.law(args.law).name
        dim = _validate.integer("dim", args.dim, 2, 3)
        seed = _validate.integer("seed", args.seed, 0, 2**63 - 2)
        for name, path in (("json", args.json), ("plot", args.plot)):
            if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
                raise BadInput(f"{name}: the folder of {path!r} does not exist")
        data = cal.read_csv(args.data)
        size = {k: getattr(args, k) for k in ("particles", "replicas", "iterations", "error_runs", "data_correlation")}
        result = cal.calibrate(data, law=law, dim=dim, seed=seed, **size)  # validates the size
    except BadInput as exc:  # not any ValueError: a failed fit (LinAlgError) is no fault of the input
        print(f"jaxdsmc: error: {exc}", file=sys.stderr)
        return BAD_INPUT
    if args.json:  # the files first: what the report says is on disk when it is printed
        _io.write_json(args.json, _io.stamped(result))
    if args.plot:
        cal.plot(data, result, args.plot)
    if not args.quiet:
        s = result["settings"]
        print(f"jaxdsmc calibrate: {args.data}  law={law}  d={dim}  N={s['particles']}  replicas={s['replicas']}")
        for name, p in result["parameters"].items():
            print(f"  {name:<10s} {fmt(p['value'], p['err'])}")
        if result["errors_estimated"]:
            print(f"  chi2 / dof = {result['chi2']:.2f} / {result['dof']} (data errors estimated from the residuals)")
        else:
            print(
                f"  chi2 = {result['chi2']:.2f}, expected {result['chi2_expected']:.1f} "
                f"({result['dof_effective']:.1f} effective degrees of freedom), p = {result['p_value']:.3g}"
            )
        step = ", ".join(f"{k} {v:.2g}" for k, v in result["last_step"].items())
        state = "converged" if result["converged"] else "not converged"
        print(f"  last descent step: {step} ({state} after {result['iterations_used']} model runs)")
        print(f"wall time {result['wall_time_s']:.1f} s")
    _warn([result])
    return 0


def _command(args, argv: list[str]) -> int:
    if args.command == "reproduce":
        return reproduce(args, argv)
    if args.command == "calibrate":
        return calibrate(args)
    points, run = 1, None
    if args.command == "shear":
        run, points = _shear_setup(args)
    scene = _scene(args)
    settings = _settings(args)
    cluster(args)
    if (code := _join(args, argv, scene.replicas * points)) is not None:
        return code
    if args.json and distributed.is_main():
        _out_folder("json", args.json)
    method = _sensitivity_method(args)
    if args.command == "steady" and args.sensitivity:
        args.sensitivity_method = method
        _check_steady_sensitivity(args, settings)
    if run is None:
        run, report = COMMANDS[args.command]
    else:
        report = report_shear
    result = run(scene, progress=not args.quiet, **settings)
    if getattr(args, "sensitivity", False):
        result = result.replace(sensitivity=_sensitivity(args.command, scene, result, settings, not args.quiet, method))
    if not distributed.is_main():
        return 0
    data = _strict(result)
    if args.json:  # first: what the report says is on disk when it is printed
        _io.write_json(args.json, _io.stamped(data))
    print(report(result))
    if getattr(result, "sensitivity", None) is not None:
        print(report_sensitivity(result["sensitivity"]))
    _warn([result])
    return 0


def run(args, argv: list[str]) -> int:
    """Run the parsed command ``args`` (``jaxdsmc.cli.main``); every failure is one line on stderr with the
    exit code of ``cli.EXIT_CODES``. In a multi-process run the process ends at once (``distributed.fail``),
    and a failure that is neither bad input nor numerical is most likely a lost peer: exit 1."""
    try:
        return _command(args, argv)
    except BadInput as exc:
        return _end(f"jaxdsmc: error: {exc}", BAD_INPUT)
    except OSError as exc:
        return _end(f"jaxdsmc: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), BAD_INPUT)
    except KeyboardInterrupt:
        if distributed.joined():
            distributed.fail("interrupted (a multi-process run keeps no partial result)", INTERRUPTED)
        return _end("jaxdsmc: interrupted", INTERRUPTED)
    except Exception as exc:  # not the input's fault: one line instead of a traceback, with its own exit code
        return _failure(exc, args)


NUMERICAL = (SimulationError, ArithmeticError, np.linalg.LinAlgError)


def _failure(exc: Exception, args) -> int:
    """End a numerical or internal failure ``exc``: one line with what failed and what to try, exit 3.
    A checkpoint is left as the run last saved it."""
    first = (str(exc).strip().splitlines() or [""])[0][:300]
    what = f"{type(exc).__name__}: {first}" if first else type(exc).__name__
    numerical = isinstance(exc, NUMERICAL)
    if distributed.joined() and not numerical:
        distributed.fail(f"{what} (another process may have failed)", LOST)
    if isinstance(exc, SimulationError):  # its message says what to try
        kind, hint = "numerical failure", ""
    elif numerical:
        other = "--dtype float64, " if getattr(args, "dtype", "float64") != "float64" else ""
        kind, hint = "numerical failure", f"; try other settings ({other}more particles or replicas, a longer run)"
    else:
        kind, hint = "internal failure", "; please report it with the command line"
    checkpoint = getattr(args, "checkpoint", None)
    if checkpoint is not None and os.path.exists(checkpoint):
        hint += f"; the checkpoint {checkpoint!r} is kept: the same command resumes from it"
    return _end(f"jaxdsmc: error: {kind}: {what}{hint}", INTERNAL)


def _end(line: str, code: int) -> int:
    """``line`` on stderr, exit ``code``; in a multi-process run at once (``distributed.fail``)."""
    if distributed.joined():
        distributed.fail(line.removeprefix("jaxdsmc: error: "), code)
    print(line, file=sys.stderr)
    return code

"""The ``jaxdsmc`` command line.

Every failure is one line on stderr; the exit code tells whose it is (``EXIT_CODES``, also in ``--help``):
bad input (``BadInput``: a flag out of its range, an unusable file or checkpoint) ends the program with
exit code 2 before anything is run or written, and the line names the flag and what it allows; a
numerical or internal failure (anything else, NumPy's ``LinAlgError`` included although it is a
ValueError) with exit code 3 and a line that says what failed and what to try; a checkpoint stays where
it is, so that the same command resumes from it. Output files are strict JSON,
CSV and PNG written atomically (``jaxdsmc._io``); a quantity that cannot be measured is null in the JSON,
with the reason in its "warnings" and on stderr.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

from jaxdsmc import _host, _io, _validate, distributed, experiments, response, restitution, shear
from jaxdsmc._validate import BadInput
from jaxdsmc.runner import SimulationError
from jaxdsmc.scene import DTYPES, Scene

#: Exit codes: bad input (argparse's convention), a numerical or internal failure, an interrupt outside the
#: run loop; a multi-process run that lost a peer ends with 1.
BAD_INPUT, INTERNAL, INTERRUPTED, LOST = 2, 3, 130, 1
EXIT_CODES = (
    f"exit codes: 0 done; {BAD_INPUT} bad input (the line names the flag and what it allows; nothing was run "
    f"or written); {INTERNAL} a numerical or internal failure (the line says what failed and what to try; a "
    f"--checkpoint file is kept: the same command resumes from it); {LOST} a multi-process run that lost a "
    f"process; {INTERRUPTED} interrupted."
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        self.exit(2, f"jaxdsmc: error: {message}\n")


#: viscosity defaults: N = 2000 resolves no finite-N change of eta* at 1% (benchmarks/accuracy_cost.py)
VISCOSITY = {"time": "3000", "particles": "2000", "replicas": "16"}
#: shear defaults: the steady flow (a 1% a* in about 20 s here, docs/shear.md) and the response route
SHEAR_STEADY = {"time": "100", "particles": "1000", "replicas": "8"}
SHEAR_RESPONSE = {"particles": "2000", "replicas": "16"}
#: The steady shear flow forgets its initial state within about 10-30 time units (docs/shear.md).
SHEAR_MIN_TIME = 20.0
#: The paper's run (N = 10^4) and the quick one, for ``reproduce``.
DEFAULT = {"dim": "2", "particles": "10000", "replicas": "16", "time": "1000", "seed": "0", "dtype": "float32"}
QUICK = {"dim": "2", "particles": "2000", "replicas": "8", "time": "800", "seed": "0", "dtype": "float32"}
ALPHAS = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2)


def _common(p: argparse.ArgumentParser, *, time: str | None, particles: str | None = "10000", replicas="16"):
    """The flags of every run; a default of None is the command's own (its help says which)."""
    own = lambda d: "the command's (see above)" if d is None else d  # noqa: E731
    p.add_argument("--alpha", required=True, help="coefficient of normal restitution, in [0, 1]")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument("--particles", default=particles, help=f"particles per replica, >= 2; default {own(particles)}")
    p.add_argument("--replicas", default=replicas, help=f"independent replicas, >= 1; default {own(replicas)}")
    p.add_argument("--time", default=time, help=f"simulated time (units l/v0(T(0))), > 0; default {own(time)}")
    p.add_argument("--seed", default="0", help="random seed, >= 0; default 0")
    p.add_argument("--dtype", default="float32", help=f"velocity precision, one of {', '.join(DTYPES)}")
    p.add_argument("--pairs", default=None, help="candidate pairs per step, in [1, particles // 2]")
    p.add_argument("--transient", default=None, help="time discarded before averaging (default: automatic)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the results as JSON to PATH")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    checkpoint_flags(p)
    p.add_argument("--law", default="constant", help="restitution law: constant (default) or exponential")
    p.add_argument("--g-c", default=None, help="speed scale g_c > 0 of the exponential law (--alpha is alpha_inf)")
    add_distributed(p)


def checkpoint_flags(p: argparse.ArgumentParser) -> None:
    """--checkpoint and --checkpoint-every; ``_settings`` hands them to the experiment, which hands them to
    ``jaxdsmc.simulate``."""
    p.add_argument("--checkpoint", default=None, metavar="PATH", help="save the run to PATH; resume from it if present")
    p.add_argument(
        "--checkpoint-every", default="60", metavar="SECONDS", help="wall time between checkpoints, > 0; default 60"
    )


def _sensitivity_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--sensitivity",
        action="store_true",
        help="also measure the derivatives with respect to the parameters (a second, forward-mode run)",
    )


def _origins_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--origins",
        default="natural",
        help="time origins of the correlations: natural (the run's states: J', Eq. 26; default) or decorrelated "
        "(no velocity correlations: the one-particle J, Eq. 25; needs >= 2 replicas; docs/shear.md)",
    )


def add_distributed(p: argparse.ArgumentParser) -> None:
    """The flags of a multi-process run (``jaxdsmc.distributed``), for every long-running command; the
    command then calls ``_join`` once it has validated its own flags."""
    g = p.add_argument_group("many processes (docs/distributed.md)")
    g.add_argument("--coordinator", default=None, metavar="HOST:PORT", help="address of process 0's coordinator")
    g.add_argument("--num-processes", default=None, help="number of processes, >= 1")
    g.add_argument("--process-id", default=None, help="this process's number, in [0, num-processes - 1]")
    g.add_argument("--distributed", action="store_true", help="detect the cluster (Slurm, Open MPI) for the rest")


def cluster(args) -> dict | None:
    """The validated arguments of ``distributed.initialize``, or None for a single-process run: all three
    of --coordinator, --num-processes, --process-id, or --distributed with any of them (detected: the rest).
    Also checks the environment's JAXDSMC_KERNELS."""
    _host.kernels()
    given = {"coordinator": args.coordinator, "num_processes": args.num_processes, "process_id": args.process_id}
    if not args.distributed and all(v is None for v in given.values()):
        return None
    if not args.distributed and any(v is None for v in given.values()):
        raise BadInput("--coordinator, --num-processes and --process-id go together (or use --distributed)")
    out = {"coordinator": None, "num_processes": None, "process_id": None}
    if args.coordinator is not None:
        host, _, port = args.coordinator.rpartition(":")
        if not host:
            raise BadInput(f"coordinator must be HOST:PORT, got {args.coordinator!r}")
        out["coordinator"] = f"{host}:{_validate.integer('coordinator port', port, 1, 65535)}"
    if args.num_processes is not None:
        out["num_processes"] = _validate.integer("num_processes", args.num_processes, 1)
    if args.process_id is not None:
        hi = None if out["num_processes"] is None else out["num_processes"] - 1
        out["process_id"] = _validate.integer("process_id", args.process_id, 0, hi)
    return out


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


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="jaxdsmc", description="DSMC of granular gases (inelastic hard disks and spheres).", epilog=EXIT_CODES
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("cool", help="free cooling from a Maxwellian at T(0) = 1/2 (Haff's law)")
    _common(p, time="50")
    _sensitivity_flag(p)
    p = sub.add_parser("steady", help="steady state of the accelerating-streaming representation (Eq. 14)")
    _common(p, time="200")
    _sensitivity_flag(p)
    p.add_argument("--omega0", default=None, help="streaming rate, >= 0; default zeta0_Sonine / 2")
    p = sub.add_parser("viscosity", help="Green-Kubo shear viscosity eta* (Eqs. 24-29)")
    _common(p, **VISCOSITY)
    p.add_argument("--omega0", default=None, help="streaming rate, >= 0; default zeta0_Sonine / 2 (0 at alpha = 1)")
    p.add_argument("--target-error", default=None, help="stop once the relative error of eta* is at most this")
    _origins_flag(p)
    p = sub.add_parser("calibrate", help="fit the restitution law to a measured free-cooling curve T(t)")
    p.add_argument("--data", required=True, metavar="CSV", help="header t,T or t,T,T_err; t from 0, T(0) initial")
    p.add_argument("--law", default="constant", help="restitution law: constant (default) or exponential")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument("--seed", default="0", help="random seed of the descent (the error run uses seed + 1)")
    p.add_argument("--particles", default="2000", help="N of the model, >= 2; default 2000 (finite-N cooling)")
    p.add_argument("--replicas", default="16", help="replicas of the model, >= 2; default 16")
    p.add_argument("--iterations", default="15", help="descent iterations, >= 1; default 15")
    p.add_argument(
        "--data-correlation",
        default="simulated",
        help="the data's errors across times: simulated (correlated as the model's fluctuations; default) or none",
    )
    p.add_argument("--json", default=None, metavar="PATH", help="write the results as JSON to PATH")
    p.add_argument("--plot", default=None, metavar="PNG", help="plot data, fit and residuals to PNG")
    p.add_argument("--quiet", action="store_true", help="no report, only errors")
    p = sub.add_parser("transport", help="Green-Kubo eta*, kappa* and mu* from one run (docs/physics.md)")
    _common(p, **VISCOSITY)
    p.add_argument("--omega0", default=None, help="streaming rate, >= 0; default zeta0_Sonine / 2 (0 at alpha = 1)")
    p.add_argument(
        "--target-error", default=None, help="stop once the relative errors of eta*, kappa*, mu* are at most this"
    )
    _origins_flag(p)
    p = sub.add_parser("shear", help="uniform shear flow: the steady flow, or (--navier-stokes) eta* by response")
    _common(p, time=None, particles=None, replicas=None)
    p.add_argument("--rate", default=None, help="shear rate a > 0 of the steady flow; default a*_Grad nu0")
    g = p.add_argument_group("Navier-Stokes viscosity by response (docs/shear.md)")
    g.add_argument("--navier-stokes", action="store_true", help="eta* of the cooling gas from its response to shear")
    g.add_argument(
        "--amplitudes",
        default=None,
        help=f"comma-separated nominal a* at the window's end, each in (0, {response.MAX_AMPLITUDE}]; default "
        + ",".join(f"{a:g}" for a in response.AMPLITUDES),
    )
    g.add_argument("--thermostat", action="store_true", help="constant a_st: the thermostatted gas")
    g.add_argument("--estimator", default=None, help="subtraction or plain; default " + response.ESTIMATOR)
    g.add_argument("--target-error", default=None, help="add batches of replicas until the relative error of eta*")
    p = sub.add_parser(
        "reproduce", help="Figs. 1-3 of the seed paper: eta*, J'(0), J1(0) for alpha = 1 ... 0.2 (--heat: kappa*, mu*)"
    )
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--quick", action="store_true", help=f"a smaller run: {QUICK}")
    for flag, help_ in (
        ("--dim", "2 or 3"),
        ("--particles", "particles per replica"),
        ("--replicas", "replicas per alpha"),
        ("--time", "simulated time"),
        ("--seed", "random seed"),
        ("--dtype", "float32 or float64"),
        ("--pairs", "candidate pairs per step"),
    ):
        p.add_argument(flag, default=None, help=f"{help_} (default: the paper's run, see the README)")
    p.add_argument("--heat", action="store_true", help="also kappa* and mu* (Figs. 4, 5; the transport scene)")
    p.add_argument(
        "--routes",
        action="store_true",
        help="instead: eta* by Green-Kubo (J' and J) and by shear response, d = 2 and 3, to 1%% (J: 2%%; --quick: "
        "5%%, 10%%); routes.csv, routes.json, eta_routes.png, points/ (docs/shear.md)",
    )
    p.add_argument("--alphas", default=None, help="comma-separated alphas in [0, 1]; default 1.0,0.9,...,0.2")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    checkpoint_flags(p)
    add_distributed(p)
    return parser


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
        out["origins"] = _validate.choice("origins", args.origins, experiments.ORIGINS)
        if _validate.integer("replicas", args.replicas, 1) < 2:
            raise BadInput(
                "replicas: --origins decorrelated needs at least 2 replicas (each particle of an origin comes "
                "from another replica)"
            )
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


def _check_steady_sensitivity(args, settings: dict) -> None:
    """steady --sensitivity needs omega0 > 0 and room for one window of ``Windows.window`` / omega0 after the
    transient. Checked once the processes have joined: the default omega0 is computed with JAX, which must
    not start before ``distributed.initialize``."""
    from jaxdsmc.sensitivity import Windows

    omega0 = (
        settings["omega0"] if "omega0" in settings else experiments.default_omega0(settings["alpha"], int(args.dim))
    )
    if omega0 <= 0:
        raise BadInput("omega0: --sensitivity needs omega0 > 0 (its windows last a multiple of 1/omega0)")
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


def _fmt(value, err=None, digits=5, with_err=True) -> str:
    """``value +- err``; "n/a" for a quantity that could not be measured (None), "+- n/a" for its error."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if not with_err:
        return f"{value:.{digits}f}"
    if err is None or (isinstance(err, float) and not math.isfinite(err)):
        return f"{value:.{digits}f} +- n/a"
    return f"{value:.{digits}f} +- {err:.{digits}f}"


def _header(r: dict) -> str:
    return (
        f"d={r['dim']}  N={r['particles']}  replicas={r['replicas']}  alpha={r['alpha']:g}  seed={r['seed']}  "
        f"{r['dtype']}  {r['pairs_per_step']} candidate pairs/step"
    )


def _footer(r: dict) -> list[str]:
    return [
        f"collisions per particle  {r['collisions_per_particle']:.1f}   acceptance {r['acceptance']:.3f}   "
        f"g_max violations {r['gmax_violations']}   max |V_cm|/v0 {r['max_com_speed']:.2e}",
        f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s), "
        f"{_fmt(r['collisions_per_s'] and r['collisions_per_s'] / 1e6, digits=2, with_err=False)} M collisions/s"
        + ("   INTERRUPTED" if r["interrupted"] else ""),
    ]


def report_cool(r: dict) -> str:
    haff = r["haff_temperature"]
    law = "" if r["law"] == "constant" else f"  law=exponential (alpha_inf={r['alpha']:g}, g_c={r['g_c']:g})"
    lines = [
        f"jaxdsmc cool: {_header(r)}{law}",
        "",
        "       t     T(t)                  " + ("  Haff fit" if haff else ""),
    ]
    times, temp, err = r["times"], r["temperature"], r["temperature_err"]
    for i in range(0, len(times), max(1, len(times) // 10)):
        lines.append(
            (f"  {times[i]:7.2f}  {_fmt(temp[i], err[i], 6):22s}  " + (f"{haff[i]:.6f}" if haff else "")).rstrip()
        )
    lines.append("")
    if haff is not None:
        lines.append(
            f"zeta0 (Haff fit, t >= {r['transient']:.2f})     {_fmt(r['zeta0'], r['zeta0_err'])}   "
            f"(first Sonine {r['zeta0_sonine']:.5f})"
        )
    else:
        lines.append(
            f"no Haff law: the restitution depends on the impact speed (averages below over t >= {r['transient']:.2f})"
        )
    sonine = lambda key: f"   (first Sonine {r[key]:.5f})" if r[key] is not None else ""  # noqa: E731
    lines += [
        f"zeta0 (energy loss rate)          {_fmt(r['zeta0_energy'], r['zeta0_energy_err'])}",
        f"a2 of the scaled distribution     {_fmt(r['a2'], r['a2_err'])}{sonine('a2_sonine')}",
        *_footer(r),
    ]
    return "\n".join(lines)


def report_steady(r: dict) -> str:
    lines = [
        f"jaxdsmc steady: {_header(r)}  omega0={r['omega0']:.6g}",
        "",
        f"averages over {r['transient']:.2f} <= t <= {r['time']:g}",
        f"T_st                              {_fmt(r['temperature'], r['temperature_err'])}",
        f"v0_st = sqrt(2 T_st)              {_fmt(r['v0'], r['v0_err'])}",
        f"zeta0 = 2 omega0 / v0_st (Eq. 10) {_fmt(r['zeta0'], r['zeta0_err'])}   "
        f"(first Sonine {r['zeta0_sonine']:.5f})",
        f"zeta0 (energy loss rate)          {_fmt(r['zeta0_energy'], r['zeta0_energy_err'])}",
        f"a2                                {_fmt(r['a2'], r['a2_err'])}   (first Sonine {r['a2_sonine']:.5f})",
        f"collision rate per particle       {_fmt(r['collision_rate'], r['collision_rate_err'], 4)}",
        *_footer(r),
    ]
    return "\n".join(lines)


def _sensitivity(command: str, scene, result: dict, settings: dict, progress: bool) -> dict | None:
    """The "sensitivity" entry of ``cool``/``steady`` (``jaxdsmc.sensitivity``), same scene, time and seed;
    with --checkpoint PATH its run is checkpointed to PATH.sensitivity. None, with a warning, after an
    interrupted run (Ctrl-C ends the command); an interrupted sensitivity run adds a warning."""
    from jaxdsmc import sensitivity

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
        out = sensitivity.steady(scene, settings["alpha"], result["omega0"], **common)
    else:
        out = sensitivity.cool(scene, settings["alpha"], g_c=settings.get("g_c", 1.0), **common)
    if out["interrupted"]:
        result["warnings"].append("sensitivity: its run was interrupted: the derivatives cover it up to there")
    return out


def report_sensitivity(s: dict) -> str:
    """The derivatives as lines "d<observable>/d<parameter>  value +- err"."""
    how = f"; {s['windows']} windows of {s['window_omega0']:g}/omega0" if "windows" in s else ""
    lines = ["", f"sensitivity ({s['estimator']}{how}):"]
    for obs, per in s.items():
        if not isinstance(per, dict) or obs == "temperature_trace":
            continue
        for name, e in per.items():
            lines.append(f"  d{obs}/d{name}".ljust(24) + _fmt(e["value"], e["err"]))
    for name, e in s.get("temperature_trace", {}).items():
        t, v, err = e["times"], e["value"], e["err"]
        picks = sorted({len(t) // 10, len(t) // 2, len(t) - 1})
        lines.append(f"  dT(t)/d{name}: " + "   ".join(f"t={t[i]:g}: {_fmt(v[i], err[i])}" for i in picks))
    lines.append(f"  wall time {s['wall_time_s']:.1f} s")
    return "\n".join(lines)


def _viscosity_lines(r: dict) -> list[str]:
    origins = []
    if r.get("origins") == "decorrelated":
        origins = ["time origins decorrelated: the one-particle J(t) of Eq. 25 (its J2(0) vanishes up to 1/replicas)"]
    return origins + [
        f"T_st {_fmt(r['temperature'], r['temperature_err'])}   v0_st {_fmt(r['v0'], r['v0_err'])}   "
        f"zeta0 {_fmt(r['zeta0'], r['zeta0_err'])}   a2 {_fmt(r['a2'], r['a2_err'])}",
        f"J'(0)  = {_fmt(r['j_prime_0'], r['j_prime_0_err'])}    J1(0) = {_fmt(r['j1_0'], r['j1_0_err'])} "
        f"(exact v0_st^2/2 = {_fmt(r['v0'] and r['v0'] ** 2 / 2, with_err=False)})    "
        f"J2(0) = {_fmt(r['j2_0'], r['j2_0_err'])}",
        f"lambda = {_fmt(r['lambda_eta'], r['lambda_eta_err'], 4)}  (first Sonine {r['lambda_eta_sonine']:.4f}; "
        f"fit 0 <= t <= {_fmt(r['fit_window'], digits=3, with_err=False)})",
        f"eta* (Eq. 27, exponential fit) = {_fmt(r['eta_star'], r['eta_star_err'], 4)}",
        f"eta* (Eq. 24, direct integral) = {_fmt(r['eta_star_direct'], r['eta_star_direct_err'], 4)}",
        f"eta* of the thermostatted gas (unweighted integral) = "
        f"{_fmt(r['eta_star_thermostat'], r['eta_star_thermostat_err'], 4)}",
        f"eta* first Sonine: standard {r['eta_star_sonine']:.4f}, modified {r['eta_star_modified_sonine']:.4f}",
    ]


def report_viscosity(r: dict) -> str:
    lines = [f"jaxdsmc viscosity: {_header(r | {'acceptance': 0})}  omega0={r['omega0']:.6g}", ""]
    lines += [f"averages over {r['transient']:.2f} <= t <= {r['time']:.1f}", *_viscosity_lines(r)]
    lines.append(
        f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s)"
        + ("   INTERRUPTED" if r["interrupted"] else "")
    )
    return "\n".join(lines)


def _heat_lines(r: dict) -> list[str]:
    return [
        f"<S_x Phi_kappa,x>(0) self = {_fmt(r['g_kappa_self_0'], r['g_kappa_self_0_err'])}   "
        f"(exact (d+2)(1 + 2 a2)/4 = {_fmt(r['g_kappa_self_0_exact'], r['g_kappa_self_0_exact_err'])}; "
        f"difference {_fmt(r['g_kappa_self_0_deviation'], r['g_kappa_self_0_deviation_err'])})",
        f"<S_x Phi_mu,x>(0) self    = {_fmt(r['g_mu_self_0'], r['g_mu_self_0_err'])}   "
        f"(exact (d+2) a2/4 = {_fmt(r['g_mu_self_0_exact'], r['g_mu_self_0_exact_err'])}; "
        f"difference {_fmt(r['g_mu_self_0_deviation'], r['g_mu_self_0_deviation_err'])})",
        f"lambda_kappa = {_fmt(r['lambda_kappa'], r['lambda_kappa_err'], 4)}  (first Sonine "
        f"{r['lambda_kappa_sonine']:.4f}, units v0_st/l; fit 0 <= t <= {r['heat_fit_window']:.3f}; "
        f"direct integral to t = {_fmt(r['heat_cutoff'], digits=2, with_err=False)})",
        f"kappa* (exponential fit) = {_fmt(r['kappa_star'], r['kappa_star_err'], 4)}   "
        f"direct integral {_fmt(r['kappa_star_direct'], r['kappa_star_direct_err'], 4)}   "
        f"fit - direct {_fmt(r['kappa_star_fit_minus_direct'], r['kappa_star_fit_minus_direct_err'], 4)}",
        f"kappa* first Sonine: standard {r['kappa_star_sonine']:.4f}, modified {r['kappa_star_modified_sonine']:.4f}",
        f"mu* (exponential fit)    = {_fmt(r['mu_star'], r['mu_star_err'], 4)}   "
        f"direct integral {_fmt(r['mu_star_direct'], r['mu_star_direct_err'], 4)}   "
        f"fit - direct {_fmt(r['mu_star_fit_minus_direct'], r['mu_star_fit_minus_direct_err'], 4)}",
        f"mu* first Sonine: standard {r['mu_star_sonine']:.4f}, modified {r['mu_star_modified_sonine']:.4f}",
    ]


def report_transport(r: dict) -> str:
    lines = [f"jaxdsmc transport: {_header(r | {'acceptance': 0})}  omega0={r['omega0']:.6g}", ""]
    lines += [f"averages over {r['transient']:.2f} <= t <= {r['time']:.1f}", *_viscosity_lines(r), *_heat_lines(r)]
    lines.append(
        f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s)"
        + ("   INTERRUPTED" if r["interrupted"] else "")
    )
    return "\n".join(lines)


def report_shear(r: dict) -> str:
    """The steady flow's report, or the response route's (``route``)."""
    if r.get("route") == "shear_response":
        w = r["window"]
        lines = [
            f"jaxdsmc shear --navier-stokes: {_header(r)}  omega0={r['omega0']:.6g}  {r['gas']} gas",
            "",
            f"switch-on t = {w['switch_on']:.3g}, plateau {w['start']:.3g} <= t <= {w['end']:.3g}; "
            f"{r['batches']} batch(es), {r['replicas_total']} replicas per amplitude, estimator {r['estimator']}",
            "   a* (nominal)  a* (rms)   eta*(a*)",
            *(
                f"   {p['a_star_nominal']:10.3f}  {p['a_star']:8.4f}   {_fmt(p['eta_star'], p['eta_star_err'], 4)}"
                for p in r["points"]
            ),
            f"eta* (a* -> 0, fit eta* + c a*^2)  {_fmt(r['eta_star'], r['eta_star_err'], 4)}   "
            f"chi2 = {_fmt(r['fit']['chi2'], digits=2, with_err=False)} for {r['fit']['dof']} dof   "
            f"(first Sonine {r['eta_star_sonine']:.4f})",
            f"initial slope K(0)/T              {_fmt(r['initial_slope']['value'], r['initial_slope']['err'], 3)}"
            "   (exact: 1)",
            *_footer(r),
        ]
        return "\n".join(lines)
    bal = r["energy_balance"]
    names = [k for k in r if k.startswith("P") and k.endswith("_star")]
    grad = r["grad"] or {}
    ref = lambda k: f"   ({grad[k]:.4f})" if k in grad else ""  # noqa: E731
    lines = [
        f"jaxdsmc shear: {_header(r)}  shear rate a = {r['shear_rate']:.6g}",
        "",
        f"steady uniform shear flow, averages over {_fmt(r['transient'], digits=2, with_err=False)} <= t <= "
        f"{r['time']:g}                 (Grad)",
        f"a* = a / nu0(T)                   {_fmt(r['a_star'], r['a_star_err'])}{ref('a_star')}",
        f"eta* = -P_xy* / a*                {_fmt(r['eta_star'], r['eta_star_err'])}{ref('eta_star')}",
        *(f"P*_{k[1:3]:<31s}{_fmt(r[k], r[k + '_err'])}{ref(k)}" for k in names),
        f"zeta*                             {_fmt(r['zeta_star'], r['zeta_star_err'])}{ref('zeta_star')}",
        f"T                                 {_fmt(r['temperature'], r['temperature_err'])}",
        f"energy balance zeta* + (2/d) a* P_xy* = {_fmt(bal['value'], bal['err'], 6)}   (exactly 0)",
        *_footer(r),
    ]
    return "\n".join(lines)


def table(results: list[dict]) -> str:
    """One line per alpha: the reproduction table ("n/a" where a quantity could not be measured)."""
    head = (
        f"{'alpha':>5} {'eta*':>8} {'+-':>6} {'direct':>8} {'+-':>6} {'Sonine':>7} {'modif.':>7} "
        f"{'lambda':>7} {'+-':>6} {'J`(0)':>7} {'+-':>6} {'J1(0)':>7} {'+-':>6} {'J2(0)':>7} {'+-':>6}"
    )
    cols = [
        ("eta_star", 8, 4),
        ("eta_star_err", 6, 4),
        ("eta_star_direct", 8, 4),
        ("eta_star_direct_err", 6, 4),
        ("eta_star_sonine", 7, 4),
        ("eta_star_modified_sonine", 7, 4),
        ("lambda_eta", 7, 4),
        ("lambda_eta_err", 6, 4),
        ("j_prime_0", 7, 4),
        ("j_prime_0_err", 6, 4),
        ("j1_0", 7, 4),
        ("j1_0_err", 6, 4),
        ("j2_0", 7, 4),
        ("j2_0_err", 6, 4),
    ]
    rows = [head]
    for r in results:
        cells = [f"{_fmt(r[k], digits=d, with_err=False):>{w}}" for k, w, d in cols]
        rows.append(f"{r['alpha']:5.2f} " + " ".join(cells))
    return "\n".join(rows)


def heat_table(results: list[dict]) -> str:
    """One line per alpha: kappa*, mu* and the equal-time checks (deviations from the exact values)."""
    cols = ("kappa_star", "kappa_star_direct", "mu_star", "mu_star_direct")
    head = f"{'alpha':>5} " + " ".join(f"{c:>17} {'+-':>6}" for c in cols)
    head += (
        f" {'k Son.':>7} {'k mod.':>7} {'mu Son.':>7} {'mu mod.':>7} {'dG_k(0)':>8} {'+-':>6} {'dG_mu(0)':>8} {'+-':>6}"
    )
    rows = [head]
    for r in results:
        cell = lambda key, width, r=r: f"{_fmt(r[key], digits=4, with_err=False):>{width}}"  # noqa: E731
        line = f"{r['alpha']:5.2f} " + " ".join(f"{cell(c, 17)} {cell(c + '_err', 6)}" for c in cols)
        line += (
            f" {r['kappa_star_sonine']:7.4f} {r['kappa_star_modified_sonine']:7.4f} {r['mu_star_sonine']:7.4f}"
            f" {r['mu_star_modified_sonine']:7.4f} {cell('g_kappa_self_0_deviation', 8)}"
            f" {cell('g_kappa_self_0_deviation_err', 6)} {cell('g_mu_self_0_deviation', 8)}"
            f" {cell('g_mu_self_0_deviation_err', 6)}"
        )
        rows.append(line)
    return "\n".join(rows)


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

CSV_KEYS = (
    "alpha",
    "omega0",
    "v0",
    "v0_err",
    "zeta0",
    "zeta0_err",
    "a2",
    "a2_err",
    "j_prime_0",
    "j_prime_0_err",
    "j1_0",
    "j1_0_err",
    "j2_0",
    "j2_0_err",
    "lambda_eta",
    "lambda_eta_err",
    "eta_star",
    "eta_star_err",
    "eta_star_direct",
    "eta_star_direct_err",
    "eta_star_sonine",
    "eta_star_modified_sonine",
)


HEAT_CSV_KEYS = tuple(
    f"{k}{e}"
    for k in ("kappa_star", "kappa_star_direct", "mu_star", "mu_star_direct", "lambda_kappa")
    + ("kappa_star_fit_minus_direct", "mu_star_fit_minus_direct")
    + ("g_kappa_self_0", "g_kappa_self_0_deviation", "g_mu_self_0", "g_mu_self_0_deviation")
    for e in ("", "_err")
) + ("kappa_star_sonine", "kappa_star_modified_sonine", "mu_star_sonine", "mu_star_modified_sonine")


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


def _strict(result: dict):
    """``result`` as strict JSON data; values that are not finite become null, and say so in "warnings"."""
    nulled: list[str] = []
    data = _io.to_strict(result, nulled=nulled)
    if nulled:
        shown = ", ".join(nulled[:5]) + (f" and {len(nulled) - 5} more" if len(nulled) > 5 else "")
        note = f"{len(nulled)} values that could not be measured are null: {shown}"
        data["warnings"] = [*data.get("warnings", []), note]
        result["warnings"] = data["warnings"]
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
        cells = [_fmt(r[k], r[k + "_err"], 4) for k in keys]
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
    keys = CSV_KEYS
    if args.heat:
        figures.fig4_kappa(results, os.path.join(out, "fig4_kappa.png"))
        figures.fig5_mu(results, os.path.join(out, "fig5_mu.png"))
        keys = CSV_KEYS + HEAT_CSV_KEYS
    _io.write_json(os.path.join(out, "results.json"), data)
    csv = [",".join(keys)]
    for r in data:
        csv.append(",".join("" if r[k] is None else f"{r[k]:.6g}" for k in keys))
    _io.write_atomic(os.path.join(out, "results.csv"), "\n".join(csv) + "\n")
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
        size = {k: getattr(args, k) for k in ("particles", "replicas", "iterations", "data_correlation")}
        result = cal.calibrate(data, law=law, dim=dim, seed=seed, **size)  # validates the size
    except BadInput as exc:  # not any ValueError: a failed fit (LinAlgError) is no fault of the input
        print(f"jaxdsmc: error: {exc}", file=sys.stderr)
        return BAD_INPUT
    if args.json:  # the files first: what the report says is on disk when it is printed
        _io.write_json(args.json, result)
    if args.plot:
        cal.plot(data, result, args.plot)
    if not args.quiet:
        s = result["settings"]
        print(f"jaxdsmc calibrate: {args.data}  law={law}  d={dim}  N={s['particles']}  replicas={s['replicas']}")
        for name, p in result["parameters"].items():
            print(f"  {name:<10s} {_fmt(p['value'], p['err'])}")
        note = " (data errors estimated from the residuals)" if result["errors_estimated"] else ""
        print(f"  chi2 / dof = {result['chi2']:.2f} / {result['dof']}{note}")
        step = ", ".join(f"{k} {v:.2g}" for k, v in result["last_step"].items())
        print(f"  last descent step: {step} ({s['iterations']} iterations)")
        print(f"wall time {result['wall_time_s']:.1f} s")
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
    if args.command == "steady" and args.sensitivity:
        _check_steady_sensitivity(args, settings)
    if run is None:
        run, report = COMMANDS[args.command]
    else:
        report = report_shear
    result = run(scene, progress=not args.quiet, **settings)
    if getattr(args, "sensitivity", False):
        result["sensitivity"] = _sensitivity(args.command, scene, result, settings, not args.quiet)
    if not distributed.is_main():
        return 0
    data = _strict(result)
    if args.json:  # first: what the report says is on disk when it is printed
        _io.write_json(args.json, data)
    print(report(result))
    if result.get("sensitivity") is not None:
        print(report_sensitivity(result["sensitivity"]))
    _warn([result])
    return 0


def main(argv: list[str] | None = None) -> int:
    """The command line; every failure is one line on stderr (``EXIT_CODES``): exit 2 for bad input
    (``BadInput``, an unusable output path), 3 for a numerical or internal failure (``_failure``), 130 for
    an interrupt outside the run loop. In a multi-process run the process ends at once (``distributed.fail``),
    and a failure that is neither bad input nor numerical is most likely a lost peer: exit 1."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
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


#: Failures of the arithmetic rather than of the code (NumPy's LinAlgError is a ValueError, not one of these).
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


if __name__ == "__main__":
    sys.exit(main())

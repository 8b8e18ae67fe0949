"""The ``jaxdsmc`` command line: its flags and ``main``; the commands run in ``jaxdsmc.commands``, their
reports are formatted in ``jaxdsmc.reports``.

Every failure is one line on stderr; the exit code tells whose it is (``EXIT_CODES``, also in ``--help``):
bad input (``BadInput``: a flag out of its range, an unusable file or checkpoint) ends the program with
exit code 2 before anything is run or written, and the line names the flag and what it allows; a
numerical or internal failure (anything else, NumPy's ``LinAlgError`` included although it is a
ValueError) with exit code 3 and a line that says what failed and what to try; a checkpoint stays where
it is, so that the same command resumes from it. Output files are strict JSON,
CSV and PNG written atomically (``jaxdsmc._io``); a quantity that cannot be measured is null in the JSON,
with the reason in its "warnings" and on stderr.
"""

import argparse
import sys

from jaxdsmc import _interrupt, _supervisor, defaults, geometry
from jaxdsmc._exit import BAD_INPUT, EXIT_CODES, INTERNAL, INTERRUPTED, LOST  # noqa: F401 (re-exported)
from jaxdsmc._validate import BadInput
from jaxdsmc.defaults import BOX, BOX_SCAN, DEFAULT, HEAT, MAX_BATCHES, QUICK, SHEAR_RESPONSE, SHEAR_STEADY, VISCOSITY

#: --json: where the result goes, with the conventions of ``jaxdsmc._io.target``.
JSON_HELP = (
    "write the results as JSON to PATH (- : standard output, the report then on stderr; a link is followed, "
    "a device or pipe written directly)"
)


#: The defaults of ``shear``, which depend on --navier-stokes (``jaxdsmc.defaults``).
_SHEAR_DEFAULTS = {
    "particles": f"{SHEAR_STEADY['particles']} (the steady flow), {SHEAR_RESPONSE['particles']} (--navier-stokes)",
    "replicas": f"{SHEAR_STEADY['replicas']} (the steady flow), {SHEAR_RESPONSE['replicas']} a batch (--navier-stokes)",
    "time": f"{SHEAR_STEADY['time']} (the steady flow; --navier-stokes sets its own window)",
}


def _target_help(what: str, batches: str | None = None) -> str:
    """The help of --target-error: the relative error of ``what`` a run aims at. A Green-Kubo run's first error
    check sets its length (--time the cap); a command that adds batches (of ``batches``) sets their number from the
    first one's error (experiments.pilot_length, docs/reliability.md)."""
    if batches is None:
        how = "its first error check sets the run's length for it (--time is the cap)"
    else:
        how = (
            f"the first batch's error sets the number of batches of {batches} (each with its own seed) for it, "
            f"at most {MAX_BATCHES}"
        )
    return (
        f"the relative error of {what} to aim at, in (0, 1]: {how}; the final error, the whole run's own estimate, "
        "lies on either side of it, and the JSON and the report say whether it is within"
    )


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        self.exit(2, f"jaxdsmc: error: {message}\n")


#: --omega0 of the commands of the steady representation (``experiments._check_steady``)
OMEGA0_HELP = (
    "streaming rate: > 0 at alpha < 1 (without it the gas cools freely and has no steady state: use cool), 0 at "
    "alpha = 1; default zeta0_Sonine / 2 (0 at alpha = 1)"
)


def _common(
    p: argparse.ArgumentParser,
    *,
    time: str | None,
    particles: str | None = "10000",
    replicas="16",
    own: dict[str, str] | None = None,
):
    """The flags of every run; a default of None is the command's own, which ``own`` says by flag."""
    say = lambda d, key: (own or {})[key] if d is None else d  # noqa: E731
    p.add_argument("--alpha", required=True, help="coefficient of normal restitution, in [0, 1]")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument(
        "--particles", default=particles, help=f"particles per replica, >= 2; default {say(particles, 'particles')}"
    )
    p.add_argument(
        "--replicas", default=replicas, help=f"independent replicas, >= 1; default {say(replicas, 'replicas')}"
    )
    p.add_argument("--time", default=time, help=f"simulated time (units l/v0(T(0))), > 0; default {say(time, 'time')}")
    p.add_argument("--seed", default="0", help="random seed, >= 0; default 0")
    p.add_argument("--dtype", default="float32", help=f"velocity precision, one of {', '.join(defaults.DTYPES)}")
    p.add_argument("--pairs", default=None, help="candidate pairs per step, in [1, particles // 2]")
    p.add_argument(
        "--steps-per-fold",
        default=None,
        help="collision steps between two folds (the streaming scale applied, the majorant recomputed, the "
        "correlations' time origins taken), in [1, 16 particles / pairs]; default particles / pairs",
    )
    p.add_argument("--transient", default=None, help="time discarded before averaging (default: automatic)")
    p.add_argument("--json", default=None, metavar="PATH", help=JSON_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    checkpoint_flags(p)
    p.add_argument("--law", default="constant", help="restitution law: constant (default) or exponential")
    p.add_argument("--g-c", default=None, help="speed scale g_c > 0 of the exponential law (--alpha is alpha_inf)")
    add_distributed(p)


def checkpoint_flags(p: argparse.ArgumentParser) -> None:
    """--checkpoint and --checkpoint-every; ``_settings`` hands them to the experiment, which hands them to
    ``jaxdsmc.simulate``."""
    p.add_argument(
        "--checkpoint",
        default=None,
        metavar="PATH",
        help="save the run to PATH (a file; a link is followed); resume from it if present",
    )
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


def _box_parser(sub) -> None:
    """``jaxdsmc box``: the gas in a periodic box (``jaxdsmc.commands.box``)."""
    p = sub.add_parser("box", help="the gas in a periodic box with cells and a time step: modes, cells, fields")
    p.add_argument("--alpha", required=True, help="coefficient of normal restitution, in [0, 1]")
    p.add_argument(
        "--size",
        default=None,
        metavar="L",
        help="side of the box along every axis (units l), > 0 (required unless --scan-sizes)",
    )
    p.add_argument(
        "--size-y",
        default=None,
        metavar="LY",
        help="side along y, > 0; default --size (--scan-sizes: the slab's "
        "other sides, default 1 in d = 2, 0.4 in d = 3)",
    )
    p.add_argument("--size-z", default=None, metavar="LZ", help="side along z (--dim 3 only), > 0; default --size")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument(
        "--cells",
        default=None,
        metavar="NX[,NY[,NZ]]",
        help="cells per axis, each in [1, 2**20]; an axis left out gets the fewest cells no longer than those of "
        f"the last axis given; default: cells of at most {geometry.DEFAULT_CELL:g} mean free paths",
    )
    p.add_argument(
        "--dt",
        default=None,
        help=f"time step (units l/v0(T(0))), > 0; default {geometry.DEFAULT_STEP:g} mean free times at the expected T",
    )
    p.add_argument("--particles", default=None, help=f"particles per replica, >= 2; default {BOX['particles']}")
    p.add_argument(
        "--replicas",
        default=None,
        help=f"independent replicas, >= 1; default {BOX['replicas']} (--scan-sizes: walkers per size and batch, "
        f">= 2, default {BOX_SCAN['replicas']})",
    )
    p.add_argument(
        "--time",
        default=None,
        help=f"simulated time (units l/v0(T(0))), > 0; default {BOX['time']} (--scan-sizes: the longest run of a "
        "size, > 1 (the fits start at t = 1), default 4 / omega0)",
    )
    p.add_argument("--transient", default=None, help="time discarded before averaging; default max(10, 5/omega0)")
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--omega0",
        default=None,
        help="streaming rate of the steady representation, >= 0; default zeta0_Sonine / 2 (0 at alpha = 1)",
    )
    g.add_argument("--free-cooling", action="store_true", help="free cooling (no streaming) instead")
    p.add_argument(
        "--lags", default=None, help=f"lags of the modes' correlations, in [1, 100000]; default {BOX['lags']}"
    )
    p.add_argument(
        "--fields-every",
        default=None,
        metavar="T",
        help="save the fields on the cell grid (density, flow, temperature, vorticity) at t = T, 2T, ... and at "
        "the end, to PATH.fields.npz beside --json PATH",
    )
    p.add_argument("--seed", default="0", help="random seed, >= 0; default 0")
    p.add_argument("--dtype", default="float32", help=f"precision, one of {', '.join(defaults.DTYPES)}")
    p.add_argument("--json", default=None, metavar="PATH", help=JSON_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    checkpoint_flags(p)
    add_distributed(p)
    g = p.add_argument_group(
        "the critical size of the shearing instability (docs/box_cooling.md)",
        "--scan-sizes runs slabs L x LY (x LY in d = 3) with a transverse wave at k = 2 pi / L in the steady "
        "representation and fits where lambda_perp(k) crosses zero; it takes --alpha, --dim, --size-y, --replicas, "
        "--time, --omega0, --seed, --dtype, --json, --quiet and the flags below, no others",
    )
    g.add_argument(
        "--scan-sizes",
        default=None,
        metavar="L1,L2,...",
        help="scan these slab lengths (at least 3, each in (0, 10000]) for L_perp, instead of one box",
    )
    g.add_argument(
        "--density",
        default=None,
        help=f"particles per l^d, in (0, 1e7]; default {BOX_SCAN['density'][2]:g} (d = 2), "
        f"{BOX_SCAN['density'][3]:g} (d = 3)",
    )
    g.add_argument(
        "--amplitude",
        default=None,
        help=f"the wave's amplitude in sqrt(T_st), in (0, 10]; default {BOX_SCAN['amplitude']}",
    )
    g.add_argument(
        "--eta-star",
        default=None,
        metavar="E[,ERR]",
        help="eta* of the prediction (e.g. from shear --navier-stokes), in (0, 100], with its error; default the "
        "shear-response value of the routes table (docs/shear.md)",
    )
    g.add_argument(
        "--target-error",
        default=None,
        help=_target_help("L_perp", "--replicas walkers per size") + "; default: one batch",
    )


def _version() -> str:
    from jaxdsmc import __version__  # (the package's __init__ imports no JAX)

    return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="jaxdsmc", description="DSMC of granular gases (inelastic hard disks and spheres).", epilog=EXIT_CODES
    )
    parser.add_argument("--version", action="version", version=f"jaxdsmc {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("cool", help="free cooling from a Maxwellian at T(0) = 1/2 (Haff's law)")
    _common(p, time="50")
    _sensitivity_flag(p)
    p = sub.add_parser("steady", help="steady state of the accelerating-streaming representation (Eq. 14)")
    _common(p, time="200")
    _sensitivity_flag(p)
    p.add_argument(
        "--sensitivity-method",
        default=None,
        help="differences (default: fourth-order finite differences of plain runs on common random numbers) or "
        "score (pathwise tangent + score of the decisions, forward mode); docs/differentiability.md",
    )
    p.add_argument("--omega0", default=None, help=OMEGA0_HELP)
    p = sub.add_parser("viscosity", help="Green-Kubo shear viscosity eta* (Eqs. 24-29)")
    _common(p, **VISCOSITY)
    p.add_argument("--omega0", default=None, help=OMEGA0_HELP)
    p.add_argument("--target-error", default=None, help=_target_help("eta*"))
    _origins_flag(p)
    p = sub.add_parser("calibrate", help="fit the restitution law to a measured free-cooling curve T(t)")
    p.add_argument("--data", required=True, metavar="CSV", help="header t,T or t,T,T_err; t from 0, T(0) initial")
    p.add_argument("--law", default="constant", help="restitution law: constant (default) or exponential")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument("--seed", default="0", help="seed of the descent, >= 0 (the error runs derive theirs from it)")
    p.add_argument("--particles", default="2000", help="N of the model, >= 2; default 2000 (finite-N cooling)")
    p.add_argument("--replicas", default="16", help="replicas of the model, >= 2; default 16")
    p.add_argument(
        "--iterations", default="60", help="most model runs of the descent, >= 1; default 60 (it stops on convergence)"
    )
    p.add_argument("--error-runs", default="4", help="independent model runs for the errors, >= 1; default 4")
    p.add_argument(
        "--data-correlation",
        default="simulated",
        help="the data's errors across times: simulated (correlated as the model's fluctuations; default) or none",
    )
    p.add_argument("--json", default=None, metavar="PATH", help=JSON_HELP)
    p.add_argument("--plot", default=None, metavar="PNG", help="plot data, fit and residuals to PNG (- : stdout)")
    p.add_argument("--quiet", action="store_true", help="no report, only errors")
    p = sub.add_parser("transport", help="Green-Kubo eta*, kappa* and mu* from one run (docs/physics.md)")
    _common(p, **VISCOSITY)
    p.add_argument("--omega0", default=None, help=OMEGA0_HELP)
    p.add_argument(
        "--target-error",
        default=None,
        help=_target_help("eta*, kappa* and mu* (the largest)"),
    )
    _origins_flag(p)
    p = sub.add_parser("shear", help="uniform shear flow: the steady flow, or (--navier-stokes) eta* by response")
    _common(p, time=None, particles=None, replicas=None, own=_SHEAR_DEFAULTS)
    p.add_argument("--rate", default=None, help="shear rate a > 0 of the steady flow; default a*_Grad nu0")
    g = p.add_argument_group(
        "Navier-Stokes viscosity by response (docs/shear.md)",
        "--checkpoint PATH saves each batch of replicas to its own file: PATH.0, PATH.1, ...",
    )
    g.add_argument("--navier-stokes", action="store_true", help="eta* of the cooling gas from its response to shear")
    g.add_argument(
        "--amplitudes",
        default=None,
        help=f"comma-separated nominal a* at the window's end, each in (0, {defaults.MAX_AMPLITUDE}]; default "
        + ",".join(f"{a:g}" for a in defaults.AMPLITUDES),
    )
    g.add_argument("--thermostat", action="store_true", help="constant a_st: the thermostatted gas")
    g.add_argument("--estimator", default=None, help="subtraction or plain; default " + defaults.ESTIMATOR)
    g.add_argument(
        "--target-error",
        default=None,
        help=_target_help("eta*", "--replicas replicas"),
    )
    p = sub.add_parser("heat", help="kappa* - mu*/2 by the response to the heat-flux force (docs/heat_response.md)")
    _common(
        p,
        time=None,
        particles=None,
        replicas=None,
        own={
            "particles": HEAT["particles"],
            "replicas": f"{HEAT['replicas']} a batch",
            "time": "none: heat sets its window",
        },
    )
    p.add_argument("--omega0", default=None, help=OMEGA0_HELP)
    p.add_argument(
        "--amplitudes",
        default=None,
        help=f"comma-separated force amplitudes epsilon (units 1/l), each in (0, {defaults.MAX_HEAT_AMPLITUDE}]; "
        "default " + ",".join(f"{a:g}" for a in defaults.HEAT_AMPLITUDES),
    )
    p.add_argument(
        "--target-error",
        default=None,
        help=_target_help("kappa'*", "--replicas replicas"),
    )
    _box_parser(sub)
    p = sub.add_parser(
        "reproduce", help="Figs. 1-3 of the seed paper: eta*, J'(0), J1(0) for alpha = 1 ... 0.2 (--heat: kappa*, mu*)"
    )
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"a smaller run: N = {QUICK['particles']}, {QUICK['replicas']} replicas per alpha, t = {QUICK['time']}",
    )
    for flag, help_ in (
        ("--dim", "2 or 3"),
        ("--particles", "particles per replica"),
        ("--replicas", "replicas per alpha"),
        ("--time", "simulated time"),
        ("--seed", "random seed"),
        ("--dtype", "float32 or float64"),
        ("--pairs", "candidate pairs per step"),
    ):
        key = flag.removeprefix("--")
        paper = f"{DEFAULT[key]}, the paper's run; --quick: {QUICK[key]}" if key in DEFAULT else "round(particles / 20)"
        p.add_argument(flag, default=None, help=f"{help_} (default: {paper})")
    p.add_argument("--heat", action="store_true", help="also kappa* and mu* (Figs. 4, 5; the transport scene)")
    p.add_argument(
        "--routes",
        action="store_true",
        help="instead: eta* by Green-Kubo (J' and J) and by shear response, d = 2 and 3, to 1%% (J: 2%%; --quick: "
        "5%%, 10%%); routes.csv, routes.json, eta_routes.png, points/ (docs/shear.md); with --heat kappa* - mu*/2 by "
        "the heat-flux force and kappa*, mu* by Green-Kubo (natural and decorrelated origins), to 3%% (6%%; --quick: "
        "alpha 0.6 to 10%%): heat_routes.csv, heat_routes.json, kappa_routes.png (docs/heat_response.md)",
    )
    p.add_argument(
        "--box",
        action="store_true",
        help="instead: every figure and table of the cooling gas in the box (docs/box_cooling.md): box_modes.png, "
        "box_clusters.png/.gif, box_haff.png, the mode and L_perp tables (.md, .csv, .json); --quick: a reduced run",
    )
    p.add_argument("--alphas", default=None, help="comma-separated alphas in [0, 1]; default 1.0,0.9,...,0.2")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    checkpoint_flags(p)
    add_distributed(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The command line; every failure is one line on stderr (``EXIT_CODES``): exit 2 for bad input
    (``BadInput``, an unusable output path), 3 for a numerical or internal failure, 130 for an interrupt
    (after the partial result of a run stopped in its loop); in a multi-process run, 1 for a lost peer
    (``jaxdsmc.commands.run``). The flags are parsed (and ``--help`` answered) before JAX is imported; then
    ``jaxdsmc.configure`` sets up JAX.

    Called as the program (``argv`` None: the ``jaxdsmc`` script, ``python -m jaxdsmc.cli``), Ctrl-C at any
    moment ends it with one line and exit code 130, a run stopped in its loop after writing its partial
    result (``jaxdsmc._interrupt``)."""
    if argv is None:
        _interrupt.guard()
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        return _main(argv)
    except KeyboardInterrupt:  # called from Python, without the guard: while JAX is imported or configured
        print(_interrupt.LINE, file=sys.stderr)
        return INTERRUPTED


def _main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    # a multi-process run: this process supervises a child that runs the command, started before JAX is
    # imported here (in that child, ``as_worker`` sends its output to the supervisor's)
    if not _supervisor.as_worker():
        try:
            where = _supervisor.cluster(args)
        except BadInput as exc:
            print(f"jaxdsmc: error: {exc}", file=sys.stderr)
            return BAD_INPUT
        if where is not None:
            return _supervisor.supervise(argv, _supervisor.label(args))
    import jaxdsmc

    jaxdsmc.configure()
    from jaxdsmc import commands

    return commands.run(args)


if __name__ == "__main__":
    sys.exit(main())

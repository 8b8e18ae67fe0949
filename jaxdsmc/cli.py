"""The ``jaxdsmc`` command line.

Bad input ends the program with one line on stderr and exit code 2, before anything is run or written.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

from jaxdsmc import _validate, experiments, restitution
from jaxdsmc.scene import DTYPES, Scene


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        self.exit(2, f"jaxdsmc: error: {message}\n")


#: viscosity defaults: N = 2000 resolves no finite-N change of eta* at 1% (benchmarks/accuracy_cost.py)
VISCOSITY = {"time": "3000", "particles": "2000", "replicas": "16"}
#: The paper's run (N = 10^4) and the quick one, for ``reproduce``.
DEFAULT = {"dim": "2", "particles": "10000", "replicas": "16", "time": "1000", "seed": "0", "dtype": "float32"}
QUICK = {"dim": "2", "particles": "2000", "replicas": "8", "time": "800", "seed": "0", "dtype": "float32"}
ALPHAS = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2)


def _common(p: argparse.ArgumentParser, *, time: str, particles: str = "10000", replicas: str = "16"):
    p.add_argument("--alpha", required=True, help="coefficient of normal restitution, in [0, 1]")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument("--particles", default=particles, help=f"particles per replica, >= 2; default {particles}")
    p.add_argument("--replicas", default=replicas, help=f"independent replicas, >= 1; default {replicas}")
    p.add_argument("--time", default=time, help=f"simulated time (units l/v0(T(0))), > 0; default {time}")
    p.add_argument("--seed", default="0", help="random seed, >= 0; default 0")
    p.add_argument("--dtype", default="float32", help=f"velocity precision, one of {', '.join(DTYPES)}")
    p.add_argument("--pairs", default=None, help="candidate pairs per step, in [1, particles // 2]")
    p.add_argument("--transient", default=None, help="time discarded before averaging (default: automatic)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the results as JSON to PATH")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--law", default="constant", help="restitution law: constant (default) or exponential")
    p.add_argument("--g-c", default=None, help="speed scale g_c > 0 of the exponential law (--alpha is alpha_inf)")


def _sensitivity_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--sensitivity",
        action="store_true",
        help="also measure the derivatives with respect to the parameters (a second, forward-mode run)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="jaxdsmc", description="DSMC of granular gases (inelastic hard disks and spheres).")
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
    p = sub.add_parser("calibrate", help="fit the restitution law to a measured free-cooling curve T(t)")
    p.add_argument("--data", required=True, metavar="CSV", help="header t,T or t,T,T_err; t from 0, T(0) initial")
    p.add_argument("--law", default="constant", help="restitution law: constant (default) or exponential")
    p.add_argument("--dim", default="2", help="2 (disks) or 3 (spheres); default 2")
    p.add_argument("--seed", default="0", help="random seed of the descent (the error run uses seed + 1)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the results as JSON to PATH")
    p.add_argument("--plot", default=None, metavar="PNG", help="plot data, fit and residuals to PNG")
    p.add_argument("--quiet", action="store_true", help="no report, only errors")
    p = sub.add_parser("reproduce", help="Figs. 1-3 of the seed paper: eta*, J'(0), J1(0) for alpha = 1 ... 0.2")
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
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _scene(args) -> Scene:
    dim = _validate.integer("dim", args.dim, 2, 3)
    n = _validate.integer("particles", args.particles, 2)
    pairs = None if args.pairs is None else _validate.integer("pairs", args.pairs, 1, n // 2)
    law = restitution.law(getattr(args, "law", "constant"))
    if args.command != "cool" and not law.steady:
        raise ValueError(
            f"law: {args.law!r} has no steady representation (alpha depends on the impact speed); use cool"
        )
    return Scene(
        restitution=law,
        dim=dim,
        particles=n,
        replicas=_validate.integer("replicas", args.replicas, 1),
        dtype=_validate.choice("dtype", args.dtype, DTYPES),
        pairs=pairs,
    )


def _settings(args) -> dict:
    out = {
        "time": _validate.real("time", args.time, 0.0, lo_open=True),
        "seed": _validate.integer("seed", args.seed, 0, 2**63 - 1),
    }
    if hasattr(args, "alpha"):
        out["alpha"] = _validate.real("alpha", args.alpha, 0.0, 1.0)
    if getattr(args, "target_error", None) is not None:
        out["target_error"] = _validate.real("target_error", args.target_error, 0.0, 1.0, lo_open=True)
    if getattr(args, "transient", None) is not None:
        out["transient"] = _validate.real("transient", args.transient, 0.0, out["time"], hi_open=True)
    if getattr(args, "omega0", None) is not None:
        out["omega0"] = _validate.real("omega0", args.omega0, 0.0)
    if getattr(args, "law", "constant") == "exponential":
        if args.g_c is None:
            raise ValueError("g_c: the exponential law needs --g-c, a number in (0, inf)")
        out["g_c"] = _validate.real("g_c", args.g_c, 0.0, lo_open=True)
    elif getattr(args, "g_c", None) is not None:
        raise ValueError("g_c: only the exponential law (--law exponential) has a speed scale")
    if getattr(args, "sensitivity", False):
        _check_sensitivity(args, out)
    return out


def _check_sensitivity(args, settings: dict) -> None:
    """--sensitivity needs two replicas (the baseline and the error bars) and, for steady, omega0 > 0 and
    room for one window of ``Windows.window`` / omega0 after the transient."""
    from jaxdsmc.sensitivity import Windows

    if _validate.integer("replicas", args.replicas, 1) < 2:
        raise ValueError("replicas: --sensitivity needs at least 2 replicas (baseline and error bars)")
    if args.command != "steady":
        return
    omega0 = settings.get("omega0", experiments.default_omega0(settings["alpha"], int(args.dim)))
    if omega0 <= 0:
        raise ValueError("omega0: --sensitivity needs omega0 > 0 (its windows last a multiple of 1/omega0)")
    time = settings["time"]
    transient = settings.get("transient", min(max(10.0, 5.0 / omega0), time / 2))
    need = transient + Windows.window / omega0
    if time < need:
        raise ValueError(f"time: --sensitivity needs time >= transient + {Windows.window:g}/omega0 = {need:.4g}")


def _fmt(value, err=None, digits=5) -> str:
    if value is None:
        return "nan"
    if err is None or (isinstance(err, float) and math.isnan(err)):
        return f"{value:.{digits}f}"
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
        f"{r['collisions_per_s'] / 1e6:.2f} M collisions/s" + ("   INTERRUPTED" if r["interrupted"] else ""),
    ]


def report_cool(r: dict) -> str:
    haff = r["haff_temperature"]
    law = "" if haff is not None else f"  law=exponential (alpha_inf={r['alpha']:g}, g_c={r['g_c']:g})"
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


def _sensitivity(command: str, scene, result: dict, settings: dict, progress: bool) -> dict:
    """The "sensitivity" entry of ``cool``/``steady`` (``jaxdsmc.sensitivity``), same scene, time and seed."""
    from jaxdsmc import sensitivity

    common = {
        "time": settings["time"],
        "seed": settings["seed"],
        "transient": result["transient"],
        "progress": progress,
    }
    if command == "steady":
        return sensitivity.steady(scene, settings["alpha"], result["omega0"], **common)
    return sensitivity.cool(scene, settings["alpha"], g_c=settings.get("g_c", 1.0), **common)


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
    return [
        f"T_st {_fmt(r['temperature'], r['temperature_err'])}   v0_st {_fmt(r['v0'], r['v0_err'])}   "
        f"zeta0 {_fmt(r['zeta0'], r['zeta0_err'])}   a2 {_fmt(r['a2'], r['a2_err'])}",
        f"J'(0)  = {_fmt(r['j_prime_0'], r['j_prime_0_err'])}    J1(0) = {_fmt(r['j1_0'], r['j1_0_err'])} "
        f"(exact v0_st^2/2 = {r['v0'] ** 2 / 2:.5f})    J2(0) = {_fmt(r['j2_0'], r['j2_0_err'])}",
        f"lambda = {_fmt(r['lambda_eta'], r['lambda_eta_err'], 4)}  (first Sonine {r['lambda_eta_sonine']:.4f}; "
        f"fit 0 <= t <= {r['fit_window']:.3f})",
        f"eta* (Eq. 27, exponential fit) = {_fmt(r['eta_star'], r['eta_star_err'], 4)}",
        f"eta* (Eq. 24, direct integral) = {_fmt(r['eta_star_direct'], r['eta_star_direct_err'], 4)}",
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


def table(results: list[dict]) -> str:
    """One line per alpha: the reproduction table."""
    head = (
        f"{'alpha':>5} {'eta*':>8} {'+-':>6} {'direct':>8} {'+-':>6} {'Sonine':>7} {'modif.':>7} "
        f"{'lambda':>7} {'+-':>6} {'J`(0)':>7} {'+-':>6} {'J1(0)':>7} {'+-':>6} {'J2(0)':>7} {'+-':>6}"
    )
    rows = [head]
    for r in results:
        rows.append(
            f"{r['alpha']:5.2f} {r['eta_star']:8.4f} {r['eta_star_err']:6.4f} {r['eta_star_direct']:8.4f} "
            f"{r['eta_star_direct_err']:6.4f} {r['eta_star_sonine']:7.4f} {r['eta_star_modified_sonine']:7.4f} "
            f"{r['lambda_eta']:7.4f} {r['lambda_eta_err']:6.4f} {r['j_prime_0']:7.4f} {r['j_prime_0_err']:6.4f} "
            f"{r['j1_0']:7.4f} {r['j1_0_err']:6.4f} {r['j2_0']:7.4f} {r['j2_0_err']:6.4f}"
        )
    return "\n".join(rows)


def _viscosity(scene, **settings):
    return experiments.viscosity(scene, **settings)[0]


COMMANDS = {
    "cool": (experiments.cool, report_cool),
    "steady": (experiments.steady, report_steady),
    "viscosity": (_viscosity, report_viscosity),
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


def reproduce(args) -> int:
    base = QUICK if args.quick else DEFAULT
    for key, value in base.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    try:
        scene = _scene(args)
        settings = _settings(args)
        os.makedirs(args.out, exist_ok=True)
    except (ValueError, OSError) as exc:
        print(f"jaxdsmc: error: {exc}", file=sys.stderr)
        return 2
    from jaxdsmc import figures

    results = experiments.viscosity(scene, np.array(ALPHAS), progress=not args.quiet, **settings)
    out = args.out
    figures.fig1_dlnchi(next(r for r in results if abs(r["alpha"] - 0.6) < 1e-9), os.path.join(out, "fig1_dlnchi.png"))
    figures.fig2_eta(results, os.path.join(out, "fig2_eta.png"))
    figures.fig3_j0(results, os.path.join(out, "fig3_j0.png"))
    figures.correlation(results[::2], os.path.join(out, "j_prime.png"))
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump(results, fh, indent=1)
    with open(os.path.join(out, "results.csv"), "w") as fh:
        fh.write(",".join(CSV_KEYS) + "\n")
        for r in results:
            fh.write(",".join(f"{r[k]:.6g}" if r[k] is not None else "nan" for k in CSV_KEYS) + "\n")
    r = results[0]
    print(
        f"jaxdsmc reproduce: d={r['dim']}  N={r['particles']}  replicas={r['replicas']} per alpha  "
        f"time={r['time']:g}  seed={r['seed']}  {r['dtype']}"
    )
    print(table(results))
    print(f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s); figures and tables in {out}")
    return 0


def calibrate(args) -> int:
    from jaxdsmc import _io
    from jaxdsmc import calibrate as cal

    try:
        law = restitution.law(args.law).name
        dim = _validate.integer("dim", args.dim, 2, 3)
        seed = _validate.integer("seed", args.seed, 0, 2**63 - 2)
        for name, path in (("json", args.json), ("plot", args.plot)):
            if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
                raise ValueError(f"{name}: the folder of {path!r} does not exist")
        data = cal.read_csv(args.data)
        result = cal.calibrate(data, law=law, dim=dim, seed=seed)
    except ValueError as exc:
        print(f"jaxdsmc: error: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        s = result["settings"]
        print(f"jaxdsmc calibrate: {args.data}  law={law}  d={dim}  N={s['particles']}  replicas={s['replicas']}")
        for name, p in result["parameters"].items():
            print(f"  {name:<10s} {_fmt(p['value'], p['err'])}")
        note = " (data errors estimated from the residuals)" if result["errors_estimated"] else ""
        print(f"  chi2 / dof = {result['chi2']:.2f} / {result['dof']}{note}")
        print(f"wall time {result['wall_time_s']:.1f} s")
    if args.json:
        _io.write_json(args.json, result)
    if args.plot:
        cal.plot(data, result, args.plot)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "reproduce":
        return reproduce(args)
    if args.command == "calibrate":
        return calibrate(args)
    try:
        scene = _scene(args)
        settings = _settings(args)
        if args.json and not os.path.isdir(os.path.dirname(os.path.abspath(args.json))):
            raise ValueError(f"json: the folder of {args.json!r} does not exist")
    except ValueError as exc:
        print(f"jaxdsmc: error: {exc}", file=sys.stderr)
        return 2
    run, report = COMMANDS[args.command]
    result = run(scene, progress=not args.quiet, **settings)
    if getattr(args, "sensitivity", False):
        result["sensitivity"] = _sensitivity(args.command, scene, result, settings, not args.quiet)
    print(report(result))
    if "sensitivity" in result:
        print(report_sensitivity(result["sensitivity"]))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

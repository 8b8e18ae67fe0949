"""Routes to the Navier-Stokes transport coefficients side by side. A table is a small spec (``Table``): its
routes (``Route``: a run, its result type, its seed and its target error), the row built from their results and
the figure. Two tables:

- ``ETA`` (docs/shear.md, "Routes to eta*"): the paper's Green-Kubo integral of the N-particle J'(t) (Eqs. 24 and
  27 of the seed paper, ``experiments.viscosity``), the same integral of the one-particle J(t) (Eq. 25, from
  decorrelated time origins, ``jaxdsmc.origins``) and the shear response (``response.navier_stokes``), with the
  standard and modified first Sonine values (``theory.eta_star``) and the velocity correlations J2(0) of both
  Green-Kubo runs;
- ``HEAT`` (docs/heat_response.md, "Routes to the heat-flux coefficients"): kappa'* = kappa* - mu*/2 by the
  heat-flux force (``heat.heat_response``), by the N-particle Green-Kubo integrals (``experiments.transport``,
  natural origins) and by the one-particle ones (decorrelated origins), with kappa* and mu* apart from the
  Green-Kubo runs and the heat flux's equal-time distinct parts.

Every run of a point is saved in OUT/points/ as it finishes and reused by a later call with the same settings, so
an interrupted table loses no finished run; the run that Ctrl-C stopped is not saved, and ends the table with
KeyboardInterrupt.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from jaxdsmc import _io, experiments, heat, response, theory
from jaxdsmc._schema import Result
from jaxdsmc.results import HeatResult, HeatRoutesRow, NavierStokesResult, RoutesRow, TransportResult, ViscosityResult
from jaxdsmc.rng import sub_seed
from jaxdsmc.scene import Scene

#: The alphas of the table, per dimension.
ALPHAS = {2: (1.0, 0.9, 0.8, 0.6, 0.4, 0.2), 3: (1.0, 0.8, 0.5)}
QUICK_ALPHAS = {2: (1.0, 0.6, 0.2), 3: (1.0,)}
#: The Green-Kubo runs' time caps: the viscosity command's default for J', four times that for J (the
#: one-particle route needs about six times the time of the J' route for a given error, measured at alpha = 1).
GREEN_KUBO_TIME = 3000.0
ONE_PARTICLE_TIME = 12000.0
#: The one-particle route's error relative to the others': its decorrelated origins come once per correlation
#: window and replica instead of at every fold, so a given error costs it about six times the J' route's time.
ONE_PARTICLE_ERROR = 2.0


def _difference(a, ea, b, eb):
    if None in (a, ea, b, eb):
        return None, None
    return a - b, math.sqrt(ea * ea + eb * eb)


def _cached(out: str | None, name: str, settings: dict, kind: type[Result], compute: Callable[[], Result]) -> Result:
    """``compute()``, or its saved result in OUT/points/NAME.json when that was made with ``settings`` and reads as
    a ``kind`` (``Result.read``: a value added to the results since is null; a file that differs otherwise is
    computed again)."""
    path = None if out is None else os.path.join(out, "points", f"{name}.json")
    if path is not None and os.path.exists(path):
        with open(path) as f:
            saved = json.load(f)
        if saved.get("settings") == settings:
            try:
                return kind.read(saved["result"])
            except TypeError:
                pass
    result = compute()
    if result.interrupted:  # Ctrl-C: the points finished so far are saved, the same command resumes after them
        raise KeyboardInterrupt
    if path is not None:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        _io.write_json(path, {"settings": settings, "result": result})
    return result


@dataclass(frozen=True)
class Route:
    """One run of a point of a routes table: ``name`` the prefix of its file in OUT/points/, ``seed_key`` and
    ``index`` its seed (``point_seeds``), ``kind`` its result, ``run(scene, alpha, target_error=, time=, seed=,
    progress=)`` the run (``time`` None where the run has no time cap), ``error`` its target error relative to the
    table's, ``time`` its time cap and ``quick_time`` that of ``--quick`` (None: ``time``)."""

    name: str
    seed_key: str
    index: int
    kind: type[Result]
    run: Callable[..., Result]
    error: float = 1.0
    time: float | None = None
    quick_time: float | None = None


def _green_kubo(command: str, origins: str) -> Callable[..., Result]:
    """A Green-Kubo route: ``experiments.<command>`` with ``origins``, its one point (looked up at the call)."""

    def run(scene, alpha, *, target_error, time, seed, progress):
        fn = getattr(experiments, command)
        return fn(scene, alpha, time=time, target_error=target_error, seed=seed, progress=progress, origins=origins)[0]

    return run


def _shear_response(scene, alpha, *, target_error, time, seed, progress) -> NavierStokesResult:
    return response.navier_stokes(scene, alpha, target_error=target_error, seed=seed, progress=progress)


def _force_response(scene, alpha, *, target_error, time, seed, progress) -> HeatResult:
    return heat.heat_response(scene, alpha, target_error=target_error, seed=seed, progress=progress)


@dataclass(frozen=True)
class Table:
    """A routes table: its files OUT/``stem``.json and .csv and the figure OUT/``figure_name``, its ``routes``, the
    ``row(dim, alpha, results by route name)`` of a point (a ``row_type``), the alphas per dimension (``quick_alphas``
    and ``quick_error`` for ``--quick``) and ``figure(rows, results at the strongest dissipation in d = 2, path)``."""

    stem: str
    figure_name: str
    routes: tuple[Route, ...]
    row: Callable[[int, float, dict[str, Result]], Result]
    row_type: type[Result]
    alphas: dict[int, tuple[float, ...]]
    quick_alphas: dict[int, tuple[float, ...]]
    quick_error: float
    figure: Callable[..., None]


def point_seeds(seed: int, dim: int, alpha: float, routes: tuple[Route, ...] | None = None) -> dict[str, int]:
    """The seeds of the runs at (``dim``, ``alpha``) of a table with ``seed``, by the routes' ``seed_key``: sub-runs
    of it (``rng.sub_seed(seed, dim, round(10**6 alpha), index)``; for the eta* table index 1, 2, 3 for J' (natural
    origins), J (decorrelated) and the response, for the heat table 4, 5, 6), so that neither the points nor the
    routes of one point nor the two tables share random numbers (with one seed for all, the J' and J runs of a
    point started from the same states and drew the same numbers)."""
    code = round(1e6 * float(alpha))
    return {r.seed_key: sub_seed(seed, dim, code, r.index) for r in (ETA.routes if routes is None else routes)}


def runs(
    table: Table,
    dim: int,
    alpha: float,
    *,
    target_error: float,
    particles: int,
    replicas: int,
    seed: int,
    progress: bool,
    errors: Mapping[str, float] | None = None,
    times: Mapping[str, float] | None = None,
    quick: bool = False,
    out: str | None = None,
) -> dict[str, Result]:
    """The results of the routes of ``table`` at one point, by route name, each read from OUT/points/ when it was
    run with the same settings (``_cached``). A route runs to ``errors[name]`` (default its ``error`` times
    ``target_error``) with the time cap ``times[name]`` (default its own; ``quick_time`` with ``quick``)."""
    scene = Scene(dim=dim, particles=particles, replicas=replicas)
    common = {"dim": dim, "alpha": alpha, "particles": particles, "replicas": replicas, "seed": seed}
    tag = f"d{dim}-a{alpha:g}"
    seeds = point_seeds(seed, dim, alpha, table.routes)
    done = {}
    for r in table.routes:
        error = (errors or {}).get(r.name, r.error * target_error)
        time = (times or {}).get(r.name, r.quick_time if quick and r.quick_time is not None else r.time)
        run_seed = seeds[r.seed_key]
        settings = common | {"target_error": error, "stop_rule": experiments.STOP_RULE}
        settings |= ({} if time is None else {"time": time}) | {"run_seed": run_seed}

        def compute(r=r, error=error, time=time, run_seed=run_seed):
            return r.run(scene, alpha, target_error=error, time=time, seed=run_seed, progress=progress)

        done[r.name] = _cached(out, f"{r.name}-{tag}", settings, r.kind, compute)
    return done


def point(
    dim: int,
    alpha: float,
    *,
    target_error: float,
    particles: int,
    replicas: int,
    seed: int,
    progress: bool,
    one_particle_error: float | None = None,
    one_particle_time: float = ONE_PARTICLE_TIME,
    out: str | None = None,
):
    """One row of the eta* table and the three runs' results (for the running-integral figure); the one-particle
    route runs to ``one_particle_error`` (default ``ONE_PARTICLE_ERROR`` times ``target_error``) or
    ``one_particle_time``. Each run has its own seed, ``point_seeds``: no two runs of a table share one."""
    errors = {} if one_particle_error is None else {"gk1": one_particle_error}
    got = runs(
        ETA,
        dim,
        alpha,
        target_error=target_error,
        particles=particles,
        replicas=replicas,
        seed=seed,
        progress=progress,
        errors=errors,
        times={"gk1": one_particle_time},
        out=out,
    )
    return table_row(dim, alpha, got["gk"], got["gk1"], got["response"]), (got["gk"], got["gk1"]), got["response"]


def table_row(dim: int, alpha: float, gk2: ViscosityResult, gk1: ViscosityResult, ns: NavierStokesResult) -> RoutesRow:
    """The table's row from the three runs at (``dim``, ``alpha``): the J'(t) run ``gk2``, the decorrelated one
    ``gk1`` and the response ``ns``; a value that is not finite is null, as in the runs' JSON."""
    diff = _difference(ns.eta_star, ns.eta_star_err, gk2.eta_star, gk2.eta_star_err)
    diff1 = _difference(ns.eta_star, ns.eta_star_err, gk1.eta_star, gk1.eta_star_err)
    values = dict(
        dim=dim,
        alpha=float(alpha),
        eta_star_response=ns.eta_star,
        eta_star_response_err=ns.eta_star_err,
        eta_star_gk_direct=gk2.eta_star,
        eta_star_gk_direct_err=gk2.eta_star_err,
        eta_star_gk_fit=gk2.eta_star_fit,
        eta_star_gk_fit_err=gk2.eta_star_fit_err,
        eta_star_gk1_direct=gk1.eta_star,
        eta_star_gk1_direct_err=gk1.eta_star_err,
        eta_star_gk1_fit=gk1.eta_star_fit,
        eta_star_gk1_fit_err=gk1.eta_star_fit_err,
        response_minus_gk_direct=diff[0],
        response_minus_gk_direct_err=diff[1],
        response_minus_gk1_direct=diff1[0],
        response_minus_gk1_direct_err=diff1[1],
        j2_0=gk2.j2_0,
        j2_0_err=gk2.j2_0_err,
        j2_0_decorrelated=gk1.j2_0,
        j2_0_decorrelated_err=gk1.j2_0_err,
        initial_slope=ns.initial_slope.value,
        initial_slope_err=ns.initial_slope.err,
        eta_star_sonine=float(theory.eta_star(alpha, dim)),
        eta_star_modified_sonine=float(theory.eta_star(alpha, dim, "modified")),
        wall_time_response_s=ns.wall_time_s,
        wall_time_gk_s=gk2.wall_time_s,
        wall_time_gk1_s=gk1.wall_time_s,
    )
    return RoutesRow.build(_io.to_strict(values))


def _floats(values) -> np.ndarray:
    """A list of numbers and nulls as floats, NaN for null (matplotlib leaves those points out)."""
    return np.array([np.nan if x is None else x for x in values], float)


def running_gk(gk: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """The running Green-Kubo integral (2 nu0 / v0_st) Integral_0^t J'(u) exp(-omega0 u) du (Eq. 24) on the
    lag grid of a viscosity result."""
    t, j = np.asarray(gk["times"], float), np.asarray(gk["j_prime"], float)
    f = j * np.exp(-gk["omega0"] * t)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(t))])
    return t, 2 * theory.nu0(gk["dim"]) * cum / gk["v0"]


def write(rows: list[Result], out: str, stem: str = "routes") -> None:
    """OUT/``stem``.json and .csv (atomically)."""
    _io.write_json(os.path.join(out, f"{stem}.json"), [_io.stamped(r) for r in rows])
    _io.write_atomic(os.path.join(out, f"{stem}.csv"), type(rows[0]).csv_text(rows))


def figure(
    rows: list[RoutesRow], running: tuple[tuple[ViscosityResult, ViscosityResult], NavierStokesResult] | None, path: str
) -> None:
    """eta* against alpha by the three routes with the Sonine curves (one panel per dimension), and, at the
    strongest dissipation measured, the running response against the running Green-Kubo integrals of J' and J."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dims = sorted({r["dim"] for r in rows})
    fig, axes = plt.subplots(1, len(dims) + (running is not None), figsize=(5 * (len(dims) + 1), 4), squeeze=False)
    curve = np.linspace(0.15, 1.0, 86)
    for ax, dim in zip(axes[0], dims, strict=False):
        pts = [r for r in rows if r["dim"] == dim]
        al = np.array([r["alpha"] for r in pts])
        for key, label, fmt, shift in (
            ("eta_star_response", "shear response", "o", -0.009),
            ("eta_star_gk_direct", "Green-Kubo J', direct (Eq. 24)", "s", -0.003),
            ("eta_star_gk_fit", "Green-Kubo J', fit (Eq. 27)", "^", 0.003),
            ("eta_star_gk1_direct", "Green-Kubo J (Eq. 25), direct", "D", 0.009),
        ):
            y = np.array([np.nan if r[key] is None else r[key] for r in pts])
            e = np.array([np.nan if r[key + "_err"] is None else r[key + "_err"] for r in pts])
            ax.errorbar(al + shift, y, e, fmt=fmt, ms=4, capsize=2, label=label)
        ax.plot(curve, np.asarray(theory.eta_star(curve, dim)), "k-", lw=0.8, label="first Sonine")
        ax.plot(curve, np.asarray(theory.eta_star(curve, dim, "modified")), "k--", lw=0.8, label="modified Sonine")
        ax.set_xlabel("alpha")
        ax.set_ylabel("eta*")
        ax.set_title(f"d = {dim}")
        ax.legend(fontsize=7)
    if running is not None:
        (gk, gk1), ns = running
        ax = axes[0][-1]
        ends = []  # the curves' last times and values, for the axes' limits
        tops = [] if ns.eta_star is None else [ns.eta_star]
        for run, style, label in (
            (gk, "C1-", "running Green-Kubo integral of J'"),
            (gk1, "C3-", "running Green-Kubo integral of J (decorrelated origins)"),
        ):
            if run.times is None or run.j_prime is None or run.v0 is None:  # not measured (the run says why)
                continue
            t, y = running_gk(run)
            ax.plot(t, y, style, label=label)
            ends.append(t[-1])
            tops.append(y[-1])
        rt = np.asarray(ns.running.t, float)
        j = len(ns.points) - 1  # the largest amplitude: the smallest noise
        ax.errorbar(
            rt,
            _floats(ns.running.eta_star[j]),
            _floats(ns.running.eta_star_err[j]),
            fmt=".",
            ms=3,
            label=f"running response, a* = {ns.points[j].a_star_nominal:g} (nominal)",
        )
        if ns.eta_star is not None:
            ax.axhline(ns.eta_star, color="C0", lw=0.8, label="eta* by response (a* -> 0)")
        ax.axvline(ns.window.start - ns.window.switch_on, color="grey", lw=0.5, ls=":")
        ends += [rt[-1]] if rt.size else []
        if ends:
            ax.set_xlim(0, max(ends))
        if tops and np.isfinite(max(tops)) and max(tops) > 0:
            ax.set_ylim(0, 1.6 * max(tops))
        ax.set_xlabel("t (since the switch-on; lag of J')")
        ax.set_ylabel("running eta*")
        ax.set_title(f"d = {gk.dim}, alpha = {gk.alpha:g}")
        ax.legend(fontsize=6)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def heat_row(dim: int, alpha: float, got: Mapping[str, Result]) -> HeatRoutesRow:
    """The heat table's row from its runs (``HEAT``): the force response ``got["force"]`` and the Green-Kubo runs
    of natural (``"heat-gk"``) and decorrelated (``"heat-gk1"``) origins; a value that is not finite is null."""
    force, gk, gk1 = got["force"], got["heat-gk"], got["heat-gk1"]
    values = dict(
        dim=dim,
        alpha=float(alpha),
        kappa_prime_star_force=force.kappa_prime_star,
        kappa_prime_star_force_err=force.kappa_prime_star_err,
        kappa_star_force=force.kappa_star,
        kappa_star_force_err=force.kappa_star_err,
        force_fit_chi2=force.fit.chi2,
    )
    for tag, run in (("gk", gk), ("gk1", gk1)):
        for key in (
            "kappa_prime_star",
            "kappa_prime_star_fit",
            "kappa_star",
            "kappa_star_fit",
            "mu_star",
            "mu_star_fit",
        ):
            values[f"{key}_{tag}"], values[f"{key}_{tag}_err"] = run[key], run[f"{key}_err"]
        for key in ("g_kappa_distinct_0", "g_mu_distinct_0", "g_kappa_self_0_deviation", "g_mu_self_0_deviation"):
            values[f"{key}_{tag}"], values[f"{key}_{tag}_err"] = run[key], run[f"{key}_err"]
        diff = _difference(
            force.kappa_prime_star, force.kappa_prime_star_err, run.kappa_prime_star, run.kappa_prime_star_err
        )
        values[f"force_minus_{tag}"], values[f"force_minus_{tag}_err"] = diff
        values[f"wall_time_{tag}_s"] = run.wall_time_s
    sonine = {
        kind: (theory.kappa_star(alpha, dim, kind), theory.mu_star(alpha, dim, kind))
        for kind in ("standard", "modified")
    }
    values |= dict(
        kappa_prime_star_sonine=float(sonine["standard"][0] - sonine["standard"][1] / 2),
        kappa_prime_star_modified_sonine=float(sonine["modified"][0] - sonine["modified"][1] / 2),
        kappa_star_sonine=float(sonine["standard"][0]),
        kappa_star_modified_sonine=float(sonine["modified"][0]),
        mu_star_sonine=float(sonine["standard"][1]),
        mu_star_modified_sonine=float(sonine["modified"][1]),
        wall_time_force_s=force.wall_time_s,
    )
    return HeatRoutesRow.build(_io.to_strict(values))


def _errorbars(ax, rows, series, shift_step: float = 0.006) -> None:
    """(key, label, marker) of ``series`` against alpha, each shifted a little to keep the bars apart."""
    al = np.array([r["alpha"] for r in rows])
    for i, (key, label, fmt) in enumerate(series):
        shift = (i - (len(series) - 1) / 2) * shift_step
        y = _floats([r[key] for r in rows])
        e = _floats([r[key + "_err"] for r in rows])
        ax.errorbar(al + shift, y, e, fmt=fmt, ms=4, capsize=2, label=label)


def heat_figure(rows: list[HeatRoutesRow], strongest, path: str) -> None:
    """kappa'* = kappa* - mu*/2 against alpha by the three routes with the Sonine curves (one panel per dimension),
    and kappa*, mu* apart by the two Green-Kubo routes in d = 2."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dims = sorted({r["dim"] for r in rows})
    fig, axes = plt.subplots(1, len(dims) + 1, figsize=(5 * (len(dims) + 1), 4), squeeze=False)
    curve = np.linspace(0.15, 1.0, 86)
    for ax, dim in zip(axes[0], dims, strict=False):
        _errorbars(
            ax,
            [r for r in rows if r["dim"] == dim],
            (
                ("kappa_prime_star_force", "heat-flux force response", "o"),
                ("kappa_prime_star_gk", "Green-Kubo, natural origins (N-particle), direct", "s"),
                ("kappa_prime_star_fit_gk", "Green-Kubo, natural origins, fit", "^"),
                ("kappa_prime_star_gk1", "Green-Kubo, decorrelated origins (one-particle), direct", "D"),
            ),
        )
        for kind, style in (("standard", "k-"), ("modified", "k--")):
            k, m = theory.kappa_star(curve, dim, kind), theory.mu_star(curve, dim, kind)
            ax.plot(curve, np.asarray(k - m / 2), style, lw=0.8, label=f"{kind} first Sonine")
        ax.set_xlabel("alpha")
        ax.set_ylabel("kappa'* = kappa* - mu*/2")
        ax.set_title(f"d = {dim}")
        ax.legend(fontsize=6)
    ax = axes[0][-1]
    two = [r for r in rows if r["dim"] == 2] or rows
    _errorbars(
        ax,
        two,
        (
            ("kappa_star_gk", "kappa*, natural origins", "s"),
            ("kappa_star_gk1", "kappa*, decorrelated origins", "D"),
            ("mu_star_gk", "mu*, natural origins", "v"),
            ("mu_star_gk1", "mu*, decorrelated origins", "<"),
        ),
    )
    dim = two[0]["dim"]
    for kind, style in (("standard", "-"), ("modified", "--")):
        ax.plot(
            curve, np.asarray(theory.kappa_star(curve, dim, kind)), "C0" + style, lw=0.8, label=f"kappa* {kind} Sonine"
        )
        ax.plot(curve, np.asarray(theory.mu_star(curve, dim, kind)), "C2" + style, lw=0.8, label=f"mu* {kind} Sonine")
    ax.set_ylim(0, 3.0)
    ax.set_xlabel("alpha")
    ax.set_ylabel("kappa*, mu* (Green-Kubo)")
    ax.set_title(f"d = {dim}: kappa* and mu* apart")
    ax.legend(fontsize=6)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


#: The heat table's Green-Kubo time caps: ``transport``'s J' cap as for eta*, and four times that for the one-particle
#: route (its origins come once per correlation window); with ``--quick``, t = 150 and 300.
HEAT_GK_TIME = GREEN_KUBO_TIME
HEAT_ONE_PARTICLE_TIME = ONE_PARTICLE_TIME

ETA = Table(
    stem="routes",
    figure_name="eta_routes.png",
    routes=(
        Route("gk", "natural", 1, ViscosityResult, _green_kubo("viscosity", "natural"), time=GREEN_KUBO_TIME),
        Route(
            "gk1",
            "decorrelated",
            2,
            ViscosityResult,
            _green_kubo("viscosity", "decorrelated"),
            error=ONE_PARTICLE_ERROR,
            time=ONE_PARTICLE_TIME,
        ),
        Route("response", "response", 3, NavierStokesResult, _shear_response),
    ),
    row=lambda dim, alpha, got: table_row(dim, alpha, got["gk"], got["gk1"], got["response"]),
    row_type=RoutesRow,
    alphas=ALPHAS,
    quick_alphas=QUICK_ALPHAS,
    quick_error=0.05,
    figure=lambda rows, got, path: figure(
        rows, None if got is None else ((got["gk"], got["gk1"]), got["response"]), path
    ),
)

HEAT = Table(
    stem="heat_routes",
    figure_name="kappa_routes.png",
    routes=(
        Route(
            "heat-gk",
            "heat_natural",
            4,
            TransportResult,
            _green_kubo("transport", "natural"),
            time=HEAT_GK_TIME,
            quick_time=HEAT_GK_TIME / 20,
        ),
        Route(
            "heat-gk1",
            "heat_decorrelated",
            5,
            TransportResult,
            _green_kubo("transport", "decorrelated"),
            error=ONE_PARTICLE_ERROR,
            time=HEAT_ONE_PARTICLE_TIME,
            quick_time=HEAT_ONE_PARTICLE_TIME / 40,
        ),
        Route("force", "force", 6, HeatResult, _force_response),
    ),
    row=heat_row,
    row_type=HeatRoutesRow,
    alphas=ALPHAS,
    quick_alphas={2: (0.6,)},
    quick_error=0.1,
    figure=heat_figure,
)

#: The heat table's target error (kappa'* of the force; the Green-Kubo runs stop when eta*, kappa* and mu* reach it,
#: the one-particle ones at ``ONE_PARTICLE_ERROR`` times it, or at their time caps).
HEAT_ERROR = 0.03


def reproduce(
    out: str,
    *,
    table: Table | None = None,
    quick: bool = False,
    target_error: float | None = None,
    one_particle_error: float | None = None,
    alphas: Mapping[int, tuple[float, ...]] | None = None,
    times: Mapping[str, float] | None = None,
    particles: int = 2000,
    replicas: int = 16,
    seed: int = 0,
    figure_path: str | None = None,
    progress: bool = True,
) -> list[Result]:
    """The ``table`` (default ``ETA``) at every alpha of its ``alphas`` (or ``alphas``; ``quick_alphas`` and its
    ``quick_error`` with ``quick``, else 1% for eta*, ``HEAT_ERROR`` for the heat table; the one-particle route to
    ``ONE_PARTICLE_ERROR`` times that, or ``one_particle_error``), with the routes' time caps (or ``times`` by route
    name), the table saved after each point and every run in OUT/points/ (reused by a later call with the same
    settings); the figure (default OUT/<its figure_name>)."""
    table = ETA if table is None else table
    default = table.quick_error if quick else (0.01 if table is ETA else HEAT_ERROR)
    target = default if target_error is None else target_error
    one = next(r.name for r in table.routes if r.error == ONE_PARTICLE_ERROR)
    errors = {} if one_particle_error is None else {one: one_particle_error}
    rows, strongest = [], None
    for dim, values in (alphas or (table.quick_alphas if quick else table.alphas)).items():
        for alpha in values:
            got = runs(
                table,
                dim,
                alpha,
                target_error=target,
                particles=particles,
                replicas=replicas,
                seed=seed,
                progress=progress,
                errors=errors,
                times=times,
                quick=quick,
                out=out,
            )
            rows.append(table.row(dim, alpha, got))
            if dim == 2 and (strongest is None or alpha < strongest[0]):
                strongest = (alpha, got)
            write(rows, out, table.stem)
    table.figure(rows, None if strongest is None else strongest[1], figure_path or os.path.join(out, table.figure_name))
    return rows

"""The standard experiments behind the command line: free cooling (Haff's law) and the steady state.

Each function runs one parameter point with all its replicas and returns a JSON-ready dict; every
number in it is a measurement with its standard error or a cited formula (``jaxdsmc.theory``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jaxdsmc import analysis, theory
from jaxdsmc import transport as heat_transport
from jaxdsmc.correlations import HEAT, SHEAR, FluxCorrelation
from jaxdsmc.observables import StationaryAverages, TemperatureTrace
from jaxdsmc.runner import Run, simulate
from jaxdsmc.scene import Params, Scene
from jaxdsmc.viscosity import measure

#: Collisions per particle discarded as the relaxation from the initial Maxwellian.
TRANSIENT_COLLISIONS = 5.0


def _num(x) -> float | None:
    x = float(np.asarray(x).reshape(-1)[0])
    return None if math.isnan(x) else x


def maxwell_collision_rate(temperature, dim: int):
    """Collisions per particle per unit time in a Maxwellian gas, beta <|g|> (l = 1):
    <|g|> = sqrt(pi T) for d = 2 and 4 sqrt(T / pi) for d = 3 (mass 1)."""
    t = np.asarray(temperature, np.float64)
    return 2 * np.sqrt(np.pi * t) if dim == 2 else math.pi * 4 * np.sqrt(t / np.pi)


def _common(run: Run) -> dict:
    s = run.states
    scene = run.scene
    return {
        "alpha": float(run.params.alpha[0]),
        "dim": scene.dim,
        "particles": scene.particles,
        "replicas": scene.replicas,
        "seed": run.seed,
        "dtype": scene.dtype,
        "time": run.time,
        "pairs_per_step": scene.pairs,
        "steps_per_fold": scene.steps_per_fold,
        "collisions_per_particle": float(np.mean(2 * np.asarray(s.collisions) / scene.particles)),
        "max_com_speed": float(np.max(s.max_com_speed)),
        "gmax_violations": int(np.sum(s.violations)),
        "acceptance": float(np.sum(s.collisions) / np.sum(s.candidates)),
        "collisions_per_s": float(np.sum(s.collisions) / max(run.wall_time - run.compile_time, 1e-9)),
        "interrupted": run.interrupted,
        "wall_time_s": run.wall_time,
        "compile_time_s": run.compile_time,
    }


def _hcs_averages(st: dict, alpha: float, dim: int) -> dict:
    """zeta0 from the energy loss and a2 with their errors, and their first Sonine values (theory)."""
    return {
        "zeta0_energy": _num(st["zeta0_energy"][0]),
        "zeta0_energy_err": _num(st["zeta0_energy"][1]),
        "zeta0_sonine": float(theory.zeta0(alpha, dim)),
        "a2": _num(st["a2"][0]),
        "a2_err": _num(st["a2"][1]),
        "a2_sonine": float(theory.a2(alpha, dim)),
    }


def cool(
    scene: Scene,
    alpha: float,
    *,
    time: float,
    seed: int = 0,
    transient: float | None = None,
    trace_points: int = 201,
    progress: bool = True,
) -> dict:
    """Free cooling from a Maxwellian at T(0) = 1/2, fitted with Haff's law after the transient.

    The default transient is the time by which each particle has had ``TRANSIENT_COLLISIONS``
    collisions, estimated from the measured T(t) with the Maxwellian collision rate (at most half the run),
    rounded up to the next averaging block.
    """
    scene = scene.replace(streaming=False, observables=(TemperatureTrace(trace_points), StationaryAverages()))
    run = simulate(scene, Params(alpha=alpha), time=time, seed=seed, progress=progress)
    times, temps = analysis.temperature_trace(run)
    if transient is None:
        rate = maxwell_collision_rate(np.nanmean(temps[0], axis=0), scene.dim)
        cpp = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(times))])
        transient = float(min(np.interp(TRANSIENT_COLLISIONS, cpp, times), time / 2))
    st = analysis.stationary(run, transient)
    transient = st["start"]
    t_mean, t_err = analysis.mean_sem(temps[0], axis=0)
    fit = analysis.haff_fit(times, temps[0], transient)
    out = _common(run)
    out.update(
        {
            "transient": transient,
            "times": times.tolist(),
            "temperature": t_mean.tolist(),
            "temperature_err": [_num(e) for e in t_err],
            "haff_temperature": analysis.haff_law(times, fit["t0"], fit["zeta0"]).tolist(),
            "haff_t0": _num(fit["t0"]),
            "zeta0": _num(fit["zeta0"]),
            "zeta0_err": _num(fit["zeta0_err"]),
            **_hcs_averages(st, alpha, scene.dim),
        }
    )
    return out


def default_omega0(alpha: float, dim: int) -> float:
    """omega0 = zeta0_Sonine / 2, which makes v0_st = 2 omega0 / zeta0 close to 1 (Eq. 10)."""
    return float(theory.zeta0(alpha, dim)) / 2


def steady(
    scene: Scene,
    alpha: float,
    *,
    time: float,
    omega0: float | None = None,
    seed: int = 0,
    transient: float | None = None,
    trace_points: int = 201,
    progress: bool = True,
) -> dict:
    """The steady representation (Eq. 14): T_st, v0_st, zeta0 = 2 omega0 / v0_st (Eq. 10), a2.

    The default transient is max(10, 5/omega0) (the temperature relaxes at the rate omega0), at most half
    the run.
    """
    omega0 = default_omega0(alpha, scene.dim) if omega0 is None else omega0
    if transient is None:
        transient = min(max(10.0, 5.0 / omega0) if omega0 > 0 else 10.0, time / 2)
    scene = scene.replace(streaming=True, observables=(TemperatureTrace(trace_points), StationaryAverages()))
    run = simulate(scene, Params(alpha=alpha, omega0=omega0), time=time, seed=seed, progress=progress)
    st = analysis.stationary(run, transient)
    transient = st["start"]
    t_st, t_err = (float(x[0]) for x in st["temperature"])
    v0 = math.sqrt(2 * t_st)
    v0_err = v0 * t_err / (2 * t_st)
    zeta0 = 2 * omega0 / v0
    times, temps = analysis.temperature_trace(run)
    t_mean, t_trace_err = analysis.mean_sem(temps[0], axis=0)
    out = _common(run)
    out.update(
        {
            "omega0": omega0,
            "transient": transient,
            "temperature": t_st,
            "temperature_err": _num(t_err),
            "v0": v0,
            "v0_err": _num(v0_err),
            "zeta0": zeta0,
            "zeta0_err": _num(zeta0 * v0_err / v0),
            **_hcs_averages(st, alpha, scene.dim),
            "collision_rate": _num(st["collision_rate"][0]),
            "collision_rate_err": _num(st["collision_rate"][1]),
            "times": times.tolist(),
            "temperature_trace": t_mean.tolist(),
            "temperature_trace_err": [_num(e) for e in t_trace_err],
        }
    )
    return out


def _steady_setup(alpha, dim: int, omega0, time: float, transient):
    """omega0 (0 for alpha = 1), the expected v0_st = 2 omega0 / zeta0_Sonine (1 by default) and the
    transient max(10, 5/omega0) (at most half the run), per point; ``alpha`` may be an array."""
    alpha = np.atleast_1d(np.asarray(alpha, np.float64))
    zs = np.asarray(theory.zeta0(alpha, dim))
    om = np.where(alpha < 1, zs / 2, 0.0) if omega0 is None else np.broadcast_to(np.asarray(omega0, float), alpha.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where((alpha < 1) & (om > 0), 2 * om / zs, 1.0)
        auto = np.minimum(np.where(om > 0, np.maximum(10.0, 5.0 / om), 10.0), time / 2)
    start = auto if transient is None else np.broadcast_to(np.asarray(transient, float), alpha.shape)
    return alpha, om, speed, start


#: The correlations of the transport scene: a window of 8 time units, which holds the cut-off of the kappa*
#: integrand, 3 / (lambda - omega0) (``jaxdsmc.transport.CUTOFF``), for every decay rate lambda - omega0 above 0.375
#: (measured 1.0 to 1.1 at alpha = 0.9 ... 0.3 in 2-D; the first-Sonine rate is 0.51 at alpha = 0.2); beyond the
#: cut-off the integrand is noise (docs/heat_cutoff.png, window 12).
TRANSPORT = {"lags": 160}


def viscosity_scene(scene: Scene, correlation: FluxCorrelation | None = None) -> Scene:
    """The scene of a viscosity measurement: streaming, stationary averages and the shear-flux correlations.

    The default ring of time origins is sized to cover the correlation window at the scene's fold
    interval, estimated with a generous majorant (g_max = 8 v0) and the share of candidates that conflicts
    leave for the next step (about 2K/N).
    """
    return _correlation_scene(scene, correlation or sized_correlation(scene, FluxCorrelation()))


def transport_scene(scene: Scene, correlation: FluxCorrelation | None = None) -> Scene:
    """The scene of ``transport``: as ``viscosity_scene`` with the shear and the heat flux (``TRANSPORT``)."""
    corr = FluxCorrelation(fluxes=(SHEAR, HEAT), **TRANSPORT)
    return _correlation_scene(scene, correlation or sized_correlation(scene, corr))


def sized_correlation(scene: Scene, corr: FluxCorrelation) -> FluxCorrelation:
    """``corr`` with its ring of time origins sized to cover its window (see ``viscosity_scene``)."""
    n, k = scene.particles, scene.pairs
    processed = k * max(1 - 2 * k / n, 0.1)
    fold_interval = scene.steps_per_fold * 2 * processed / (n * scene.beta * 8.0)
    origins = max(corr.origins, math.ceil(1.5 * corr.window / fold_interval))
    per_fold = max(corr.per_fold, math.ceil(2 * fold_interval * 8.0 / 5.0 / corr.lag_time) + 2)
    return dataclasses.replace(corr, origins=origins, per_fold=per_fold)


def _correlation_scene(scene: Scene, correlation: FluxCorrelation) -> Scene:
    return scene.replace(streaming=True, observables=(StationaryAverages(), correlation))


def viscosity(scene: Scene, alpha, *, time: float, correlation: FluxCorrelation | None = None, **kwargs) -> list[dict]:
    """Green-Kubo shear viscosity (Eqs. 24-29 of the seed paper) at one or several alpha, batched.

    All points run in one compiled call (``scene.replicas`` replicas each). With ``target_error`` the run
    stops once the relative standard error of eta* (Eq. 27) is at most that at every point, with
    ``time`` as the cap. Returns one JSON-ready dict per point (see ``jaxdsmc.viscosity.measure``);
    keyword arguments: ``omega0``, ``seed``, ``transient``, ``target_error``, ``progress``.
    """
    return _green_kubo(viscosity_scene(scene, correlation), alpha, measure, ("eta_star",), time=time, **kwargs)


def transport(scene: Scene, alpha, *, time: float, correlation: FluxCorrelation | None = None, **kwargs) -> list[dict]:
    """eta*, kappa* and mu* by Green-Kubo from one run (``jaxdsmc.transport``), as ``viscosity``; with
    ``target_error`` the run stops once the relative errors of eta*, kappa* and mu* are all at most that
    (mu* is left out at alpha = 1, where it vanishes)."""
    return _green_kubo(
        transport_scene(scene, correlation),
        alpha,
        heat_transport.measure,
        ("eta_star", "kappa_star", "mu_star"),
        time=time,
        **kwargs,
    )


def _relative_errors(m: dict, keys) -> list[float]:
    return [m[f"{k}_err"] / abs(m[k]) for k in keys if not (k == "mu_star" and m["alpha"] == 1.0)]


def _green_kubo(
    vscene: Scene,
    alpha,
    measure_fn,
    target_keys,
    *,
    time: float,
    omega0=None,
    seed: int = 0,
    transient=None,
    target_error: float | None = None,
    progress: bool = True,
) -> list[dict]:
    alpha, om, speed, start = _steady_setup(alpha, vscene.dim, omega0, time, transient)
    params = Params(alpha=alpha, omega0=om)
    history = []

    def converged(partial: Run) -> bool:
        if partial.time <= float(np.max(start)) + 2 * vscene.observables[1].window:
            return False
        try:
            rel = [
                e for m in (measure_fn(partial, p) for p in range(alpha.size)) for e in _relative_errors(m, target_keys)
            ]
        except (ValueError, RuntimeError):
            return False
        history.append((partial.time, partial.wall_time, float(np.max(rel))))
        return all(e <= target_error for e in rel)  # NaN (a failed fit) is not converged

    run = simulate(
        vscene,
        params,
        time=time,
        seed=seed,
        window=(start, time),
        speed=speed,
        progress=progress,
        monitor=converged if target_error else None,
        monitor_every=3.0,
    )
    out = []
    common = _common(run)
    stat = analysis.observable(run, StationaryAverages)
    for p in range(alpha.size):
        m = measure_fn(run, p)
        a2 = analysis.ratio_stats(stat["a2"][p : p + 1], stat["a2_weight"][p : p + 1])
        m |= {
            **{
                k: common[k]
                for k in (
                    "dim",
                    "particles",
                    "replicas",
                    "seed",
                    "dtype",
                    "pairs_per_step",
                    "gmax_violations",
                    "max_com_speed",
                    "interrupted",
                )
            },
            "alpha": float(alpha[p]),
            "time": run.time,
            "time_cap": time,
            "transient": float(start[p]),
            "a2": _num(a2[0]),
            "a2_err": _num(a2[1]),
            "target_error": target_error,
            "convergence": [list(h) for h in history],
            "wall_time_s": run.wall_time,
            "compile_time_s": run.compile_time,
        }
        out.append(m)
    return out

"""The standard experiments behind the command line: free cooling (Haff's law) and the steady state.

Each function runs one parameter point with all its replicas and returns a JSON-ready dict; every
number in it is a measurement with its standard error or a cited formula (``jaxdsmc.theory``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jaxdsmc import _validate, analysis, box_fields, modes, theory
from jaxdsmc import origins as _origins
from jaxdsmc import transport as heat_transport
from jaxdsmc._validate import BadInput
from jaxdsmc.correlations import HEAT, SHEAR, FluxCorrelation
from jaxdsmc.defaults import ORIGINS
from jaxdsmc.modes import Modes
from jaxdsmc.observables import StationaryAverages, TemperatureTrace
from jaxdsmc.results import BoxResult, CoolResult, SteadyResult, TransportResult, ViscosityResult
from jaxdsmc.runner import Run, simulate
from jaxdsmc.scene import Params, Scene
from jaxdsmc.viscosity import measure

#: Collisions per particle discarded as the relaxation from the initial Maxwellian.
TRANSIENT_COLLISIONS = 5.0
#: A run with a target error stops at the length its first error check sets (``stops``, ``pilot_length``). A
#: Green-Kubo run may stop at every STOP_GRID of its time cap (the length is rounded up to that grid) and makes
#: its first check at the first of those times past FIRST_CHECK of the cap and two correlation windows after the
#: transient.
STOP_GRID = 0.01
FIRST_CHECK = 0.05
#: The name of the rule, kept with the cached runs of the routes tables so that a change of rule reruns them.
STOP_RULE = "pilot"


def stops(checks, target: float) -> bool:
    """Whether a run with the relative target error ``target`` stops after its error checks ``checks``
    ((length, largest relative error) each, in order; length the time since the transient or the batches run):
    once a check reaches the length the first set (``pilot_length``), whatever its error."""
    return bool(checks) and checks[-1][0] >= pilot_length(checks, target)


def pilot_length(checks, target: float) -> float:
    """The length a run with a target error goes to: L1 (e1 / target)^2 from its first check (L1, e1) with a finite
    error (errors fall as the inverse square root of the length, as a mean's over independent stretches does), L1
    itself where e1 is within the target, and inf before such a check. Since it depends on the first check only,
    the final error, the whole run's own estimate, is not selected by the stop (stopping at the first check within
    the target would select estimates that happen to be low); its own scatter (about 18% for 16 replicas) leaves
    it on either side of the target (docs/reliability.md, "Runs that stop themselves")."""
    first = next(((n, e) for n, e in checks if math.isfinite(e)), None)
    if first is None:
        return math.inf
    n, e = first
    ratio = max(e / target, 1.0)  # a product, not ** 2: a tiny target makes it inf instead of an OverflowError
    # the relative 1e-9: a length on the grid of monitor times, computed in another order, is not just short
    return n * ratio * ratio * (1 - 1e-9)


_num = analysis.number


def _measured(warnings: list[str], what: str, fn, *args):
    """``fn(*args)``, or None with the reason appended to ``warnings`` where the data cannot give it."""
    try:
        return fn(*args)
    except analysis.Unmeasurable as exc:
        warnings.append(f"{what}: {exc}")
        return None


def _check_elastic_streaming(alpha, omega0) -> None:
    """The steady representation needs a cooling gas: at alpha = 1 the streaming only heats (T grows as
    exp(2 omega0 t)), so there is no steady state to measure."""
    alpha, omega0 = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(omega0, float))
    if np.any((alpha == 1.0) & (omega0 > 0)):
        raise BadInput(
            "omega0 must be 0 at alpha = 1: an elastic gas heated by the streaming never becomes stationary "
            f"(its temperature grows as exp(2 omega0 t)); got omega0 = {np.max(omega0[alpha == 1.0]):g}"
        )


def _one_alpha(alpha, what: str) -> float:
    """The one alpha of ``cool`` or ``steady`` (a list is a bad input that says where several go)."""
    if np.ndim(alpha) > 0 and np.size(alpha) != 1:
        raise BadInput(
            f"alpha: {what} runs one alpha, got {np.size(alpha)} values (experiments.viscosity and transport take "
            "several; jaxdsmc.simulate runs any Params arrays)"
        )
    return _validate.real("alpha", np.ravel(np.asarray(alpha, dtype=object))[0] if np.ndim(alpha) else alpha, 0.0, 1.0)


def _check_steady(alpha, omega0) -> None:
    """The steady representation (Eq. 14) of the cooling gas: omega0 > 0 at alpha < 1 (without streaming the
    gas cools freely, by Haff's law, and no steady state exists to be measured: T_st, v0_st = sqrt(2 T_st) and
    zeta0 = 2 omega0 / v0_st would describe a temperature that only falls), and omega0 = 0 at alpha = 1
    (``_check_elastic_streaming``)."""
    _check_elastic_streaming(alpha, omega0)
    alpha, omega0 = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(omega0, float))
    cold = (alpha < 1.0) & (omega0 == 0)
    if np.any(cold):
        raise BadInput(
            "omega0 must be > 0 at alpha < 1: without streaming the inelastic gas cools freely (Haff's law) and "
            f"has no steady state to measure; got omega0 = 0 at alpha = {np.min(alpha[cold]):g} (default "
            "zeta0_Sonine / 2; `jaxdsmc cool` measures free cooling)"
        )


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
        "acceptance": float(np.sum(s.collisions) / max(int(np.sum(s.candidates)), 1)),
        # after a resume the counters hold the earlier processes' collisions too
        "collisions_per_s": None
        if run.resumed_at is not None
        else float(np.sum(s.collisions) / max(run.wall_time - run.compile_time, 1e-9)),
        "interrupted": run.interrupted,
        "resumed_at": run.resumed_at,
        "wall_time_s": run.wall_time,
        "compile_time_s": run.compile_time,
    }


def _hcs_averages(st: analysis.Stationary | None, alpha: float, dim: int) -> dict:
    """zeta0 from the energy loss and a2 with their errors (None without averages), and their first
    Sonine values (theory)."""
    get = (lambda key, i: None) if st is None else (lambda key, i: _num(getattr(st, key)[i]))  # noqa: E731
    return {
        "zeta0_energy": get("zeta0_energy", 0),
        "zeta0_energy_err": get("zeta0_energy", 1),
        "zeta0_sonine": float(theory.zeta0(alpha, dim)),
        "a2": get("a2", 0),
        "a2_err": get("a2", 1),
        "a2_sonine": float(theory.a2(alpha, dim)),
    }


def _run_warnings(run: Run) -> list[str]:
    out = []
    if run.interrupted:
        out.append(f"interrupted at t = {run.time:g}: the results cover the run up to there")
    if run.resumed_at is not None:
        out.append(
            f"resumed from the checkpoint at t = {run.resumed_at:g}: wall times and the collision rate are null "
            "or cover this process only"
        )
    if run.scene.replicas < 2:
        out.append("one replica: error bars come from the scatter of time blocks (or are null)")
    return out


def cool(
    scene: Scene,
    alpha: float,
    *,
    time: float,
    seed: int = 0,
    transient: float | None = None,
    trace_points: int = 201,
    progress: bool = True,
    g_c: float = 1.0,
    **run_options,
) -> CoolResult:
    """Free cooling from a Maxwellian at T(0) = 1/2, fitted with Haff's law after the transient.

    With a velocity-dependent restitution law (``scene.restitution``, parameters ``alpha`` = alpha_inf and
    ``g_c``) there is no Haff law: the fit, zeta0 and the Sonine values are then None. The default transient
    is the time by which each particle has had ``TRANSIENT_COLLISIONS``
    collisions, estimated from the measured T(t) with the Maxwellian collision rate (at most half the run),
    rounded up to the next averaging block. ``run_options`` go to ``simulate`` (``checkpoint``,
    ``checkpoint_every``). A quantity the run cannot give is None, with the reason in "warnings".
    """
    alpha = _one_alpha(alpha, "cool")
    params = Params(alpha=alpha, g_c=g_c)
    time = _validate.real("time", time, 0.0, lo_open=True)
    if transient is not None:
        transient = _validate.real("transient", transient, 0.0, time, hi_open=True)
    # Haff's law with the first Sonine zeta0 (Eq. 7): the squared speeds must stay normal numbers
    floor = 1e-30 if scene.dtype == "float32" else 1e-290
    zeta = float(theory.zeta0(alpha, scene.dim))
    if 0.5 / (1 + zeta * time / 2) ** 2 < floor:
        longest = 2 * (math.sqrt(0.5 / floor) - 1) / zeta
        raise BadInput(
            f"time must be at most {longest:.3g} for free cooling at alpha = {alpha:g} in {scene.dtype}: by Haff's law "
            f"T would fall below {floor:g} (underflow); got {time:g} (use float64 for longer runs)"
        )
    scene = scene.replace(streaming=False, observables=(TemperatureTrace(trace_points), StationaryAverages()))
    run = simulate(scene, params, time=time, seed=seed, progress=progress, **run_options)
    warnings = _run_warnings(run)
    times, temps = analysis.temperature_trace(run)
    if transient is None:
        ok = np.all(np.isfinite(temps[0]), axis=0)
        transient = time / 2
        if ok.sum() >= 2:
            t_ok, rate = times[ok], maxwell_collision_rate(np.mean(temps[0][:, ok], axis=0), scene.dim)
            cpp = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t_ok))])
            transient = float(min(np.interp(TRANSIENT_COLLISIONS, cpp, t_ok), time / 2))
    st = _measured(warnings, "zeta0 (energy loss rate) and a2", analysis.stationary, run, transient)
    transient = transient if st is None else st.start
    with np.errstate(invalid="ignore"):
        t_mean, t_err = analysis.mean_sem(temps[0], axis=0)
    fit = _measured(warnings, "zeta0 (Haff fit)", analysis.haff_fit, times, temps[0], transient)
    out = _common(run)
    out.update(
        {
            "law": scene.restitution.name,
            "transient": transient,
            "times": times.tolist(),
            "temperature": [_num(x) for x in t_mean],
            "temperature_err": [_num(e) for e in t_err],
            **_hcs_averages(st, alpha, scene.dim),
            "warnings": warnings,
        }
    )
    if scene.restitution.steady:
        fit = _measured(warnings, "zeta0 (Haff fit)", analysis.haff_fit, times, temps[0], transient)
        out |= {
            "haff_temperature": None if fit is None else analysis.haff_law(times, fit["t0"], fit["zeta0"]).tolist(),
            "haff_t0": None if fit is None else _num(fit["t0"]),
            "zeta0": None if fit is None else _num(fit["zeta0"]),
            "zeta0_err": None if fit is None else _num(fit["zeta0_err"]),
        }
    else:  # no scaling state: no Haff law, no Sonine values
        out |= {"haff_temperature": None, "haff_t0": None, "zeta0": None, "zeta0_err": None}
        out |= {"zeta0_sonine": None, "a2_sonine": None}
    out["g_c"] = None if scene.restitution.steady else g_c
    return CoolResult.build(out)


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
    **run_options,
) -> SteadyResult:
    """The steady representation (Eq. 14): T_st, v0_st, zeta0 = 2 omega0 / v0_st (Eq. 10), a2.

    The default transient is max(10, 5/omega0) (the temperature relaxes at the rate omega0), at most half
    the run. alpha = 1 needs omega0 = 0 and alpha < 1 omega0 > 0 (see ``_check_steady``). ``run_options`` go to
    ``simulate``. A quantity the run cannot give is None, with the reason in "warnings".
    """
    alpha = _one_alpha(alpha, "steady")
    omega0 = default_omega0(alpha, scene.dim) if omega0 is None else omega0
    params = Params(alpha=alpha, omega0=omega0)
    _check_steady(alpha, omega0)
    time = _validate.real("time", time, 0.0, lo_open=True)
    if transient is None:
        transient = min(max(10.0, 5.0 / omega0) if omega0 > 0 else 10.0, time / 2)
    transient = _validate.real("transient", transient, 0.0, time, hi_open=True)
    scene = scene.replace(streaming=True, observables=(TemperatureTrace(trace_points), StationaryAverages()))
    run = simulate(scene, params, time=time, seed=seed, progress=progress, **run_options)
    warnings = _run_warnings(run)
    st = _measured(warnings, "T_st, v0_st, zeta0 and a2", analysis.stationary, run, transient)
    t_st = t_err = v0 = v0_err = zeta0 = zeta0_err = None
    if st is not None:
        transient = st.start
        t_st, t_err = (_num(x) for x in st.temperature)
        v0 = math.sqrt(2 * t_st)
        zeta0 = 2 * omega0 / v0
        if t_err is not None:
            v0_err = v0 * t_err / (2 * t_st)
            zeta0_err = zeta0 * v0_err / v0
    times, temps = analysis.temperature_trace(run)
    with np.errstate(invalid="ignore"):
        t_mean, t_trace_err = analysis.mean_sem(temps[0], axis=0)
    out = _common(run)
    out.update(
        {
            "omega0": omega0,
            "transient": transient,
            "temperature": t_st,
            "temperature_err": t_err,
            "v0": v0,
            "v0_err": v0_err,
            "zeta0": zeta0,
            "zeta0_err": zeta0_err,
            **_hcs_averages(st, alpha, scene.dim),
            "collision_rate": None if st is None else _num(st.collision_rate[0]),
            "collision_rate_err": None if st is None else _num(st.collision_rate[1]),
            "times": times.tolist(),
            "temperature_trace": [_num(x) for x in t_mean],
            "temperature_trace_err": [_num(e) for e in t_trace_err],
            "warnings": warnings,
        }
    )
    return SteadyResult.build(out)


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
    leave for the next step (about 2K/N); in a box, at its time step (``sized_correlation``), and without the self
    part in time, which a box cannot follow (``FluxCorrelation.check_box``): J'(t), J1(0) and J2(0) only.
    """
    return _correlation_scene(scene, correlation or sized_correlation(scene, _correlation(scene)))


def transport_scene(scene: Scene, correlation: FluxCorrelation | None = None) -> Scene:
    """The scene of ``transport``: as ``viscosity_scene`` with the shear and the heat flux (``TRANSPORT``)."""
    corr = _correlation(scene, fluxes=(SHEAR, HEAT), **TRANSPORT)
    return _correlation_scene(scene, correlation or sized_correlation(scene, corr))


def _correlation(scene: Scene, **settings) -> FluxCorrelation:
    """The default ``FluxCorrelation`` of ``scene`` with ``settings``: in a box without the self part in time."""
    return FluxCorrelation(**settings) if scene.box is None else FluxCorrelation(self_every=0, **settings)


def sized_correlation(scene: Scene, corr: FluxCorrelation) -> FluxCorrelation:
    """``corr`` with its ring of time origins sized to cover its window (see ``viscosity_scene``). A box folds
    after every step of its dt, exactly: the ring holds the window's steps and one more, and a step's lag points."""
    if scene.box is not None:
        dt = scene.box.dt
        origins = max(corr.origins, math.ceil(corr.window / dt) + 2)
        per_fold = max(corr.per_fold, math.ceil(dt / corr.lag_time) + 2)
        return dataclasses.replace(corr, origins=origins, per_fold=per_fold)
    n, k = scene.particles, scene.pairs
    processed = k * max(1 - 2 * k / n, 0.1)
    fold_interval = scene.steps_per_fold * 2 * processed / (n * scene.beta * 8.0)
    origins = max(corr.origins, math.ceil(1.5 * corr.window / fold_interval))
    per_fold = max(corr.per_fold, math.ceil(2 * fold_interval * 8.0 / 5.0 / corr.lag_time) + 2)
    return dataclasses.replace(corr, origins=origins, per_fold=per_fold)


def _correlation_scene(scene: Scene, correlation: FluxCorrelation) -> Scene:
    return scene.replace(streaming=True, observables=(StationaryAverages(), correlation))


def viscosity(
    scene: Scene, alpha, *, time: float, correlation: FluxCorrelation | None = None, **kwargs
) -> list[ViscosityResult]:
    """Green-Kubo shear viscosity (Eqs. 24-29 of the seed paper) at one or several alpha, batched.

    All points run in one compiled call (``scene.replicas`` replicas each). With ``target_error`` the run's
    length is set by its first error check for a relative standard error of eta* (the direct integral, Eq. 24) of
    that at every point (``stops``, ``pilot_length``), with ``time`` as the cap (so the stopping point is a function
    of the seed, and the final error lies on either side of the target). Returns one JSON-ready dict per point
    (see ``jaxdsmc.viscosity.measure``); a quantity the run cannot give is None, with the reason in "warnings".
    Keyword arguments: ``omega0``, ``seed``, ``origins``, ``transient``, ``target_error``, ``progress``, and
    ``simulate``'s ``checkpoint``, ``checkpoint_every``.
    """
    return _green_kubo(
        viscosity_scene(scene, correlation),
        alpha,
        measure,
        ("eta_star",),
        ViscosityResult,
        _shear_sonine,
        time=time,
        **kwargs,
    )


def transport(
    scene: Scene, alpha, *, time: float, correlation: FluxCorrelation | None = None, **kwargs
) -> list[TransportResult]:
    """eta*, kappa* and mu* by Green-Kubo from one run (``jaxdsmc.transport``), as ``viscosity``; with
    ``target_error`` the run's length is set by the largest relative error of eta*, kappa* and mu* at its first
    check (mu* is left out at alpha = 1, where it vanishes)."""
    return _green_kubo(
        transport_scene(scene, correlation),
        alpha,
        heat_transport.measure,
        ("eta_star", "kappa_star", "mu_star"),
        TransportResult,
        lambda a, dim: _shear_sonine(a, dim) | heat_transport.sonine(a, dim),
        time=time,
        **kwargs,
    )


#: Measured with 21 independent seeds (docs/shear.md, "Verdict") and for the heat flux with 12 (docs/validation.md,
#: "The one-particle heat-flux Green-Kubo"); said in the JSON of every such run.
DECORRELATED_ERRORS = (
    "decorrelated origins: the errors of J'(0), J1(0) and J2(0) are a jackknife over time blocks (the renewed "
    "replicas share particles); measured, those of J'(0), J1(0), J2(0), eta* and kappa'* = kappa* - mu*/2 hold, "
    "those of kappa* and mu* apart are 1.3-1.6 times their scatter at N = 200 (conservative)"
)


def _time_origins(vscene: Scene, origins: str, speed: np.ndarray) -> tuple[Scene, dict]:
    """The scene and the runner's renewal options for ``origins`` (``ORIGINS``): decorrelated origins are
    taken at a renewal of every walker, each followed by its self part. A walker is renewed at its first
    sweep past each renewal time, so the renewals are a correlation window apart plus a bound of a sweep's
    duration (every origin reaches its last lag before the next renewal): K steps_per_fold candidates of
    real duration at most 1 / (N beta v0 sqrt(d / 2)) each, since g_max >= 2 v_rms = 2 v0 sqrt(d / 2), with
    v0 at least 0.8 of the expected thermal speed ``speed`` (the first Sonine T_st; measured within 2%)."""
    if _validate.choice("origins", origins, ORIGINS) == "natural":
        return vscene, {}
    stat, corr = vscene.observables
    corr = dataclasses.replace(corr, renewed=True, origins=2, self_every=1)
    vscene = vscene.replace(observables=(stat, corr))
    v_rms = 0.8 * float(np.min(speed)) * math.sqrt(vscene.dim / 2)
    sweep = vscene.steps_per_fold * vscene.pairs / (vscene.particles * vscene.beta * v_rms)
    return vscene, {"renew": _origins.renewal(vscene), "renew_every": corr.window + corr.lag_time + sweep}


def _relative_errors(m: dict, keys) -> dict[str, float] | None:
    """The relative errors of the target quantities ``keys`` at one point, by key, or None where one cannot be
    measured yet (its value or error null). mu* is left out at alpha = 1, where it is exactly 0 (so is its
    error); a value of 0 elsewhere has an infinite relative error: measured, but not yet to any target."""
    out = {}
    for k in keys:
        if k == "mu_star" and m["alpha"] == 1.0:
            continue
        value, err = m[k], m[f"{k}_err"]
        if value is None or err is None:
            return None
        out[k] = err / abs(value) if value else math.inf
    return out


_STAR = {"eta_star": "eta*", "kappa_star": "kappa*", "mu_star": "mu*"}


def target_outcome(target: float | None, errors: dict[str, float] | None, where: str) -> tuple[dict, list[str]]:
    """What a run with the target error ``target`` reached: ``target_reached`` (null without a target) and
    ``error_reached``, the largest of the final relative ``errors`` by quantity (null where not measurable), and
    the warning of a target not reached ``where`` (e.g. "at the time cap t = 200")."""
    if target is None:
        return {"target_reached": None, "error_reached": None}, []
    worst = None if not errors else max(errors, key=errors.get)
    error = None if worst is None else errors[worst]
    reached = error is not None and error <= target
    if reached:
        return {"target_reached": True, "error_reached": error}, []
    got = (
        "its errors could not be measured"
        if error is None
        else f"the relative error of {_STAR.get(worst, worst)} is {error:.3g}"
    )
    return {"target_reached": False, "error_reached": error}, [f"target error {target:g} not reached: {got} {where}"]


def stopped_where(at: str, *, interrupted: bool, capped: bool, cap: str) -> str:
    """Where a run with a target error stopped, for the warning of a target not reached: ``at`` (e.g. "at t =
    2100", "after 11 batch(es)") and why: interrupted, at its ``cap`` (e.g. "at the time cap t = 6000"), or at the
    length its first error check set (``pilot_length``), where the final error lies on either side of the
    target."""
    if interrupted:
        return f"{at} (interrupted)"
    if capped:
        return cap
    return (
        f"{at}, the length its first error check set for the target (the final error, the whole run's own "
        'estimate, scatters about the target: docs/reliability.md, "Runs that stop themselves")'
    )


class ErrorChecks:
    """The monitor of a Green-Kubo run with a target error (``simulate``'s ``monitor``, every STOP_GRID of the
    ``cap``): at the first monitor time past two correlation windows after the transient ``start`` and past
    FIRST_CHECK of the cap it measures the relative errors of the ``keys`` at every one of the ``points``
    (``measure_fn``), and again at the first monitor time past the length that check sets (``due``), where it is
    True (``stops``). Its history (time, wall time, largest relative error of each check) is kept in the run's
    checkpoint (``saved``, ``restore``), so that a resumed run checks and stops where the uninterrupted one
    does."""

    def __init__(self, measure_fn, points: int, keys, target: float | None, start: float, scene: Scene, cap: float):
        self.measure_fn, self.points, self.keys, self.target, self.start = measure_fn, points, keys, target, start
        self.first = start + 2 * scene.observables[1].window
        self.first_check = FIRST_CHECK * cap * (1 - 1e-9)  # a time of the grid, computed in another order
        self.history: list[tuple[float, float, float]] = []

    def __call__(self, partial: Run) -> bool:
        if self.history and partial.time == self.history[-1][0]:  # checked already: a finished run resumed
            return stops(self.checks(), self.target)
        if partial.time <= self.first or partial.time < self.first_check:
            return False
        if self.history and partial.time < self.due():
            return False
        try:
            ms = [self.measure_fn(partial, p) for p in range(self.points)]
        except analysis.Unmeasurable:
            return False
        per_point = [_relative_errors(m, self.keys) for m in ms]
        if any(e is None for e in per_point):  # not measurable yet (tested: a value of 0 is measured)
            return False
        rel = [e for errors in per_point for e in errors.values()]
        self.history.append((partial.time, partial.wall_time, float(np.max(rel))))
        return stops(self.checks(), self.target)

    def checks(self) -> list[tuple[float, float]]:
        """The checks so far as ``stops`` takes them: (time since the transient, largest relative error)."""
        return [(t - self.start, e) for t, _, e in self.history]

    def due(self) -> float:
        """The time from which the next check runs: the length the first check set (``pilot_length``)."""
        return self.start + pilot_length(self.checks(), self.target)

    def saved(self) -> list[list[float]]:
        """The history, JSON-ready: what the checkpoint keeps and the result's "convergence"."""
        return [list(h) for h in self.history]

    def restore(self, saved: list | None) -> None:
        """The history from a checkpoint (``saved``; None: a checkpoint without one, the history is empty)."""
        self.history = [(float(t), float(w), float(e)) for t, w, e in saved or []]


def _shear_sonine(alpha: float, dim: int) -> dict:
    """The first Sonine eta* (standard and modified) and decay rate of J'(t) (``jaxdsmc.theory``)."""
    return {
        "eta_star_sonine": float(theory.eta_star(alpha, dim)),
        "eta_star_modified_sonine": float(theory.eta_star(alpha, dim, kind="modified")),
        "lambda_eta_sonine": float(theory.shear_decay_rate(alpha, dim)),
    }


def _green_kubo(
    vscene: Scene,
    alpha,
    measure_fn,
    target_keys,
    result: type[ViscosityResult],
    formulas,
    *,
    time: float,
    omega0=None,
    seed: int = 0,
    transient=None,
    target_error: float | None = None,
    progress: bool = True,
    origins: str = "natural",
    **run_options,
) -> list[ViscosityResult]:
    time = _validate.real("time", time, 0.0, lo_open=True)
    _validate.choice("origins", origins, ORIGINS)
    if target_error is not None:
        target_error = _validate.real("target_error", target_error, 0.0, 1.0, lo_open=True)
    if np.ndim(alpha) > 1 or np.size(alpha) == 0:
        raise BadInput(f"alpha must be a number or a 1-D list of numbers in [0, 1], got shape {np.shape(alpha)}")
    Params(alpha=alpha, omega0=0.0 if omega0 is None else omega0)  # validates alpha and omega0
    alpha, om, speed, start = _steady_setup(alpha, vscene.dim, omega0, time, transient)
    _check_steady(alpha, om)
    for t0 in start:
        _validate.real("transient", t0, 0.0, time, hi_open=True)
    params = Params(alpha=alpha, omega0=om)
    vscene, renewal = _time_origins(vscene, origins, speed)
    checks = ErrorChecks(measure_fn, alpha.size, target_keys, target_error, float(np.max(start)), vscene, time)

    run = simulate(
        vscene,
        params,
        time=time,
        seed=seed,
        window=(start, time),
        speed=speed,
        progress=progress,
        **({"monitor": checks, "monitor_every": STOP_GRID * time} if target_error else {}),
        **renewal,
        **run_options,
    )
    out = []
    common = _common(run)
    stat = analysis.observable(run, StationaryAverages)
    for p in range(alpha.size):
        warnings = _run_warnings(run)
        if origins == "decorrelated":
            warnings.append(DECORRELATED_ERRORS)
        try:
            m = measure_fn(run, p)
            warnings += m.pop("warnings")
        except analysis.Unmeasurable as exc:
            m = result.unmeasured()
            warnings.append(f"the Green-Kubo quantities are null: {exc}")
        end = stopped_where(
            f"at t = {run.time:g}",
            interrupted=run.interrupted,
            capped=run.time >= time * (1 - 1e-9),
            cap=f"at the time cap t = {time:g}",
        )
        outcome, missed = target_outcome(target_error, _relative_errors({**m, "alpha": alpha[p]}, target_keys), end)
        warnings += missed
        with np.errstate(invalid="ignore", divide="ignore"):
            a2 = analysis.ratio_stats(stat.blocks.a2[p : p + 1], stat.blocks.duration[p : p + 1])
        m |= common | {
            "alpha": float(alpha[p]),
            "time_cap": time,
            "transient": float(start[p]),
            "a2": _num(a2[0]),
            "a2_err": _num(a2[1]),
            "target_error": target_error,
            **outcome,
            "convergence": checks.saved(),
            "omega0": float(om[p]),
            "origins": origins,
            **formulas(float(alpha[p]), vscene.dim),  # formula values: there even when nothing was measurable
            "warnings": warnings,
        }
        out.append(result.build(m))
    return out


#: Lags of the box modes' correlations by default (``jaxdsmc box --lags``): at one sample per mean free time,
#: about 40 time units, past the decay of the transverse mode to 0.3 at k = 2 pi / (10 l) in the elastic gas.
BOX_LAGS = 100


def box_omega0(alpha: float, dim: int, omega0: float | None, free_cooling: bool) -> float:
    """The streaming rate of a box run: 0 in free cooling, else ``omega0`` or zeta0_Sonine / 2 (0 at alpha = 1),
    checked (bad input: both free cooling and omega0, or omega0 > 0 at alpha = 1)."""
    if free_cooling:
        if omega0 is not None:
            raise BadInput("omega0: free cooling has no streaming; give --omega0 or --free-cooling, not both")
        return 0.0
    omega0 = default_omega0(alpha, dim) if omega0 is None else _validate.real("omega0", omega0, 0.0)
    _check_elastic_streaming(alpha, omega0)
    return omega0


def box_temperature(alpha: float, dim: int, omega0: float) -> float:
    """The temperature a box run is expected to hold, for the box's default cell size and time step: T_st =
    2 (omega0 / zeta0_Sonine)^2 of the steady representation (Eq. 10), else the initial 1/2."""
    zeta = float(theory.zeta0(alpha, dim))
    return 2 * (omega0 / zeta) ** 2 if omega0 > 0 and zeta > 0 else 0.5


def box_gas(
    scene: Scene,
    alpha: float,
    *,
    time: float,
    omega0: float | None = None,
    free_cooling: bool = False,
    seed: int = 0,
    transient: float | None = None,
    lags: int = BOX_LAGS,
    fields_every: float | None = None,
    progress: bool = True,
    **run_options,
) -> tuple[BoxResult, box_fields.FieldSeries | None]:
    """The gas in a box (``scene.box``): the steady representation (omega0 = zeta0_Sonine / 2 unless given; 0 at
    alpha = 1, the elastic gas) or free cooling, from a Maxwellian at T(0) = 1/2 with uniform positions.

    Returns the ``BoxResult`` (temperature, collision rate against beta <|g|>, cells, modes, discretisation;
    ``jaxdsmc.box_fields``) and, with ``fields_every``, the fields on the cell grid at the times ``fields_every``,
    2 ``fields_every``, ... before ``time`` and at the end (else None). Averages and correlations use the window
    [transient, time]; the default transient is max(10, 5/omega0), at most half the run. ``run_options`` go to
    ``simulate``. A quantity the run cannot give is None, with the reason in "warnings"."""
    if not isinstance(scene, Scene) or scene.box is None:
        raise BadInput(f"scene: box_gas needs a box scene (Scene(box=Box(...))), got {scene!r:.80}")
    alpha = _validate.real("alpha", alpha, 0.0, 1.0)
    omega0 = box_omega0(alpha, scene.dim, omega0, free_cooling)
    time = _validate.real("time", time, 0.0, lo_open=True)
    if transient is None:
        transient = min(max(10.0, 5.0 / omega0) if omega0 > 0 else 10.0, time / 2)
    transient = _validate.real("transient", transient, 0.0, time, hi_open=True)
    lags = _validate.integer("lags", lags, 1, 10**5)
    if fields_every is not None:
        fields_every = _validate.real("fields_every", fields_every, 0.0, lo_open=True)
    scene = scene.replace(streaming=not free_cooling, observables=(StationaryAverages(), Modes(lags=lags)))
    box = scene.box
    series = None if fields_every is None else box_fields.FieldSeries(box.sides, box.cells, [], [])

    def snapshot(run: Run) -> bool:
        series.add(run.states.time, run.states.positions, run.states.velocities)
        return False

    monitored = {} if series is None or fields_every >= time else {"monitor": snapshot, "monitor_every": fields_every}
    params = Params(alpha=alpha, omega0=omega0)
    run = simulate(
        scene, params, time=time, seed=seed, window=(transient, time), progress=progress, **monitored, **run_options
    )
    s = run.states
    if series is not None:
        series.add(s.time, s.positions, s.velocities)
    warnings = _run_warnings(run)
    if series is not None and run.resumed_at is not None:
        warnings.append(f"resumed at t = {run.resumed_at:g}: the fields file holds no fields from before then")
    st = _measured(warnings, "T, a2, zeta0 and the collision rate", analysis.stationary, run)
    n, d = scene.particles, scene.dim
    final = np.asarray(s.energy, np.float64) / (n * d)
    with np.errstate(invalid="ignore", divide="ignore"):
        if st is None:
            t_rep = rate_rep = np.full(scene.replicas, np.nan)
        else:
            blocks, _ = analysis.stationary_blocks(run)
            t_rep = analysis.per_replica_ratio(blocks.temperature, blocks.duration)[0]
            rate_rep = analysis.per_replica_ratio(blocks.collisions, blocks.duration)[0]
        ratio = analysis.mean_sem(rate_rep / maxwell_collision_rate(t_rep, d))
    t_mean = math.nan if st is None else float(st.temperature[0][0])
    corr = modes.correlations(run)
    empty = np.flatnonzero(np.any(corr.pairs == 0, axis=0))
    if empty.size:
        warnings.append(
            f"the correlations at lags from t = {corr.lag_times[empty[0]]:g} on have no sample pairs in the window "
            f"[{transient:g}, {run.time:g}] (fewer lags or a longer run give them): they are null"
        )
    elastic = alpha == 1.0 and omega0 == 0.0
    if not elastic:
        warnings.append(
            "alpha < 1: the modes of the cooling gas are not the simple decays of the elastic hydrodynamics, so "
            "their eta* and kappa* are null (the fitted rates are of the normalised autocorrelations as they are)"
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        axes, said = box_fields.axis_modes(corr, box.sides, d, n, t_rep, t_mean, elastic)
    warnings += said
    disc = box_fields.discretisation(box, d, n, t_mean, float(np.mean(final)))
    warnings += box_fields.coarse_warnings(disc)
    out = {k: v for k, v in _common(run).items() if k not in ("pairs_per_step", "steps_per_fold")}
    eta_ce, kappa_ce = box_fields.CHAPMAN_ENSKOG[d]
    out.update(
        {
            **_hcs_averages(st, alpha, d),
            "free_cooling": free_cooling,
            "omega0": omega0,
            "sides": list(box.sides),
            "cells": list(box.cells),
            "dt": box.dt,
            "steps_per_sample": box.sample_steps,
            "rounds_per_step": float(np.sum(s.rounds) / max(int(np.sum(s.steps)), 1)),
            "transient": transient,
            "lags": lags,
            "temperature": None if st is None else _num(st.temperature[0]),
            "temperature_err": None if st is None else _num(st.temperature[1]),
            "temperature_final": _num(np.mean(final)),
            "collision_rate": None if st is None else _num(st.collision_rate[0]),
            "collision_rate_err": None if st is None else _num(st.collision_rate[1]),
            "collision_rate_boltzmann": _num(maxwell_collision_rate(t_mean, d)),
            "collision_rate_ratio": _num(ratio[0]),
            "collision_rate_ratio_err": _num(ratio[1]),
            "cell_statistics": box_fields.cell_statistics(s.positions, box.sides, box.cells),
            "discretisation": disc,
            "lag_times": corr.lag_times.tolist(),
            "modes": axes,
            "eta_star_chapman_enskog": eta_ce,
            "kappa_star_chapman_enskog": kappa_ce,
            "fields_file": None,
            "fields_times": [] if series is None else [float(t[0]) for t in series.times],
            "warnings": warnings,
        }
    )
    return BoxResult.build(out), series

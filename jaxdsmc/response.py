"""The Navier-Stokes shear viscosity by response: switch on a small shear in a stationary gas and measure
its stress (docs/shear.md, "Navier-Stokes viscosity by response").

The gas is the steady representation of the homogeneous cooling state (streaming rate omega0, Eq. 14 of the
seed paper). From the time t_on a shear rate a_st(t) = a0 exp(omega0 (t - t_on)) acts, which is a constant
shear rate in the cooling frame (``Scene(shear="cooling")``). Linear response gives exactly
-P_xy(t) / a_st(t) = Integral_0^(t - t_on) K(u) exp(-omega0 u) du, the running integral of Eq. (9) of the
seed paper with its exp(-omega0 t) weight, K the response function of the N-particle dynamics with
K(0) = T per particle. So eta*(t) = -P_xy*(t) / a*(t) rises to eta* once the kinetic transient has
passed (the tail falls as exp(-(lambda_eta + omega0) t)), with corrections c a*^2 from the shear itself:
several amplitudes and the fit eta*(a*) = eta* + c a*^2 give the a* -> 0 limit. ``thermostat=True`` keeps
a_st constant instead (``Scene(shear="constant")``): the gas heated by the anti-drag thermostat, whose
response is the unweighted integral of K (first Sonine 1 / (nu_eta* - zeta*), with the decay rate
lambda_eta = nu0 (nu_eta* - zeta*) of ``theory.shear_decay_rate``). At alpha = 1 (omega0 = 0) both are
the Chapman-Enskog viscosity.

Every amplitude runs beside an unsheared twin on common random numbers (``simulate(...,
common_random_numbers=True)``): the "subtraction" estimator subtracts the twin's P_xy replica by replica,
which removes the equilibrium stress fluctuations the two trajectories share; "plain" does not use the twin.
Errors come from the scatter between replicas; the fit is generalised least squares with the covariance of
the amplitudes' estimates (correlated through the common random numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import numpy as np

from jaxdsmc import _validate, experiments, theory
from jaxdsmc.analysis import mean_sem, observable
from jaxdsmc.defaults import AMPLITUDES, ESTIMATOR, ESTIMATORS, MAX_AMPLITUDE, MAX_BATCHES  # noqa: F401 (re-exported)
from jaxdsmc.results import NavierStokesResult
from jaxdsmc.rng import sub_seed
from jaxdsmc.runner import simulate
from jaxdsmc.scene import Params, Scene
from jaxdsmc.shear import StressAverages, _finite
from jaxdsmc.state import pytree

#: The plateau starts where the missing tail of the response, exp(-rate t), is below this fraction.
TAIL = 1e-3
#: The fewest replicas per batch: the fit's covariance of the default 3 amplitudes needs 6.
MIN_REPLICAS = 6
#: The initial slope is fitted over this many decay times 1 / (lambda_eta + omega0) after the switch-on.
SLOPE_WINDOW = 0.3
#: Points of the running response eta*(t) in the JSON ("running").
RUNNING = 60
#: Blocks per unit of time of the stress series (the initial slope needs the first fraction of 1/rate; a step
#: lasts about 0.1 / (beta g_max), so some blocks stay empty).
BLOCKS_PER_TIME = 100


def _settle_time(omega0: float) -> float:
    """Time before the switch-on: the steady representation relaxes its temperature at the rate omega0
    (docs/physics.md, "Steady representation"); five relaxation times, at most 50, none at alpha = 1."""
    return 0.0 if omega0 == 0 else min(5.0 / omega0, 50.0)


@dataclass(frozen=True)
class Protocol:
    """The times of a shear-response run (``protocol``): omega0, the switch-on time, the plateau's delay after
    it, the window's end, and the decay rate of the response's tail."""

    omega0: float
    switch_on: float
    plateau: float
    end: float
    rate: float


@dataclass(frozen=True)
class Fit:
    """The generalised least-squares fit eta*(a*) = eta_star + c a*^2 (``_gls``): the parameters, their
    standard errors, chi2 and its degrees of freedom."""

    eta_star: float
    eta_star_err: float
    c: float
    c_err: float
    chi2: float
    dof: int
    replicas: int

    def batches_worth(self, batches: int) -> float:
        """How many batches' worth of information the fit of ``batches`` batches holds: its error^2 is that of
        the means with the true covariance times the Hartlap factor (r - 1) / (r - k - 2) of its r replicas and k
        amplitudes (``_gls``), 1.36 at one batch of 16 replicas and 3 amplitudes, so a target's batches follow
        from the first batch's error (``experiments.pilot_length``) in these units, not in batches."""
        k = self.dof + 2
        return batches * (self.replicas - k - 2) / (self.replicas - 1) if self.replicas > k + 2 else 0.0


@pytree
class ReplicaEstimates:
    """Per replica and sheared point, (R, k) arrays (``_replica_estimates``): eta* over the plateau by the
    plain and the subtraction estimator, the weighted a*^2 there, the initial slope in units of T and, (R, k,
    RUNNING), the running response."""

    plain: np.ndarray
    subtraction: np.ndarray
    a2: np.ndarray
    slope: np.ndarray
    running: np.ndarray


def protocol(alpha: float, dim: int, *, omega0: float | None = None, thermostat: bool = False) -> Protocol:
    """The times of the protocol (the steady temperature is about 1/2 at the default omega0, Eq. 10):
    switch_on, the plateau start after it (the tail exp(-rate t) below ``TAIL``, rate = lambda_eta + omega0,
    or lambda_eta with the thermostat; ``theory.shear_decay_rate``) and the window end (a plateau twice as
    long as the transient)."""
    omega0 = experiments.default_omega0(alpha, dim) if omega0 is None else omega0
    rate = float(theory.shear_decay_rate(alpha, dim)) + (0.0 if thermostat else omega0)
    t_on = _settle_time(omega0)
    plateau = math.log(1 / TAIL) / rate
    return Protocol(omega0=omega0, switch_on=t_on, plateau=plateau, end=t_on + 3 * plateau, rate=rate)


def check_amplitudes(amplitudes) -> tuple[float, ...]:
    """The amplitudes (nominal a*), sorted: at least two different values, each in (0, ``MAX_AMPLITUDE``]."""
    values = tuple(
        _validate.real("amplitudes", a, 0.0, MAX_AMPLITUDE, lo_open=True) for a in np.atleast_1d(amplitudes).tolist()
    )
    if len(values) < 2 or len(set(values)) != len(values):
        raise _validate.BadInput(f"amplitudes: at least 2 different values in (0, {MAX_AMPLITUDE}], got {values}")
    return tuple(sorted(values))


def _gls(x2: np.ndarray, y: np.ndarray) -> Fit:
    """Fit y = eta + c x2 to the replica rows ``y`` (R, k) by generalised least squares with the covariance of
    the means; chi2 with k - 2 degrees of freedom. Needs R >= k + 3."""
    r, k = y.shape
    mean = y.mean(0)
    cov = np.cov(y, rowvar=False, ddof=1) / r
    design = np.stack([np.ones(k), x2], axis=1)
    # the inverse of an estimated covariance is biased high by (r - 1) / (r - k - 2) (Hartlap, Simon and
    # Schneider, A&A 464, 399 (2007)): unbiased, the error bars cover as they should at few replicas
    inv = (r - k - 2) / (r - 1) * np.linalg.inv(cov)
    fisher = design.T @ inv @ design
    beta_cov = np.linalg.inv(fisher)
    beta = beta_cov @ design.T @ inv @ mean
    resid = mean - design @ beta
    return Fit(
        eta_star=float(beta[0]),
        eta_star_err=float(math.sqrt(beta_cov[0, 0])),
        c=float(beta[1]),
        c_err=float(math.sqrt(beta_cov[1, 1])),
        chi2=float(resid @ inv @ resid),
        dof=k - 2,
        replicas=r,
    )


def _replica_estimates(run, a0, window, slope_end) -> ReplicaEstimates:
    """Per replica, (R, k) arrays over the sheared points: eta* over the plateau by both estimators, the
    weighted a*^2 there, the initial slope of the subtracted response in units of T and the running response.

    eta*(t) = R(t) nu0(T) / T with R = -P_xy / a_st; its noise falls as 1 / a_st, so the plateau's blocks are
    weighted by a_st^2 (inverse variance), and a*^2 is averaged with the same weights for the fit."""
    acc = observable(run, StressAverages).blocks
    with np.errstate(invalid="ignore", divide="ignore"):  # empty blocks and groups give NaN, reported as null
        return _estimates(run, acc, a0, window, slope_end)


def _estimates(run, acc, a0, window, slope_end) -> ReplicaEstimates:
    dur = acc.duration
    full = dur > 0  # a block shorter than a step may be empty
    safe = np.where(full, dur, 1.0)
    temp = acc.temperature / safe
    nu = theory.nu0(run.scene.dim) * np.sqrt(2 * np.where(full, temp, 1.0))
    conv = nu / np.where(full, temp, 1.0)  # eta* = R nu0(T) / T, per particle
    since = acc.lag / safe
    start = float(run.window[0][0])
    plateau = full & (since + start >= window[0])
    out = {"plain": [], "subtraction": [], "a2": [], "slope": [], "running": []}
    groups = np.minimum((since * RUNNING / (float(run.window[1][0]) - start)).astype(int), RUNNING - 1)
    twin = acc.response[0] / safe[0]
    for k, amplitude in enumerate(a0, start=1):
        resp, rate = acc.response[k] / safe[k] / amplitude, acc.rate[k] / safe[k]
        weight = np.where(plateau[k], dur[k] * rate**2, 0.0)
        total = weight.sum(-1)
        out["plain"].append((weight * -resp * conv[k]).sum(-1) / total)
        out["subtraction"].append((weight * -(resp - twin / amplitude) * conv[k]).sum(-1) / total)
        out["a2"].append((weight * (rate / nu[k]) ** 2).sum(-1) / total)
        # the initial slope: each block's mean of K0 t + c t^2 over its actual span, in units of T
        early = full[k] & (since[k] > 0) & (since[k] + start <= slope_end)
        y = -(resp - twin / amplitude) / np.where(full[k], temp[k], 1.0)
        slopes = []
        for i in range(y.shape[0]):
            sel = early[i]
            design = np.stack([since[k][i, sel], acc.lag2[k][i, sel] / dur[k][i, sel]], axis=1)
            # fewer than two early blocks (a run too small to resolve the start): no slope, null in the JSON
            slopes.append(np.linalg.lstsq(design, y[i, sel], rcond=None)[0][0] if sel.sum() >= 2 else np.nan)
        out["slope"].append(np.array(slopes))
        # eta*(t) = R(t) nu0(T) / T in RUNNING groups of blocks since the switch-on (the running response),
        # twin subtracted: early on, where a_st is small, the twin still shares the sheared gas's noise
        onehot = groups[k][..., None] == np.arange(RUNNING)  # (R, blocks, RUNNING)
        g_dur = np.einsum("rbg,rb->rg", onehot, dur[k])
        g_temp = np.einsum("rbg,rb->rg", onehot, acc.temperature[k]) / g_dur
        g_resp = -np.einsum("rbg,rb->rg", onehot, acc.response[k] - acc.response[0]) / g_dur / amplitude
        out["running"].append(g_resp * theory.nu0(run.scene.dim) * np.sqrt(2 * g_temp) / g_temp)
    return ReplicaEstimates(**{key: np.stack(v, axis=1) for key, v in out.items()})


def _running(series: np.ndarray, length: float) -> dict:
    """The running response eta*(t) = -P_xy* / a* of every amplitude (subtraction estimator), mean and error
    over the replicas, at the centres of ``RUNNING`` equal intervals of the time since the switch-on."""
    with np.errstate(invalid="ignore"):
        m, e = mean_sem(series)
    t = (np.arange(RUNNING) + 0.5) * length / RUNNING
    return {"t": t.tolist(), "eta_star": m.tolist(), "eta_star_err": e.tolist()}


@dataclass(frozen=True)
class Batches:
    """What ``run_batches`` ran: the last run, the fit of all batches, the batches run, and over all of them
    the wall and compile times and the collisions and candidates."""

    last: object
    fit: Fit
    count: int
    wall: float
    compile_time: float
    collisions: float
    candidates: float


def run_batches(
    scene, params, *, time, seed, window, progress, max_batches, target_error, estimate, run_options, **simulate_options
) -> Batches:
    """Batches of ``scene.replicas`` replicas with the seeds ``sub_seed(seed, k)``, each fitted with all before it
    by ``estimate(run) -> Fit``, as many as the first fit's relative error sets for ``target_error``
    (``experiments.stops``, in units of ``Fit.batches_worth``), until a run is interrupted or ``max_batches`` have
    run. A ``checkpoint`` in ``run_options`` is one file per batch,
    PATH.k: a resumed command replays the finished batches from theirs. The response routes' loop (shear,
    ``jaxdsmc.heat``)."""
    checks: list[tuple[float, float]] = []  # (batches' worth, relative error) after each batch
    wall = compile_time = collisions = candidates = 0.0
    checkpoint = run_options.pop("checkpoint", None)
    for batch in range(max_batches):
        here = {} if checkpoint is None else {"checkpoint": f"{checkpoint}.{batch}"}
        run = simulate(
            scene,
            params,
            time=time,
            seed=sub_seed(seed, batch),
            window=window,
            progress=progress,
            **simulate_options,
            **run_options,
            **here,
        )
        wall, compile_time = wall + run.wall_time, compile_time + run.compile_time
        collisions += float(np.sum(run.states.collisions))
        candidates += float(np.sum(run.states.candidates))
        fit = estimate(run)
        worth = fit.batches_worth(batch + 1)
        checks.append((worth, fit.eta_star_err / abs(fit.eta_star) if fit.eta_star else math.inf))
        if run.interrupted or target_error is None or experiments.stops(checks, target_error):
            break
    return Batches(run, fit, batch + 1, wall, compile_time, collisions, candidates)


def navier_stokes(
    scene: Scene,
    alpha: float,
    *,
    amplitudes=AMPLITUDES,
    omega0: float | None = None,
    thermostat: bool = False,
    estimator: str = ESTIMATOR,
    target_error: float | None = None,
    max_batches: int = MAX_BATCHES,
    seed: int = 0,
    progress: bool = True,
    **run_options,
) -> NavierStokesResult:
    """eta* of the cooling gas (or, ``thermostat=True``, of the thermostatted gas) by shear response.

    Each batch runs ``scene.replicas`` replicas of an unsheared twin and of every amplitude (a* at the end of
    the window) on common random numbers; with ``target_error`` further batches (batch k with the seed
    ``rng.sub_seed(seed, k)``, batch 0 with ``seed``: another seed shares no batch) run, as many as the first
    fit's relative error of eta* sets for that (``run_batches``), at most ``max_batches``. Returns a JSON-ready
    dict: eta_star, eta_star_err, the points (a_star, eta_star, err each), the fit and its chi2, the window,
    the initial slope K(0)/T (exactly 1, docs/shear.md) and route = "shear_response". A ``checkpoint`` path
    P in ``run_options`` checkpoints batch b to P.b.
    """
    alpha = _validate.real("alpha", alpha, 0.0, 1.0)
    amps = check_amplitudes(amplitudes)
    estimator = _validate.choice("estimator", estimator, ESTIMATORS)
    if omega0 is not None:
        omega0 = _validate.real("omega0", omega0, 0.0)
        experiments._check_steady(alpha, omega0)
    if target_error is not None:
        target_error = _validate.real("target_error", target_error, 0.0, 1.0, lo_open=True)
    max_batches = _validate.integer("max_batches", max_batches, 1)
    if scene.replicas < max(len(amps) + 3, MIN_REPLICAS):
        raise _validate.BadInput(
            f"replicas: the fit's covariance of {len(amps)} amplitudes needs at least {len(amps) + 3} replicas, "
            f"got {scene.replicas}"
        )
    times = protocol(alpha, scene.dim, omega0=omega0, thermostat=thermostat)
    w, t_on, end = times.omega0, times.switch_on, times.end
    window = (t_on + times.plateau, end)
    # the default omega0 makes T_st about 1/2, v0_st about 1 (Eq. 10); the growth exp(omega0 (end - t_on))
    # takes a* to its amplitude at the end of the window
    t_st = 0.5 if w == 0 else 2 * w * w / float(theory.zeta0(alpha, scene.dim)) ** 2
    growth = 1.0 if thermostat else math.exp(w * (end - t_on))
    a0 = [a * theory.nu0(scene.dim) * math.sqrt(2 * t_st) / growth for a in amps]
    params = Params(alpha=alpha, omega0=w, shear=np.array([0.0, *a0]), shear_start=t_on)
    blocks = max(int(round(BLOCKS_PER_TIME * (end - t_on))), 10)
    sheared = scene.replace(
        streaming=w > 0, shear="constant" if thermostat else "cooling", observables=(StressAverages(blocks),)
    )
    slope_end = t_on + SLOPE_WINDOW / times.rate
    rows: list[ReplicaEstimates] = []

    def estimate(run):
        rows.append(_replica_estimates(run, a0, window, slope_end))
        data = jax.tree.map(lambda *batch: np.concatenate(batch), *rows)
        return _gls(data.a2.mean(0), getattr(data, estimator))

    done = run_batches(
        sheared,
        params,
        time=end,
        seed=seed,
        window=(t_on, end),
        progress=progress,
        max_batches=max_batches,
        target_error=target_error,
        estimate=estimate,
        run_options=run_options,
        common_random_numbers=True,
    )
    data = jax.tree.map(lambda *batch: np.concatenate(batch), *rows)
    fit, batches, last = done.fit, done.count, done.last
    a2 = data.a2.mean(0)
    points = []
    for j, a in enumerate(amps):
        m, e = mean_sem(getattr(data, estimator)[:, j])
        points.append({"a_star_nominal": a, "a_star": math.sqrt(a2[j]), "eta_star": float(m), "eta_star_err": float(e)})
    other = "plain" if estimator == "subtraction" else "subtraction"
    other_fit = _gls(a2, getattr(data, other))
    slope, slope_err = mean_sem(data.slope.mean(1))
    out = experiments._common(last)
    out.update(
        {
            "route": "shear_response",
            "gas": "thermostatted" if thermostat else "cooling",
            "estimator": estimator,
            "omega0": w,
            "batches": batches,
            "max_batches": max_batches,
            "target_error": target_error,
            "replicas_total": int(getattr(data, estimator).shape[0]),
            "seed": seed,
            "seeds": [sub_seed(seed, b) for b in range(batches)],
            "wall_time_s": done.wall,
            "compile_time_s": done.compile_time,
            "collisions_total": done.collisions,
            "acceptance": done.collisions / max(done.candidates, 1.0),  # over all batches
            "eta_star": _finite(fit.eta_star),
            "eta_star_err": _finite(fit.eta_star_err),
            "fit": {
                "model": "eta*(a*) = eta_star + c a*^2, a*^2 averaged over the plateau with the weights a_st^2",
                "c": _finite(fit.c),
                "c_err": _finite(fit.c_err),
                "chi2": _finite(fit.chi2),
                "dof": fit.dof,
            },
            "points": points,
            f"eta_star_{estimator}": _finite(fit.eta_star),
            f"eta_star_{estimator}_err": _finite(fit.eta_star_err),
            f"eta_star_{other}": _finite(other_fit.eta_star),
            f"eta_star_{other}_err": _finite(other_fit.eta_star_err),
            "window": {"switch_on": t_on, "start": window[0], "end": window[1]},
            "initial_slope": {"value": _finite(slope), "err": _finite(slope_err), "exact": 1.0},
            "running": _running(data.running, end - t_on),
            # the thermostatted gas: the unweighted integral of an exponential at lambda_eta = nu0 (nu_eta* - zeta*)
            "eta_star_sonine": float(theory.eta_star(alpha, scene.dim))
            if not thermostat
            else float(1 / (theory.nu_eta_star(alpha, scene.dim) - theory.zeta_star(alpha, scene.dim))),
            "warnings": experiments._run_warnings(last),
        }
    )
    error = _finite(fit.eta_star_err / abs(fit.eta_star)) if fit.eta_star else None
    end = experiments.stopped_where(
        f"after {batches} batch(es)",
        interrupted=last.interrupted,
        capped=batches >= max_batches,
        cap=f"after the cap of {batches} batch(es)",
    )
    outcome, missed = experiments.target_outcome(target_error, None if error is None else {"eta_star": error}, end)
    out |= outcome
    out["warnings"] += missed
    if fit.dof > 0 and fit.chi2 > 3 * fit.dof + 3 * math.sqrt(2 * fit.dof):
        out["warnings"].append(
            f"the fit eta* + c a*^2 has chi2 = {fit.chi2:.3g} for {fit.dof} degrees of freedom: "
            "smaller amplitudes are needed"
        )
    return NavierStokesResult.build(out)

"""The heat-flux response route: a homogeneous force that makes a heat flux without gradients, and its
linear-response coefficient (docs/heat_response.md; J. M. Montanero, A. Santos and V. Garzo, Physica A 376, 75
(2007), arXiv cond-mat/0604078).

A scene with ``heat_force`` (``jaxdsmc.dynamics.heat_kick``) feels, in the steady representation of the
homogeneous cooling state, dV/dt = (epsilon / 2) (<V V_x> - V_x V) besides the streaming omega0 V. To linear
order in epsilon its stationary distribution is f0 + epsilon (A - B / 2) with A and B the Chapman-Enskog
functions of the temperature and density gradients (the force mimics grad ln T = epsilon e_x with
grad ln n = -epsilon e_x / 2, which keeps the local cooling rate uniform), so the heat flux per particle is
q_x = -epsilon T kappa0 (kappa* - mu* / 2) / n exactly in linear response: the force measures the modified
conductivity kappa'* = kappa* - mu* / 2, equal to kappa* in the elastic gas.

``HeatFluxAverages`` integrates q_x = sum_i |V_i|^2 V_x,i / (2 N), T and the force's work exactly in time;
``heat_response`` runs several amplitudes and fits kappa'*(epsilon) = kappa'* + c epsilon^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import jax
import jax.numpy as jnp
import numpy as np

from jaxdsmc import _validate, dynamics, experiments, theory
from jaxdsmc.analysis import mean_sem, number, observable
from jaxdsmc.defaults import HEAT_AMPLITUDES, MAX_BATCHES, MAX_HEAT_AMPLITUDE
from jaxdsmc.observables import add_in_block, window_block
from jaxdsmc.response import _gls, run_batches
from jaxdsmc.results import HeatResult
from jaxdsmc.rng import sub_seed
from jaxdsmc.scene import Params, Scene
from jaxdsmc.state import pytree

F64 = jnp.float64

#: Time after the start (from a Maxwellian at T = 1/2) before averaging: the flux builds up within a few
#: collision times; the temperature of the steady representation relaxes at the rate omega0 (two relaxation
#: times, at most 30, are added at alpha < 1).
FLUX_SETTLE = 10.0
#: The averaging window's length.
WINDOW = 40.0
#: At alpha = 1 the force heats the gas (its work epsilon^2 kappa T per particle and time is not balanced by
#: cooling): the window ends where 1/sqrt(T) has fallen by at most this at the largest amplitude.
ELASTIC_HEATING = 0.3
#: The fewest replicas per batch (the fit's covariance of the default 3 amplitudes needs 6).
MIN_REPLICAS = 6
#: Blocks of the averaging window per unit of time.
BLOCKS_PER_TIME = 2


@pytree
class HeatFluxBlocks:
    """Per block of the window of ``HeatFluxAverages``, float64 arrays (blocks,): duration, the time integrals
    of q_x and T (per particle), the force's work per particle (booked at the folds), the collisional energy
    loss per particle and the collisions per particle."""

    duration: jax.Array
    flux: jax.Array
    temperature: jax.Array
    work: jax.Array
    loss: jax.Array
    collisions: jax.Array


@pytree
class HeatFluxCarry:
    """The carry of ``HeatFluxAverages``: the window, the stored sum_i |u_i|^2 u_x,i / 2 kept current, the real
    kinetic energy after the last step (the force's work is the fold's change of it) and the blocks."""

    start: jax.Array
    end: jax.Array
    flux: jax.Array
    energy: jax.Array
    blocks: HeatFluxBlocks


def _flux(u: jax.Array) -> jax.Array:
    """|u|^2 u_x / 2 per row (float64 when summed)."""
    return dynamics.squared_norm(u) * u[..., 0] / 2


def _powers(omega0, tau0, tau1, streaming: bool):
    """Integral over [tau0, tau1] of s and of s^2, s = 1 + omega0 tau (1 without streaming): dt = dtau / s, so
    T dt = E s dtau / (N d) and q dt = Q s^2 dtau / N."""
    d1 = tau1 - tau0
    if not streaming:
        return d1, d1
    d2, d3 = tau1**2 - tau0**2, tau1**3 - tau0**3
    return d1 + omega0 * d2 / 2, d1 + omega0 * d2 + omega0 * omega0 * d3 / 3


@dataclass(frozen=True)
class HeatFluxAverages:
    """Time integrals over the window, in ``blocks`` blocks, of the heat flux q_x per particle, of T, and the
    force's work per particle (see the module docstring). Exact in time: between collisions the stored
    velocities are constant and the real ones s u, so the integrals are polynomials in the internal time."""

    blocks: int = 100

    def __post_init__(self):
        _validate.integer("HeatFluxAverages.blocks", self.blocks, 1, 10**6)

    def init(self, scene, state, settings):
        if scene.shear is not None:
            raise _validate.BadInput("HeatFluxAverages: the scene must not shear")
        zeros = jnp.zeros((self.blocks,), F64)
        return HeatFluxCarry(
            start=settings.start,
            end=settings.end,
            flux=dynamics.particle_sum(_flux(state.velocities)),
            energy=state.energy / 2,
            blocks=HeatFluxBlocks(zeros, zeros, zeros, zeros, zeros, zeros),
        )

    def step_rows(self, scene, before, after):
        rows = _flux(after) - _flux(before)  # (2, K)
        return {"heat_flux": (rows[0] + rows[1])[None]}

    def on_step(self, scene, carry, before, after, info, params, pairs):
        block, inside = window_block(info.collision_time, carry.start, carry.end, self.blocks)
        omega0 = jnp.asarray(params.omega0, F64)
        mid = before.tau + info.dtau / 2
        flux_after = carry.flux + pairs.sums["heat_flux"][0]
        s1a, s2a = _powers(omega0, before.tau, mid, scene.streaming)
        s1b, s2b = _powers(omega0, mid, after.tau, scene.streaming)
        n, d = scene.particles, scene.dim
        s_mid = 1 + omega0 * mid if scene.streaming else 1.0
        s_end = 1 + omega0 * after.tau if scene.streaming else 1.0
        add = add_in_block(block, inside)
        b = carry.blocks
        blocks = replace(
            b,
            duration=add(b.duration, info.dt),
            flux=add(b.flux, (carry.flux * s2a + flux_after * s2b) / n),
            temperature=add(b.temperature, (before.energy * s1a + after.energy * s1b) / (n * d)),
            loss=add(b.loss, info.energy_loss * s_mid * s_mid / n),
            collisions=add(b.collisions, 2.0 * info.accepted / n),
        )
        return replace(carry, flux=flux_after, energy=s_end * s_end * after.energy / 2, blocks=blocks)

    def on_fold(self, scene, carry, state, params):
        # the fold's change of the real kinetic energy: the force's work (and the round-off of the centre of mass)
        block, inside = window_block(state.fold_time, carry.start, carry.end, self.blocks)
        work = (state.energy / 2 - carry.energy) / scene.particles
        blocks = replace(carry.blocks, work=add_in_block(block, inside)(carry.blocks.work, work))
        return replace(
            carry, flux=dynamics.particle_sum(_flux(state.velocities)), energy=state.energy / 2, blocks=blocks
        )


def kappa0_per_particle(temperature, dim: int):
    """kappa0 / n = d (d + 2) eta0 / (2 (d - 1) n) with eta0 / n = T / nu0(T) (mass 1, l = 1; docs/physics.md)."""
    t = np.asarray(temperature, np.float64)
    return dim * (dim + 2) / (2 * (dim - 1)) * t / (theory.nu0(dim) * np.sqrt(2 * t))


@dataclass(frozen=True)
class HeatProtocol:
    """The times of a heat-response run: omega0, the window's start and end."""

    omega0: float
    start: float
    end: float


def protocol(alpha: float, dim: int, amplitudes, *, omega0: float | None = None) -> HeatProtocol:
    """The window: from ``FLUX_SETTLE`` (plus two temperature relaxation times 2 / omega0, at most 30, at
    alpha < 1) for ``WINDOW``; at alpha = 1 it ends where the heating by the largest amplitude has lowered
    1 / sqrt(T) by ``ELASTIC_HEATING`` (docs/heat_response.md), refused if that leaves less than the settle time."""
    w = experiments.default_omega0(alpha, dim) if omega0 is None else omega0
    start = FLUX_SETTLE + (0.0 if w == 0 else min(2.0 / w, 30.0))
    end = start + WINDOW
    if alpha == 1.0:
        # d(1/sqrt(T))/dt = -(d + 2) eps^2 kappa* / (2 (d - 1) sqrt(2) nu0), kappa* about 1
        rate = (dim + 2) * max(abs(a) for a in amplitudes) ** 2 / (2 * (dim - 1) * math.sqrt(2) * theory.nu0(dim))
        end = min(end, ELASTIC_HEATING / rate)
        if end < 2 * start:
            top = math.sqrt((dim + 2) / (2 * (dim - 1) * math.sqrt(2) * theory.nu0(dim)) * 2 * start / ELASTIC_HEATING)
            raise _validate.BadInput(
                f"amplitudes: at alpha = 1 the force heats the gas; amplitudes up to {1 / top:.3g} leave a window "
                f"(docs/heat_response.md), got {max(abs(a) for a in amplitudes):g}"
            )
    return HeatProtocol(omega0=w, start=start, end=end)


def check_amplitudes(amplitudes) -> tuple[float, ...]:
    """The amplitudes epsilon, sorted: at least two different values, each in (0, ``MAX_HEAT_AMPLITUDE``]."""
    values = tuple(
        _validate.real("amplitudes", a, 0.0, MAX_HEAT_AMPLITUDE, lo_open=True)
        for a in np.atleast_1d(np.asarray(amplitudes, dtype=object)).tolist()
    )
    if len(values) < 2 or len(set(values)) != len(values):
        raise _validate.BadInput(f"amplitudes: at least 2 different values in (0, {MAX_HEAT_AMPLITUDE}], got {values}")
    return tuple(sorted(values))


def replica_estimates(acc: HeatFluxBlocks, amplitudes, dim: int) -> dict[str, np.ndarray]:
    """Per replica and point, (points, R) arrays: kappa'*(epsilon) = -q_x / (epsilon T kappa0(T) / n) over the
    window, each block reduced with its own T (the elastic gas heats) and weighted by its collisions; the mean
    T; the force's power per particle over the window and -epsilon <q_x> (equal in continuous time)."""
    full = acc.duration > 0
    safe = np.where(full, acc.duration, 1.0)
    temp = np.where(full, acc.temperature / safe, 1.0)
    flux = acc.flux / safe
    eps = np.asarray(amplitudes, np.float64)[:, None, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        block_kappa = np.where(full, -flux / (eps * temp * kappa0_per_particle(temp, dim)), 0.0)
        weight = np.where(full, acc.collisions, 0.0)
        kappa = (weight * block_kappa).sum(-1) / weight.sum(-1)
        total = acc.duration.sum(-1)
        return {
            "kappa": kappa,
            "temperature": acc.temperature.sum(-1) / total,
            "power": acc.work.sum(-1) / total,
            "flux_power": -eps[..., 0] * acc.flux.sum(-1) / total,
        }


def heat_response(
    scene: Scene,
    alpha: float,
    *,
    amplitudes=HEAT_AMPLITUDES,
    omega0: float | None = None,
    g_c: float = 1.0,
    target_error: float | None = None,
    max_batches: int = MAX_BATCHES,
    seed: int = 0,
    progress: bool = True,
    **run_options,
) -> HeatResult:
    """kappa'* = kappa* - mu*/2 of the cooling gas (kappa* at alpha = 1) by the heat-flux force's response.

    Each batch runs ``scene.replicas`` replicas of every amplitude; with ``target_error`` further batches
    (batch k with the seed ``rng.sub_seed(seed, k)``) run, as many as the first fit's relative error of kappa'* sets
    for that (``response.run_batches``), at most ``max_batches``. route = "force_response"."""
    alpha = _validate.real("alpha", alpha, 0.0, 1.0)
    amps = check_amplitudes(amplitudes)
    if omega0 is not None:
        omega0 = _validate.real("omega0", omega0, 0.0)
        experiments._check_steady(alpha, omega0)
    if target_error is not None:
        target_error = _validate.real("target_error", target_error, 0.0, 1.0, lo_open=True)
    max_batches = _validate.integer("max_batches", max_batches, 1)
    need = max(len(amps) + 3, MIN_REPLICAS)
    if scene.replicas < need:
        raise _validate.BadInput(
            f"replicas: the fit's covariance of {len(amps)} amplitudes needs at least {need} replicas, "
            f"got {scene.replicas}"
        )
    if not scene.restitution.steady:
        raise _validate.BadInput(
            f"law: the heat-flux force is derived for the steady representation, which the {scene.restitution.name} "
            "law has not (docs/heat_response.md)"
        )
    times = protocol(alpha, scene.dim, amps, omega0=omega0)
    w = times.omega0
    params = Params(alpha=alpha, omega0=w, g_c=g_c, heat=np.asarray(amps))
    blocks = max(int(round(BLOCKS_PER_TIME * (times.end - times.start))), 10)
    forced = scene.replace(streaming=w > 0, heat_force=True, observables=(HeatFluxAverages(blocks),))
    rows: list[dict] = []

    def estimate(run):
        rows.append(replica_estimates(observable(run, HeatFluxAverages).blocks, amps, scene.dim))
        return _fit(amps, np.concatenate([r["kappa"] for r in rows], axis=1))

    done = run_batches(
        forced,
        params,
        time=times.end,
        seed=seed,
        window=(times.start, times.end),
        progress=progress,
        max_batches=max_batches,
        target_error=target_error,
        estimate=estimate,
        run_options=run_options,
    )
    data = {k: np.concatenate([r[k] for r in rows], axis=1) for k in rows[0]}
    return _result(scene, alpha, amps, times, data, done, target_error, max_batches, seed)


def _fit(amps, kappa: np.ndarray):
    """The generalised least-squares fit kappa'*(epsilon) = kappa'* + c epsilon^2 (``response._gls``) of the
    (points, R) estimates; NaN values (a replica without flux) make a NaN fit, reported as null."""
    with np.errstate(invalid="ignore", divide="ignore"):
        try:
            return _gls(np.asarray(amps) ** 2, kappa.T)
        except np.linalg.LinAlgError:
            return _nan_fit()


def _nan_fit():
    from jaxdsmc.response import Fit

    nan = float("nan")
    return Fit(eta_star=nan, eta_star_err=nan, c=nan, c_err=nan, chi2=nan, dof=0, replicas=0)


def _result(scene, alpha, amps, times, data, done, target_error, max_batches, seed) -> HeatResult:
    run, fit, batches = done.last, done.fit, done.count
    out = experiments._common(run)
    points = []
    with np.errstate(invalid="ignore"):
        for j, a in enumerate(amps):
            m, e = mean_sem(data["kappa"][j])
            t, te = mean_sem(data["temperature"][j])
            p, pe = mean_sem(data["power"][j])
            fp, fpe = mean_sem(data["flux_power"][j])
            points.append(
                {
                    "epsilon": a,
                    "kappa_prime_star": number(m),
                    "kappa_prime_star_err": number(e),
                    "temperature": number(t),
                    "temperature_err": number(te),
                    "force_power": number(p),
                    "force_power_err": number(pe),
                    "flux_power": number(fp),
                    "flux_power_err": number(fpe),
                }
            )
    kp, kpe = number(fit.eta_star), number(fit.eta_star_err)
    warnings = experiments._run_warnings(run)
    if kp is None:
        warnings.append(
            "kappa'* could not be measured: the replicas' fluxes give no fit (N = 2 carries no heat flux; "
            "more particles or replicas)"
        )
    if alpha < 1.0:
        warnings.append(
            "the force measures kappa'* = kappa* - mu*/2 (docs/heat_response.md); kappa* and mu* apart are null"
        )
    son = {
        k: float(theory.kappa_star(alpha, scene.dim, k) - theory.mu_star(alpha, scene.dim, k) / 2)
        for k in ("standard", "modified")
    }
    out.update(
        {
            "route": "force_response",
            "law": scene.restitution.name,
            "omega0": times.omega0,
            "batches": batches,
            "max_batches": max_batches,
            "target_error": target_error,
            "replicas_total": int(data["kappa"].shape[1]),
            "seed": seed,
            "seeds": [sub_seed(seed, b) for b in range(batches)],
            "wall_time_s": done.wall,
            "compile_time_s": done.compile_time,
            "collisions_total": done.collisions,
            "acceptance": done.collisions / max(done.candidates, 1.0),
            "kappa_prime_star": kp,
            "kappa_prime_star_err": kpe,
            "kappa_star": kp if alpha == 1.0 else None,
            "kappa_star_err": kpe if alpha == 1.0 else None,
            "mu_star": 0.0 if alpha == 1.0 else None,
            "fit": {
                "model": "kappa'*(epsilon) = kappa_prime_star + c epsilon^2",
                "c": number(fit.c),
                "c_err": number(fit.c_err),
                "chi2": number(fit.chi2),
                "dof": fit.dof,
            },
            "points": points,
            "window": {"start": times.start, "end": times.end},
            "kappa_prime_star_sonine": son["standard"],
            "kappa_prime_star_modified_sonine": son["modified"],
        }
    )
    error = number(fit.eta_star_err / abs(fit.eta_star)) if fit.eta_star else None
    where = experiments.stopped_where(
        f"after {batches} batch(es)",
        interrupted=run.interrupted,
        capped=batches >= max_batches,
        cap=f"after the cap of {batches} batch(es)",
    )
    outcome, missed = experiments.target_outcome(target_error, None if error is None else {"kappa'*": error}, where)
    out |= outcome
    warnings += missed
    if fit.dof > 0 and math.isfinite(fit.chi2) and fit.chi2 > 3 * fit.dof + 3 * math.sqrt(2 * fit.dof):
        warnings.append(
            f"the fit kappa'* + c epsilon^2 has chi2 = {fit.chi2:.3g} for {fit.dof} degrees of freedom: "
            "smaller amplitudes are needed"
        )
    out["warnings"] = warnings
    return HeatResult.build(out)

"""Uniform shear flow: the pressure tensor of a sheared scene, accumulated exactly in time, and its analyses.

A shearing scene (``Scene(shear=...)``, ``jaxdsmc.dynamics``) stores u with the real peculiar velocities
V = s (I - b E) u. ``StressAverages`` keeps the stored second moments Q = sum_i u_i u_i^T current in O(K) per
step (rows computed with the collision physics) and exactly at every fold, and integrates over time, in
blocks of its window, the kinetic pressure tensor per particle P_ab = <V_a V_b> = s^2 ((I - b E) Q (I - b E)^T)_ab / N
(mass 1, n = 1 per particle), the temperature tr(P)/d, the viscous heating a_st P_xy, the shear response
P_xy / a_st(t) (a_st relative to its value at the switch-on) and the collisional energy loss. The integrals
over each half step use Simpson's rule in the internal time: exact for the polynomial strains of the plain
and the cooling-frame shear, a fifth-order error for the thermostatted one.

Reduced units (docs/shear.md): nu0(T) = nu0 sqrt(2 T) (``theory.nu0``, l = 1), a* = a_st / nu0(T),
P* = P / T, zeta* = zeta / nu0(T) with zeta = 2 (loss rate per particle) / (d T), eta* = -P_xy* / a*; the
exact energy balance of the steady flow is zeta* + (2/d) a* P_xy* = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import jax
import jax.numpy as jnp
import numpy as np

from jaxdsmc import _validate, dynamics, theory
from jaxdsmc.analysis import Unmeasurable, mean_sem, observable
from jaxdsmc.defaults import components, stress_names
from jaxdsmc.observables import add_in_block, window_block
from jaxdsmc.results import ShearResult
from jaxdsmc.runner import Run, simulate
from jaxdsmc.scene import Params, Scene
from jaxdsmc.state import pytree

F64 = jnp.float64


def _moments(u: jnp.ndarray, dim: int) -> jnp.ndarray:
    """Rows u_a u_b of the components, (m, ...) from (..., d)."""
    return jnp.stack([u[..., a] * u[..., b] for a, b in components(dim)])


def _sheared_moments(q: jnp.ndarray, b: jnp.ndarray, dim: int) -> jnp.ndarray:
    """(I - b E) Q (I - b E)^T on the components: only the rows with an x index change."""
    idx = {ab: i for i, ab in enumerate(components(dim))}
    out = []
    for a, c in components(dim):
        v = q[idx[(a, c)]]
        if a == 0 and c == 0:
            v = v - 2 * b * q[idx[(0, 1)]] + b * b * q[idx[(1, 1)]]
        elif a == 0:
            v = v - b * q[idx[(min(1, c), max(1, c))]]
        out.append(v)
    return jnp.stack(out)


@pytree
class StressBlocks:
    """Per block of the window of ``StressAverages`` (float64 arrays (blocks,), ``stress`` (blocks, m)): see there."""

    duration: jax.Array
    stress: jax.Array
    temperature: jax.Array
    heating: jax.Array
    response: jax.Array
    rate: jax.Array
    lag: jax.Array
    lag2: jax.Array
    loss: jax.Array
    collisions: jax.Array


@pytree
class StressCarry:
    """The carry of ``StressAverages``: the window [start, end), the stored second moments Q kept current and
    the blocks."""

    start: jax.Array
    end: jax.Array
    moments: jax.Array
    blocks: StressBlocks


@dataclass(frozen=True)
class StressAverages:
    """Time integrals of the pressure tensor of a shearing scene over its window, in ``blocks`` blocks.

    Per block: duration, the integrals of P_ab (each component, per particle), of T, of the viscous heating
    a_st P_xy, of the response P_xy a_st(t_on) / a_st(t), of a_st itself and of the time since the switch-on
    and its square (0 before it), the real collisional energy loss per particle, and the collisions per
    particle. A step is booked whole in the block of its collision time: a block shorter than a step may
    stay empty, and the time moments give each block's actual span.
    """

    blocks: int = 100

    def __post_init__(self):
        _validate.integer("StressAverages.blocks", self.blocks, 1, 10**6)

    def init(self, scene, state, settings):
        if scene.shear is None:
            raise _validate.BadInput("StressAverages: the scene must shear (Scene(shear='constant' or 'cooling'))")
        m = len(components(scene.dim))
        zeros, zeros_m = jnp.zeros((self.blocks,), F64), jnp.zeros((self.blocks, m), F64)
        blocks = StressBlocks(**{f.name: zeros for f in fields(StressBlocks) if f.name != "stress"}, stress=zeros_m)
        return StressCarry(
            start=settings.start,
            end=settings.end,
            moments=dynamics.particle_sum(_moments(state.velocities, scene.dim).T),
            blocks=blocks,
        )

    def step_rows(self, scene, before, after):
        rows = _moments(after, scene.dim) - _moments(before, scene.dim)  # (m, 2, K)
        return {"second_moments": rows[:, 0] + rows[:, 1]}

    def _integrands(self, scene, state, q, tau, params):
        """d/dtau of the integrals at internal time ``tau`` (dt = dtau / s, P = s^2 ...): the components, T,
        heating, response, rate (a_st / s) and the first two moments of the time since the switch-on."""
        omega0 = jnp.asarray(params.omega0, F64)
        s = 1 + omega0 * tau if scene.streaming else jnp.ones((), F64)
        p = s * _sheared_moments(q, dynamics.strain(scene, state, tau, params), scene.dim) / scene.particles
        t_real = state.fold_time + dynamics.elapsed(scene, tau, omega0)
        since = t_real - jnp.asarray(params.shear_start, F64)
        on = since >= 0
        growth = jnp.exp(omega0 * jnp.where(on, since, 0)) if scene.shear == "cooling" else jnp.ones((), F64)
        a_st = jnp.where(on, jnp.asarray(params.shear, F64) * growth, 0)
        diag = [i for i, (a, b) in enumerate(components(scene.dim)) if a == b]
        pxy = p[1]
        lag = jnp.where(on, since, 0) / s
        heating, response = a_st * pxy, jnp.where(on, pxy / growth, 0)
        return p, sum(p[i] for i in diag) / scene.dim, heating, response, a_st / s, lag, lag * since

    def _simpson(self, scene, state, q, tau0, tau1, params):
        ends = [self._integrands(scene, state, q, t, params) for t in (tau0, (tau0 + tau1) / 2, tau1)]
        h = (tau1 - tau0) / 6
        return [h * (f0 + 4 * f1 + f2) for f0, f1, f2 in zip(*ends, strict=True)]

    def on_step(self, scene, carry, before, after, info, params, pairs):
        block, inside = window_block(info.collision_time, carry.start, carry.end, self.blocks)
        q_after = carry.moments + pairs.sums["second_moments"]
        mid = before.tau + info.dtau / 2
        first = self._simpson(scene, before, carry.moments, before.tau, mid, params)
        second = self._simpson(scene, before, q_after, mid, after.tau, params)
        stress, temp, heating, response, rate, lag, lag2 = (a + b for a, b in zip(first, second, strict=True))
        s_mid = 1 + jnp.asarray(params.omega0, F64) * mid if scene.streaming else 1.0
        n = scene.particles
        add = add_in_block(block, inside)
        b = carry.blocks
        blocks = StressBlocks(
            duration=add(b.duration, info.dt),
            stress=add(b.stress, stress),
            temperature=add(b.temperature, temp),
            heating=add(b.heating, heating),
            response=add(b.response, response),
            rate=add(b.rate, rate),
            lag=add(b.lag, lag),
            lag2=add(b.lag2, lag2),
            loss=add(b.loss, info.energy_loss * s_mid * s_mid / n),
            collisions=add(b.collisions, 2.0 * info.accepted / n),
        )
        return replace(carry, moments=q_after, blocks=blocks)

    def on_fold(self, scene, carry, state, params):
        return replace(carry, moments=dynamics.particle_sum(_moments(state.velocities, scene.dim).T))


def _blocks(run: Run) -> tuple[StressAverages, StressBlocks]:
    obs = next(o for o in run.scene.observables if isinstance(o, StressAverages))
    return obs, observable(run, StressAverages).blocks


def truncation(series: np.ndarray) -> int:
    """The number of leading blocks to discard as the transient: the marginal standard error rule (MSER,
    White 1997), argmin over k <= n/2 of sum_{i >= k} (x_i - mean_k)^2 / (n - k)^2 of a block series."""
    x = np.asarray(series, np.float64)
    n = x.size
    scores = [np.var(x[k:]) / (n - k) for k in range(n // 2 + 1)]
    return int(np.argmin(scores))


def reduced(acc: StressBlocks, dim: int, sel) -> dict[str, np.ndarray]:
    """Reduced steady-flow quantities per replica from the blocks ``sel``: (points, R) arrays of a_star,
    eta_star, the P*_ab, zeta_star, temperature and energy_balance (see the module docstring)."""
    dur = acc.duration[..., sel].sum(-1)
    mean = lambda x: x[..., sel].sum(-1) / dur  # noqa: E731
    temp = mean(acc.temperature)
    nu = theory.nu0(dim) * np.sqrt(2 * temp)
    stress = acc.stress[..., sel, :].sum(-2) / dur[..., None]
    rate = mean(acc.rate) / nu
    pstar = stress / temp[..., None]
    zeta = 2 * mean(acc.loss) / (dim * temp) / nu
    out = {"a_star": rate, "temperature": temp, "zeta_star": zeta}
    names = "xyz"
    for i, (a, b) in enumerate(components(dim)):
        out[f"P{names[a]}{names[b]}_star"] = pstar[..., i]
    out["eta_star"] = -out["Pxy_star"] / rate
    out["energy_balance"] = zeta + (2 / dim) * mean(acc.heating) / (temp * nu)
    return out


#: Collisions per particle always discarded before the transient search: the stress builds up and the
#: temperature adjusts within the first block or two, too fast for a block series to resolve.
MIN_TRANSIENT_COLLISIONS = 5.0


def steady_flow(run: Run, transient: float | None = None) -> dict:
    """The steady uniform shear flow of a run (one point): every reduced quantity with its standard error
    from the replica scatter, after a transient of at least ``MIN_TRANSIENT_COLLISIONS`` collisions per
    particle and then as found by MSER on the replica-mean temperature (reported as "transient"), or from
    the time ``transient`` on when it is given."""
    obs, acc = _blocks(run)
    if run.scene.replicas < 2:
        raise Unmeasurable("the steady shear flow needs at least 2 replicas (error bars from their scatter)")
    reached = np.flatnonzero(acc.duration[0].sum(0) > 0)
    lo, hi = float(run.window[0][0]), float(run.window[1][0])
    if transient is not None:
        reached = reached[lo + (hi - lo) * reached / obs.blocks >= transient - 1e-12 * (hi - lo)]
    done = np.cumsum(acc.collisions[0].mean(0)[reached])
    if transient is None:
        reached = reached[np.searchsorted(done, MIN_TRANSIENT_COLLISIONS, side="right") + 1 :]
    if reached.size < 4:
        raise Unmeasurable(
            f"after the first {MIN_TRANSIENT_COLLISIONS:g} collisions per particle the run has {reached.size} "
            f"averaging blocks of {obs.blocks}, fewer than 4: run longer"
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        temps = (acc.temperature / acc.duration)[0].mean(0)[reached]
    sel = reached if transient is not None else reached[truncation(temps) :]
    per = reduced(acc, run.scene.dim, sel)
    out = {"transient": lo + (hi - lo) * int(sel[0]) / obs.blocks}
    for key, x in per.items():
        m, e = mean_sem(x[0])
        out[key], out[f"{key}_err"] = float(m), float(e)
    return out


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def default_rate(alpha: float, dim: int) -> float:
    """The shear rate whose steady flow has T close to 1/2 (v0 = 1): a = a*_Grad(alpha) nu0 (``theory.usf_grad``)."""
    return float(theory.usf_grad(alpha, dim)["a_star"]) * theory.nu0(dim)


def steady(
    scene: Scene,
    alpha: float,
    *,
    time: float,
    rate: float | None = None,
    g_c: float = 1.0,
    seed: int = 0,
    transient: float | None = None,
    blocks: int = 100,
    progress: bool = True,
    **run_options,
) -> ShearResult:
    """The steady uniform shear flow (no streaming: viscous heating balances collisional cooling).

    A constant shear rate ``rate`` (default ``default_rate``) acts on a Maxwellian at T = 1/2 until ``time``.
    Returns a JSON-ready dict: a_star, eta_star, the P*_ab, zeta_star, temperature, each with _err (scatter
    between replicas), energy_balance {value, err} (zeta* + (2/d) a* P_xy*, exactly 0 in the steady flow),
    the transient removed (automatic unless ``transient`` is given) and the Grad values (``theory.usf_grad``).
    """
    from jaxdsmc import experiments

    alpha = _validate.real("alpha", alpha, 0.0, 1.0)
    if alpha == 1.0:
        raise _validate.BadInput(
            "alpha: the steady shear flow needs alpha < 1 (an elastic gas heated by the shear never becomes "
            "steady); the elastic viscosity is measured by the response (--navier-stokes)"
        )
    rate = default_rate(alpha, scene.dim) if rate is None else _validate.real("shear_rate", rate, 0.0, lo_open=True)
    params = Params(alpha=alpha, g_c=g_c, shear=rate)
    time = _validate.real("time", time, 0.0, lo_open=True)
    if transient is not None:
        transient = _validate.real("transient", transient, 0.0, time, hi_open=True)
    scene = scene.replace(streaming=False, shear="constant", observables=(StressAverages(blocks),))
    run = simulate(scene, params, time=time, seed=seed, progress=progress, **run_options)
    warnings = experiments._run_warnings(run)
    flow = experiments._measured(warnings, "the steady shear flow", steady_flow, run, transient)
    out = experiments._common(run)
    keys = ["a_star", "eta_star", *(f"P{n}_star" for n in stress_names(scene.dim)), "zeta_star", "temperature"]
    out.update({"law": scene.restitution.name, "g_c": g_c if scene.restitution.name != "constant" else None})
    out.update({"shear_rate": rate, "transient": None if flow is None else flow["transient"]})
    for k in keys:
        out[k] = None if flow is None else _finite(flow[k])
        out[f"{k}_err"] = None if flow is None else _finite(flow[f"{k}_err"])
    out["energy_balance"] = {
        "value": None if flow is None else _finite(flow["energy_balance"]),
        "err": None if flow is None else _finite(flow["energy_balance_err"]),
    }
    constant = scene.restitution.name == "constant"  # Grad's values are those of a constant alpha
    out["grad"] = {k: float(v) for k, v in theory.usf_grad(alpha, scene.dim).items()} if constant else None
    out["warnings"] = warnings
    return ShearResult.build(out)

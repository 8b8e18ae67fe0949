"""Observables: computed only when a scene lists them, accumulated exactly in real time.

Each observable is a static (hashable) object with three pure hooks, called by ``jaxdsmc.dynamics``:

- ``init(scene, state, settings) -> carry``: its traced carry; ``settings`` holds traced scalars:
  ``start`` and ``end`` of the averaging window in real time and ``speed``, the expected thermal speed;
- ``on_step(scene, carry, before, after, info, params, pairs) -> carry``: after every collision step
  (``pairs``: the ``PairUpdate`` of the step);
- ``on_fold(scene, carry, state, params) -> carry``: after every fold;
- optionally ``step_rows(scene, before, after) -> {name: (m, K)}``: per-candidate rows computed with the
  collision physics, whose sums over the step's pairs ``on_step`` reads as ``pairs.sums[name]``
  (observables that ask for the same name share the rows);
- optionally ``renew(scene, carry, state, params) -> carry``: after the velocities of a folded state were
  replaced (the decorrelated time origins of ``jaxdsmc.origins``); without it the carry is kept.

The stored state between two steps holds on [before.time, after.time): time averages weight it by that
holding time, so sampling at step counts (whose real duration depends on the majorant) biases nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from jaxdsmc import _validate, dynamics
from jaxdsmc.state import State, StepInfo

F64 = jnp.float64


def _scale_at(scene, state: State, t: jax.Array, omega0: jax.Array) -> jax.Array:
    """Streaming scale of ``state``'s stored velocities at real time t (between its steps)."""
    if not scene.streaming:
        return jnp.ones_like(t)
    return jnp.exp(omega0 * (t - state.fold_time))


@dataclass(frozen=True)
class TemperatureTrace:
    """The temperature T(t) on the grid t_g = g * end / (points - 1), g = 0 .. points - 1.

    T(t_g) is exact: the state holding at t_g, scaled to t_g. Every step writes all the grid points it
    crosses (a masked O(points) write, cheap next to the K candidate slots), so any number of particles,
    however long its steps, gets the whole trace; points not reached yet stay NaN.
    """

    points: int = 201

    def __post_init__(self):
        _validate.integer("TemperatureTrace.points", self.points, 2, 10**6)

    def init(self, scene, state, settings):
        return {
            "values": jnp.full((self.points,), jnp.nan, F64),
            "next": jnp.zeros((), jnp.int32),
            "spacing": settings["end"] / (self.points - 1),
        }

    def grid(self, carry) -> jax.Array:
        return jnp.arange(self.points) * carry["spacing"]

    def on_step(self, scene, carry, before: State, after: State, info: StepInfo, params, pairs):
        idx = jnp.arange(self.points, dtype=jnp.int32)
        tg = idx * carry["spacing"]
        hit = (idx >= carry["next"]) & (tg < after.time)
        s = _scale_at(scene, before, tg, jnp.asarray(params.omega0, F64))
        energy = jnp.where(tg < info.collision_time, before.energy, after.energy)
        values = jnp.where(hit, s * s * energy / (scene.particles * scene.dim), carry["values"])
        return {**carry, "values": values, "next": carry["next"] + jnp.sum(hit, dtype=jnp.int32)}

    def on_fold(self, scene, carry, state, params):
        return carry


@dataclass(frozen=True)
class StationaryAverages:
    """Time averages over the window, in ``blocks`` consecutive blocks of equal length.

    Analyses choose blocks after the fact (to discard a transient) and use them for error bars.

    Per block: its duration; the integral of T dt; the collisions per particle; the kinetic energy lost
    and the integral of (kinetic energy) x v0(T) dt, whose ratio is the reduced cooling rate measured from
    the losses, zeta0 = (dE/dt) / (E v0) (Eq. 7; a ratio of totals, insensitive to which step a collision is
    booked in); and the fourth cumulant a2 = (d/(d+2)) <c^4>/<c^2>^2 - 1 sampled at the folds, each sample
    weighted by its expected holding time. That weight assumes the majorant is the state's own, while between
    folds it is the running bound: a2 is biased low at small N (0.0006 at N = 100, not resolved at 2000;
    docs/validation.md, "a2 at the folds, a bias at small N").
    """

    blocks: int = 100

    def __post_init__(self):
        _validate.integer("StationaryAverages.blocks", self.blocks, 1, 10**6)

    def init(self, scene, state, settings):
        zeros = jnp.zeros((self.blocks,), F64)
        keys = ("duration", "temperature", "collisions", "loss", "loss_norm", "a2", "a2_weight")
        return {"start": settings["start"], "end": settings["end"]} | {k: zeros for k in keys}

    def _block(self, carry, t):
        x = (t - carry["start"]) / (carry["end"] - carry["start"])
        inside = (x >= 0) & (x < 1)
        return jnp.clip(jnp.floor(x * self.blocks).astype(jnp.int32), 0, self.blocks - 1), inside

    def on_step(self, scene, carry, before: State, after: State, info: StepInfo, params, pairs):
        n, d = scene.particles, scene.dim
        block, inside = self._block(carry, info.collision_time)
        omega0 = jnp.asarray(params.omega0, F64)
        t_before, t_after = before.energy / (n * d), after.energy / (n * d)
        # kinetic energy x thermal speed of the stored velocities (scale 1)
        kv_before = before.energy / 2 * jnp.sqrt(2 * t_before)
        kv_after = after.energy / 2 * jnp.sqrt(2 * t_after)
        if scene.streaming:
            # integrals over the two half steps, with s = 1 + omega0 tau linear in tau and dt = d tau / s:
            # T dt scales as s^2 dt = s d tau, (E v0) dt as s^3 dt = s^2 d tau
            half = info.dtau / 2
            s0, s1, s2 = 1 + omega0 * before.tau, 1 + omega0 * (before.tau + half), 1 + omega0 * after.tau
            t_integral = half * (t_before * (s0 + s1) + t_after * (s1 + s2)) / 2
            kv_integral = (
                half * (kv_before * (s0 * s0 + s0 * s1 + s1 * s1) + kv_after * (s1 * s1 + s1 * s2 + s2 * s2)) / 3
            )
            loss = info.energy_loss * s1 * s1
        else:
            t_integral = info.dt * (t_before + t_after) / 2
            kv_integral = info.dt * (kv_before + kv_after) / 2
            loss = info.energy_loss
        add = lambda key, x: carry[key].at[block].add(jnp.where(inside, x, 0.0))  # noqa: E731
        return {
            **carry,
            "duration": add("duration", info.dt),
            "temperature": add("temperature", t_integral),
            "collisions": add("collisions", 2.0 * info.accepted / n),
            "loss": add("loss", loss),
            "loss_norm": add("loss_norm", kv_integral),
        }

    def on_fold(self, scene, carry, state: State, params):
        n, d = scene.particles, scene.dim
        u2 = dynamics.squared_norm(state.velocities)
        a2 = (d / (d + 2)) * n * dynamics.particle_sum(u2 * u2) / state.energy**2 - 1
        # expected holding time of the folded state (scale 1): d tau of a full step of K candidates
        # (sqrt(x) / x, not 1 / sqrt(x): XLA rewrites the latter into an rsqrt whose rounding depends on
        # the vector width, i.e. on the walkers per device)
        vmax2 = state.vmax2.astype(F64)
        weight = jnp.sqrt(vmax2) / vmax2
        block, inside = self._block(carry, state.time)
        w = jnp.where(inside, weight, 0.0)
        return {
            **carry,
            "a2": carry["a2"].at[block].add(w * a2),
            "a2_weight": carry["a2_weight"].at[block].add(w),
        }

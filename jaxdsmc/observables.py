"""Observables: computed only when a scene lists them, accumulated exactly in real time.

Each observable is a static (hashable) object with three pure hooks, called by ``jaxdsmc.dynamics``:

- ``init(scene, state, settings) -> carry``: its traced carry, a pytree with named fields; ``settings``: the
  ``ObservationWindow`` (``start`` and ``end`` of the averaging window in real time, ``speed``, the expected
  thermal speed);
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

from dataclasses import dataclass, fields, replace

import jax
import jax.numpy as jnp

from jaxdsmc import _validate, dynamics
from jaxdsmc.state import ObservationWindow, State, StepInfo, pytree

F64 = jnp.float64


def sum4(v: jax.Array) -> jax.Array:
    """sum_i |v_i|^4 over the particles (float64, in the fixed order of ``dynamics.particle_sum``)."""
    u2 = dynamics.squared_norm(v)
    return dynamics.particle_sum(u2 * u2)


def sum4_rows(before: jax.Array, after: jax.Array) -> dict:
    """The change of sum_i |u_i|^4 per candidate pair, {"sum4": (1, K)}, for the step rows (``step_rows``):
    sum |u|^4 kept current in O(K) per step between the folds, where it is recomputed."""
    b, a = dynamics.squared_norm(before), dynamics.squared_norm(after)
    return {"sum4": (a[0] * a[0] + a[1] * a[1] - b[0] * b[0] - b[1] * b[1])[None]}


def fourth_cumulant(scene, sum4: jax.Array, energy: jax.Array) -> jax.Array:
    """a2 = (d/(d+2)) <c^4>/<c^2>^2 - 1 = (d/(d+2)) N sum|u|^4 / (sum|u|^2)^2 - 1 (scale-free)."""
    d = scene.dim
    return (d / (d + 2)) * scene.particles * sum4 / energy**2 - 1


def window_block(t: jax.Array, start: jax.Array, end: jax.Array, blocks: int) -> tuple[jax.Array, jax.Array]:
    """The block of the averaging window [start, end), cut in ``blocks`` equal blocks, that holds time t, and
    whether t lies inside the window (outside it the block is clipped to the nearest, and nothing is added)."""
    x = (t - start) / (end - start)
    inside = (x >= 0) & (x < 1)
    return jnp.clip(jnp.floor(x * blocks).astype(jnp.int32), 0, blocks - 1), inside


def add_in_block(block: jax.Array, inside: jax.Array):
    """``add(old, x)``: x added to ``old[block]`` if ``inside`` (``window_block``), else ``old`` unchanged."""
    return lambda old, x: old.at[block].add(jnp.where(inside, x, 0.0))


def _scale_at(scene, state: State, t: jax.Array, omega0: jax.Array) -> jax.Array:
    """Streaming scale of ``state``'s stored velocities at real time t (between its steps)."""
    if not scene.streaming:
        return jnp.ones_like(t)
    return jnp.exp(omega0 * (t - state.fold_time))


@pytree
class TemperatureTraceCarry:
    """The carry of ``TemperatureTrace``: T at the grid points (NaN until reached), the next point to write
    and the grid spacing."""

    values: jax.Array
    next: jax.Array
    spacing: jax.Array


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

    def init(self, scene, state, settings: ObservationWindow) -> TemperatureTraceCarry:
        return TemperatureTraceCarry(
            values=jnp.full((self.points,), jnp.nan, F64),
            next=jnp.zeros((), jnp.int32),
            spacing=settings.end / (self.points - 1),
        )

    def grid(self, carry: TemperatureTraceCarry) -> jax.Array:
        return jnp.arange(self.points) * carry.spacing

    def on_step(self, scene, carry: TemperatureTraceCarry, before: State, after: State, info: StepInfo, params, pairs):
        idx = jnp.arange(self.points, dtype=jnp.int32)
        tg = idx * carry.spacing
        hit = (idx >= carry.next) & (tg < after.time)
        s = _scale_at(scene, before, tg, jnp.asarray(params.omega0, F64))
        energy = jnp.where(tg < info.collision_time, before.energy, after.energy)
        values = jnp.where(hit, s * s * energy / (scene.particles * scene.dim), carry.values)
        return replace(carry, values=values, next=carry.next + jnp.sum(hit, dtype=jnp.int32))

    def on_fold(self, scene, carry, state, params):
        return carry


@pytree
class AverageBlocks:
    """Per block of the window of ``StationaryAverages`` (arrays (blocks,), float64): its duration, the
    integrals of T dt, of a2 dt and of (kinetic energy) x v0(T) dt, the collisions per particle and the kinetic
    energy lost (stored units)."""

    duration: jax.Array
    temperature: jax.Array
    collisions: jax.Array
    loss: jax.Array
    loss_norm: jax.Array
    a2: jax.Array


@pytree
class AveragesCarry:
    """The carry of ``StationaryAverages``: the window [start, end), sum_i |u_i|^4 kept current and the blocks."""

    start: jax.Array
    end: jax.Array
    sum4: jax.Array
    blocks: AverageBlocks


@dataclass(frozen=True)
class StationaryAverages:
    """Time averages over the window, in ``blocks`` consecutive blocks of equal length.

    Analyses choose blocks after the fact (to discard a transient) and use them for error bars.

    Per block: its duration; the integral of T dt; the collisions per particle; the kinetic energy lost
    and the integral of (kinetic energy) x v0(T) dt, whose ratio is the reduced cooling rate measured from
    the losses, zeta0 = (dE/dt) / (E v0) (Eq. 7; a ratio of totals, insensitive to which step a collision is
    booked in); and the integral of the fourth cumulant a2 = (d/(d+2)) <c^4>/<c^2>^2 - 1 dt, from sum |u|^4
    kept current at every collision (``sum4_rows``), so a2 is averaged in real time like T. (Sampled at the
    folds instead, each sample weighted by its expected holding time, a2 came out low at small N, since between
    folds the majorant is the running bound: docs/validation.md, "a2 at the folds, a bias at small N".)
    The temperature and a2 are those of the stored velocities, which in a shearing scene are not the peculiar
    ones between folds.
    """

    blocks: int = 100

    def __post_init__(self):
        _validate.integer("StationaryAverages.blocks", self.blocks, 1, 10**6)

    def init(self, scene, state, settings: ObservationWindow) -> AveragesCarry:
        zeros = jnp.zeros((self.blocks,), F64)
        blocks = AverageBlocks(**{f.name: zeros for f in fields(AverageBlocks)})
        return AveragesCarry(start=settings.start, end=settings.end, sum4=sum4(state.velocities), blocks=blocks)

    def step_rows(self, scene, before, after) -> dict:
        return sum4_rows(before, after)

    def on_step(self, scene, carry: AveragesCarry, before: State, after: State, info: StepInfo, params, pairs):
        n, d = scene.particles, scene.dim
        block, inside = window_block(info.collision_time, carry.start, carry.end, self.blocks)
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
        # a2 (scale-free, so that of the stored velocities): in the serial sequence the n processed candidates
        # of the step see the states after 0, 1, ..., n - 1 of its collisions, each for one candidate's d tau
        # (the majorant's, which changes between steps); the collisions' order being exchangeable, the state
        # after them holds for a fraction (n - 1) / (2 n) of the step in expectation (0 at n = 1, not the
        # midpoint's 1/2, which shares a state's d tau with the next state's and biases a2 where the majorant
        # follows the state: docs/validation.md, "a2 at the folds, a bias at small N")
        s4 = carry.sum4 + pairs.sums["sum4"][0]
        n_proc = jnp.maximum(info.candidates, 1).astype(F64)
        after_share = (n_proc - 1) / (2 * n_proc)
        a2_before = fourth_cumulant(scene, carry.sum4, before.energy)
        a2_after = fourth_cumulant(scene, s4, after.energy)
        a2_integral = info.dt * ((1 - after_share) * a2_before + after_share * a2_after)
        blocks = carry.blocks
        add = add_in_block(block, inside)
        blocks = AverageBlocks(
            duration=add(blocks.duration, info.dt),
            temperature=add(blocks.temperature, t_integral),
            collisions=add(blocks.collisions, 2.0 * info.accepted / n),
            loss=add(blocks.loss, loss),
            loss_norm=add(blocks.loss_norm, kv_integral),
            a2=add(blocks.a2, a2_integral),
        )
        return replace(carry, sum4=s4, blocks=blocks)

    def on_fold(self, scene, carry, state: State, params):
        return replace(carry, sum4=sum4(state.velocities))  # exact again (and after the fold's rescaling)

    def renew(self, scene, carry, state, params):
        return self.on_fold(scene, carry, state, params)  # new velocities: a new sum

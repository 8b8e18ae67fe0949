"""The gas in a box: DSMC of inelastic hard disks and spheres in a periodic box with positions, cells and a
time step (``Scene(box=Box(...))``; docs/box.md).

A step of duration dt is Bird's splitting, free flight then collisions within cells:

- streaming: in the steady representation (dV/dt = omega0 V, Eq. 14 of the seed paper) the velocities are
  stored at the start of the step, V = s u with s = 1 + omega0 tau and the internal time d tau = s dt; then
  dr / d tau = u exactly, so the positions move by u dtau with dtau = expm1(omega0 dt) / omega0 (dt without
  streaming), and no scale touches them. Free flight is exact; the positions are wrapped into the box.
- cells: the particles are grouped by cell (``jaxdsmc.cells``) and kept in that order, so the next step's
  sort meets nearly sorted keys;
- collisions: within every cell, exact majorant DSMC over the internal time dtau at the stored velocities
  (``jaxdsmc.pairing``): in internal time the stored velocities evolve by plain free cooling, as in the
  homogeneous engine (``jaxdsmc.dynamics``), so the streaming adds no error;
- fold, after every step: the velocities scaled by s = exp(omega0 dt), the centre-of-mass velocity removed
  (the streaming amplifies its round-off, docs/physics.md) and the energy recomputed.

The only approximations are those of the splitting, the positions frozen during a step's collisions and the
collision partners anywhere in a cell: errors of order (dt / tau_c)^2 and (dx / lambda)^2 (docs/box.md,
"Discretisation errors"). The homogeneous scenes never enter this module.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
from jax import lax

from jaxdsmc import _pairs, cells, dynamics, pairing, waves
from jaxdsmc.rng import threefry2x32
from jaxdsmc.state import ObservationWindow, PairUpdate, StepInfo, pytree

F64 = jnp.float64
I64 = jnp.int64


@pytree
class BoxState:
    """What one walker of a box scene carries. The fields it shares with ``jaxdsmc.state.State`` mean the
    same (so the temperature, the runner and the averaging observables read it alike); the box adds
    ``positions`` (N, d) in [0, L_a), in the scene's dtype, and ``rounds`` (the collision rounds so far). The
    state is folded after every step: between steps ``tau`` is 0 and the stored velocities are the real ones.
    The particles are stored in the order of their cells (labels are not kept)."""

    positions: jax.Array
    velocities: jax.Array
    energy: jax.Array
    time: jax.Array
    fold_time: jax.Array
    tau: jax.Array
    steps: jax.Array
    collisions: jax.Array
    candidates: jax.Array
    violations: jax.Array
    rounds: jax.Array
    max_com_speed: jax.Array
    observables: tuple


def init(
    scene,
    key: jax.Array,
    *,
    temperature: float = 0.5,
    directional: tuple | None = None,
    window: ObservationWindow | None = None,
) -> BoxState:
    """A walker of a box scene: positions uniform in the box, velocities as ``dynamics.init`` draws them, then the
    box's waves imposed (``jaxdsmc.waves``)."""
    key_r, key_v = jax.random.split(key)
    v = dynamics.maxwellian(scene, key_v, temperature, directional)
    sides = jnp.asarray(scene.box.sides, F64)
    r = cells.wrap((jax.random.uniform(key_r, v.shape, F64) * sides).astype(scene.jnp_dtype), sides.astype(v.dtype))
    if scene.box.waves:
        r, v = waves.impose(scene, r, v, temperature)
    zero_f, zero_i = jnp.zeros((), F64), jnp.zeros((), I64)
    state = BoxState(
        positions=r,
        velocities=v,
        energy=dynamics.particle_sum(dynamics.squared_norm(v)),
        time=zero_f,
        fold_time=zero_f,
        tau=zero_f,
        steps=zero_i,
        collisions=zero_i,
        candidates=zero_i,
        violations=zero_i,
        rounds=zero_i,
        max_com_speed=zero_f,
        observables=(),
    )
    return dynamics.with_observables(scene, state, window, temperature)


def step(scene, state: BoxState, key: tuple, params) -> BoxState:
    """One time step (stream, group, collide, fold) with the uint32 key words ``key`` of the step."""
    box = scene.box
    dtype = scene.jnp_dtype
    omega0 = jnp.asarray(params.omega0, F64)
    dt = jnp.asarray(box.dt, F64)
    dtau = dynamics.internal(scene, dt, omega0)
    sides = jnp.asarray(box.sides, dtype)
    r = cells.wrap(state.positions + state.velocities * dtau.astype(dtype), sides)
    grid = cells.group(cells.cell_index(r, box.sides, box.cells), box.n_cells)
    r, u = _pairs.take(r, grid.order), _pairs.take(state.velocities, grid.order)
    vmax2 = cells.cell_max(dynamics.squared_norm(u), grid.cell, box.n_cells)
    before = dataclasses.replace(state, positions=r, velocities=u)
    u, tally = pairing.collide_cells(
        scene, u, grid, vmax2, dtau, key, jnp.asarray(params.alpha, dtype), jnp.asarray(params.g_c, dtype)
    )
    time = state.time + dt
    after = dataclasses.replace(
        before,
        velocities=u,
        energy=state.energy - 2 * tally.energy_loss,
        time=time,
        tau=dtau,
        steps=state.steps + 1,
        collisions=state.collisions + tally.accepted,
        candidates=state.candidates + tally.candidates,
        violations=state.violations + tally.violations,
        rounds=state.rounds + tally.rounds,
    )
    info = StepInfo(
        accepted=tally.accepted,
        candidates=tally.candidates,
        violations=tally.violations,
        energy_loss=tally.energy_loss,
        dtau=dtau,
        dt=dt,
        collision_time=state.time + dynamics.elapsed(scene, dtau / 2, omega0),
        log_prob=jnp.zeros((), F64),
    )
    # the observables' named rows (``step_rows``) as sums over all particles: the change of the step
    # (the rows are per pair (2, K, d): every particle is the first of a "pair" whose second is at rest)
    rest = jnp.zeros_like(u)
    named = dynamics._named_rows(scene, jnp.stack([before.velocities, rest]), jnp.stack([u, rest]))  # noqa: SLF001
    sums = {name: dynamics.ordered_sum(rows.astype(F64), axis=-1) for name, rows in named.items()}
    pairs = PairUpdate(before=before.velocities, after=u, accepted=jnp.ones(u.shape[:1], bool), sums=sums)
    carries = tuple(
        obs.on_step(scene, c, before, after, info, params, pairs)
        for obs, c in zip(scene.observables, state.observables, strict=True)
    )
    return fold(scene, dataclasses.replace(after, observables=carries), params)


def fold(scene, state: BoxState, params) -> BoxState:
    """Apply the streaming scale, remove the centre-of-mass velocity, recompute the energy (``dynamics.fold``
    without the majorant and the pair tables)."""
    n, d = scene.particles, scene.dim
    u = state.velocities
    com = dynamics.particle_sum(u) / n
    s = dynamics.scale(scene, state, jnp.asarray(params.omega0, F64))
    u = u - com.astype(u.dtype)
    if scene.streaming:
        u = u * s.astype(u.dtype)
    energy = dynamics.particle_sum(dynamics.squared_norm(u))
    com_speed = dynamics.relative_com_speed(com, energy, s, n * d)
    state = dataclasses.replace(
        state,
        velocities=u,
        energy=energy,
        fold_time=state.time,
        tau=jnp.zeros_like(state.tau),
        max_com_speed=jnp.maximum(state.max_com_speed, com_speed),
    )
    carries = tuple(
        obs.on_fold(scene, c, state, params) for obs, c in zip(scene.observables, state.observables, strict=True)
    )
    return dataclasses.replace(state, observables=carries)


def sweep(scene, key: jax.Array, state: BoxState, params) -> tuple[BoxState, None]:
    """``box.sample_steps`` steps, then the observables' ``on_sweep`` (the modes' sample)."""
    k0, k1 = dynamics._key_words(key)  # noqa: SLF001

    def one(st, j):
        return step(scene, st, threefry2x32(k0, k1, j, jnp.uint32(0xB0C5)), params), None

    state, _ = lax.scan(one, state, jnp.arange(scene.box.sample_steps, dtype=jnp.uint32))
    carries = tuple(
        obs.on_sweep(scene, c, state, params) if hasattr(obs, "on_sweep") else c
        for obs, c in zip(scene.observables, state.observables, strict=True)
    )
    return dataclasses.replace(state, observables=carries), None

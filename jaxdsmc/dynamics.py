"""Homogeneous DSMC of inelastic hard disks and spheres: ``init``, ``step`` and ``sweep`` of one walker.

The algorithm is majorant-frequency DSMC (the serial "random pair, accept |g| / g_max" scheme), executed
K candidates at a time without changing the sequence of collisions:

- Candidates are uniformly random pairs, proposed at the majorant rate: a pair is a candidate at rate
  beta g_max / (N - 1), so each particle collides at the Boltzmann rate beta <|g|> (docs/physics.md, "Collisions"),
  and a processed candidate lasts d tau = 2 / (N beta g_max). Each collides with probability |g| / g_max.
- A step holds K candidate slots: candidates deferred by the previous step first (in their order), then
  fresh ones. It processes, at once, every candidate that shares no particle with an earlier candidate of
  the step (found with a first-occurrence table), and defers the rest to the next step. Processed
  candidates are disjoint from each other and from every earlier unprocessed one, so doing them together
  is the same as doing the serial sequence in order: there is no time-step bias in the sequence of
  collisions (no particle is kept from colliding twice in a row). The collisions of a step act at the
  step's midpoint in time.
- The majorant is g_max = 2 sqrt(vmax2), where vmax2 is an upper bound of the largest squared speed,
  kept current in O(K) per step from the speeds of the particles that collided and recomputed exactly at
  every fold. Since |g| <= |v_i| + |v_j| it bounds every candidate: it follows the (exponential) tails by
  construction. A candidate with |g| > g_max could only come from round-off; it is counted in
  ``violations`` and the bound is raised at once.
- Accelerating streaming, dV/dt = omega0 V (Eq. 14 of the seed paper), is a deferred scale factor: the
  real velocities are s * u with s = exp(omega0 (t - t_fold)). Collisions are linear in the velocities,
  and a pair's collision rate is proportional to its |g|, so in the internal time tau = (s - 1)/omega0
  (d tau = s dt) the stored u evolve by plain free cooling, with acceptance |g_u| / g_max,u. The streaming
  costs O(1) per step: s = 1 + omega0 tau and t = t_fold + log(1 + omega0 tau)/omega0.
- Uniform shear flow (``scene.shear``; docs/shear.md), dV_x/dt = -a_st(t) V_y between collisions, is
  linear too, and commutes with the streaming scale: since the fold, V = s (I - b E) u with E = e_x e_y^T and
  the strain b = Integral a_st dt' (``strain``, in closed form for both time dependences). A candidate is
  judged and collided in the frame w = (I - b E) u with b at the step's midpoint, and its impulse mapped
  back by (I + b E): the only approximation is that the strain of the step's collisions is the midpoint's,
  an error of second order in the step's strain increment (measured: tests/test_shear.py, docs/shear.md).
  The majorant bounds every pair over the step: |(I - b E) g| <= ||I - b E|| |g| with the operator norm
  (B + sqrt(B^2 + 4)) / 2 at the largest strain B the step can reach.
- The heat-flux force (``scene.heat_force``; docs/heat_response.md), dV/dt = (epsilon / 2) (<V V_x> - V_x V), is
  applied at the folds as the impulse of the real time dt since the last one (``heat_kick``), after the
  scale: the time average of the linear response to a periodic impulse is that to its mean, so the splitting
  changes the flux only at order epsilon^3 dt (measured: docs/heat_response.md). The kick changes speeds at the
  fold only, where the majorant is recomputed exactly after it: it bounds every pair.
- A fold, every ``scene.steps_per_fold`` steps, applies s (and I - b E) to the stored velocities, removes the
  centre-of-mass velocity (collisions conserve momentum but the streaming amplifies its round-off as
  exp(omega0 t): docs/physics.md, "Steady representation") and recomputes the energy and the majorant exactly.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp
from jax import lax

from jaxdsmc import _host, _pairs, _validate
from jaxdsmc._validate import BadInput
from jaxdsmc.collision import impulse
from jaxdsmc.rng import random_pair, threefry2x32, uniform_open
from jaxdsmc.scene import Params, Scene
from jaxdsmc.state import Draws, ObservationWindow, PairUpdate, State, StepInfo

F64 = jnp.float64
I64 = jnp.int64


def _key_words(key: jax.Array) -> jax.Array:
    if jnp.issubdtype(key.dtype, jax.dtypes.prng_key):
        key = jax.random.key_data(key)
    return key.astype(jnp.uint32).reshape(-1)[:2]


def elapsed(scene: Scene, tau: jax.Array, omega0: jax.Array) -> jax.Array:
    """Real time since the fold for the internal time ``tau``: log(1 + omega0 tau)/omega0."""
    return tau * _relative(jnp.log1p, 1 - omega0 * tau / 2, omega0 * tau) if scene.streaming else tau


def internal(scene: Scene, dt: jax.Array, omega0: jax.Array) -> jax.Array:
    """Internal time after the real time ``dt`` since a fold: expm1(omega0 dt)/omega0 (``elapsed`` inverted)."""
    return dt * _relative(jnp.expm1, 1 + omega0 * dt / 2, omega0 * dt) if scene.streaming else dt


def _relative(fn, series: jax.Array, x: jax.Array) -> jax.Array:
    """fn(x) / x, by its first-order series where x <= 1e-6 (there the division loses digits)."""
    big = x > 1e-6
    safe = jnp.where(big, x, 1.0)
    return jnp.where(big, fn(safe) / safe, series)


def strain(scene: Scene, state: State, tau: jax.Array, params: Params) -> jax.Array:
    """The shear strain b = Integral a_st dt' from the last fold to the internal time ``tau`` (float64).

    a_st = a for t >= t_on ("constant"), or a exp(omega0 (t - t_on)) ("cooling"), with a = ``params.shear``
    and t_on = ``params.shear_start``; 0 before t_on. In the cooling frame the second is a constant rate:
    b = a exp(omega0 (t_fold - t_on)) (tau - tau_on)^+ with tau_on the internal time of t_on.
    """
    a = jnp.asarray(params.shear, F64)
    omega0 = jnp.asarray(params.omega0, F64)
    wait = jnp.maximum(jnp.asarray(params.shear_start, F64) - state.fold_time, 0)
    if scene.shear == "constant" or not scene.streaming:
        return a * jnp.maximum(elapsed(scene, tau, omega0) - wait, 0)
    growth = jnp.exp(omega0 * (state.fold_time - jnp.asarray(params.shear_start, F64)))
    return a * growth * jnp.maximum(tau - internal(scene, wait, omega0), 0)


def shear_norm2(b: jax.Array) -> jax.Array:
    """||I - b E||^2, the squared largest singular value of the shear map: ((|b| + sqrt(b^2 + 4)) / 2)^2."""
    b = jnp.abs(b)
    return (b * b + 2 + b * jnp.sqrt(b * b + 4)) / 2


def sheared(u: jax.Array, b: jax.Array) -> jax.Array:
    """(I - b E) u: the x components minus b times the y components (rows of velocities, last axis d)."""
    return jnp.concatenate([u[..., :1] - b * u[..., 1:2], u[..., 1:]], axis=-1)


def scale(scene: Scene, state: State, omega0: jax.Array) -> jax.Array:
    """The deferred streaming scale s = 1 + omega0 tau of ``state`` (1 without streaming)."""
    return 1 + omega0 * state.tau if scene.streaming else jnp.ones((), F64)


def temperature(scene: Scene, state: State, omega0: jax.Array, params: Params | None = None) -> jax.Array:
    """Granular temperature T = sum_i |v_i|^2 / (N d) (mass 1, k_B = 1) of the real velocities.

    A shearing scene needs ``params`` (the strain since the fold) and costs a pass over the particles."""
    energy = state.energy
    if scene.shear is not None:
        if params is None:
            raise _validate.BadInput("params: the temperature of a shearing scene needs the Params (its strain)")
        u = state.velocities.astype(F64)
        energy = particle_sum(squared_norm(sheared(u, strain(scene, state, state.tau, params))))
    return scale(scene, state, omega0) ** 2 * energy / (scene.particles * scene.dim)


def init(
    scene: Scene,
    key: jax.Array,
    *,
    temperature: float = 0.5,
    directional: tuple[float, ...] | None = None,
    window: ObservationWindow | None = None,
) -> State:
    """A walker at a Maxwellian of temperature ``temperature`` (the paper's T(0) = 1/2, so v0 = 1).

    The centre-of-mass velocity is removed and the velocities are rescaled so that the temperature is
    exact. ``directional`` gives one temperature per Cartesian direction instead (an anisotropic start).
    ``window`` (handed to the observables): the averaging window in real time and the expected thermal speed;
    default: from 0 to inf at the initial thermal speed.
    """
    n = scene.particles
    v = maxwellian(scene, key, temperature, directional)
    zero_f, zero_i = jnp.zeros((), F64), jnp.zeros((), I64)
    state = State(
        velocities=v,
        vmax2=jnp.max(squared_norm(v)),
        energy=jnp.sum(v.astype(F64) ** 2),
        time=zero_f,
        fold_time=zero_f,
        tau=zero_f,
        steps=zero_i,
        collisions=zero_i,
        candidates=zero_i,
        violations=zero_i,
        max_com_speed=zero_f,
        log_prob=zero_f,
        queue=jnp.zeros((2, scene.pairs), jnp.uint32),
        arrival=jnp.zeros((scene.pairs,), I64),
        deferred=jnp.zeros((scene.pairs,), bool),
        owner=jnp.zeros((n,), _owner_layout(scene)[1]),
        fold_steps=zero_i,
        observables=(),
    )
    return with_observables(scene, state, window, temperature)


def with_observables(scene, state, window: ObservationWindow | None, temperature):
    """``state`` with the carries of ``scene.observables`` (their ``init``); ``window`` by default from 0 to inf at
    the thermal speed of ``temperature``. Shared by the homogeneous engine and the box (``jaxdsmc.box``)."""
    if window is None:
        window = ObservationWindow(start=0.0, end=jnp.inf, speed=jnp.sqrt(2 * jnp.asarray(temperature, F64)))
    window = jax.tree.map(lambda x: jnp.asarray(x, F64), window)
    carries = tuple(obs.init(scene, state, window) for obs in scene.observables)
    return dataclasses.replace(state, observables=carries)


def maxwellian(scene: Scene, key: jax.Array, temperature, directional: tuple[float, ...] | None) -> jax.Array:
    """N velocities from a Maxwellian (scene dtype), the centre-of-mass velocity removed and rescaled so that
    the temperature (or each direction's, with ``directional``) is exact."""
    d, n = scene.dim, scene.particles
    if directional is None:
        if not isinstance(temperature, jax.core.Tracer):
            _validate.real("temperature", temperature, 0.0, lo_open=True)
        t_dir = (temperature,) * d
    else:
        if len(directional) != d:
            raise BadInput(f"directional must have dim = {d} temperatures, got {len(directional)}")
        t_dir = tuple(_validate.real("directional", t, 0.0, lo_open=True) for t in directional)
    v = jax.random.normal(key, (n, d), F64)
    v = v - jnp.mean(v, axis=0)
    if directional is None:
        v = v * jnp.sqrt(t_dir[0] * n * d / jnp.sum(v * v))
    else:
        v = v * jnp.sqrt(jnp.asarray(t_dir, F64) * n / jnp.sum(v * v, axis=0))
    return v.astype(scene.jnp_dtype)


def draw(scene: Scene, key: jax.Array, step: jax.Array) -> Draws:
    """The random input of step number ``step`` (uint32) under ``key``: fresh pairs and uniforms.

    Counter-based: Threefry of (slot, step) under the walker's key, so the draws of a sweep can be made
    in one batch, ahead of the sequential collision steps.
    """
    k0, k1 = _key_words(key)
    step = jnp.asarray(step, jnp.uint32)
    k, m = scene.pairs, scene.uniforms_per_pair
    slots = jnp.arange(k, dtype=jnp.uint32)
    # block 0: the pair; blocks 1, 2: the uniforms (counter x0 = block * K + slot)
    words = [w for b in range((m + 3) // 2) for w in threefry2x32(k0, k1, b * k + slots, step + 0 * slots)]
    fresh = random_pair(words[0], words[1], scene.particles)
    return Draws(fresh=fresh, uniforms=jnp.stack([uniform_open(w, scene.jnp_dtype) for w in words[2 : 2 + m]]))


#: Ages above this are ranked equal (a candidate is deferred for one or two steps at most).
_AGE_CAP = 15


def _owner_layout(scene: Scene) -> tuple[int, object]:
    """Bits for the candidate rank in the first-occurrence table, and the table's dtype: the step tag
    (steps since the fold, the table being reset there) sits above the rank."""
    rank_bits = ((_AGE_CAP + 1) * scene.pairs).bit_length()
    tag_bits = (scene.steps_per_fold + 1).bit_length()
    return rank_bits, jnp.int32 if rank_bits + tag_bits <= 31 else I64


def select(scene: Scene, state: State, draws: Draws) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """The candidates of this step and which of them are processed.

    Each slot holds its deferred candidate or a fresh pair. Candidates are ranked by age (older first),
    then slot; a candidate is processed if it is the best-ranked one of both its particles, found by a
    scatter-max of (tag << bits | ~rank) into the first-occurrence table (reset at every fold, so the tag
    only counts the steps since).

    Returns the candidates (2, K), their arrival steps, the processed mask and the new table.
    """
    k = scene.pairs
    bits, itype = _owner_layout(scene)
    cand = jnp.where(state.deferred, state.queue, draws.fresh)
    arrival = jnp.where(state.deferred, state.arrival, state.steps)
    age = jnp.minimum(state.steps - arrival, _AGE_CAP).astype(itype)
    rank = (_AGE_CAP - age) * k + jnp.arange(k, dtype=itype)
    tag = (state.steps - state.fold_steps + 1).astype(itype)
    value = (tag << bits) | ((1 << bits) - 1 - rank)
    owner = _pairs.scatter_max(state.owner, cand, jnp.broadcast_to(value, cand.shape))
    won = _pairs.take_rows(owner, cand) == value
    return cand, arrival, won[0] & won[1], owner


def ordered_sum(x: jax.Array, axis: int = 0) -> jax.Array:
    """Sum along ``axis`` in a fixed pairwise order, written as elementwise adds of halves (which XLA does
    not reassociate): the result does not depend on how many walkers share a device, where XLA's
    reductions vectorise differently for different batch sizes (and round differently)."""
    axis = axis % x.ndim
    while x.shape[axis] > 1:
        n = x.shape[axis]
        h = n // 2
        head = lax.slice_in_dim(x, 0, h, axis=axis) + lax.slice_in_dim(x, h, 2 * h, axis=axis)
        x = head if n % 2 == 0 else jnp.concatenate([head, lax.slice_in_dim(x, 2 * h, n, axis=axis)], axis=axis)
    return jnp.squeeze(x, axis)


def particle_sum(x: jax.Array) -> jax.Array:
    """Sum over the leading (particle) axis in float64, in the fixed order of ``ordered_sum``. On XLA:CPU at
    float32 cost: blocks of 128 are summed in the input precision, the block sums in float64 (a float64
    pass over all particles costs XLA:CPU several times more); elsewhere all in float64
    (``_host.cpu_kernels``)."""
    if not _host.cpu_kernels():
        return ordered_sum(x.astype(F64), axis=0)
    n, block = x.shape[0], 128
    x = jnp.pad(x, [(0, -n % block)] + [(0, 0)] * (x.ndim - 1))
    partial_sums = ordered_sum(x.reshape(-1, block, *x.shape[1:]), axis=1)
    return ordered_sum(partial_sums.astype(F64), axis=0)


def squared_norm(x: jax.Array) -> jax.Array:
    """|x|^2 over the last axis, written out: XLA:CPU would hand a reduction over a short axis to a library call."""
    return sum(x[..., a] * x[..., a] for a in range(x.shape[-1]))


def dot_last(x: jax.Array, y: jax.Array) -> jax.Array:
    """sum_c x[..., c] y[..., c] over the last axis (x and y broadcast), written out term by term in the
    order c = 0, 1, ... Not an einsum: XLA:CPU lowers a small dot_general by the size of its batch, which
    for a vmapped walker is the number of walkers per device, each lowering with its own rounding; a
    walker's numbers would then depend on the device count."""
    return sum(x[..., c] * y[..., c] for c in range(x.shape[-1]))


def _materialised(token, fn, *args):
    """fn(*args) behind a conditional that is always taken: XLA:CPU does not fuse across it, so the
    outputs are computed once instead of once per consumer. ``token``: an unbatched uint32 below 2^32 - 1.
    Only on XLA:CPU (``_host.cpu_kernels``): a GPU fuses better without it and would sync on the predicate."""
    if token is None or not _host.cpu_kernels():
        return fn(*args)
    return lax.cond(
        token != jnp.uint32(0xFFFFFFFF),
        fn,
        lambda *a: jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), jax.eval_shape(fn, *a)),
        *args,
    )


def _pair_physics(scene: Scene, u, cand, uniforms, chosen, vmax2, alpha, g_c, shear=None):
    """Per-candidate results of one step: the pairs' velocities before and after, the accepted mask, the
    bound of the new speeds and the rows of the per-step sums. ``shear``: (b, ||I - B E||^2) of a shearing
    scene, the midpoint strain and the norm factor of the majorant (see the module docstring)."""
    dtype = scene.jnp_dtype
    pair = _pairs.take(u, cand)  # (2, K, d)
    eps = jnp.finfo(dtype).eps
    g = pair[0] - pair[1]
    gmax2 = 4 * vmax2 * (1 + 16 * eps)  # margin for the round-off in g2 and vmax2
    if shear is not None:
        g_stored, (b, norm2) = g, shear
        g, gmax2 = sheared(g, b), gmax2 * norm2
    g2 = squared_norm(g)
    accepted = chosen & (uniforms[0] * uniforms[0] * gmax2 < g2)
    violated = chosen & (g2 > gmax2)
    delta, loss = impulse(g, uniforms[1:], alpha, scene.restitution, g_c)
    delta = jnp.where(accepted[:, None], delta, 0)
    if shear is not None:  # back to the stored frame: (I - b E)^-1 = I + b E
        delta = sheared(delta, -b)
    new = pair + jnp.asarray([-1, 1], dtype)[:, None, None] * delta
    # a violation raises the bound to the stored pair's |g|^2 / 4 (which the sheared one exceeds by at most norm2)
    g2_stored = g2 if shear is None else squared_norm(g_stored)
    bound = jnp.where(
        accepted, jnp.maximum(squared_norm(new[0]), squared_norm(new[1])), jnp.where(violated, g2_stored / 4, 0)
    )
    rows = [chosen.astype(dtype), accepted.astype(dtype), violated.astype(dtype), jnp.where(accepted, loss, 0)]
    if scene.score:
        # |g| / g_max; at g = 0 (a certain reject) the derivative of |g| is undefined: take it as 0 there
        positive = g2 > 0
        ratio = jnp.where(positive, jnp.sqrt(jnp.where(positive, g2, 1) / gmax2), 0)
        logp = jnp.where(accepted, jnp.log(ratio), jnp.log1p(-jnp.minimum(ratio, 1 - eps)))
        rows.append(jnp.where(chosen, logp, 0))
    if shear is not None:
        # change of the stored sum of |u|^2: |u0 - D|^2 + |u1 + D|^2 - |u0|^2 - |u1|^2 = 2 |D|^2 - 2 D.g
        rows.append(2 * squared_norm(delta) - 2 * jnp.sum(delta * g_stored, axis=-1))
    # named rows (m, K) that observables add to the per-step sum, computed here once with the physics
    named = _named_rows(scene, pair, new)
    rows.extend(r for name in sorted(named) for r in named[name])
    return pair, new, accepted, bound, jnp.stack(rows)


def _named_rows(scene: Scene, before, after) -> dict:
    """The rows observables ask for by name (``step_rows``): {name: (m, K)}, stacked in sorted name order."""
    named = {}
    for obs in scene.observables:
        if hasattr(obs, "step_rows"):
            named |= obs.step_rows(scene, before, after)
    return named


def collide(
    scene: Scene, state: State, draws: Draws, params: Params, token: jax.Array | None = None
) -> tuple[State, StepInfo]:
    """One step: the processed candidates collide with probability |g| / g_max; see ``select``.

    ``token`` (an unbatched integer, given by ``sweep``) lets XLA compute the per-pair results once.
    """
    dtype = scene.jnp_dtype
    alpha = jnp.asarray(params.alpha, dtype)
    g_c = jnp.asarray(params.g_c, dtype)
    omega0 = jnp.asarray(params.omega0, F64)
    eps = jnp.finfo(dtype).eps
    cand, arrival, chosen, owner = select(scene, state, draws)
    u = state.velocities
    gmax2 = 4 * state.vmax2 * (1 + 16 * eps)
    shear = None
    if scene.shear is not None:
        # the strain of the step is at most its value after the longest possible step (K candidates at the
        # unsheared majorant), which fixes the majorant; the collisions see the midpoint strain
        longest = 2 * scene.pairs / (scene.particles * scene.beta * jnp.sqrt(gmax2.astype(F64)))
        norm2 = shear_norm2(strain(scene, state, state.tau + longest, params))
        gmax2 = gmax2 * norm2.astype(dtype)
        half = jnp.sum(chosen, dtype=F64) / (scene.particles * scene.beta * jnp.sqrt(gmax2.astype(F64)))
        shear = (strain(scene, state, state.tau + half, params).astype(dtype), norm2.astype(dtype))
    pair, new, accepted, bound, rows = _materialised(
        token, partial(_pair_physics, scene), u, cand, draws.uniforms, chosen, state.vmax2, alpha, g_c, shear
    )
    # only the accepted pairs change; the others' labels may repeat, so their writes are dropped
    u = _pairs.put(u, jnp.where(accepted, cand, jnp.uint32(scene.particles)), new, True)
    vmax2 = jnp.maximum(state.vmax2, jnp.max(bound))
    sums = ordered_sum(rows, axis=-1)
    n_valid, n_accepted, n_violated = (sums[i].astype(jnp.int32) for i in range(3))
    energy_loss = sums[3].astype(F64)
    log_prob = sums[4].astype(F64) if scene.score else jnp.zeros((), F64)
    first = 4 + scene.score
    energy_change = -2 * energy_loss if shear is None else sums[first].astype(F64)
    first += shear is not None
    dtau = 2 * n_valid.astype(F64) / (scene.particles * scene.beta * jnp.sqrt(gmax2.astype(F64)))
    tau = state.tau + dtau
    time = state.fold_time + elapsed(scene, tau, omega0)
    collision_time = state.fold_time + elapsed(scene, state.tau + dtau / 2, omega0)
    info = StepInfo(
        accepted=n_accepted,
        candidates=n_valid,
        violations=n_violated,
        energy_loss=energy_loss,
        dtau=dtau,
        dt=time - state.time,
        collision_time=collision_time,
        log_prob=log_prob,
    )
    new_state = dataclasses.replace(
        state,
        velocities=u,
        vmax2=vmax2,
        energy=state.energy + energy_change,
        time=time,
        tau=tau,
        steps=state.steps + 1,
        collisions=state.collisions + n_accepted,
        candidates=state.candidates + n_valid,
        violations=state.violations + n_violated,
        log_prob=state.log_prob + log_prob,
        queue=cand,
        arrival=arrival,
        deferred=~chosen,
        owner=owner,
    )
    named = {}
    shapes = jax.eval_shape(partial(_named_rows, scene), pair, new)
    for name in sorted(shapes):
        block = shapes[name]
        named[name] = sums[first : first + block.shape[0]].astype(F64)
        first += block.shape[0]
    pairs = PairUpdate(before=pair, after=new, accepted=accepted, sums=named)
    carries = tuple(
        obs.on_step(scene, c, state, new_state, info, params, pairs)
        for obs, c in zip(scene.observables, state.observables, strict=True)
    )
    return dataclasses.replace(new_state, observables=carries), info


def relative_com_speed(com: jax.Array, energy: jax.Array, s: jax.Array, nd: int) -> jax.Array:
    """The centre-of-mass speed s |com| in units of the thermal speed v0 = sqrt(2 energy / (N d)) of the folded
    velocities. One sqrt of the ratio (a division by a sqrt becomes an rsqrt, rounded by vector width); a gas at
    rest (T = 0) with a moving centre of mass has an infinite ratio, never 0/0."""
    com2 = squared_norm(com)
    v0_2 = 2 * energy / nd
    return jnp.where(v0_2 > 0, s * jnp.sqrt(com2 / jnp.where(v0_2 > 0, v0_2, 1.0)), jnp.where(com2 > 0, jnp.inf, 0.0))


def heat_kick(u: jax.Array, h: jax.Array) -> jax.Array:
    """The impulse of the heat-flux force over a fold interval: u + (h / 2) (<u u_x> - u_x u), h = epsilon dt.

    <u u_x> is the mean over the particles (float64), so the impulses sum to zero (momentum is kept) and, for
    velocities of zero mean, the work is -h sum_i |u_i|^2 u_x,i / 2 + O(h^2): -epsilon dt times the heat flux
    (docs/heat_response.md)."""
    mean = particle_sum(u * u[:, :1]) / u.shape[0]
    half = (h / 2).astype(u.dtype)
    return u + half * (mean.astype(u.dtype) - u[:, :1] * u)


def fold(scene: Scene, state: State, params: Params) -> State:
    """Apply the streaming scale, remove the centre-of-mass velocity, recompute energy and majorant (after the
    heat-flux force's impulse, in a scene with ``heat_force``)."""
    u = state.velocities
    n, d = scene.particles, scene.dim
    com = particle_sum(u) / n
    s = scale(scene, state, jnp.asarray(params.omega0, F64))
    u = ((u - com.astype(u.dtype)) * s.astype(u.dtype)) if scene.streaming else u - com.astype(u.dtype)
    if scene.shear is not None:
        u = sheared(u, strain(scene, state, state.tau, params).astype(u.dtype))
    if scene.heat_force:
        u = heat_kick(u, jnp.asarray(params.heat, F64) * (state.time - state.fold_time))
    u2 = squared_norm(u)
    energy = particle_sum(u2)
    com_speed = relative_com_speed(com, energy, s, n * d)
    state = dataclasses.replace(
        state,
        velocities=u,
        vmax2=jnp.max(u2),
        energy=energy,
        fold_time=state.time,
        tau=jnp.zeros_like(state.tau),
        max_com_speed=jnp.maximum(state.max_com_speed, com_speed),
        owner=jnp.zeros_like(state.owner),
        fold_steps=state.steps,
    )
    carries = tuple(
        obs.on_fold(scene, c, state, params) for obs, c in zip(scene.observables, state.observables, strict=True)
    )
    return dataclasses.replace(state, observables=carries)


def step(scene: Scene, key: jax.Array, state: State, params: Params) -> tuple[State, StepInfo]:
    """One collision step with fresh randomness from ``key`` (no fold).

    The first-occurrence table is reset first (an O(N) pass that ``sweep`` makes once per fold).
    """
    state = dataclasses.replace(state, owner=jnp.zeros_like(state.owner), fold_steps=state.steps)
    return collide(scene, state, draw(scene, key, jnp.zeros((), jnp.uint32)), params)


def sweep(scene: Scene, key: jax.Array, state: State, params: Params) -> tuple[State, StepInfo]:
    """``scene.steps_per_fold`` collision steps followed by a fold; the info is summed over the steps.

    The draws of all steps are made in one batch first: fused into the sequential steps, XLA:CPU would
    recompute the generator in every consumer of its output.
    """
    steps = jnp.arange(scene.steps_per_fold, dtype=jnp.uint32)
    draws = jax.vmap(lambda j: draw(scene, key, j))(steps)
    state, infos = lax.scan(lambda st, xs: collide(scene, st, xs[0], params, xs[1]), state, (draws, steps))
    return fold(scene, state, params), jax.tree.map(lambda x: jnp.sum(x, axis=0), infos)


def make(scene: Scene):
    """The pair of pure functions of a simulation (jax-md style), bound to ``scene``.

    Returns ``init_fn(key, **kwargs) -> State`` and ``sweep_fn(key, state, params) -> (State, StepInfo)``.
    """

    def init_fn(key, **kwargs):
        return init(scene, key, **kwargs)

    def sweep_fn(key, state, params):
        return sweep(scene, key, state, params)

    return init_fn, sweep_fn

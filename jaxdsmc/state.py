"""Pytrees of the engine: the carried ``State`` of one walker, the observables' ``ObservationWindow``, the
per-step ``Draws`` and ``StepInfo``."""

from __future__ import annotations

from dataclasses import dataclass

import jax


def pytree(cls):
    """A frozen dataclass registered as a JAX pytree (its fields are the leaves)."""
    return jax.tree_util.register_dataclass(dataclass(frozen=True)(cls))


@pytree
class State:
    """Everything one walker (one replica at one parameter point) carries from step to step.

    The real velocities are ``scale * velocities`` with the deferred streaming scale
    scale = 1 + omega0 * tau (see ``jaxdsmc.dynamics``); without streaming the scale is 1.

    Attributes
    ----------
    velocities : (N, d) array, scene dtype
    vmax2 : () scene dtype
        Upper bound of max_i |velocities_i|^2: the majorant is g_max = 2 sqrt(vmax2).
    energy : () float64
        sum_i |velocities_i|^2, kept exact by subtracting the collisional losses.
    time, fold_time : () float64
        Real time of the last step and of the last fold.
    tau : () float64
        Internal time since the last fold, d tau = scale dt.
    steps, collisions, candidates, violations : () int64
        Counters: steps, accepted collisions, real candidate pairs, candidates with |g| > g_max.
    max_com_speed : () float64
        Largest centre-of-mass speed seen at a fold, in units of the thermal speed v0(T).
    log_prob : () float64
        Sum of the log-probabilities of the accept/reject decisions (only with ``scene.score``).
    queue : (2, K) uint32, arrival : (K,) int64, deferred : (K,) bool
        The candidate held by each slot, the step it arrived at, and whether it was deferred.
    owner : (N,) int32 (int64 for very large N)
        First-occurrence table of the candidate selection: (tag << bits) | ~rank of the best candidate
        that holds each particle in the current step; reset at every fold.
    fold_steps : () int64
        The step count at the last fold (or table reset).
    observables : tuple
        Carries of ``scene.observables``, in that order.
    """

    velocities: jax.Array
    vmax2: jax.Array
    energy: jax.Array
    time: jax.Array
    fold_time: jax.Array
    tau: jax.Array
    steps: jax.Array
    collisions: jax.Array
    candidates: jax.Array
    violations: jax.Array
    max_com_speed: jax.Array
    log_prob: jax.Array
    queue: jax.Array
    arrival: jax.Array
    deferred: jax.Array
    owner: jax.Array
    fold_steps: jax.Array
    observables: tuple


@pytree
class ObservationWindow:
    """What the observables' ``init`` is handed (traced float64 scalars): ``start`` and ``end`` of the
    averaging window in real time and ``speed``, the expected thermal speed (the bins of speed histograms)."""

    start: jax.Array
    end: jax.Array
    speed: jax.Array


@pytree
class Draws:
    """The random input of one step: a fresh uniformly random pair for every slot (uint32[2, K]; used by
    the slots whose candidate was not deferred) and uniforms (dtype[d, K]: acceptance, then direction)."""

    fresh: jax.Array
    uniforms: jax.Array


@pytree
class StepInfo:
    """Diagnostics of one step (not carried).

    The collisions of a step act at its midpoint in internal time (``collision_time`` in real time):
    the state before the step holds until then, the state after it from then on.

    Attributes: accepted collisions, candidates processed (selected), majorant violations, kinetic energy
    lost (in the stored velocity units), internal duration ``dtau``, real duration ``dt``,
    ``collision_time``, and the log-probability of the accept/reject decisions (zero unless the scene asks
    for it).
    """

    accepted: jax.Array
    candidates: jax.Array
    violations: jax.Array
    energy_loss: jax.Array
    dtau: jax.Array
    dt: jax.Array
    collision_time: jax.Array
    log_prob: jax.Array


@pytree
class PairUpdate:
    """The candidate pairs of one step (not carried): velocities before and after, (2, K, d), in the
    stored units, unchanged where not accepted; and ``sums``, by name, the sums over the pairs of the rows
    that observables asked for with ``step_rows`` (computed with the collision physics, for O(K)
    incremental sums): {name: (m,) float64}."""

    before: jax.Array
    after: jax.Array
    accepted: jax.Array
    sums: dict

"""Decorrelated time origins: the one-particle Green-Kubo correlation J(t) (Eq. 25 of the seed paper) from
N-particle runs (docs/physics.md, "The one-particle J(t)").

The paper's simulation measures J'(t) (Eq. 26) from its natural time origins, states of the stationary
gas that carry velocity correlations: J'(0) = J1(0) + J2(0). An origin without them gives J(t) instead as
N -> infinity (the correlations then only build up along the window, as the Boltzmann equation's
propagation of chaos has it). Such an origin is made from R independent replicas of one parameter point:
particle i of the new replica r is particle i of replica (r + i) mod R, a permutation of the ensemble's
particles, so every one-particle statistic is kept while the particles of one new replica come from R
different ones and their pair correlations are cut to about 1/R of the natural ones; the centre-of-mass
velocity this leaves is removed. The run renews every walker this way once per correlation window
(``runner.simulate``'s ``renew``), and its ``FluxCorrelation(renewed=True)`` takes its time origins only
there and closes them at the next renewal.

The renewed replicas stay exchangeable, but they are no longer independent of each other: the errors of the
equal-time J'(0), J1(0), J2(0) come from time blocks of the whole ensemble instead of the replicas
(``correlations.EqualTimeBlocks``); measured with 21 independent seeds in docs/shear.md ("Verdict"), those of
J'(0), J1(0), J2(0) and eta* (still from the replicas) hold.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp

from jaxdsmc import dynamics
from jaxdsmc._validate import BadInput
from jaxdsmc.scene import Params, Scene
from jaxdsmc.state import State

MIN_REPLICAS = 2


def mixed(velocities: jax.Array, replicas: int) -> jax.Array:
    """The velocities (walkers, N, d), walkers ordered (point, replica), with particle i of replica r taken
    from replica (r + i) mod R of the same point: a permutation of each point's particles."""
    w, n, d = velocities.shape
    v = velocities.reshape(w // replicas, replicas, n, d)
    source = (jnp.arange(replicas)[:, None] + jnp.arange(n)[None, :]) % replicas  # (R, N)
    return v[:, source, jnp.arange(n)[None, :]].reshape(w, n, d)


def renewed(scene: Scene, state: State, velocities: jax.Array, params: Params) -> State:
    """A folded ``state`` with new ``velocities`` (real units): centre of mass removed and the velocities
    rescaled to the energy they had with it, energy and majorant recomputed exactly, and the observables told
    (their optional ``renew`` hook). The rescaling keeps the ensemble's energy through a renewal (the
    permutation keeps it): without it, the removal took about 1/N of the energy per renewal, which nothing
    restores in an elastic gas (T fell from 0.5 to 0.378 over t = 8400 of N = 2000 disks, docs/shear.md)."""
    com = dynamics.particle_sum(velocities) / scene.particles
    energy = dynamics.particle_sum(dynamics.squared_norm(velocities))
    u = velocities - com.astype(velocities.dtype)
    rest = dynamics.particle_sum(dynamics.squared_norm(u))
    # a gas at rest (all energy in the centre of mass, or none) is left at rest
    factor = jnp.where(rest > 0, jnp.sqrt(energy / jnp.where(rest > 0, rest, 1.0)), 1.0)
    u = u * factor.astype(u.dtype)
    u2 = dynamics.squared_norm(u)
    state = dataclasses.replace(state, velocities=u, vmax2=jnp.max(u2), energy=dynamics.particle_sum(u2))
    carries = tuple(
        obs.renew(scene, c, state, params) if hasattr(obs, "renew") else c
        for obs, c in zip(scene.observables, state.observables, strict=True)
    )
    return dataclasses.replace(state, observables=carries)


def check(scene: Scene) -> None:
    """Decorrelated origins need a folded, unsheared gas of at least two replicas."""
    if scene.replicas < MIN_REPLICAS:
        raise BadInput(
            f"replicas: decorrelated origins need at least {MIN_REPLICAS} replicas (each particle of an origin "
            f"comes from another replica), got {scene.replicas}"
        )
    if scene.shear is not None:
        raise BadInput("shear: decorrelated origins are defined for the homogeneous cooling state (no shear)")


@functools.lru_cache(maxsize=16)
def renewal(scene: Scene):
    """``renew(states, params) -> states`` for ``runner.simulate``: every walker renewed from the mixed
    velocities of its point's replicas (compiled; the walkers are folded states, as at a stop)."""
    check(scene)

    def renew(states: State, params: Params) -> State:
        v = mixed(states.velocities, scene.replicas)
        return jax.vmap(lambda st, vi, p: renewed(scene, st, vi, p))(states, v, params)

    return jax.jit(renew, donate_argnums=0)

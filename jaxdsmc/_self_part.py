"""The self part J1(t) of a Green-Kubo correlation (Eq. 29 of the seed paper), per speed bin of the origin:
C1_bhf(t) = < sum_{i in b} sum_comp g_h(v_i(t)) b_f(v_i(0)) > (``jaxdsmc.fluxes``: g_h are a flux's ``own``
features, b_f its ``origin`` features).

It needs per-particle memory, so it is measured at the folds of a few origins only (every ``every``-th origin,
a ring of ``origins`` of them, followed on ``particles`` particles; labels are exchangeable), in ``lags`` lag
bins over the correlation window. The equal-time value uses all particles and is part of the collective
correlation's fold (``Collective.S0``).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from jaxdsmc import _pairs, dynamics
from jaxdsmc.state import pytree

F64 = jnp.float64


@pytree
class SelfPart:
    """The followed particles of the ``m`` self origins: their speed bins, origin time, weight and whether still
    inside the window; per lag bin the weights W1 and weighted lags T1. The per-flux parts are ``SelfFlux``."""

    bin: jax.Array
    t: jax.Array
    w: jax.Array
    on: jax.Array
    W1: jax.Array
    T1: jax.Array


@pytree
class SelfFlux:
    """b: the origin features of the followed particles (m, ns, F, n_comp); C1[lag bin, b, h, f]."""

    b: jax.Array
    C1: jax.Array


@dataclass(frozen=True)
class SelfCorrelation:
    """Settings of the self part (validated by ``FluxCorrelation``): a self origin every ``every``-th origin,
    ``origins`` of them in a ring, ``lags`` lag bins over ``window``, ``particles`` followed, ``bins`` speed
    bins."""

    every: int
    origins: int
    lags: int
    particles: int
    window: float
    bins: int

    def init(self, scene, fluxes) -> tuple[SelfPart, tuple[SelfFlux, ...]]:
        m, ns, d = self.origins, min(scene.particles, self.particles), scene.dim
        own = SelfPart(
            bin=jnp.zeros((m, ns), jnp.int32),
            t=jnp.zeros(m, F64),
            w=jnp.zeros(m, F64),
            on=jnp.zeros((m,), bool),
            W1=jnp.zeros(self.lags, F64),
            T1=jnp.zeros(self.lags, F64),
        )
        parts = tuple(
            SelfFlux(
                b=jnp.zeros((m, ns, fl.origin_features(d), fl.components(d)), scene.jnp_dtype),
                C1=jnp.zeros((self.lags, self.bins, fl.own_features(d), fl.origin_features(d)), F64),
            )
            for fl in fluxes
        )
        return own, parts

    def fold(self, own, parts, time, t_origin, count, new_origin, weight, bins, own_v, origin_v):
        """At a fold at ``time``: add g_h(v(time)) b_f(v(t_o)) of the open self origins into their lag bins, and
        take a new self origin at ``t_origin`` if the ``count``-th origin is one (``new_origin``: it is taken, with
        ``weight``)."""
        m, nb = self.origins, self.bins
        lag = time - own.t
        lbin = jnp.floor(lag / (self.window / self.lags)).astype(jnp.int32)
        ok = own.on & (lbin < self.lags)
        ns = own.bin.shape[1]
        flat = (jnp.arange(m, dtype=jnp.int32)[:, None] * nb + own.bin).reshape(-1)
        w = jnp.where(ok, own.w, 0.0)
        rows = jnp.where(ok, lbin, self.lags)
        new = new_origin & (count % self.every == 0)
        slot = (count // self.every) % m
        put = lambda old, val: old.at[slot].set(jnp.where(new, val, old[slot]))  # noqa: E731
        out = []
        for part, g, b in zip(parts, own_v, origin_v, strict=True):
            x = dynamics.dot_last(g[:ns][None, :, :, None], part.b[:, :, None])  # (m, ns, h, f), scene dtype
            nh, nf = x.shape[-2:]
            per_bin = _pairs.segment_sum(x.reshape(m * ns, nh * nf), flat, m * nb).reshape(m, nb, nh, nf).astype(F64)
            c1 = part.C1.at[rows].add(per_bin * w[:, None, None, None], mode="drop")
            out.append(SelfFlux(b=put(part.b, b[:ns]), C1=c1))
        own = SelfPart(
            bin=put(own.bin, bins[:ns]),
            t=put(own.t, t_origin),
            w=put(own.w, weight),
            on=put(ok, True),
            W1=own.W1.at[rows].add(w, mode="drop"),
            T1=own.T1.at[rows].add(w * lag, mode="drop"),
        )
        return own, tuple(out)

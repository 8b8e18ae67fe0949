"""Restitution laws: the coefficient of normal restitution as a function of the normal relative speed.

A law is a static scene component (``Scene(restitution=...)``): it decides what the collision step
compiles. Its parameters are traced fields of ``Params`` (``alpha``, and ``g_c`` for the exponential law),
so they can be swept and differentiated without recompiling. With g_n = s.g >= 0 the normal relative speed
of a collision, the collision rule keeps its form delta = (1 + alpha(g_n))/2 g_n s (Eq. 6 of the seed paper
with alpha -> alpha(g_n)); momentum is conserved and the energy loss is (1 - alpha(g_n)^2)/4 g_n^2
(docs/physics.md, "Velocity-dependent restitution"). The majorant and the acceptance do not involve alpha.

- ``Constant``: alpha(g_n) = alpha, the model of the seed paper; it compiles nothing of g_n.
- ``Exponential``: alpha(g_n) = alpha_inf + (1 - alpha_inf) exp(-g_n / g_c), elastic for slow impacts and
  alpha_inf for fast ones (``Params.alpha`` is alpha_inf). It has no scaling homogeneous cooling state, so
  no steady representation: a streaming scene refuses it.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from jaxdsmc._validate import BadInput


@dataclass(frozen=True)
class Constant:
    """alpha(g_n) = alpha: a constant coefficient of normal restitution."""

    name = "constant"
    #: The traced ``Params`` fields the law reads.
    parameters = ("alpha",)
    #: Whether the homogeneous cooling state scales (and so has the steady representation of Eq. 14).
    steady = True

    def coefficient(self, sg2: jax.Array, alpha: jax.Array, g_c: jax.Array) -> jax.Array:
        """alpha, unbroadcast (a scalar for the whole step)."""
        return alpha


@dataclass(frozen=True)
class Exponential:
    """alpha(g_n) = alpha_inf + (1 - alpha_inf) exp(-g_n / g_c), alpha_inf = ``Params.alpha``, g_c = ``Params.g_c``."""

    name = "exponential"
    parameters = ("alpha", "g_c")
    steady = False

    def coefficient(self, sg2: jax.Array, alpha: jax.Array, g_c: jax.Array) -> jax.Array:
        """alpha(g_n) per pair, from sg2 = g_n^2 (K,)."""
        # g_n = 0 (a grazing or empty slot) has an undefined derivative of sqrt: take it as 0 there
        positive = sg2 > 0
        g_n = jnp.where(positive, jnp.sqrt(jnp.where(positive, sg2, 1)), 0)
        return alpha + (1 - alpha) * jnp.exp(-g_n / g_c)


LAWS = {law.name: law for law in (Constant(), Exponential())}


def law(name: str):
    """The law called ``name`` (one of ``LAWS``)."""
    if name not in LAWS:
        raise BadInput(f"law must be one of {', '.join(map(repr, LAWS))}, got {name!r}")
    return LAWS[name]

"""The fluxes of Green-Kubo as small specs: what is correlated and what a time origin records.

A flux is a ``Flux``: the per-particle flux a(v) whose particle sum A is correlated, and the features b_f(v)
of the time origin from which the modified flux is built once the distribution chi is known,
Phi(c) = sum_f w_f(|c|) b_f(v), with weights w_f that depend only on the speed (through
psi(c) = (ln chi)'(c) / c, fitted after the run, Fig. 1 of the seed paper):

- ``SHEAR``, the traceless momentum flux (Eq. 1): a = Q(v), the orthonormal traceless quadratic forms
  (2 in 2-D, 5 in 3-D, all giving the same correlation by isotropy); Phi_ab(c) = -Q_ab(c) psi(c), so one
  feature, b = Q(v), with w = -psi / v0^2.
- ``HEAT``, the heat flux S(c) = (c^2 - (d+2)/2) c (docs/physics.md, "Green-Kubo for the heat flux"):
  a = |v|^2 v (the linear part sums to the total momentum, which is zero), d components;
  Phi_kappa,x(c) = (1/2)[psi(c) c_x - c_x (d + c^2 psi(c))] and Phi_mu,x(c) = c_x (1 + psi(c)/2) are combinations
  of b_0 = v and b_1 = |v|^2 v.

The self part needs the one-particle flux with its parts that sum to zero: the features ``own`` g_h(v) (for
the heat flux |v|^2 v and v). ``jaxdsmc.correlations`` measures every flux with one machinery.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from jaxdsmc import dynamics


def traceless_components(v: jax.Array) -> list[jax.Array]:
    """The orthonormal traceless quadratic forms Q(v) as a list of arrays (...): d = 2: v_x v_y,
    (v_x^2 - v_y^2)/2; d = 3: v_x v_y, v_x v_z, v_y v_z, (v_x^2 - v_y^2)/2, (v_x^2 + v_y^2 - 2 v_z^2)/(2 sqrt 3)."""
    x, y = v[..., 0], v[..., 1]
    if v.shape[-1] == 2:
        return [x * y, (x * x - y * y) / 2]
    z = v[..., 2]
    return [x * y, x * z, y * z, (x * x - y * y) / 2, (x * x + y * y - 2 * z * z) / (2 * math.sqrt(3))]


def traceless(v: jax.Array) -> jax.Array:
    """``traceless_components`` stacked on a last axis: (..., n_comp)."""
    return jnp.stack(traceless_components(v), axis=-1)


def cubic(v: jax.Array) -> jax.Array:
    """|v|^2 v, the part of the heat flux S whose particle sum does not vanish: (..., d)."""
    return dynamics.squared_norm(v)[..., None] * v


@dataclass(frozen=True)
class Flux:
    """A flux of Green-Kubo: what is correlated and what the time origins record; see the module docstring.

    ``degree``: a(v) is homogeneous of this degree (the streaming scale s enters as s^degree);
    ``flux``: v (..., d) -> a(v) (..., n_comp); ``origin``: v -> the features b_f(v) (..., F, n_comp);
    ``own``: v -> the one-particle flux features g_h(v) (..., H, n_comp) of the self part.
    """

    name: str
    degree: int
    flux: Callable
    origin: Callable
    own: Callable

    @property
    def row(self) -> str:
        """The name of its step sums (``PairUpdate.sums``)."""
        return f"flux:{self.name}"

    def components(self, dim: int) -> int:
        """n_comp in d dimensions (2 or 5 for the shear flux, d for the heat flux)."""
        return jax.eval_shape(self.flux, jax.ShapeDtypeStruct((dim,), jnp.float32)).shape[-1]

    def origin_features(self, dim: int) -> int:
        """F, the origin features b_f."""
        return jax.eval_shape(self.origin, jax.ShapeDtypeStruct((dim,), jnp.float32)).shape[-2]

    def own_features(self, dim: int) -> int:
        """H, the one-particle flux features g_h."""
        return jax.eval_shape(self.own, jax.ShapeDtypeStruct((dim,), jnp.float32)).shape[-2]


def _shear_features(v):
    return traceless(v)[..., None, :]


def _heat_origin(v):
    return jnp.stack([v, cubic(v)], axis=-2)


def _heat_own(v):
    return jnp.stack([cubic(v), v], axis=-2)


SHEAR = Flux("shear", 2, traceless, _shear_features, _shear_features)
HEAT = Flux("heat", 3, cubic, _heat_origin, _heat_own)


def components(dim: int, flux: Flux = SHEAR) -> int:
    """Components of ``flux`` in d dimensions (2 or 5 for the shear flux, d for the heat flux)."""
    return flux.components(dim)

"""The binary collision of smooth inelastic hard disks and spheres.

With g = v_i - v_j and the unit vector s from j to i at contact (s.g > 0), Eq. 6 of the seed paper reads

    v_i' = v_i - delta,   v_j' = v_j + delta,   delta = (1 + alpha)/2 (s.g) s.

Momentum is conserved exactly and the kinetic energy drops by (1 - alpha^2)/4 (s.g)^2 (mass 1).
For a Boltzmann collision the direction s given g has the density Theta(s.g)(s.g) (docs/physics.md, "Collisions"):

- disks: s = cos(t) g^ + sin(t) g^perp with sin(t) uniform in (-1, 1), so that
  (s.g) s = (1 - w^2) g + w sqrt(1 - w^2) g^perp with w = sin(t): no division by |g|;
- spheres: the elastic scattering angle is isotropic, so (s.g) s = (g - |g| n)/2 with n uniform on the
  unit sphere (n = g'/|g| is the elastic post-collision direction), again with no basis around g.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def contact_term(g: jax.Array, uniforms: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(s.g) s and (s.g)^2 for relative velocities ``g`` (shape (K, d)), with s drawn from ``uniforms``.

    Parameters
    ----------
    g : array (K, d)
        Relative velocities.
    uniforms : array (d - 1, K)
        Uniform numbers in (0, 1) that fix the direction s.
    """
    dim = g.shape[-1]
    gx, gy = g[..., 0], g[..., 1]
    if dim == 2:
        w = 2 * uniforms[0] - 1
        c2 = 1 - w * w
        ws = w * jnp.sqrt(c2)
        term = jnp.stack([c2 * gx - ws * gy, c2 * gy + ws * gx], axis=-1)
        return term, c2 * (gx * gx + gy * gy)
    gz = g[..., 2]
    g2 = gx * gx + gy * gy + gz * gz
    positive = g2 > 0  # the derivative of |g| at g = 0 is undefined: take it as 0 there
    g_norm = jnp.where(positive, jnp.sqrt(jnp.where(positive, g2, 1)), 0)
    z = 2 * uniforms[0] - 1
    phi = (2 * jnp.pi) * uniforms[1]
    rho = jnp.sqrt(jnp.maximum(1 - z * z, 0))
    nx, ny, nz = rho * jnp.cos(phi), rho * jnp.sin(phi), z
    term = jnp.stack([gx - g_norm * nx, gy - g_norm * ny, gz - g_norm * nz], axis=-1) / 2
    return term, (g2 - g_norm * (nx * gx + ny * gy + nz * gz)) / 2


def impulse(
    g: jax.Array, uniforms: jax.Array, alpha: jax.Array, restitution=None, g_c=None
) -> tuple[jax.Array, jax.Array]:
    """delta = (1 + alpha)/2 (s.g) s (shape (K, d)) and the kinetic energy lost, (1 - alpha^2)/4 (s.g)^2.

    With a ``restitution`` law (``jaxdsmc.restitution``) alpha is that law's coefficient alpha(s.g) with
    parameters ``alpha`` and ``g_c``; by default alpha is the constant ``alpha``.
    """
    term, sg2 = contact_term(g, uniforms)
    if restitution is not None:
        alpha = restitution.coefficient(sg2, alpha, g_c)
    a = alpha[..., None] if jnp.ndim(alpha) else alpha
    return (0.5 * (1 + a)) * term, (0.25 * (1 - alpha * alpha)) * sg2

"""The scaled velocity distribution chi(c) of the steady (HCS) state, its log-derivative and a smooth fit
(Fig. 1 of the seed paper).

The radial density of the speeds is proportional to c^(d-1) chi(c) (chi isotropic, normalised to 1), so
a histogram of |v| / v0_st over shells gives chi at the shell centres. The numerical derivative of ln chi
are the paper's circles. The smooth function is

    (ln chi)'(c) = f(c) = -c (kappa + p c^2) / (1 + q c^2 + s c^4)^(3/4),   kappa, p, q, s > 0,

odd in c like the true log-derivative: -kappa c at small c (kappa = 2 for a Maxwellian; the first Sonine
HCS has kappa = 2 (1 + (d+2) a2 / 2)), bending either way at intermediate c (the c^3 coefficient
-(p - 3 kappa q / 4) has either sign, as a2 does), and tending to the constant -A = -p / s^(3/4) at large
c, the exponential tail chi ~ exp(-A c) (docs/physics.md, "Scaled distribution": A = 2 beta / zeta0
asymptotically). It is fitted to ln chi by weighted least squares (optax Adam from a Maxwellian start, then
Levenberg-Marquardt).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import optax

F64 = jnp.float64
N_PARAMS = 4


def shell_volume(lo, hi, dim: int):
    """Volume of the shell lo <= |c| < hi in d dimensions."""
    omega = 2 * math.pi if dim == 2 else 4 * math.pi
    return omega * (np.asarray(hi) ** dim - np.asarray(lo) ** dim) / dim


def chi_from_histogram(counts: np.ndarray, edges: np.ndarray, dim: int) -> np.ndarray:
    """chi at the shell centres from the fraction of particles per shell; ``counts`` (..., bins) sums to 1
    over bins, ``edges`` (bins + 1,) in units of v0_st."""
    return counts / shell_volume(edges[:-1], edges[1:], dim)


def log_derivative(c: np.ndarray, chi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of ln chi: (c_mid, d ln chi / dc) between shells two apart (the circles)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        lc = np.log(chi)
        return c[1:-1], (lc[..., 2:] - lc[..., :-2]) / (c[2:] - c[:-2])


def parameters(theta):
    """The constrained parameters (kappa, p, q, s) of unconstrained ``theta`` (..., 4)."""
    return tuple(jax.nn.softplus(theta[..., i]) for i in range(N_PARAMS))


def psi(theta, c):
    """psi(c) = (ln chi)'(c) / c, so that Phi_ab(c) = -Q_ab(c) psi(c); finite at c = 0."""
    kappa, p, q, s = (x[..., None] for x in parameters(theta))
    c2 = c * c
    # x^(-3/4) = x^(-1/2) x^(-1/4): a power is an exp and a log, which made 60% of the fit's time (its 4000 Adam
    # steps evaluate psi on 801 points per curve)
    r = jax.lax.rsqrt(1 + q * c2 + s * c2 * c2)
    return -(kappa + p * c2) * r * jnp.sqrt(r)


def fitted_log_derivative(theta, c):
    """f(c) = (ln chi)'(c) of the fitted form, for unconstrained parameters ``theta`` (..., 4)."""
    return c * psi(theta, c)


def _log_chi_model(theta, c_fine, c):
    f = fitted_log_derivative(theta, c_fine)
    integral = jnp.concatenate(
        [jnp.zeros(f.shape[:-1] + (1,)), jnp.cumsum(0.5 * (f[..., 1:] + f[..., :-1]) * jnp.diff(c_fine), axis=-1)],
        axis=-1,
    )
    return jax.vmap(jnp.interp, in_axes=(None, None, 0))(c, c_fine, integral.reshape(-1, c_fine.size)).reshape(
        f.shape[:-1] + c.shape
    )


#: Adam steps from the Maxwellian start, then Levenberg-Marquardt iterations to the least-squares minimum.
#: Adam alone (a fixed step) stops short of it: measured on transport runs, its reduced chi^2 was 1.4-1.9 in
#: 2-D and 19.6 in 3-D at alpha = 0.8 (0.85-1.04 after the refinement), which had put the equal-time checks
#: of the heat fluxes up to 27 standard errors off (``jaxdsmc.transport``).
ADAM_STEPS, LM_STEPS = 4000, 40


def _residuals(params, c_fine, c, log_chi, weight):
    """Weighted residuals sqrt(w) (ln chi - model - offset) of one curve; ``params`` = (theta (4), offset)."""
    return jnp.sqrt(weight) * (log_chi - _log_chi_model(params[:N_PARAMS], c_fine, c) - params[N_PARAMS])


def _levenberg_marquardt(params, c_fine, c, log_chi, weight):
    """Levenberg-Marquardt on one curve: a step is kept only where it lowers chi^2 (then the damping falls)."""

    def chi2(p):
        return jnp.sum(_residuals(p, c_fine, c, log_chi, weight) ** 2)

    def step(carry, _):
        p, damping = carry
        r = _residuals(p, c_fine, c, log_chi, weight)
        jac = jax.jacfwd(_residuals)(p, c_fine, c, log_chi, weight)
        a = jac.T @ jac
        trial = p + jnp.linalg.solve(a + damping * jnp.diag(jnp.diag(a) + 1e-12), -jac.T @ r)
        better = chi2(trial) < jnp.sum(r**2)
        return (jnp.where(better, trial, p), jnp.where(better, damping / 3, damping * 4)), None

    return jax.lax.scan(step, (params, jnp.asarray(1e-3, params.dtype)), None, length=LM_STEPS)[0][0]


@jax.jit
def _fit(c, log_chi, weight, theta0):
    c_fine = jnp.linspace(0.0, c[-1], 801)

    def curves(params):
        theta, offset = params
        model = _log_chi_model(theta, c_fine, c) + offset[..., None]
        return jnp.sum(weight * (log_chi - model) ** 2, axis=-1) / jnp.sum(weight, axis=-1)

    def loss(params):  # independent curves: the sum keeps their minimisers apart
        return jnp.sum(curves(params))

    opt = optax.adam(0.02)
    params = (theta0, jnp.zeros(theta0.shape[:-1]))
    state = opt.init(params)

    def step(carry, _):
        params, state = carry
        grads = jax.grad(loss)(params)
        updates, state = opt.update(grads, state)
        return (optax.apply_updates(params, updates), state), None

    (params, _), _ = jax.lax.scan(step, (params, state), None, length=ADAM_STEPS)
    flat = jnp.concatenate([params[0], params[1][..., None]], axis=-1).reshape(-1, N_PARAMS + 1)
    lm = jax.vmap(_levenberg_marquardt, in_axes=(0, None, None, 0, 0))
    flat = lm(flat, c_fine, c, log_chi.reshape(-1, c.size), weight.reshape(-1, c.size)).reshape(
        params[0].shape[:-1] + (N_PARAMS + 1,)
    )
    params = (flat[..., :N_PARAMS], flat[..., N_PARAMS])
    return params[0], curves(params)


def fit_log_chi(c: np.ndarray, chi: np.ndarray, chi_err: np.ndarray, max_rel_err: float = 0.2):
    """Fit the rational form of (ln chi)' to ln chi(c) by weighted least squares (optax Adam, then
    Levenberg-Marquardt).

    ``chi`` may hold several curves (..., shells) that share ``c`` and ``chi_err``; each is fitted on
    its own. Shells with a relative error above ``max_rel_err`` (the sparse tail) are left out. Returns
    the unconstrained parameters (..., 4) and the reduced chi^2 per curve.
    """
    chi = np.asarray(chi, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = chi_err / chi
        ok = np.isfinite(rel) & (chi > 0) & (rel < max_rel_err)
        log_chi = np.where(ok, np.log(np.where(chi > 0, chi, 1.0)), 0.0)
        weight = np.where(ok, 1 / np.maximum(rel, 1e-6) ** 2, 0.0)
    # start from a Maxwellian with a mild exponential tail
    inv = lambda x: math.log(math.expm1(x))  # noqa: E731  (inverse softplus)
    theta0 = jnp.asarray([inv(2.0), inv(0.05), inv(0.1), inv(1e-4)], F64)
    theta0 = jnp.broadcast_to(theta0, chi.shape[:-1] + (N_PARAMS,))
    theta, value = _fit(jnp.asarray(c, F64), jnp.asarray(log_chi, F64), jnp.asarray(weight, F64), theta0)
    dof = np.maximum(ok.sum(-1) - N_PARAMS - 1, 1)
    return np.asarray(theta), np.asarray(value) * weight.sum(-1) / dof


def tail_rate(theta) -> float:
    """A of the exponential tail chi ~ exp(-A c): the large-c limit of -(ln chi)', p / s^(3/4); infinite
    where the fit puts s at 0 (its softplus underflows: the fitted form then has no exponential tail)."""
    kappa, p, q, s = (float(x) for x in parameters(jnp.asarray(theta)))
    return p / s**0.75 if s > 0 else math.inf

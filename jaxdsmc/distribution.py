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
asymptotically). It is fitted to ln chi by weighted least squares: Levenberg-Marquardt in the logarithms of
the parameters from several starts, the best kept.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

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
    """The parameters (kappa, p, q, s) > 0 of their logarithms ``theta`` (..., 4)."""
    return tuple(jnp.exp(theta[..., i]) for i in range(N_PARAMS))


def psi(theta, c):
    """psi(c) = (ln chi)'(c) / c, so that Phi_ab(c) = -Q_ab(c) psi(c); finite at c = 0."""
    kappa, p, q, s = (x[..., None] for x in parameters(theta))
    c2 = c * c
    # x^(-3/4) = x^(-1/2) x^(-1/4): a power is an exp and a log, each evaluated on the fit's 801 points per curve
    r = jax.lax.rsqrt(1 + q * c2 + s * c2 * c2)
    return -(kappa + p * c2) * r * jnp.sqrt(r)


def fitted_log_derivative(theta, c):
    """f(c) = (ln chi)'(c) of the fitted form, for the log-parameters ``theta`` (..., 4)."""
    return c * psi(theta, c)


#: Points of the trapezoid rule that integrates f(c) to ln chi, from 0 to the last fitted shell.
FINE_POINTS = 801


def quadrature_grid(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The trapezoid grid from 0 to c[-1] and, for each c, the upper grid index and weight of its linear
    interpolation (computed once: the fit evaluates the model thousands of times on the same c)."""
    c = np.asarray(c, np.float64)
    fine = np.linspace(0.0, float(c[-1]), FINE_POINTS)
    hi = np.clip(np.searchsorted(fine, c, side="right"), 1, FINE_POINTS - 1)
    return fine, hi, (c - fine[hi - 1]) / (fine[hi] - fine[hi - 1])


def log_chi_model(theta, grid):
    """ln chi(c) - ln chi(0) of the fitted form at the c of ``grid`` (``quadrature_grid``): f integrated."""
    fine, hi, w = grid
    f = fitted_log_derivative(theta, fine)
    step = 0.5 * (f[..., 1:] + f[..., :-1]) * jnp.diff(fine)
    integral = jnp.concatenate([jnp.zeros(f.shape[:-1] + (1,)), jnp.cumsum(step, axis=-1)], axis=-1)
    return integral[..., hi - 1] * (1 - w) + integral[..., hi] * w


#: Starting points (kappa, p, q, s) of the Levenberg-Marquardt fits: the Maxwellian core kappa = 2 with every
#: combination of a weak or strong c^3 term, bend and tail. Every curve is fitted from all of them for
#: ``SEARCH_STEPS`` iterations, and the one with the lowest chi^2 is then iterated ``POLISH_STEPS`` more. On the
#: distributions of 13 DSMC runs, from the Maxwellian start alone the iterations stopped at up to 34 times the
#: least chi^2; from the best start they reached it on every curve: docs/validation.md, "The distribution fit".
STARTS = tuple((2.0, p, q, s) for p in (0.05, 0.5) for q in (0.1, 1.0) for s in (1e-4, 1e-2, 1.0))
SEARCH_STEPS, POLISH_STEPS = 40, 240


def _residuals(params, grid, log_chi, weight):
    """Weighted residuals sqrt(w) (ln chi - model - offset) of one curve; ``params`` = (theta (4), offset)."""
    return jnp.sqrt(weight) * (log_chi - log_chi_model(params[:N_PARAMS], grid) - params[N_PARAMS])


def _chi2(params, grid, log_chi, weight):
    return jnp.sum(_residuals(params, grid, log_chi, weight) ** 2)


def _start(theta, grid, log_chi, weight):
    """The Levenberg-Marquardt state (parameters, damping, chi^2) at ``theta`` with the best offset."""
    offset = jnp.sum(weight * (log_chi - log_chi_model(theta, grid))) / jnp.maximum(jnp.sum(weight), 1e-300)
    params = jnp.concatenate([theta, offset[None]])
    return params, jnp.asarray(1e-3, F64), _chi2(params, grid, log_chi, weight)


#: Damping past which a curve's iterations stop: steps were refused some 20 times in a row (the damping is
#: multiplied by 4 at each), which happens only at the minimum, to round-off. A margin: stopped at the first refused
#: step, the fits of tests/test_greenkubo.py still reached their minima to 1e-9.
STUCK = 1e10


def _levenberg_marquardt(state, grid, log_chi, weight, steps, stuck=jnp.inf):
    """At most ``steps`` Levenberg-Marquardt iterations on one curve: a step is kept only where it lowers chi^2
    (then the damping falls), and the iterations stop once the damping exceeds ``stuck``. ``steps`` may be
    traced: one compiled loop then serves every stage of a fit."""

    def step(carry):
        i, (p, damping, value) = carry
        jac, r = jax.jacfwd(lambda x: (_residuals(x, grid, log_chi, weight),) * 2, has_aux=True)(p)
        a = jac.T @ jac
        trial = p + jnp.linalg.solve(a + damping * jnp.diag(jnp.diag(a) + 1e-12), -jac.T @ r)
        trial_value = _chi2(trial, grid, log_chi, weight)
        better = trial_value < value  # False for a NaN trial: it is never kept
        return i + 1, (
            jnp.where(better, trial, p),
            jnp.where(better, damping / 3, damping * 4),
            jnp.where(better, trial_value, value),
        )

    return jax.lax.while_loop(lambda carry: (carry[0] < steps) & (carry[1][1] <= stuck), step, (0, state))[1]


@jax.jit
def _iterate(theta, rows, log_chi, weight, fine, hi, w, steps):
    """Levenberg-Marquardt from each ``theta[m]`` (with its best offset) on the curve ``rows[m]`` of ``log_chi``,
    ``steps`` times: parameters (M, 5) and chi^2 (M,). Compiled once per M: ``fit_log_chi`` pads its stages to
    two sizes."""
    grid = (fine, hi, w)

    def one(th, row):
        lc, wt = log_chi[row], weight[row]
        return _levenberg_marquardt(_start(th, grid, lc, wt), grid, lc, wt, steps, STUCK)

    params, _, value = jax.vmap(one)(theta, rows)
    return params, value


#: The jackknife subsets (``fit_log_chi(..., jackknife=True)``) are searched from the end points of the full sample's
#: search, ``SUBSET_SEARCH_STEPS`` iterations each. Subsets of the same runs have their least chi^2 in different
#: local minima: on a viscosity run at d = 3, alpha = 0.6, iterated from the full sample's optimum alone one of 16
#: stopped 2.5% above its own minimum however long, and five of a transport run at d = 2, alpha = 0.8 by up to 0.4%;
#: from the end points 5 iterations (then 40 from the best) already reached every subset's minimum to 3e-14 there.
#: Over the runs of ``benchmarks/validation/distribution_fit.py``: docs/validation.md, "The distribution fit".
SUBSET_SEARCH_STEPS = 10


def fit_inputs(chi: np.ndarray, chi_err: np.ndarray, max_rel_err: float = 0.2):
    """What the fit fits: ln chi, the weights 1 / (relative error)^2 and the mask of the shells kept (relative
    error below ``max_rel_err``; the others get weight 0)."""
    chi = np.asarray(chi, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = chi_err / chi
        ok = np.isfinite(rel) & (chi > 0) & (rel < max_rel_err)
        log_chi = np.where(ok, np.log(np.where(chi > 0, chi, 1.0)), 0.0)
        weight = np.broadcast_to(np.where(ok, 1 / np.maximum(rel, 1e-6) ** 2, 0.0), chi.shape)
    return log_chi, weight, ok


def model_errors(c: np.ndarray, chi: np.ndarray, chi_err: np.ndarray, volumes: np.ndarray, ok: np.ndarray, model):
    """The relative errors that a histogram's shells have in expectation, from the fitted ``model`` of chi (curves,
    shells) instead of the shells' own counts: the dispersion D(c) = Var(fraction) / fraction of the shells (1 / the
    samples for independent ones; more for the correlated samples of a run), fitted as D0 + D1 c by least squares to
    the shells ``ok`` of one curve ``chi`` with errors ``chi_err`` and shell ``volumes``, over the model's expected
    fraction model * volumes: relative variance D(c) / (model volumes). A constant D where the line turns negative
    on those shells."""
    c, vol = np.asarray(c, np.float64), np.asarray(volumes, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        disp = np.where(ok, np.asarray(chi_err, np.float64) ** 2 * vol / np.where(chi > 0, chi, 1.0), np.nan)
    keep = np.isfinite(disp)
    line = np.polyfit(c[keep], disp[keep], 1) if keep.sum() >= 3 else np.array([0.0, np.nanmean(disp)])
    d_c = np.polyval(line, c)
    if not np.all(d_c[keep] > 0):
        d_c = np.full_like(c, np.mean(disp[keep]))
    with np.errstate(divide="ignore", over="ignore"):
        return d_c / (np.exp(np.asarray(model, np.float64)) * vol)


def fit_log_chi(
    c: np.ndarray,
    chi: np.ndarray,
    chi_err: np.ndarray,
    max_rel_err: float = 0.2,
    *,
    jackknife: bool = False,
    volumes: np.ndarray | None = None,
):
    """Fit the rational form of (ln chi)' to ln chi(c) by weighted least squares (Levenberg-Marquardt from
    each of ``STARTS``, the best one iterated on).

    ``chi`` may hold several curves (..., shells) that share ``c`` and ``chi_err``; each is fitted on
    its own. With ``jackknife``, ``chi`` (curves, shells) is a full sample and its jackknife subsets, small
    perturbations of it: only ``chi[0]`` is searched from ``STARTS``, then every curve from where that search
    ended, with fewer iterations (``SUBSET_SEARCH_STEPS``). Shells with a relative error above
    ``max_rel_err`` (the sparse tail) are left out. Returns the log-parameters (..., 4) and the reduced chi^2
    per curve.

    With the shell ``volumes`` of a histogram, the fit is repeated with the weights and the shells kept from the
    first fit's model (``model_errors``) instead of each shell's own count, and with the log's second-order bias
    corrected (E ln chi = ln E chi - rel^2 / 2): weights 1 / rel^2 and a cut that follow a shell's own
    fluctuation pull the fit toward the shells that fluctuated up, a heavier tail (the heat flux's equal-time
    identities were off by 1-3 standard errors at N = 200, docs/validation.md, "The fit's bias at small samples").
    """
    chi = np.asarray(chi, np.float64)
    log_chi, weight, ok = fit_inputs(chi, chi_err, max_rel_err)
    shells = chi.shape[-1]
    data = jnp.asarray(log_chi.reshape(-1, shells)), jnp.asarray(weight.reshape(-1, shells))
    grid = quadrature_grid(c)
    curves, starts = data[0].shape[0], np.log(np.asarray(STARTS))
    sizes = sorted({max(len(STARTS), curves), len(STARTS) * curves})  # the two sizes M that ``_iterate`` compiles

    def iterate(theta, rows, steps):
        m = theta.shape[0]
        pad = next(size for size in sizes if size >= m) - m  # repeats of the last row, dropped after
        theta, rows = np.concatenate([theta, theta[-1:].repeat(pad, 0)]), np.concatenate([rows, rows[-1:].repeat(pad)])
        params, value = _iterate(theta, rows.astype(np.int32), *data, *grid, np.int32(steps))
        return np.asarray(params)[:m], np.asarray(value)[:m]

    def search(thetas, rows, steps):
        """Every start of ``thetas`` (starts, 4) on every curve of ``rows``: parameters and chi^2 (starts, rows)."""
        params, value = iterate(np.repeat(thetas, rows.size, 0), np.tile(rows, thetas.shape[0]), steps)
        return params.reshape(thetas.shape[0], rows.size, -1), value.reshape(thetas.shape[0], rows.size)

    every = np.arange(curves)
    if jackknife and chi.ndim == 2 and curves > 1:
        ends, _ = search(starts, every[:1], SEARCH_STEPS)
        params, value = search(ends[:, 0, :N_PARAMS], every, SUBSET_SEARCH_STEPS)
    else:
        params, value = search(starts, every, SEARCH_STEPS)
    best = np.argmin(np.where(np.isnan(value), np.inf, value), axis=0)
    params, value = iterate(params[best, every, :N_PARAMS], every, POLISH_STEPS)
    if volumes is not None:
        flat, ok0 = chi.reshape(-1, shells), np.broadcast_to(ok, chi.shape).reshape(-1, shells)[0]
        if ok0.sum() > N_PARAMS + 1:
            model = np.asarray(log_chi_model(jnp.asarray(params[:, :N_PARAMS]), grid)) + params[:, N_PARAMS:]
            rel2 = model_errors(
                c, flat[0], np.broadcast_to(chi_err, chi.shape).reshape(-1, shells)[0], volumes, ok0, model
            )
            ok = np.isfinite(rel2) & (rel2 < max_rel_err**2) & (flat > 0)
            with np.errstate(divide="ignore"):
                response = np.where(ok, np.log(np.where(flat > 0, flat, 1.0)) + rel2 / 2, 0.0)
            data = jnp.asarray(response), jnp.asarray(np.where(ok, 1 / np.where(ok, rel2, 1.0), 0.0))
            params, value = iterate(params[:, :N_PARAMS], every, POLISH_STEPS)
            ok = ok.reshape(chi.shape)
    dof = np.maximum(ok.sum(-1) - N_PARAMS - 1, 1)
    theta = params[:, :N_PARAMS].reshape(chi.shape[:-1] + (N_PARAMS,))
    return theta, value.reshape(chi.shape[:-1]) / dof


def tail_rate(theta) -> float:
    """A of the exponential tail chi ~ exp(-A c): the large-c limit of -(ln chi)', p / s^(3/4); infinite
    where s underflows to 0 (the fitted form then has no exponential tail)."""
    kappa, p, q, s = (float(x) for x in parameters(jnp.asarray(theta)))
    return p / s**0.75 if s > 0 else math.inf


#: A fitted tail rate more than this many times the fitted slope -(ln chi)' at the fastest measured speed, or less
#: than its this-many-th part, is an extrapolation the data do not support (the form's exponential regime lies far
#: beyond them).
TAIL_EXTRAPOLATION = 10.0


def measured_tail_rate(theta, c_max: float) -> tuple[float | None, str | None]:
    """``tail_rate`` where the data reach towards it, else (None, the reason): the rate is within a factor
    ``TAIL_EXTRAPOLATION`` of -(ln chi)'(c_max) of the fit, c_max the fastest speed with a measured slope."""
    rate = tail_rate(theta)
    slope = -float(fitted_log_derivative(jnp.asarray(theta), jnp.asarray([c_max], F64))[0])
    if math.isfinite(rate) and 0 < slope / TAIL_EXTRAPOLATION <= rate <= TAIL_EXTRAPOLATION * slope:
        return rate, None
    return None, (
        f"tail_rate: the fitted exponential tail rate {rate:.3g} is not measured: not within a factor "
        f"{TAIL_EXTRAPOLATION:g} of the fit's slope {slope:.3g} at the fastest measured speed c = {c_max:.3g} "
        "(the form's tail lies beyond the data)"
    )

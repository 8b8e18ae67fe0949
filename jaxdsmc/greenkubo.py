"""The Green-Kubo time integral of the shear viscosity (Eqs. 24 and 27 of the seed paper).

In reduced units, eta* = eta / eta0 with eta0 the elastic first-Sonine viscosity,

    eta* = (2 nu0 / (l v0_st)) Integral_0^inf dt J'(t) exp(-omega0 t)                     (Eq. 24)

(2 nu0 = 2 sqrt(2 pi) for disks), and for J'(t) = J'(0) exp(-lambda t)

    eta* = 2 nu0 J'(0) / (l v0_st (lambda + omega0)).                                     (Eq. 27)

The exponential is fitted to ln J'(t), weighted by its standard errors, on the documented window
0 <= t <= ``FIT_WINDOW`` / lambda_Sonine (J' falls to about 20% there). The direct integral, the tool's
headline, uses Simpson's rule up to t_c = ``CUTOFF`` / lambda (or the end of the lag window, if that
comes first) and an exponential tail beyond, J'(t_c) exp(-omega0 t_c) / (rate + omega0). J'(t) decays more
slowly at late times than its early exponential: the slowest particles keep their share of the flux for
their own collision time, and the collision frequency of a particle at rest, nu(0) =
``theory.rest_collision_rate`` (the edge of the continuous spectrum of the linearized collision operator),
is below the first-Sonine rate of J' for disks (sqrt(pi) v0 against sqrt(2 pi) v0 in the elastic limit). So
the tail decays at min(lambda, nu(0)). Measured on one run (elastic disks, N = 500, 32 replicas, t = 16000,
seed 7): the local decay rate of J' falls from 2.46 at t = 0.4 to about 1.8 beyond t = 2 (nu(0) = 1.77);
the direct integral with the early-rate tail grew with the cut-off, 1.0144 at 5 / lambda, 1.0161 at 6 and
1.0174 at 8 / lambda, and with the nu(0) tail it is 1.0181 at 5 / lambda (trapezoids; 1.0167 with Simpson's
rule, docs/validation.md, "The estimators and the bias of the fit"). The exponential fit (Eq. 27), the
paper's estimator, gave 1.0019 +- 0.0018 on the same run: it follows the early, first-Sonine decay and misses
the slow part.
"""

from __future__ import annotations

import numpy as np

from jaxdsmc.analysis import Unmeasurable

#: Fit window in units of the first-Sonine decay time 1 / lambda_S.
FIT_WINDOW = 1.5
#: Cut-off of the direct integral in units of the fitted decay time 1 / lambda (J' near 1% of J'(0)).
CUTOFF = 5.0


def exponential_fit(t: np.ndarray, j: np.ndarray, j_err: np.ndarray, t_max: float) -> tuple[float, float]:
    """Weighted straight-line fit of ln J(t) for 0 <= t <= t_max (points with J > 0): (J(0), lambda)."""
    sel = (t <= t_max) & (j > 0) & np.isfinite(j)
    if sel.sum() < 3:
        raise Unmeasurable(f"fewer than three positive points of J'(t) in the fit window 0 <= t <= {t_max:.3g}")
    y = np.log(j[sel])
    err = j_err[sel] / j[sel]
    weights = 1 / np.maximum(err, 1e-12) if np.all(np.isfinite(err)) else None  # 1/sigma, as polyfit wants
    slope, intercept = np.polyfit(t[sel], y, 1, w=weights)
    return float(np.exp(intercept)), float(-slope)


def integral(
    t: np.ndarray, j: np.ndarray, omega0: float, lam: float, cutoff: float | None = None, tail_rate: float | None = None
) -> float:
    """Integral_0^inf J(t) exp(-omega0 t) dt: trapezoids to ``cutoff`` (default CUTOFF / lambda; at most to
    the last lag reached, J finite) plus the exponential tail J(t_c) exp(-omega0 t_c) / (rate + omega0) with
    ``tail_rate`` (default lambda); ``rate + omega0`` > 0 (a decaying integrand)."""
    reached = t[np.isfinite(j)]
    if cutoff is None:
        cutoff = CUTOFF / lam if lam > 0 else reached[-1]
    sel = (t <= min(cutoff, reached[-1])) & np.isfinite(j)
    f = j[sel] * np.exp(-omega0 * t[sel])
    return simpson(f, float(t[1] - t[0])) + float(f[-1]) / ((lam if tail_rate is None else tail_rate) + omega0)


def simpson(f: np.ndarray, h: float) -> float:
    """Integral of samples ``f`` on a uniform grid of step ``h``: composite Simpson, with Simpson's 3/8 rule on
    the last three intervals when their number is odd (error O(h^4)); trapezoids for fewer than three points.
    The trapezoidal rule overestimates an exponential exp(-lambda t) by (lambda h)^2 / 12, 0.3% for the
    elastic spheres' J'(t) at h = 0.05 (docs/validation.md, "The estimators and the bias of the fit")."""
    n = f.size - 1  # intervals
    if n < 2:
        return float(0.5 * h * (f[0] + f[-1])) if n == 1 else 0.0
    odd = n % 2 == 1 and n >= 3
    m = n - 3 if odd else n
    head = h / 3 * (f[0] + 4 * f[1:m:2].sum() + 2 * f[2 : m - 1 : 2].sum() + f[m]) if m >= 2 else 0.0
    if odd:
        head += 3 * h / 8 * (f[m] + 3 * f[m + 1] + 3 * f[m + 2] + f[m + 3])
    return float(head)


def tail_rate(lam: float, rest_rate: float | None) -> float:
    """The decay rate of the tail: min(lambda, nu(0)), or lambda without nu(0) (module docstring)."""
    return lam if rest_rate is None else min(lam, rest_rate)


def viscosity(
    t, j, j_err, *, omega0: float, v0: float, nu0: float, lambda_guess: float, rest_rate: float | None = None
) -> dict:
    """eta* by the exponential fit (Eq. 27) and by the direct integral (Eq. 24), one J'(t) curve; and the
    unweighted direct integral (omega0 = 0 in Eq. 24, J' still of the steady dynamics at omega0): the eta* of
    the gas heated by the anti-drag thermostat omega0 V (docs/shear.md, "The thermostatted gas")."""
    j0, lam = exponential_fit(t, j, j_err, FIT_WINDOW / lambda_guess)
    if not lam + omega0 > 0:
        raise Unmeasurable(
            f"J'(t) exp(-omega0 t) does not decay in the fit window: lambda + omega0 = {lam + omega0:.3g} <= 0"
        )
    rate = tail_rate(lam, rest_rate)
    return {
        "j_prime_0_fit": j0,
        "lambda_eta": lam,
        "eta_star_fit": 2 * nu0 * j0 / (v0 * (lam + omega0)),
        "eta_star": 2 * nu0 * integral(t, j, omega0, lam, tail_rate=rate) / v0,
        # the gas heated by the anti-drag thermostat: the unweighted integral (docs/shear.md)
        "eta_star_thermostat": 2 * nu0 * integral(t, j, 0.0, lam, tail_rate=rate) / v0 if lam > 0 else np.nan,
    }

"""The shearing instability of the homogeneous cooling state (docs/box_cooling.md): the Navier-Stokes growth rate
of the transverse mode in the steady representation and the critical box size, predicted and fitted to measured
rates.

In the steady representation (dV/dt = omega0 V) a transverse velocity mode of wave number k grows at

    lambda_perp(k) = omega0 - nu_st k^2,   nu_st = eta* l v0 / (2 nu0-hat),  v0 = sqrt(2 T)

(the anti-drag acts on the flow as on the thermal velocities; nu0-hat = ``theory.nu0``). With the steady state's
2 omega0 = zeta0 v0_st / l the mode is unstable below (k_perp l)^2 = nu0-hat zeta0 / eta*, and a periodic box,
whose smallest k is 2 pi / L, is unstable from L_perp = 2 pi / k_perp on.

The longitudinal fields (density, longitudinal velocity, temperature) obey the 3 x 3 linearised system of
``longitudinal_matrix``; ``longitudinal_modes`` gives its eigenvalues (the heat mode and the sound pair) and
``longitudinal_signal`` the Navier-Stokes course of an imposed heat or longitudinal wave (docs/box_cooling.md,
"Longitudinal modes").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jaxdsmc import _validate, theory
from jaxdsmc._validate import BadInput


def transverse_rate(k: float, omega0: float, eta_star: float, temperature: float, dim: int = 2) -> float:
    """The Navier-Stokes rate lambda_perp(k) = omega0 - eta* sqrt(2 T) k^2 / (2 nu0-hat) (module docstring), in
    units of 1 / (l / v0(T(0))); ``temperature`` the gas's (the mode's viscosity is at it)."""
    k = _validate.real("k", k, 0.0)
    eta_star = _validate.real("eta_star", eta_star, 0.0, lo_open=True)
    temperature = _validate.real("temperature", temperature, 0.0, lo_open=True)
    omega0 = _validate.real("omega0", omega0, 0.0)
    return omega0 - eta_star * math.sqrt(2 * temperature) * k * k / (2 * theory.nu0(dim))


def predicted_critical(
    zeta0: float, eta_star: float, dim: int = 2, zeta0_err: float = 0.0, eta_err: float = 0.0
) -> tuple[float, float]:
    """(k_perp, its error) of the Navier-Stokes prediction, k_perp l = sqrt(nu0-hat zeta0 / eta*), zeta0 the
    reduced cooling rate (``experiments.steady``'s 2 omega0 / v0_st) and eta* with their errors (independent)."""
    zeta0 = _validate.real("zeta0", zeta0, 0.0, lo_open=True)
    eta_star = _validate.real("eta_star", eta_star, 0.0, lo_open=True)
    k = math.sqrt(theory.nu0(dim) * zeta0 / eta_star)
    return k, 0.5 * k * math.hypot(zeta0_err / zeta0, eta_err / eta_star)


@dataclass(frozen=True)
class CriticalSize:
    """The fitted lambda_perp(k) = sum_j c_j k^(2 j), j = 0 .. ``order`` (weighted least squares), and where it
    crosses zero: ``k_perp`` and ``l_perp`` = 2 pi / k_perp as (value, error) from the fit's covariance (the
    stated errors of the rates, not rescaled by chi2), ``coefficients`` with ``errors``, ``chi2`` for ``dof``
    degrees of freedom, the fitted range ``k_range``."""

    k_perp: tuple
    l_perp: tuple
    coefficients: tuple
    errors: tuple
    chi2: float
    dof: int
    order: int
    k_range: tuple

    def as_dict(self) -> dict:
        return {
            "k_perp": list(self.k_perp),
            "l_perp": list(self.l_perp),
            "coefficients": list(self.coefficients),
            "errors": list(self.errors),
            "chi2": self.chi2,
            "dof": self.dof,
            "order": self.order,
            "k_range": list(self.k_range),
        }


def critical_size(k, rate, rate_err, order: int = 1) -> CriticalSize:
    """Fit measured growth rates ``rate`` (lambda_perp, positive for growth) with standard errors ``rate_err`` at
    wave numbers ``k`` by a polynomial of degree ``order`` (1: Navier-Stokes, 2: with a k^4 term) in k^2, and
    return its smallest positive root in k^2 as the ``CriticalSize``. ``BadInput`` if the data do not fix it
    (fewer points than coefficients plus one, errors not positive, no crossing of zero)."""
    order = _validate.integer("order", order, 1, 2)
    k, rate, err = (np.asarray(x, float).ravel() for x in (k, rate, rate_err))
    if not (k.size == rate.size == err.size):
        raise BadInput(f"k, rate and rate_err must have the same length, got {k.size}, {rate.size}, {err.size}")
    if k.size < order + 2:
        raise BadInput(f"k: the fit of order {order} needs at least {order + 2} rates, got {k.size}")
    if not (np.all(np.isfinite(k)) and np.all(k > 0)):
        raise BadInput("k must be finite and > 0")
    if not np.all(np.isfinite(rate)):
        raise BadInput("rate must be finite")
    if not (np.all(np.isfinite(err)) and np.all(err > 0)):
        raise BadInput("rate_err must be finite and > 0")
    x = k * k
    design = np.vander(x, order + 1, increasing=True)
    w = 1 / err
    cov = np.linalg.inv((design * w[:, None] ** 2).T @ design)
    coef = cov @ (design.T @ (w**2 * rate))
    chi2 = float(np.sum(((design @ coef - rate) * w) ** 2))
    roots = np.roots(coef[::-1])
    real = np.sort(roots[(np.abs(roots.imag) < 1e-12 * np.abs(roots).max()) & (roots.real > 0)].real)
    if real.size == 0:
        raise BadInput("rate: the fitted lambda_perp(k) does not cross zero at any k > 0")
    x0 = float(real[0])
    slope = float(sum(j * coef[j] * x0 ** (j - 1) for j in range(1, order + 1)))
    grad = -np.array([x0**j for j in range(order + 1)]) / slope  # d x0 / d c_j
    x0_err = float(math.sqrt(grad @ cov @ grad))
    kp = math.sqrt(x0)
    kp_err = x0_err / (2 * kp)
    return CriticalSize(
        k_perp=(kp, kp_err),
        l_perp=(2 * math.pi / kp, 2 * math.pi * kp_err / kp**2),
        coefficients=tuple(float(c) for c in coef),
        errors=tuple(float(math.sqrt(cov[j, j])) for j in range(order + 1)),
        chi2=chi2,
        dof=int(k.size - order - 1),
        order=order,
        k_range=(float(k.min()), float(k.max())),
    )


# --- the longitudinal modes (docs/box_cooling.md, "Longitudinal modes") ---------------------------------------

#: The longitudinal fields, in the order of ``longitudinal_matrix``: rho = dn / n, w = u_x / sqrt(T), theta = dT / T.
LONGITUDINAL_FIELDS = ("rho", "w", "theta")


def longitudinal_matrix(
    k: float,
    omega0: float,
    temperature: float,
    eta_star: float,
    kappa_star: float,
    mu_star: float,
    dim: int = 2,
    sound_speed: float | None = None,
) -> np.ndarray:
    """The linearised Navier-Stokes equations of the HCS in the steady representation for the longitudinal fields
    x = (rho, w, theta) = (dn / n, u_x / sqrt(T), dT / T) ~ exp(i k x): d x / dt = M x (docs/box_cooling.md,
    "Longitudinal modes"), with c = sqrt(T) (or c = c_s / sqrt(gamma), gamma = (d + 2) / d, for a given
    ``sound_speed`` c_s: the fit of ``fit_longitudinal`` leaves it free), e = l v0 / (2 nu0-hat) (v0 = sqrt(2 T)),
    nu = eta* e, D_kappa = kappa* (d + 2) / (d - 1) e, D_mu = mu* (d + 2) / (d - 1) e:

        M = [[0,                   -i k c,                        0                  ],
             [-i k c,              omega0 - 2 (d - 1) / d nu k^2, -i k c             ],
             [-2 omega0 - D_mu k^2, -(2 / d) i k c,               -omega0 - D_kappa k^2]]

    (the anti-drag +omega0 on the flow; the cooling rate zeta = 2 omega0 n sqrt(T / T_st) of the steady state
    perturbed by the local density and temperature, -2 omega0 (rho + theta / 2); the heat flux
    q = -kappa grad T - mu grad n). Units of 1 / (l / v0(T(0))), as ``transverse_rate``."""
    k = _validate.real("k", k, 0.0)
    omega0 = _validate.real("omega0", omega0, 0.0)
    temperature = _validate.real("temperature", temperature, 0.0, lo_open=True)
    eta_star = _validate.real("eta_star", eta_star, 0.0, lo_open=True)
    kappa_star = _validate.real("kappa_star", kappa_star, 0.0, lo_open=True)
    mu_star = _validate.real("mu_star", mu_star)
    d = _validate.choice("dim", dim, (2, 3))
    if sound_speed is None:
        c = math.sqrt(temperature)
    else:
        c = _validate.real("sound_speed", sound_speed, 0.0, lo_open=True) / math.sqrt((d + 2) / d)
    e = math.sqrt(2 * temperature) / (2 * theory.nu0(d))
    nu, d_kappa, d_mu = eta_star * e, kappa_star * (d + 2) / (d - 1) * e, mu_star * (d + 2) / (d - 1) * e
    ikc = 1j * k * c
    return np.array(
        [
            [0.0, -ikc, 0.0],
            [-ikc, omega0 - 2 * (d - 1) / d * nu * k * k, -ikc],
            [-2 * omega0 - d_mu * k * k, -2 / d * ikc, -omega0 - d_kappa * k * k],
        ],
        complex,
    )


@dataclass(frozen=True)
class LongitudinalModes:
    """The eigenvalues of ``longitudinal_matrix`` (growth rates, complex): ``heat``, the real one (the pair
    ``sound`` = (Re, |Im|) propagates) where the spectrum has one complex pair; where all three are real (k c of
    order omega0 or less: no propagation) ``heat`` is None and ``real`` lists them, largest first."""

    heat: float | None
    sound: tuple | None
    real: tuple
    eigenvalues: tuple


def longitudinal_modes(k: float, omega0: float, temperature: float, eta_star: float, kappa_star: float,
                       mu_star: float, dim: int = 2) -> LongitudinalModes:  # fmt: skip
    """The ``LongitudinalModes`` of the linearised Navier-Stokes equations at wave number ``k``."""
    lam = np.linalg.eigvals(longitudinal_matrix(k, omega0, temperature, eta_star, kappa_star, mu_star, dim))
    scale = max(1.0, float(np.abs(lam).max()))
    complex_ = lam[np.abs(lam.imag) > 1e-9 * scale]
    real = tuple(sorted((float(x.real) for x in lam[np.abs(lam.imag) <= 1e-9 * scale]), reverse=True))
    if complex_.size == 2:
        heat, sound = real[0], (float(complex_[0].real), float(abs(complex_[0].imag)))
    else:
        heat, sound = None, None
    return LongitudinalModes(heat, sound, real, tuple(complex(x) for x in lam))


def longitudinal_signal(times, kind: str, k: float, omega0: float, temperature: float, eta_star: float,
                        kappa_star: float, mu_star: float, dim: int = 2) -> np.ndarray:  # fmt: skip
    """a(t) / a(0) of an imposed wave (``jaxdsmc.waves``) under the linearised Navier-Stokes equations: "heat"
    starts from rho = -A cos k x, theta = +A cos k x (uniform pressure, u = 0) and is read from the cosine part of
    q / (n h) = (d / 2) theta - rho; "longitudinal" starts from w = A sin k x and is read from its sine part. Both
    are sums over the three modes (the HCS couples them: a uniform-pressure start is not an eigenvector)."""
    if kind not in ("heat", "longitudinal"):
        raise BadInput(f"kind must be 'heat' or 'longitudinal', got {kind!r}")
    m = longitudinal_matrix(k, omega0, temperature, eta_star, kappa_star, mu_star, dim)
    lam, vec = np.linalg.eig(m)
    d = _validate.choice("dim", dim, (2, 3))
    # a field f(x) = Re[f_k exp(i k x)]: cos k x has f_k = 1, sin k x has f_k = -i
    if kind == "heat":
        start, read = np.array([-1.0, 0.0, 1.0], complex), np.array([-1.0, 0.0, d / 2], complex)
    else:
        start, read = np.array([0.0, -1j, 0.0]), np.array([0.0, 1.0, 0.0], complex)
    coef = np.linalg.solve(vec, start)
    t = np.asarray(times, float)
    field = (vec * coef) @ np.exp(np.outer(lam, t))  # (3, times)
    value = read @ field
    out = value.real if kind == "heat" else -value.imag
    return out / out[0]

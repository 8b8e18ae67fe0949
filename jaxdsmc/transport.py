"""The heat-flux transport coefficients of the HCS by Green-Kubo: the thermal conductivity kappa* and the
diffusive heat conductivity mu* (docs/physics.md, "Green-Kubo for the heat flux"; *derived* there for this
project, beyond the seed paper), from a run whose ``FluxCorrelation`` has the ``HEAT`` flux.

In reduced velocity c = v / v0_st and time s = v0_st t (units l / v0_st), with omega0 s = omega0 t,

    G_kappa(s) = <S_x(s) Phi_kappa,x(0)>,  G_mu(s) = <S_x(s) Phi_mu,x(0)>,  S(c) = (c^2 - (d+2)/2) c,
    Phi_kappa(c) = (1/2)[grad ln chi - c (d + c . grad ln chi)],  Phi_mu(c) = c + (1/2) grad ln chi,
    kappa* = K nu0 Integral_0^inf ds exp(+omega0 s) G_kappa(s),
    mu*    = K nu0 Integral_0^inf ds {G_mu(s) + 2 (exp(omega0 s) - 1) G_kappa(s)},   K = 4 (d-1) / (d (d+2)),

with <.> = (1/(N d)) < sum_i S(c_i(s)) . sum_j Phi(c_j(0)) > (the collective correlation, all d components).
Both modified fluxes are c_x times a function of |c| built from psi(c) = (ln chi)'(c)/c, fitted after the run
(``jaxdsmc.viscosity.prepare``): Phi_kappa,x = (1/2)[(psi - d) c_x - psi c^2 c_x], Phi_mu,x = (1 + psi/2) c_x.
Their exact equal-time one-particle values (integration by parts, same section) test the fitted psi:
<S_x Phi_kappa,x> = (d+2)(1 + 2 a2)/4 and <S_x Phi_mu,x> = (d+2) a2 / 4. They hold for the distribution that
the time origins sample, pooled over time and scaled with the time-averaged v0_st, whose a2 exceeds the
average of the per-sample a2 (``StationaryAverages``) by about the relative variance of T, O(1/N): so the
exact values are computed from the moments <c^2>, <c^4> of the sampled distribution (``a2_origins``).

Estimators (each per jackknife subset; errors from the scatter between replicas):
- the exponential fit: G_kappa(s) = G_kappa(0) exp(-lambda s) fitted on the early window, as Eq. 27 for
  eta*: kappa* = K nu0 G_kappa(0) / (lambda - omega0); mu* = K nu0 [Integral G_mu + 2 G_kappa(0) omega0 /
  (lambda (lambda - omega0))] (the G_mu part, which is small and may change sign, by the direct integral);
- the direct integral: trapezoids up to ``CUTOFF`` / (lambda - omega0), the decay time of the kappa*
  integrand, and the fitted exponential beyond.
"""

from __future__ import annotations

import math

import numpy as np

from jaxdsmc import greenkubo, theory
from jaxdsmc.analysis import Unmeasurable
from jaxdsmc.correlations import HEAT, components
from jaxdsmc.results import TransportResult, ViscosityResult
from jaxdsmc.runner import Run
from jaxdsmc.viscosity import (
    Prepared,
    _jackknife,
    block_equal_time,
    correlation,
    jackknifed,
    prepare,
    replica_errors,
    shear,
)

#: Fit window of G_kappa(t) in units of the first-Sonine decay time 1 / lambda_S (``theory.heat_decay_rate``).
FIT_WINDOW = 1.5
#: Cut-off of the direct integrals in units of the decay time of the kappa* integrand, 1 / (lambda - omega0).
CUTOFF = 3.0


def heat_weights(dim: int, kind: str):
    """psi, v0 -> (weights of the features v and |v|^2 v, A-side coefficient, self-part coefficients) of
    the modified flux ``kind`` ("kappa" or "mu"): S(c) = |v|^2 v / v0^3 - ((d+2)/2) v / v0 (the linear part
    sums to zero in the collective flux)."""

    def weights(psi_b, v0):
        psi_b, v0 = np.asarray(psi_b), np.asarray(v0)[..., None]
        if kind == "kappa":
            w = np.stack([(psi_b - dim) / (2 * v0), -psi_b / (2 * v0**3)], axis=-1)
        else:
            w = (1 + psi_b / 2) / v0
            w = np.stack([w, np.zeros_like(w)], axis=-1)  # psi_b may be one curve for several v0
        v0 = v0[..., 0]
        return w, 1 / v0**3, np.stack([1 / v0**3, -(dim + 2) / (2 * v0)], axis=-1)

    return weights


def coefficients(t, g_k, g_mu, g_k_err, *, omega0: float, v0: float, nu0: float, dim: int, lambda_guess: float) -> dict:
    """kappa* and mu* by the exponential fit and by the direct integral, for one pair of curves G(t_k)
    (t in real time; the reduced time is s = v0 t, so lambda_s = lambda / v0 and omega0_s s = omega0 t)."""
    k = 4 * (dim - 1) / (dim * (dim + 2)) * nu0 * v0
    g0, lam = greenkubo.exponential_fit(t, g_k, g_k_err, FIT_WINDOW / lambda_guess)
    if not lam - omega0 > 0:
        raise Unmeasurable(
            f"G_kappa(t) exp(+omega0 t) does not decay in the fit window: lambda - omega0 = {lam - omega0:.3g} <= 0"
        )
    cut = CUTOFF / (lam - omega0)
    rate = greenkubo.tail_rate(lam, float(theory.rest_collision_rate(v0, dim)))
    grow = greenkubo.integral(t, g_k, -omega0, lam, cut, rate)  # Integral exp(+omega0 t) G_kappa
    plain = greenkubo.integral(t, g_k, 0.0, lam, cut, rate)
    mu_part = greenkubo.integral(t, g_mu, 0.0, lam, cut, rate)
    return {
        "g_kappa_0_fit": g0,
        "lambda_kappa": lam / v0,
        "kappa_star_fit": k * g0 / (lam - omega0),
        "kappa_star": k * grow,
        "mu_star_fit": k * (mu_part + 2 * g0 * omega0 / (lam * (lam - omega0))),
        "mu_star": k * (mu_part + 2 * (grow - plain)),
        "heat_cutoff": cut,
    }


def _or_nan(fn, *args, **kwargs):
    """fn(...), or None where G_kappa does not decay (a subset with too little data): its values are NaN."""
    try:
        return fn(*args, **kwargs)
    except Unmeasurable:
        return None


COEFFICIENTS = ("kappa_star", "mu_star")


def heat(ctx: Prepared) -> dict:
    """kappa*, mu*, the equal-time checks (against the measured a2) and the correlations of a
    ``jaxdsmc.viscosity.prepare``d point."""
    scene, obs, v0, omega0, alpha = ctx.scene, ctx.obs, ctx.v0, ctx.omega0, ctx.alpha
    n, dim = scene.particles, scene.dim
    n_comp = components(dim, HEAT)
    s = ctx.sums[HEAT.name]
    t = np.arange(obs.lags) * obs.lag_time
    corr, errs = {}, {}
    for kind in ("kappa", "mu"):
        fn = heat_weights(dim, kind)
        corr[kind] = correlation(s, *fn(ctx.psi_b, v0), n, ctx.n_self, n_comp)
        errs[kind] = replica_errors(ctx, HEAT.name, fn)
    lam_s = float(theory.heat_decay_rate(alpha, dim))
    nu0 = theory.nu0(dim)
    fits = [
        _or_nan(
            coefficients,
            t,
            corr["kappa"].j[i],
            corr["mu"].j[i],
            errs["kappa"],
            omega0=omega0,
            v0=v0[i],
            nu0=nu0,
            dim=dim,
            lambda_guess=lam_s * v0[i],
        )
        for i in range(v0.size)
    ]
    keys = next(f for f in fits if f is not None).keys() if any(fits) else ()
    if not keys:
        raise Unmeasurable("G_kappa(t) exp(+omega0 t) does not decay in the fit window for any replica subset")
    fits = [f if f is not None else dict.fromkeys(keys, math.nan) for f in fits]
    # the running integral of the kappa* integrand without a tail, K nu0 v0 Integral_0^t_k (the cut-off study)
    f = corr["kappa"].j * np.exp(omega0 * t)
    k_pref = 4 * (dim - 1) / (dim * (dim + 2)) * nu0 * v0[:, None]
    running = k_pref * np.concatenate(
        [np.zeros((v0.size, 1)), np.cumsum(0.5 * (f[:, 1:] + f[:, :-1]) * np.diff(t), axis=1)], axis=1
    )
    running, running_err = _jackknife(running)

    def equal_time(c, sums, v0):
        # the exact equal-time values for the distribution the origins sampled (moments of c = v / v0_st from
        # the same sums): (2/d) <c^4> - ((d+2)/d) <c^2> + (d+2)/4 and (1/d) <c^4> - ((d+2)/d) <c^2> + (d+2)/4,
        # i.e. (d+2)(1 + 2 a2)/4 and (d+2) a2/4 with a2 = (d/(d+2)) <c^4>/<c^2>^2 - 1 when <c^2> = d/2
        s0, norm = sums.S0, sums.SW * n
        m2 = s0[:, :, 1, 0].sum(-1) / norm / v0**2
        m4 = s0[:, :, 0, 0].sum(-1) / norm / v0**4
        exact_k = 2 / dim * m4 - (dim + 2) / dim * m2 + (dim + 2) / 4
        exact_mu = m4 / dim - (dim + 2) / dim * m2 + (dim + 2) / 4
        k, mu = c["kappa"], c["mu"]
        return {
            "g_kappa_0": k.j[:, 0],
            "g_mu_0": mu.j[:, 0],
            "g_kappa_self_0": k.j1_0,
            "g_mu_self_0": mu.j1_0,
            "a2_origins": dim / (dim + 2) * m4 / m2**2 - 1,
            "g_kappa_self_0_exact": exact_k,
            "g_mu_self_0_exact": exact_mu,
            "g_kappa_self_0_deviation": k.j1_0 - exact_k,
            "g_mu_self_0_deviation": mu.j1_0 - exact_mu,
            # the distinct (velocity-correlation) parts of the equal-time correlations, the analogues of J2(0)
            "g_kappa_distinct_0": k.j[:, 0] - k.j1_0,
            "g_mu_distinct_0": mu.j[:, 0] - mu.j1_0,
        }

    # decorrelated origins: the equal-time errors from the time blocks
    blocks = block_equal_time(ctx, HEAT, {kind: heat_weights(dim, kind) for kind in corr}, equal_time)
    val = jackknifed(
        {
            **{key: np.array([f[key] for f in fits]) for key in keys},
            # the exponential fit against the direct integral on the same data: the fit's bias, with the
            # jackknife error of the difference (smaller than either error: the two share the early decay)
            **{f"{c}_fit_minus_direct": np.array([f[f"{c}_fit"] - f[c] for f in fits]) for c in COEFFICIENTS},
            # kappa'* = kappa* - mu*/2, the combination the heat-flux force measures (docs/heat_response.md), per
            # subset: its error holds the correlation of the two estimates of one run
            **{
                f"kappa_prime_star{e}": np.array([f[f"kappa_star{e}"] - f[f"mu_star{e}"] / 2 for f in fits])
                for e in ("", "_fit")
            },
            **equal_time(corr, s, v0),
        },
        blocks,
    )
    out = {
        **val,
        **sonine(alpha, dim),
        "g_kappa": corr["kappa"].j[0].tolist(),
        "g_kappa_err": errs["kappa"].tolist(),
        "g_mu": corr["mu"].j[0].tolist(),
        "g_mu_err": errs["mu"].tolist(),
        "kappa_running": running.tolist(),
        "kappa_running_err": running_err.tolist(),
    }
    return out


def sonine(alpha: float, dim: int) -> dict:
    """The first Sonine kappa*, mu* (standard and modified; ``jaxdsmc.theory``), the decay rate of G_kappa
    and the fit window that follows from it."""
    lam_s = float(theory.heat_decay_rate(alpha, dim))
    return {
        "kappa_star_sonine": float(theory.kappa_star(alpha, dim)),
        "kappa_star_modified_sonine": float(theory.kappa_star(alpha, dim, kind="modified")),
        "mu_star_sonine": float(theory.mu_star(alpha, dim)),
        "mu_star_modified_sonine": float(theory.mu_star(alpha, dim, kind="modified")),
        "lambda_kappa_sonine": lam_s,
        "heat_fit_window": FIT_WINDOW / lam_s,
    }


def measure(run: Run, point: int = 0, start: float | None = None) -> dict:
    """eta* (``jaxdsmc.viscosity``), kappa* and mu* of one parameter point of ``run``, from one fit of the
    distribution; ``start`` as in ``jaxdsmc.viscosity.measure``."""
    ctx = prepare(run, point, start)
    out = shear(ctx)
    warnings = ctx.warnings + out.pop("warnings")
    try:
        out |= heat(ctx)
    except Unmeasurable as exc:
        out |= {k: None for k in TransportResult.unmeasured() if k not in ViscosityResult.unmeasured()}
        out |= sonine(ctx.alpha, ctx.scene.dim)
        warnings.append(f"kappa* and mu* are null: {exc}")
    return out | {"distribution": ctx.distribution, "fast_fraction": ctx.fast_fraction, "warnings": warnings}
